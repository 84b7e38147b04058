//! A batch's outputs read back for review (the app's review queue): the clips of its
//! `summary.csv`, in its order, each with what its folder's marker says — where its source is,
//! its results (`tracks.txt`, with `classes.csv` beside it), the ground truth and the lines it
//! was run with, its parameters — and its status and result as the summary gives them.
//!
//! A clip's source is the absolute path its marker recorded (`files.source`); a marker written
//! before those were recorded gives the path as the batch was given it, found relative to the
//! working folder or to the batch folder's parent (where `batch clips --out out` was run). Its
//! lines are its folder's `lines.json` (what `batch --lines` wrote), else the lines file it was
//! run with.

use super::marker::{self, ClipResult, State, DONE_FILE, FAILED_FILE};
use super::summary::Status;
use crate::{Error, Params, Result};
use std::path::{Path, PathBuf};

/// The summary file a batch's output folder holds.
pub const SUMMARY_FILE: &str = "summary.csv";

/// A batch's outputs.
#[derive(Debug, Clone)]
pub struct Review {
    /// The batch's output folder.
    pub dir: PathBuf,
    /// Its clips, in the summary's order.
    pub clips: Vec<ReviewClip>,
}

/// One clip of a batch, for review.
#[derive(Debug, Clone)]
pub struct ReviewClip {
    /// Its folder's name.
    pub name: String,
    pub status: Status,
    /// Why it failed, or why it is pending.
    pub error: String,
    pub result: Option<ClipResult>,
    /// The video file or image folder it was run on.
    pub source: PathBuf,
    /// Its output folder, `DIR/NAME/`.
    pub folder: PathBuf,
    /// The results the batch wrote (`tracks.txt`), when there.
    pub tracks: Option<PathBuf>,
    /// The ground truth it was scored against.
    pub gt: Option<PathBuf>,
    /// Its counting lines: the folder's `lines.json`, else the lines file it was run with.
    pub lines: Option<PathBuf>,
    /// The parameters it was run with (every key), when its marker has them.
    pub params: Option<Params>,
}

impl ReviewClip {
    /// Whether its source is no longer where the batch found it.
    pub fn source_missing(&self) -> bool {
        !self.source.exists()
    }
}

/// The batch output folder `path` names, and the clip it names: the folder itself (holding
/// `summary.csv`), its `summary.csv`, or one clip's folder inside it (holding `done.json` or
/// `failed.json`). None when it is none of these.
pub fn locate(path: &Path) -> Option<(PathBuf, Option<String>)> {
    let has_summary = |d: &Path| d.join(SUMMARY_FILE).is_file();
    if path.is_file() {
        let parent = path.parent()?;
        let named = path.file_name().is_some_and(|n| n == SUMMARY_FILE);
        return named.then(|| (parent.to_path_buf(), None));
    }
    if has_summary(path) {
        return Some((path.to_path_buf(), None));
    }
    let marked = path.join(DONE_FILE).is_file() || path.join(FAILED_FILE).is_file();
    let parent = path.parent().filter(|p| has_summary(p))?;
    let name = path.file_name()?.to_string_lossy().into_owned();
    marked.then(|| (parent.to_path_buf(), Some(name)))
}

/// Whether `path` names a batch's output folder (see [`locate`]).
pub fn is_batch_output(path: &Path) -> bool {
    locate(path).is_some()
}

/// Reads the batch `path` names (see [`locate`]), and the position of the clip it names.
pub fn read(path: &Path) -> Result<(Review, Option<usize>)> {
    std::fs::metadata(path).map_err(|e| Error::io("reading", path, e))?;
    let Some((dir, named)) = locate(path) else {
        return Err(Error::Invalid(format!(
            "{} is not a batch's results: it has no {SUMMARY_FILE} (the folder `trafficscope batch \
             --out DIR` writes holds {SUMMARY_FILE}, summary.md and a folder per clip with its {DONE_FILE})",
            path.display()
        )));
    };
    let summary = dir.join(SUMMARY_FILE);
    let text = std::fs::read_to_string(&summary).map_err(|e| Error::io("reading", &summary, e))?;
    let rows = summary_rows(&summary, &text)?;
    if rows.is_empty() {
        return Err(Error::Invalid(format!(
            "{} names no clip",
            summary.display()
        )));
    }
    let clips: Vec<ReviewClip> = rows.into_iter().map(|r| clip_of(&dir, r)).collect();
    let at = named.and_then(|n| clips.iter().position(|c| c.name == n));
    Ok((Review { dir, clips }, at))
}

/// A summary row's cells that matter here.
struct SummaryRow {
    clip: String,
    source: String,
    status: Status,
    error: String,
}

fn parse_status(s: &str) -> Option<Status> {
    [Status::Ok, Status::Skipped, Status::Failed, Status::Pending]
        .into_iter()
        .find(|st| st.name() == s)
}

fn summary_rows(path: &Path, text: &str) -> Result<Vec<SummaryRow>> {
    let bad = |line: usize, message: String| Error::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let records = csv_records(text).map_err(|(line, m)| bad(line, m))?;
    let mut records = records.into_iter();
    let Some((_, header)) = records.next() else {
        return Err(bad(1, "empty: no header row".into()));
    };
    let col = |name: &str| header.iter().position(|h| h == name);
    let (Some(clip), Some(status)) = (col("clip"), col("status")) else {
        return Err(bad(
            1,
            "no clip and status columns: not a batch summary".into(),
        ));
    };
    let (source, error) = (col("source"), col("error"));
    let cell = |cells: &[String], c: Option<usize>| {
        c.and_then(|c| cells.get(c)).cloned().unwrap_or_default()
    };
    let mut rows = Vec::new();
    for (line, cells) in records {
        let name = cell(&cells, Some(clip));
        if name.is_empty() {
            continue;
        }
        let st = cell(&cells, Some(status));
        let status =
            parse_status(&st).ok_or_else(|| bad(line, format!("unknown status {st:?}")))?;
        rows.push(SummaryRow {
            clip: name,
            source: cell(&cells, source),
            status,
            error: cell(&cells, error),
        });
    }
    Ok(rows)
}

/// A CSV record: the line it starts on, its cells.
type Record = (usize, Vec<String>);

/// The records of a CSV text with the line each starts on (quotes as RFC 4180, a quoted cell
/// may hold line breaks); blank lines skipped.
fn csv_records(text: &str) -> std::result::Result<Vec<Record>, (usize, String)> {
    let mut out = Vec::new();
    let (mut cells, mut cell) = (Vec::new(), String::new());
    let (mut quoted, mut line, mut start) = (false, 1, 1);
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                cell.push('"');
            }
            (true, '"') => quoted = false,
            (false, '"') if cell.is_empty() => quoted = true,
            (false, ',') => cells.push(std::mem::take(&mut cell)),
            (false, '\r') => {}
            (false, '\n') => {
                cells.push(std::mem::take(&mut cell));
                let row = std::mem::take(&mut cells);
                if !(row.len() == 1 && row[0].is_empty()) {
                    out.push((start, row));
                }
                line += 1;
                start = line;
            }
            (_, c) => {
                if c == '\n' {
                    line += 1;
                }
                cell.push(c);
            }
        }
    }
    if quoted {
        return Err((start, "a quoted cell is not closed".into()));
    }
    if !cell.is_empty() || !cells.is_empty() {
        cells.push(cell);
        out.push((start, cells));
    }
    Ok(out)
}

/// A path as a marker or the summary gave it: absolute as it is; relative, found against the
/// working folder or the batch folder's parent (else taken against the working folder).
fn resolve(dir: &Path, given: &str) -> PathBuf {
    let p = PathBuf::from(given);
    if p.is_absolute() {
        return p;
    }
    let cwd = std::env::current_dir().unwrap_or_default();
    let candidates = [Some(cwd.join(&p)), dir.parent().map(|d| d.join(&p))];
    candidates
        .iter()
        .flatten()
        .find(|c| c.exists())
        .cloned()
        .unwrap_or_else(|| cwd.join(&p))
}

fn clip_of(dir: &Path, row: SummaryRow) -> ReviewClip {
    let folder = dir.join(&row.clip);
    let (mut source, mut files, mut result, mut params) = (row.source.clone(), None, None, None);
    match marker::read_state(dir, &row.clip) {
        State::Done(d) => {
            source = d.source;
            files = d.files;
            result = Some(d.result);
            params = d
                .inputs
                .get("params")
                .and_then(|p| Params::from_json_str(&p.to_string()).ok());
        }
        State::Failed(f) => {
            source = f.source;
            files = f.files;
            result = f.result;
        }
        State::Missing | State::Damaged(_) => {}
    }
    let file = |name: &str| Some(folder.join(name)).filter(|p| p.is_file());
    let files = files.unwrap_or_default();
    let source = match files.source.is_empty() {
        true => resolve(dir, &source),
        false => PathBuf::from(&files.source),
    };
    ReviewClip {
        name: row.clip,
        status: row.status,
        error: row.error,
        result,
        source,
        tracks: file("tracks.txt"),
        gt: files.gt.map(PathBuf::from),
        lines: file("lines.json").or(files.lines.map(PathBuf::from)),
        params,
        folder,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_batch_folder_its_summary_and_a_clip_folder_name_the_batch() {
        let out = tempfile::tempdir().unwrap();
        let d = out.path();
        assert!(read(d).unwrap_err().to_string().contains("not a batch"));
        std::fs::write(
            d.join(SUMMARY_FILE),
            "clip,source,status,error,frames\na,/x/a.mp4,ok,,3\nb,b.mp4,failed,\"bad,\nworse\",\n",
        )
        .unwrap();
        std::fs::create_dir_all(d.join("a")).unwrap();
        std::fs::write(d.join("a/tracks.txt"), "").unwrap();
        std::fs::write(
            d.join("a").join(DONE_FILE),
            r#"{"source": "a.mp4", "fingerprint": "f", "inputs": {"params": {"c": 3.0}},
                "result": {"frames": 3, "seconds": 0.1, "counts": {"car": 1, "bike": 0, "pedestrian": 0}},
                "files": {"source": "/clips/a.mp4", "gt": "/clips/gt.json"}}"#,
        )
        .unwrap();
        std::fs::create_dir_all(d.join("b")).unwrap();
        std::fs::write(
            d.join("b").join(FAILED_FILE),
            r#"{"source": "b.mp4", "fingerprint": null, "error": "bad"}"#,
        )
        .unwrap();
        let (r, at) = read(d).unwrap();
        assert_eq!(at, None);
        let names: Vec<&str> = r.clips.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["a", "b"]);
        let a = &r.clips[0];
        assert_eq!(a.status, Status::Ok);
        assert_eq!(a.source, PathBuf::from("/clips/a.mp4"));
        assert_eq!(a.gt, Some(PathBuf::from("/clips/gt.json")));
        assert_eq!(a.tracks, Some(d.join("a/tracks.txt")));
        assert_eq!(a.params.as_ref().map(|p| p.c), Some(3.0));
        assert_eq!(a.result.as_ref().map(|r| r.counts.car), Some(1));
        let b = &r.clips[1];
        assert_eq!(
            (b.status, b.error.as_str()),
            (Status::Failed, "bad,\nworse")
        );
        assert!(b.tracks.is_none() && b.params.is_none());
        assert_eq!(read(&d.join(SUMMARY_FILE)).unwrap().1, None);
        assert_eq!(read(&d.join("b")).unwrap().1, Some(1));
        // A summary that is not one.
        std::fs::write(d.join(SUMMARY_FILE), "name,value\nx,1\n").unwrap();
        let e = read(d).unwrap_err().to_string();
        assert!(
            e.contains("summary.csv:1") && e.contains("not a batch summary"),
            "{e}"
        );
    }
}
