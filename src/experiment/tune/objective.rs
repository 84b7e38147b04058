//! What a search maximises: a score of one analysis against the user's ground truth over a set
//! of frames, and how the labelled window is split into the frames searched on and the frames
//! held out.

use crate::analysis::AnalysisStore;
use crate::eval::pixel::PixelCounts;
use crate::eval::{evaluate, EvalOptions};
use crate::ground_truth::cdnet::CdnetTruth;
use crate::ground_truth::{FrameRange, GroundTruth, Predictions};
use crate::{Error, Result};

/// The score a search maximises (every one: higher is better).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Score {
    /// CLEAR MOT accuracy (box ground truth).
    Mota,
    /// Identity F1 (box ground truth).
    Idf1,
    /// CDnet F-measure of the final masks (a CDnet `groundtruth/` folder).
    F,
    /// Counting accuracy: 1 − Σ|predicted − actual objects per class| / actual objects (box
    /// ground truth; 1 when every class is counted exactly).
    Count,
    /// HOTA (box ground truth; the mean over α, TrackEval's definition, as `eval` reports it).
    Hota,
    /// Per-frame detection F1 at IoU 0.5 (box ground truth, identities not needed: COCO boxes
    /// judge it; `eval`'s `detection.f1`).
    F1,
}

impl Score {
    /// The names `parse` accepts, for messages.
    pub const NAMES: &'static [&'static str] = &["mota", "idf1", "hota", "f1", "f", "count"];

    pub fn parse(name: &str) -> Result<Self> {
        Ok(match name.to_ascii_lowercase().as_str() {
            "mota" => Self::Mota,
            "idf1" => Self::Idf1,
            "hota" => Self::Hota,
            "f1" | "detection-f1" => Self::F1,
            "f" | "f-measure" | "f_measure" => Self::F,
            "count" | "counts" => Self::Count,
            _ => {
                return Err(Error::Invalid(format!(
                    "unknown score {name:?}: use one of {}",
                    Self::NAMES.join(", ")
                )))
            }
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Mota => "mota",
            Self::Idf1 => "idf1",
            Self::Hota => "hota",
            Self::F1 => "f1",
            Self::F => "f",
            Self::Count => "count",
        }
    }

    /// Whether the score reads pixel ground truth (CDnet masks) rather than boxes.
    pub fn needs_masks(self) -> bool {
        self == Self::F
    }
}

/// The ground truth a search scores against.
#[derive(Debug, Clone)]
pub enum Truth {
    Boxes(GroundTruth),
    Cdnet(CdnetTruth),
}

impl Truth {
    /// The 1-based frames that have ground truth (boxes, or a label image), first and last.
    pub fn labelled_range(&self) -> Option<FrameRange> {
        match self {
            Truth::Boxes(gt) => gt.default_window(),
            Truth::Cdnet(c) => {
                let (a, b) = (c.frames.first()?.0, c.frames.last()?.0);
                Some(FrameRange {
                    first: a + 1,
                    last: b + 1,
                })
            }
        }
    }

    /// Whether any frame of `set` has ground truth (a considered box, or a label image).
    fn has_frames_in(&self, set: &FrameSet) -> bool {
        match self {
            Truth::Boxes(gt) => gt.objects.iter().any(|o| {
                o.boxes
                    .iter()
                    .any(|b| set.contains(b.frame) && !o.is_ignore(b))
            }),
            Truth::Cdnet(c) => c.frames.iter().any(|(k, _)| set.contains(k + 1)),
        }
    }
}

/// Which labelled frames are held out of the search (scored, never searched on).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Holdout {
    /// None: the whole window is searched on.
    None,
    /// The last third of the window (the default).
    LastThird,
    /// Every K-th block of [`BLOCK_FRAMES`] frames (the K-th, 2K-th, …), K ≥ 2.
    Blocks(usize),
}

/// The length of one block of `Holdout::Blocks` (one second of 25 fps video).
pub const BLOCK_FRAMES: usize = 25;

impl Holdout {
    /// `none`, `last-third` or `blocks:K`.
    pub fn parse(text: &str) -> Result<Self> {
        let t = text.trim().to_ascii_lowercase();
        let bad = || {
            Error::Invalid(format!(
                "unknown holdout {text:?}: use last-third, none or blocks:K (every K-th block of {BLOCK_FRAMES} frames, K ≥ 2)"
            ))
        };
        Ok(match t.as_str() {
            "none" => Self::None,
            "last-third" | "last_third" => Self::LastThird,
            _ => {
                let k = t.strip_prefix("blocks:").ok_or_else(bad)?;
                let k: usize = k.parse().map_err(|_| bad())?;
                if k < 2 {
                    return Err(bad());
                }
                Self::Blocks(k)
            }
        })
    }

    /// The frames of `window` searched on and the frames held out.
    pub fn split(self, window: FrameRange) -> (FrameSet, FrameSet) {
        let whole = FrameSet(vec![window]);
        match self {
            Self::None => (whole, FrameSet(Vec::new())),
            Self::LastThird => {
                let held = window.len() / 3;
                if held == 0 {
                    return (whole, FrameSet(Vec::new()));
                }
                let cut = window.last - held;
                (
                    FrameSet(vec![FrameRange {
                        first: window.first,
                        last: cut,
                    }]),
                    FrameSet(vec![FrameRange {
                        first: cut + 1,
                        last: window.last,
                    }]),
                )
            }
            Self::Blocks(k) => {
                let (mut tuned, mut held) = (Vec::new(), Vec::new());
                let mut first = window.first;
                let mut i = 1;
                while first <= window.last {
                    let last = (first + BLOCK_FRAMES - 1).min(window.last);
                    let r = FrameRange { first, last };
                    if i % k == 0 {
                        held.push(r);
                    } else {
                        tuned.push(r);
                    }
                    first = last + 1;
                    i += 1;
                }
                (FrameSet(tuned), FrameSet(held))
            }
        }
    }
}

/// A set of 1-based frames, as ranges in order.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FrameSet(pub Vec<FrameRange>);

impl FrameSet {
    pub fn contains(&self, frame: usize) -> bool {
        self.0.iter().any(|r| r.contains(frame))
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub fn len(&self) -> usize {
        self.0.iter().map(|r| r.len()).sum()
    }

    /// From the first frame of the first range to the last of the last.
    pub fn hull(&self) -> Option<FrameRange> {
        Some(FrameRange {
            first: self.0.first()?.first,
            last: self.0.last()?.last,
        })
    }
}

impl std::fmt::Display for FrameSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let parts: Vec<String> = self.0.iter().map(|r| r.to_string()).collect();
        write!(f, "{}", parts.join(","))
    }
}

/// The ground truth of one frame set, ready to score analyses against.
#[derive(Debug, Clone)]
pub struct Objective {
    pub score: Score,
    pub frames: FrameSet,
    truth: Truth,
}

impl Objective {
    /// `truth` restricted to `frames`; an error when none of them has ground truth.
    pub fn new(score: Score, truth: &Truth, frames: FrameSet, what: &str) -> Result<Self> {
        match (score.needs_masks(), truth) {
            (true, Truth::Boxes(_)) => {
                return Err(Error::Invalid(format!(
                    "score {} needs CDnet ground truth (a groundtruth/ folder of label images), not boxes",
                    score.name()
                )))
            }
            (false, Truth::Cdnet(_)) => {
                return Err(Error::Invalid(format!(
                    "score {} needs box ground truth (project JSON, MOT, CVAT); a CDnet folder scores with --score f",
                    score.name()
                )))
            }
            _ => {}
        }
        if !truth.has_frames_in(&frames) {
            let held = truth
                .labelled_range()
                .map(|r| format!("it has frames {r}"))
                .unwrap_or_else(|| "it has no labelled frame".into());
            return Err(Error::Invalid(format!(
                "the ground truth has no labelled frame in the {what} frames {frames} ({held}); give --frames inside it"
            )));
        }
        let truth = match truth {
            Truth::Boxes(gt) => {
                let mut gt = gt.clone();
                for o in &mut gt.objects {
                    o.boxes.retain(|b| frames.contains(b.frame));
                }
                gt.objects.retain(|o| !o.boxes.is_empty());
                gt.annotated = frames.hull();
                Truth::Boxes(gt)
            }
            Truth::Cdnet(c) => Truth::Cdnet(CdnetTruth {
                frames: c
                    .frames
                    .iter()
                    .filter(|(k, _)| frames.contains(k + 1))
                    .cloned()
                    .collect(),
                roi: c.roi.clone(),
            }),
        };
        Ok(Self {
            score,
            frames,
            truth,
        })
    }

    /// The score of an analysis over these frames.
    pub fn of(&self, store: &AnalysisStore) -> Result<f64> {
        match &self.truth {
            Truth::Cdnet(c) => {
                let mut counts = PixelCounts::default();
                for (k, gt) in &c.frames {
                    if let Some(r) = store.record(*k) {
                        counts.add_frame(&r.mask.decode().data, gt, c.roi.as_deref());
                    }
                }
                Ok(counts.scores().f_measure)
            }
            Truth::Boxes(gt) => {
                let mut pred = crate::analysis::predictions(store);
                pred.detections.retain(|d| self.frames.contains(d.frame));
                self.box_score(gt, &pred)
            }
        }
    }

    fn box_score(&self, gt: &GroundTruth, pred: &Predictions) -> Result<f64> {
        let opts = EvalOptions {
            window: self.frames.hull(),
            ..Default::default()
        };
        let report = evaluate(gt, pred, &opts)?;
        Ok(match self.score {
            Score::Mota => report.clear.mota,
            Score::Idf1 => report.clear.idf1,
            Score::Hota => report.hota.hota,
            Score::F1 => report.detection.f1,
            Score::Count => 1.0 - report.counts.error.relative.unwrap_or(0.0),
            Score::F => 0.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn range(first: usize, last: usize) -> FrameRange {
        FrameRange { first, last }
    }

    #[test]
    fn holdouts_split_the_window() {
        let (t, h) = Holdout::LastThird.split(range(1, 200));
        assert_eq!(
            (t.to_string(), h.to_string()),
            ("1..134".into(), "135..200".into())
        );
        assert_eq!(t.len() + h.len(), 200);
        let (t, h) = Holdout::Blocks(3).split(range(1, 160));
        assert_eq!(h.to_string(), "51..75,126..150");
        assert_eq!(t.len() + h.len(), 160);
        assert!(!t.contains(60) && h.contains(60) && t.contains(151));
        let (t, h) = Holdout::None.split(range(5, 9));
        assert_eq!((t.len(), h.is_empty()), (5, true));
        let (t, h) = Holdout::LastThird.split(range(5, 6));
        assert_eq!((t.len(), h.is_empty()), (2, true));
    }

    #[test]
    fn names_parse_and_bad_ones_are_refused() {
        assert_eq!(Holdout::parse("blocks:4").unwrap(), Holdout::Blocks(4));
        assert_eq!(Holdout::parse("last-third").unwrap(), Holdout::LastThird);
        for bad in ["blocks:1", "blocks:x", "first-half"] {
            let e = Holdout::parse(bad).unwrap_err().to_string();
            assert!(e.contains("last-third"), "{e}");
        }
        assert_eq!(Score::parse("IDF1").unwrap(), Score::Idf1);
        let e = Score::parse("speed").unwrap_err().to_string();
        assert!(e.contains("mota, idf1, hota, f1, f, count"), "{e}");
        assert_eq!(Score::parse("f1").unwrap(), Score::F1);
    }
}
