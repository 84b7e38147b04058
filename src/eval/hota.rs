//! HOTA (Luiten et al., *HOTA: A Higher Order Metric for Evaluating Multi-Object Tracking*,
//! IJCV 2021) as TrackEval computes it, step for step:
//!
//! - for each α in 0.05, 0.10 … 0.95 (19 values), HOTA_α = √(DetA_α · AssA_α), with
//!   DetA_α = TP/(TP + FN + FP) and AssA_α the mean over true positives c of
//!   |TPA(c)| / (|TPA(c)| + |FNA(c)| + |FPA(c)|); LocA_α the mean IoU of the true positives;
//! - the matching of each frame is one optimal assignment (SciPy's `linear_sum_assignment`,
//!   [`super::assign`]) maximising IoU × the pair's global alignment score (the Jaccard overlap
//!   of the two tracks over the sequence, each frame's IoU normalised among competing pairs),
//!   then pairs with IoU ≥ α are the true positives at α;
//! - the reported HOTA, DetA, AssA and LocA are the means over the 19 α values.
//!
//! Predictions dropped on ignore regions ([`super::matching::ignored_predictions`]) are left
//! out, as TrackEval's preprocessing leaves out those matched to distractors. Sequences
//! combine as TrackEval combines them ([`HotaCounts::combine`]): TP, FN, FP summed per α, AssA
//! weighted by TP, LocA by TP.

use super::assign::max_score_assignment;
use super::matching::Frame;
use crate::geometry::BBox;
use serde::Serialize;
use std::collections::BTreeMap;

/// Number of α thresholds.
pub const ALPHAS: usize = 19;

/// The α thresholds, as NumPy's `arange(0.05, 0.99, 0.05)` gives them.
pub fn alphas() -> [f64; ALPHAS] {
    std::array::from_fn(|i| 0.05 + i as f64 * 0.05)
}

/// The per-α quantities a sequence's HOTA is made of (what sequences combine from).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HotaCounts {
    pub tp: [f64; ALPHAS],
    pub fn_: [f64; ALPHAS],
    pub fp: [f64; ALPHAS],
    pub assa: [f64; ALPHAS],
    pub loca: [f64; ALPHAS],
}

impl Default for HotaCounts {
    fn default() -> Self {
        Self {
            tp: [0.0; ALPHAS],
            fn_: [0.0; ALPHAS],
            fp: [0.0; ALPHAS],
            assa: [0.0; ALPHAS],
            loca: [0.0; ALPHAS],
        }
    }
}

/// HOTA and its parts, each the mean over the α thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Hota {
    pub hota: f64,
    pub deta: f64,
    pub assa: f64,
    pub loca: f64,
    /// The per-α values (not written: they are what sequences combine from).
    #[serde(skip)]
    pub counts: HotaCounts,
}

fn mean(v: &[f64; ALPHAS]) -> f64 {
    v.iter().sum::<f64>() / ALPHAS as f64
}

impl HotaCounts {
    /// The final scores (TrackEval's `_compute_final_fields`, then the means over α).
    pub fn finish(self) -> Hota {
        let mut hota = [0.0; ALPHAS];
        let mut deta = [0.0; ALPHAS];
        for a in 0..ALPHAS {
            deta[a] = self.tp[a] / (self.tp[a] + self.fn_[a] + self.fp[a]).max(1.0);
            hota[a] = (deta[a] * self.assa[a]).sqrt();
        }
        Hota {
            hota: mean(&hota),
            deta: mean(&deta),
            assa: mean(&self.assa),
            loca: mean(&self.loca),
            counts: self,
        }
    }

    /// Sequences combined as TrackEval's `combine_sequences`.
    pub fn combine(parts: &[HotaCounts]) -> HotaCounts {
        let mut c = HotaCounts::default();
        let mut loca_sum = [0.0; ALPHAS];
        let mut assa_sum = [0.0; ALPHAS];
        for p in parts {
            for a in 0..ALPHAS {
                c.tp[a] += p.tp[a];
                c.fn_[a] += p.fn_[a];
                c.fp[a] += p.fp[a];
                assa_sum[a] += p.assa[a] * p.tp[a];
                loca_sum[a] += p.loca[a] * p.tp[a];
            }
        }
        for a in 0..ALPHAS {
            c.assa[a] = assa_sum[a] / c.tp[a].max(1.0);
            c.loca[a] = loca_sum[a].max(1e-10) / c.tp[a].max(1e-10);
        }
        c
    }
}

/// IoU as TrackEval's `_calculate_box_ious` computes it (corners first, then areas from them).
pub fn trackeval_iou(a: &BBox, b: &BBox) -> f64 {
    let (ax1, ay1, bx1, by1) = (a.x + a.w, a.y + a.h, b.x + b.w, b.y + b.h);
    let iw = (ax1.min(bx1) - a.x.max(b.x)).max(0.0);
    let ih = (ay1.min(by1) - a.y.max(b.y)).max(0.0);
    let mut inter = iw * ih;
    let area_a = (ax1 - a.x) * (ay1 - a.y);
    let area_b = (bx1 - b.x) * (by1 - b.y);
    let mut union = area_a + area_b - inter;
    if area_a <= f64::EPSILON || area_b <= f64::EPSILON || union <= f64::EPSILON {
        inter = 0.0;
    }
    if union <= f64::EPSILON {
        union = 1.0;
    }
    inter / union
}

/// One frame's kept boxes: gt ids, prediction ids, and IoU row-major (gt × pred).
struct FrameSim {
    gt: Vec<u32>,
    pred: Vec<u32>,
    sim: Vec<f64>,
}

fn frame_sims(frames: &[Frame], ignored: &[Vec<bool>]) -> Vec<FrameSim> {
    frames
        .iter()
        .zip(ignored)
        .map(|(f, ign)| {
            let kept: Vec<usize> = (0..f.pred.len())
                .filter(|&j| !ign.get(j).copied().unwrap_or(false))
                .collect();
            let mut sim = Vec::with_capacity(f.gt.len() * kept.len());
            for g in &f.gt {
                for &j in &kept {
                    sim.push(trackeval_iou(&g.bbox, &f.pred[j].bbox));
                }
            }
            FrameSim {
                gt: f.gt.iter().map(|g| g.id).collect(),
                pred: kept.iter().map(|&j| f.pred[j].id).collect(),
                sim,
            }
        })
        .collect()
}

/// HOTA of a sequence of matched frames; `ignored[t][j]`: prediction j of frame t was dropped
/// on an ignore region.
pub fn evaluate(frames: &[Frame], ignored: &[Vec<bool>]) -> Hota {
    let sims = frame_sims(frames, ignored);
    let num_gt: usize = sims.iter().map(|s| s.gt.len()).sum();
    let num_pred: usize = sims.iter().map(|s| s.pred.len()).sum();
    let mut c = HotaCounts::default();
    if num_pred == 0 || num_gt == 0 {
        let (fn_, fp) = (num_gt as f64, num_pred as f64);
        c.fn_ = [fn_; ALPHAS];
        c.fp = [fp; ALPHAS];
        c.loca = [1.0; ALPHAS];
        return c.finish();
    }
    // Global association: each frame's IoU normalised among the pairs competing for its boxes.
    let mut potential: BTreeMap<(u32, u32), f64> = BTreeMap::new();
    let mut gt_count: BTreeMap<u32, f64> = BTreeMap::new();
    let mut pred_count: BTreeMap<u32, f64> = BTreeMap::new();
    for s in &sims {
        let (n, m) = (s.gt.len(), s.pred.len());
        let row: Vec<f64> = (0..n)
            .map(|i| s.sim[i * m..(i + 1) * m].iter().sum())
            .collect();
        let col: Vec<f64> = (0..m)
            .map(|j| (0..n).map(|i| s.sim[i * m + j]).sum())
            .collect();
        for (i, &ri) in row.iter().enumerate() {
            for (j, &cj) in col.iter().enumerate() {
                let v = s.sim[i * m + j];
                let denom = cj + ri - v;
                let x = if denom > f64::EPSILON { v / denom } else { 0.0 };
                *potential.entry((s.gt[i], s.pred[j])).or_default() += x;
            }
        }
        for &g in &s.gt {
            *gt_count.entry(g).or_default() += 1.0;
        }
        for &p in &s.pred {
            *pred_count.entry(p).or_default() += 1.0;
        }
    }
    let alignment = |g: u32, p: u32| {
        let pm = potential.get(&(g, p)).copied().unwrap_or(0.0);
        pm / (gt_count[&g] + pred_count[&p] - pm)
    };
    let alpha = alphas();
    let mut matches: Vec<BTreeMap<(u32, u32), f64>> = vec![BTreeMap::new(); ALPHAS];
    let mut loc_sum = [0.0; ALPHAS];
    for s in &sims {
        let (n, m) = (s.gt.len(), s.pred.len());
        if n == 0 || m == 0 {
            for a in 0..ALPHAS {
                c.fp[a] += m as f64;
                c.fn_[a] += n as f64;
            }
            continue;
        }
        let score = |i: usize, j: usize| alignment(s.gt[i], s.pred[j]) * s.sim[i * m + j];
        let pairs = max_score_assignment(n, m, score);
        for a in 0..ALPHAS {
            let mut k = 0usize;
            for &(i, j) in &pairs {
                let v = s.sim[i * m + j];
                if v >= alpha[a] - f64::EPSILON {
                    k += 1;
                    loc_sum[a] += v;
                    *matches[a].entry((s.gt[i], s.pred[j])).or_default() += 1.0;
                }
            }
            c.tp[a] += k as f64;
            c.fn_[a] += (n - k) as f64;
            c.fp[a] += (m - k) as f64;
        }
    }
    for a in 0..ALPHAS {
        let sum: f64 = matches[a]
            .iter()
            .map(|(&(g, p), &mc)| mc * mc / (gt_count[&g] + pred_count[&p] - mc).max(1.0))
            .sum();
        c.assa[a] = sum / c.tp[a].max(1.0);
        c.loca[a] = loc_sum[a].max(1e-10) / c.tp[a].max(1e-10);
    }
    c.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::matching::{GtItem, PredItem};

    fn frame(f: usize, gt: &[(u32, f64)], pred: &[(u32, f64)]) -> Frame {
        Frame {
            frame: f,
            gt: gt
                .iter()
                .map(|&(id, x)| GtItem {
                    id,
                    class: None,
                    bbox: BBox::new(x, 0.0, 10.0, 10.0),
                })
                .collect(),
            ignore: Vec::new(),
            pred: pred
                .iter()
                .map(|&(id, x)| PredItem {
                    id,
                    class: None,
                    bbox: BBox::new(x, 0.0, 10.0, 10.0),
                })
                .collect(),
        }
    }

    #[test]
    fn perfect_tracking_is_one_and_a_switch_halves_association() {
        let frames: Vec<Frame> = (1..=4)
            .map(|f| frame(f, &[(1, 0.0)], &[(7, 0.0)]))
            .collect();
        let ign = vec![vec![false]; 4];
        let h = evaluate(&frames, &ign);
        assert!(
            (h.hota - 1.0).abs() < 1e-12 && (h.loca - 1.0).abs() < 1e-12,
            "{h:?}"
        );
        // Two frames with id 7, two with id 8: every match's TPA 2 of 4 → AssA 0.5.
        let frames: Vec<Frame> = (1..=4)
            .map(|f| frame(f, &[(1, 0.0)], &[(if f <= 2 { 7 } else { 8 }, 0.0)]))
            .collect();
        let h = evaluate(&frames, &ign);
        assert!(
            (h.assa - 0.5).abs() < 1e-12 && (h.deta - 1.0).abs() < 1e-12,
            "{h:?}"
        );
        assert!((h.hota - 0.5f64.sqrt()).abs() < 1e-12);
    }

    /// The same input gives the same bits: sums run in a fixed order (a hash map's order
    /// changed the last digit of AssA from run to run).
    #[test]
    fn the_scores_are_the_same_bits_every_time() {
        // Many pairs with scores of every magnitude, so that the order of summation matters.
        let frames: Vec<Frame> = (1..=30)
            .map(|f| {
                let gt: Vec<(u32, f64)> = (0..8).map(|k| (k, 20.0 * k as f64)).collect();
                let pred: Vec<(u32, f64)> = (0..8)
                    .map(|k| {
                        let id = 100 + (k + f as u32 / (k + 2)) % 11;
                        (
                            id,
                            20.0 * k as f64 + ((f * 7 + k as usize * 3) % 9) as f64 * 0.37,
                        )
                    })
                    .collect();
                frame(f, &gt, &pred)
            })
            .collect();
        let ign = vec![vec![false; 8]; 30];
        let first = evaluate(&frames, &ign);
        for _ in 0..20 {
            let h = evaluate(&frames, &ign);
            assert_eq!(
                [h.hota, h.deta, h.assa, h.loca].map(f64::to_bits),
                [first.hota, first.deta, first.assa, first.loca].map(f64::to_bits)
            );
        }
    }

    #[test]
    fn empty_predictions_score_zero() {
        let frames = vec![frame(1, &[(1, 0.0)], &[])];
        let h = evaluate(&frames, &[vec![]]);
        assert_eq!((h.hota, h.deta, h.assa, h.loca), (0.0, 0.0, 0.0, 1.0));
    }
}
