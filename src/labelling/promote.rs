//! What the pipeline found, as candidates to promote into ground truth (drafts).

use super::keyframes::{put_keyframe, simplify_keyframes};
use crate::analysis::smooth::{smooth_track, upper_median_x, SmoothParams, TrackBox};
use crate::analysis::AnalysisStore;
use crate::geometry::BBox;
use crate::ground_truth::{FrameRange, GtObject, Label};
use crate::params::Params;
use crate::{Error, Result};
use std::collections::BTreeMap;

/// A box the pipeline found, to promote into ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The pipeline's id (objects with the same id become one ground-truth object).
    pub source_id: u32,
    pub label: Label,
    /// (1-based frame, box).
    pub boxes: Vec<(usize, BBox)>,
}

/// Boxes whose IoU with an existing ground-truth box of the same frame is at least this are
/// not promoted (they are already labelled).
pub const PROMOTE_SKIP_IOU: f64 = 0.5;

/// Promoted boxes become keyframes only where linear interpolation between the keyframes kept
/// would be off by more than this (IoU with the pipeline's box below it); the others become
/// interpolated boxes, so that correcting a keyframe corrects the frames around it.
pub const PROMOTE_KEYFRAME_IOU: f64 = 0.9;

/// The pipeline's tracked objects in `window` (1-based frames) as candidates: the frames where
/// each was detected, with its final class; groups (boxes of several objects) are left out.
pub fn track_candidates(store: &AnalysisStore, window: FrameRange) -> Vec<Candidate> {
    track_candidates_with(store, window, false)
        .into_iter()
        .map(|c| c.candidate())
        .collect()
}

/// [`track_candidates`] shaped like a labeller's boxes: each track smoothed over every frame
/// the analysis has of it (before and after `window`, a whole-clip analysis knows the track's
/// future; see [`crate::analysis::smooth`]), then cut to `window`. The analysis keeps its raw
/// boxes; these are for drafts.
pub fn smoothed_track_candidates(
    store: &AnalysisStore,
    window: FrameRange,
    p: &SmoothParams,
) -> Vec<Candidate> {
    let all = FrameRange {
        first: 1,
        last: usize::MAX,
    };
    let mut out = track_candidates_with(store, all, true);
    for c in &mut out {
        let smoothed = smooth_track(&c.track, p);
        c.boxes = c
            .track
            .iter()
            .zip(smoothed)
            .filter(|(b, _)| window.contains(b.frame))
            .map(|(b, s)| (b.frame, s))
            .collect();
    }
    out.retain(|c| !c.boxes.is_empty());
    out.into_iter().map(|c| c.candidate()).collect()
}

/// A candidate with its track's boxes and their blobs' centroids.
struct TrackCandidate {
    source_id: u32,
    label: Label,
    boxes: Vec<(usize, BBox)>,
    track: Vec<TrackBox>,
}

impl TrackCandidate {
    fn candidate(self) -> Candidate {
        Candidate {
            source_id: self.source_id,
            label: self.label,
            boxes: self.boxes,
        }
    }
}

fn track_candidates_with(
    store: &AnalysisStore,
    window: FrameRange,
    centroids: bool,
) -> Vec<TrackCandidate> {
    let mut by_id: BTreeMap<u32, TrackCandidate> = BTreeMap::new();
    let done = store.frames_done().min(store.records.len());
    for r in &store.records[..done] {
        let frame = r.frame_idx + 1;
        if !window.contains(frame) {
            continue;
        }
        for o in r.objects.iter().filter(|o| o.detected && !o.is_group) {
            let class = store.objects.get(&o.id).map_or(o.class, |s| s.class);
            let c = by_id.entry(o.id).or_insert_with(|| TrackCandidate {
                source_id: o.id,
                label: Label::from(class),
                boxes: Vec::new(),
                track: Vec::new(),
            });
            c.boxes.push((frame, o.bbox));
            if centroids {
                // The blob the box is (the tracker may have cut it): the one it overlaps most.
                let centroid = r
                    .detections
                    .iter()
                    .map(|d| (d.bbox.iou(&o.bbox), d.centroid))
                    .max_by(|a, b| a.0.total_cmp(&b.0))
                    .filter(|(iou, _)| *iou >= 0.9)
                    .map(|(_, c)| c);
                c.track.push(TrackBox {
                    frame,
                    bbox: o.bbox,
                    centroid,
                    // A person's head and trunk (a car's upper half is its roof, which a
                    // perspective view puts apart from its middle).
                    upper_median_x: (class == crate::class::Class::Pedestrian)
                        .then(|| upper_median_x(&r.mask, &o.bbox))
                        .flatten(),
                });
            }
        }
    }
    by_id.into_values().collect()
}

/// What one candidate became in [`Editor::promote_into`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Promoted {
    /// The pipeline's id.
    pub source_id: u32,
    /// The ground-truth object.
    pub id: u32,
    /// An existing draft was extended (else `id` is new).
    pub extended: bool,
}

/// New versions of objects (`None`: removed), by id.
pub(super) type Changed = Vec<(u32, Option<GtObject>)>;

/// What promoting `candidates` changes in `objects` (see [`crate::labelling::Editor::promote_into`]):
/// the new or extended objects, and what each candidate became. `frames`: the clip's frame
/// count; `next`: the id of the first new object.
pub(super) fn promote_objects(
    objects: &BTreeMap<u32, GtObject>,
    frames: Option<usize>,
    next: u32,
    candidates: &[Candidate],
    into: &BTreeMap<u32, u32>,
) -> Result<(Changed, Vec<Promoted>)> {
    let usable =
        |b: &BBox| [b.x, b.y, b.w, b.h].iter().all(|v| v.is_finite()) && b.w > 0.0 && b.h > 0.0;
    let mut next = next;
    let mut after: Vec<(u32, Option<GtObject>)> = Vec::new();
    let mut out = Vec::new();
    // Objects that a source id extends already, or that one of these candidates took.
    let mut claimed: std::collections::BTreeSet<u32> = into.values().copied().collect();
    for c in candidates {
        let mapped = into.get(&c.source_id).and_then(|id| objects.get(id));
        // A track that is an object labelled already (its box over the object's, the same
        // label, in a frame both have) extends that object rather than start another: a car
        // boxed by hand in frame 1 and its track promoted over 1–100 are one object.
        let adopted = match mapped {
            Some(_) => None,
            None => same_object(objects, c, &claimed),
        };
        if let Some(id) = adopted {
            claimed.insert(id);
        }
        let existing = mapped.or(adopted.and_then(|id| objects.get(&id))).cloned();
        let extended = existing.is_some();
        let mut o = existing.unwrap_or_else(|| {
            let mut o = GtObject::new(next, c.label);
            o.draft = true;
            o
        });
        let before = o.boxes.len();
        for &(frame, bbox) in &c.boxes {
            if frame == 0 || frames.is_some_and(|n| frame > n) {
                return Err(Error::Invalid(format!(
                    "track {}: frame {frame} is outside the clip",
                    c.source_id
                )));
            }
            if !usable(&bbox) || o.box_at(frame).is_some() {
                continue;
            }
            let taken = objects.values().any(|g| {
                g.id != o.id
                    && g.box_at(frame)
                        .is_some_and(|b| b.bbox.iou(&bbox) >= PROMOTE_SKIP_IOU)
            });
            if !taken {
                put_keyframe(&mut o, frame, bbox);
                if let Some(b) = o.boxes.iter_mut().find(|b| b.frame == frame) {
                    // The pipeline's box, not checked by a person: an estimate, also in an
                    // object labelled by hand that it extends.
                    b.estimate = o.draft || adopted.is_some();
                }
            }
        }
        if o.boxes.len() > before {
            // (an object already corrected keeps every keyframe it has)
            if o.draft {
                simplify_keyframes(&mut o, PROMOTE_KEYFRAME_IOU);
            }
            out.push(Promoted {
                source_id: c.source_id,
                id: o.id,
                extended,
            });
            if !extended {
                next += 1;
            }
            after.push((o.id, Some(o)));
        }
    }
    Ok((after, out))
}

/// The object of `objects` (not `claimed`) that candidate `c` is: one with the same label whose
/// box in a frame of the candidate's overlaps the candidate's there (IoU ≥
/// [`PROMOTE_SKIP_IOU`]), the earliest such frame deciding.
fn same_object(
    objects: &BTreeMap<u32, GtObject>,
    c: &Candidate,
    claimed: &std::collections::BTreeSet<u32>,
) -> Option<u32> {
    let mut boxes: Vec<&(usize, BBox)> = c.boxes.iter().collect();
    boxes.sort_by_key(|(f, _)| *f);
    boxes.into_iter().find_map(|&(frame, bbox)| {
        objects
            .values()
            .filter(|g| g.label == c.label && !claimed.contains(&g.id))
            .find(|g| {
                g.box_at(frame)
                    .is_some_and(|b| b.bbox.iou(&bbox) >= PROMOTE_SKIP_IOU)
            })
            .map(|g| g.id)
    })
}

/// The pipeline's detections (components after the area filter) in `frame` (1-based), each its
/// own candidate, classed by the paper's aspect-ratio rule.
pub fn detection_candidates(
    store: &AnalysisStore,
    frame: usize,
    params: &Params,
) -> Vec<Candidate> {
    let Some(r) = frame.checked_sub(1).and_then(|k| store.record(k)) else {
        return Vec::new();
    };
    r.detections
        .iter()
        .enumerate()
        .map(|(i, d)| Candidate {
            source_id: i as u32 + 1,
            label: Label::from(crate::pipeline::classify::classify(&d.bbox, params)),
            boxes: vec![(frame, d.bbox)],
        })
        .collect()
}
