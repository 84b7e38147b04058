//! Detection scores: per-frame precision, recall and F1 at an IoU threshold, the count error
//! per frame, and, where the predictions carry varying scores, COCO-style average precision.
//! They need no identities, so they are what ground truth without tracks (COCO boxes) can
//! judge.

use super::clear::ratio;
use super::columns::Columns;
use super::matching::Frame;
use crate::geometry::BBox;
use serde::Serialize;

/// The detection scores of a window (JSON key `detection`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DetectionScores {
    pub iou_threshold: f64,
    pub tp: u64,
    pub fp: u64,
    #[serde(rename = "fn")]
    pub fn_: u64,
    pub precision: f64,
    pub recall: f64,
    pub f1: f64,
    /// Mean over frames of (predictions − ground-truth objects), ignore regions excluded.
    pub count_error_mean: f64,
    /// Mean over frames of |predictions − ground-truth objects|.
    pub count_error_abs: f64,
    /// Average precision over IoU 0.50:0.05:0.95 (COCO's AP), when the predictions' scores
    /// differ (`null` otherwise: a tracker's boxes all of one confidence rank nothing).
    pub ap: Option<f64>,
    /// Average precision at IoU 0.5, under the same condition.
    pub ap50: Option<f64>,
}

/// The scores from the per-frame columns of the matching (TP, FP, FN, J, K per frame) and the
/// frames.
pub fn scores(
    rows: &[Columns<u64>],
    frames: &[Frame],
    scored: &[Vec<f64>],
    iou: f64,
) -> DetectionScores {
    let (mut tp, mut fp, mut fn_) = (0u64, 0u64, 0u64);
    let (mut err, mut abs) = (0.0, 0.0);
    for c in rows {
        tp += c.tp;
        fp += c.fp;
        fn_ += c.fn_;
        let d = c.j as f64 - c.k as f64;
        err += d;
        abs += d.abs();
    }
    let n = rows.len().max(1) as f64;
    let precision = ratio(tp as f64, (tp + fp) as f64);
    let recall = ratio(tp as f64, (tp + fn_) as f64);
    let f1 = ratio(2.0 * tp as f64, (2 * tp + fp + fn_) as f64);
    let varied = {
        let mut all = scored.iter().flatten();
        let first = all.next().copied();
        first.is_some_and(|f| all.any(|&s| s != f))
    };
    let (ap, ap50) = if varied {
        let aps: Vec<f64> = (0..10)
            .map(|i| average_precision(frames, scored, 0.5 + 0.05 * i as f64))
            .collect();
        (
            Some(aps.iter().sum::<f64>() / aps.len() as f64),
            aps.first().copied(),
        )
    } else {
        (None, None)
    };
    DetectionScores {
        iou_threshold: iou,
        tp,
        fp,
        fn_,
        precision,
        recall,
        f1,
        count_error_mean: err / n,
        count_error_abs: abs / n,
        ap,
        ap50,
    }
}

/// COCO's average precision at one IoU: predictions of every frame ranked by score, each
/// matched greedily to the unmatched object it overlaps most (a prediction on an ignore region
/// and unmatched is dropped), precision interpolated at 101 recall points.
pub fn average_precision(frames: &[Frame], scored: &[Vec<f64>], iou: f64) -> f64 {
    let total_gt: usize = frames.iter().map(|f| f.gt.len()).sum();
    if total_gt == 0 {
        return f64::NAN;
    }
    let mut ranked: Vec<(f64, bool)> = Vec::new();
    for (f, scores) in frames.iter().zip(scored) {
        let mut order: Vec<usize> = (0..f.pred.len()).collect();
        order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]));
        let mut taken = vec![false; f.gt.len()];
        for j in order {
            let p: BBox = f.pred[j].bbox;
            let best =
                f.gt.iter()
                    .enumerate()
                    .filter(|(i, _)| !taken[*i])
                    .map(|(i, g)| (i, p.iou(&g.bbox)))
                    .filter(|&(_, v)| v >= iou)
                    .max_by(|a, b| a.1.total_cmp(&b.1));
            match best {
                Some((i, _)) => {
                    taken[i] = true;
                    ranked.push((scores[j], true));
                }
                None => {
                    let on_ignore = f.ignore.iter().any(|r| p.iou(r) >= iou);
                    if !on_ignore {
                        ranked.push((scores[j], false));
                    }
                }
            }
        }
    }
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (mut tp, mut fp) = (0.0, 0.0);
    let mut curve: Vec<(f64, f64)> = Vec::with_capacity(ranked.len());
    for (_, hit) in &ranked {
        if *hit {
            tp += 1.0;
        } else {
            fp += 1.0;
        }
        curve.push((tp / total_gt as f64, tp / (tp + fp)));
    }
    // Precision made monotone from the right, then sampled at recall 0, 0.01, …, 1.
    for i in (0..curve.len().saturating_sub(1)).rev() {
        curve[i].1 = curve[i].1.max(curve[i + 1].1);
    }
    let mut sum = 0.0;
    for k in 0..=100 {
        let r = k as f64 / 100.0;
        sum += curve
            .iter()
            .find(|(rc, _)| *rc >= r)
            .map(|c| c.1)
            .unwrap_or(0.0);
    }
    sum / 101.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::matching::{GtItem, PredItem};

    fn frame(gt: &[BBox], pred: &[BBox]) -> Frame {
        Frame {
            frame: 1,
            gt: gt
                .iter()
                .enumerate()
                .map(|(i, b)| GtItem {
                    id: i as u32 + 1,
                    class: None,
                    bbox: *b,
                })
                .collect(),
            ignore: vec![],
            pred: pred
                .iter()
                .enumerate()
                .map(|(i, b)| PredItem {
                    id: i as u32 + 1,
                    class: None,
                    bbox: *b,
                })
                .collect(),
        }
    }

    #[test]
    fn ap_ranks_by_score() {
        let a = BBox::new(0.0, 0.0, 10.0, 10.0);
        let b = BBox::new(50.0, 0.0, 10.0, 10.0);
        let wrong = BBox::new(100.0, 100.0, 10.0, 10.0);
        let f = vec![frame(&[a, b], &[a, wrong, b])];
        // The false positive ranked last: AP 1. Ranked between the hits: lower.
        let good = average_precision(&f, &[vec![0.9, 0.1, 0.8]], 0.5);
        let bad = average_precision(&f, &[vec![0.9, 0.85, 0.8]], 0.5);
        assert!((good - 1.0).abs() < 1e-12, "{good}");
        assert!(bad < 0.9 && bad > 0.5, "{bad}");
        // A miss caps recall at 1/2.
        let half = average_precision(&[frame(&[a, b], &[a])], &[vec![1.0]], 0.5);
        assert!((half - 51.0 / 101.0).abs() < 1e-12, "{half}");
    }
}
