//! CDnet pixel scores of a folder of foreground masks (`bin000001.png …`, as `track --masks`
//! writes them) against a CDnet ground-truth folder (`gt000001.png …`), per frame and overall.
//!
//! The frames default to `temporalROI.txt` beside the ground-truth folder (clipped to the
//! files present); the region of interest to `ROI.bmp` beside it, when present. The overall
//! scores are CDnet's: computed from the confusion counts summed over the frames. The mean row
//! averages the per-frame scores over the frames where each is defined (a frame with no
//! foreground in the ground truth has no recall, for example).

use super::pixel::{PixelCounts, PixelScores};
use super::report::fmt_ratio;
use super::ReportFormat;
use crate::ground_truth::cdnet::{frames_to_use, numbered_pngs, read_gray};
use crate::ground_truth::FrameRange;
use crate::{Error, Result};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Confusion counts and scores of one frame or of the whole window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MaskRow {
    pub tp: u64,
    pub fp: u64,
    pub tn: u64,
    #[serde(rename = "fn")]
    pub fn_: u64,
    #[serde(flatten)]
    pub scores: PixelScores,
}

impl From<PixelCounts> for MaskRow {
    fn from(c: PixelCounts) -> Self {
        Self {
            tp: c.tp,
            fp: c.fp,
            tn: c.tn,
            fn_: c.fn_,
            scores: c.scores(),
        }
    }
}

/// One frame's row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MaskFrameRow {
    pub frame: usize,
    #[serde(flatten)]
    pub row: MaskRow,
}

/// The pixel-score report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MaskReport {
    pub window: super::report::Window,
    /// The ROI image used, if any.
    pub roi: Option<PathBuf>,
    pub per_frame: Vec<MaskFrameRow>,
    /// From the summed counts (CDnet's per-video scores).
    pub total: MaskRow,
    /// Mean of the per-frame scores.
    pub mean: PixelScores,
}

/// Scores the masks in `pred_dir` against the CDnet labels in `gt_dir`.
pub fn evaluate_masks(
    gt_dir: &Path,
    pred_dir: &Path,
    frames: Option<FrameRange>,
    roi: Option<&Path>,
) -> Result<MaskReport> {
    evaluate_masks_with(gt_dir, pred_dir, frames, roi, |_, _| {})
}

/// [`evaluate_masks`], telling `progress(frames done, frames in the window)` as it goes.
pub fn evaluate_masks_with(
    gt_dir: &Path,
    pred_dir: &Path,
    frames: Option<FrameRange>,
    roi: Option<&Path>,
    mut progress: impl FnMut(usize, usize),
) -> Result<MaskReport> {
    let gt_files = numbered_pngs(gt_dir, "gt")?;
    let pred_files = numbered_pngs(pred_dir, "bin")?;
    let window = frames_to_use(gt_dir, &gt_files, frames)?;
    let roi_path = match roi {
        Some(p) => Some(p.to_path_buf()),
        None => crate::ground_truth::cdnet::roi_path_of(gt_dir),
    };
    let roi_img = roi_path.as_deref().map(read_gray).transpose()?;
    let mut per_frame = Vec::with_capacity(window.len());
    let mut total = PixelCounts::default();
    let mut sums = [0.0f64; 7];
    let mut defined = [0u64; 7];
    let n = window.len();
    for (i, f) in window.frames().enumerate() {
        progress(i, n);
        let gt_path = gt_files.get(&f).ok_or_else(|| Error::Source {
            path: gt_dir.join(format!("gt{f:06}.png")),
            reason: format!("ground truth of frame {f} is missing"),
        })?;
        let pred_path = pred_files.get(&f).ok_or_else(|| Error::Source {
            path: pred_dir.join(format!("bin{f:06}.png")),
            reason: format!("mask of frame {f} is missing"),
        })?;
        let gt = read_gray(gt_path)?;
        let pred = read_gray(pred_path)?;
        if (gt.width, gt.height) != (pred.width, pred.height) {
            return Err(Error::Invalid(format!(
                "frame {f}: the mask is {}x{} but the ground truth is {}x{}: {}",
                pred.width,
                pred.height,
                gt.width,
                gt.height,
                pred_path.display()
            )));
        }
        if let Some(r) = &roi_img {
            if (r.width, r.height) != (gt.width, gt.height) {
                return Err(Error::Invalid(format!(
                    "the ROI is {}x{} but the ground truth is {}x{}: {}",
                    r.width,
                    r.height,
                    gt.width,
                    gt.height,
                    roi_path
                        .as_deref()
                        .map(|p| p.display().to_string())
                        .unwrap_or_default()
                )));
            }
        }
        let mut c = PixelCounts::default();
        c.add_frame(
            &pred.data,
            &gt.data,
            roi_img.as_ref().map(|r| r.data.as_slice()),
        );
        total.add(&c);
        let row = MaskRow::from(c);
        for ((s, n), (v, ok)) in sums
            .iter_mut()
            .zip(defined.iter_mut())
            .zip(score_values(&row.scores).into_iter().zip(is_defined(&c)))
        {
            if ok {
                *s += v;
                *n += 1;
            }
        }
        per_frame.push(MaskFrameRow { frame: f, row });
    }
    let mut m = [f64::NAN; 7];
    for k in 0..7 {
        if defined[k] > 0 {
            m[k] = sums[k] / defined[k] as f64;
        }
    }
    Ok(MaskReport {
        window: super::report::Window {
            first: window.first,
            last: window.last,
            frames: window.len(),
        },
        roi: roi_path,
        per_frame,
        total: total.into(),
        mean: PixelScores {
            recall: m[0],
            specificity: m[1],
            fpr: m[2],
            fnr: m[3],
            pwc: m[4],
            precision: m[5],
            f_measure: m[6],
        },
    })
}

/// Which of the seven scores have a non-zero denominator in `c`.
fn is_defined(c: &PixelCounts) -> [bool; 7] {
    let pos = c.tp + c.fn_ > 0;
    let neg = c.tn + c.fp > 0;
    let det = c.tp + c.fp > 0;
    [pos, neg, neg, pos, pos || neg, det, pos && det]
}

fn score_values(s: &PixelScores) -> [f64; 7] {
    [
        s.recall,
        s.specificity,
        s.fpr,
        s.fnr,
        s.pwc,
        s.precision,
        s.f_measure,
    ]
}

const HEADER: [&str; 12] = [
    "TP",
    "FP",
    "TN",
    "FN",
    "Recall",
    "Specificity",
    "FPR",
    "FNR",
    "PWC",
    "Precision",
    "F-measure",
    "",
];

fn cells(r: &MaskRow) -> Vec<String> {
    let mut v = vec![
        r.tp.to_string(),
        r.fp.to_string(),
        r.tn.to_string(),
        r.fn_.to_string(),
    ];
    v.extend(score_values(&r.scores).iter().map(|&x| fmt_ratio(x)));
    v
}

fn mean_cells(s: &PixelScores) -> Vec<String> {
    let mut v = vec![String::new(); 4];
    v.extend(score_values(s).iter().map(|&x| fmt_ratio(x)));
    v
}

/// The report in `format`.
pub fn render_masks(r: &MaskReport, format: ReportFormat) -> String {
    let header = &HEADER[..11];
    let mut s = String::new();
    match format {
        ReportFormat::Json => {
            s = serde_json::to_string_pretty(r)
                .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
            s.push('\n');
        }
        ReportFormat::Markdown => {
            let _ = writeln!(
                s,
                "CDnet pixel scores, frames {}–{} ({} frames){}. PWC in %.\n",
                r.window.first,
                r.window.last,
                r.window.frames,
                r.roi
                    .as_ref()
                    .map(|p| format!(", ROI {}", p.display()))
                    .unwrap_or_default()
            );
            let _ = writeln!(s, "| Frame | {} |", header.join(" | "));
            let _ = writeln!(s, "|---:|{}", "---:|".repeat(header.len()));
            for f in &r.per_frame {
                let _ = writeln!(s, "| {} | {} |", f.frame, cells(&f.row).join(" | "));
            }
            let _ = writeln!(s, "| **Total** | {} |", cells(&r.total).join(" | "));
            let _ = writeln!(s, "| **Mean** | {} |", mean_cells(&r.mean).join(" | "));
        }
        ReportFormat::Csv => {
            let _ = writeln!(s, "frame,{}", header.join(","));
            for f in &r.per_frame {
                let _ = writeln!(s, "{},{}", f.frame, cells(&f.row).join(","));
            }
            let _ = writeln!(s, "total,{}", cells(&r.total).join(","));
            let _ = writeln!(s, "mean,{}", mean_cells(&r.mean).join(","));
        }
        ReportFormat::Latex => {
            let _ = writeln!(s, "\\begin{{tabular}}{{r|rrrr|rrrrrrr}}");
            let _ = writeln!(s, "Frame & {} \\\\\n\\hline", header.join(" & "));
            for f in &r.per_frame {
                let _ = writeln!(s, "{} & {} \\\\", f.frame, cells(&f.row).join(" & "));
            }
            let _ = writeln!(s, "\\hline\nTotal & {} \\\\", cells(&r.total).join(" & "));
            let _ = writeln!(
                s,
                "Mean & {} \\\\\n\\end{{tabular}}",
                mean_cells(&r.mean).join(" & ")
            );
        }
    }
    s
}
