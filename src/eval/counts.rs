//! Counting accuracy: how many objects of each class the ground truth has in the window, how
//! many the predictions count there, and the error.
//!
//! A ground-truth object is in the window when it has a considered box in one of its frames
//! (ignore regions are no objects). A predicted object (one id of `tracks.txt`, which holds
//! only confirmed objects) is in the window when it has a box there; its class is the one most
//! of its boxes in the window have (`tracks.txt` written by `track` gives every box of an
//! object its final class). Predictions without a class count in the total only.

use crate::class::Class;
use crate::ground_truth::{FrameRange, GroundTruth, Predictions};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};

/// Objects per class.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct ClassCounts {
    pub car: u64,
    pub bike: u64,
    pub pedestrian: u64,
    pub total: u64,
}

impl ClassCounts {
    fn add(&mut self, class: Option<Class>) {
        match class {
            Some(Class::Car) => self.car += 1,
            Some(Class::Bike) => self.bike += 1,
            Some(Class::Pedestrian) => self.pedestrian += 1,
            None => {}
        }
        self.total += 1;
    }

    /// The count of one class.
    pub fn get(&self, class: Class) -> u64 {
        match class {
            Class::Car => self.car,
            Class::Bike => self.bike,
            Class::Pedestrian => self.pedestrian,
        }
    }
}

/// Predicted minus actual, per class and in total; `abs` the sum of the per-class errors'
/// magnitudes, `relative` that over the actual total (`null` with no actual object).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct CountError {
    pub car: i64,
    pub bike: i64,
    pub pedestrian: i64,
    pub total: i64,
    pub abs: u64,
    pub relative: Option<f64>,
}

/// The `counts` section of the report.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct CountReport {
    pub gt: ClassCounts,
    pub pred: ClassCounts,
    pub error: CountError,
}

impl CountReport {
    /// The rows of the counts table: actual, counted and counted − actual, each as car, bike,
    /// pedestrian and total (the Markdown and CSV reports print them).
    pub fn rows(&self) -> [(&'static str, [i64; 4]); 3] {
        let of = |c: &ClassCounts| [c.car, c.bike, c.pedestrian, c.total].map(|v| v as i64);
        let e = &self.error;
        [
            ("actual", of(&self.gt)),
            ("counted", of(&self.pred)),
            ("error", [e.car, e.bike, e.pedestrian, e.total]),
        ]
    }
}

/// The counts of `gt` and `pred` in `window` (see the module documentation).
pub fn count_objects(gt: &GroundTruth, pred: &Predictions, window: FrameRange) -> CountReport {
    let inside = |f: usize| f >= window.first && f <= window.last;
    let mut gt_counts = ClassCounts::default();
    for o in &gt.objects {
        let Some(class) = o.label.class() else {
            continue;
        };
        if o.boxes.iter().any(|b| inside(b.frame) && !o.is_ignore(b)) {
            gt_counts.add(Some(class));
        }
    }
    // Boxes per (id, class) in the window.
    let mut votes: BTreeMap<u32, BTreeMap<Option<Class>, usize>> = BTreeMap::new();
    for d in pred.detections.iter().filter(|d| inside(d.frame)) {
        *votes.entry(d.id).or_default().entry(d.class).or_default() += 1;
    }
    let mut pred_counts = ClassCounts::default();
    for classes in votes.values() {
        // Most boxes first; ties go to the class first in `Class::ALL` order.
        let known: BTreeSet<Class> = classes.keys().flatten().copied().collect();
        let best = Class::ALL
            .iter()
            .filter(|c| known.contains(c))
            .max_by_key(|c| {
                (
                    classes.get(&Some(**c)).copied().unwrap_or(0),
                    std::cmp::Reverse(**c as u8),
                )
            })
            .copied();
        pred_counts.add(best);
    }
    let diff = |c: Class| pred_counts.get(c) as i64 - gt_counts.get(c) as i64;
    let abs = Class::ALL.iter().map(|&c| diff(c).unsigned_abs()).sum();
    let error = CountError {
        car: diff(Class::Car),
        bike: diff(Class::Bike),
        pedestrian: diff(Class::Pedestrian),
        total: pred_counts.total as i64 - gt_counts.total as i64,
        abs,
        relative: (gt_counts.total > 0).then(|| abs as f64 / gt_counts.total as f64),
    };
    CountReport {
        gt: gt_counts,
        pred: pred_counts,
        error,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ground_truth::mot::Detection;
    use crate::ground_truth::{GtBox, GtObject, Label};
    use crate::pipeline::BBox;

    #[test]
    fn the_table_rows_are_actual_counted_and_the_signed_error() {
        let c = CountReport {
            gt: ClassCounts {
                car: 3,
                bike: 1,
                pedestrian: 0,
                total: 4,
            },
            pred: ClassCounts {
                car: 2,
                bike: 1,
                pedestrian: 2,
                total: 5,
            },
            error: CountError {
                car: -1,
                bike: 0,
                pedestrian: 2,
                total: 1,
                abs: 3,
                relative: Some(0.75),
            },
        };
        assert_eq!(
            c.rows(),
            [
                ("actual", [3, 1, 0, 4]),
                ("counted", [2, 1, 2, 5]),
                ("error", [-1, 0, 2, 1]),
            ]
        );
    }

    fn gt_object(id: u32, label: Label, frames: &[usize]) -> GtObject {
        let mut o = GtObject::new(id, label);
        for &f in frames {
            o.boxes
                .push(GtBox::keyframe(f, BBox::new(0.0, 0.0, 10.0, 10.0)));
        }
        o
    }

    fn det(frame: usize, id: u32, class: Class) -> Detection {
        Detection {
            frame,
            id,
            bbox: BBox::new(0.0, 0.0, 10.0, 10.0),
            class: Some(class),
            conf: 1.0,
        }
    }

    #[test]
    fn objects_in_the_window_per_class_and_the_error() {
        let gt = GroundTruth {
            clip: None,
            annotated: None,
            provenance: None,
            objects: vec![
                gt_object(1, Label::Pedestrian, &[1, 2, 3]),
                gt_object(2, Label::Pedestrian, &[8, 9]),
                gt_object(3, Label::Car, &[2]),
                gt_object(4, Label::Ignore, &[2, 3]),
                gt_object(5, Label::Pedestrian, &[20]),
            ],
        };
        let pred = Predictions {
            detections: vec![
                // Two boxes as pedestrian, one as bike: a pedestrian.
                det(1, 7, Class::Pedestrian),
                det(2, 7, Class::Bike),
                det(3, 7, Class::Pedestrian),
                det(2, 8, Class::Car),
                det(4, 9, Class::Car),
                // Outside the window.
                det(15, 10, Class::Pedestrian),
            ],
            clip: None,
        };
        let r = count_objects(&gt, &pred, FrameRange { first: 1, last: 10 });
        assert_eq!(
            r.gt,
            ClassCounts {
                car: 1,
                bike: 0,
                pedestrian: 2,
                total: 3
            }
        );
        assert_eq!(
            r.pred,
            ClassCounts {
                car: 2,
                bike: 0,
                pedestrian: 1,
                total: 3
            }
        );
        assert_eq!((r.error.car, r.error.pedestrian, r.error.total), (1, -1, 0));
        assert_eq!(r.error.abs, 2);
        assert_eq!(r.error.relative, Some(2.0 / 3.0));
    }
}
