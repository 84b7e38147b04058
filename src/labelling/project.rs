//! A clip is a project: what the user set up on it (the label file, the ground truth, counting
//! lines, regions of interest, parameters) kept together in a small JSON file in the app's data
//! folder, one per clip, so that opening the clip again by any route restores all of it.
//!
//! The file is `projects/<clip stem>-<16 hex digits>.json` in the data folder, the digits a
//! hash of the clip's absolute path (two clips of the same name in different folders are two
//! projects). It is written atomically whenever something in it changes.

use crate::analysis::counting::CountingLine;
use crate::pipeline::roi::RoiFile;
use crate::{Error, Params, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What is kept of a clip.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClipProject {
    /// The clip (absolute path), for whoever reads the file.
    pub clip: PathBuf,
    /// The label file edits are saved to.
    pub label_file: Option<PathBuf>,
    /// Ground truth loaded from another file (MOT text, CVAT XML) when not the label file.
    pub ground_truth: Option<PathBuf>,
    pub lines: Vec<CountingLine>,
    pub regions: RoiFile,
    /// The parameters in use (the JSON of `track --params`), when not the start's.
    pub params: Option<serde_json::Value>,
}

impl ClipProject {
    /// The parameters kept, validated.
    pub fn params(&self) -> Option<Result<Params>> {
        self.params
            .as_ref()
            .map(|v| Params::from_json_str(&v.to_string()))
    }

    /// Nothing set up: no file need be written.
    pub fn is_empty(&self) -> bool {
        self.label_file.is_none()
            && self.ground_truth.is_none()
            && self.lines.is_empty()
            && self.regions.include.is_empty()
            && self.regions.exclude.is_empty()
            && self.params.is_none()
    }
}

/// FNV-1a, 64 bits: stable across runs and platforms (unlike the std hasher).
fn fnv(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The clip's absolute path (canonical when it exists).
pub fn clip_key(clip: &Path) -> PathBuf {
    std::fs::canonicalize(clip).unwrap_or_else(|_| absolute(clip))
}

/// `path` made absolute against the working folder (not canonicalised): what is kept of a file
/// must not depend on the folder the program was started from.
pub fn absolute(path: &Path) -> PathBuf {
    if path.is_absolute() {
        return path.to_path_buf();
    }
    let joined = std::env::current_dir()
        .map(|d| d.join(path))
        .unwrap_or_else(|_| path.to_path_buf());
    // `.` and `..` taken out (lexically): one file, one path.
    let mut out = PathBuf::new();
    for c in joined.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                if !out.pop() {
                    out.push(c);
                }
            }
            c => out.push(c),
        }
    }
    out
}

/// A file a project names, as a path to use now: absolute paths as they are; a relative one
/// (written by an older version, relative to wherever it was started) beside the clip when it
/// is there, else against the working folder.
pub fn resolve(clip: &Path, file: &Path) -> PathBuf {
    if file.is_absolute() {
        return file.to_path_buf();
    }
    match clip.parent().map(|d| d.join(file)).filter(|p| p.exists()) {
        Some(beside) => beside,
        None => absolute(file),
    }
}

/// The name of a file kept for `clip` in the data folder: `<clip stem>-<16 hex digits>`, the
/// digits a hash of its absolute path, so that clips of the same name in different folders
/// never share one (projects, label files).
pub fn keyed_name(clip: &Path) -> String {
    let key = clip_key(clip);
    let stem = key
        .file_stem()
        .or_else(|| key.file_name())
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "clip".into());
    let hash = fnv(key.to_string_lossy().as_bytes());
    format!("{stem}-{hash:016x}")
}

/// Where the project of `clip` is kept in `projects_dir`.
pub fn project_path(projects_dir: &Path, clip: &Path) -> PathBuf {
    projects_dir.join(format!("{}.json", keyed_name(clip)))
}

/// Reads the project of `clip`; `Ok(None)` when there is none.
pub fn load(projects_dir: &Path, clip: &Path) -> Result<Option<ClipProject>> {
    let path = project_path(projects_dir, clip);
    if !path.exists() {
        return Ok(None);
    }
    let text = crate::files::read_text(&path)?;
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| Error::Invalid(format!("{}:{}: {e}", path.display(), e.line())))
}

/// Writes the project of `clip` (atomically); returns where.
pub fn save(projects_dir: &Path, project: &ClipProject) -> Result<PathBuf> {
    let path = project_path(projects_dir, &project.clip);
    let text = serde_json::to_string_pretty(project)
        .map_err(|e| Error::Invalid(format!("project: {e}")))?;
    std::fs::create_dir_all(projects_dir).map_err(|e| Error::io("creating", projects_dir, e))?;
    crate::files::write_atomic(&path, text.as_bytes())?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_project_round_trips_and_a_damaged_one_names_its_line() {
        let dir = tempfile::tempdir().unwrap();
        let clip = dir.path().join("clip.avi");
        std::fs::write(&clip, b"x").unwrap();
        assert_eq!(load(dir.path(), &clip).unwrap(), None);
        let mut params = Params::paper();
        params.set("c", 3.0).unwrap();
        let p = ClipProject {
            clip: clip_key(&clip),
            label_file: Some(dir.path().join("labels.json")),
            ground_truth: None,
            lines: vec![],
            regions: RoiFile::default(),
            params: Some(serde_json::from_str(&params.to_json_pretty()).unwrap()),
        };
        assert!(!p.is_empty() && ClipProject::default().is_empty());
        let at = save(dir.path(), &p).unwrap();
        assert!(at
            .file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with("clip-"));
        let back = load(dir.path(), &clip).unwrap().unwrap();
        assert_eq!(back, p);
        assert_eq!(back.params().unwrap().unwrap(), params);
        // Another folder's clip of the same name is another project.
        let other = dir.path().join("sub");
        std::fs::create_dir(&other).unwrap();
        assert_ne!(project_path(dir.path(), &other.join("clip.avi")), at);
        std::fs::write(&at, "{\n  \"lines\": 3\n}").unwrap();
        let e = load(dir.path(), &clip).unwrap_err().to_string();
        // (the folder is made when missing)
        assert!(save(&dir.path().join("new"), &p).is_ok());
        assert!(e.contains(":2:"), "{e}");
    }
}
