//! HOTA, CLEAR MOT and identity scores agree with TrackEval (pip `trackeval` 1.3, MOT17
//! protocol) to 1e-6 on committed fixtures, generated once by scripts/trackeval_fixtures.py (no
//! Python needed here): jittered tracks with distractors, crowded integer-grid scenes full of
//! exact ties and competing matches, and hand-made ties. Also our own tracks.txt of PETS S2L1,
//! which TrackEval scored as it is (pets_expected.json).

use crate::common::run::Bounded;
use std::path::{Path, PathBuf};
use std::process::Command;
use trafficscope::eval::{evaluate, EvalOptions, Report};
use trafficscope::ground_truth::{mot, FrameRange};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/eval/trackeval")
}

fn json(name: &str) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir().join(name)).unwrap()).unwrap()
}

fn score(gt: &Path, pred: &Path) -> Report {
    let gt = mot::read_ground_truth(gt, None).unwrap();
    let pred = mot::read_predictions(pred).unwrap();
    let last = gt.box_range().unwrap().last.max(pred.last_frame().unwrap());
    let opts = EvalOptions {
        window: Some(FrameRange::new(1, last).unwrap()),
        ..Default::default()
    };
    evaluate(&gt, &pred, &opts).unwrap()
}

fn check(name: &str, r: &Report, want: &serde_json::Value) {
    let (c, h) = (&r.clear, &r.hota);
    let floats = [
        ("hota", h.hota),
        ("deta", h.deta),
        ("assa", h.assa),
        ("loca", h.loca),
        ("mota", c.mota),
        ("motp", c.motp),
        ("idf1", c.idf1),
        ("idp", c.idp),
        ("idr", c.idr),
    ];
    for (k, v) in floats {
        let w = want[k].as_f64().unwrap();
        assert!((v - w).abs() < 1e-6, "{name} {k}: ours {v}, TrackEval {w}");
    }
    let ints = [
        ("tp", c.tp),
        ("fp", c.fp),
        ("fn", c.fn_),
        ("idsw", c.idsw),
        ("idtp", c.idtp),
    ];
    for (k, v) in ints {
        assert_eq!(v, want[k].as_u64().unwrap(), "{name} {k}");
    }
}

#[test]
fn hota_clear_and_identity_agree_with_trackeval() {
    let expected = json("expected.json");
    let names = expected.as_object().unwrap();
    assert!(names.len() >= 6);
    for (name, want) in names {
        let r = score(
            &dir().join(format!("{name}.gt.txt")),
            &dir().join(format!("{name}.pred.txt")),
        );
        check(name, &r, want);
    }
}

#[test]
fn the_fixtures_hold_ties_and_competing_matches() {
    // In the grid and tie fixtures, frames where one prediction overlaps two objects with the
    // same IoU (a tie) and frames where it overlaps several objects (competing) are common.
    for name in ["grid_a", "grid_b", "ties"] {
        let gt = mot::read_ground_truth(&dir().join(format!("{name}.gt.txt")), None).unwrap();
        let pred = mot::read_predictions(&dir().join(format!("{name}.pred.txt"))).unwrap();
        let (mut ties, mut competing) = (0, 0);
        for d in &pred.detections {
            let ious: Vec<f64> = gt
                .objects
                .iter()
                .filter_map(|o| o.box_at(d.frame))
                .map(|b| b.bbox.iou(&d.bbox))
                .filter(|&v| v > 0.0)
                .collect();
            competing += usize::from(ious.len() >= 2);
            ties += usize::from((0..ious.len()).any(|i| (0..i).any(|j| ious[i] == ious[j])));
        }
        assert!(
            ties >= 10 && competing >= 20,
            "{name}: {ties} ties, {competing} competing"
        );
    }
}

/// PETS S2L1 1–400: `track --preset paper --max-frames 400`, the tracks.txt unedited, scored
/// by TrackEval against gt.txt as MOT17 ground truth (its conf-0 boxes as distractors), and by
/// `eval --format json` against the same file.
#[test]
fn trackeval_scores_our_pets_tracks_as_eval_does() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/pets2009-s2l1");
    if !data.exists() {
        assert!(
            std::env::var_os("CI").is_none(),
            "{} is missing on CI",
            data.display()
        );
        eprintln!("skipped: {} is not here", data.display());
        return;
    }
    let want = json("pets_expected.json");
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("pets");
    let bin = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_trafficscope"))
            .args(args)
            .env(
                "XDG_CACHE_HOME",
                std::env::temp_dir().join("trafficscope-test-cache"),
            )
            .output_bounded()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let video = data.join("vtest.avi");
    bin(&[
        "track",
        video.to_str().unwrap(),
        "--preset",
        "paper",
        "--max-frames",
        "400",
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    let tracks = std::fs::read(out.join("tracks.txt")).unwrap();
    let fnv = tracks.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    assert_eq!(
        format!("{fnv:016x}"),
        want["tracks_fnv"].as_str().unwrap(),
        "the paper preset's tracks of PETS changed: regenerate with scripts/trackeval_fixtures.py --bin"
    );
    // gt.txt (MOT15 columns, conf 0 = ignore) as TrackEval was given it: conf-0 boxes as
    // distractors (class 8) with ids of their own, 10000 + id.
    let mut gt = String::new();
    for line in std::fs::read_to_string(data.join("gt.txt"))
        .unwrap()
        .lines()
    {
        let f: Vec<&str> = line.trim().split(',').collect();
        if f.len() >= 7 {
            let ignore = f[6].parse::<f64>().unwrap() == 0.0;
            let id = f[1].parse::<u32>().unwrap() + if ignore { 10000 } else { 0 };
            let class = if ignore { 8 } else { 1 };
            gt += &format!(
                "{},{id},{},{},{},{},1,{class},1\n",
                f[0], f[2], f[3], f[4], f[5]
            );
        }
    }
    let gt_path = tmp.path().join("gt.txt");
    std::fs::write(&gt_path, gt).unwrap();
    let report = tmp.path().join("r.json");
    bin(&[
        "eval",
        "--gt",
        gt_path.to_str().unwrap(),
        "--pred",
        out.join("tracks.txt").to_str().unwrap(),
        "--frames",
        "1..400",
        "--format",
        "json",
        "--out",
        report.to_str().unwrap(),
    ]);
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap();
    for (ours, theirs) in [
        ("/clear/mota", "mota"),
        ("/clear/idf1", "idf1"),
        ("/clear/motp", "motp"),
        ("/hota/hota", "hota"),
        ("/hota/deta", "deta"),
        ("/hota/assa", "assa"),
        ("/hota/loca", "loca"),
    ] {
        let (a, b) = (
            r.pointer(ours).unwrap().as_f64().unwrap(),
            want[theirs].as_f64().unwrap(),
        );
        assert!((a - b).abs() < 1e-6, "{ours}: eval {a}, TrackEval {b}");
    }
    for (ours, theirs) in [
        ("/clear/tp", "tp"),
        ("/clear/fp", "fp"),
        ("/clear/fn", "fn"),
        ("/clear/idsw", "idsw"),
    ] {
        assert_eq!(
            r.pointer(ours).unwrap().as_u64(),
            want[theirs].as_u64(),
            "{ours}"
        );
    }
}
