//! Evaluation: matching, the A–L table, CLEAR-MOT and identity scores, CDnet pixel scores.
//!
//! [`evaluate`] scores predictions against ground truth over a window of frames:
//! - every frame is matched ([`matching`]) class-agnostically, and the paper's A–L columns
//!   ([`Columns`]) are counted from that matching: A, D, G — detections of car, bike,
//!   pedestrian matched to an object of the same class; B, E, H — detections of that class
//!   matched to an object of another class or to nothing; C, F, I — ground-truth objects of the
//!   class; J — all detections (those dropped on ignore regions excluded); K — all ground-truth
//!   objects (ignore regions excluded); L = A + D + G; and TP, FP, FN;
//! - CLEAR MOT and identity scores ([`clear`]) and HOTA ([`hota`]) overall (class-agnostic)
//!   and per class (the detections of the class against the objects of the class, ignore
//!   regions shared).
//!
//! - identity purity ([`purity`]): the real objects each predicted object was matched to.
//!
//! [`masks`] scores foreground masks against CDnet ground truth ([`pixel`]).

pub mod assign;
pub mod benchmark;
pub mod clear;
mod columns;
pub mod counts;
pub mod detection;
pub mod hota;
pub mod masks;
pub mod matching;
pub mod pixel;
pub mod purity;
pub mod report;
pub mod summary;

pub use clear::ClearMetrics;
pub use columns::{Columns, COLUMN_NAMES};
pub use hota::Hota;
pub use matching::Continuity;
pub use report::{Report, ReportFormat};
pub use summary::Summary;

use crate::class::Class;
use crate::geometry::BBox;
use crate::ground_truth::{FrameRange, GroundTruth, Predictions};
use crate::{Error, Result};
use matching::{Frame, GtItem, PredItem};
use std::collections::HashMap;

/// How to evaluate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvalOptions {
    /// A match needs IoU ≥ this (default 0.5).
    pub iou_threshold: f64,
    pub continuity: Continuity,
    /// The frames to score (default: the ground truth's annotated frames, else its box range).
    pub window: Option<FrameRange>,
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self {
            iou_threshold: 0.5,
            continuity: Continuity::PreviousFrame,
            window: None,
        }
    }
}

/// The A–L columns of one matched frame.
pub fn frame_columns(frame: &Frame, outcome: &clear::FrameOutcome) -> Columns<u64> {
    let mut c = Columns::<u64>::default();
    let mut matched_gt: Vec<Option<usize>> = vec![None; frame.pred.len()];
    for p in &outcome.pairs {
        matched_gt[p.pred] = Some(p.gt);
    }
    for (j, p) in frame.pred.iter().enumerate() {
        if outcome.ignored.get(j).copied().unwrap_or(false) {
            continue;
        }
        c.j += 1;
        let Some(class) = p.class else { continue };
        let right = matched_gt[j].is_some_and(|g| frame.gt[g].class == Some(class));
        let (hit, miss) = match class {
            Class::Car => (&mut c.a, &mut c.b),
            Class::Bike => (&mut c.d, &mut c.e),
            Class::Pedestrian => (&mut c.g, &mut c.h),
        };
        if right {
            *hit += 1;
        } else {
            *miss += 1;
        }
    }
    for g in &frame.gt {
        c.k += 1;
        match g.class {
            Some(Class::Car) => c.c += 1,
            Some(Class::Bike) => c.f += 1,
            Some(Class::Pedestrian) => c.i += 1,
            None => {}
        }
    }
    c.l = c.a + c.d + c.g;
    c.tp = outcome.pairs.len() as u64;
    c.fp = c.j - c.tp;
    c.fn_ = c.k - c.tp;
    c
}

/// Builds the per-frame inputs of the window: real boxes, ignore regions and predictions,
/// each sorted by id (so results do not depend on the order of lines in the files).
/// At most this many frames are scored at once (each is a row of the A–L table): a window
/// beyond it is refused rather than allocated (a stray frame number like 4294967295 in a file
/// would otherwise ask for hundreds of gigabytes). Each frame of the window costs about 0.5 kB
/// even without boxes, so a window at the limit (11 hours at 25 fps) peaks near 0.6 GB and
/// fits the 2 GB address space `tests/all/memory_limits.rs` runs the binary in (10,000,000 did
/// not: 5 GB, an abort on allocation).
pub const MAX_WINDOW_FRAMES: usize = 1_000_000;

pub fn build_frames(
    gt: &GroundTruth,
    pred: &Predictions,
    window: FrameRange,
) -> Result<Vec<Frame>> {
    if window.len() > MAX_WINDOW_FRAMES || window.last == usize::MAX {
        let data = gt
            .objects
            .iter()
            .flat_map(|o| o.boxes.iter().map(|b| b.frame))
            .chain(pred.detections.iter().map(|d| d.frame));
        let (lo, hi) = data.fold((usize::MAX, 0), |(a, b), f| (a.min(f), b.max(f)));
        let held = if lo <= hi {
            format!("the files hold frames {lo}..{hi}")
        } else {
            "the files hold no box".to_string()
        };
        return Err(Error::Invalid(format!(
            "frame window {window} has {} frames; at most {MAX_WINDOW_FRAMES} are scored at once ({held}); give --frames A..B",
            window.last.saturating_sub(window.first).saturating_add(1)
        )));
    }
    let mut frames: Vec<Frame> = window
        .frames()
        .map(|f| Frame {
            frame: f,
            ..Default::default()
        })
        .collect();
    let at = |f: usize| f.checked_sub(window.first).filter(|&i| i < frames.len());
    let mut index: HashMap<usize, usize> = HashMap::new();
    for f in window.frames() {
        if let Some(i) = at(f) {
            index.insert(f, i);
        }
    }
    for o in &gt.objects {
        for b in &o.boxes {
            let Some(&i) = index.get(&b.frame) else {
                continue;
            };
            if o.is_ignore(b) {
                frames[i].ignore.push(b.bbox);
            } else {
                frames[i].gt.push(GtItem {
                    id: o.id,
                    class: o.label.class(),
                    bbox: b.bbox,
                });
            }
        }
    }
    for d in &pred.detections {
        if let Some(&i) = index.get(&d.frame) {
            frames[i].pred.push(PredItem {
                id: d.id,
                class: d.class,
                bbox: d.bbox,
            });
        }
    }
    for f in &mut frames {
        f.gt.sort_by_key(|g| g.id);
        f.pred.sort_by_key(|p| p.id);
    }
    Ok(frames)
}

/// The frames of one class: its objects, all ignore regions, and its predictions.
fn class_frames(frames: &[Frame], class: Class) -> Vec<Frame> {
    frames
        .iter()
        .map(|f| Frame {
            frame: f.frame,
            gt: f
                .gt
                .iter()
                .copied()
                .filter(|g| g.class == Some(class))
                .collect(),
            ignore: f.ignore.clone(),
            pred: f
                .pred
                .iter()
                .copied()
                .filter(|p| p.class == Some(class))
                .collect(),
        })
        .collect()
}

/// Scores `pred` against `gt` (see the module docs).
pub fn evaluate(gt: &GroundTruth, pred: &Predictions, opts: &EvalOptions) -> Result<Report> {
    if !(opts.iou_threshold > 0.0 && opts.iou_threshold <= 1.0) {
        return Err(Error::Invalid(format!(
            "the IoU threshold must be in (0, 1], got {}",
            opts.iou_threshold
        )));
    }
    if let (Some(a), Some(b)) = (&gt.clip, &pred.clip) {
        a.check_same(b)?;
    }
    if let (Some(c), Some(last)) = (&gt.clip, pred.last_frame()) {
        if last > c.frame_count {
            return Err(Error::Invalid(format!(
                "the predictions reach frame {last}, but the ground truth's clip {} has {} frames: they belong to another clip",
                c.file_name, c.frame_count
            )));
        }
    }
    let window = match opts.window.or_else(|| gt.default_window()) {
        Some(w) => w,
        None => {
            return Err(Error::Invalid("the ground truth has no boxes and no annotated frames: give the frames to score (--frames A..B)".into()))
        }
    };
    if window.first == 0 || window.first > window.last {
        return Err(Error::Invalid(format!(
            "frame window {window}: frames are 1-based and the first must not be after the last"
        )));
    }
    if let Some(c) = &gt.clip {
        if window.last > c.frame_count {
            return Err(Error::Invalid(format!(
                "frame window {window} is outside the clip {}: it has frames 1..{}",
                c.file_name, c.frame_count
            )));
        }
    }
    let frames = build_frames(gt, pred, window)?;
    let (outcomes, overall) = clear::evaluate_frames(&frames, opts.iou_threshold, opts.continuity);
    let per_frame: Vec<report::FrameRow> = frames
        .iter()
        .zip(&outcomes)
        .map(|(f, o)| report::FrameRow {
            frame: f.frame,
            columns: frame_columns(f, o),
        })
        .collect();
    let mut total = [0u64; 15];
    for r in &per_frame {
        for (t, v) in total.iter_mut().zip(r.columns.values()) {
            *t += v;
        }
    }
    let n = per_frame.len() as f64;
    let mean = Columns::from_values(total.map(|t| t as f64 / n));
    let ignored: Vec<Vec<bool>> = outcomes.iter().map(|o| o.ignored.clone()).collect();
    let hota = hota::evaluate(&frames, &ignored);
    let mut per_class = std::collections::BTreeMap::new();
    let mut per_class_hota = std::collections::BTreeMap::new();
    for c in Class::ALL {
        let cf = class_frames(&frames, c);
        let (co, cm) = clear::evaluate_frames(&cf, opts.iou_threshold, opts.continuity);
        let ci: Vec<Vec<bool>> = co.into_iter().map(|o| o.ignored).collect();
        per_class.insert(c.name().to_string(), cm);
        per_class_hota.insert(c.name().to_string(), hota::evaluate(&cf, &ci));
    }
    let columns: Vec<Columns<u64>> = per_frame.iter().map(|r| r.columns).collect();
    let detection = detection::scores(
        &columns,
        &frames,
        &prediction_scores(pred, &frames),
        opts.iou_threshold,
    );
    Ok(Report {
        window: report::Window {
            first: window.first,
            last: window.last,
            frames: window.len(),
        },
        iou_threshold: opts.iou_threshold,
        continuity: opts.continuity,
        per_frame,
        total: Columns::from_values(total),
        mean,
        clear: overall,
        hota,
        per_class,
        per_class_hota,
        counts: counts::count_objects(gt, pred, window),
        detection,
        purity: purity::purity(&frames, &outcomes),
    })
}

/// The confidence of every prediction of `frames`, in their order.
fn prediction_scores(pred: &Predictions, frames: &[Frame]) -> Vec<Vec<f64>> {
    let conf: HashMap<(usize, u32), f64> = pred
        .detections
        .iter()
        .map(|d| ((d.frame, d.id), d.conf))
        .collect();
    frames
        .iter()
        .map(|f| {
            f.pred
                .iter()
                .map(|p| conf.get(&(f.frame, p.id)).copied().unwrap_or(1.0))
                .collect()
        })
        .collect()
}

/// What went wrong in one frame, for a reviewer to look at (the boxes to highlight).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameIssues {
    /// 1-based frame.
    pub frame: usize,
    /// Kept predictions matched to no object: (prediction id, box).
    pub false_positives: Vec<(u32, BBox)>,
    /// Objects matched to no prediction: (ground-truth id, box).
    pub misses: Vec<(u32, BBox)>,
    /// Matches whose classes differ: (ground-truth id, prediction id, prediction's box).
    pub wrong_class: Vec<(u32, u32, BBox)>,
    /// Matches to another prediction id than the object's last match (an ID switch):
    /// (ground-truth id, new prediction id, prediction's box).
    pub id_switches: Vec<(u32, u32, BBox)>,
}

impl FrameIssues {
    pub fn is_empty(&self) -> bool {
        self.false_positives.is_empty()
            && self.misses.is_empty()
            && self.wrong_class.is_empty()
            && self.id_switches.is_empty()
    }
}

/// The per-frame issues of the window (the same matching as [`evaluate`], so the counts agree
/// with its FP, FN and IDSW): one entry per frame of the window.
pub fn frame_issues(
    gt: &GroundTruth,
    pred: &Predictions,
    opts: &EvalOptions,
) -> Result<Vec<FrameIssues>> {
    let Some(window) = opts.window.or_else(|| gt.default_window()) else {
        return Ok(Vec::new());
    };
    if window.first == 0 || window.first > window.last {
        return Err(Error::Invalid(format!(
            "frame window {window}: frames are 1-based and the first must not be after the last"
        )));
    }
    let frames = build_frames(gt, pred, window)?;
    let (outcomes, _) = clear::evaluate_frames(&frames, opts.iou_threshold, opts.continuity);
    let mut last_match: HashMap<u32, u32> = HashMap::new();
    let mut out = Vec::with_capacity(frames.len());
    for (f, o) in frames.iter().zip(&outcomes) {
        let mut issues = FrameIssues {
            frame: f.frame,
            ..Default::default()
        };
        let mut gt_matched = vec![false; f.gt.len()];
        let mut pred_matched = vec![false; f.pred.len()];
        for p in &o.pairs {
            gt_matched[p.gt] = true;
            pred_matched[p.pred] = true;
            let (g, h) = (&f.gt[p.gt], &f.pred[p.pred]);
            if let (Some(a), Some(b)) = (g.class, h.class) {
                if a != b {
                    issues.wrong_class.push((g.id, h.id, h.bbox));
                }
            }
            if last_match.get(&g.id).is_some_and(|&prev| prev != h.id) {
                issues.id_switches.push((g.id, h.id, h.bbox));
            }
            last_match.insert(g.id, h.id);
        }
        for (j, p) in f.pred.iter().enumerate() {
            if !pred_matched[j] && !o.ignored[j] {
                issues.false_positives.push((p.id, p.bbox));
            }
        }
        for (i, g) in f.gt.iter().enumerate() {
            if !gt_matched[i] {
                issues.misses.push((g.id, g.bbox));
            }
        }
        out.push(issues);
    }
    Ok(out)
}
