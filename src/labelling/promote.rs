//! What the pipeline found, as candidates to promote into ground truth (drafts).

use crate::analysis::AnalysisStore;
use crate::geometry::BBox;
use crate::ground_truth::{FrameRange, Label};
use crate::params::Params;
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
    let mut by_id: BTreeMap<u32, Candidate> = BTreeMap::new();
    let done = store.frames_done().min(store.records.len());
    for r in &store.records[..done] {
        let frame = r.frame_idx + 1;
        if !window.contains(frame) {
            continue;
        }
        for o in r.objects.iter().filter(|o| o.detected && !o.is_group) {
            let class = store.objects.get(&o.id).map_or(o.class, |s| s.class);
            by_id
                .entry(o.id)
                .or_insert_with(|| Candidate {
                    source_id: o.id,
                    label: Label::from(class),
                    boxes: Vec::new(),
                })
                .boxes
                .push((frame, o.bbox));
        }
    }
    by_id.into_values().collect()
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
