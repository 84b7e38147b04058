//! The search space: which parameters a search moves (by default those that matter for the
//! score and the model in use), and the values next to a parameter's current one at each level
//! of refinement, from the parameter table's kinds and ranges.

use super::objective::Score;
use crate::params::{spec, BackgroundModelKind, Kind, ParamSpec, Stage, SPECS};
use crate::{Error, Params, Result};

/// Levels of refinement: a key's steps halve (or the factor's root is taken) from level 0 to
/// this one.
pub const FINEST: u32 = 4;

/// The stages in the order a search visits them: the cheapest re-run first.
pub const CHEAP_FIRST: [Stage; 4] = [
    Stage::Recognition,
    Stage::Tracking,
    Stage::Detection,
    Stage::Background,
];

/// The keys `--keys` names, checked against the table (unknown keys name the known ones).
pub fn parse_keys(list: &str) -> Result<Vec<String>> {
    let mut keys: Vec<String> = Vec::new();
    for k in list.split(',').map(str::trim).filter(|k| !k.is_empty()) {
        if spec(k).is_none() {
            let known: Vec<_> = SPECS.iter().map(|s| s.key).collect();
            return Err(Error::Invalid(format!(
                "unknown parameter `{k}` in --keys; known parameters: {}",
                known.join(", ")
            )));
        }
        if !keys.iter().any(|x| x == k) {
            keys.push(k.to_string());
        }
    }
    if keys.is_empty() {
        return Err(Error::Invalid(
            "--keys names no parameter (give k1,k2,…)".into(),
        ));
    }
    Ok(keys)
}

/// The keys a search moves when none are named: those that can change `score` from `start`
/// (a pixel score depends on the background and detection only; recognition matters to the
/// counts only), leaving out choices between mechanisms and the frame-size reference.
pub fn default_keys(start: &Params, score: Score) -> Vec<String> {
    let mut keys: Vec<&str> = match start.background_model {
        BackgroundModelKind::Paper => vec!["c", "min_std", "alpha", "absorb_frames"],
        BackgroundModelKind::Mog2 => vec!["mog2_var_threshold", "mog2_history"],
        BackgroundModelKind::Knn => vec!["knn_dist2_threshold", "knn_history"],
    };
    if start.shadows && start.background_model == BackgroundModelKind::Paper {
        keys.extend([
            "shadow_min_brightness",
            "shadow_max_brightness",
            "shadow_max_chroma",
        ]);
    }
    keys.extend(["close_radius", "open_radius", "min_area"]);
    if score != Score::F {
        keys.extend([
            "search_window",
            "max_missed",
            "confirm_hits",
            "confirm_window",
            "process_noise",
            "measurement_noise",
        ]);
        if start.reid_frames > 0 {
            keys.extend(["reid_frames", "reid_max_distance"]);
        }
        if start.split_wide_after > 0 {
            keys.push("split_wide_after");
        }
        if start.merge_split {
            keys.push("merge_distance");
        }
    }
    if score == Score::Count {
        keys.extend(["car_max_ratio", "pedestrian_min_ratio", "classify_after"]);
    }
    keys.into_iter().map(String::from).collect()
}

/// How a key's values are stepped.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Step {
    /// Two values: the other one.
    Flip,
    /// Each other choice.
    Choices(usize),
    /// Plus and minus a step (ranges of width ≤ 3: ratios, rates, small radii).
    Add(f64),
    /// Times and over a factor (sizes, counts, thresholds spanning orders of magnitude).
    Scale,
}

fn step_of(s: &ParamSpec) -> Step {
    match s.kind {
        Kind::Bool => Step::Flip,
        Kind::Choice(names) => Step::Choices(names.len()),
        _ if s.max - s.min <= 3.0 => Step::Add((s.max - s.min) / 4.0),
        _ => Step::Scale,
    }
}

/// The values next to `value` of key `s` at refinement `level` (0 coarsest), in range, each
/// different from `value`: lower one first, then higher.
pub fn neighbours(s: &ParamSpec, value: f64, level: u32) -> Vec<f64> {
    let int = matches!(s.kind, Kind::Int);
    let round = |v: f64| {
        if int {
            v.round()
        } else {
            (v * 1e6).round() / 1e6
        }
    };
    let raw = match step_of(s) {
        Step::Flip => vec![if value != 0.0 { 0.0 } else { 1.0 }],
        Step::Choices(n) => (0..n).map(|i| i as f64).filter(|&i| i != value).collect(),
        Step::Add(step0) => {
            let d = step0 / f64::from(1u32 << level);
            let d = if int { d.round().max(1.0) } else { d };
            vec![round(value - d), round(value + d)]
        }
        Step::Scale => {
            let f = 2f64.powf(1.0 / f64::from(1u32 << level));
            if value == 0.0 {
                // From "off" to a small typical value, halved with each level.
                let up = if int {
                    (8.0 / f64::from(1u32 << level)).round().max(1.0)
                } else {
                    1.0 / f64::from(1u32 << level)
                };
                vec![up]
            } else {
                let (mut lo, mut hi) = (round(value / f), round(value * f));
                if int && lo == value {
                    lo = value - 1.0;
                }
                if int && hi == value {
                    hi = value + 1.0;
                }
                vec![lo, hi]
            }
        }
    };
    let mut out: Vec<f64> = Vec::new();
    for v in raw {
        let v = v.clamp(s.min, s.max);
        if v != value && !out.contains(&v) {
            out.push(v);
        }
    }
    out
}

/// The next value on from `value` in the direction of `towards` (a neighbour just accepted),
/// with the same step: a line search goes on while it improves.
pub fn further(s: &ParamSpec, value: f64, towards: f64) -> Option<f64> {
    if towards == value || matches!(s.kind, Kind::Bool | Kind::Choice(_)) {
        return None;
    }
    let int = matches!(s.kind, Kind::Int);
    let next = match step_of(s) {
        Step::Scale if value > 0.0 && towards > 0.0 => towards * (towards / value),
        _ => towards + (towards - value),
    };
    let next = if int {
        next.round()
    } else {
        (next * 1e6).round() / 1e6
    };
    let next = next.clamp(s.min, s.max);
    (next != towards).then_some(next)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(key: &str) -> &'static ParamSpec {
        spec(key).unwrap()
    }

    #[test]
    fn neighbours_follow_the_kind_and_refine() {
        assert_eq!(neighbours(s("min_area"), 400.0, 0), vec![200.0, 800.0]);
        assert_eq!(neighbours(s("min_area"), 400.0, 1), vec![283.0, 566.0]);
        assert_eq!(neighbours(s("close_radius"), 1.0, 3), vec![0.0, 2.0]);
        assert_eq!(neighbours(s("close_radius"), 0.0, 0), vec![8.0]);
        assert_eq!(neighbours(s("alpha"), 0.05, 0), vec![0.0, 0.3]);
        assert_eq!(neighbours(s("shadows"), 1.0, 2), vec![0.0]);
        assert_eq!(neighbours(s("background_model"), 0.0, 0), vec![1.0, 2.0]);
        // In range: confirm_hits cannot go below 1.
        assert_eq!(neighbours(s("confirm_hits"), 1.0, 0), vec![2.0]);
        for level in 0..=FINEST {
            let n = neighbours(s("c"), 2.1, level);
            assert_eq!(n.len(), 2);
            assert!(n[0] < 2.1 && n[1] > 2.1, "{n:?}");
        }
    }

    #[test]
    fn a_line_search_goes_on_with_the_same_step() {
        assert_eq!(further(s("min_area"), 400.0, 800.0), Some(1600.0));
        assert_eq!(further(s("alpha"), 0.05, 0.3), Some(0.55));
        assert_eq!(further(s("alpha"), 0.3, 0.05), Some(0.0));
        assert_eq!(further(s("alpha"), 0.05, 0.0), None);
        assert_eq!(further(s("shadows"), 0.0, 1.0), None);
    }

    #[test]
    fn keys_are_checked_and_defaults_fit_the_score() {
        assert_eq!(parse_keys("c, min_area,c").unwrap(), vec!["c", "min_area"]);
        let e = parse_keys("c,speed").unwrap_err().to_string();
        assert!(
            e.contains("unknown parameter `speed`") && e.contains("min_area"),
            "{e}"
        );
        assert!(parse_keys(" , ").is_err());
        let p = Params::preset("default").unwrap();
        let f = default_keys(&p, Score::F);
        assert!(f.contains(&"min_area".to_string()) && !f.contains(&"max_missed".to_string()));
        let m = default_keys(&p, Score::Mota);
        assert!(m.contains(&"reid_max_distance".to_string()));
        assert!(!m.contains(&"car_max_ratio".to_string()));
        for k in default_keys(&p, Score::Count) {
            assert!(spec(&k).is_some(), "{k}");
        }
    }
}
