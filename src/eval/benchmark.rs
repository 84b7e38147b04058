//! Many sequences: a MOTChallenge-style folder scored sequence by sequence, and combined as
//! TrackEval combines them.
//!
//! The ground-truth folder holds one folder per sequence, `SEQ/gt/gt.txt` (MOT16/17 ground
//! truth) and `SEQ/seqinfo.ini` (its `seqLength` is the number of frames scored, 1..seqLength);
//! the sequences are those of a seqmap (a file whose first line is a header, then one name a
//! line: the one file of `seqmaps/`, or the one given), else every folder with `gt/gt.txt`, by
//! name. The results folder holds one file per sequence, `SEQ.txt` (MOT results, with
//! `SEQ.classes.csv` beside it if any, or KITTI tracking).
//!
//! Combined (TrackEval's `combine_sequences`): TP, FP, FN, IDSW, Frag, MT/PT/ML, IDTP, IDFP,
//! IDFN and the IoU of the matches summed, the ratios computed from the sums; HOTA from the
//! per-α sums ([`super::hota::HotaCounts::combine`]).

use super::clear::ClearMetrics;
use super::hota::{Hota, HotaCounts};
use super::report::{fmt_ratio, ReportFormat};
use super::{evaluate, EvalOptions};
use crate::ground_truth::{self, mot, FrameRange, ReadOptions};
use crate::{Error, Result};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The scores of one sequence (or of all combined).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SequenceScores {
    pub name: String,
    /// Frames scored (seqLength; summed when combined).
    pub frames: usize,
    pub clear: ClearMetrics,
    pub hota: Hota,
}

/// Every sequence, then the combined row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchmarkReport {
    pub sequences: Vec<SequenceScores>,
    pub combined: SequenceScores,
}

/// Whether a folder looks like a MOTChallenge benchmark (a `seqmaps/` folder, or a sequence
/// folder with `gt/gt.txt`).
pub fn is_benchmark_folder(dir: &Path) -> bool {
    if !dir.is_dir() {
        return false;
    }
    if dir.join("seqmaps").is_dir() {
        return true;
    }
    std::fs::read_dir(dir)
        .map(|rd| {
            rd.flatten()
                .any(|e| e.path().join("gt").join("gt.txt").is_file())
        })
        .unwrap_or(false)
}

fn read_seqmap(path: &Path) -> Result<Vec<String>> {
    let text = crate::files::read_text(path)?;
    let names: Vec<String> = text
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').next())
        .map(|n| n.trim().to_string())
        .filter(|n| !n.is_empty())
        .collect();
    if names.is_empty() {
        return Err(Error::Parse {
            path: path.to_path_buf(),
            line: 0,
            message:
                "the seqmap names no sequence (its first line is a header, then one name a line)"
                    .into(),
        });
    }
    Ok(names)
}

/// The sequence names of a benchmark folder (see the module docs).
pub fn sequence_names(dir: &Path, seqmap: Option<&Path>) -> Result<Vec<String>> {
    if let Some(p) = seqmap {
        return read_seqmap(p);
    }
    let maps = dir.join("seqmaps");
    if maps.is_dir() {
        let mut files: Vec<PathBuf> = std::fs::read_dir(&maps)
            .map_err(|e| Error::io("reading", &maps, e))?
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "txt"))
            .collect();
        files.sort();
        match files.len() {
            0 => {}
            1 => return read_seqmap(&files[0]),
            _ => {
                let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
                return Err(Error::Invalid(format!(
                    "{} holds {} seqmaps ({}): give one with --seqmap FILE",
                    maps.display(),
                    files.len(),
                    names.join(", ")
                )));
            }
        }
    }
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map_err(|e| Error::io("reading", dir, e))?
        .flatten()
        .filter(|e| e.path().join("gt").join("gt.txt").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    if names.is_empty() {
        return Err(Error::Invalid(format!(
            "{}: no sequence (no seqmaps/ and no SEQ/gt/gt.txt)",
            dir.display()
        )));
    }
    Ok(names)
}

/// `seqLength` of a `seqinfo.ini`.
pub fn seq_length(ini: &Path) -> Result<usize> {
    let text = crate::files::read_text(ini)?;
    for (i, l) in text.lines().enumerate() {
        if let Some((k, v)) = l.split_once('=') {
            if k.trim().eq_ignore_ascii_case("seqLength") {
                return v
                    .trim()
                    .parse::<usize>()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or_else(|| Error::Parse {
                        path: ini.to_path_buf(),
                        line: i + 1,
                        message: format!("seqLength: '{}' is not a whole number ≥ 1", v.trim()),
                    });
            }
        }
    }
    Err(Error::Parse {
        path: ini.to_path_buf(),
        line: 0,
        message: "no seqLength in [Sequence]".into(),
    })
}

fn score_sequence(
    gt_dir: &Path,
    pred_dir: &Path,
    name: &str,
    opts: &EvalOptions,
) -> Result<SequenceScores> {
    let seq = gt_dir.join(name);
    let frames = seq_length(&seq.join("seqinfo.ini"))?;
    let gt = mot::read_ground_truth(&seq.join("gt").join("gt.txt"), None)?;
    let pred_path = pred_dir.join(format!("{name}.txt"));
    if !pred_path.is_file() {
        return Err(Error::Invalid(format!(
            "no results for sequence {name}: {} is missing",
            pred_path.display()
        )));
    }
    let pred = ground_truth::read_predictions(&pred_path, &ReadOptions::default())?;
    if let Some(last) = pred.last_frame().filter(|&l| l > frames) {
        return Err(Error::Invalid(format!(
            "{}: results reach frame {last}, beyond the sequence's {frames} frames (seqLength in {})",
            pred_path.display(),
            seq.join("seqinfo.ini").display()
        )));
    }
    let opts = EvalOptions {
        window: Some(FrameRange::new(1, frames)?),
        ..*opts
    };
    let r = evaluate(&gt, &pred, &opts)?;
    Ok(SequenceScores {
        name: name.to_string(),
        frames,
        clear: r.clear,
        hota: r.hota,
    })
}

fn ratio(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        f64::NAN
    } else {
        a / b
    }
}

/// CLEAR and identity scores of sequences combined: counts summed, ratios from the sums.
pub fn combine_clear(parts: &[&ClearMetrics]) -> ClearMetrics {
    let mut m = ClearMetrics::default();
    let mut iou_sum = 0.0;
    for p in parts {
        m.tp += p.tp;
        m.fp += p.fp;
        m.fn_ += p.fn_;
        m.idsw += p.idsw;
        m.frag += p.frag;
        m.gt += p.gt;
        m.detections += p.detections;
        m.objects += p.objects;
        m.mt += p.mt;
        m.pt += p.pt;
        m.ml += p.ml;
        m.idtp += p.idtp;
        m.idfp += p.idfp;
        m.idfn += p.idfn;
        if p.tp > 0 {
            iou_sum += p.motp * p.tp as f64;
        }
    }
    let (tp, fp, fn_, gt) = (m.tp as f64, m.fp as f64, m.fn_ as f64, m.gt as f64);
    m.mota = 1.0 - ratio(fn_ + fp + m.idsw as f64, gt);
    m.moda = 1.0 - ratio(fn_ + fp, gt);
    m.motp = ratio(iou_sum, tp);
    m.precision = ratio(tp, tp + fp);
    m.recall = ratio(tp, gt);
    let (idtp, idfp, idfn) = (m.idtp as f64, m.idfp as f64, m.idfn as f64);
    m.idp = ratio(idtp, idtp + idfp);
    m.idr = ratio(idtp, idtp + idfn);
    m.idf1 = ratio(2.0 * idtp, 2.0 * idtp + idfp + idfn);
    m
}

/// Scores every sequence of the benchmark folder `gt_dir` against `pred_dir/SEQ.txt`.
pub fn evaluate_benchmark(
    gt_dir: &Path,
    pred_dir: &Path,
    seqmap: Option<&Path>,
    opts: &EvalOptions,
) -> Result<BenchmarkReport> {
    if !pred_dir.is_dir() {
        return Err(Error::Invalid(format!(
            "{} is a benchmark folder: --pred must be the folder of results files (SEQ.txt), not {}",
            gt_dir.display(),
            pred_dir.display()
        )));
    }
    let names = sequence_names(gt_dir, seqmap)?;
    let sequences = names
        .iter()
        .map(|n| score_sequence(gt_dir, pred_dir, n, opts))
        .collect::<Result<Vec<_>>>()?;
    let clears: Vec<&ClearMetrics> = sequences.iter().map(|s| &s.clear).collect();
    let counts: Vec<HotaCounts> = sequences.iter().map(|s| s.hota.counts).collect();
    let combined = SequenceScores {
        name: "COMBINED".into(),
        frames: sequences.iter().map(|s| s.frames).sum(),
        clear: combine_clear(&clears),
        hota: HotaCounts::combine(&counts).finish(),
    };
    Ok(BenchmarkReport {
        sequences,
        combined,
    })
}

const COLUMNS: [&str; 19] = [
    "Sequence", "Frames", "HOTA", "DetA", "AssA", "LocA", "MOTA", "MOTP", "IDF1", "IDP", "IDR",
    "TP", "FP", "FN", "IDSW", "Frag", "MT", "PT", "ML",
];

fn cells(s: &SequenceScores) -> Vec<String> {
    let (c, h) = (&s.clear, &s.hota);
    let mut v = vec![s.name.clone(), s.frames.to_string()];
    v.extend(
        [
            h.hota, h.deta, h.assa, h.loca, c.mota, c.motp, c.idf1, c.idp, c.idr,
        ]
        .map(fmt_ratio),
    );
    v.extend([c.tp, c.fp, c.fn_, c.idsw, c.frag, c.mt, c.pt, c.ml].map(|x| x.to_string()));
    v
}

/// The report in `format`: one row per sequence, then COMBINED.
pub fn render(r: &BenchmarkReport, format: ReportFormat) -> String {
    let rows: Vec<Vec<String>> = r
        .sequences
        .iter()
        .chain(std::iter::once(&r.combined))
        .map(cells)
        .collect();
    let mut s = String::new();
    match format {
        ReportFormat::Json => {
            s = serde_json::to_string_pretty(r)
                .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
            s.push('\n');
        }
        ReportFormat::Csv => {
            let _ = writeln!(s, "{}", COLUMNS.join(",").to_lowercase());
            for row in rows {
                let _ = writeln!(s, "{}", row.join(","));
            }
        }
        ReportFormat::Markdown => {
            let _ = writeln!(
                s,
                "{} sequences, combined as TrackEval combines them (HOTA, DetA, AssA, LocA: means over α = 0.05 … 0.95).\n",
                r.sequences.len()
            );
            let _ = writeln!(s, "| {} |", COLUMNS.join(" | "));
            let _ = writeln!(s, "|---|{}", "---:|".repeat(COLUMNS.len() - 1));
            for row in rows {
                let _ = writeln!(s, "| {} |", row.join(" | "));
            }
        }
        ReportFormat::Latex => {
            let _ = writeln!(
                s,
                "\\begin{{tabular}}{{l{}}}",
                "r".repeat(COLUMNS.len() - 1)
            );
            let _ = writeln!(s, "{} \\\\\n\\hline", COLUMNS.join(" & "));
            let n = rows.len();
            for (i, row) in rows.into_iter().enumerate() {
                if i + 1 == n {
                    let _ = writeln!(s, "\\hline");
                }
                let row: Vec<String> = row.iter().map(|c| c.replace('_', "\\_")).collect();
                let _ = writeln!(s, "{} \\\\", row.join(" & "));
            }
            let _ = writeln!(s, "\\end{{tabular}}");
        }
    }
    s
}
