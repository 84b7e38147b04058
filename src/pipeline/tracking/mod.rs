//! Tracking (§3), occlusion handling (§4), recognition at first detection (§5) and counting (§6).
//!
//! Each frame:
//! 1. every live object is predicted with its Kalman filter;
//! 2. with `merge_split` on, splits and then merges are found first (see below);
//! 3. detections are associated with predictions inside each prediction's square search window
//!    (half-size `search_window`, on the bounding-box centre). Where several detections fall in a
//!    window, or several windows hold one detection, the association is the optimal one-to-one
//!    assignment (most pairs, then least total distance) — the paper only says "a detection found
//!    there corresponds";
//! 4. an associated object is updated with the detection's centre and takes its box;
//! 5. an object not detected takes its prediction as its state and increments its NotDetected
//!    counter; after `max_missed` consecutive misses it is deleted from the live list and kept,
//!    with its whole trajectory, in the list of all objects;
//! 6. every detection left over starts a new object, recognised from its box and counted.
//!
//! # Merges and splits (`merge_split`, off by default as in the paper's final system)
//!
//! A *group* is an object standing for several objects hidden in one blob, its *children*
//! (any number of them; a child may itself be a group). Groups are tracked like any object
//! (Kalman filter, search window, deletion) but are neither recognised nor counted. Children
//! are not shown while hidden; each keeps its own Kalman filter, which goes on predicting with
//! the child's velocity from before the merge, the predicted centre kept inside its group's box
//! (so a child that crosses its partner inside the group comes out on the far side).
//!
//! - **Merge.** Two or more visible objects not yet associated this frame whose predicted
//!   centres are within `merge_distance` of the centroid of one bigger blob, or inside that
//!   blob's box, and for each of which that blob is the nearest: if one of them is a group
//!   (the one with most children), it takes the others in as further children and follows the
//!   blob — so a newly appeared object walking into a group, or a group into a group, keeps its
//!   identity (nothing is flattened). Otherwise a new group is made from the blob, with those
//!   objects as its children, if each of them has been detected at least
//!   [`MIN_DETECTIONS_TO_GROUP`] times (a one-frame fragment of an object re-joining it is not a
//!   merge).
//! - **Split.** Two or more blobs, each smaller than the group's last blob, whose centroids lie
//!   within `merge_distance` of the group's predicted box (a blob that another visible object
//!   predicts better is left to that object). The children are given those blobs by an optimal
//!   one-to-one assignment on predicted position (distance over the child's box diagonal) and
//!   size (|ln| of the area ratio, the paper's area metric; pairs whose areas differ by more
//!   than [`MAX_SPLIT_AREA_RATIO`] are not made); it is a split when at least two blobs get a
//!   child. Children left over (more children than blobs) go with the blob that suits them best. A blob with one child: that child is
//!   detected there again, with its old id. A blob with several: they stay a group — the one
//!   with the most children continues the old group (a partial split: one child of three leaves,
//!   the other two stay the group), any other becomes a new group. The old group ends when no
//!   blob keeps two of its children. Blobs with no child are left to the usual association
//!   (and become new objects).
//!
//! Every merge and split is kept as a [`GroupLink`] (group, child, frame of the merge, frame
//! of the split) in both objects' [`ObjectRecord::links`]; [`ObjectRecord::children`] and
//! [`ObjectRecord::parents`] list the ids ([`links_at`] gives every link of a frame). In each
//! frame, a visible group's [`TrackObservation::children`] are its children then (direct ones:
//! a child may be a group) and [`TrackObservation::hidden`] every object hidden in it at any
//! depth, with its estimated box (what to draw the group-to-child links to).
//!
//! # Layout
//!
//! [`records`] the values a run produces (observations, records, links, counts);
//! [`tracker`] the [`Tracker`] and its frame step; [`groups`] merges and splits; `blob_mates`
//! slices of one blob never seen apart, counted once;
//! [`assignment`] the optimal assignment and distances; [`kalman`] the filter.

pub mod appearance;
pub mod assignment;
mod axes;
mod blob_mates;
pub mod fragments;
mod groups;
pub mod kalman;
pub mod records;
mod reid;
pub mod sizes;
#[cfg(test)]
mod tests;
pub mod tracker;

pub use assignment::assign;
pub use groups::{MAX_SPLIT_AREA_RATIO, MIN_DETECTIONS_TO_GROUP};
pub use records::{
    links_at, superseded_boxes, Counts, FragmentLink, GroupLink, HiddenObject, ObjectRecord,
    TrackObservation, TrajectoryPoint,
};
pub use tracker::Tracker;
