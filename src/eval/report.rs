//! The evaluation report and its exports: Markdown (the paper's table), CSV, LaTeX and JSON.
//!
//! JSON keys (scripts read them): `window` (`first`, `last`, `frames`), `iou_threshold`,
//! `continuity`, `per_frame` (a list of `frame`, `A` … `L`, `tp`, `fp`, `fn`), `total` and
//! `mean` (each `A` … `L`, `tp`, `fp`, `fn`), `clear` (`mota`, `motp`, `moda`, `idf1`, `idp`,
//! `idr`, `precision`, `recall`, `tp`, `fp`, `fn`, `idsw`, `frag`, `gt`, `detections`, `objects`,
//! `mt`, `pt`, `ml`, `idtp`, `idfp`, `idfn`), `per_class` (`car`, `bike`, `pedestrian`, each
//! like `clear`), `hota` (`hota`, `deta`, `assa`, `loca`: HOTA and its parts, each the mean
//! over α = 0.05 … 0.95, TrackEval's definition), `per_class_hota` (each class like `hota`)
//! and `counts` (`gt` and `pred`: objects in the window per class, `car`,
//! `bike`, `pedestrian`, `total`; `error`: predicted − actual per class and `total`, `abs` the
//! sum of the per-class magnitudes, `relative` that over the actual total; see
//! [`super::counts`]) and `detection` (`iou_threshold`, `tp`, `fp`, `fn`, `precision`, `recall`,
//! `f1`, `count_error_mean`, `count_error_abs`, `ap`, `ap50`; see [`super::detection`]) and
//! `purity` (`purity`, `mixed`, `matched_objects`, `min_frames`, `objects`: per predicted
//! object `id`, `frames`, `purity`, `mixed`, `matched` (each `gt`, `frames`, `first`) and
//! `changes`; see [`super::purity`]). Undefined ratios (zero denominators) are `null`.

use super::clear::ClearMetrics;
use super::columns::{Columns, COLUMN_NAMES};
use super::matching::Continuity;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The scored frames.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Window {
    pub first: usize,
    pub last: usize,
    pub frames: usize,
}

/// One row of the table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrameRow {
    pub frame: usize,
    #[serde(flatten)]
    pub columns: Columns<u64>,
}

/// Everything `eval` reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub window: Window,
    pub iou_threshold: f64,
    pub continuity: Continuity,
    pub per_frame: Vec<FrameRow>,
    pub total: Columns<u64>,
    pub mean: Columns<f64>,
    pub clear: ClearMetrics,
    /// HOTA overall (class-agnostic), the means over α of HOTA, DetA, AssA and LocA.
    pub hota: super::hota::Hota,
    pub per_class: BTreeMap<String, ClearMetrics>,
    /// HOTA per class (the class's detections against the class's objects).
    pub per_class_hota: BTreeMap<String, super::hota::Hota>,
    pub counts: super::counts::CountReport,
    /// Detection scores (no identities needed): precision, recall, F1, count error, AP.
    pub detection: super::detection::DetectionScores,
    /// Identity purity: the real objects each predicted object followed.
    pub purity: super::purity::Purity,
}

/// An export format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReportFormat {
    Markdown,
    Csv,
    Latex,
    Json,
}

impl ReportFormat {
    /// `md` (`markdown`), `csv`, `latex` (`tex`), `json`.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name.trim().to_ascii_lowercase().as_str() {
            "md" | "markdown" => Self::Markdown,
            "csv" => Self::Csv,
            "latex" | "tex" => Self::Latex,
            "json" => Self::Json,
            _ => return None,
        })
    }
}

/// A ratio for people: 4 decimals, `n/a` when undefined.
pub(crate) fn fmt_ratio(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else {
        "n/a".into()
    }
}

/// The rows of the CLEAR summary: name and a value per column (overall, car, bike, pedestrian).
fn clear_rows(r: &Report) -> (Vec<String>, Vec<(&'static str, Vec<String>)>) {
    let none = super::hota::Hota::default();
    let mut cols: Vec<(String, &ClearMetrics, &super::hota::Hota)> =
        vec![("overall".into(), &r.clear, &r.hota)];
    // Classes in the order of the A–L table (car, bike, pedestrian).
    for c in crate::class::Class::ALL {
        if let Some(v) = r.per_class.get(c.name()) {
            let h = r.per_class_hota.get(c.name()).unwrap_or(&none);
            cols.push((c.name().to_string(), v, h));
        }
    }
    let header = cols.iter().map(|c| c.0.clone()).collect();
    type Getter = fn(&ClearMetrics) -> String;
    let specs: [(&'static str, Getter); 21] = [
        ("MOTA", |m| fmt_ratio(m.mota)),
        ("MOTP", |m| fmt_ratio(m.motp)),
        ("MODA", |m| fmt_ratio(m.moda)),
        ("IDF1", |m| fmt_ratio(m.idf1)),
        ("IDP", |m| fmt_ratio(m.idp)),
        ("IDR", |m| fmt_ratio(m.idr)),
        ("Precision", |m| fmt_ratio(m.precision)),
        ("Recall", |m| fmt_ratio(m.recall)),
        ("TP", |m| m.tp.to_string()),
        ("FP", |m| m.fp.to_string()),
        ("FN", |m| m.fn_.to_string()),
        ("IDSW", |m| m.idsw.to_string()),
        ("Frag", |m| m.frag.to_string()),
        ("GT boxes", |m| m.gt.to_string()),
        ("Detections", |m| m.detections.to_string()),
        ("GT objects", |m| m.objects.to_string()),
        ("MT", |m| m.mt.to_string()),
        ("PT", |m| m.pt.to_string()),
        ("ML", |m| m.ml.to_string()),
        ("IDTP", |m| m.idtp.to_string()),
        ("IDFN", |m| m.idfn.to_string()),
    ];
    type HotaGetter = fn(&super::hota::Hota) -> f64;
    let hota_specs: [(&'static str, HotaGetter); 4] = [
        ("HOTA", |h| h.hota),
        ("DetA", |h| h.deta),
        ("AssA", |h| h.assa),
        ("LocA", |h| h.loca),
    ];
    let mut rows: Vec<(&'static str, Vec<String>)> = specs
        .iter()
        .map(|(name, get)| (*name, cols.iter().map(|c| get(c.1)).collect()))
        .collect();
    // A class with no object and no detection has no HOTA (TrackEval's 0 and LocA 1 stay in
    // the JSON, which it is checked against; the tables say n/a, as for the CLEAR rows).
    let empty = |m: &ClearMetrics| m.gt == 0 && m.detections == 0;
    let hota_rows = hota_specs.iter().map(|(name, get)| {
        let cells = cols
            .iter()
            .map(|c| {
                if empty(c.1) {
                    "n/a".to_string()
                } else {
                    fmt_ratio(get(c.2))
                }
            })
            .collect();
        (*name, cells)
    });
    // HOTA rows after IDF1/IDP/IDR.
    let tail = rows.split_off(6);
    rows.extend(hota_rows);
    rows.extend(tail);
    (header, rows)
}

fn mean_cells(r: &Report) -> Vec<String> {
    r.mean.values().iter().map(|v| format!("{v:.2}")).collect()
}

/// The report in `format`.
pub fn render(r: &Report, format: ReportFormat) -> String {
    match format {
        ReportFormat::Markdown => markdown(r),
        ReportFormat::Csv => csv(r),
        ReportFormat::Latex => latex(r),
        ReportFormat::Json => {
            let mut s = serde_json::to_string_pretty(r)
                .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
            s.push('\n');
            s
        }
    }
}

fn markdown(r: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Frames {}–{} ({} frames), IoU ≥ {}. A/D/G: cars/bikes/pedestrians recognised correctly; B/E/H: recognised as that class but another object or none; C/F/I: actual cars/bikes/pedestrians; J: detected; K: actual; L = A + D + G.\n",
        r.window.first, r.window.last, r.window.frames, r.iou_threshold
    );
    let _ = writeln!(s, "| Frame | {} |", COLUMN_NAMES.join(" | "));
    let _ = writeln!(s, "|---:|{}", "---:|".repeat(COLUMN_NAMES.len()));
    for row in &r.per_frame {
        let cells: Vec<String> = row.columns.values().iter().map(u64::to_string).collect();
        let _ = writeln!(s, "| {} | {} |", row.frame, cells.join(" | "));
    }
    let total: Vec<String> = r.total.values().iter().map(u64::to_string).collect();
    let _ = writeln!(s, "| **Total** | {} |", total.join(" | "));
    let _ = writeln!(s, "| **Mean** | {} |", mean_cells(r).join(" | "));
    let (header, rows) = clear_rows(r);
    let _ = writeln!(
        s,
        "\nCLEAR MOT, identity and HOTA scores (MOTP = mean IoU of the matches; HOTA, DetA, AssA, LocA: means over α = 0.05 … 0.95):\n"
    );
    let _ = writeln!(s, "| Metric | {} |", header.join(" | "));
    let _ = writeln!(s, "|---|{}", "---:|".repeat(header.len()));
    for (name, cells) in rows {
        let _ = writeln!(s, "| {name} | {} |", cells.join(" | "));
    }
    let c = &r.counts;
    let _ = writeln!(
        s,
        "\nObjects counted in the window (actual, counted, counted − actual):\n"
    );
    let _ = writeln!(s, "| | car | bike | pedestrian | total |");
    let _ = writeln!(s, "|---|---:|---:|---:|---:|");
    for (name, cells) in c.rows() {
        // The error is signed (+2, −1, +0).
        let cells = cells.map(|v| {
            if name == "error" {
                format!("{v:+}")
            } else {
                v.to_string()
            }
        });
        let title = name[..1].to_uppercase() + &name[1..];
        let _ = writeln!(s, "| {title} | {} |", cells.join(" | "));
    }
    let d = &r.detection;
    let _ = writeln!(
        s,
        "\nDetection per frame (no identities needed), IoU ≥ {}: precision {}, recall {}, F1 {}; count error per frame {:+.3} (mean), {:.3} (mean |·|){}",
        d.iou_threshold,
        fmt_ratio(d.precision),
        fmt_ratio(d.recall),
        fmt_ratio(d.f1),
        d.count_error_mean,
        d.count_error_abs,
        match (d.ap, d.ap50) {
            (Some(ap), Some(ap50)) => format!("; AP {} (IoU 0.50:0.95), AP50 {}", fmt_ratio(ap), fmt_ratio(ap50)),
            _ => String::new(),
        }
    );
    let p = &r.purity;
    let _ = writeln!(
        s,
        "\nIdentity purity (each predicted object's matched frames on its main real object, frame-weighted): {}; mixed objects (≥ {} frames on each of two or more real objects): {} of {}",
        fmt_ratio(p.purity),
        p.min_frames,
        p.mixed,
        p.matched_objects
    );
    for o in p.objects.iter().filter(|o| o.mixed) {
        let on: Vec<String> = o
            .matched
            .iter()
            .map(|m| format!("{} on {}", m.frames, m.gt))
            .collect();
        let _ = writeln!(
            s,
            "- object {}: frames {}; changes at frame {}",
            o.id,
            on.join(", "),
            o.changes
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    s
}

/// The CSV lines of the purity: the summary and a row per predicted object.
fn purity_csv(s: &mut String, p: &super::purity::Purity) {
    let _ = writeln!(s, "\npurity,mixed,matched_objects,min_frames");
    let _ = writeln!(
        s,
        "purity,{},{},{},{}",
        p.purity, p.mixed, p.matched_objects, p.min_frames
    );
    let _ = writeln!(s, "\nobject,id,frames,purity,mixed,matched,changes");
    for o in &p.objects {
        let matched: Vec<String> = o
            .matched
            .iter()
            .map(|m| format!("{}:{}", m.gt, m.frames))
            .collect();
        let changes: Vec<String> = o.changes.iter().map(usize::to_string).collect();
        let _ = writeln!(
            s,
            "object,{},{},{},{},{},{}",
            o.id,
            o.frames,
            o.purity,
            o.mixed,
            matched.join(" "),
            changes.join(" ")
        );
    }
}

fn csv(r: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "frame,{}", COLUMN_NAMES.join(","));
    for row in &r.per_frame {
        let cells: Vec<String> = row.columns.values().iter().map(u64::to_string).collect();
        let _ = writeln!(s, "{},{}", row.frame, cells.join(","));
    }
    let total: Vec<String> = r.total.values().iter().map(u64::to_string).collect();
    let _ = writeln!(s, "total,{}", total.join(","));
    let mean: Vec<String> = r.mean.values().iter().map(|v| format!("{v}")).collect();
    let _ = writeln!(s, "mean,{}", mean.join(","));
    let (header, rows) = clear_rows(r);
    let _ = writeln!(s, "\nmetric,{}", header.join(","));
    for (name, cells) in rows {
        let _ = writeln!(s, "{name},{}", cells.join(","));
    }
    let c = &r.counts;
    let _ = writeln!(s, "\ncounts,car,bike,pedestrian,total");
    for (name, [car, bike, ped, total]) in c.rows() {
        let _ = writeln!(s, "{name},{car},{bike},{ped},{total}");
    }
    let d = &r.detection;
    let _ = writeln!(
        s,
        "\ndetection,iou,tp,fp,fn,precision,recall,f1,count_error_mean,count_error_abs,ap,ap50"
    );
    let opt = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
    let _ = writeln!(
        s,
        "detection,{},{},{},{},{},{},{},{},{},{},{}",
        d.iou_threshold,
        d.tp,
        d.fp,
        d.fn_,
        d.precision,
        d.recall,
        d.f1,
        d.count_error_mean,
        d.count_error_abs,
        opt(d.ap),
        opt(d.ap50)
    );
    purity_csv(&mut s, &r.purity);
    s
}

fn latex(r: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "% Frames {}--{}, IoU >= {}",
        r.window.first, r.window.last, r.iou_threshold
    );
    let _ = writeln!(s, "\\begin{{tabular}}{{r|rrr|rrr|rrr|rrr|rrr}}");
    let _ = writeln!(s, "Frame & {} \\\\\n\\hline", COLUMN_NAMES.join(" & "));
    for row in &r.per_frame {
        let cells: Vec<String> = row.columns.values().iter().map(u64::to_string).collect();
        let _ = writeln!(s, "{} & {} \\\\", row.frame, cells.join(" & "));
    }
    let total: Vec<String> = r.total.values().iter().map(u64::to_string).collect();
    let _ = writeln!(s, "\\hline\nTotal & {} \\\\", total.join(" & "));
    let _ = writeln!(
        s,
        "Mean & {} \\\\\n\\end{{tabular}}\n",
        mean_cells(r).join(" & ")
    );
    let (header, rows) = clear_rows(r);
    let _ = writeln!(s, "\\begin{{tabular}}{{l{}}}", "r".repeat(header.len()));
    let _ = writeln!(s, "Metric & {} \\\\\n\\hline", header.join(" & "));
    for (name, cells) in rows {
        let _ = writeln!(s, "{name} & {} \\\\", cells.join(" & "));
    }
    let _ = writeln!(s, "\\end{{tabular}}");
    s
}
