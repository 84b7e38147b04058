//! Editing ground truth: every labelling action as an operation on a [`GroundTruth`], with undo
//! and redo for the whole session. No GUI here: the app's label mode calls these, and tests and
//! scripts can too.
//!
//! Every operation is one undoable [`Editor`] step that records, for each object it touched,
//! the object before and after (so undo restores exactly, whatever the operation). Operations
//! check their input and refuse with [`Error::Invalid`] (unknown id, empty box, frame outside
//! the clip) without changing anything.
//!
//! Keyframes and interpolation: boxes placed by hand are keyframes. [`Editor::interpolate`]
//! fills the frames between consecutive keyframes of an object with interpolated boxes. Editing
//! an interpolated box makes it a keyframe, and changing a keyframe recomputes the interpolated
//! boxes on either side of it (a gap with no interpolated box is left alone: an object may leave
//! the view and come back).
//!
//! Drafts: [`Editor::promote`] turns the pipeline's tracks or detections into ground truth marked
//! [`GtObject::draft`]; any edit of such an object, or [`Editor::accept`], clears the mark.

mod editor;
pub mod follow;
mod keyframes;
pub mod objects;
pub mod project;
mod promote;
pub mod session;

pub use editor::Editor;
pub use keyframes::simplify_keyframes;
pub use keyframes::SPREAD_FRAMES;
pub use promote::{
    detection_candidates, smoothed_track_candidates, track_candidates, Candidate, Promoted,
    PROMOTE_KEYFRAME_IOU, PROMOTE_SKIP_IOU,
};
