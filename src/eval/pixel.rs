//! CDnet pixel scores of foreground masks against CDnet ground truth.
//!
//! Ground-truth labels: 0 static, 50 hard shadow, 85 outside the region of interest,
//! 170 unknown (object boundary), 255 moving. Only pixels labelled 0, 50 or 255 and inside the
//! ROI (non-zero in `ROI.bmp`) count; 50 counts as background; 85 and 170 are ignored.
//! A predicted pixel is foreground when non-zero.

use serde::{Deserialize, Serialize};

/// Confusion counts over pixels.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PixelCounts {
    pub tp: u64,
    pub fp: u64,
    pub tn: u64,
    pub fn_: u64,
}

/// The seven CDnet scores.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PixelScores {
    pub recall: f64,
    pub specificity: f64,
    pub fpr: f64,
    pub fnr: f64,
    /// Percentage of wrong classifications, 100·(FN + FP)/(TP + FN + FP + TN).
    pub pwc: f64,
    pub precision: f64,
    pub f_measure: f64,
}

fn ratio(a: u64, b: u64) -> f64 {
    if b == 0 {
        0.0
    } else {
        a as f64 / b as f64
    }
}

impl PixelCounts {
    /// Adds one frame: `pred` non-zero = foreground; `gt` CDnet labels; `roi` non-zero = inside
    /// (None: everywhere). All slices have one byte per pixel, same length.
    pub fn add_frame(&mut self, pred: &[u8], gt: &[u8], roi: Option<&[u8]>) {
        for i in 0..gt.len().min(pred.len()) {
            if let Some(r) = roi {
                if r.get(i).copied().unwrap_or(0) == 0 {
                    continue;
                }
            }
            let truth = match gt[i] {
                255 => true,
                0 | 50 => false,
                _ => continue,
            };
            match (pred[i] != 0, truth) {
                (true, true) => self.tp += 1,
                (true, false) => self.fp += 1,
                (false, false) => self.tn += 1,
                (false, true) => self.fn_ += 1,
            }
        }
    }

    pub fn add(&mut self, other: &PixelCounts) {
        self.tp += other.tp;
        self.fp += other.fp;
        self.tn += other.tn;
        self.fn_ += other.fn_;
    }

    /// The scores (a ratio with a zero denominator is 0).
    pub fn scores(&self) -> PixelScores {
        let (tp, fp, tn, fn_) = (self.tp, self.fp, self.tn, self.fn_);
        let recall = ratio(tp, tp + fn_);
        let precision = ratio(tp, tp + fp);
        PixelScores {
            recall,
            specificity: ratio(tn, tn + fp),
            fpr: ratio(fp, fp + tn),
            fnr: ratio(fn_, tp + fn_),
            pwc: 100.0 * ratio(fn_ + fp, tp + fn_ + fp + tn),
            precision,
            f_measure: if precision + recall > 0.0 {
                2.0 * precision * recall / (precision + recall)
            } else {
                0.0
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_made_mask_pair() {
        //          pred: 255 255   0   0 255   0 255 255
        //            gt: 255   0 255   0  50  85 170 255
        let pred = [255, 255, 0, 0, 255, 0, 255, 255];
        let gt = [255, 0, 255, 0, 50, 85, 170, 255];
        let mut c = PixelCounts::default();
        c.add_frame(&pred, &gt, None);
        assert_eq!(
            c,
            PixelCounts {
                tp: 2,
                fp: 2,
                tn: 1,
                fn_: 1
            }
        );
        let s = c.scores();
        assert!((s.recall - 2.0 / 3.0).abs() < 1e-12);
        assert!((s.precision - 0.5).abs() < 1e-12);
        assert!((s.specificity - 1.0 / 3.0).abs() < 1e-12);
        assert!((s.pwc - 50.0).abs() < 1e-12);
        assert!((s.f_measure - 2.0 * 0.5 * (2.0 / 3.0) / (0.5 + 2.0 / 3.0)).abs() < 1e-12);
        // ROI excludes the first two pixels.
        let roi = [0, 0, 255, 255, 255, 255, 255, 255];
        let mut c = PixelCounts::default();
        c.add_frame(&pred, &gt, Some(&roi));
        assert_eq!(
            c,
            PixelCounts {
                tp: 1,
                fp: 1,
                tn: 1,
                fn_: 1
            }
        );
    }
}
