//! The trail of a search: every set scored, in order, with what it changed, what it re-ran
//! and its scores, so that a search can be plotted and audited.

use crate::params::Stage;

/// One set scored.
#[derive(Debug, Clone, PartialEq)]
pub struct TrailRow {
    /// 1-based, in the order scored (1 is the start point).
    pub set: usize,
    /// The key changed from the best set so far (`None`: the start point).
    pub key: Option<String>,
    pub value: Option<f64>,
    /// The stage the set re-ran from (`None`: nothing changed that needs a re-run).
    pub rerun: Option<Stage>,
    /// On the searched frames.
    pub score: f64,
    /// On the held-out frames.
    pub holdout: Option<f64>,
    /// The best score on the searched frames so far, this set included.
    pub best: f64,
    /// Whether the search moved to this set (the start point: yes).
    pub accepted: bool,
    /// Seconds the re-run and the scoring took.
    pub seconds: f64,
    /// The value of every tuned key in this set (in the order of the search's keys).
    pub values: Vec<f64>,
}

fn stage_name(s: Option<Stage>) -> &'static str {
    match s {
        None => "none",
        Some(Stage::Recognition) => "recognition",
        Some(Stage::Tracking) => "tracking",
        Some(Stage::Detection) => "detection",
        Some(Stage::Background) => "background",
    }
}

/// The trail as CSV: `set,key,value,rerun,score,holdout,best,accepted,seconds`, then one
/// column per tuned key (empty cells for what a row does not have).
pub fn trail_csv(keys: &[String], rows: &[TrailRow]) -> String {
    let mut s = String::from("set,key,value,rerun,score,holdout,best,accepted,seconds");
    for k in keys {
        s.push(',');
        s.push_str(k);
    }
    s.push('\n');
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{:.6},{},{:.6},{},{:.3}",
            r.set,
            r.key.as_deref().unwrap_or("start"),
            r.value.map(|v| v.to_string()).unwrap_or_default(),
            stage_name(r.rerun),
            r.score,
            r.holdout.map(|h| format!("{h:.6}")).unwrap_or_default(),
            r.best,
            u8::from(r.accepted),
            r.seconds
        ));
        for v in &r.values {
            s.push(',');
            if v.is_finite() {
                s.push_str(&v.to_string());
            }
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_csv_has_a_column_per_key_and_a_row_per_set() {
        let rows = vec![
            TrailRow {
                set: 1,
                key: None,
                value: None,
                rerun: Some(Stage::Background),
                score: 0.5,
                holdout: Some(0.4),
                best: 0.5,
                accepted: true,
                seconds: 1.25,
                values: vec![2.1, 400.0],
            },
            TrailRow {
                set: 2,
                key: Some("min_area".into()),
                value: Some(800.0),
                rerun: Some(Stage::Detection),
                score: 0.25,
                holdout: None,
                best: 0.5,
                accepted: false,
                seconds: 0.5,
                values: vec![2.1, 800.0],
            },
        ];
        let csv = trail_csv(&["c".into(), "min_area".into()], &rows);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines,
            [
                "set,key,value,rerun,score,holdout,best,accepted,seconds,c,min_area",
                "1,start,,background,0.500000,0.400000,0.500000,1,1.250,2.1,400",
                "2,min_area,800,detection,0.250000,,0.500000,0,0.500,2.1,800",
            ]
        );
    }
}
