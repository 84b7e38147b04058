//! A MOTChallenge sequence folder, as TrackEval's and Datumaro's MOT readers take it:
//! `SEQ/gt/gt.txt` (MOT16/17 ground truth, [`super::mot`]) and `SEQ/seqinfo.ini`:
//!
//! ```text
//! [Sequence]
//! name=SEQ
//! imDir=img1
//! frameRate=25
//! seqLength=700
//! imWidth=320
//! imHeight=240
//! imExt=.jpg
//! ```
//!
//! `seqLength` is the number of frames (1..=seqLength are the sequence: TrackEval scores them,
//! Datumaro makes one item per frame, named `imDir/000001.jpg …` after `imExt`).

use super::model::{FrameRange, GroundTruth};
use crate::class::Class;
use crate::files::{read_text, write_atomic};
use crate::{Error, Result};
use std::fmt::Write as _;
use std::path::Path;

/// What `seqinfo.ini` says.
#[derive(Debug, Clone, PartialEq)]
pub struct SeqInfo {
    pub name: String,
    pub frame_rate: f64,
    /// Frames 1..=length.
    pub length: usize,
    pub width: u32,
    pub height: u32,
    pub im_dir: String,
    pub im_ext: String,
}

/// Whether `dir` is a sequence folder (it has `gt/gt.txt`).
pub fn is_sequence(dir: &Path) -> bool {
    dir.join("gt").join("gt.txt").is_file()
}

/// The text of `seqinfo.ini`.
pub fn seqinfo_text(info: &SeqInfo) -> String {
    let mut s = String::from("[Sequence]\n");
    let _ = writeln!(s, "name={}", info.name);
    let _ = writeln!(s, "imDir={}", info.im_dir);
    let _ = writeln!(s, "frameRate={}", super::mot::num(info.frame_rate));
    let _ = writeln!(s, "seqLength={}", info.length);
    let _ = writeln!(s, "imWidth={}", info.width);
    let _ = writeln!(s, "imHeight={}", info.height);
    let _ = writeln!(s, "imExt={}", info.im_ext);
    s
}

/// Parses `seqinfo.ini`; `seqLength` is required, the rest defaults (name: the folder's,
/// `img1`, `.jpg`, sizes and frame rate 0 when absent). Errors name the file and the line.
pub fn parse_seqinfo(path: &Path, text: &str) -> Result<SeqInfo> {
    let mut info = SeqInfo {
        name: String::new(),
        frame_rate: 0.0,
        length: 0,
        width: 0,
        height: 0,
        im_dir: "img1".into(),
        im_ext: ".jpg".into(),
    };
    let mut length = None;
    for (i, raw) in text.lines().enumerate() {
        let l = raw.trim_start_matches('\u{feff}').trim();
        if l.is_empty() || l.starts_with(['[', ';', '#']) {
            continue;
        }
        let err = |message: String| Error::Parse {
            path: path.to_path_buf(),
            line: i + 1,
            message,
        };
        let (key, value) = l
            .split_once('=')
            .ok_or_else(|| err(format!("'{l}' is not key=value")))?;
        let (key, value) = (key.trim().to_ascii_lowercase(), value.trim());
        let whole = |what: &str| -> Result<u64> {
            value
                .parse::<u64>()
                .map_err(|_| err(format!("{what}: '{value}' is not a whole number")))
        };
        match key.as_str() {
            "name" => info.name = value.to_string(),
            "imdir" => info.im_dir = value.to_string(),
            "imext" => info.im_ext = value.to_string(),
            "seqlength" => length = Some(whole("seqLength")? as usize),
            "imwidth" => info.width = whole("imWidth")? as u32,
            "imheight" => info.height = whole("imHeight")? as u32,
            "framerate" => {
                info.frame_rate = value
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite() && *v >= 0.0)
                    .ok_or_else(|| err(format!("frameRate: '{value}' is not a number")))?
            }
            _ => {}
        }
    }
    info.length = length.ok_or_else(|| Error::Parse {
        path: path.to_path_buf(),
        line: 1,
        message: "no seqLength: the number of frames of the sequence".into(),
    })?;
    Ok(info)
}

/// The frame rate a MOTChallenge sequence gives for its image folder `images` (`seqinfo.ini`
/// in the folder or its parent, `frameRate` above 0), with the file it came from. A missing
/// file is `Ok(None)`; a file that does not parse is its error (path and line).
pub fn frame_rate_of_images(images: &Path) -> Result<Option<(f64, std::path::PathBuf)>> {
    for dir in [Some(images), images.parent()].into_iter().flatten() {
        let ini = dir.join("seqinfo.ini");
        if !ini.is_file() {
            continue;
        }
        let text = crate::files::read_text(&ini)?;
        let info = parse_seqinfo(&ini, &text)?;
        return Ok((info.frame_rate > 0.0).then_some((info.frame_rate, ini)));
    }
    Ok(None)
}

/// Reads a sequence folder's ground truth (`gt/gt.txt`; `class` for a 10-column one); with a
/// `seqinfo.ini`, frames 1..=seqLength are the annotated frames and a box beyond is an error.
pub fn read(dir: &Path, class: Option<Class>) -> Result<GroundTruth> {
    let gt_path = dir.join("gt").join("gt.txt");
    let mut gt = super::mot::read_ground_truth(&gt_path, class)?;
    let ini = dir.join("seqinfo.ini");
    if ini.is_file() {
        let info = parse_seqinfo(&ini, &read_text(&ini)?)?;
        if let Some(r) = gt.box_range() {
            if r.last > info.length {
                return Err(Error::Invalid(format!(
                    "{}: a box in frame {} is beyond seqLength {} of {}",
                    gt_path.display(),
                    r.last,
                    info.length,
                    ini.display()
                )));
            }
        }
        gt.annotated = FrameRange::new(1, info.length.max(1)).ok();
    }
    Ok(gt)
}

/// Writes `gt` as the sequence folder `dir` (created if missing): `gt/gt.txt` (MOT16/17) and
/// `seqinfo.ini`, each atomically. A box beyond `info.length` is refused before anything is
/// written.
pub fn write(dir: &Path, gt: &GroundTruth, info: &SeqInfo) -> Result<()> {
    if let Some(r) = gt.box_range() {
        if r.last > info.length {
            return Err(Error::Invalid(format!(
                "a box in frame {} is beyond the sequence's {} frames (seqLength)",
                r.last, info.length
            )));
        }
    }
    if dir.is_file() {
        return Err(Error::Invalid(format!(
            "{} is a file: a MOTChallenge sequence is a folder (gt/gt.txt, seqinfo.ini)",
            dir.display()
        )));
    }
    let gt_dir = dir.join("gt");
    std::fs::create_dir_all(&gt_dir).map_err(|e| Error::io("creating", &gt_dir, e))?;
    write_atomic(&gt_dir.join("gt.txt"), super::mot::to_mot16(gt).as_bytes())?;
    write_atomic(&dir.join("seqinfo.ini"), seqinfo_text(info).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seqinfo_reads_back_and_names_bad_lines() {
        let info = SeqInfo {
            name: "hw".into(),
            frame_rate: 29.97,
            length: 700,
            width: 320,
            height: 240,
            im_dir: "img1".into(),
            im_ext: ".jpg".into(),
        };
        let text = seqinfo_text(&info);
        assert!(text.starts_with("[Sequence]\nname=hw\n"), "{text}");
        assert_eq!(parse_seqinfo(Path::new("s.ini"), &text).unwrap(), info);
        let e = parse_seqinfo(Path::new("s.ini"), "[Sequence]\nseqLength=x\n").unwrap_err();
        assert!(matches!(e, Error::Parse { line: 2, .. }), "{e}");
        let e = parse_seqinfo(Path::new("s.ini"), "[Sequence]\nname=a\n").unwrap_err();
        assert!(e.to_string().contains("seqLength"), "{e}");
    }
}
