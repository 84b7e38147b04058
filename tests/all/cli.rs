//! The `trafficscope` binary, run as a user would, in temporary folders.

use crate::common::run::Bounded;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_trafficscope"));
    c.env(
        "XDG_CACHE_HOME",
        std::env::temp_dir().join("trafficscope-test-cache"),
    );
    c
}

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output_bounded().expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn track_writes_mot_tracks_counts_and_masks() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("result");
    let o = run(&[
        "track",
        repo("assets/highway.mp4").to_str().unwrap(),
        "--preset",
        "paper",
        "--out",
        dir.to_str().unwrap(),
        "--masks",
        "--max-frames",
        "160",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("160 frames"), "{}", stderr(&o));

    let tracks = std::fs::read_to_string(dir.join("tracks.txt")).unwrap();
    let mut ids = std::collections::BTreeSet::new();
    let mut lines = 0;
    for line in tracks.lines() {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 10, "{line}");
        let frame: usize = f[0].parse().unwrap();
        assert!((1..=160).contains(&frame), "1-based frame in range: {line}");
        let id: u32 = f[1].parse().unwrap();
        assert!(id >= 1);
        ids.insert(id);
        let b: Vec<f64> = f[2..6].iter().map(|v| v.parse().unwrap()).collect();
        // A detection's box holds its blob, which has at least min_area (200) pixels.
        assert!(b[2] * b[3] >= 200.0, "{line}");
        assert!(
            b[0] >= 0.0 && b[1] >= 0.0 && b[0] + b[2] <= 320.0 && b[1] + b[3] <= 240.0,
            "{line}"
        );
        // The MOTChallenge results layout: world coordinates unknown (the class is in classes.csv).
        assert_eq!(&f[7..], &["-1", "-1", "-1"], "{line}");
        lines += 1;
    }
    assert!(lines > 50, "cars are tracked on the highway: {lines} lines");
    // classes.csv gives every id its class over its frames.
    let classes = std::fs::read_to_string(dir.join("classes.csv")).unwrap();
    assert!(classes.starts_with("id,class,first,last\n"), "{classes}");
    let pred = trafficscope::ground_truth::mot::read_predictions(&dir.join("tracks.txt")).unwrap();
    assert_eq!(pred.detections.len(), lines);
    assert!(
        pred.detections.iter().all(|d| d.class.is_some()),
        "every line has its class"
    );

    let counts: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("counts.json")).unwrap()).unwrap();
    let totals = &counts["totals"];
    let sum = totals["car"].as_u64().unwrap()
        + totals["bike"].as_u64().unwrap()
        + totals["pedestrian"].as_u64().unwrap();
    assert_eq!(totals["total"].as_u64().unwrap(), sum);
    let objects = counts["objects"].as_array().unwrap();
    let counted = objects
        .iter()
        .filter(|o| !o["is_group"].as_bool().unwrap())
        .count() as u64;
    assert_eq!(counted, sum, "every object counted once");
    for o in objects {
        let id = o["id"].as_u64().unwrap() as u32;
        assert!(
            ids.contains(&id),
            "object {id} of counts.json appears in tracks.txt"
        );
        let traj = o["trajectory"].as_array().unwrap();
        assert_eq!(traj[0]["frame"].as_u64(), o["first_frame"].as_u64());
        assert_eq!(
            traj.last().unwrap()["frame"].as_u64(),
            o["last_frame"].as_u64()
        );
    }
    assert_eq!(counts["frames"].as_u64(), Some(160));

    let masks: Vec<_> = std::fs::read_dir(dir.join("masks"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(masks.len(), 160);
    let m = opencv::imgcodecs::imread(
        dir.join("masks/bin000160.png").to_str().unwrap(),
        opencv::imgcodecs::IMREAD_UNCHANGED,
    )
    .unwrap();
    use opencv::prelude::*;
    assert_eq!((m.cols(), m.rows(), m.channels()), (320, 240, 1));
    assert!(m.data_bytes().unwrap().iter().all(|&v| v == 0 || v == 255));
    assert!(
        m.data_bytes().unwrap().contains(&255),
        "frame 160 has moving cars"
    );
}

#[test]
fn same_input_gives_byte_identical_outputs() {
    let out = tempfile::tempdir().unwrap();
    let mut texts = Vec::new();
    for (i, threads) in ["1", "2"].iter().enumerate() {
        let dir = out.path().join(format!("r{i}"));
        let o = bin()
            .env("RAYON_NUM_THREADS", threads)
            .args([
                "track",
                repo("assets/highway.mp4").to_str().unwrap(),
                "--out",
                dir.to_str().unwrap(),
                "--max-frames",
                "130",
                "-q",
            ])
            .output_bounded()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        texts.push((
            std::fs::read(dir.join("tracks.txt")).unwrap(),
            std::fs::read(dir.join("counts.json")).unwrap(),
        ));
    }
    assert!(texts[0] == texts[1]);
}

#[test]
fn source_defaults_to_the_bundled_clip_from_anywhere() {
    let out = tempfile::tempdir().unwrap();
    let o = bin()
        .current_dir(out.path())
        .args(["track", "--out", "o", "--max-frames", "110", "-q"])
        .output_bounded()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.path().join("o/tracks.txt").exists());
}

#[test]
fn params_prints_defaults_that_read_back() {
    // With no preset: the `default` preset (the best measured), pixel sizes given at 640x480.
    let d = run(&["params"]);
    assert!(d.status.success());
    let v: serde_json::Value = serde_json::from_slice(&d.stdout).unwrap();
    assert_eq!(
        (v["min_area"].clone(), v["scale_to_frame"].clone()),
        (400.into(), true.into())
    );
    // The paper's method, one preset away.
    let o = run(&["params", "--preset", "paper"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "c",
        "init_frames",
        "absorb_frames",
        "alpha",
        "min_area",
        "open_radius",
        "close_radius",
        "search_window",
        "max_missed",
        "merge_distance",
        "merge_split",
        "car_max_ratio",
        "pedestrian_min_ratio",
        "process_noise",
        "measurement_noise",
    ] {
        assert!(v.get(key).is_some(), "key {key} missing");
    }
    assert_eq!(v["c"], 2.1);
    assert_eq!(v["init_frames"], 100);
    assert_eq!(v["absorb_frames"], 15);
    assert_eq!(v["min_area"], 200);
    assert_eq!(v["max_missed"], 5);
    assert_eq!(v["merge_distance"], 15.0);
    assert_eq!(v["merge_split"], false);
    assert_eq!(v["car_max_ratio"], 1.2);
    assert_eq!(v["pedestrian_min_ratio"], 1.5);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("p.json");
    std::fs::write(&file, &o.stdout).unwrap();
    let o = run(&[
        "track",
        "--params",
        file.to_str().unwrap(),
        "--out",
        dir.path().join("o").to_str().unwrap(),
        "--max-frames",
        "105",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bad_inputs_fail_with_a_message_and_no_panic() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let out_s = out.to_str().unwrap();
    let check = |o: Output, needles: &[&str]| {
        let e = stderr(&o);
        assert!(!o.status.success(), "should fail: {e}");
        assert!(!e.contains("panicked"), "{e}");
        for n in needles {
            assert!(e.contains(n), "message lacks {n:?}: {e}");
        }
    };
    check(
        run(&["track", "/no/such/clip.mp4", "--out", out_s]),
        &["/no/such/clip.mp4", "no such file"],
    );
    // No frames to track is refused, not an empty result.
    check(
        run(&[
            "track",
            repo("assets/highway.mp4").to_str().unwrap(),
            "--out",
            out_s,
            "--max-frames",
            "0",
        ]),
        &["--max-frames", "at least 1"],
    );
    assert!(!out.join("tracks.txt").exists(), "nothing written");
    let junk = dir.path().join("random.mp4");
    std::fs::write(&junk, vec![0x5au8; 4096]).unwrap();
    check(
        run(&["track", junk.to_str().unwrap(), "--out", out_s]),
        &["random.mp4"],
    );

    let params = dir.path().join("bad.json");
    for (text, needles) in [
        (r#"{"c": 99}"#, vec!["`c`", "99", "[0.1, 20]"]),
        (r#"{"min_area": "x"}"#, vec!["min_area", "whole number"]),
        (r#"{"speed": 1}"#, vec!["unknown parameter `speed`"]),
        (r#"{"c": "#, vec!["bad.json", "line 1"]),
    ] {
        std::fs::write(&params, text).unwrap();
        let o = run(&[
            "track",
            repo("assets/highway.mp4").to_str().unwrap(),
            "--out",
            out_s,
            "--params",
            params.to_str().unwrap(),
        ]);
        check(o, &needles);
    }
    check(
        run(&["track", "--out", out_s, "--params", "/no/params.json"]),
        &["/no/params.json"],
    );
    check(run(&["track", "--bogus"]), &["--bogus"]);
    // A missing file is named once, with the system's reason once (not the reason again as
    // the error's cause).
    let o = run(&["convert", "/no/such/gt.txt", out_s, "--to", "cvat"]);
    let e = stderr(&o);
    assert_eq!(e.matches("/no/such/gt.txt").count(), 1, "{e}");
    assert_eq!(e.matches("(os error 2)").count(), 1, "{e}");
    check(o, &["reading /no/such/gt.txt"]);
}

#[test]
fn track_counts_crossings_of_counting_lines() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let file = dir.path().join("lines.json");
    std::fs::write(
        &file,
        r#"{"lines": [{"name": "across", "a": [0, 120], "b": [320, 120]}]}"#,
    )
    .unwrap();
    let o = run(&[
        "track",
        "--out",
        out.to_str().unwrap(),
        "--max-frames",
        "300",
        "-q",
        "--lines",
        file.to_str().unwrap(),
        "--line",
        "up=320,120,0,120",
        "--line=-10,60,330,60",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("line across:"), "{e}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("lines.json")).unwrap()).unwrap();
    assert_eq!(v["frames"], 300);
    let lines = v["lines"].as_array().unwrap();
    let names: Vec<&str> = lines.iter().map(|l| l["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["across", "up", "line3"]);
    let counts: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("counts.json")).unwrap()).unwrap();
    let class_of = |id: u64| {
        counts["objects"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["id"].as_u64() == Some(id))
            .map(|o| o["class"].as_str().unwrap().to_string())
            .unwrap()
    };
    for l in lines {
        let crossings = l["crossings"].as_array().unwrap();
        for dir in ["positive", "negative"] {
            for class in ["car", "bike", "pedestrian"] {
                let n = crossings
                    .iter()
                    .filter(|c| c["direction"] == dir && c["class"] == class)
                    .count() as u64;
                assert_eq!(l[dir][class].as_u64(), Some(n), "{l}");
            }
        }
        assert_eq!(l["total"]["total"].as_u64(), Some(crossings.len() as u64));
        let mut seen = std::collections::BTreeSet::new();
        for c in crossings {
            let f = c["frame"].as_u64().unwrap();
            assert!((1..=300).contains(&f), "1-based frame: {c}");
            let id = c["id"].as_u64().unwrap();
            assert_eq!(c["class"].as_str().unwrap(), class_of(id), "final class");
            assert!(
                seen.insert((id, c["direction"].to_string())),
                "once per direction: {c}"
            );
        }
    }
    // Cars come down the highway: they cross the horizontal lines downwards, which is positive
    // for a line drawn left to right and negative for the same line drawn right to left.
    let (across, up) = (&lines[0], &lines[1]);
    assert!(across["positive"]["car"].as_u64().unwrap() >= 1, "{across}");
    assert_eq!(across["positive"], up["negative"]);
    assert_eq!(across["negative"], up["positive"]);
}

#[test]
fn bad_counting_lines_fail_with_a_message_before_tracking() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let out_s = out.to_str().unwrap();
    let check = |args: &[&str], needles: &[&str]| {
        let mut all = vec!["track", "--out", out_s, "-q"];
        all.extend_from_slice(args);
        let o = run(&all);
        let e = stderr(&o);
        assert!(!o.status.success(), "should fail: {args:?}: {e}");
        assert!(!e.contains("panicked"), "{e}");
        for n in needles {
            assert!(e.contains(n), "message lacks {n:?}: {e}");
        }
        assert!(!out.exists(), "nothing written for {args:?}");
    };
    check(
        &["--line", "1,2,3"],
        &["--line", "\"1,2,3\"", "3 coordinates instead of 4"],
    );
    check(&["--line", "1,2,x,4"], &["\"x\" is not a number"]);
    check(&["--line", "n=5,5,5,5"], &["same point"]);
    check(&["--line", "nan,1,2,3"], &["finite"]);
    check(&["--line", "1,inf,2,3"], &["finite"]);
    check(&["--line", "=1,2,3,4"], &["needs a name"]);
    check(
        &["--line", "far=1000,1000,2000,2000"],
        &["\"far\"", "outside the 320x240 frame"],
    );
    check(
        &["--line", "a=1,2,3,4", "--line", "a=5,6,7,8"],
        &["two counting lines are called \"a\""],
    );
    let file = dir.path().join("lines.json");
    std::fs::write(
        &file,
        "{\"lines\": [\n  {\"name\": \"n\", \"a\": [0, 1]}\n]}",
    )
    .unwrap();
    check(
        &["--lines", file.to_str().unwrap()],
        &["lines.json:2:", "missing field `b`"],
    );
    check(&["--lines", "/no/lines.json"], &["/no/lines.json"]);
}

#[test]
fn track_with_stabilize_writes_the_motion_and_params_describe_lists_it() {
    let out = tempfile::tempdir().unwrap();
    let params = out.path().join("shake.json");
    std::fs::write(
        &params,
        r#"{"stabilize": "translation", "init_frames": 20}"#,
    )
    .unwrap();
    let dir = out.path().join("result");
    let o = run(&[
        "track",
        repo("assets/highway.mp4").to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--params",
        params.to_str().unwrap(),
        "--max-frames",
        "40",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("stabilised (translation)"),
        "{}",
        stderr(&o)
    );
    let motion = std::fs::read_to_string(dir.join("motion.csv")).unwrap();
    let mut lines = motion.lines();
    assert_eq!(
        lines.next(),
        Some("frame,a,b,tx,c,d,ty,reliable,residual,tracked,inliers")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 40);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r[0] as usize, k + 1);
        // A fixed camera: the identity, within a pixel.
        assert_eq!((r[1], r[2], r[4], r[5]), (1.0, 0.0, 0.0, 1.0));
        assert!(r[3].abs() < 1.0 && r[6].abs() < 1.0, "{r:?}");
        // Reliable, fitting within a few grey levels, most tracked corners agreeing.
        assert_eq!(r[7], 1.0, "{r:?}");
        assert!(r[8] < 5.0 && r[10] >= 12.0 && r[10] <= r[9], "{r:?}");
    }
    // A wrong value is refused, naming the key and the choices.
    std::fs::write(&params, r#"{"stabilize": "yes"}"#).unwrap();
    let o = run(&[
        "track",
        repo("assets/highway.mp4").to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--params",
        params.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("stabilize") && e.contains("\"off\", \"translation\", \"affine\""),
        "{e}"
    );
    let o = run(&["params", "--describe"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("stabilize"), "{text}");
}

#[test]
fn track_writes_kitti_and_per_class_files_that_read_back_the_same() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("r");
    let o = run(&[
        "track",
        repo("assets/highway.mp4").to_str().unwrap(),
        "--preset",
        "paper",
        "--out",
        dir.to_str().unwrap(),
        "--max-frames",
        "300",
        "--format",
        "kitti",
        "--per-class",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let opts = trafficscope::ground_truth::ReadOptions::default();
    let read =
        |name: &str| trafficscope::ground_truth::read_predictions(&dir.join(name), &opts).unwrap();
    let mot = read("tracks.txt");
    let kitti = read("tracks_kitti.txt");
    let first = std::fs::read_to_string(dir.join("tracks_kitti.txt")).unwrap();
    assert!(
        first.starts_with("0 "),
        "KITTI frames are 0-based: {}",
        &first[..40]
    );
    assert_eq!(mot.detections.len(), kitti.detections.len());
    for (a, b) in mot.detections.iter().zip(&kitti.detections) {
        assert_eq!((a.frame, a.id, a.class), (b.frame, b.id, b.class));
        for (x, y) in [
            (a.bbox.x, b.bbox.x),
            (a.bbox.y, b.bbox.y),
            (a.bbox.w, b.bbox.w),
            (a.bbox.h, b.bbox.h),
        ] {
            assert!((x - y).abs() < 1e-9, "{a:?} {b:?}");
        }
    }
    let mut total = 0;
    for c in trafficscope::class::Class::ALL {
        let p = read(&format!("tracks_{}.txt", c.name()));
        let expected: Vec<_> = mot
            .detections
            .iter()
            .filter(|d| d.class == Some(c))
            .map(|d| (d.frame, d.id, d.bbox))
            .collect();
        let got: Vec<_> = p
            .detections
            .iter()
            .map(|d| (d.frame, d.id, d.bbox))
            .collect();
        assert_eq!(got, expected, "{c}");
        total += got.len();
    }
    assert_eq!(total, mot.detections.len());
    let bad = run(&[
        "track",
        "--out",
        dir.to_str().unwrap(),
        "--format",
        "xml",
        "-q",
    ]);
    assert!(
        !bad.status.success() && stderr(&bad).contains("--format xml"),
        "{}",
        stderr(&bad)
    );
}

/// `track --detections`: our tracking on another detector's boxes. The "detector" here is
/// PETS S2L1's ground truth (confidence 0.9) plus a box every fifth frame in the corner
/// (confidence 0.1): tracked, the boxes come back as near-perfect tracks, and the threshold
/// decides whether the corner box is tracked.
#[test]
fn track_on_another_detectors_boxes() {
    let data = repo("../shared/data/pets2009-s2l1");
    if !data.exists() {
        assert!(
            std::env::var_os("CI").is_none(),
            "{} is missing on CI",
            data.display()
        );
        eprintln!("skipped: {} is not here", data.display());
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let gt = data.join("gt.txt");
    let mut det = String::new();
    let mut corner = std::collections::BTreeSet::new();
    for line in std::fs::read_to_string(&gt).unwrap().lines() {
        let f: Vec<&str> = line.split(',').collect();
        if f[6] != "0" {
            det += &format!("{},-1,{},{},{},{},0.9\n", f[0], f[2], f[3], f[4], f[5]);
        }
        let frame: usize = f[0].parse().unwrap();
        if frame.is_multiple_of(5) && corner.insert(frame) {
            det += &format!("{frame},-1,10,10,40,80,0.1\n");
        }
    }
    let det_path = tmp.path().join("det.txt");
    std::fs::write(&det_path, det).unwrap();
    let mut fps = Vec::new();
    for min in ["0", "0.5"] {
        let out = tmp.path().join(format!("o{min}"));
        let o = run(&[
            "track",
            data.join("vtest.avi").to_str().unwrap(),
            "--detections",
            det_path.to_str().unwrap(),
            "--min-confidence",
            min,
            "--max-frames",
            "400",
            "--preset",
            "paper",
            "--out",
            out.to_str().unwrap(),
            "-q",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let e = run(&[
            "eval",
            "--gt",
            gt.to_str().unwrap(),
            "--pred",
            out.join("tracks.txt").to_str().unwrap(),
            "--class",
            "pedestrian",
            "--frames",
            "1..400",
            "--format",
            "json",
        ]);
        assert!(e.status.success(), "{}", stderr(&e));
        let v: serde_json::Value = serde_json::from_slice(&e.stdout).unwrap();
        assert!(
            v["clear"]["mota"].as_f64().unwrap() > 0.95,
            "{min}: {}",
            v["clear"]
        );
        assert!(
            v["hota"]["hota"].as_f64().unwrap() > 0.9,
            "{min}: {}",
            v["hota"]
        );
        fps.push(v["clear"]["fp"].as_u64().unwrap());
    }
    assert!(
        fps[0] >= 40 && fps[1] == 0,
        "the corner box is tracked only below the threshold: {fps:?}"
    );
    let bad = tmp.path().join("bad.txt");
    std::fs::write(&bad, "1,-1,10,10,40,80,0.9\n2,-1,10,10,forty,80,0.9\n").unwrap();
    let o = run(&[
        "track",
        data.join("vtest.avi").to_str().unwrap(),
        "--detections",
        bad.to_str().unwrap(),
        "--out",
        tmp.path().join("x").to_str().unwrap(),
        "-q",
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("bad.txt:2") && stderr(&o).contains("width"),
        "{}",
        stderr(&o)
    );
}

/// `track --render`: a video OpenCV reads back with the clip's frame count and size, its
/// frames the clip's with the overlays drawn; `--interval`: counts per interval that add up to
/// the run's totals.
#[test]
fn track_renders_a_video_and_counts_per_interval() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("r");
    let clip = repo("assets/highway.mp4");
    for (name, interval) in [("out.mp4", "50"), ("out.avi", "3s")] {
        let video = tmp.path().join(name);
        let o = run(&[
            "track",
            clip.to_str().unwrap(),
            "--preset",
            "paper",
            "--out",
            dir.to_str().unwrap(),
            "--max-frames",
            "160",
            "--render",
            video.to_str().unwrap(),
            "--interval",
            interval,
            "--line",
            "0,120,320,120",
            "-q",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let mut back = trafficscope::video::open(&video).unwrap();
        assert_eq!(
            (back.info().width, back.info().height),
            (320, 240),
            "{name}"
        );
        let mut n = 0;
        let mut src = trafficscope::video::open(&clip).unwrap();
        let mut diff_max = 0u8;
        while let Some(f) = back.next_frame().unwrap() {
            let s = src.next_frame().unwrap().unwrap();
            // The frame number is drawn in the top-left corner: those pixels changed.
            let corner = (0..20).flat_map(|y| (0..60).map(move |x| (y * 320 + x) * 3));
            diff_max = diff_max.max(corner.map(|i| f.data[i].abs_diff(s.data[i])).max().unwrap());
            n += 1;
        }
        assert_eq!(n, 160, "{name}: frames read back");
        assert!(
            diff_max > 100,
            "{name}: the overlays are drawn ({diff_max})"
        );
        let csv = std::fs::read_to_string(dir.join("intervals.csv")).unwrap();
        let rows: Vec<Vec<&str>> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect())
            .collect();
        let intervals: std::collections::BTreeSet<&str> = rows.iter().map(|r| r[0]).collect();
        // 160 frames: 50-frame intervals → 4; 3 s at the clip's frame rate → ceil(160 / (3 fps)).
        let fps = trafficscope::video::open(&clip)
            .unwrap()
            .info()
            .fps
            .unwrap();
        let want = if interval == "50" {
            4
        } else {
            (160.0 / (3.0 * fps)).ceil() as usize
        };
        assert_eq!(intervals.len(), want, "{name}: {csv}");
        let counts: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("counts.json")).unwrap())
                .unwrap();
        let objects: u64 = rows
            .iter()
            .filter(|r| r[5] == "objects")
            .map(|r| r[10].parse::<u64>().unwrap())
            .sum();
        assert_eq!(
            objects,
            counts["totals"]["total"].as_u64().unwrap(),
            "{csv}"
        );
        let lines: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("lines.json")).unwrap())
                .unwrap();
        let crossed: u64 = rows
            .iter()
            .filter(|r| r[5] == "line1")
            .map(|r| r[10].parse::<u64>().unwrap())
            .sum();
        assert_eq!(
            crossed,
            lines["lines"][0]["total"]["total"].as_u64().unwrap(),
            "{csv}"
        );
    }
    let bad = run(&[
        "track",
        clip.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--render",
        tmp.path().join("x.gif").to_str().unwrap(),
        "-q",
    ]);
    assert!(
        !bad.status.success() && stderr(&bad).contains(".mp4"),
        "{}",
        stderr(&bad)
    );
    let bad = run(&[
        "track",
        clip.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--interval",
        "0",
        "-q",
    ]);
    assert!(
        !bad.status.success() && stderr(&bad).contains("--interval"),
        "{}",
        stderr(&bad)
    );
}

/// `sweep` shows its progress on standard error (a line per step without a terminal: the base
/// analysis every 100 frames, then each value); `-q` shows none; standard output is the same.
#[test]
fn sweep_shows_progress_on_stderr_and_keeps_stdout() {
    let clip = repo("assets/highway.mp4");
    let args = [
        "sweep",
        clip.to_str().unwrap(),
        "--preset",
        "paper",
        "--param",
        "min_area",
        "--from",
        "100",
        "--to",
        "300",
        "--step",
        "200",
    ];
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    for line in [
        "base analysis: frame 100/700",
        "base analysis: frame 700/700",
        "value 1/2 (min_area = 100) done",
        "value 2/2 (min_area = 300) done",
    ] {
        assert!(
            err.lines().any(|l| l == line),
            "{line:?} missing in:\n{err}"
        );
    }
    let out = String::from_utf8(o.stdout.clone()).unwrap();
    assert!(
        out.starts_with("min_area,car,bike,pedestrian,total,"),
        "{out}"
    );
    assert_eq!(out.lines().count(), 3, "{out}");
    let mut quiet_args = args.to_vec();
    quiet_args.push("-q");
    let q = run(&quiet_args);
    assert!(q.status.success(), "{}", stderr(&q));
    assert!(stderr(&q).is_empty(), "-q: {}", stderr(&q));
    // Standard output is the results only, the same with or without progress (but for the
    // seconds each value took, the last column).
    let strip = |s: &[u8]| -> Vec<String> {
        String::from_utf8_lossy(s)
            .lines()
            .map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_string())
            .collect()
    };
    assert_eq!(strip(&o.stdout), strip(&q.stdout));
}

/// `eval-masks` shows its progress on standard error (a line every 50 frames and at the last
/// without a terminal); `-q` shows none; the report on standard output is the same.
#[test]
fn eval_masks_shows_progress_on_stderr_and_keeps_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let result = dir.path().join("result");
    let o = run(&[
        "track",
        repo("assets/highway.mp4").to_str().unwrap(),
        "--preset",
        "paper",
        "--out",
        result.to_str().unwrap(),
        "--masks",
        "--max-frames",
        "120",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The masks scored against themselves, renamed as CDnet ground truth.
    let masks = result.join("masks");
    let gt = dir.path().join("groundtruth");
    std::fs::create_dir_all(&gt).unwrap();
    for k in 1..=120 {
        std::fs::copy(
            masks.join(format!("bin{k:06}.png")),
            gt.join(format!("gt{k:06}.png")),
        )
        .unwrap();
    }
    let args = [
        "eval-masks",
        "--gt",
        gt.to_str().unwrap(),
        "--pred",
        masks.to_str().unwrap(),
        "--frames",
        "1..120",
        "--format",
        "csv",
    ];
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    for line in [
        "scoring frame 50/120",
        "scoring frame 100/120",
        "scoring frame 120/120",
    ] {
        assert!(
            err.lines().any(|l| l == line),
            "{line:?} missing in:\n{err}"
        );
    }
    let out = String::from_utf8(o.stdout.clone()).unwrap();
    assert!(!out.contains("scoring"), "{out}");
    let mut quiet_args = args.to_vec();
    quiet_args.push("-q");
    let q = run(&quiet_args);
    assert!(q.status.success(), "{}", stderr(&q));
    assert!(stderr(&q).is_empty(), "-q: {}", stderr(&q));
    assert_eq!(o.stdout, q.stdout, "the report is the same");
}

#[test]
fn bench_times_each_stage_beside_opencv_and_rejects_an_unknown_preset() {
    let clip = repo("assets/highway.mp4");
    let o = run(&[
        "bench",
        clip.to_str().unwrap(),
        "--frames",
        "150",
        "--preset",
        "default",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["frames"], 150);
    assert_eq!(r["end_to_end"]["frames"], 150);
    for stage in ["decode", "background", "morphology", "components"] {
        assert!(r["ms_per_frame"][stage].as_f64().unwrap() > 0.0, "{stage}");
    }
    let cv = &r["opencv_ms_per_frame"];
    assert!(cv["morphology"].as_f64().unwrap() > 0.0);
    assert!(cv["components"].as_f64().unwrap() > 0.0);
    // OpenCV's morphology and components find exactly our blobs on every frame.
    assert_eq!(cv["same_result"], true);
    let o = run(&["bench", clip.to_str().unwrap(), "--preset", "nonesuch"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("unknown preset"), "{}", stderr(&o));
}

/// An image folder says no frame rate: `--interval` in seconds then asks for `--fps` (exit
/// status non-zero, nothing half-written), works with `--fps`, and with a MOTChallenge
/// `seqinfo.ini` beside the folder; a frame rate that is no rate is refused.
#[test]
fn an_image_folder_takes_its_frame_rate_from_fps_or_seqinfo() {
    let tmp = tempfile::tempdir().unwrap();
    let seq = tmp.path().join("seq");
    let img = seq.join("img1");
    std::fs::create_dir_all(&img).unwrap();
    let mut src = trafficscope::video::open(&repo("assets/highway.mp4")).unwrap();
    for k in 1..=30 {
        let f = src.next_frame().unwrap().unwrap();
        let m = f.as_mat().unwrap();
        let p = img.join(format!("{k:06}.png"));
        assert!(
            opencv::imgcodecs::imwrite(p.to_str().unwrap(), &m, &opencv::core::Vector::new())
                .unwrap()
        );
    }
    let out = tmp.path().join("o");
    let track = |extra: &[&str]| {
        let mut args = vec![
            "track",
            img.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--interval",
            "1s",
            "-q",
        ];
        args.extend_from_slice(extra);
        run(&args)
    };
    // Rows of `objects` per interval: (first frame, last frame, start s).
    let intervals = || -> Vec<(String, String, String)> {
        std::fs::read_to_string(out.join("intervals.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .filter(|l| l.contains(",objects,"))
            .map(|l| {
                let c: Vec<&str> = l.split(',').collect();
                (c[1].into(), c[2].into(), c[3].into())
            })
            .collect()
    };
    let o = track(&[]);
    assert!(!o.status.success(), "no frame rate, yet it ran");
    assert!(stderr(&o).contains("--fps"), "{}", stderr(&o));
    assert!(!out.join("intervals.csv").exists());

    let o = track(&["--fps", "10"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = intervals();
    assert_eq!(
        rows.len(),
        3,
        "30 frames at 10 fps in 1 s intervals: {rows:?}"
    );
    assert_eq!(
        rows[1],
        ("11".into(), "20".into(), "1.000".into()),
        "{rows:?}"
    );

    std::fs::write(
        seq.join("seqinfo.ini"),
        "[Sequence]\nname=seq\nimDir=img1\nframeRate=5\nseqLength=30\nimWidth=320\nimHeight=240\nimExt=.png\n",
    )
    .unwrap();
    let o = run(&[
        "track",
        img.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--interval",
        "1s",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("5 fps from"), "{}", stderr(&o));
    let rows = intervals();
    assert_eq!(rows.len(), 6, "30 frames at 5 fps: {rows:?}");
    // --fps wins over seqinfo.ini.
    let o = track(&["--fps", "15"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(intervals().len(), 2);

    for bad in ["0", "-3", "nan", "5000"] {
        let o = track(&["--fps", bad]);
        assert!(!o.status.success(), "--fps {bad} was taken");
        assert!(
            stderr(&o).contains("fps") || stderr(&o).contains("frame rate"),
            "{bad}: {}",
            stderr(&o)
        );
    }
}
