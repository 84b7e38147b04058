//! A clip's output folder in a batch and when it is complete.
//!
//! The folder is written as `OUT/.NAME.partial/` and renamed to `OUT/NAME/` once every file in
//! it is written, the marker last: `done.json` for a clip that ran (its inputs' fingerprint and
//! its result), or `failed.json` (the error). A crash leaves at most a `.partial` folder, never
//! a `NAME/` that looks complete; a folder being replaced is first moved to `OUT/.NAME.old/`.
//!
//! The **fingerprint** is a hash of what the outputs depend on: the tool's version; the clip's
//! size and modification time (for an image folder, each file's name, size and time); the
//! resolved parameters (every key, as `trafficscope params` prints them); the contents of the
//! region of interest, lines and ground-truth files; and the options that change what is
//! written. A clip whose `done.json` has the fingerprint its inputs have now is up to date.

use crate::files::write_atomic;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The completion marker of a clip that ran.
pub const DONE_FILE: &str = "done.json";
/// The marker of a clip that failed.
pub const FAILED_FILE: &str = "failed.json";

/// What a clip's outputs depend on, and its hash.
#[derive(Debug, Clone, PartialEq)]
pub struct Fingerprint {
    pub hash: String,
    pub inputs: serde_json::Value,
}

/// The inputs [`Fingerprint::of`] hashes.
pub struct Inputs<'a> {
    pub source: &'a Path,
    /// The resolved parameters as JSON.
    pub params_json: &'a str,
    pub roi: Option<&'a Path>,
    pub lines: Option<&'a Path>,
    pub gt: Option<&'a Path>,
    /// The options that change what is written (the same for every clip of a batch).
    pub options: serde_json::Value,
}

impl Fingerprint {
    pub fn of(inputs: &Inputs) -> Result<Self> {
        let params: serde_json::Value = serde_json::from_str(inputs.params_json)
            .map_err(|e| Error::Params(format!("the resolved parameters: {e}")))?;
        let value = serde_json::json!({
            "version": env!("CARGO_PKG_VERSION"),
            "clip": clip_stamp(inputs.source)?,
            "params": params,
            "roi": inputs.roi.map(content_hash).transpose()?,
            "lines": inputs.lines.map(content_hash).transpose()?,
            "gt": inputs.gt.map(content_hash).transpose()?,
            "options": inputs.options,
        });
        let text = serde_json::to_string(&value)
            .map_err(|e| Error::Invalid(format!("the fingerprint's inputs: {e}")))?;
        Ok(Self {
            hash: format!("{:032x}", xxhash_rust::xxh3::xxh3_128(text.as_bytes())),
            inputs: value,
        })
    }
}

fn stamp(path: &Path) -> Result<(u64, u64)> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io("reading", path, e))?;
    let mtime = meta
        .modified()
        .ok()
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_nanos() as u64);
    Ok((meta.len(), mtime))
}

/// A file's size and time; an image folder's files' names, sizes and times (as one hash).
fn clip_stamp(source: &Path) -> Result<serde_json::Value> {
    if !source.is_dir() {
        let (size, mtime_ns) = stamp(source)?;
        return Ok(serde_json::json!({ "size": size, "mtime_ns": mtime_ns }));
    }
    let entries = std::fs::read_dir(source).map_err(|e| Error::io("listing", source, e))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    let mut text = String::new();
    for f in &files {
        let (size, mtime) = stamp(f)?;
        let name = f
            .file_name()
            .map(|n| n.to_string_lossy())
            .unwrap_or_default();
        text.push_str(&format!("{name}\t{size}\t{mtime}\n"));
    }
    Ok(serde_json::json!({
        "files": files.len(),
        "stamp": format!("{:032x}", xxhash_rust::xxh3::xxh3_128(text.as_bytes())),
    }))
}

fn content_hash(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::io("reading", path, e))?;
    Ok(format!("{:032x}", xxhash_rust::xxh3::xxh3_128(&bytes)))
}

/// A class's count, or a counting line's crossings.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClassCounts {
    pub car: u32,
    pub bike: u32,
    pub pedestrian: u32,
}

impl ClassCounts {
    pub fn total(&self) -> u32 {
        self.car + self.bike + self.pedestrian
    }
}

/// A counting line's crossings (both directions).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct LineCrossings {
    pub name: String,
    pub total: u32,
    pub positive: u32,
    pub negative: u32,
}

/// The scores against the clip's ground truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scores {
    /// The frames scored: the ground truth's annotated frames that were processed.
    pub first: usize,
    pub last: usize,
    /// Whether the ground truth has identities (some object with more than one box): MOTA and
    /// IDF1 are given only then.
    pub identities: bool,
    pub mota: Option<f64>,
    pub idf1: Option<f64>,
    /// Detection F1 per frame (no identities needed).
    pub detection_f1: f64,
}

/// What a clip's run gave, as the summary shows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClipResult {
    pub frames: usize,
    pub seconds: f64,
    pub counts: ClassCounts,
    #[serde(default)]
    pub lines: Vec<LineCrossings>,
    #[serde(default)]
    pub scores: Option<Scores>,
}

/// The files a clip was run with, as absolute paths (what the app's review queue opens).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunFiles {
    /// The video file or image folder.
    pub source: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gt: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lines: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roi: Option<String>,
}

/// `done.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Done {
    pub source: String,
    pub fingerprint: String,
    pub inputs: serde_json::Value,
    pub result: ClipResult,
    /// The files it was run with (absent in markers written before they were recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub files: Option<RunFiles>,
}

/// `failed.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Failed {
    pub source: String,
    /// The inputs' fingerprint, when it could be taken.
    pub fingerprint: Option<String>,
    pub error: String,
    /// What the run gave before it failed (a clip whose decoding stopped early).
    #[serde(default)]
    pub result: Option<ClipResult>,
    /// The files it was run with.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub files: Option<RunFiles>,
}

/// What a clip's folder holds.
#[derive(Debug, Clone, PartialEq)]
pub enum State {
    Missing,
    Done(Done),
    Failed(Failed),
    /// A marker that does not read (the error).
    Damaged(String),
}

/// The state of `OUT/NAME/`.
pub fn read_state(out: &Path, name: &str) -> State {
    let dir = out.join(name);
    let read = |file: &str| -> Option<std::result::Result<String, String>> {
        let p = dir.join(file);
        p.is_file()
            .then(|| std::fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display())))
    };
    if let Some(text) = read(DONE_FILE) {
        return match text.and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string())) {
            Ok(d) => State::Done(d),
            Err(e) => State::Damaged(format!("{DONE_FILE}: {e}")),
        };
    }
    if let Some(text) = read(FAILED_FILE) {
        return match text.and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string())) {
            Ok(f) => State::Failed(f),
            Err(e) => State::Damaged(format!("{FAILED_FILE}: {e}")),
        };
    }
    State::Missing
}

/// `OUT/.NAME.partial/`, emptied (what a crashed run left is removed) and created.
pub fn start(out: &Path, name: &str) -> Result<PathBuf> {
    let temp = out.join(format!(".{name}.partial"));
    if temp.exists() {
        std::fs::remove_dir_all(&temp).map_err(|e| Error::io("removing", &temp, e))?;
    }
    std::fs::create_dir_all(&temp).map_err(|e| Error::io("creating", &temp, e))?;
    Ok(temp)
}

/// Writes `done.json` into the folder [`start`] gave and renames it to `OUT/NAME/`.
pub fn finish_done(out: &Path, name: &str, temp: &Path, done: &Done) -> Result<()> {
    finish(out, name, temp, DONE_FILE, done)
}

/// Writes `failed.json` into the folder [`start`] gave and renames it to `OUT/NAME/`.
pub fn finish_failed(out: &Path, name: &str, temp: &Path, failed: &Failed) -> Result<()> {
    finish(out, name, temp, FAILED_FILE, failed)
}

fn finish(out: &Path, name: &str, temp: &Path, file: &str, marker: &impl Serialize) -> Result<()> {
    let text =
        serde_json::to_string_pretty(marker).map_err(|e| Error::Invalid(format!("{file}: {e}")))?;
    write_atomic(&temp.join(file), format!("{text}\n").as_bytes())?;
    let place = out.join(name);
    if place.exists() {
        let old = out.join(format!(".{name}.old"));
        if old.exists() {
            std::fs::remove_dir_all(&old).map_err(|e| Error::io("removing", &old, e))?;
        }
        std::fs::rename(&place, &old).map_err(|e| Error::io("renaming", &place, e))?;
        std::fs::rename(temp, &place).map_err(|e| Error::io("renaming", temp, e))?;
        std::fs::remove_dir_all(&old).map_err(|e| Error::io("removing", &old, e))?;
    } else {
        std::fs::rename(temp, &place).map_err(|e| Error::io("renaming", temp, e))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn done(fp: &str) -> Done {
        Done {
            source: "a.mp4".into(),
            fingerprint: fp.into(),
            inputs: serde_json::json!({}),
            result: ClipResult {
                frames: 3,
                seconds: 0.5,
                counts: ClassCounts::default(),
                lines: vec![],
                scores: None,
            },
            files: None,
        }
    }

    #[test]
    fn a_folder_appears_only_when_finished_and_is_replaced_whole() {
        let out = tempfile::tempdir().unwrap();
        assert_eq!(read_state(out.path(), "a"), State::Missing);
        let t = start(out.path(), "a").unwrap();
        std::fs::write(t.join("tracks.txt"), "x").unwrap();
        assert_eq!(read_state(out.path(), "a"), State::Missing);
        finish_done(out.path(), "a", &t, &done("1")).unwrap();
        assert_eq!(read_state(out.path(), "a"), State::Done(done("1")));
        assert!(out.path().join("a/tracks.txt").is_file());
        // A re-run that fails replaces the folder: nothing of the earlier run is left.
        let t = start(out.path(), "a").unwrap();
        let failed = Failed {
            source: "a.mp4".into(),
            fingerprint: None,
            error: "bad".into(),
            result: None,
            files: None,
        };
        finish_failed(out.path(), "a", &t, &failed).unwrap();
        assert_eq!(read_state(out.path(), "a"), State::Failed(failed));
        assert!(!out.path().join("a/tracks.txt").exists());
        let names: Vec<_> = std::fs::read_dir(out.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "no .partial nor .old folder is left");
    }

    #[test]
    fn the_fingerprint_follows_the_inputs() {
        let dir = tempfile::tempdir().unwrap();
        let clip = dir.path().join("c.mp4");
        std::fs::write(&clip, "abc").unwrap();
        let gt = dir.path().join("gt.json");
        std::fs::write(&gt, "{}").unwrap();
        let of = |params: &str, gt_file: Option<&Path>| {
            Fingerprint::of(&Inputs {
                source: &clip,
                params_json: params,
                roi: None,
                lines: None,
                gt: gt_file,
                options: serde_json::json!({"masks": false}),
            })
            .unwrap()
            .hash
        };
        let a = of(r#"{"k": 1}"#, None);
        assert_eq!(a, of(r#"{"k": 1}"#, None));
        assert_ne!(a, of(r#"{"k": 2}"#, None));
        let with_gt = of(r#"{"k": 1}"#, Some(&gt));
        assert_ne!(a, with_gt);
        std::fs::write(&gt, "{ }").unwrap();
        assert_ne!(with_gt, of(r#"{"k": 1}"#, Some(&gt)));
    }
}
