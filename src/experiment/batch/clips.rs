//! The clips of a batch: a folder's video files and image folders, or the rows of a manifest
//! (CSV); each with its output folder's name, unique in the batch; the stable order and the
//! shards.
//!
//! **Folder**: its video files (by extension, [`VIDEO_EXTENSIONS`]), its subfolders that hold
//! images, and its subfolders whose `input/` holds images (a CDnet folder: the clip is
//! `input/`, so its `ROI.bmp` is found). Not recursive; entries whose name starts with `.` are
//! left out.
//!
//! **Manifest**: a CSV file with a header row; `clip` is required, `roi`, `lines` (a lines JSON
//! file), `params` (a parameters JSON file), `preset` and `gt` (ground truth) are optional; an
//! empty cell is "not given". Relative paths are relative to the manifest's folder. Blank lines
//! and lines starting with `#` are skipped; a cell may be quoted (`"a, b.mp4"`, `""` for a
//! quote).
//!
//! **Names**: the clip's path relative to the folder or the manifest's folder, the last
//! component without its extension when it is a file, components joined by `__`, characters
//! other than letters, digits, `-`, `_`, `.` replaced by `_` (an absolute path or one through
//! `..` gives its last component only). Clips that would share a name each get `-` and 8 hex
//! digits of a hash of their origin (the folder entry, or the manifest row's text), so the names
//! depend on nothing else. The batch's order is the names' byte order.

use crate::{Error, Result};
use std::path::{Component, Path, PathBuf};

/// The extensions of the files a folder's listing takes as video clips (case-insensitive).
pub const VIDEO_EXTENSIONS: &[&str] = &[
    "mp4", "avi", "mkv", "mov", "webm", "m4v", "mpg", "mpeg", "wmv", "ts", "mts", "flv",
];

/// The columns a manifest may have.
pub const MANIFEST_COLUMNS: &[&str] = &["clip", "roi", "lines", "params", "preset", "gt"];

/// One clip of a batch and its own options.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Clip {
    /// A video file or an image folder.
    pub source: PathBuf,
    /// Its output folder's name, unique in the batch.
    pub name: String,
    /// Where it was named: the folder entry, or `manifest.csv:LINE`.
    pub origin: String,
    pub roi: Option<PathBuf>,
    pub lines: Option<PathBuf>,
    pub params: Option<PathBuf>,
    pub preset: Option<String>,
    pub gt: Option<PathBuf>,
}

impl Clip {
    fn new(source: PathBuf, origin: String) -> Self {
        Self {
            source,
            name: String::new(),
            origin,
            roi: None,
            lines: None,
            params: None,
            preset: None,
            gt: None,
        }
    }
}

/// The clips of `path`: a folder's listing, or a manifest file's rows; named and in the
/// batch's order.
pub fn discover(path: &Path) -> Result<Vec<Clip>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io("reading", path, e))?;
    let (clips, keys) = if meta.is_dir() {
        from_folder(path)?
    } else {
        from_manifest(path)?
    };
    let mut clips = name_clips(clips, &keys)?;
    clips.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(clips)
}

/// A clip with the path it is named by, and the text its name's hash is taken of.
type Listed = (Vec<(Clip, String)>, Vec<String>);

/// How deep [`from_folder`] looks into folders that are not clips themselves.
const MAX_DEPTH: usize = 8;

/// The clips of a folder: its video files and image folders (a folder of images, or a CDnet
/// folder with `input/`), and those of its other subfolders, down to [`MAX_DEPTH`] (a camera
/// per folder: `north/highway.mp4` is named `north__highway`).
fn from_folder(dir: &Path) -> Result<Listed> {
    let (mut clips, mut keys) = (Vec::new(), Vec::new());
    walk(dir, dir, 0, &mut clips, &mut keys)?;
    Ok((clips, keys))
}

fn walk(
    root: &Path,
    dir: &Path,
    depth: usize,
    clips: &mut Vec<(Clip, String)>,
    keys: &mut Vec<String>,
) -> Result<()> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io("listing", dir, e))?;
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for p in paths {
        let Some(file_name) = p.file_name().map(|n| n.to_string_lossy().into_owned()) else {
            continue;
        };
        if file_name.starts_with('.') {
            continue;
        }
        let rel_path = p.strip_prefix(root).unwrap_or(&p).to_path_buf();
        let source = if p.is_dir() {
            if holds_images(&p) {
                p.clone()
            } else if holds_images(&p.join("input")) {
                p.join("input")
            } else {
                if depth + 1 < MAX_DEPTH {
                    walk(root, &p, depth + 1, clips, keys)?;
                }
                continue;
            }
        } else if is_video_file(&p) {
            p.clone()
        } else {
            continue;
        };
        let key = rel_path.to_string_lossy().into_owned();
        clips.push((
            Clip::new(source, key.clone()),
            relative_name(&rel_path, p.is_dir()),
        ));
        keys.push(key);
    }
    Ok(())
}

/// Whether `path` is a file with one of [`VIDEO_EXTENSIONS`].
pub fn is_video_file(path: &Path) -> bool {
    path.is_file()
        && path.extension().is_some_and(|x| {
            VIDEO_EXTENSIONS.contains(&x.to_string_lossy().to_ascii_lowercase().as_str())
        })
}

fn holds_images(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries
            .filter_map(|e| e.ok())
            .any(|e| e.path().is_file() && crate::video::is_image_file(&e.path()))
    })
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .or(p.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn from_manifest(path: &Path) -> Result<Listed> {
    let text = crate::files::read_text(path)?;
    let base = path.parent().unwrap_or(Path::new(""));
    let file = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string());
    let err = |line: usize, message: String| Error::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut rows = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((header_line, header)) = rows.next() else {
        return Err(err(
            0,
            "the manifest is empty (a header row `clip,…` is needed)".into(),
        ));
    };
    let columns: Vec<String> = split_csv(header)
        .map_err(|m| err(header_line, m))?
        .into_iter()
        .map(|c| c.trim().to_ascii_lowercase())
        .collect();
    for (i, c) in columns.iter().enumerate() {
        if !MANIFEST_COLUMNS.contains(&c.as_str()) {
            return Err(err(
                header_line,
                format!(
                    "unknown column {c:?}: the columns are {}",
                    MANIFEST_COLUMNS.join(", ")
                ),
            ));
        }
        if columns[..i].contains(c) {
            return Err(err(header_line, format!("column {c:?} is given twice")));
        }
    }
    if !columns.iter().any(|c| c == "clip") {
        return Err(err(header_line, "the header has no `clip` column".into()));
    }
    let (mut clips, mut keys) = (Vec::new(), Vec::new());
    for (line, row) in rows {
        let cells = split_csv(row).map_err(|m| err(line, m))?;
        if cells.len() > columns.len() {
            return Err(err(
                line,
                format!(
                    "{} cells but the header has {} columns",
                    cells.len(),
                    columns.len()
                ),
            ));
        }
        let cell = |name: &str| {
            columns
                .iter()
                .position(|c| c == name)
                .and_then(|i| cells.get(i))
                .map(|c| c.trim().to_string())
                .filter(|c| !c.is_empty())
        };
        let file_cell = |name: &str| cell(name).map(|c| base.join(c));
        let Some(clip_text) = cell("clip") else {
            return Err(err(line, "no clip given".into()));
        };
        let mut clip = Clip::new(base.join(&clip_text), format!("{file}:{line}"));
        clip.roi = file_cell("roi");
        clip.lines = file_cell("lines");
        clip.params = file_cell("params");
        clip.preset = cell("preset");
        clip.gt = file_cell("gt");
        let rel = relative_name(Path::new(&clip_text), clip.source.is_dir());
        clips.push((clip, rel));
        keys.push(row.to_string());
    }
    Ok((clips, keys))
}

/// The path a manifest gives, as a name: its normal components (the last without its
/// extension when it is a file), or only the last for an absolute path or one through `..`.
fn relative_name(p: &Path, is_dir: bool) -> String {
    let last = |p: &Path| {
        if is_dir {
            p.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        } else {
            stem(p)
        }
    };
    let plain = p
        .components()
        .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
    if !plain {
        return last(p);
    }
    let mut parts: Vec<String> = p
        .parent()
        .into_iter()
        .flat_map(|d| d.components())
        .filter_map(|c| match c {
            Component::Normal(n) => Some(n.to_string_lossy().into_owned()),
            _ => None,
        })
        .collect();
    parts.push(last(p));
    parts.join("__")
}

/// One CSV row's cells (quotes as RFC 4180, within the line).
fn split_csv(line: &str) -> std::result::Result<Vec<String>, String> {
    let mut cells = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        let cell = cells.last_mut().ok_or("no cell")?;
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                cell.push('"');
            }
            (true, '"') => quoted = false,
            (false, '"') if cell.trim().is_empty() => {
                cell.clear();
                quoted = true;
            }
            (false, ',') => cells.push(String::new()),
            (_, c) => cell.push(c),
        }
    }
    if quoted {
        return Err("a quoted cell is not closed".into());
    }
    Ok(cells)
}

/// A name with only letters, digits, `-`, `_` and `.`, not starting with `.`, never empty.
fn sanitize(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.starts_with('.') {
        s.replace_range(0..1, "_");
    }
    if s.is_empty() || s == "summary.csv" || s == "summary.md" {
        s.push_str("clip");
    }
    s
}

fn name_clips(listed: Vec<(Clip, String)>, keys: &[String]) -> Result<Vec<Clip>> {
    let bases: Vec<String> = listed.iter().map(|(_, rel)| sanitize(rel)).collect();
    let mut clips = Vec::with_capacity(listed.len());
    for (i, (mut clip, _)) in listed.into_iter().enumerate() {
        let shared = bases.iter().filter(|b| **b == bases[i]).count() > 1;
        clip.name = if shared {
            let h = xxhash_rust::xxh3::xxh3_64(keys[i].as_bytes());
            format!("{}-{:08x}", bases[i], h >> 32)
        } else {
            bases[i].clone()
        };
        clips.push(clip);
    }
    for (i, c) in clips.iter().enumerate() {
        if let Some(other) = clips[..i].iter().find(|o| o.name == c.name) {
            return Err(Error::Invalid(format!(
                "{} and {} name the same clip with the same options ({})",
                other.origin,
                c.origin,
                c.source.display()
            )));
        }
    }
    Ok(clips)
}

/// Shard `index` of `count` (1-based): the clips at positions `index - 1`, `index - 1 +
/// count`, … of the batch's order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Every clip.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// `I/N`, 1 ≤ I ≤ N.
    pub fn parse(text: &str) -> Result<Self> {
        let bad = |why: &str| Error::Invalid(format!("--shard {text:?}: {why}"));
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| bad("expected I/N, for example 1/4"))?;
        let parse = |v: &str| v.trim().parse::<usize>().map_err(|_| bad("expected I/N"));
        let (index, count) = (parse(i)?, parse(n)?);
        if count == 0 || index == 0 || index > count {
            return Err(bad("I is 1-based and at most N (1/4 … 4/4)"));
        }
        Ok(Self { index, count })
    }

    /// Whether the clip at `position` (0-based, in the batch's order) is this shard's.
    pub fn takes(&self, position: usize) -> bool {
        position % self.count == self.index - 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_take_every_nth_and_bad_ones_are_refused() {
        let s = Shard::parse("2/3").unwrap();
        let taken: Vec<usize> = (0..8).filter(|&p| s.takes(p)).collect();
        assert_eq!(taken, [1, 4, 7]);
        for bad in ["0/3", "4/3", "1/0", "1", "a/b", "1/2/3"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn csv_cells_and_names() {
        assert_eq!(
            split_csv(r#"a.mp4, "b, c.json" ,"x""y""#).unwrap(),
            ["a.mp4", "b, c.json ", "x\"y"]
        );
        assert!(split_csv(r#""open"#).is_err());
        assert_eq!(
            relative_name(Path::new("a/b/clip.mp4"), false),
            "a__b__clip"
        );
        assert_eq!(relative_name(Path::new("../x/clip.mp4"), false), "clip");
        assert_eq!(relative_name(Path::new("/abs/in.d"), true), "in.d");
        assert_eq!(sanitize(".hidden clip"), "_hidden_clip");
    }

    #[test]
    fn clips_sharing_a_name_get_a_hash_each() {
        let listed = vec![
            (Clip::new("a/x.mp4".into(), "a".into()), "x".to_string()),
            (Clip::new("b/x.mp4".into(), "b".into()), "x".to_string()),
            (Clip::new("y.mp4".into(), "c".into()), "y".to_string()),
        ];
        let keys = ["row a".to_string(), "row b".into(), "row c".into()];
        let clips = name_clips(listed, &keys).unwrap();
        assert!(clips[0].name.starts_with("x-") && clips[1].name.starts_with("x-"));
        assert_ne!(clips[0].name, clips[1].name);
        assert_eq!(clips[2].name, "y");
    }
}
