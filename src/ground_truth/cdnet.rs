//! Ground truth derived from CDnet per-pixel masks: boxes of the connected components of the
//! 255 ("moving object") label.
//!
//! CDnet labels: 0 static, 50 hard shadow, 85 outside the region of interest, 170 unknown
//! (object boundary), 255 moving object. Each 8-connected component of 255 pixels with at least
//! `min_area` pixels becomes one box. CDnet has no object identities: a box continues the object
//! of the previous frame's box it overlaps most (optimal assignment on IoU ≥ `link_iou`), else
//! starts a new object. This is *derived* ground truth: two touching vehicles are one box, and
//! identity scores on it are only as good as that linking.

use super::model::{ClipInfo, FrameRange, GroundTruth, GtBox, GtObject, Label};
use crate::image::Mask;
use crate::pipeline::blobs::{components, BBox};
use crate::{Error, Result};
use opencv::imgcodecs;
use opencv::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The default smallest component kept, in pixels.
pub const DEFAULT_MIN_AREA: u32 = 50;
/// The default IoU for linking a box to the previous frame's box.
pub const DEFAULT_LINK_IOU: f64 = 0.3;

/// How masks become boxes.
#[derive(Debug, Clone)]
pub struct CdnetOptions {
    /// The label of every object.
    pub label: Label,
    /// The smallest component kept, in pixels.
    pub min_area: u32,
    /// The frames to read; default `temporalROI.txt` beside the folder (CDnet layout
    /// `video/groundtruth/`, `video/temporalROI.txt`), clipped to the files present, else all.
    pub frames: Option<FrameRange>,
    /// Linking IoU between consecutive frames.
    pub link_iou: f64,
}

impl Default for CdnetOptions {
    fn default() -> Self {
        Self {
            label: Label::Car,
            min_area: DEFAULT_MIN_AREA,
            frames: None,
            link_iou: DEFAULT_LINK_IOU,
        }
    }
}

/// A grey 8-bit image: width, height, one byte per pixel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GrayImage {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

/// Reads an image as 8-bit grey (a palette PNG whose entries are grey gives the palette index).
pub fn read_gray(path: &Path) -> Result<GrayImage> {
    if !path.is_file() {
        return Err(Error::Source {
            path: path.into(),
            reason: "no such file".into(),
        });
    }
    let mat = imgcodecs::imread(path.to_string_lossy().as_ref(), imgcodecs::IMREAD_GRAYSCALE)?;
    if mat.empty() {
        return Err(Error::Source {
            path: path.into(),
            reason: "not a readable image (corrupt or unknown format)".into(),
        });
    }
    let mat = if mat.is_continuous() {
        mat
    } else {
        mat.try_clone()?
    };
    Ok(GrayImage {
        width: mat.cols() as usize,
        height: mat.rows() as usize,
        data: mat.data_bytes()?.to_vec(),
    })
}

/// The files `PREFIX<digits>.png` in `dir`, by frame number (the digits, 1-based in CDnet).
pub fn numbered_pngs(dir: &Path, prefix: &str) -> Result<BTreeMap<usize, PathBuf>> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io("reading the folder", dir, e))?;
    let mut out = BTreeMap::new();
    for e in entries {
        let e = e.map_err(|e| Error::io("reading the folder", dir, e))?;
        let name = e.file_name().to_string_lossy().into_owned();
        let lower = name.to_ascii_lowercase();
        let Some(stem) = lower
            .strip_suffix(".png")
            .and_then(|s| s.strip_prefix(prefix))
        else {
            continue;
        };
        if let Ok(n) = stem.parse::<usize>() {
            if !stem.is_empty() && stem.bytes().all(|b| b.is_ascii_digit()) {
                out.insert(n, e.path());
            }
        }
    }
    Ok(out)
}

/// CDnet's `temporalROI.txt` (two frame numbers, the scored range), if `path` exists.
pub fn read_temporal_roi(path: &Path) -> Result<Option<FrameRange>> {
    if !path.is_file() {
        return Ok(None);
    }
    let text = crate::files::read_text(path)?;
    let nums: Vec<&str> = text.split_whitespace().collect();
    let bad = |message: String| Error::Parse {
        path: path.to_path_buf(),
        line: 1,
        message,
    };
    if nums.len() != 2 {
        return Err(bad(format!(
            "expected two frame numbers (first last), found {} values",
            nums.len()
        )));
    }
    let parse = |k: usize| {
        nums[k].parse::<usize>().map_err(|_| {
            bad(format!(
                "value {}: '{}' is not a frame number",
                k + 1,
                nums[k]
            ))
        })
    };
    let (a, b) = (parse(0)?, parse(1)?);
    FrameRange::new(a, b)
        .map(Some)
        .map_err(|e| bad(e.to_string()))
}

/// `temporalROI.txt` beside a CDnet `groundtruth/` folder (the scored frames), if present.
pub fn temporal_roi_of(gt_dir: &Path) -> Result<Option<FrameRange>> {
    match gt_dir.parent() {
        Some(p) => read_temporal_roi(&p.join("temporalROI.txt")),
        None => Ok(None),
    }
}

/// `ROI.bmp` beside a CDnet `groundtruth/` folder, when there is one.
pub fn roi_path_of(gt_dir: &Path) -> Option<PathBuf> {
    gt_dir
        .parent()
        .map(|p| p.join("ROI.bmp"))
        .filter(|p| p.is_file())
}

/// The label image of frame `frame` (1-based) in a CDnet `groundtruth/` folder.
pub fn label_path(gt_dir: &Path, frame: usize) -> PathBuf {
    gt_dir.join(format!("gt{frame:06}.png"))
}

/// The `groundtruth/` folder of a clip that is a CDnet `input/` folder.
pub fn truth_dir_of_input(clip_path: &Path) -> Option<PathBuf> {
    if !clip_path.is_dir() {
        return None;
    }
    let dir = clip_path.parent()?.join("groundtruth");
    dir.is_dir().then_some(dir)
}

/// CDnet ground truth for pixel scores: the label images of the scored frames and the ROI.
#[derive(Debug, Clone)]
pub struct CdnetTruth {
    /// (0-based frame index, labels 0/50/85/170/255 per pixel).
    pub frames: Vec<(usize, Vec<u8>)>,
    pub roi: Option<Vec<u8>>,
}

impl CdnetTruth {
    /// Reads a CDnet `groundtruth/` folder: the frames of `temporalROI.txt` (beside the folder;
    /// all frames when absent) up to `frame_count`, and `ROI.bmp` when present.
    pub fn read(dir: &Path, frame_count: usize) -> Result<Self> {
        let (first, last) = match temporal_roi_of(dir)? {
            Some(r) => (r.first, r.last),
            None => (1, frame_count),
        };
        let mut frames = Vec::new();
        for f in first..=last.min(frame_count) {
            let p = label_path(dir, f);
            if p.is_file() {
                frames.push((f - 1, read_gray(&p)?.data));
            }
        }
        if frames.is_empty() {
            return Err(Error::Source {
                path: dir.into(),
                reason: format!("no ground-truth masks for frames {first}..{last}"),
            });
        }
        let roi = roi_path_of(dir).map(|p| read_gray(&p)).transpose()?;
        Ok(Self {
            frames,
            roi: roi.map(|r| r.data),
        })
    }
}

/// The frames of a CDnet folder to use: `requested`, else `temporalROI.txt` beside the folder,
/// clipped to the files present, else all files present.
pub fn frames_to_use(
    dir: &Path,
    files: &BTreeMap<usize, PathBuf>,
    requested: Option<FrameRange>,
) -> Result<FrameRange> {
    let (Some(&lo), Some(&hi)) = (files.keys().next(), files.keys().next_back()) else {
        return Err(Error::Source {
            path: dir.into(),
            reason: "no numbered PNG files (gt000001.png …) in this folder".into(),
        });
    };
    if let Some(r) = requested {
        return Ok(r);
    }
    let troi = temporal_roi_of(dir)?;
    match troi {
        Some(t) if t.first <= hi => Ok(FrameRange {
            first: t.first.max(lo),
            last: t.last.min(hi),
        }),
        _ => Ok(FrameRange {
            first: lo,
            last: hi,
        }),
    }
}

/// The boxes of the 255-labelled components of one CDnet label image.
pub fn boxes_of_labels(img: &GrayImage, min_area: u32) -> Result<Vec<BBox>> {
    let mask = Mask {
        width: img.width,
        height: img.height,
        data: img
            .data
            .iter()
            .map(|&v| if v == 255 { 255 } else { 0 })
            .collect(),
    };
    let (_, blobs) = components(&mask, min_area)?;
    Ok(blobs.into_iter().map(|b| b.bbox).collect())
}

/// Links per-frame boxes into objects (see the module docs). `frames` is in frame order.
pub fn link_boxes(frames: &[(usize, Vec<BBox>)], label: Label, link_iou: f64) -> Vec<GtObject> {
    let mut objects: Vec<GtObject> = Vec::new();
    // Objects with a box in the previous frame: (object index, box).
    let mut prev: Vec<(usize, BBox)> = Vec::new();
    let mut prev_frame = None;
    for (frame, boxes) in frames {
        if prev_frame.map(|p: usize| p + 1) != Some(*frame) {
            prev.clear();
        }
        let pairs = crate::pipeline::tracker::assign(prev.len(), boxes.len(), |i, j| {
            let iou = prev[i].1.iou(&boxes[j]);
            (iou >= link_iou).then_some(1.0 - iou)
        });
        let mut owner: Vec<Option<usize>> = vec![None; boxes.len()];
        for (i, j) in pairs {
            owner[j] = Some(prev[i].0);
        }
        let mut next = Vec::with_capacity(boxes.len());
        for (j, b) in boxes.iter().enumerate() {
            let oi = owner[j].unwrap_or_else(|| {
                objects.push(GtObject::new(objects.len() as u32 + 1, label));
                objects.len() - 1
            });
            objects[oi].boxes.push(GtBox::keyframe(*frame, *b));
            next.push((oi, *b));
        }
        prev = next;
        prev_frame = Some(*frame);
    }
    objects
}

/// Reads a CDnet ground-truth folder (`gt000001.png …`) as derived boxes.
pub fn read(dir: &Path, opts: &CdnetOptions) -> Result<GroundTruth> {
    let files = numbered_pngs(dir, "gt")?;
    let range = frames_to_use(dir, &files, opts.frames)?;
    let mut per_frame = Vec::with_capacity(range.len());
    let mut size = None;
    for f in range.frames() {
        let path = files.get(&f).ok_or_else(|| Error::Source {
            path: dir.join(format!("gt{f:06}.png")),
            reason: format!("frame {f} of the range {range} is missing"),
        })?;
        let img = read_gray(path)?;
        match size {
            None => size = Some((img.width, img.height)),
            Some(s) if s != (img.width, img.height) => {
                return Err(Error::Invalid(format!(
                    "{} is {}x{}, the earlier masks are {}x{}",
                    path.display(),
                    img.width,
                    img.height,
                    s.0,
                    s.1
                )))
            }
            Some(_) => {}
        }
        per_frame.push((f, boxes_of_labels(&img, opts.min_area)?));
    }
    let (w, h) = size.unwrap_or((0, 0));
    let video = dir
        .parent()
        .map(super::model::file_name_of)
        .unwrap_or_else(|| super::model::file_name_of(dir));
    let frame_count = files.keys().next_back().copied().unwrap_or(range.last);
    Ok(GroundTruth {
        clip: Some(ClipInfo { file_name: video.clone(), frame_count, width: w as u32, height: h as u32 }),
        annotated: Some(range),
        provenance: Some(format!(
            "derived from CDnet ground-truth masks ({video}/{}): boxes of the 8-connected components of label 255 with at least {} pixels, frames {}..{}, ids linked between consecutive frames by IoU >= {}; class {} for all",
            super::model::file_name_of(dir),
            opts.min_area,
            range.first,
            range.last,
            opts.link_iou,
            opts.label.name()
        )),
        objects: link_boxes(&per_frame, opts.label, opts.link_iou),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linking_keeps_ids_across_frames() {
        let a = BBox::new(0.0, 0.0, 10.0, 10.0);
        let b = BBox::new(50.0, 0.0, 10.0, 10.0);
        let frames = vec![
            (1, vec![a, b]),
            (2, vec![BBox { x: 52.0, ..b }, BBox { x: 1.0, ..a }]),
            // A gap: frame 4 does not continue frame 2.
            (4, vec![BBox { x: 1.0, ..a }]),
        ];
        let objs = link_boxes(&frames, Label::Car, 0.3);
        assert_eq!(objs.len(), 3, "{objs:#?}");
        assert_eq!(objs[0].boxes.len(), 2);
        assert_eq!(objs[0].boxes[1].bbox.x, 1.0);
        assert_eq!(objs[1].boxes[1].bbox.x, 52.0);
        assert_eq!(objs[2].boxes[0].frame, 4);
    }
}
