//! A/B comparison of two analyses of the same clip: the frames where they disagree.

use crate::analysis::AnalysisStore;
use crate::class::Class;
use crate::pipeline::tracker::assign;

/// How two analyses disagree in one frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Difference {
    /// An object detected by A with nothing of B's overlapping it.
    OnlyA { id: u32, class: Class },
    /// An object detected by B with nothing of A's overlapping it.
    OnlyB { id: u32, class: Class },
    /// The same object (overlapping boxes) with different classes.
    Class {
        a_id: u32,
        b_id: u32,
        a: Class,
        b: Class,
    },
    /// A's object is now matched with another of B's ids than in the frame before.
    IdSwitch {
        a_id: u32,
        b_before: u32,
        b_now: u32,
    },
}

/// The differences of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameDifferences {
    pub frame_idx: usize,
    pub differences: Vec<Difference>,
}

/// Compares the detected objects of `a` and `b` frame by frame: one-to-one matching on IoU
/// (≥ `iou`, optimal assignment), over the frames both have.
pub fn differences(a: &AnalysisStore, b: &AnalysisStore, iou: f64) -> Vec<FrameDifferences> {
    let mut out = Vec::new();
    let mut last_match: std::collections::HashMap<u32, u32> = std::collections::HashMap::new();
    let n = a.frames_done().min(b.frames_done());
    for k in 0..n {
        let (Some(ra), Some(rb)) = (a.record(k), b.record(k)) else {
            break;
        };
        let da: Vec<_> = ra
            .objects
            .iter()
            .filter(|o| o.detected && !o.is_group)
            .collect();
        let db: Vec<_> = rb
            .objects
            .iter()
            .filter(|o| o.detected && !o.is_group)
            .collect();
        let pairs = assign(da.len(), db.len(), |i, j| {
            let v = da[i].bbox.iou(&db[j].bbox);
            (v >= iou).then_some(1.0 - v)
        });
        let mut diffs = Vec::new();
        let mut used_a = vec![false; da.len()];
        let mut used_b = vec![false; db.len()];
        for &(i, j) in &pairs {
            used_a[i] = true;
            used_b[j] = true;
            let (oa, ob) = (da[i], db[j]);
            if oa.class != ob.class {
                diffs.push(Difference::Class {
                    a_id: oa.id,
                    b_id: ob.id,
                    a: oa.class,
                    b: ob.class,
                });
            }
            if let Some(&before) = last_match.get(&oa.id) {
                if before != ob.id {
                    diffs.push(Difference::IdSwitch {
                        a_id: oa.id,
                        b_before: before,
                        b_now: ob.id,
                    });
                }
            }
            last_match.insert(oa.id, ob.id);
        }
        for (o, _) in da.iter().zip(&used_a).filter(|(_, used)| !**used) {
            diffs.push(Difference::OnlyA {
                id: o.id,
                class: o.class,
            });
        }
        for (o, _) in db.iter().zip(&used_b).filter(|(_, used)| !**used) {
            diffs.push(Difference::OnlyB {
                id: o.id,
                class: o.class,
            });
        }
        if !diffs.is_empty() {
            out.push(FrameDifferences {
                frame_idx: k,
                differences: diffs,
            });
        }
    }
    out
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Difference::OnlyA { id, class } => write!(f, "{class} {id} found by A only"),
            Difference::OnlyB { id, class } => write!(f, "{class} {id} found by B only"),
            Difference::Class { a_id, b_id, a, b } => {
                write!(f, "A's {a_id} is a {a}, B's {b_id} a {b}")
            }
            Difference::IdSwitch {
                a_id,
                b_before,
                b_now,
            } => {
                write!(
                    f,
                    "id switch: A's {a_id} was B's {b_before}, now B's {b_now}"
                )
            }
        }
    }
}

pub use crate::analysis::predictions;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{AnalysisEvent, AnalysisHandle, Request};
    use crate::Params;

    fn analyse(params: Params) -> AnalysisStore {
        let spec = crate::video::synth::three_objects_scene(None);
        let h = AnalysisHandle::start(Request::source(Box::new(spec.source())), params, || {});
        let mut store = AnalysisStore::default();
        let mut done = false;
        // The 220-frame synthetic clip takes well under a second; a hung analysis fails the
        // test with this message instead of blocking the whole run.
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
        while !done {
            assert!(
                std::time::Instant::now() < deadline,
                "the analysis of the synthetic clip did not finish within 120 s ({} frames done)",
                store.frames_done()
            );
            for e in h.drain() {
                done |= matches!(e, AnalysisEvent::Finished { .. } | AnalysisEvent::Failed(_));
                store.apply(e);
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        store
    }

    #[test]
    fn a_b_differences_on_a_synthetic_clip() {
        let a = analyse(Params::paper());
        // Two independent runs with the same parameters agree (the analysis is deterministic).
        let again = analyse(Params::paper());
        assert!(
            differences(&a, &again, 0.5).is_empty(),
            "the same parameters agree with themselves"
        );
        // B: everything a car (the pedestrian and the bike change class).
        let mut b = a.clone();
        b.reclassify(&Params {
            car_max_ratio: 5.0,
            pedestrian_min_ratio: 6.0,
            ..Params::paper()
        });
        let d = differences(&a, &b, 0.5);
        let classes: std::collections::BTreeSet<(Class, Class)> = d
            .iter()
            .flat_map(|f| f.differences.iter())
            .filter_map(|x| match x {
                Difference::Class { a, b, .. } => Some((*a, *b)),
                _ => None,
            })
            .collect();
        assert_eq!(
            classes,
            [(Class::Bike, Class::Car), (Class::Pedestrian, Class::Car)]
                .into_iter()
                .collect()
        );
        // B: a minimum area above the bike's (540 px) and the pedestrian's (432 px) sizes.
        let c = analyse(Params {
            min_area: 800,
            ..Params::paper()
        });
        let d = differences(&a, &c, 0.5);
        let only_a: std::collections::BTreeSet<Class> = d
            .iter()
            .flat_map(|f| f.differences.iter())
            .filter_map(|x| match x {
                Difference::OnlyA { class, .. } => Some(*class),
                _ => None,
            })
            .collect();
        assert!(
            only_a.contains(&Class::Bike) && only_a.contains(&Class::Pedestrian),
            "{only_a:?}"
        );
        assert!(d
            .iter()
            .flat_map(|f| f.differences.iter())
            .all(|x| !matches!(x, Difference::OnlyB { .. })));
        // The first frame listed is the bike's first frame (30).
        assert_eq!(d[0].frame_idx, 30);
    }

    #[test]
    fn predictions_are_one_based() {
        let a = analyse(Params::paper());
        let p = predictions(&a);
        assert!(p.detections.iter().all(|d| d.frame >= 1 && d.frame <= 220));
        assert_eq!(
            p.detections.iter().filter(|d| d.frame == 1).count(),
            1,
            "the car alone in frame 1"
        );
    }
}
