//! The summary of a batch: one row per clip (`summary.csv`, `summary.md`), rebuilt from the
//! clips' folders, so that it covers the clips other shards and earlier runs did.
//!
//! Columns: `clip` (the output folder's name), `source`, `status` (`ok`, `skipped`: up to date
//! and not run again, `failed`, `pending`: not run yet, or run on other inputs — another
//! shard's), `error`, `frames`, `seconds`, the counts `car`, `bike`, `pedestrian`, `objects`,
//! one column `line:NAME` per counting line of any clip (its crossings, both directions), and
//! with ground truth `mota`, `idf1` (ground truth with identities) and `detection_f1`.

use super::marker::ClipResult;
use std::fmt::Write as _;

/// A clip's status in the summary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    Skipped,
    Failed,
    Pending,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Skipped => "skipped",
            Status::Failed => "failed",
            Status::Pending => "pending",
        }
    }
}

/// One clip's row.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub clip: String,
    pub source: String,
    pub status: Status,
    /// Why it failed, or why it is pending.
    pub error: String,
    pub result: Option<ClipResult>,
}

fn line_names(rows: &[Row]) -> Vec<String> {
    let mut names: Vec<String> = rows
        .iter()
        .flat_map(|r| r.result.iter().flat_map(|res| &res.lines))
        .map(|l| l.name.clone())
        .collect();
    names.sort();
    names.dedup();
    names
}

fn score(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.4}")).unwrap_or_default()
}

/// Every row's cells, after the header's.
fn table(rows: &[Row]) -> (Vec<String>, Vec<Vec<String>>) {
    let lines = line_names(rows);
    let mut header: Vec<String> = [
        "clip",
        "source",
        "status",
        "error",
        "frames",
        "seconds",
        "car",
        "bike",
        "pedestrian",
        "objects",
    ]
    .map(String::from)
    .to_vec();
    header.extend(lines.iter().map(|l| format!("line:{l}")));
    header.extend(["mota", "idf1", "detection_f1"].map(String::from));
    let body = rows
        .iter()
        .map(|r| {
            let mut cells = vec![
                r.clip.clone(),
                r.source.clone(),
                r.status.name().to_string(),
                r.error.clone(),
            ];
            match &r.result {
                Some(res) => {
                    let c = res.counts;
                    cells.push(res.frames.to_string());
                    cells.push(format!("{:.2}", res.seconds));
                    for n in [c.car, c.bike, c.pedestrian, c.total()] {
                        cells.push(n.to_string());
                    }
                    for l in &lines {
                        let crossed = res.lines.iter().find(|x| &x.name == l);
                        cells.push(crossed.map(|x| x.total.to_string()).unwrap_or_default());
                    }
                    let s = res.scores;
                    cells.push(score(s.and_then(|s| s.mota)));
                    cells.push(score(s.and_then(|s| s.idf1)));
                    cells.push(score(s.map(|s| s.detection_f1)));
                }
                None => cells.resize(header.len(), String::new()),
            }
            cells
        })
        .collect();
    (header, body)
}

fn csv_cell(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `summary.csv`.
pub fn to_csv(rows: &[Row]) -> String {
    let (header, body) = table(rows);
    let mut out = String::new();
    for cells in std::iter::once(&header).chain(&body) {
        let line: Vec<String> = cells.iter().map(|c| csv_cell(c)).collect();
        let _ = writeln!(out, "{}", line.join(","));
    }
    out
}

/// `summary.md`: the totals, then the table.
pub fn to_markdown(rows: &[Row]) -> String {
    let (header, body) = table(rows);
    let count = |s: Status| rows.iter().filter(|r| r.status == s).count();
    let mut out = format!(
        "# Batch summary\n\n{} clips: {} ok, {} skipped (up to date), {} failed, {} pending.\n\n",
        rows.len(),
        count(Status::Ok),
        count(Status::Skipped),
        count(Status::Failed),
        count(Status::Pending)
    );
    let cell = |s: &str| s.replace('|', "\\|").replace(['\n', '\r'], " ");
    let _ = writeln!(out, "| {} |", header.join(" | "));
    let _ = writeln!(out, "|{}", "---|".repeat(header.len()));
    for cells in &body {
        let cells: Vec<String> = cells.iter().map(|c| cell(c)).collect();
        let _ = writeln!(out, "| {} |", cells.join(" | "));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::marker::{ClassCounts, LineCrossings, Scores};
    use super::*;

    #[test]
    fn rows_with_lines_scores_and_errors() {
        let res = ClipResult {
            frames: 10,
            seconds: 1.234,
            counts: ClassCounts {
                car: 2,
                bike: 0,
                pedestrian: 1,
            },
            lines: vec![LineCrossings {
                name: "mid".into(),
                total: 2,
                positive: 1,
                negative: 1,
            }],
            scores: Some(Scores {
                first: 1,
                last: 10,
                identities: false,
                mota: None,
                idf1: None,
                detection_f1: 0.5,
            }),
        };
        let rows = vec![
            Row {
                clip: "a".into(),
                source: "a.mp4".into(),
                status: Status::Ok,
                error: String::new(),
                result: Some(res),
            },
            Row {
                clip: "b".into(),
                source: "b.mp4".into(),
                status: Status::Failed,
                error: "bad, \"really\"".into(),
                result: None,
            },
        ];
        let csv = to_csv(&rows);
        let mut lines = csv.lines();
        assert_eq!(
            lines.next().unwrap(),
            "clip,source,status,error,frames,seconds,car,bike,pedestrian,objects,line:mid,mota,idf1,detection_f1"
        );
        assert_eq!(
            lines.next().unwrap(),
            "a,a.mp4,ok,,10,1.23,2,0,1,3,2,,,0.5000"
        );
        assert_eq!(
            lines.next().unwrap(),
            "b,b.mp4,failed,\"bad, \"\"really\"\"\",,,,,,,,,,"
        );
        let md = to_markdown(&rows);
        assert!(md.contains("2 clips: 1 ok, 0 skipped (up to date), 1 failed, 0 pending"));
        assert!(md.contains("| b | b.mp4 | failed |"), "{md}");
    }
}
