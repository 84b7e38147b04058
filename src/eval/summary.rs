//! The headline scores of one set of predictions against ground truth: what the A/B panel and
//! `sweep` show for each run (one definition, so both always agree).

use super::{evaluate, EvalOptions};
use crate::ground_truth::{GroundTruth, Predictions};
use crate::Result;

/// MOTA, IDF1, HOTA, TP/FP/FN and the paper's L/K over the ground truth's window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub mota: f64,
    pub idf1: f64,
    /// HOTA (mean over α, TrackEval's definition).
    pub hota: f64,
    pub tp: u64,
    pub fp: u64,
    pub fn_: u64,
    /// L / K over the window: objects correctly recognised per actual object (0 when K = 0).
    pub l_over_k: f64,
}

impl Summary {
    /// Scores `pred` against `gt` with the default options (IoU 0.5, the annotated frames).
    pub fn of(gt: &GroundTruth, pred: &Predictions) -> Result<Self> {
        let report = evaluate(gt, pred, &EvalOptions::default())?;
        let (c, t) = (&report.clear, &report.total);
        Ok(Self {
            mota: c.mota,
            idf1: c.idf1,
            hota: report.hota.hota,
            tp: c.tp,
            fp: c.fp,
            fn_: c.fn_,
            l_over_k: if t.k > 0 {
                t.l as f64 / t.k as f64
            } else {
                0.0
            },
        })
    }
}
