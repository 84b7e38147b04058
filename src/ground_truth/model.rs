//! The ground-truth model: objects with boxes per frame, their labels, the clip it was made
//! for, frame ranges; and the formats a file may be in.

use crate::class::Class;
use crate::geometry::BBox;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What a ground-truth object is: one of the method's classes, or a region to ignore.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Label {
    Car,
    Bike,
    Pedestrian,
    /// A region where detections are neither true nor false positives (MOT `consider = 0`,
    /// distractors, static people, reflections…).
    Ignore,
}

impl Label {
    /// The class, or `None` for [`Label::Ignore`].
    pub fn class(self) -> Option<Class> {
        match self {
            Label::Car => Some(Class::Car),
            Label::Bike => Some(Class::Bike),
            Label::Pedestrian => Some(Class::Pedestrian),
            Label::Ignore => None,
        }
    }

    /// The lower-case name used in files (`car`, `bike`, `pedestrian`, `ignore`).
    pub fn name(self) -> &'static str {
        match self.class() {
            Some(c) => c.name(),
            None => "ignore",
        }
    }

    /// Parses a class name (see [`Class::from_name`]) or `ignore` (also `dontcare`, `distractor`).
    pub fn from_name(name: &str) -> Option<Label> {
        match name.trim().to_ascii_lowercase().as_str() {
            "ignore" | "dontcare" | "don't care" | "distractor" => Some(Label::Ignore),
            other => Class::from_name(other).map(Label::from),
        }
    }
}

impl From<Class> for Label {
    fn from(c: Class) -> Self {
        match c {
            Class::Car => Label::Car,
            Class::Bike => Label::Bike,
            Class::Pedestrian => Label::Pedestrian,
        }
    }
}

/// How a box came to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoxKind {
    /// Placed by a person or read from a file that lists it explicitly.
    #[default]
    Keyframe,
    /// Computed by linear interpolation between two keyframes.
    Interpolated,
}

/// One box of an object in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GtBox {
    /// 1-based frame number.
    pub frame: usize,
    pub bbox: BBox,
    pub kind: BoxKind,
    /// `false` for MOT `consider = 0`: this box is an ignore region in this frame.
    pub consider: bool,
    /// CVAT's `occluded` flag (kept for round trips; not used in scoring).
    pub occluded: bool,
    /// MOT16 visibility ratio, when the source had one.
    pub visibility: Option<f64>,
    /// Placed by the pipeline (a promoted draft) or by following, and not checked by a person
    /// since: a correction of the object spreads to these boxes (see
    /// [`crate::labelling::Editor::set_box`]). Kept in the project's JSON only.
    pub estimate: bool,
}

impl GtBox {
    /// A considered, unoccluded keyframe box.
    pub fn keyframe(frame: usize, bbox: BBox) -> Self {
        Self {
            frame,
            bbox,
            kind: BoxKind::Keyframe,
            consider: true,
            occluded: false,
            visibility: None,
            estimate: false,
        }
    }
}

/// A labelled object: an id, a label and its boxes, sorted by frame, at most one per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct GtObject {
    pub id: u32,
    pub label: Label,
    /// The MOTChallenge class id the object was imported with, when it does not follow from the
    /// label (for example 7 "static person", imported as [`Label::Ignore`]); kept for round trips.
    pub mot_class: Option<u32>,
    /// Promoted from the pipeline's results and not yet checked by a person (the labelling UI
    /// draws drafts differently; editing or accepting an object clears it). Drafts count as
    /// ground truth in evaluation.
    pub draft: bool,
    pub boxes: Vec<GtBox>,
}

impl GtObject {
    pub fn new(id: u32, label: Label) -> Self {
        Self {
            id,
            label,
            mot_class: None,
            draft: false,
            boxes: Vec::new(),
        }
    }

    /// The box in `frame`, if any.
    pub fn box_at(&self, frame: usize) -> Option<&GtBox> {
        self.boxes
            .binary_search_by_key(&frame, |b| b.frame)
            .ok()
            .map(|i| &self.boxes[i])
    }

    /// The frames of the object's keyframes, in order.
    pub fn keyframe_frames(&self) -> impl DoubleEndedIterator<Item = usize> + '_ {
        self.boxes
            .iter()
            .filter(|b| b.kind == BoxKind::Keyframe)
            .map(|b| b.frame)
    }

    /// Whether a box in `frame` is an ignore region (the object is `ignore` or the box has
    /// `consider = false`).
    pub fn is_ignore(&self, b: &GtBox) -> bool {
        self.label == Label::Ignore || !b.consider
    }

    /// Replaces the boxes between consecutive keyframes by linear interpolation: every frame
    /// strictly between two keyframes gets an [`BoxKind::Interpolated`] box; earlier interpolated
    /// boxes are recomputed. Keyframes are left as they are; nothing is added outside them.
    pub fn fill_interpolated(&mut self) {
        let keys: Vec<GtBox> = self
            .boxes
            .iter()
            .copied()
            .filter(|b| b.kind == BoxKind::Keyframe)
            .collect();
        let mut out = Vec::with_capacity(self.boxes.len());
        for (i, k) in keys.iter().enumerate() {
            out.push(*k);
            if let Some(next) = keys.get(i + 1) {
                let gap = next.frame - k.frame;
                for f in k.frame + 1..next.frame {
                    let t = (f - k.frame) as f64 / gap as f64;
                    let lerp = |a: f64, b: f64| a + (b - a) * t;
                    let bbox = BBox::new(
                        lerp(k.bbox.x, next.bbox.x),
                        lerp(k.bbox.y, next.bbox.y),
                        lerp(k.bbox.w, next.bbox.w),
                        lerp(k.bbox.h, next.bbox.h),
                    );
                    out.push(GtBox {
                        frame: f,
                        bbox,
                        kind: BoxKind::Interpolated,
                        ..*k
                    });
                }
            }
        }
        self.boxes = out;
    }
}

/// The clip a ground-truth file belongs to.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClipInfo {
    /// The clip's file name (no folder), e.g. `highway.mp4`.
    pub file_name: String,
    pub frame_count: usize,
    pub width: u32,
    pub height: u32,
}

impl ClipInfo {
    /// The identity of a video file or image folder, read with [`crate::video::open`].
    pub fn of_source(path: &Path) -> Result<Self> {
        let source = crate::video::open(path)?;
        let info = source.info();
        Ok(Self {
            file_name: file_name_of(path),
            frame_count: info.frame_count,
            width: info.width as u32,
            height: info.height as u32,
        })
    }

    /// Refuses `other` when it names a different clip (file name, frame count or size).
    pub fn check_same(&self, other: &ClipInfo) -> Result<()> {
        if self != other {
            return Err(Error::Invalid(format!(
                "the files belong to different clips: {} ({} frames, {}x{}) and {} ({} frames, {}x{})",
                self.file_name,
                self.frame_count,
                self.width,
                self.height,
                other.file_name,
                other.frame_count,
                other.width,
                other.height
            )));
        }
        Ok(())
    }
}

impl GroundTruth {
    /// Refuses this ground truth for `clip` when it names another clip (file name, frame count
    /// or size differ) or has boxes in frames beyond the clip's end.
    pub fn check_fits(&self, clip: &ClipInfo) -> Result<()> {
        if let Some(c) = &self.clip {
            c.check_same(clip)?;
        }
        if let Some(r) = self.box_range() {
            if r.last > clip.frame_count {
                let (o, b) = self
                    .objects
                    .iter()
                    .flat_map(|o| o.boxes.iter().map(move |b| (o, b)))
                    .find(|(_, b)| b.frame > clip.frame_count)
                    .map(|(o, b)| (o.id, b.frame))
                    .unwrap_or((0, r.last));
                return Err(Error::Invalid(format!(
                    "object {o} has a box in frame {b}, beyond the end of the clip {} ({} frames): the ground truth belongs to another clip",
                    clip.file_name, clip.frame_count
                )));
            }
        }
        Ok(())
    }
}

/// The last component of a path, as text.
pub(crate) fn file_name_of(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// An inclusive range of 1-based frame numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct FrameRange {
    pub first: usize,
    pub last: usize,
}

impl FrameRange {
    /// A range; `first` must be at least 1 and not after `last`.
    pub fn new(first: usize, last: usize) -> Result<Self> {
        if first == 0 || first > last {
            return Err(Error::Invalid(format!(
                "frame range {first}..{last}: frames are 1-based and the first must not be after the last"
            )));
        }
        Ok(Self { first, last })
    }

    /// Parses `A..B` (also `A-B`, `A:B`, or a single frame `A`).
    pub fn parse(text: &str) -> Result<Self> {
        let t = text.trim();
        let (a, b) = if let Some((a, b)) = t.split_once("..") {
            (a, b.strip_prefix('=').unwrap_or(b))
        } else if let Some((a, b)) = t.split_once(['-', ':']) {
            (a, b)
        } else {
            (t, t)
        };
        let num = |s: &str| {
            s.trim().parse::<usize>().map_err(|_| {
                Error::Invalid(format!(
                    "frame range '{text}': '{}' is not a frame number (expected A..B)",
                    s.trim()
                ))
            })
        };
        Self::new(num(a)?, num(b)?)
    }

    /// Number of frames in the range.
    pub fn len(&self) -> usize {
        // first ≤ last (checked at construction); at usize::MAX..usize::MAX this is 1, not 0
        // (found by fuzz/bodies.rs `frames`).
        self.last.saturating_sub(self.first).saturating_add(1)
    }

    /// Always false: a range holds at least one frame.
    pub fn is_empty(&self) -> bool {
        false
    }

    pub fn contains(&self, frame: usize) -> bool {
        frame >= self.first && frame <= self.last
    }

    /// The frames, in order.
    pub fn frames(&self) -> std::ops::RangeInclusive<usize> {
        self.first..=self.last
    }
}

impl std::fmt::Display for FrameRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}..{}", self.first, self.last)
    }
}

/// The ground truth of one clip.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GroundTruth {
    /// The clip it belongs to (required in the project's JSON files; unknown for MOT text).
    pub clip: Option<ClipInfo>,
    /// The frames that were labelled: a frame inside with no box truly has no object. When
    /// `None`, the frames from the first to the last box.
    pub annotated: Option<FrameRange>,
    /// Where the labels come from (free text; kept in the JSON file).
    pub provenance: Option<String>,
    pub objects: Vec<GtObject>,
}

impl GroundTruth {
    /// The frames from the first to the last box, if there is any box.
    pub fn box_range(&self) -> Option<FrameRange> {
        let first = self
            .objects
            .iter()
            .filter_map(|o| o.boxes.first())
            .map(|b| b.frame)
            .min()?;
        let last = self
            .objects
            .iter()
            .filter_map(|o| o.boxes.last())
            .map(|b| b.frame)
            .max()?;
        Some(FrameRange { first, last })
    }

    /// The frames to evaluate by default: [`GroundTruth::annotated`], else the box range.
    pub fn default_window(&self) -> Option<FrameRange> {
        self.annotated.or_else(|| self.box_range())
    }

    /// Number of boxes.
    pub fn box_count(&self) -> usize {
        self.objects.iter().map(|o| o.boxes.len()).sum()
    }

    /// This ground truth [`normalize`](Self::normalize)d, read from the file at `path`: a
    /// broken invariant is a parse error of that file (no line).
    pub fn normalized_from(mut self, path: &Path) -> Result<Self> {
        self.normalize().map_err(|e| Error::Parse {
            path: path.to_path_buf(),
            line: 0,
            message: e.to_string(),
        })?;
        Ok(self)
    }

    /// Sorts objects by id and boxes by frame, then checks the invariants: unique object ids,
    /// at most one box per object and frame, frames ≥ 1 (and within the clip when it is known),
    /// finite coordinates and sizes greater than zero.
    pub fn normalize(&mut self) -> Result<()> {
        self.objects.sort_by_key(|o| o.id);
        for w in self.objects.windows(2) {
            if w[0].id == w[1].id {
                return Err(Error::Invalid(format!(
                    "object id {} is used twice",
                    w[0].id
                )));
            }
        }
        for o in &mut self.objects {
            o.boxes.sort_by_key(|b| b.frame);
            for w in o.boxes.windows(2) {
                if w[0].frame == w[1].frame {
                    return Err(Error::Invalid(format!(
                        "object {} has two boxes in frame {}",
                        o.id, w[0].frame
                    )));
                }
            }
            for b in &o.boxes {
                check_box(o.id, b, self.clip.as_ref()).map_err(Error::Invalid)?;
            }
        }
        Ok(())
    }

    /// The boxes that count as detections when this ground truth is used as predictions:
    /// every considered box of every non-ignore object.
    pub fn to_predictions(&self) -> Predictions {
        let mut detections = Vec::new();
        for o in &self.objects {
            for b in &o.boxes {
                if !o.is_ignore(b) {
                    detections.push(Detection {
                        frame: b.frame,
                        id: o.id,
                        bbox: b.bbox,
                        class: o.label.class(),
                        conf: 1.0,
                    });
                }
            }
        }
        let mut p = Predictions {
            detections,
            clip: self.clip.clone(),
        };
        p.sort();
        p
    }
}

/// Checks one box; the message names the object, the frame and the field.
pub(crate) fn check_box(
    id: u32,
    b: &GtBox,
    clip: Option<&ClipInfo>,
) -> std::result::Result<(), String> {
    if b.frame == 0 {
        return Err(format!("object {id}: frame 0 (frames are 1-based)"));
    }
    if let Some(c) = clip {
        if b.frame > c.frame_count {
            return Err(format!(
                "object {id}: frame {} is beyond the clip {} ({} frames)",
                b.frame, c.file_name, c.frame_count
            ));
        }
    }
    for (name, v) in [
        ("x", b.bbox.x),
        ("y", b.bbox.y),
        ("w", b.bbox.w),
        ("h", b.bbox.h),
    ] {
        if !v.is_finite() {
            return Err(format!(
                "object {id}, frame {}: {name} is not a finite number",
                b.frame
            ));
        }
    }
    if b.bbox.w < 0.0 || b.bbox.h < 0.0 {
        return Err(format!(
            "object {id}, frame {}: negative width or height",
            b.frame
        ));
    }
    if b.bbox.w == 0.0 || b.bbox.h == 0.0 {
        return Err(format!(
            "object {id}, frame {}: zero width or height (an empty box)",
            b.frame
        ));
    }
    if let Some(v) = b.visibility {
        if !v.is_finite() {
            return Err(format!(
                "object {id}, frame {}: visibility is not a finite number",
                b.frame
            ));
        }
    }
    Ok(())
}

/// The file formats the library reads and writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// The project's JSON ([`json`]).
    Json,
    /// MOT16/17 ground truth, 9 columns.
    Mot16,
    /// MOT15 ground truth, 10 columns, no class (it comes from an option).
    Mot15,
    /// MOTChallenge results, 10 columns, `frame,id,l,t,w,h,conf,class,-1,-1` as `track` writes.
    MotResults,
    /// CVAT for video 1.1 XML.
    Cvat,
    /// A folder of CDnet ground-truth masks `gt000001.png …`.
    CdnetMasks,
    /// COCO detection JSON: boxes per image; identities only as CVAT's `track_id` attribute
    /// ([`super::coco`]).
    Coco,
    /// A MOTChallenge sequence folder: `gt/gt.txt` (MOT16/17) and `seqinfo.ini`
    /// ([`super::mot_seq`]).
    MotSeq,
    /// KITTI tracking labels, 0-based frames, type names ([`super::kitti`]).
    Kitti,
}

impl Format {
    /// Parses a format name: `json`, `mot16` (`mot17`), `mot15`, `results` (`mot-results`),
    /// `cvat`, `cdnet`, `coco`, `mot-seq`, `kitti`.
    pub fn from_name(name: &str) -> Option<Format> {
        Some(match name.trim().to_ascii_lowercase().as_str() {
            "json" => Format::Json,
            "mot16" | "mot17" | "mot" => Format::Mot16,
            "mot15" => Format::Mot15,
            "results" | "mot-results" | "tracks" => Format::MotResults,
            "cvat" | "xml" => Format::Cvat,
            "cdnet" | "masks" => Format::CdnetMasks,
            "coco" => Format::Coco,
            "mot-seq" | "mot_seq" | "motseq" => Format::MotSeq,
            "kitti" => Format::Kitti,
            _ => return None,
        })
    }

    /// The format as people call it: `CVAT for video 1.1 XML`, `MOT results (10 columns)`…
    pub fn display_name(self) -> &'static str {
        match self {
            Format::Json => "Trafficscope JSON",
            Format::Mot16 => "MOTChallenge ground truth (MOT16/17)",
            Format::Mot15 => "MOTChallenge 2015 ground truth (MOT15)",
            Format::MotResults => "MOT results (10 columns)",
            Format::Cvat => "CVAT for video 1.1 XML",
            Format::CdnetMasks => "CDnet ground-truth masks",
            Format::Coco => "COCO detection JSON",
            Format::MotSeq => "MOTChallenge sequence folder",
            Format::Kitti => "KITTI tracking labels",
        }
    }

    /// The format an output path implies by its extension (`.json`, `.xml`, `.txt` → MOT16).
    pub fn from_extension(path: &Path) -> Option<Format> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "json" => Some(Format::Json),
            "xml" => Some(Format::Cvat),
            "txt" | "csv" => Some(Format::Mot16),
            _ => None,
        }
    }
}

/// One detection of a tracker: a box of track `id` in `frame` (1-based).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    pub frame: usize,
    pub id: u32,
    pub bbox: BBox,
    /// The class the tracker recognised, when it says.
    pub class: Option<Class>,
    pub conf: f64,
}

/// A tracker's output over a clip.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Predictions {
    pub detections: Vec<Detection>,
    /// The clip, when the source names it.
    pub clip: Option<ClipInfo>,
}

impl Predictions {
    /// Sorts by frame, then id.
    pub fn sort(&mut self) {
        self.detections.sort_by_key(|d| (d.frame, d.id));
    }

    /// The last frame with a detection.
    pub fn last_frame(&self) -> Option<usize> {
        self.detections.iter().map(|d| d.frame).max()
    }
}
