//! A labelling session's file policy, with no user interface: where a clip's labels are found
//! and saved, when they are saved (an autosave timer), what happens when the file cannot take
//! them (the app's data folder instead) and where unsaved labels are rescued to. The app's label
//! mode calls these and shows what they report.

use super::Editor;
use crate::ground_truth::store::{self, LabelFile};
use crate::{Error, Result};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A change is saved this long after the last edit (a drag saves once it pauses)…
pub const SAVE_QUIET: Duration = Duration::from_millis(300);
/// …and never later than this after the first unsaved edit.
pub const SAVE_AT_MOST: Duration = Duration::from_millis(1500);
/// A save that failed is tried again after this long.
const RETRY: Duration = Duration::from_secs(2);

fn stem_of(file_name: &str) -> Option<String> {
    Path::new(file_name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
}

/// The ground-truth file for a clip that has none yet: `ground_truth/<stem>.json` beside the
/// clip (found there next time).
pub fn default_label_path(clip_path: &Path, clip_file_name: &str) -> PathBuf {
    let stem = stem_of(clip_file_name).unwrap_or_else(|| "labels".into());
    let dir = clip_path
        .parent()
        .map(|p| p.join("ground_truth"))
        .unwrap_or_else(|| PathBuf::from("ground_truth"));
    dir.join(format!("{stem}.json"))
}

/// Where labels go when the clip's folder cannot be written: `labels/<stem>-<hash>.json` in the
/// app's data folder `data_dir`, keyed by the clip's full path as its project is
/// ([`super::project::keyed_name`]): two clips of the same name in different folders never share
/// a label file.
pub fn fallback_label_path(data_dir: Option<&Path>, clip_path: &Path) -> Option<PathBuf> {
    let name = super::project::keyed_name(clip_path);
    data_dir.map(|d| d.join("labels").join(format!("{name}.json")))
}

/// Ground truth kept next to a project for a clip, if any: `ground_truth/<stem>.json` beside the
/// clip, or one folder up (a clip in a project's `assets/`). Never the working folder's: a clip
/// of the same name elsewhere would take (and save its labels into) another clip's file.
pub fn find_ground_truth(clip_path: &Path, clip_file_name: &str) -> Option<PathBuf> {
    let stem = stem_of(clip_file_name).unwrap_or_else(|| clip_file_name.to_string());
    [
        clip_path.parent().map(|p| p.join("ground_truth")),
        clip_path
            .parent()
            .and_then(|p| p.parent())
            .map(|p| p.join("ground_truth")),
    ]
    .into_iter()
    .flatten()
    .map(|dir| dir.join(format!("{stem}.json")))
    .find(|c| c.is_file())
}

/// What an autosave did.
#[derive(Debug)]
pub enum SaveOutcome {
    /// Saved to the label file.
    Saved,
    /// Someone else changed the file since it was loaded or saved here: not saved (ask).
    ChangedOnDisk(PathBuf),
    /// The file could not be written; the labels went to `to` (the app's data folder) instead,
    /// which is now the label file.
    Moved {
        from: PathBuf,
        to: PathBuf,
        error: Error,
    },
    /// Not saved anywhere (tried again later).
    Failed(Error),
}

/// The clip's labels: the editor, the file they are saved to and the save state.
pub struct LabelSession {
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

impl LabelSession {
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
    pub fn save(&mut self, now: Instant) -> Result<()> {
        let gt = self.editor.ground_truth();
        let revision = self.editor.revision();
        // `ground_truth/` beside the clip is made on the first save.
        if let Some(dir) = self.file.path().parent() {
            if !dir.as_os_str().is_empty() && !dir.exists() {
                if let Err(e) = std::fs::create_dir_all(dir) {
                    let e = Error::io("creating the folder", dir, e);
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

    /// Saves now; when the label file cannot be written, to `fallback` (the app's data folder,
    /// see [`fallback_label_path`]) instead, if that file does not exist yet.
    pub fn save_or_move(&mut self, now: Instant, fallback: Option<PathBuf>) -> SaveOutcome {
        let e = match self.save(now) {
            Ok(()) => return SaveOutcome::Saved,
            Err(Error::LabelsChangedOnDisk { path }) => return SaveOutcome::ChangedOnDisk(path),
            Err(e) => e,
        };
        let fallback = fallback.filter(|f| f != self.file.path());
        let moved = fallback.and_then(|f| {
            let dir = f.parent()?.to_path_buf();
            std::fs::create_dir_all(&dir).ok()?;
            let mut file = LabelFile::new(&f);
            if f.exists() {
                return None;
            }
            file.save(&self.editor.ground_truth()).ok()?;
            Some((file, f))
        });
        match moved {
            Some((file, to)) => {
                let from = self.file.path().to_path_buf();
                self.file = file;
                self.saved_revision = self.editor.revision();
                self.dirty = None;
                self.last_saved = Some(now);
                self.save_error = None;
                SaveOutcome::Moved { from, to, error: e }
            }
            None => SaveOutcome::Failed(e),
        }
    }

    /// Unsaved labels written to a recovery file: `<file>.unsaved.json` beside the label file,
    /// else `fallback` with the extension `unsaved.json`. `None` when there was nothing unsaved;
    /// otherwise where they went, or why they could not be written anywhere.
    pub fn rescue(
        &mut self,
        fallback: Option<PathBuf>,
    ) -> Option<std::result::Result<PathBuf, String>> {
        if self.is_saved() {
            return None;
        }
        let gt = self.editor.ground_truth();
        let beside = {
            let p = self.file.path();
            let mut n = p.file_name().map(|n| n.to_os_string()).unwrap_or_default();
            n.push(".unsaved.json");
            p.with_file_name(n)
        };
        let candidates = [
            Some(beside),
            fallback.map(|p| p.with_extension("unsaved.json")),
        ];
        let mut last_err = String::new();
        for p in candidates.into_iter().flatten() {
            if let Some(d) = p.parent() {
                let _ = std::fs::create_dir_all(d);
            }
            match store::save(&p, &gt) {
                Ok(_) => {
                    self.saved_revision = self.editor.revision();
                    return Some(Ok(p));
                }
                Err(e) => last_err = e.to_string(),
            }
        }
        Some(Err(last_err))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn label_paths_follow_the_clip() {
        assert_eq!(
            default_label_path(Path::new("/data/clips/a.mp4"), "a.mp4"),
            PathBuf::from("/data/clips/ground_truth/a.json")
        );
        let data = Path::new("/home/u/.local/share/ts");
        let a = fallback_label_path(Some(data), Path::new("/data/a/vtest.avi")).unwrap();
        let b = fallback_label_path(Some(data), Path::new("/data/b/vtest.avi")).unwrap();
        assert!(a.starts_with(data.join("labels")), "{}", a.display());
        let name = a.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            name.starts_with("vtest-") && name.ends_with(".json"),
            "{name}"
        );
        // Two clips of one name in two folders: two label files.
        assert_ne!(a, b);
        assert_eq!(fallback_label_path(None, Path::new("vtest.avi")), None);
    }

    #[test]
    fn ground_truth_is_found_beside_the_clip_or_one_folder_up() {
        let d = tempfile::tempdir().unwrap();
        let clip = d.path().join("assets").join("c.mp4");
        std::fs::create_dir_all(d.path().join("assets")).unwrap();
        assert_eq!(find_ground_truth(&clip, "c.mp4"), None);
        std::fs::create_dir_all(d.path().join("ground_truth")).unwrap();
        let up = d.path().join("ground_truth").join("c.json");
        std::fs::write(&up, "{}").unwrap();
        assert_eq!(find_ground_truth(&clip, "c.mp4"), Some(up));
        std::fs::create_dir_all(d.path().join("assets/ground_truth")).unwrap();
        let beside = d.path().join("assets/ground_truth/c.json");
        std::fs::write(&beside, "{}").unwrap();
        assert_eq!(find_ground_truth(&clip, "c.mp4"), Some(beside));
    }
}
