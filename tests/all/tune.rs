//! `tune`: on a synthetic clip whose best parameters are known by construction the search finds
//! them; the same seed gives the same search; a budget of 1 is the start point; bad inputs are
//! refused with what is wrong; on real footage tuning helps the searched frames without hurting
//! the held-out ones.

use crate::common::run::Bounded;
use std::path::Path;
use std::process::Command;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use trafficscope::experiment::tune::{self, Budget, Holdout, Score, Stop, Truth, TuneSpec};
use trafficscope::ground_truth::{FrameRange, GroundTruth, GtBox, GtObject, Label};
use trafficscope::video::synth::{SceneSpec, SynthObject};
use trafficscope::Params;

fn rect(x: f64, y: f64, w: f64, h: f64, vx: f64, frames: (usize, usize)) -> SynthObject {
    SynthObject {
        x,
        y,
        w,
        h,
        vx,
        vy: 0.0,
        start_frame: frames.0,
        end_frame: frames.1,
        color: [250, 250, 250],
    }
}

/// 320x240, 100 frames. Two cars (40x24 and 24x40, 960 px²) drive through from frame 20 (after
/// a 20-frame initialisation) and are the ground truth. Three small squares (14x14, 196 px²,
/// about 192 after the opening) drive about too: not objects, so the area floor must be above
/// them and below the cars. Four blips (30x30, 900 px², as large as a car) are in the scene for
/// one or two frames: only confirming an object after 3 or more detections drops them. So the
/// best `min_area` lies in (196, 960) and the best `confirm_hits` is at least 3.
fn scene() -> SceneSpec {
    let mut objects = vec![
        rect(10.0, 40.0, 40.0, 24.0, 3.0, (20, 100)),
        rect(250.0, 150.0, 24.0, 40.0, -2.5, (25, 100)),
        rect(20.0, 200.0, 14.0, 14.0, 2.0, (20, 100)),
        rect(300.0, 110.0, 14.0, 14.0, -2.0, (20, 100)),
        rect(150.0, 10.0, 14.0, 14.0, 1.5, (30, 100)),
    ];
    for (start, len, x) in [(40, 1, 60.0), (55, 2, 200.0), (70, 1, 120.0), (85, 2, 40.0)] {
        objects.push(rect(x, 100.0, 30.0, 30.0, 0.0, (start, start + len)));
    }
    SceneSpec {
        width: 320,
        height: 240,
        frames: 100,
        objects,
        noise: 3,
        seed: 29,
        jerk: None,
    }
}

/// The two cars' boxes, 1-based frames.
fn truth(scene: &SceneSpec) -> GroundTruth {
    let mut objects = vec![GtObject::new(1, Label::Car), GtObject::new(2, Label::Car)];
    for k in 0..scene.frames {
        for (i, b) in scene.truth(k) {
            if i < 2 {
                objects[i].boxes.push(GtBox::keyframe(k + 1, b));
            }
        }
    }
    GroundTruth {
        objects,
        ..Default::default()
    }
}

fn spec(budget: usize, seed: u64) -> TuneSpec {
    let scene = scene();
    let start = Params {
        init_frames: 20,
        min_area: 150,
        ..Params::paper()
    };
    let gt = truth(&scene);
    TuneSpec {
        open: Arc::new(move || Ok(Box::new(scene.source()) as Box<_>)),
        start,
        keys: ["min_area", "confirm_hits", "max_missed"]
            .map(String::from)
            .to_vec(),
        score: Score::Mota,
        truth: Truth::Boxes(gt),
        window: FrameRange {
            first: 21,
            last: 100,
        },
        holdout: Holdout::LastThird,
        budget: Budget {
            sets: Some(budget),
            seconds: None,
        },
        seed,
        roi: None,
    }
}

fn run(spec: &TuneSpec) -> tune::TuneResult {
    tune::run(spec, &AtomicBool::new(false), |_| {}).unwrap()
}

#[test]
fn the_search_finds_the_parameters_the_scene_was_built_for() {
    let r = run(&spec(60, 1));
    let (area, hits) = (r.best.params.min_area, r.best.params.confirm_hits);
    eprintln!(
        "start {:.3} (holdout {:?}) → {:.3} (holdout {:?}) with min_area {area}, confirm_hits {hits} after {} sets ({:?})",
        r.start.score, r.start.holdout, r.best.score, r.best.holdout, r.trail.len(), r.stop
    );
    assert!(
        (197..960).contains(&area),
        "min_area {area} must drop the squares and keep the cars"
    );
    assert!(hits >= 3, "confirm_hits {hits} must drop the blips");
    assert!(
        r.start.score < 0.5,
        "the start is far off: {}",
        r.start.score
    );
    assert!(r.best.score > 0.95, "tuned MOTA {}", r.best.score);
    let (h0, h1) = (r.start.holdout.unwrap(), r.best.holdout.unwrap());
    assert!(h1 > h0 + 0.3, "the held-out frames gain too: {h0} → {h1}");
    assert!(r.holdout_warning().is_none(), "{:?}", r.holdout_warning());
    // The trail: every set, the best so far never falling, the start first.
    assert_eq!(r.trail[0].key, None);
    assert!(r.trail.windows(2).all(|w| w[1].best >= w[0].best));
    assert_eq!(r.trail.last().unwrap().best, r.best.score);
    // Detection and tracking keys re-ran their stages only.
    for row in &r.trail[1..] {
        let stage = row.rerun.unwrap();
        assert!(
            stage >= trafficscope::params::Stage::Detection,
            "{:?} re-ran {stage:?}",
            row.key
        );
    }
}

#[test]
fn the_same_seed_gives_the_same_search_and_a_budget_of_one_the_start_point() {
    let strip = |r: &tune::TuneResult| {
        r.trail
            .iter()
            .map(|t| (t.key.clone(), t.value, t.score.to_bits(), t.accepted))
            .collect::<Vec<_>>()
    };
    let (a, b) = (run(&spec(25, 7)), run(&spec(25, 7)));
    assert_eq!(strip(&a), strip(&b));
    assert_eq!(a.best, b.best);
    assert_eq!(a.trail.len(), 25);
    assert_eq!(a.stop, Stop::Budget);
    let one = run(&spec(1, 7));
    assert_eq!(one.trail.len(), 1);
    assert_eq!(one.best, one.start);
    assert_eq!(one.best.params, spec(1, 7).start);
}

#[test]
fn bad_specs_are_refused_with_what_is_wrong() {
    let mut s = spec(5, 1);
    s.window = FrameRange {
        first: 101,
        last: 150,
    };
    let e = tune::run(&s, &AtomicBool::new(false), |_| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no labelled frame") && e.contains("101..134"),
        "{e}"
    );
    let mut s = spec(0, 1);
    let e = tune::run(&s, &AtomicBool::new(false), |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("budget of 0"), "{e}");
    s = spec(5, 1);
    s.score = Score::F;
    let e = tune::run(&s, &AtomicBool::new(false), |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("needs CDnet ground truth"), "{e}");
    // Interrupted before the start point is scored: an error, no result.
    let e = tune::run(&spec(5, 1), &AtomicBool::new(true), |_| {}).unwrap_err();
    assert!(matches!(e, trafficscope::Error::Cancelled), "{e}");
}

#[test]
fn a_pixel_score_tunes_the_masks_only_and_keeps_the_tracking_values() {
    // CDnet-style truth of the same scene: the cars' pixels are 255, the rest 0.
    let sc = scene();
    let frames = (20..sc.frames)
        .map(|k| {
            let mut labels = vec![0u8; sc.width * sc.height];
            for (i, b) in sc.truth(k) {
                if i >= 2 {
                    continue;
                }
                for y in b.y as usize..(b.y + b.h) as usize {
                    for x in b.x as usize..(b.x + b.w) as usize {
                        labels[y * sc.width + x] = 255;
                    }
                }
            }
            (k, labels)
        })
        .collect();
    let mut s = spec(30, 1);
    s.truth = Truth::Cdnet(trafficscope::ground_truth::cdnet::CdnetTruth { frames, roi: None });
    s.score = Score::F;
    s.start.reid_frames = 10;
    s.start.max_missed = 7;
    s.keys = vec!["min_area".into(), "max_missed".into()];
    let r = run(&s);
    eprintln!(
        "F {:.4} → {:.4}, min_area {}, {} sets",
        r.start.score,
        r.best.score,
        r.best.params.min_area,
        r.trail.len()
    );
    assert!(
        r.warnings.iter().any(|w| w.contains("max_missed")),
        "{:?}",
        r.warnings
    );
    assert_eq!(r.keys, vec!["min_area".to_string()]);
    assert!((197..960).contains(&r.best.params.min_area));
    assert!(r.best.score > r.start.score + 0.05);
    // The tracking values are the start point's (re-identification included), and without
    // re-identification during the search a detection value re-ran detection only.
    assert_eq!(
        (r.best.params.reid_frames, r.best.params.max_missed),
        (10, 7)
    );
    assert_eq!(r.start.params, s.start);
    for row in &r.trail[1..] {
        assert_eq!(
            row.rerun,
            Some(trafficscope::params::Stage::Detection),
            "{row:?}"
        );
    }
}

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_trafficscope"));
    c.env(
        "XDG_CACHE_HOME",
        std::env::temp_dir().join("trafficscope-test-cache"),
    );
    c
}

fn repo(p: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(p)
        .to_string_lossy()
        .into_owned()
}

#[test]
fn the_cli_refuses_bad_inputs_before_any_analysis() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.json");
    let out = out.to_str().unwrap();
    let clip = repo("assets/highway.mp4");
    let gt = repo("ground_truth/highway.json");
    for (extra, needle) in [
        (
            vec!["--score", "mota", "--keys", "min_area,speed"],
            "unknown parameter `speed`",
        ),
        (
            vec!["--score", "mota", "--frames", "50..10"],
            "the first must not be after the last",
        ),
        (
            vec!["--score", "mota", "--frames", "1..100"],
            "no labelled frame in the searched frames 1..67",
        ),
        (
            vec!["--score", "mota", "--frames", "600..900"],
            "beyond the clip",
        ),
        (vec!["--score", "hotta"], "unknown score \"hotta\""),
        (vec!["--score", "f"], "needs CDnet ground truth"),
        (vec!["--score", "mota", "--holdout", "blocks:1"], "blocks:K"),
        (vec!["--score", "mota", "--budget", "0"], "budget of 0"),
    ] {
        let o = bin()
            .args(["tune", &clip, "--gt", &gt, "--out", out])
            .args(&extra)
            .output_bounded()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{extra:?} must fail");
        assert!(err.contains(needle), "{extra:?}: {err}");
        assert!(!Path::new(out).exists(), "nothing written for {extra:?}");
    }
}

#[test]
fn the_cli_writes_a_params_file_and_a_trail() {
    let dir = tempfile::tempdir().unwrap();
    let (out, trail) = (dir.path().join("t.json"), dir.path().join("t.csv"));
    let o = bin()
        .args([
            "tune",
            &repo("assets/highway.mp4"),
            "--gt",
            &repo("ground_truth/highway.json"),
        ])
        .args([
            "--frames", "470..530", "--score", "hota", "--preset", "paper",
        ])
        .args(["--keys", "max_missed,search_window", "--budget", "4", "-q"])
        .args([
            "--out",
            out.to_str().unwrap(),
            "--trail",
            trail.to_str().unwrap(),
        ])
        .output_bounded()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(
        table.contains("| start |") && table.contains("| tuned |"),
        "{table}"
    );
    let csv = std::fs::read_to_string(&trail).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 5, "{csv}");
    assert!(lines[0].ends_with(",max_missed,search_window"), "{csv}");
    assert!(lines[1].starts_with("1,start,,background,"), "{csv}");
    for l in &lines[2..] {
        assert!(
            l.contains(",tracking,"),
            "a tracking key re-runs tracking only: {l}"
        );
    }
    // The output is a parameter file `--params` reads, over any preset: the last set the
    // search moved to.
    let p = Params::from_file(&out).unwrap();
    let last_accepted: Vec<&str> = lines[1..]
        .iter()
        .rev()
        .find(|l| l.split(',').nth(7) == Some("1"))
        .unwrap()
        .split(',')
        .collect();
    let n = last_accepted.len();
    assert_eq!(
        last_accepted[n - 2].parse::<f64>().unwrap(),
        f64::from(p.max_missed)
    );
    assert_eq!(
        last_accepted[n - 1].parse::<f64>().unwrap(),
        p.search_window
    );
    assert_eq!(p.min_area, Params::paper().min_area);
}

/// PETS S2L1: a small search on frames 1–200 must raise MOTA on the frames it searches, and
/// must not cost the held-out frames (135–200) more than a tolerance.
#[test]
fn on_pets_tuning_helps_the_searched_frames_and_not_hurts_the_held_out_ones() {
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
    let gt = trafficscope::ground_truth::read_ground_truth(
        &data.join("gt.txt"),
        &trafficscope::ground_truth::ReadOptions {
            class: Some(trafficscope::class::Class::Pedestrian),
            ..Default::default()
        },
    )
    .unwrap();
    let clip = data.join("vtest.avi");
    let start = Params::preset("default").unwrap();
    let spec = TuneSpec {
        open: Arc::new(move || trafficscope::video::open(&clip)),
        keys: tune::space::default_keys(&start, Score::Mota),
        start,
        score: Score::Mota,
        truth: Truth::Boxes(gt),
        window: FrameRange {
            first: 1,
            last: 200,
        },
        holdout: Holdout::LastThird,
        budget: Budget {
            sets: Some(20),
            seconds: None,
        },
        seed: 1,
        roi: None,
    };
    let r = run(&spec);
    let (h0, h1) = (r.start.holdout.unwrap(), r.best.holdout.unwrap());
    eprintln!(
        "PETS 1..134: MOTA {:.4} → {:.4}; held out 135..200: {h0:.4} → {h1:.4} ({} sets, {:.1} s)",
        r.start.score,
        r.best.score,
        r.trail.len(),
        r.seconds
    );
    assert!(
        r.best.score > r.start.score + 0.005,
        "20 sets raise the searched frames' MOTA: {} → {}",
        r.start.score,
        r.best.score
    );
    assert!(h1 >= h0 - 0.03, "the held-out MOTA fell: {h0} → {h1}");
}
