//! Label mode: drawing and editing ground truth on the view, the labelling side panel, and the
//! autosave of the clip's label file.
//!
//! The edits themselves are [`trafficscope::labelling::Editor`] operations (pure, undoable); this
//! module turns pointer gestures and keys into them, saves the result by itself within two
//! seconds of a change (atomically, the previous version kept as `<file>.bak`, through
//! [`trafficscope::ground_truth::store`]), and asks the user what to do when the file on disk
//! changed under it or is damaged.

use super::clip::Clip;
use super::settings::Settings;
use egui::Pos2;
use std::path::{Path, PathBuf};
use std::time::Instant;
use trafficscope::geometry::BBox;
use trafficscope::ground_truth::store::LabelFile;
use trafficscope::ground_truth::{self, ClipInfo, Label};
use trafficscope::labelling::Editor;

use trafficscope::labelling::session::{self, SaveOutcome};
pub use trafficscope::labelling::session::{LabelSession as Labels, SAVE_QUIET};

/// Every labelling action.
#[derive(Debug, Clone, PartialEq)]
pub enum LabelCmd {
    ToggleMode,
    /// A new object with the current class, in a 1-based frame.
    Draw {
        frame: usize,
        bbox: BBox,
    },
    /// Move or resize (or place) a box of an existing object.
    SetBox {
        id: u32,
        frame: usize,
        bbox: BBox,
        coalesce: Option<u64>,
    },
    Select(Option<u32>),
    /// Select an object from the list (showing its first frame when it has no box here nor
    /// within the panel's Propagate N frames, see [`objects::pick`]).
    Pick(u32),
    /// The selected object's previous / next keyframe, or its start / end.
    Jump(trafficscope::labelling::objects::Jump),
    /// The selected object's class, or the class of new boxes when none is selected.
    SetLabel(Label),
    DeleteBox,
    DeleteObject,
    /// Copy the selected box (all boxes when `all` or nothing is selected) to the next frame,
    /// and go there.
    CopyToNext {
        all: bool,
    },
    /// Copy the selected box to the next (previous when negative) N frames.
    Propagate(i64),
    Interpolate {
        all: bool,
    },
    /// The selected object as a straight line between its first and last box.
    Straighten,
    /// Every draft as a straight line between its first and last box (they stay drafts).
    StraightenDrafts,
    /// The pipeline's tracks as drafts: on this frame, in the label panel's window, or in the
    /// next frames from this one.
    PromoteTracks {
        frames: Promote,
    },
    /// The pipeline's detections on this frame as drafts.
    PromoteDetections,
    Split,
    /// Join this object into the selected one.
    Join(u32),
    /// Give the selected object this id (joins when taken).
    SetId(u32),
    Accept {
        all: bool,
    },
    Undo,
    Redo,
    Import(PathBuf),
    ImportDialog,
    Export(PathBuf, ground_truth::Format),
    ExportDialog(ground_truth::Format),
    SaveAsDialog,
    SaveAs(PathBuf),
    Resolve(Resolution),
}

/// Which frames' tracks [`LabelCmd::PromoteTracks`] promotes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Promote {
    /// This frame (R); with a draft selected, its track's box here, added to it.
    Here,
    /// The label panel's window (Shift+R; by default the evaluation window as chosen).
    Window,
    /// The panel's *Propagate N frames* from this one on (Ctrl+R): drafts for the frames about
    /// to be labelled, with no window to set.
    Ahead,
}

/// Answers to the questions about the label file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resolution {
    /// Changed on disk: write ours over it (the disk version becomes the backup).
    Overwrite,
    /// Changed on disk: take the disk version (ours stays in the undo history).
    TakeDisk,
    /// Damaged, or changed since we saved it: use the backup.
    UseBackup,
    /// Damaged: start with no labels (the damaged file is kept as `<file>.damaged`).
    StartEmpty,
    /// Keep things as they are.
    Dismiss,
}

/// A question about the label file, shown in a window until answered.
#[derive(Debug, Clone, PartialEq)]
pub enum Question {
    /// A save found that the file changed since it was loaded or saved here: by another
    /// program, or (`by_app`) by Trafficscope itself — what it saved there last for another clip
    /// or in another window.
    ChangedWhileOpen { path: PathBuf, by_app: bool },
    /// The file opened is not what Trafficscope saved there last.
    ChangedSinceLastSave { path: PathBuf, has_backup: bool },
    /// The file does not parse. `editing`: the label file the clip had open when it was asked
    /// for (another one, which "Leave it" keeps editing), if any.
    Damaged {
        path: PathBuf,
        message: String,
        backup_ok: bool,
        editing: Option<PathBuf>,
    },
}

/// Label-mode state of the app.
#[derive(Debug, Clone)]
pub struct LabelState {
    pub mode: bool,
    /// The selected ground-truth object.
    pub selected: Option<u32>,
    /// The class of new boxes.
    pub new_label: Label,
    /// The user picked the class of new boxes (else it follows the clip: its labels, or what
    /// the pipeline sees most).
    pub class_chosen: bool,
    /// How far F / Shift+F propagate.
    pub propagate_n: i64,
    pub gesture: Option<Gesture>,
    pub gesture_seq: u64,
    pub question: Option<Question>,
    /// What the last action did (shown in the panel).
    pub message: Option<String>,
    /// Text of the "change id" field.
    pub id_text: String,
    /// The object `id_text` was filled in for: the field starts as the selected object's id
    /// whenever the selection changes, however it was made (a click on the frame, a drag, the
    /// list, a lane, a split).
    pub id_text_of: Option<u32>,
    /// The frames Shift+R promotes (1-based, inclusive), when chosen in the panel; else the
    /// evaluation window as chosen.
    pub draft_window: Option<(usize, usize)>,
    /// Which draft each pipeline track was promoted into (track id → object id): promoting the
    /// track again extends that draft.
    pub draft_sources: std::collections::BTreeMap<u32, u32>,
}

impl Default for LabelState {
    fn default() -> Self {
        Self {
            mode: false,
            selected: None,
            new_label: Label::Car,
            class_chosen: false,
            propagate_n: 10,
            gesture: None,
            gesture_seq: 0,
            question: None,
            message: None,
            id_text: String::new(),
            id_text_of: None,
            draft_window: None,
            draft_sources: Default::default(),
        }
    }
}

/// A pointer gesture on the view in label mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gesture {
    pub kind: GestureKind,
    /// Where it started, image pixels.
    pub start: Pos2,
    /// The box as it is now (drawn while the gesture lasts).
    pub current: BBox,
    /// Undo key: the whole gesture is one step.
    pub key: u64,
    /// Shift was held: a drawn box becomes the selected object's box in this frame.
    pub for_selected: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GestureKind {
    Draw,
    Move {
        id: u32,
        orig: BBox,
    },
    /// `edges`: which of left, top, right, bottom follow the pointer.
    Resize {
        id: u32,
        orig: BBox,
        edges: [bool; 4],
    },
}

pub use session::default_label_path;

/// Where labels go when the clip's folder cannot be written: the app's data folder, in a file
/// keyed by the clip's full path (two clips of one name never share it).
pub fn fallback_label_path(clip: &Clip) -> Option<PathBuf> {
    session::fallback_label_path(clip.data_dir.as_deref(), &clip.path)
}

/// Where a clip's own label file goes: `ground_truth/<stem>.json` beside the clip when the
/// user can write there ([`trafficscope::files::dir_writable_by_user`]: a folder only root could
/// write, not owned by root, counts as not writable), else the app's data folder.
pub fn label_path_for(clip: &Clip) -> PathBuf {
    let name = clip.info.file_name();
    let beside = default_label_path(&clip.path, &name);
    let dir = beside.parent().unwrap_or(Path::new("."));
    if trafficscope::files::dir_writable_by_user(dir) {
        return beside;
    }
    fallback_label_path(clip).unwrap_or(beside)
}

/// New boxes get the class most of the clip's labelled objects have (a pedestrian clip draws
/// pedestrians), until the user picks another.
pub fn new_boxes_like_the_labels(clip: Option<&Clip>, st: &mut LabelState) {
    let Some(gt) = clip.and_then(|c| c.ground_truth.as_ref()) else {
        return;
    };
    let mut n = [0usize; 3];
    for o in &gt.objects {
        match o.label {
            ground_truth::Label::Car => n[0] += 1,
            ground_truth::Label::Bike => n[1] += 1,
            ground_truth::Label::Pedestrian => n[2] += 1,
            ground_truth::Label::Ignore => {}
        }
    }
    let most = (0..3).max_by_key(|&i| (n[i], 3 - i)).unwrap_or(0);
    if n[most] > 0 {
        st.new_label = [
            ground_truth::Label::Car,
            ground_truth::Label::Bike,
            ground_truth::Label::Pedestrian,
        ][most];
    }
}

impl LabelState {
    /// The frames Ctrl+R promotes from 1-based `frame`: the next Propagate N, at most to the
    /// clip's last frame `count`.
    pub fn ahead(&self, frame: usize, count: usize) -> (usize, usize) {
        let n = self.propagate_n.max(1) as usize;
        (frame, (frame + n - 1).min(count.max(frame)))
    }
}

pub fn clip_info(clip: &Clip) -> ClipInfo {
    ClipInfo {
        file_name: clip.info.file_name(),
        frame_count: clip.info.frame_count,
        width: clip.info.width as u32,
        height: clip.info.height as u32,
    }
}

/// The clip's labels, created empty (saved to the default file) on the first edit.
fn ensure_labels(clip: &mut Clip) -> &mut Labels {
    if clip.labels.is_none() {
        let path = clip
            .ground_truth_path
            .clone()
            .filter(|p| ground_truth::Format::from_extension(p) == Some(ground_truth::Format::Json))
            .unwrap_or_else(|| label_path_for(clip));
        let editor = match &clip.ground_truth {
            Some(gt) => {
                let mut gt = gt.clone();
                gt.clip = Some(clip_info(clip));
                Editor::new(gt)
            }
            None => Editor::for_clip(clip_info(clip)),
        };
        clip.labels = Some(Labels::new(editor, LabelFile::new(&path)));
        clip.ground_truth_path = Some(path);
    }
    // Just set when it was None.
    clip.labels.get_or_insert_with(|| {
        Labels::new(Editor::default(), LabelFile::new(Path::new("labels.json")))
    })
}

/// After an edit: the ground truth the rest of the app reads, and the autosave timer.
pub fn labels_changed(clip: &mut Clip) {
    if let Some(l) = clip.labels.as_mut() {
        l.touched(Instant::now());
        let gt = l.editor.ground_truth();
        clip.ground_truth = Some(gt);
        clip.labels_revision += 1;
    }
}

/// What saving the labels reads and changes besides the clip: the label state (its questions),
/// the settings (what was saved last), the error shown, and the context (to come back when a
/// save is due).
pub struct SaveParts<'a> {
    pub st: &'a mut LabelState,
    pub settings: &'a mut Settings,
    pub notices: &'a mut crate::app::notices::Notices,
    pub ctx: &'a egui::Context,
}

/// Saves the labels when due (called every frame), and shows what went wrong.
pub fn autosave(clip: Option<&mut Clip>, parts: &mut SaveParts<'_>, force: bool) {
    let Some(clip) = clip else {
        return;
    };
    let fallback = fallback_label_path(clip);
    let Some(l) = clip.labels.as_mut() else {
        return;
    };
    let now = Instant::now();
    if l.is_saved() || !(force || l.due(now)) {
        if !l.is_saved() {
            // Come back when it is due.
            parts.ctx.request_repaint_after(SAVE_QUIET);
        }
        return;
    }
    if parts.st.question.is_some() {
        return;
    }
    match l.save_or_move(now, fallback) {
        SaveOutcome::Saved => {
            if let Some(s) = l.file.stamp() {
                parts.settings.remember_labels(l.file.path(), s);
                parts.ctx.request_repaint();
            }
        }
        SaveOutcome::ChangedOnDisk(path) => {
            let by_app = parts.settings.saved_here_last(&path);
            l.save_error = Some(format!(
                "not saved: {} changed on disk since it was loaded (see the question)",
                path.display()
            ));
            parts.st.question = Some(Question::ChangedWhileOpen { path, by_app });
        }
        SaveOutcome::Moved { from, to, error } => {
            clip.ground_truth_path = Some(to.clone());
            if let Some(s) = l.file.stamp() {
                parts.settings.remember_labels(&to, s);
                parts.ctx.request_repaint();
            }
            parts.notices.error("labels", format!(
                "Cannot save the labels to {} ({error}); they are saved to {} instead (File > Save labels as… to choose).",
                from.display(),
                to.display()
            ));
        }
        SaveOutcome::Failed(e) => {
            parts.notices.error("labels", format!(
                "Cannot save the labels: {e}. They are kept in memory and saving is tried again; File > Save labels as… saves them elsewhere."
            ));
        }
    }
}

/// Before the labels are replaced (another clip or label file opened, the app closing): saves
/// them, and when that cannot be done (a question about the file is pending, the file cannot be
/// written) writes them to a recovery file beside it, `<file>.unsaved.json` (else in the app's
/// data folder), and says where. Nothing typed is lost.
pub fn rescue(mut clip: Option<&mut Clip>, parts: &mut SaveParts<'_>) -> Option<String> {
    autosave(clip.as_deref_mut(), parts, true);
    let clip = clip?;
    let fallback = fallback_label_path(clip);
    let l = clip.labels.as_mut()?;
    match l.rescue(fallback)? {
        Ok(p) => {
            parts.st.question = None;
            Some(format!(
                "The labels could not be saved to {}; they are kept in {} (File > Import labels… opens them).",
                l.file.path().display(),
                p.display()
            ))
        }
        Err(e) => Some(format!("The labels could not be saved anywhere: {e}")),
    }
}

/// Applies one labelling command.
mod apply;
mod draw;
mod files;
mod input;
mod objects;
mod panel;
mod shortcuts;

pub use apply::{edit_boxes, edit_objects, label_files};
pub use draw::draw;
pub use files::{open_label_file, resolve};
pub use input::view_input;
pub use panel::{panel_ui, question_ui};
pub use shortcuts::{shortcuts, LABEL_SHORTCUTS};
