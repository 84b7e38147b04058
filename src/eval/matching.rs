//! Per-frame matching of predictions to ground truth (TrackEval's CLEAR matching).
//!
//! 1. Ignore regions: one optimal assignment (Hungarian on IoU ≥ threshold) of the predictions
//!    to all ground-truth boxes, real and ignore; a prediction assigned to an ignore box is
//!    dropped — neither a true nor a false positive (TrackEval does this for distractor
//!    classes; here for every ignore box and every box with `consider = 0`).
//! 2. The remaining predictions are assigned to the real boxes, maximising
//!    `1000·[pair continues the preferred match] + IoU` over pairs with IoU ≥ threshold: a
//!    continuing pair always wins, then the total IoU decides.

use super::assign::max_score_assignment;
use crate::class::Class;
use crate::geometry::BBox;
use serde::Serialize;

/// A real ground-truth box in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GtItem {
    pub id: u32,
    pub class: Option<Class>,
    pub bbox: BBox,
}

/// A predicted box in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredItem {
    pub id: u32,
    pub class: Option<Class>,
    pub bbox: BBox,
}

/// Everything of one frame that matching needs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frame {
    /// 1-based frame number.
    pub frame: usize,
    pub gt: Vec<GtItem>,
    /// Ignore regions.
    pub ignore: Vec<BBox>,
    pub pred: Vec<PredItem>,
}

/// Which earlier match a frame's matching prefers to continue.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Continuity {
    /// The match of the previous frame only (TrackEval's CLEAR). The default.
    #[default]
    PreviousFrame,
    /// The last match of the object, however long ago (py-motmetrics' `MOTAccumulator`).
    LastMatch,
}

/// A matched pair: indices into [`Frame::gt`] and [`Frame::pred`], and their IoU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    pub gt: usize,
    pub pred: usize,
    pub iou: f64,
}

/// Whether an IoU passes the threshold (with TrackEval's tolerance of one machine epsilon).
pub fn passes(iou: f64, threshold: f64) -> bool {
    iou >= threshold - f64::EPSILON
}

/// For each prediction, whether it is dropped for matching an ignore region (step 1).
pub fn ignored_predictions(frame: &Frame, threshold: f64) -> Vec<bool> {
    let mut out = vec![false; frame.pred.len()];
    if frame.ignore.is_empty() || frame.pred.is_empty() {
        return out;
    }
    let n_real = frame.gt.len();
    let gt_box = |i: usize| {
        if i < n_real {
            frame.gt[i].bbox
        } else {
            frame.ignore[i - n_real]
        }
    };
    let score = |i: usize, j: usize| {
        let iou = gt_box(i).iou(&frame.pred[j].bbox);
        if passes(iou, threshold) {
            iou
        } else {
            0.0
        }
    };
    for (i, j) in max_score_assignment(n_real + frame.ignore.len(), frame.pred.len(), score) {
        if i >= n_real && score(i, j) > 0.0 {
            out[j] = true;
        }
    }
    out
}

/// Step 2: assigns the kept predictions (`keep[j]`) to the real boxes. `preferred(gt_id)` is
/// the prediction id the object's match should continue, if any.
pub fn match_frame(
    frame: &Frame,
    keep: &[bool],
    preferred: impl Fn(u32) -> Option<u32>,
    threshold: f64,
) -> Vec<Pair> {
    let score = |i: usize, j: usize| {
        if !keep.get(j).copied().unwrap_or(true) {
            return 0.0;
        }
        let (g, p) = (&frame.gt[i], &frame.pred[j]);
        let iou = g.bbox.iou(&p.bbox);
        if !passes(iou, threshold) {
            return 0.0;
        }
        let bonus = if preferred(g.id) == Some(p.id) {
            1000.0
        } else {
            0.0
        };
        bonus + iou
    };
    max_score_assignment(frame.gt.len(), frame.pred.len(), score)
        .into_iter()
        .filter(|&(i, j)| score(i, j) > 0.0)
        .map(|(i, j)| Pair {
            gt: i,
            pred: j,
            iou: frame.gt[i].bbox.iou(&frame.pred[j].bbox),
        })
        .collect()
}
