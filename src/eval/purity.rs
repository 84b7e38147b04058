//! Identity purity: does each predicted object follow one real object?
//!
//! From the per-frame matching of CLEAR MOT (the same pairs MOTA counts), for each predicted
//! id: the ground-truth objects it was matched to and on how many frames, its main object
//! (the one it was matched to most), and the frames where the object it is matched to changes.
//!
//! - An object's purity is the share of its matched frames on its main object.
//! - The frame-weighted purity is Σ main frames / Σ matched frames over all predicted objects
//!   (1 when every track follows one object; NaN when nothing was matched).
//! - A predicted object is **mixed** when it was matched to two or more real objects for at
//!   least [`MIXED_MIN_FRAMES`] frames each: a track that took over another person's identity,
//!   not one that touched a neighbour for a frame.
//!
//! IDF1 rewards the same thing over the whole window; purity says which track went wrong and
//! where, so that a reviewer can jump to the frame.

use super::clear::{ratio, FrameOutcome};
use super::matching::Frame;
use serde::Serialize;
use std::collections::BTreeMap;

/// A predicted object counts as mixed from this many frames on each of two real objects.
pub const MIXED_MIN_FRAMES: u64 = 10;

/// One real object a predicted object was matched to.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Matched {
    /// The ground-truth id.
    pub gt: u32,
    /// Frames matched to it.
    pub frames: u64,
    /// The first frame matched to it (1-based).
    pub first: usize,
}

/// One predicted object's identity record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectPurity {
    /// The predicted id.
    pub id: u32,
    /// Frames this object was matched to any real object.
    pub frames: u64,
    /// The share of those frames on its main object.
    pub purity: f64,
    /// Matched to two or more real objects for at least [`MIXED_MIN_FRAMES`] frames each.
    pub mixed: bool,
    /// The real objects it was matched to, most frames first.
    pub matched: Vec<Matched>,
    /// The frames (1-based) where the real object it is matched to differs from the one of
    /// its previous matched frame.
    pub changes: Vec<usize>,
}

/// Purity over the window (JSON key `purity`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Purity {
    /// Frame-weighted purity over all predicted objects that were matched.
    pub purity: f64,
    /// Predicted objects that are mixed.
    pub mixed: u64,
    /// Predicted objects matched at least once.
    pub matched_objects: u64,
    /// The mixed threshold in frames ([`MIXED_MIN_FRAMES`]).
    pub min_frames: u64,
    /// Every matched predicted object, by id.
    pub objects: Vec<ObjectPurity>,
}

impl Default for Purity {
    fn default() -> Self {
        Self {
            purity: f64::NAN,
            mixed: 0,
            matched_objects: 0,
            min_frames: MIXED_MIN_FRAMES,
            objects: Vec::new(),
        }
    }
}

/// The purity of the predicted objects of `frames`, matched as in `outcomes`.
pub fn purity(frames: &[Frame], outcomes: &[FrameOutcome]) -> Purity {
    // Per predicted id: per gt id (frames, first frame); the last gt; the change frames.
    #[derive(Default)]
    struct Acc {
        per_gt: BTreeMap<u32, (u64, usize)>,
        last: Option<u32>,
        changes: Vec<usize>,
    }
    let mut acc: BTreeMap<u32, Acc> = BTreeMap::new();
    for (f, o) in frames.iter().zip(outcomes) {
        for p in &o.pairs {
            let (g, h) = (f.gt[p.gt].id, f.pred[p.pred].id);
            let a = acc.entry(h).or_default();
            let e = a.per_gt.entry(g).or_insert((0, f.frame));
            e.0 += 1;
            if a.last.is_some_and(|l| l != g) {
                a.changes.push(f.frame);
            }
            a.last = Some(g);
        }
    }
    let mut out = Purity::default();
    let (mut main_sum, mut all_sum) = (0u64, 0u64);
    for (id, a) in acc {
        let mut matched: Vec<Matched> = a
            .per_gt
            .into_iter()
            .map(|(gt, (frames, first))| Matched { gt, frames, first })
            .collect();
        matched.sort_by(|x, y| y.frames.cmp(&x.frames).then(x.first.cmp(&y.first)));
        let frames: u64 = matched.iter().map(|m| m.frames).sum();
        let main = matched.first().map_or(0, |m| m.frames);
        let mixed = matched
            .iter()
            .filter(|m| m.frames >= MIXED_MIN_FRAMES)
            .count()
            >= 2;
        main_sum += main;
        all_sum += frames;
        out.mixed += u64::from(mixed);
        out.objects.push(ObjectPurity {
            id,
            frames,
            purity: ratio(main as f64, frames as f64),
            mixed,
            matched,
            changes: a.changes,
        });
    }
    out.matched_objects = out.objects.len() as u64;
    out.purity = ratio(main_sum as f64, all_sum as f64);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::matching::{Continuity, GtItem, PredItem};
    use crate::geometry::BBox;

    fn frame(n: usize, gt: &[(u32, f64)], pred: &[(u32, f64)]) -> Frame {
        let b = |x: f64| BBox::new(x, 0.0, 10.0, 10.0);
        Frame {
            frame: n,
            gt: gt
                .iter()
                .map(|&(id, x)| GtItem {
                    id,
                    bbox: b(x),
                    class: None,
                })
                .collect(),
            pred: pred
                .iter()
                .map(|&(id, x)| PredItem {
                    id,
                    bbox: b(x),
                    class: None,
                })
                .collect(),
            ..Default::default()
        }
    }

    #[test]
    fn a_track_that_passes_from_one_person_to_another_is_mixed_with_the_frame_of_the_change() {
        // Frames 1–12: track 7 on person 1; frames 13–24: person 1 gone, track 7 on person 2.
        // Track 8 follows person 3 throughout, with a one-frame brush against person 2.
        let mut frames = Vec::new();
        for n in 1..=24 {
            let (gt7, x7) = if n <= 12 { (1, 0.0) } else { (2, 100.0) };
            let mut gt = vec![(gt7, x7), (3, 300.0)];
            let mut pred = vec![(7, x7), (8, 300.0)];
            if n == 20 {
                gt = vec![(gt7, x7), (4, 500.0)];
                pred = vec![(7, x7), (8, 500.0)];
            }
            gt.sort_by_key(|g| g.0);
            pred.sort_by_key(|p| p.0);
            frames.push(frame(n, &gt, &pred));
        }
        let (outcomes, _) =
            crate::eval::clear::evaluate_frames(&frames, 0.5, Continuity::PreviousFrame);
        let p = purity(&frames, &outcomes);
        assert_eq!(p.matched_objects, 2);
        assert_eq!(p.mixed, 1);
        let t7 = &p.objects[0];
        assert_eq!((t7.id, t7.frames, t7.mixed), (7, 24, true));
        assert_eq!(t7.changes, vec![13]);
        assert_eq!(t7.matched[0].first, 1);
        assert!((t7.purity - 0.5).abs() < 1e-12);
        let t8 = &p.objects[1];
        assert_eq!((t8.id, t8.frames, t8.mixed), (8, 24, false));
        assert_eq!(t8.changes, vec![20, 21]);
        assert_eq!(t8.matched[0].gt, 3);
        assert_eq!(t8.matched[0].frames, 23);
        // (12 + 23) of 48 matched frames on the main object.
        assert!((p.purity - 35.0 / 48.0).abs() < 1e-12);
    }

    #[test]
    fn nothing_matched_is_undefined_not_pure() {
        let frames = vec![frame(1, &[(1, 0.0)], &[(1, 200.0)])];
        let (outcomes, _) =
            crate::eval::clear::evaluate_frames(&frames, 0.5, Continuity::PreviousFrame);
        let p = purity(&frames, &outcomes);
        assert!(p.purity.is_nan());
        assert_eq!((p.mixed, p.matched_objects), (0, 0));
    }
}
