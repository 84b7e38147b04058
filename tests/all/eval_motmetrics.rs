//! CLEAR MOT and identity scores agree with py-motmetrics (1.4) to 1e-6 on committed fixtures
//! (generated once by scripts/motmetrics_fixtures.py; no Python needed here).

use std::path::{Path, PathBuf};
use trafficscope::eval::{evaluate, ClearMetrics, Continuity, EvalOptions};
use trafficscope::ground_truth::{mot, FrameRange};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/eval/motmetrics")
}

fn expected() -> serde_json::Value {
    let text = std::fs::read_to_string(dir().join("expected.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn score(name: &str, continuity: Continuity) -> ClearMetrics {
    let gt = mot::read_ground_truth(&dir().join(format!("{name}.gt.txt")), None).unwrap();
    let pred = mot::read_predictions(&dir().join(format!("{name}.pred.txt"))).unwrap();
    let last = gt.box_range().unwrap().last.max(pred.last_frame().unwrap());
    let opts = EvalOptions {
        iou_threshold: 0.5,
        continuity,
        window: Some(FrameRange::new(1, last).unwrap()),
    };
    evaluate(&gt, &pred, &opts).unwrap().clear
}

fn check(name: &str, got: &ClearMetrics, want: &serde_json::Value) {
    let floats = [
        ("mota", got.mota),
        ("motp", got.motp),
        ("moda", got.moda),
        ("idf1", got.idf1),
        ("idp", got.idp),
        ("idr", got.idr),
        ("precision", got.precision),
        ("recall", got.recall),
    ];
    for (k, v) in floats {
        let w = want[k].as_f64().unwrap();
        assert!((v - w).abs() < 1e-6, "{name}: {k} = {v}, py-motmetrics {w}");
    }
    let ints = [
        ("tp", got.tp),
        ("fp", got.fp),
        ("fn", got.fn_),
        ("idsw", got.idsw),
        ("frag", got.frag),
        ("mt", got.mt),
        ("pt", got.pt),
        ("ml", got.ml),
        ("gt", got.gt),
        ("objects", got.objects),
        ("idtp", got.idtp),
        ("idfp", got.idfp),
        ("idfn", got.idfn),
    ];
    for (k, v) in ints {
        assert_eq!(v, want[k].as_u64().unwrap(), "{name}: {k}");
    }
}

#[test]
fn agrees_with_py_motmetrics_in_its_continuity_mode() {
    let e = expected();
    let fixtures = e["fixtures"].as_object().unwrap();
    assert_eq!(fixtures.len(), 5);
    for (name, want) in fixtures {
        check(name, &score(name, Continuity::LastMatch), want);
    }
}

#[test]
fn trackeval_continuity_agrees_where_no_match_is_older_than_a_frame() {
    // On these sequences no object's last match is older than the previous frame when it
    // matters, so TrackEval's preference (previous frame) gives the same numbers.
    let e = expected();
    for name in ["easy", "switches", "crowded", "sparse"] {
        check(
            name,
            &score(name, Continuity::PreviousFrame),
            &e["fixtures"][name],
        );
    }
}

#[test]
fn the_continuity_rule_decides_on_the_competing_fixture() {
    // Objects cross (one prediction overlaps both truths) and some predictions vanish for three
    // frames: py-motmetrics (last match, however old) agrees with `LastMatch` above; the
    // previous-frame rule then prefers another pairing at some of the returns, so its figures
    // differ from py-motmetrics' on this fixture, as they should.
    let e = expected();
    let want = &e["fixtures"]["competing"];
    let last = score("competing", Continuity::LastMatch);
    let prev = score("competing", Continuity::PreviousFrame);
    check("competing", &last, want);
    assert_eq!(last.tp + last.fn_, prev.tp + prev.fn_, "same ground truth");
    assert_ne!(
        (last.idsw, last.tp),
        (prev.idsw, prev.tp),
        "the fixture does not tell the two continuity rules apart"
    );
}

#[test]
fn fixtures_are_not_trivial() {
    // The agreement above is worth something only if the sequences hold every kind of error.
    // Checked on this crate's own scores of the fixture files (so a scorer that misses false
    // positives, misses, switches or fragmentations fails here too), not on expected.json.
    let names = ["easy", "switches", "crowded", "sparse", "competing"];
    let scores: Vec<(&str, ClearMetrics)> = names
        .iter()
        .map(|&n| (n, score(n, Continuity::LastMatch)))
        .collect();
    for (n, m) in &scores {
        assert!(
            m.mota < 1.0 && m.fp > 0 && m.fn_ > 0 && m.tp > 0,
            "{n}: not a mix of matches, false positives and misses (tp {}, fp {}, fn {})",
            m.tp,
            m.fp,
            m.fn_
        );
    }
    let total = |f: fn(&ClearMetrics) -> u64| scores.iter().map(|(_, m)| f(m)).sum::<u64>();
    assert!(total(|m| m.idsw) >= 10, "the fixtures exercise id switches");
    assert!(total(|m| m.frag) > 0, "the fixtures exercise fragmentation");
    assert!(
        total(|m| m.mt) > 0 && total(|m| m.pt) > 0,
        "mostly and partly tracked objects"
    );
    assert!(
        scores.iter().any(|(_, m)| m.idsw == 0) && scores.iter().any(|(_, m)| m.idsw > 0),
        "a sequence without and sequences with switches"
    );
}
