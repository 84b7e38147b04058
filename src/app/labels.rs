//! Label mode: drawing and editing ground truth on the view, the labelling side panel, and the
//! autosave of the clip's label file.
//!
//! The edits themselves are [`trafficscope::labelling::Editor`] operations (pure, undoable); this
//! module turns pointer gestures and keys into them, saves the result by itself within two
//! seconds of a change (atomically, the previous version kept as `<file>.bak`, through
//! [`trafficscope::ground_truth::store`]), and asks the user what to do when the file on disk
//! changed under it or is damaged.

use super::{theme, Clip, Command, TrafficscopeApp};
use egui::{Color32, Pos2, Rect, Stroke, StrokeKind, Vec2};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use trafficscope::ground_truth::store::{self, LabelFile, Stamp};
use trafficscope::ground_truth::{self, BoxKind, ClipInfo, FrameRange, GroundTruth, Label};
use trafficscope::labelling::{self, Editor};
use trafficscope::pipeline::BBox;

/// A change is saved this long after the last edit (a drag saves once it pauses)…
pub const SAVE_QUIET: Duration = Duration::from_millis(300);
/// …and never later than this after the first unsaved edit.
pub const SAVE_AT_MOST: Duration = Duration::from_millis(1500);
/// A save that failed is tried again after this long.
const RETRY: Duration = Duration::from_secs(2);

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
    /// The pipeline's tracks on this frame (or in the evaluation window) as drafts.
    PromoteTracks {
        window: bool,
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
    /// A save found that someone else changed the file since it was loaded or saved here.
    ChangedWhileOpen { path: PathBuf },
    /// The file opened is not what Trafficscope saved there last.
    ChangedSinceLastSave { path: PathBuf, has_backup: bool },
    /// The file does not parse.
    Damaged {
        path: PathBuf,
        message: String,
        backup_ok: bool,
    },
}

/// The clip's labels: the editor, the file they are saved to and the save state.
pub struct Labels {
    pub editor: Editor,
    pub file: LabelFile,
    /// The editor revision on disk.
    pub saved_revision: u64,
    /// When the first unsaved edit was made, and the last.
    pub dirty: Option<(Instant, Instant)>,
    pub last_saved: Option<Instant>,
    pub save_error: Option<String>,
    retry_at: Option<Instant>,
}

impl Labels {
    pub fn new(editor: Editor, file: LabelFile) -> Self {
        let saved_revision = editor.revision();
        Self {
            editor,
            file,
            saved_revision,
            dirty: None,
            last_saved: None,
            save_error: None,
            retry_at: None,
        }
    }

    pub fn is_saved(&self) -> bool {
        self.editor.revision() == self.saved_revision
    }

    /// Notes an edit (for the autosave timer).
    pub fn touched(&mut self, now: Instant) {
        if self.is_saved() {
            self.dirty = None;
            return;
        }
        self.dirty = Some(match self.dirty {
            Some((first, _)) => (first, now),
            None => (now, now),
        });
    }

    /// Whether the autosave is due.
    pub fn due(&self, now: Instant) -> bool {
        if self.is_saved() {
            return false;
        }
        if self.retry_at.is_some_and(|t| now < t) {
            return false;
        }
        match self.dirty {
            Some((first, last)) => now - last >= SAVE_QUIET || now - first >= SAVE_AT_MOST,
            None => true,
        }
    }

    /// Saves now. Errors are kept in `save_error` (and returned).
    pub fn save(&mut self, now: Instant) -> trafficscope::Result<()> {
        let gt = self.editor.ground_truth();
        let revision = self.editor.revision();
        // `ground_truth/` beside the clip is made on the first save.
        if let Some(dir) = self.file.path().parent() {
            if !dir.as_os_str().is_empty() && !dir.exists() {
                if let Err(e) = std::fs::create_dir_all(dir) {
                    let e = trafficscope::Error::io("creating the folder", dir, e);
                    self.save_error = Some(e.to_string());
                    self.retry_at = Some(now + RETRY);
                    return Err(e);
                }
            }
        }
        match self.file.save(&gt) {
            Ok(()) => {
                self.saved_revision = revision;
                self.dirty = None;
                self.last_saved = Some(now);
                self.save_error = None;
                self.retry_at = None;
                Ok(())
            }
            Err(e) => {
                self.save_error = Some(e.to_string());
                self.retry_at = Some(now + RETRY);
                Err(e)
            }
        }
    }
}

/// Label-mode state of the app.
#[derive(Debug, Clone)]
pub struct LabelState {
    pub mode: bool,
    /// The selected ground-truth object.
    pub selected: Option<u32>,
    /// The class of new boxes.
    pub new_label: Label,
    /// How far F / Shift+F propagate.
    pub propagate_n: i64,
    pub gesture: Option<Gesture>,
    pub gesture_seq: u64,
    pub question: Option<Question>,
    /// What the last action did (shown in the panel).
    pub message: Option<String>,
    /// Text of the "change id" field.
    pub id_text: String,
}

impl Default for LabelState {
    fn default() -> Self {
        Self {
            mode: false,
            selected: None,
            new_label: Label::Car,
            propagate_n: 10,
            gesture: None,
            gesture_seq: 0,
            question: None,
            message: None,
            id_text: String::new(),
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

/// The ground-truth file for a clip that has none yet: `ground_truth/<stem>.json` beside the
/// clip (the app finds it there next time).
pub fn default_label_path(clip_path: &Path, info_file_name: &str) -> PathBuf {
    let stem = Path::new(info_file_name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "labels".into());
    let dir = clip_path
        .parent()
        .map(|p| p.join("ground_truth"))
        .unwrap_or_else(|| PathBuf::from("ground_truth"));
    dir.join(format!("{stem}.json"))
}

/// Where labels go when the clip's folder cannot be written: the app's data folder.
pub fn fallback_label_path(info_file_name: &str) -> Option<PathBuf> {
    let stem = Path::new(info_file_name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())?;
    eframe::storage_dir("trafficscope").map(|d| d.join("labels").join(format!("{stem}.json")))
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
            .unwrap_or_else(|| default_label_path(&clip.path, &clip.info.file_name()));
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

/// Saves the labels when due (called every frame), and shows what went wrong.
pub fn autosave(app: &mut TrafficscopeApp, force: bool) {
    let Some(clip) = app.clip.as_mut() else {
        return;
    };
    let clip_name = clip.info.file_name();
    let Some(l) = clip.labels.as_mut() else {
        return;
    };
    let now = Instant::now();
    if l.is_saved() || !(force || l.due(now)) {
        if !l.is_saved() {
            // Come back when it is due.
            app.egui_ctx.request_repaint_after(SAVE_QUIET);
        }
        return;
    }
    if app.labelling.question.is_some() {
        return;
    }
    match l.save(now) {
        Ok(()) => {
            if let Some(s) = l.file.stamp() {
                app.settings.remember_labels(l.file.path(), s);
            }
        }
        Err(trafficscope::Error::LabelsChangedOnDisk { path }) => {
            app.labelling.question = Some(Question::ChangedWhileOpen { path });
        }
        Err(e) => {
            // The clip's folder may be read-only: save to the app's data folder instead.
            let fallback = fallback_label_path(&clip_name).filter(|f| f != l.file.path());
            let moved = fallback.and_then(|f| {
                let dir = f.parent()?.to_path_buf();
                std::fs::create_dir_all(&dir).ok()?;
                let mut file = LabelFile::new(&f);
                if f.exists() {
                    return None;
                }
                file.save(&l.editor.ground_truth()).ok()?;
                Some((file, f))
            });
            match moved {
                Some((file, f)) => {
                    let old = l.file.path().to_path_buf();
                    l.file = file;
                    l.saved_revision = l.editor.revision();
                    l.dirty = None;
                    l.last_saved = Some(now);
                    l.save_error = None;
                    clip.ground_truth_path = Some(f.clone());
                    if let Some(s) = l.file.stamp() {
                        app.settings.remember_labels(&f, s);
                    }
                    app.error = Some(format!(
                        "Cannot save the labels to {} ({e}); they are saved to {} instead (File > Save labels as… to choose).",
                        old.display(),
                        f.display()
                    ));
                }
                None => {
                    app.error = Some(format!(
                        "Cannot save the labels: {e}. They are kept in memory and saving is tried again; File > Save labels as… saves them elsewhere."
                    ));
                }
            }
        }
    }
}

/// Before the labels are replaced (another clip or label file opened, the app closing): saves
/// them, and when that cannot be done (a question about the file is pending, the file cannot be
/// written) writes them to a recovery file beside it, `<file>.unsaved.json` (else in the app's
/// data folder), and says where. Nothing typed is lost.
pub fn rescue(app: &mut TrafficscopeApp) -> Option<String> {
    autosave(app, true);
    let clip = app.clip.as_mut()?;
    let name = clip.info.file_name();
    let l = clip.labels.as_mut()?;
    if l.is_saved() {
        return None;
    }
    let gt = l.editor.ground_truth();
    let beside = {
        let p = l.file.path();
        let mut n = p.file_name().map(|n| n.to_os_string()).unwrap_or_default();
        n.push(".unsaved.json");
        p.with_file_name(n)
    };
    let candidates = [
        Some(beside),
        fallback_label_path(&name).map(|p| p.with_extension("unsaved.json")),
    ];
    let mut last_err = String::new();
    for p in candidates.into_iter().flatten() {
        if let Some(d) = p.parent() {
            let _ = std::fs::create_dir_all(d);
        }
        match store::save(&p, &gt) {
            Ok(_) => {
                l.saved_revision = l.editor.revision();
                app.labelling.question = None;
                return Some(format!(
                    "The labels could not be saved to {}; they are kept in {} (File > Import labels… opens them).",
                    l.file.path().display(),
                    p.display()
                ));
            }
            Err(e) => last_err = e.to_string(),
        }
    }
    Some(format!(
        "The labels could not be saved anywhere: {last_err}"
    ))
}

/// Applies one labelling command.
pub fn apply(app: &mut TrafficscopeApp, cmd: LabelCmd) {
    use LabelCmd as C;
    match cmd {
        C::ToggleMode => {
            app.labelling.mode = !app.labelling.mode;
            app.labelling.gesture = None;
            return;
        }
        C::ImportDialog => {
            if let Some(p) = rfd::FileDialog::new()
                .add_filter("Ground truth", &["json", "txt", "xml"])
                .add_filter("All files", &["*"])
                .pick_file()
            {
                apply(app, C::Import(p));
            }
            return;
        }
        C::ExportDialog(format) => {
            let (name, ext) = match format {
                ground_truth::Format::Json => ("labels.json", "json"),
                ground_truth::Format::Cvat => ("labels.xml", "xml"),
                _ => ("gt.txt", "txt"),
            };
            if let Some(p) = rfd::FileDialog::new()
                .add_filter(ext, &[ext])
                .set_file_name(name)
                .save_file()
            {
                apply(app, C::Export(p, format));
            }
            return;
        }
        C::SaveAsDialog => {
            if let Some(p) = rfd::FileDialog::new()
                .add_filter("Trafficscope labels", &["json"])
                .set_file_name("labels.json")
                .save_file()
            {
                apply(app, C::SaveAs(p));
            }
            return;
        }
        C::Resolve(r) => {
            resolve(app, r);
            return;
        }
        _ => {}
    }
    let Some(clip) = app.clip.as_mut() else {
        app.error = Some("Open a clip to label it.".into());
        return;
    };
    let frame = clip.time.frame_idx + 1;
    let st = &mut app.labelling;
    let sel = st.selected;
    let result: Result<Option<String>, String> = (|| {
        let err = |e: trafficscope::Error| e.to_string();
        match cmd {
            C::Draw { frame, bbox } => {
                let label = st.new_label;
                let l = ensure_labels(clip);
                let id = l.editor.add_object(label, frame, bbox).map_err(err)?;
                st.selected = Some(id);
                Ok(Some(format!("object {id} ({})", label.name())))
            }
            C::SetBox {
                id,
                frame,
                bbox,
                coalesce,
            } => {
                let l = ensure_labels(clip);
                l.editor.set_box(id, frame, bbox, coalesce).map_err(err)?;
                st.selected = Some(id);
                Ok(None)
            }
            C::Select(id) => {
                st.selected = id;
                st.id_text = id.map(|i| i.to_string()).unwrap_or_default();
                Ok(None)
            }
            C::SetLabel(label) => match sel {
                Some(id) => {
                    ensure_labels(clip)
                        .editor
                        .set_label(id, label)
                        .map_err(err)?;
                    Ok(Some(format!("object {id} is now {}", label.name())))
                }
                None => {
                    st.new_label = label;
                    Ok(Some(format!("new boxes are {}", label.name())))
                }
            },
            C::DeleteBox => {
                let id = sel.ok_or("select a box first")?;
                let l = ensure_labels(clip);
                l.editor.delete_box(id, frame).map_err(err)?;
                if l.editor.object(id).is_none() {
                    st.selected = None;
                }
                Ok(Some(format!("deleted the box of {id} in frame {frame}")))
            }
            C::DeleteObject => {
                let id = sel.ok_or("select an object first")?;
                ensure_labels(clip).editor.delete_object(id).map_err(err)?;
                st.selected = None;
                Ok(Some(format!("deleted object {id}")))
            }
            C::CopyToNext { all } => {
                let ids: Vec<u32> = if all {
                    Vec::new()
                } else {
                    sel.into_iter().collect()
                };
                let n = ensure_labels(clip)
                    .editor
                    .copy_boxes(&ids, frame, 1)
                    .map_err(err)?;
                clip.time
                    .apply(trafficscope::playback::TimeCommand::Step(1));
                Ok(Some(format!("copied {n} box(es) to frame {}", frame + 1)))
            }
            C::Propagate(n) => {
                let id = sel.ok_or("select a box first")?;
                let k = ensure_labels(clip)
                    .editor
                    .propagate(id, frame, n)
                    .map_err(err)?;
                Ok(Some(format!(
                    "object {id}: its box copied to {k} frame(s) {}",
                    if n >= 0 { "forward" } else { "back" }
                )))
            }
            C::Interpolate { all } => {
                let ids: Vec<u32> = if all {
                    Vec::new()
                } else {
                    vec![sel.ok_or("select an object first (Shift+I: all objects)")?]
                };
                let k = ensure_labels(clip).editor.interpolate(&ids).map_err(err)?;
                Ok(Some(format!("interpolated {k} box(es)")))
            }
            C::PromoteTracks { window } => {
                let w = if window {
                    let (a, b) = (app.eval.first, app.eval.last);
                    if a == 0 {
                        return Err("choose the window in the evaluation panel (E) first".into());
                    }
                    FrameRange::new(a, b.max(a)).map_err(err)?
                } else {
                    FrameRange::new(frame, frame).map_err(err)?
                };
                let cands = labelling::track_candidates(&clip.store, w);
                if cands.is_empty() {
                    return Err(format!(
                        "the pipeline has no tracked object in frames {w} (yet)"
                    ));
                }
                let ids = ensure_labels(clip).editor.promote(&cands).map_err(err)?;
                Ok(Some(format!(
                    "promoted {} track(s) in frames {w} as drafts",
                    ids.len()
                )))
            }
            C::PromoteDetections => {
                let cands = labelling::detection_candidates(&clip.store, frame, &clip.params);
                if cands.is_empty() {
                    return Err(format!(
                        "the pipeline has no detection in frame {frame} (yet)"
                    ));
                }
                let ids = ensure_labels(clip).editor.promote(&cands).map_err(err)?;
                Ok(Some(format!(
                    "promoted {} detection(s) as drafts",
                    ids.len()
                )))
            }
            C::Split => {
                let id = sel.ok_or("select an object first")?;
                let n = ensure_labels(clip).editor.split(id, frame).map_err(err)?;
                st.selected = Some(n);
                Ok(Some(format!(
                    "object {id} split: from frame {frame} on it is {n}"
                )))
            }
            C::Join(other) => {
                let id = sel.ok_or("select the object to keep first")?;
                ensure_labels(clip).editor.join(id, other).map_err(err)?;
                Ok(Some(format!("object {other} joined into {id}")))
            }
            C::SetId(new_id) => {
                let id = sel.ok_or("select an object first")?;
                ensure_labels(clip).editor.set_id(id, new_id).map_err(err)?;
                st.selected = Some(new_id);
                Ok(Some(format!("object {id} is now {new_id}")))
            }
            C::Accept { all } => {
                let l = ensure_labels(clip);
                let ids: Vec<u32> = if all {
                    l.editor
                        .objects()
                        .filter(|o| o.draft)
                        .map(|o| o.id)
                        .collect()
                } else {
                    vec![sel.ok_or("select an object first (Shift+Enter: all drafts)")?]
                };
                l.editor.accept(&ids).map_err(err)?;
                Ok(Some(format!("accepted {} object(s)", ids.len())))
            }
            C::Undo => {
                let l = clip.labels.as_mut().ok_or("nothing to undo")?;
                let name = l.editor.undo().ok_or("nothing to undo")?;
                Ok(Some(format!("undid: {name}")))
            }
            C::Redo => {
                let l = clip.labels.as_mut().ok_or("nothing to redo")?;
                let name = l.editor.redo().ok_or("nothing to redo")?;
                Ok(Some(format!("redid: {name}")))
            }
            C::Import(p) => {
                let gt = ground_truth::read_ground_truth(&p, &ground_truth::ReadOptions::default())
                    .map_err(err)?;
                let here = clip_info(clip);
                gt.check_fits(&here)
                    .map_err(|e| format!("{} is for another clip: {e}", p.display()))?;
                let l = ensure_labels(clip);
                l.editor.replace_objects(&gt);
                Ok(Some(format!(
                    "imported {} object(s) from {} (Ctrl+Z undoes)",
                    gt.objects.len(),
                    p.display()
                )))
            }
            C::Export(p, format) => {
                let gt = match &clip.labels {
                    Some(l) => l.editor.ground_truth(),
                    None => clip
                        .ground_truth
                        .clone()
                        .ok_or("there are no labels to export")?,
                };
                ground_truth::write_ground_truth(&p, &gt, format).map_err(err)?;
                Ok(Some(format!(
                    "exported {} object(s) to {}",
                    gt.objects.len(),
                    p.display()
                )))
            }
            C::SaveAs(p) => {
                let l = ensure_labels(clip);
                let mut file = LabelFile::new(&p);
                file.save_overwriting(&l.editor.ground_truth())
                    .map_err(err)?;
                l.file = file;
                l.saved_revision = l.editor.revision();
                l.dirty = None;
                l.last_saved = Some(Instant::now());
                clip.ground_truth_path = Some(p.clone());
                Ok(Some(format!("labels are now saved to {}", p.display())))
            }
            C::ToggleMode
            | C::ImportDialog
            | C::ExportDialog(_)
            | C::SaveAsDialog
            | C::Resolve(_) => Ok(None),
        }
    })();
    match result {
        Ok(msg) => {
            if msg.is_some() {
                st.message = msg;
            }
        }
        Err(e) => {
            st.message = Some(format!("Not done: {e}"));
        }
    }
    if clip.labels.is_some()
        && clip.labels.as_ref().map(|l| l.editor.revision()) != Some(clip.labels_seen)
    {
        clip.labels_seen = clip.labels.as_ref().map_or(0, |l| l.editor.revision());
        labels_changed(clip);
    }
    if let (Some(l), Some(id)) = (clip.labels.as_ref(), st.selected) {
        if l.editor.object(id).is_none() {
            st.selected = None;
        }
    }
}

fn resolve(app: &mut TrafficscopeApp, r: Resolution) {
    let Some(q) = app.labelling.question.take() else {
        return;
    };
    let Some(clip) = app.clip.as_mut() else {
        return;
    };
    let here = clip_info(clip);
    let outcome: Result<String, String> = match (&q, r) {
        (_, Resolution::Dismiss) => Ok(String::new()),
        (Question::ChangedWhileOpen { .. }, Resolution::Overwrite) => match clip.labels.as_mut() {
            Some(l) => {
                let gt = l.editor.ground_truth();
                match l.file.save_overwriting(&gt) {
                    Ok(()) => {
                        l.saved_revision = l.editor.revision();
                        l.dirty = None;
                        l.last_saved = Some(Instant::now());
                        Ok(format!(
                            "saved over the changed file; its version is in {}",
                            store::backup_path(l.file.path()).display()
                        ))
                    }
                    Err(e) => Err(e.to_string()),
                }
            }
            None => Ok(String::new()),
        },
        (Question::ChangedWhileOpen { .. }, Resolution::TakeDisk) => match clip.labels.as_mut() {
            Some(l) => match l.file.reload() {
                Ok(gt) => {
                    l.editor.replace_objects(&gt);
                    l.saved_revision = l.editor.revision();
                    l.dirty = None;
                    Ok("loaded the version on disk; Ctrl+Z brings yours back".into())
                }
                Err(e) => Err(e.to_string()),
            },
            None => Ok(String::new()),
        },
        (
            Question::ChangedSinceLastSave { path, .. } | Question::Damaged { path, .. },
            Resolution::UseBackup,
        ) => {
            let damaged = matches!(q, Question::Damaged { .. });
            let loaded = if damaged {
                store::restore_backup(path)
            } else {
                store::load_backup(path)
            };
            match loaded {
                Ok(loaded) => match loaded.ground_truth.check_fits(&here) {
                    Ok(()) => {
                        // The backup's labels replace the disk version (undoable); the next
                        // save keeps the disk version as the backup.
                        let file = match LabelFile::open(path) {
                            Ok((f, _)) => f,
                            Err(_) => LabelFile::new(path),
                        };
                        let mut editor = Editor::new(if damaged {
                            loaded.ground_truth.clone()
                        } else {
                            match store::load(path) {
                                Ok(l) => l.ground_truth,
                                Err(_) => loaded.ground_truth.clone(),
                            }
                        });
                        if !damaged {
                            editor.replace_objects(&loaded.ground_truth);
                        }
                        let mut labels = Labels::new(editor, file);
                        if !damaged {
                            labels.saved_revision = u64::MAX; // differs: saved soon
                            labels.touched(Instant::now());
                        }
                        clip.labels = Some(labels);
                        clip.ground_truth_path = Some(path.clone());
                        Ok(format!(
                            "using the backup {}",
                            store::backup_path(path).display()
                        ))
                    }
                    Err(e) => Err(format!("the backup is for another clip: {e}")),
                },
                Err(e) => Err(format!("the backup does not read either: {e}")),
            }
        }
        (Question::Damaged { path, .. }, Resolution::StartEmpty) => {
            let keep = path.with_file_name(format!(
                "{}.damaged",
                path.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default()
            ));
            match std::fs::read(path)
                .map_err(|e| e.to_string())
                .and_then(|b| {
                    trafficscope::output::write_atomic(&keep, &b).map_err(|e| e.to_string())
                }) {
                Ok(()) => {
                    let _ = std::fs::remove_file(path);
                    clip.labels = Some(Labels::new(Editor::for_clip(here), LabelFile::new(path)));
                    clip.ground_truth_path = Some(path.clone());
                    Ok(format!(
                        "starting with no labels; the damaged file is kept as {}",
                        keep.display()
                    ))
                }
                Err(e) => Err(format!("cannot keep the damaged file aside: {e}")),
            }
        }
        _ => Ok(String::new()),
    };
    match outcome {
        Ok(m) => {
            if !m.is_empty() {
                app.labelling.message = Some(m);
            }
        }
        Err(e) => app.error = Some(format!("Labels: {e}")),
    }
    if let Some(l) = clip.labels.as_ref() {
        clip.labels_seen = l.editor.revision();
        clip.ground_truth = Some(l.editor.ground_truth());
        clip.labels_revision += 1;
    }
}

/// Labelling shortcuts (label mode; undo and redo always).
pub fn shortcuts(app: &TrafficscopeApp, i: &mut egui::InputState, cmds: &mut Vec<Command>) {
    use egui::{Key, Modifiers};
    let mut press = |m: Modifiers, k: Key| i.consume_key(m, k);
    let mut push = |c: LabelCmd| cmds.push(Command::Label(c));
    if press(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z) || press(Modifiers::COMMAND, Key::Y) {
        push(LabelCmd::Redo);
    }
    if press(Modifiers::COMMAND, Key::Z) {
        push(LabelCmd::Undo);
    }
    if press(Modifiers::NONE, Key::A) {
        push(LabelCmd::ToggleMode);
    }
    if !app.labelling.mode {
        return;
    }
    for (k, label) in [
        (Key::Num1, Label::Car),
        (Key::Num2, Label::Bike),
        (Key::Num3, Label::Pedestrian),
        (Key::Num4, Label::Ignore),
    ] {
        if press(Modifiers::NONE, k) {
            push(LabelCmd::SetLabel(label));
        }
    }
    if press(Modifiers::SHIFT, Key::Delete) || press(Modifiers::SHIFT, Key::Backspace) {
        push(LabelCmd::DeleteObject);
    }
    if press(Modifiers::NONE, Key::Delete) || press(Modifiers::NONE, Key::Backspace) {
        push(LabelCmd::DeleteBox);
    }
    if press(Modifiers::SHIFT, Key::C) {
        push(LabelCmd::CopyToNext { all: true });
    }
    if press(Modifiers::NONE, Key::C) {
        push(LabelCmd::CopyToNext {
            all: app.labelling.selected.is_none(),
        });
    }
    let n = app.labelling.propagate_n;
    if press(Modifiers::SHIFT, Key::F) {
        push(LabelCmd::Propagate(-n));
    }
    if press(Modifiers::NONE, Key::F) {
        push(LabelCmd::Propagate(n));
    }
    if press(Modifiers::SHIFT, Key::I) {
        push(LabelCmd::Interpolate { all: true });
    }
    if press(Modifiers::NONE, Key::I) {
        push(LabelCmd::Interpolate { all: false });
    }
    if press(Modifiers::SHIFT, Key::R) {
        push(LabelCmd::PromoteTracks { window: true });
    }
    if press(Modifiers::NONE, Key::R) {
        push(LabelCmd::PromoteTracks { window: false });
    }
    if press(Modifiers::NONE, Key::D) {
        push(LabelCmd::PromoteDetections);
    }
    if press(Modifiers::NONE, Key::S) {
        push(LabelCmd::Split);
    }
    if press(Modifiers::SHIFT, Key::Enter) {
        push(LabelCmd::Accept { all: true });
    }
    if press(Modifiers::NONE, Key::Enter) {
        push(LabelCmd::Accept { all: false });
    }
}

/// The labelling shortcuts, for the help overlay and the README.
pub const LABEL_SHORTCUTS: &[(&str, &str)] = &[
    ("A", "label mode on / off"),
    (
        "Drag (label mode)",
        "draw a new box (new object, the current class)",
    ),
    (
        "Shift+drag",
        "draw the selected object's box in this frame (a keyframe)",
    ),
    (
        "Drag a box / a handle",
        "move it / resize it (makes it a keyframe)",
    ),
    (
        "Click / Shift+click",
        "select a box / join the clicked object into the selected",
    ),
    ("Right- or middle-drag", "pan the frame (label mode)"),
    (
        "1 2 3 4",
        "class: car, bike, pedestrian, ignore (of the selection, or of new boxes)",
    ),
    (
        "Delete / Shift+Delete",
        "delete the box in this frame / the whole object",
    ),
    (
        "C / Shift+C",
        "copy the selected (or all) boxes to the next frame and go there",
    ),
    (
        "F / Shift+F",
        "propagate the selected box N frames forward / back",
    ),
    (
        "I / Shift+I",
        "interpolate between keyframes: the selected / all objects",
    ),
    (
        "R / Shift+R",
        "promote the pipeline's tracks: this frame / the evaluation window",
    ),
    ("D", "promote the pipeline's detections on this frame"),
    (
        "S",
        "split the selected object here (a new id from this frame)",
    ),
    (
        "Enter / Shift+Enter",
        "accept the selected draft / all drafts",
    ),
    ("Ctrl+Z / Ctrl+Shift+Z (Ctrl+Y)", "undo / redo"),
];

/// Image → screen and back, for the view's interaction.
pub struct Mapping {
    pub image_rect: Rect,
    pub scale: f32,
    pub size: Vec2,
}

impl Mapping {
    pub fn to_screen(&self, b: &BBox) -> Rect {
        Rect::from_min_max(self.point(b.x, b.y), self.point(b.x + b.w, b.y + b.h))
    }
    fn point(&self, x: f64, y: f64) -> Pos2 {
        self.image_rect.min + Vec2::new(x as f32, y as f32) * self.scale
    }
    pub fn to_image(&self, p: Pos2) -> Pos2 {
        ((p - self.image_rect.min) / self.scale).to_pos2()
    }
    fn clamp(&self, p: Pos2) -> Pos2 {
        Pos2::new(p.x.clamp(0.0, self.size.x), p.y.clamp(0.0, self.size.y))
    }
}

fn handles(r: Rect) -> [(Pos2, [bool; 4]); 8] {
    let (l, t, rr, b) = (r.left(), r.top(), r.right(), r.bottom());
    let (cx, cy) = (r.center().x, r.center().y);
    [
        (Pos2::new(l, t), [true, true, false, false]),
        (Pos2::new(cx, t), [false, true, false, false]),
        (Pos2::new(rr, t), [false, true, true, false]),
        (Pos2::new(rr, cy), [false, false, true, false]),
        (Pos2::new(rr, b), [false, false, true, true]),
        (Pos2::new(cx, b), [false, false, false, true]),
        (Pos2::new(l, b), [true, false, false, true]),
        (Pos2::new(l, cy), [true, false, false, false]),
    ]
}

fn rect_box(a: Pos2, b: Pos2) -> BBox {
    let (x0, x1) = (a.x.min(b.x), a.x.max(b.x));
    let (y0, y1) = (a.y.min(b.y), a.y.max(b.y));
    BBox::new(x0 as f64, y0 as f64, (x1 - x0) as f64, (y1 - y0) as f64)
}

const HANDLE: f32 = 7.0;

/// Pointer input on the view in label mode: draw, select, move, resize, join. Pushes commands.
pub fn view_input(
    app: &mut TrafficscopeApp,
    response: &egui::Response,
    m: &Mapping,
    cmds: &mut Vec<Command>,
) {
    let Some(clip) = app.clip.as_ref() else {
        return;
    };
    let frame = clip.time.frame_idx + 1;
    let shift = response.ctx.input(|i| i.modifiers.shift);
    let st = &mut app.labelling;
    let boxes: Vec<(u32, BBox)> = clip
        .labels
        .as_ref()
        .map(|l| {
            l.editor
                .boxes_at(frame)
                .iter()
                .map(|(o, b)| (o.id, b.bbox))
                .collect()
        })
        .or_else(|| {
            clip.ground_truth.as_ref().map(|g| {
                g.objects
                    .iter()
                    .filter_map(|o| o.box_at(frame).map(|b| (o.id, b.bbox)))
                    .collect()
            })
        })
        .unwrap_or_default();
    let under = |p: Pos2| -> Option<u32> {
        let q = m.to_image(p);
        boxes
            .iter()
            .filter(|(_, b)| {
                (q.x as f64) >= b.x
                    && (q.x as f64) <= b.x + b.w
                    && (q.y as f64) >= b.y
                    && (q.y as f64) <= b.y + b.h
            })
            .min_by(|a, b| a.1.area().total_cmp(&b.1.area()))
            .map(|(id, _)| *id)
    };
    let primary = egui::PointerButton::Primary;
    if response.drag_started_by(primary) {
        if let Some(p) = response.interact_pointer_pos() {
            // Where the press was, not where the drag was recognised.
            let p = response
                .ctx
                .input(|i| i.pointer.press_origin())
                .unwrap_or(p);
            st.gesture_seq += 1;
            let key = st.gesture_seq;
            let sel_box = st
                .selected
                .and_then(|id| boxes.iter().find(|(i, _)| *i == id).copied());
            let handle = sel_box.and_then(|(id, b)| {
                handles(m.to_screen(&b))
                    .into_iter()
                    .find(|(h, _)| h.distance(p) <= HANDLE)
                    .map(|(_, edges)| (id, b, edges))
            });
            let start = m.clamp(m.to_image(p));
            let kind = if let Some((id, orig, edges)) = handle {
                GestureKind::Resize { id, orig, edges }
            } else if let (Some(id), false) = (under(p), shift) {
                let orig = boxes
                    .iter()
                    .find(|(i, _)| *i == id)
                    .map(|(_, b)| *b)
                    .unwrap_or(BBox::new(0.0, 0.0, 1.0, 1.0));
                GestureKind::Move { id, orig }
            } else {
                GestureKind::Draw
            };
            let current = match kind {
                GestureKind::Move { orig, .. } | GestureKind::Resize { orig, .. } => orig,
                GestureKind::Draw => BBox::new(start.x as f64, start.y as f64, 0.0, 0.0),
            };
            if let GestureKind::Move { id, .. } | GestureKind::Resize { id, .. } = kind {
                st.selected = Some(id);
            }
            st.gesture = Some(Gesture {
                kind,
                start,
                current,
                key,
                for_selected: shift && st.selected.is_some(),
            });
        }
    }
    if let (Some(g), Some(p)) = (st.gesture.as_mut(), response.interact_pointer_pos()) {
        if response.dragged_by(primary) || response.drag_stopped_by(primary) {
            let q = m.clamp(m.to_image(p));
            let new = match g.kind {
                GestureKind::Draw => rect_box(g.start, q),
                GestureKind::Move { orig, .. } => {
                    let d = q - g.start;
                    let x = (orig.x + d.x as f64).clamp(0.0, (m.size.x as f64 - orig.w).max(0.0));
                    let y = (orig.y + d.y as f64).clamp(0.0, (m.size.y as f64 - orig.h).max(0.0));
                    BBox::new(x, y, orig.w, orig.h)
                }
                GestureKind::Resize { orig, edges, .. } => {
                    let mut l = orig.x as f32;
                    let mut t = orig.y as f32;
                    let mut r = (orig.x + orig.w) as f32;
                    let mut b = (orig.y + orig.h) as f32;
                    if edges[0] {
                        l = q.x;
                    }
                    if edges[1] {
                        t = q.y;
                    }
                    if edges[2] {
                        r = q.x;
                    }
                    if edges[3] {
                        b = q.y;
                    }
                    rect_box(Pos2::new(l, t), Pos2::new(r, b))
                }
            };
            let changed = new != g.current;
            g.current = new;
            let big = new.w >= 2.0 && new.h >= 2.0;
            match g.kind {
                GestureKind::Move { id, .. } | GestureKind::Resize { id, .. } => {
                    if changed && big {
                        cmds.push(Command::Label(LabelCmd::SetBox {
                            id,
                            frame,
                            bbox: new,
                            coalesce: Some(g.key),
                        }));
                    }
                }
                GestureKind::Draw => {
                    if response.drag_stopped_by(primary) && big {
                        match (g.for_selected, st.selected) {
                            (true, Some(id)) => cmds.push(Command::Label(LabelCmd::SetBox {
                                id,
                                frame,
                                bbox: new,
                                coalesce: None,
                            })),
                            _ => cmds.push(Command::Label(LabelCmd::Draw { frame, bbox: new })),
                        }
                    }
                }
            }
        }
    }
    if response.drag_stopped_by(primary) {
        st.gesture = None;
    }
    if response.clicked_by(primary) {
        let hit = response.interact_pointer_pos().and_then(under);
        match (hit, st.selected, shift) {
            (Some(other), Some(keep), true) if other != keep => {
                cmds.push(Command::Label(LabelCmd::Join(other)))
            }
            _ => cmds.push(Command::Label(LabelCmd::Select(hit))),
        }
    }
}

fn label_color(label: Label) -> Color32 {
    match label.class() {
        Some(c) => theme::class_color(c),
        None => theme::GROUND_TRUTH_IGNORE,
    }
}

/// Draws the ground truth of the frame in label mode: solid keyframes, dashed interpolated boxes,
/// drafts marked, the selection with its handles, and the gesture under way.
pub fn draw(clip: &Clip, st: &LabelState, painter: &egui::Painter, m: &Mapping, frame: usize) {
    let font = egui::FontId::monospace(12.0);
    let objs: Vec<(&ground_truth::GtObject, &ground_truth::GtBox)> =
        match (&clip.labels, &clip.ground_truth) {
            (Some(l), _) => l.editor.boxes_at(frame),
            (None, Some(g)) => g
                .objects
                .iter()
                .filter_map(|o| o.box_at(frame).map(|b| (o, b)))
                .collect(),
            _ => Vec::new(),
        };
    let gesture_id = st.gesture.and_then(|g| match g.kind {
        GestureKind::Move { id, .. } | GestureKind::Resize { id, .. } => Some(id),
        GestureKind::Draw => None,
    });
    for (o, b) in objs {
        let r = m.to_screen(&b.bbox);
        let selected = st.selected == Some(o.id);
        // Ground truth in white (ignore grey, drafts cyan), the class on its tag.
        let ignore = o.is_ignore(b);
        let tag_color = label_color(if ignore { Label::Ignore } else { o.label });
        let mut color = if ignore {
            theme::GROUND_TRUTH_IGNORE
        } else if o.draft {
            theme::DRAFT
        } else {
            theme::GROUND_TRUTH
        };
        if selected {
            color = theme::SELECTED;
        }
        let width = if selected { 2.5 } else { 1.8 };
        match b.kind {
            BoxKind::Keyframe => {
                painter.rect_stroke(r, 0.0, Stroke::new(width, color), StrokeKind::Middle);
            }
            BoxKind::Interpolated => {
                super::view::dashed_rect(painter, r, Stroke::new(width, color.gamma_multiply(0.8)));
            }
        }
        if o.draft {
            painter.rect_filled(r, 0.0, theme::DRAFT.gamma_multiply(0.15));
        }
        let mut tag = format!("{} {}", o.id, o.label.name());
        if b.kind == BoxKind::Interpolated {
            tag.push_str(" interp.");
        }
        if o.draft {
            tag.push_str(" draft");
        }
        let galley = painter.layout_no_wrap(tag, font.clone(), Color32::BLACK);
        let bg = Rect::from_min_size(
            Pos2::new(r.left(), r.bottom()),
            galley.size() + Vec2::new(4.0, 0.0),
        );
        painter.rect_filled(bg, 0.0, tag_color);
        painter.galley(bg.min + Vec2::new(2.0, 0.0), galley, Color32::BLACK);
        if selected && gesture_id.is_none_or(|g| g == o.id) {
            for (h, _) in handles(r) {
                painter.rect_filled(
                    Rect::from_center_size(h, Vec2::splat(HANDLE)),
                    1.0,
                    theme::SELECTED,
                );
                painter.rect_stroke(
                    Rect::from_center_size(h, Vec2::splat(HANDLE)),
                    1.0,
                    Stroke::new(1.0, Color32::BLACK),
                    StrokeKind::Middle,
                );
            }
        }
    }
    if let Some(g) = st.gesture.filter(|g| g.kind == GestureKind::Draw) {
        let r = m.to_screen(&g.current);
        painter.rect_stroke(
            r,
            0.0,
            Stroke::new(2.0, theme::SELECTED),
            StrokeKind::Middle,
        );
    }
}

/// The labelling section of the side panel.
pub fn panel_ui(app: &mut TrafficscopeApp, ui: &mut egui::Ui) {
    let mut cmds: Vec<LabelCmd> = Vec::new();
    let Some(clip) = app.clip.as_ref() else {
        return;
    };
    let frame = clip.time.frame_idx + 1;
    let st = &mut app.labelling;
    ui.heading("Labelling");
    match &clip.labels {
        Some(l) => {
            let status = if let Some(e) = &l.save_error {
                format!("not saved: {e}")
            } else if !l.is_saved() {
                "unsaved changes (saving…)".to_string()
            } else if let Some(t) = l.last_saved {
                format!("saved {:.0} s ago", t.elapsed().as_secs_f32())
            } else {
                "saved".to_string()
            };
            ui.label(format!("File: {}", l.file.path().display()));
            ui.label(status);
            let drafts = l.editor.objects().filter(|o| o.draft).count();
            ui.label(format!(
                "{} objects, {} boxes, {} drafts; in this frame: {}",
                l.editor.objects().count(),
                l.editor.objects().map(|o| o.boxes.len()).sum::<usize>(),
                drafts,
                l.editor.boxes_at(frame).len()
            ));
        }
        None => {
            ui.label(
                "No labels yet: draw a box (drag on the frame) or promote the pipeline's results.",
            );
        }
    }
    ui.horizontal(|ui| {
        ui.label("New boxes:");
        for label in [Label::Car, Label::Bike, Label::Pedestrian, Label::Ignore] {
            if ui
                .selectable_label(st.new_label == label && st.selected.is_none(), label.name())
                .clicked()
            {
                if st.selected.is_some() {
                    cmds.push(LabelCmd::Select(None));
                }
                cmds.push(LabelCmd::SetLabel(label));
            }
        }
    });
    let sel = st
        .selected
        .and_then(|id| clip.labels.as_ref().and_then(|l| l.editor.object(id)));
    if let Some(o) = sel {
        ui.separator();
        let at = o.box_at(frame);
        ui.strong(format!(
            "Object {} ({}){}",
            o.id,
            o.label.name(),
            if o.draft { ", draft" } else { "" }
        ));
        ui.label(format!(
            "frames {}-{}, {} boxes ({} keyframes); here: {}",
            o.boxes.first().map_or(0, |b| b.frame),
            o.boxes.last().map_or(0, |b| b.frame),
            o.boxes.len(),
            o.boxes
                .iter()
                .filter(|b| b.kind == BoxKind::Keyframe)
                .count(),
            match at {
                Some(b) if b.kind == BoxKind::Keyframe => format!(
                    "keyframe {:.0},{:.0} {:.0}×{:.0}",
                    b.bbox.x, b.bbox.y, b.bbox.w, b.bbox.h
                ),
                Some(b) => format!(
                    "interpolated {:.0},{:.0} {:.0}×{:.0}",
                    b.bbox.x, b.bbox.y, b.bbox.w, b.bbox.h
                ),
                None => "no box".into(),
            }
        ));
        ui.horizontal(|ui| {
            for label in [Label::Car, Label::Bike, Label::Pedestrian, Label::Ignore] {
                if ui
                    .selectable_label(o.label == label, label.name())
                    .clicked()
                {
                    cmds.push(LabelCmd::SetLabel(label));
                }
            }
        });
        ui.horizontal(|ui| {
            let l = ui.label("Id");
            ui.add(egui::TextEdit::singleline(&mut st.id_text).desired_width(50.0))
                .labelled_by(l.id);
            let parsed = st.id_text.trim().parse::<u32>().ok().filter(|&n| n > 0);
            if ui
                .add_enabled(parsed.is_some(), egui::Button::new("Change id"))
                .on_hover_text("a taken id joins the two objects")
                .clicked()
            {
                if let Some(n) = parsed {
                    cmds.push(LabelCmd::SetId(n));
                }
            }
            if ui
                .add_enabled(
                    parsed.is_some_and(|n| n != o.id),
                    egui::Button::new("Join that id into this"),
                )
                .clicked()
            {
                if let Some(n) = parsed {
                    cmds.push(LabelCmd::Join(n));
                }
            }
        });
        ui.horizontal_wrapped(|ui| {
            if ui.button("Copy to next (C)").clicked() {
                cmds.push(LabelCmd::CopyToNext { all: false });
            }
            if ui.button("Interpolate (I)").clicked() {
                cmds.push(LabelCmd::Interpolate { all: false });
            }
            if ui.button("Split here (S)").clicked() {
                cmds.push(LabelCmd::Split);
            }
            if o.draft && ui.button("Accept (Enter)").clicked() {
                cmds.push(LabelCmd::Accept { all: false });
            }
            if ui.button("Delete box (Del)").clicked() {
                cmds.push(LabelCmd::DeleteBox);
            }
            if ui.button("Delete object").clicked() {
                cmds.push(LabelCmd::DeleteObject);
            }
        });
        ui.horizontal(|ui| {
            let l = ui.label("Propagate");
            ui.add(egui::DragValue::new(&mut st.propagate_n).range(1..=10_000))
                .labelled_by(l.id);
            ui.label("frames:");
            if ui.button("back (Shift+F)").clicked() {
                cmds.push(LabelCmd::Propagate(-st.propagate_n));
            }
            if ui.button("forward (F)").clicked() {
                cmds.push(LabelCmd::Propagate(st.propagate_n));
            }
        });
    }
    ui.separator();
    ui.label("From the pipeline, as drafts to correct:");
    ui.horizontal_wrapped(|ui| {
        if ui.button("Tracks here (R)").clicked() {
            cmds.push(LabelCmd::PromoteTracks { window: false });
        }
        if ui
            .button("Tracks in window (Shift+R)")
            .on_hover_text("the evaluation panel's window")
            .clicked()
        {
            cmds.push(LabelCmd::PromoteTracks { window: true });
        }
        if ui.button("Detections here (D)").clicked() {
            cmds.push(LabelCmd::PromoteDetections);
        }
        if ui.button("Accept all drafts").clicked() {
            cmds.push(LabelCmd::Accept { all: true });
        }
    });
    ui.horizontal_wrapped(|ui| {
        if ui.button("Copy all to next (Shift+C)").clicked() {
            cmds.push(LabelCmd::CopyToNext { all: true });
        }
        if ui.button("Interpolate all (Shift+I)").clicked() {
            cmds.push(LabelCmd::Interpolate { all: true });
        }
    });
    let (undo, redo) = clip
        .labels
        .as_ref()
        .map(|l| {
            (
                l.editor.undo_name().map(String::from),
                l.editor.redo_name().map(String::from),
            )
        })
        .unwrap_or((None, None));
    ui.horizontal(|ui| {
        if ui
            .add_enabled(undo.is_some(), egui::Button::new("Undo"))
            .on_hover_text(undo.unwrap_or_default())
            .clicked()
        {
            cmds.push(LabelCmd::Undo);
        }
        if ui
            .add_enabled(redo.is_some(), egui::Button::new("Redo"))
            .on_hover_text(redo.unwrap_or_default())
            .clicked()
        {
            cmds.push(LabelCmd::Redo);
        }
    });
    if let Some(m) = &st.message {
        ui.weak(m.clone());
    }
    ui.separator();
    for c in cmds {
        app.command(Command::Label(c));
    }
}

/// The question about the label file, when there is one.
pub fn question_ui(app: &mut TrafficscopeApp, ui: &mut egui::Ui) {
    let Some(q) = app.labelling.question.clone() else {
        return;
    };
    let mut answer = None;
    egui::Window::new("Label file").collapsible(false).resizable(false).anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0]).show(ui.ctx(), |ui| {
        match &q {
            Question::ChangedWhileOpen { path } => {
                ui.label(format!("{} was changed on disk by another program since Trafficscope loaded or saved it.", path.display()));
                ui.label("Your labels are not saved until you choose:");
                ui.horizontal(|ui| {
                    if ui.button("Save mine over it").on_hover_text("the version on disk is kept as the .bak backup").clicked() {
                        answer = Some(Resolution::Overwrite);
                    }
                    if ui.button("Load the version on disk").on_hover_text("yours stays in the undo history (Ctrl+Z)").clicked() {
                        answer = Some(Resolution::TakeDisk);
                    }
                });
            }
            Question::ChangedSinceLastSave { path, has_backup } => {
                ui.label(format!("{} has changed on disk since Trafficscope saved it last.", path.display()));
                ui.horizontal(|ui| {
                    if ui.button("Keep the version on disk").clicked() {
                        answer = Some(Resolution::Dismiss);
                    }
                    if *has_backup && ui.button(format!("Use the backup {}", store::backup_path(path).display())).clicked() {
                        answer = Some(Resolution::UseBackup);
                    }
                });
            }
            Question::Damaged { path, message, backup_ok } => {
                ui.colored_label(Color32::LIGHT_RED, format!("{} is damaged: {message}", path.display()));
                ui.horizontal(|ui| {
                    if *backup_ok && ui.button(format!("Restore the backup {}", store::backup_path(path).display())).on_hover_text("the damaged file is kept as .damaged").clicked() {
                        answer = Some(Resolution::UseBackup);
                    }
                    if ui.button("Start with no labels").on_hover_text("the damaged file is kept as .damaged").clicked() {
                        answer = Some(Resolution::StartEmpty);
                    }
                    if ui.button("Leave it").clicked() {
                        answer = Some(Resolution::Dismiss);
                    }
                });
            }
        }
    });
    if let Some(a) = answer {
        app.command(Command::Label(LabelCmd::Resolve(a)));
    }
}

/// Opens a label file as the clip's labels (the project's JSON; other formats are imported and
/// saved to the clip's own label file on the first edit). Asks when the file is damaged or
/// changed on disk since the app last saved it.
pub fn open_label_file(
    app: &mut TrafficscopeApp,
    path: &Path,
    gt: Option<GroundTruth>,
) -> Result<(), String> {
    let Some(clip) = app.clip.as_mut() else {
        return Err("Open a clip before loading its ground truth.".into());
    };
    let here = clip_info(clip);
    let is_json = ground_truth::detect_format(path).ok() == Some(ground_truth::Format::Json);
    if !is_json {
        let gt = gt.ok_or("no ground truth")?;
        let mut gt = gt;
        gt.clip = Some(here.clone());
        let file = LabelFile::new(&default_label_path(&clip.path, &here.file_name));
        let mut labels = Labels::new(Editor::new(gt.clone()), file);
        labels.saved_revision = labels.editor.revision();
        clip.ground_truth = Some(gt);
        // Saved to the clip's own label file on the first edit.
        clip.ground_truth_path = Some(path.to_path_buf());
        clip.labels = Some(labels);
        clip.labels_seen = clip.labels.as_ref().map_or(0, |l| l.editor.revision());
        clip.labels_revision += 1;
        return Ok(());
    }
    match LabelFile::open(path) {
        Ok((file, gt)) => {
            gt.check_fits(&here)
                .map_err(|e| format!("Ground truth {} is for another clip: {e}", path.display()))?;
            let key = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
            if let (Some(known), Some(now)) = (
                app.settings
                    .label_stamps
                    .get(&key.display().to_string())
                    .copied(),
                file.stamp(),
            ) {
                if known != now {
                    app.labelling.question = Some(Question::ChangedSinceLastSave {
                        path: path.to_path_buf(),
                        has_backup: store::load_backup(path).is_ok(),
                    });
                }
            }
            clip.ground_truth = Some(gt.clone());
            clip.ground_truth_path = Some(path.to_path_buf());
            clip.labels = Some(Labels::new(Editor::new(gt), file));
            clip.labels_seen = clip.labels.as_ref().map_or(0, |l| l.editor.revision());
            clip.labels_revision += 1;
            Ok(())
        }
        Err(e @ trafficscope::Error::DamagedLabels { .. }) => {
            if let trafficscope::Error::DamagedLabels {
                path,
                line,
                message,
                backup_ok,
                ..
            } = &e
            {
                app.labelling.question = Some(Question::Damaged {
                    path: path.clone(),
                    message: format!("line {line}: {message}"),
                    backup_ok: *backup_ok,
                });
            }
            Err(format!("Cannot load ground truth: {e}"))
        }
        Err(e) => Err(format!("Cannot load ground truth: {e}")),
    }
}

impl super::settings::Settings {
    /// Remembers what the app saved last to a label file (to notice changes made elsewhere).
    pub fn remember_labels(&mut self, path: &Path, stamp: Stamp) {
        let key = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        self.label_stamps.insert(key.display().to_string(), stamp);
    }
}
