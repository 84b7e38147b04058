//! Reading and writing ground truth and predictions in any of the formats, recognised by
//! content.

use super::model::{Format, FrameRange, GroundTruth, Label, Predictions};
use super::{cdnet, classes, coco, cvat, json, kitti, mot, mot_seq, tracks};
use crate::class::Class;
use crate::files::read_text;
use crate::{Error, Result};
use std::path::Path;

/// Recognises a file's format by its content: a folder is a MOTChallenge sequence when it holds
/// `gt/gt.txt`, else CDnet masks; `{` starts JSON (COCO when it has `images` and
/// `annotations`); `<` starts XML (CVAT); 17 or 18 space-separated fields with a type name
/// third are KITTI tracking; otherwise MOTChallenge text, whose first line's column count tells
/// MOT16 (9) from the 10-column layouts (returned as [`Format::MotResults`]; the caller decides
/// whether 10 columns are MOT15 ground truth).
pub fn detect_format(path: &Path) -> Result<Format> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io("reading", path, e))?;
    if meta.is_dir() {
        if mot_seq::is_sequence(path) {
            return Ok(Format::MotSeq);
        }
        return Ok(Format::CdnetMasks);
    }
    let text = read_text(path)?;
    let start = text.trim_start_matches('\u{feff}').trim_start();
    if start.starts_with('{') {
        if super::coco::looks_like(start) {
            return Ok(Format::Coco);
        }
        return Ok(Format::Json);
    }
    if start.starts_with('<') {
        return Ok(Format::Cvat);
    }
    if kitti::looks_like(start) {
        return Ok(Format::Kitti);
    }
    mot::detect_columns(path, &text)
}

/// Options for reading ground truth.
#[derive(Debug, Clone)]
pub struct ReadOptions {
    /// The class of every object in files that have none (MOT15, CDnet masks), and of the
    /// lines of a results file that neither column 8 nor its `classes.csv` class.
    pub class: Option<Class>,
    /// CDnet masks: the smallest component kept, in pixels.
    pub min_area: u32,
    /// CDnet masks: the frames to read (default: `temporalROI.txt` beside the folder, else all).
    pub frames: Option<FrameRange>,
    /// CVAT: other label names → ours (default: truck, bus, van → car).
    pub label_map: super::label_map::LabelMap,
    /// COCO: the clip's image file names in frame order (an image folder's files), so that
    /// frame k is the clip's k-th image; default: the natural order of the COCO file's names.
    pub image_files: Option<Vec<String>>,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            class: None,
            min_area: cdnet::DEFAULT_MIN_AREA,
            frames: None,
            label_map: Default::default(),
            image_files: None,
        }
    }
}

/// Reads ground truth in any supported format, recognised by content. An empty file is
/// refused (as predictions it would be a tracker that found nothing, which is allowed).
pub fn read_ground_truth(path: &Path, opts: &ReadOptions) -> Result<GroundTruth> {
    let format = detect_format(path)?;
    if !matches!(format, Format::CdnetMasks | Format::MotSeq) && read_text(path)?.trim().is_empty()
    {
        return Err(Error::Parse {
            path: path.to_path_buf(),
            line: 1,
            message: "the file is empty: it holds no ground truth".into(),
        });
    }
    match format {
        Format::Json => json::read(path),
        Format::Cvat => Ok(cvat::read_with(path, &opts.label_map)?.0),
        Format::Coco => match &opts.image_files {
            Some(files) => coco::read_for_files(path, files),
            None => coco::read(path),
        },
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
        Format::MotResults if classes::sidecar_of(path).is_some() => {
            tracks::read_ground_truth(path, opts.class)
        }
        Format::Mot16 | Format::Mot15 | Format::MotResults => {
            mot::read_ground_truth(path, opts.class)
        }
        Format::MotSeq => mot_seq::read(path, opts.class),
        Format::Kitti => kitti::read_ground_truth(path),
    }
}

/// Reads predictions: MOTChallenge results (with their `classes.csv`), KITTI tracking results
/// (or any ground-truth format, every considered
/// non-ignore box becoming a detection).
pub fn read_predictions(path: &Path, opts: &ReadOptions) -> Result<Predictions> {
    if !path.is_dir() {
        let text = read_text(path)?;
        if super::kitti::looks_like(&text) {
            return super::kitti::parse_predictions(path, &text);
        }
    }
    match detect_format(path)? {
        Format::MotResults => mot::read_predictions(path),
        Format::Mot16 | Format::Mot15 => {
            Ok(mot::read_ground_truth(path, opts.class)?.to_predictions())
        }
        _ => Ok(read_ground_truth(path, opts)?.to_predictions()),
    }
}

/// Writes ground truth in `format` (CDnet masks cannot be written): one file at `path`, and
/// for results its `classes.csv` beside it ([`tracks::write`]). A MOTChallenge sequence folder
/// needs its `seqinfo.ini` values: [`mot_seq::write`]. COCO images are named by frame here
/// ([`coco::to_string`] takes the names).
pub fn write_ground_truth(path: &Path, gt: &GroundTruth, format: Format) -> Result<()> {
    let text = match format {
        Format::Json => json::to_string(gt)?,
        Format::Cvat => cvat::to_string(gt)?,
        Format::Mot16 => mot::to_mot16(gt),
        Format::Mot15 => mot::to_mot15(gt),
        Format::MotResults => return tracks::write(path, gt).map(|_| ()),
        Format::Coco => coco::to_string(gt, None)?,
        Format::Kitti => kitti::to_string(gt),
        Format::MotSeq => {
            return Err(Error::Invalid(
                "a MOTChallenge sequence folder needs the clip's name, frame rate, length and size for its seqinfo.ini".into(),
            ));
        }
        Format::CdnetMasks => {
            return Err(Error::Invalid(
                "CDnet masks can be read (masks → boxes) but not written".into(),
            ));
        }
    };
    crate::analysis::output::write_atomic(path, text.as_bytes())
}
