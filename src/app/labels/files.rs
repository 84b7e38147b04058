//! Label mode: the label file — questions about it answered, opening one, remembering what was saved.

use super::*;
use crate::app::clip::Clip;
use crate::app::settings::Settings;
use std::path::Path;
use std::time::Instant;
use trafficscope::ground_truth::store::{self, LabelFile, Stamp};
use trafficscope::ground_truth::{self, ClipInfo, GroundTruth};
use trafficscope::labelling::Editor;

/// Answers the question about the label file.
pub fn resolve(
    clip: Option<&mut Clip>,
    st: &mut LabelState,
    notices: &mut crate::app::notices::Notices,
    r: Resolution,
) {
    let Some(q) = st.question.take() else {
        return;
    };
    let Some(clip) = clip else {
        return;
    };
    let here = clip_info(clip);
    let outcome: Result<String, String> = match (&q, r) {
        (Question::Damaged { path, editing, .. }, Resolution::Dismiss) => Ok(match editing {
            Some(e) => format!(
                "{} left as it is; the labels open are still {}",
                path.display(),
                e.display()
            ),
            None => format!("{} left as it is; no labels are open", path.display()),
        }),
        (_, Resolution::Dismiss) => Ok(String::new()),
        (Question::ChangedWhileOpen { .. }, Resolution::Overwrite) => match clip.labels.as_mut() {
            Some(l) => {
                let gt = l.editor.ground_truth();
                match l.file.save_overwriting(&gt) {
                    Ok(()) => {
                        l.saved_revision = l.editor.revision();
                        l.dirty = None;
                        // Saved: the "changed on disk" of the held save no longer holds.
                        l.save_error = None;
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
                    l.save_error = None;
                    Ok("loaded the version on disk; Ctrl+Z brings yours back".into())
                }
                Err(e) => Err(e.to_string()),
            },
            None => Ok(String::new()),
        },
        (
            Question::ChangedSinceLastSave { path, .. } | Question::Damaged { path, .. },
            Resolution::UseBackup,
        ) => use_backup(clip, &here, path, matches!(q, Question::Damaged { .. })),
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
                    trafficscope::analysis::output::write_atomic(&keep, &b)
                        .map_err(|e| e.to_string())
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
    let damaged = matches!(q, Question::Damaged { .. });
    match outcome {
        Ok(m) => {
            if damaged {
                // Answered: the error that said the file could not be loaded is stale. Left
                // as it is, a notice says which labels are open (in any mode).
                notices.dismiss_what("files");
                if r == Resolution::Dismiss {
                    notices.info("labels", m.clone());
                }
            }
            if !m.is_empty() {
                st.message = Some(m);
            }
        }
        Err(e) => notices.error("labels", format!("Labels: {e}")),
    }
    if let Some(l) = clip.labels.as_ref() {
        clip.labels_seen = l.editor.revision();
        clip.ground_truth = Some(l.editor.ground_truth());
        clip.labels_revision += 1;
    }
}

/// The label file's backup replaces it: for a damaged file (`damaged`) the backup is restored;
/// for a file changed since the app saved it, the backup's labels replace the disk version's
/// (undoable) and are saved soon.
fn use_backup(
    clip: &mut Clip,
    here: &ClipInfo,
    path: &Path,
    damaged: bool,
) -> Result<String, String> {
    let loaded = if damaged {
        store::restore_backup(path)
    } else {
        store::load_backup(path)
    };
    match loaded {
        Ok(loaded) => match loaded.ground_truth.check_fits(here) {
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
                clip.ground_truth_path = Some(path.to_path_buf());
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

/// Opens a label file as the clip's labels (the project's JSON; other formats are imported and
/// saved to the clip's own label file on the first edit). Asks when the file is damaged or
/// changed on disk since the app last saved it.
pub fn open_label_file(
    clip: Option<&mut Clip>,
    settings: &Settings,
    st: &mut LabelState,
    path: &Path,
    gt: Option<GroundTruth>,
) -> Result<(), String> {
    let Some(clip) = clip else {
        return Err("Open a clip before loading its ground truth.".into());
    };
    let here = clip_info(clip);
    let is_json = ground_truth::detect_format(path).ok() == Some(ground_truth::Format::Json);
    if !is_json {
        let gt = gt.ok_or("no ground truth")?;
        let mut gt = gt;
        gt.clip = Some(here.clone());
        let file = LabelFile::new(&super::label_path_for(clip));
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
                settings
                    .label_stamps
                    .get(&key.display().to_string())
                    .copied(),
                file.stamp(),
            ) {
                if known != now {
                    st.question = Some(Question::ChangedSinceLastSave {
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
                let editing = clip
                    .labels
                    .as_ref()
                    .map(|l| l.file.path().to_path_buf())
                    .filter(|p| p != path);
                st.question = Some(Question::Damaged {
                    path: path.clone(),
                    message: format!("line {line}: {message}"),
                    backup_ok: *backup_ok,
                    editing,
                });
            }
            Err(format!("Cannot load ground truth: {e}"))
        }
        Err(e) => Err(format!("Cannot load ground truth: {e}")),
    }
}

impl crate::app::settings::Settings {
    /// Remembers what the app saved last to a label file (to notice changes made elsewhere).
    pub fn remember_labels(&mut self, path: &Path, stamp: Stamp) {
        let key = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        self.label_stamps.insert(key.display().to_string(), stamp);
    }

    /// Whether the label file on disk is what the app itself saved there last (for another clip
    /// or in another window): then a change on disk is not another program's.
    pub fn saved_here_last(&self, path: &Path) -> bool {
        let key = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        match (
            self.label_stamps.get(&key.display().to_string()),
            Stamp::of_file(path),
        ) {
            (Some(known), Ok(Some(now))) => *known == now,
            _ => false,
        }
    }
}
