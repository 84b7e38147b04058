//! Ground truth: the label model, its files, and import/export (MOTChallenge, CVAT, CDnet masks).
//!
//! The model is a list of [`GtObject`]s, each with an id, a [`Label`] (car, bike, pedestrian or
//! ignore) and one [`GtBox`] per frame it is visible in. Every box is either a keyframe (placed by
//! a person or an importer) or interpolated between keyframes. A [`GroundTruth`] names the clip it
//! belongs to ([`ClipInfo`]: file name, frame count, frame size) so that it cannot silently be
//! applied to another clip.
//!
//! Frame numbers (`frame`) are **1-based** here and in every file format except CVAT, whose
//! `frame` attribute is 0-based (converted on import and export).
//!
//! Files:
//! - [`json`]: the project's own versioned format (`"format": "trafficscope-ground-truth"`).
//! - [`mot`]: MOTChallenge ground truth (MOT16/17 9 columns, MOT15 10 columns) and results.
//! - [`cvat`]: CVAT for video 1.1 XML.
//! - [`cdnet`]: boxes derived from CDnet per-pixel masks (connected components of label 255).
//! - [`store`]: saving and loading a clip's label file so that no label is lost (atomic writes,
//!   a backup, damage and changes on disk detected).

pub mod cdnet;
pub mod cvat;
pub mod json;
pub mod mot;
pub mod store;

use crate::class::Class;
use crate::pipeline::blobs::BBox;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

pub use mot::{Detection, Predictions};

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
        (self.last + 1).saturating_sub(self.first)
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
}

impl Format {
    /// Parses a format name: `json`, `mot16` (`mot17`), `mot15`, `results` (`mot-results`),
    /// `cvat`, `cdnet`.
    pub fn from_name(name: &str) -> Option<Format> {
        Some(match name.trim().to_ascii_lowercase().as_str() {
            "json" => Format::Json,
            "mot16" | "mot17" | "mot" => Format::Mot16,
            "mot15" => Format::Mot15,
            "results" | "mot-results" | "tracks" => Format::MotResults,
            "cvat" | "xml" => Format::Cvat,
            "cdnet" | "masks" => Format::CdnetMasks,
            _ => return None,
        })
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

/// Recognises a file's format by its content: a folder is CDnet masks; `{` starts JSON; `<`
/// starts XML (CVAT); otherwise MOTChallenge text, whose first line's column count tells
/// MOT16 (9) from the 10-column layouts (returned as [`Format::MotResults`]; the caller decides
/// whether 10 columns are MOT15 ground truth).
pub fn detect_format(path: &Path) -> Result<Format> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io("reading", path, e))?;
    if meta.is_dir() {
        return Ok(Format::CdnetMasks);
    }
    let text = read_text(path)?;
    let start = text.trim_start_matches('\u{feff}').trim_start();
    if start.starts_with('{') {
        return Ok(Format::Json);
    }
    if start.starts_with('<') {
        return Ok(Format::Cvat);
    }
    mot::detect_columns(path, &text)
}

/// Reads a whole text file, with the path in the error.
pub(crate) fn read_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::io("reading", path, e))?;
    String::from_utf8(bytes).map_err(|e| {
        let upto = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = upto.iter().filter(|&&b| b == b'\n').count() + 1;
        Error::Parse {
            path: path.to_path_buf(),
            line,
            message: "the file is not UTF-8 text".into(),
        }
    })
}

/// Options for reading ground truth.
#[derive(Debug, Clone)]
pub struct ReadOptions {
    /// The class of every object in files that have none (MOT15, CDnet masks).
    pub class: Option<Class>,
    /// CDnet masks: the smallest component kept, in pixels.
    pub min_area: u32,
    /// CDnet masks: the frames to read (default: `temporalROI.txt` beside the folder, else all).
    pub frames: Option<FrameRange>,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            class: None,
            min_area: cdnet::DEFAULT_MIN_AREA,
            frames: None,
        }
    }
}

/// Reads ground truth in any supported format, recognised by content. An empty file is
/// refused (as predictions it would be a tracker that found nothing, which is allowed).
pub fn read_ground_truth(path: &Path, opts: &ReadOptions) -> Result<GroundTruth> {
    let format = detect_format(path)?;
    if format != Format::CdnetMasks && read_text(path)?.trim().is_empty() {
        return Err(Error::Parse {
            path: path.to_path_buf(),
            line: 1,
            message: "the file is empty: it holds no ground truth".into(),
        });
    }
    match format {
        Format::Json => json::read(path),
        Format::Cvat => cvat::read(path),
        Format::CdnetMasks => {
            let label = opts.class.map(Label::from).unwrap_or(Label::Car);
            cdnet::read(
                path,
                &cdnet::CdnetOptions {
                    label,
                    min_area: opts.min_area,
                    frames: opts.frames,
                    ..Default::default()
                },
            )
        }
        Format::Mot16 | Format::Mot15 | Format::MotResults => {
            mot::read_ground_truth(path, opts.class)
        }
    }
}

/// Reads predictions: MOTChallenge results (or any ground-truth format, every considered
/// non-ignore box becoming a detection).
pub fn read_predictions(path: &Path, opts: &ReadOptions) -> Result<Predictions> {
    match detect_format(path)? {
        Format::MotResults => mot::read_predictions(path),
        Format::Mot16 | Format::Mot15 => {
            Ok(mot::read_ground_truth(path, opts.class)?.to_predictions())
        }
        _ => Ok(read_ground_truth(path, opts)?.to_predictions()),
    }
}

/// Writes ground truth in `format` (CDnet masks cannot be written).
pub fn write_ground_truth(path: &Path, gt: &GroundTruth, format: Format) -> Result<()> {
    let text = match format {
        Format::Json => json::to_string(gt)?,
        Format::Cvat => cvat::to_string(gt)?,
        Format::Mot16 => mot::to_mot16(gt),
        Format::Mot15 => mot::to_mot15(gt),
        Format::MotResults => mot::to_results(gt),
        Format::CdnetMasks => {
            return Err(Error::Invalid(
                "CDnet masks can be read (masks → boxes) but not written".into(),
            ));
        }
    };
    crate::output::write_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_range_parses_and_refuses() {
        assert_eq!(
            FrameRange::parse("1..400").unwrap(),
            FrameRange {
                first: 1,
                last: 400
            }
        );
        assert_eq!(
            FrameRange::parse("470..=700").unwrap(),
            FrameRange {
                first: 470,
                last: 700
            }
        );
        assert_eq!(FrameRange::parse("7").unwrap().len(), 1);
        assert!(FrameRange::parse("0..5").is_err());
        assert!(FrameRange::parse("9..5").is_err());
        assert!(FrameRange::parse("a..5")
            .unwrap_err()
            .to_string()
            .contains("'a'"));
    }

    #[test]
    fn interpolation_between_keyframes() {
        let mut o = GtObject::new(1, Label::Car);
        o.boxes
            .push(GtBox::keyframe(1, BBox::new(0.0, 0.0, 10.0, 10.0)));
        o.boxes
            .push(GtBox::keyframe(5, BBox::new(40.0, 8.0, 10.0, 14.0)));
        o.fill_interpolated();
        assert_eq!(o.boxes.len(), 5);
        let b3 = o.box_at(3).unwrap();
        assert_eq!(b3.kind, BoxKind::Interpolated);
        assert_eq!(b3.bbox, BBox::new(20.0, 4.0, 10.0, 12.0));
        assert_eq!(o.box_at(5).unwrap().kind, BoxKind::Keyframe);
        // Moving a keyframe and filling again recomputes the interpolated boxes.
        o.boxes[4].bbox.x = 80.0;
        o.fill_interpolated();
        assert_eq!(o.box_at(3).unwrap().bbox.x, 40.0);
    }

    #[test]
    fn normalize_refuses_duplicates() {
        let mut gt = GroundTruth::default();
        let mut o = GtObject::new(1, Label::Car);
        o.boxes
            .push(GtBox::keyframe(2, BBox::new(0.0, 0.0, 1.0, 1.0)));
        o.boxes
            .push(GtBox::keyframe(2, BBox::new(0.0, 0.0, 1.0, 1.0)));
        gt.objects.push(o);
        assert!(gt
            .normalize()
            .unwrap_err()
            .to_string()
            .contains("two boxes in frame 2"));
    }
}
