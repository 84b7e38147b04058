//! An analysis's results as predictions for the evaluation (what `tracks.txt` holds).

use super::AnalysisStore;
use crate::ground_truth::mot::{Detection, Predictions};

/// The detected objects of an analysis as MOTChallenge-style predictions (1-based frames),
/// for scoring against ground truth.
pub fn predictions(store: &AnalysisStore) -> Predictions {
    let records = &store.records[..store.frames_done().min(store.records.len())];
    // Objects confirmed at some point are written from their first frame, with their class at
    // the end (as `track` writes tracks.txt), a group as its children's boxes; the others not
    // at all. A tentative object re-identified as an earlier one is written with that one's id.
    let id_of = |id: u32| store.aliases.get(&id).copied().unwrap_or(id);
    let mut confirmed = std::collections::HashSet::new();
    let mut final_class = std::collections::HashMap::new();
    for r in records {
        for o in &r.objects {
            if o.confirmed {
                confirmed.insert(id_of(o.id));
            }
            for (id, _, class) in o.written_boxes() {
                final_class.insert(id_of(id), class);
            }
        }
    }
    let mut detections = Vec::new();
    for r in records {
        for o in &r.objects {
            for (id, bbox, class) in o.written_boxes() {
                let id = id_of(id);
                if !confirmed.contains(&id) {
                    continue;
                }
                detections.push(Detection {
                    frame: r.frame_idx + 1,
                    id,
                    bbox,
                    class: Some(final_class.get(&id).copied().unwrap_or(class)),
                    conf: 1.0,
                });
            }
        }
    }
    Predictions {
        detections,
        clip: None,
    }
}
