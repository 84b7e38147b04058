//! One wide thing is not two people: objects born in one frame from slices of one blob (cut by
//! `split_wide_after` as wide enough for two or three people) are *blob mates* while, in every
//! frame after, they are both slices of one blob or both undetected; mates to the end are
//! counted once ([`super::records::ObjectRecord::same_blob_as`]). People walking side by side
//! part now and then (PETS persons 11 and 12 are slices of one blob in 254 of their 301 common
//! frames) and stay two; on vtest.avi the man at the parked car's open boot (frames 746–765)
//! is one.

use super::tracker::{Track, Tracker};
use crate::pipeline::blobs::Blob;
use std::collections::HashMap;

impl Tracker {
    /// Objects born in this frame from slices of one blob (`born`: id and blob) become blob
    /// mates; mates stay so while, in every frame, both are slices of one blob or neither is
    /// detected ([`super::records::ObjectRecord::same_blob_as`]).
    pub(super) fn follow_blob_mates(
        &mut self,
        detections: &[Blob],
        sliced: &[(usize, bool)],
        born: &[(u32, usize)],
    ) {
        for &(id, blob) in born {
            let mates: Vec<u32> = born
                .iter()
                .filter(|&&(o, b)| b == blob && o != id)
                .map(|&(o, _)| o)
                .collect();
            if let Some(t) = self.live.iter_mut().find(|t| t.record.id == id) {
                t.record.blob_mates = mates;
            }
        }
        if self.live.iter().all(|t| t.record.blob_mates.is_empty()) {
            return;
        }
        // Where each live object is this frame: not detected (None), detected whole
        // (Some(None)) or a slice of blob b (Some(Some(b))).
        let piece = |t: &Track| -> Option<Option<usize>> {
            if t.missed > 0 {
                return None;
            }
            let j = detections.iter().position(|d| d.bbox == t.bbox);
            Some(j.and_then(|j| sliced.get(j)).filter(|s| s.1).map(|s| s.0))
        };
        let pieces: HashMap<u32, Option<Option<usize>>> =
            self.live.iter().map(|t| (t.record.id, piece(t))).collect();
        // The test is symmetric: each mate drops the other in the same frame (a mate that has
        // ended keeps this one in its record, and a link must be mutual to count).
        for t in self
            .live
            .iter_mut()
            .filter(|t| !t.record.blob_mates.is_empty())
        {
            let mine = pieces[&t.record.id];
            t.record.blob_mates.retain(|m| {
                let theirs = pieces.get(m).copied().flatten();
                match (mine, theirs) {
                    (None, None) => true,
                    (Some(Some(a)), Some(Some(b))) => a == b,
                    _ => false,
                }
            });
        }
    }

    /// Once the clip is over: of objects that were blob mates to the end, each counts as the
    /// first of them ([`super::records::ObjectRecord::same_blob_as`]).
    pub(super) fn count_blob_mates_once(&mut self) {
        let finished: HashMap<u32, Vec<u32>> = self
            .finished
            .iter()
            .filter(|r| r.counted())
            .map(|r| (r.id, r.blob_mates.clone()))
            .collect();
        for r in &mut self.finished {
            if !finished.contains_key(&r.id) {
                continue;
            }
            let mutual = |m: &u32| finished.get(m).is_some_and(|theirs| theirs.contains(&r.id));
            let Some(&head) = r.blob_mates.iter().filter(|m| mutual(m)).min() else {
                continue;
            };
            if head < r.id {
                r.same_blob_as = Some(head);
                self.counts.remove(r.class);
            }
        }
        for r in &mut self.finished {
            r.blob_mates.clear();
        }
    }
}
