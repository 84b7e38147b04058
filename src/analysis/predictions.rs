//! An analysis's results as predictions for the evaluation (what `tracks.txt` holds).

use super::AnalysisStore;
use crate::ground_truth::mot::{Detection, Predictions};

/// The detected objects of an analysis as MOTChallenge-style predictions (1-based frames),
/// for scoring against ground truth.
pub fn predictions(store: &AnalysisStore) -> Predictions {
    let mut detections = Vec::new();
    for r in &store.records[..store.frames_done().min(store.records.len())] {
        for o in r.objects.iter().filter(|o| o.detected) {
            detections.push(Detection {
                frame: r.frame_idx + 1,
                id: o.id,
                bbox: o.bbox,
                class: Some(o.class),
                conf: 1.0,
            });
        }
    }
    Predictions {
        detections,
        clip: None,
    }
}
