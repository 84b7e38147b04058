//! Bad input through the CLI (the built binary, in temporary folders): every case fails with a
//! message that says what and where, a non-zero exit and no panic. And determinism: the same
//! clip and parameters give byte-identical outputs, masks included, across runs and thread
//! counts.

use crate::common::bad_inputs::*;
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

fn run(args: &[&str]) -> Output {
    bin().args(args).output_bounded().expect("the binary runs")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Fails unless the run exited with `code`, said every needle, and did not panic.
#[track_caller]
fn check_code(o: &Output, code: i32, needles: &[&str]) -> String {
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(code), "exit status; stderr: {e}");
    assert!(!e.contains("panicked"), "{e}");
    for n in needles {
        assert!(e.contains(n), "message lacks {n:?}: {e}");
    }
    e
}

#[track_caller]
fn check(o: &Output, needles: &[&str]) -> String {
    check_code(o, 1, needles)
}

fn track(source: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["track", s(source), "--out", s(out), "-q"];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn bad_video_sources_are_refused_with_what_and_where() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("out");
    check(
        &track(Path::new("/no/such/clip.mp4"), &out, &[]),
        &["/no/such/clip.mp4", "no such file"],
    );
    check(
        &track(&empty_file(d, "empty.mp4"), &out, &[]),
        &["empty.mp4", "the file is empty"],
    );
    check(
        &track(&random_mp4(d), &out, &[]),
        &["random.mp4", "not a video"],
    );
    check(
        &track(&truncated_mp4(d), &out, &[]),
        &["truncated.mp4", "damaged"],
    );
    check(
        &track(&zero_frame_avi(d), &out, &[]),
        &["zero.avi", "no frame that can be decoded"],
    );
    check(
        &track(&empty_folder(d), &out, &[]),
        &["empty_folder", "holds no images"],
    );
    check(
        &track(&corrupt_image_folder(d, 1), &out, &[]),
        &["in000001.png", "not a readable image"],
    );
    check(
        &track(&over_limit_folder(d), &out, &[]),
        &["in000001.png", "1x16385", "limit of 16384"],
    );
    assert!(
        !out.join("tracks.txt").exists(),
        "nothing is written for a source that cannot be read"
    );
}

#[test]
fn a_truncated_video_is_processed_up_to_where_decoding_stops() {
    let dir = tempfile::tempdir().unwrap();
    let clip = truncated_avi(dir.path(), 60);
    let out = dir.path().join("out");
    let o = track(&clip, &out, &[]);
    let e = check_code(
        &o,
        2,
        &[
            "warning:",
            "decoding stopped",
            "only the frames that decoded",
        ],
    );
    let counts: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("counts.json")).unwrap()).unwrap();
    let frames = counts["frames"].as_u64().unwrap();
    assert!(
        (10..60).contains(&frames),
        "part of the clip decoded: {frames}; {e}"
    );
    assert!(
        e.contains(&format!("after frame {frames}")),
        "the warning names the frame where decoding stopped ({frames}): {e}"
    );
    assert!(out.join("tracks.txt").exists());
}

#[test]
fn a_bad_image_in_the_middle_of_a_folder_stops_there_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let e = check_code(
        &track(&mixed_sizes_folder(dir.path()), &out, &[]),
        2,
        &[
            "decoding stopped at frame 4",
            "32x24",
            "64x48",
            "in000004.png",
        ],
    );
    let counts: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("counts.json")).unwrap()).unwrap();
    assert_eq!(counts["frames"], 3, "{e}");
    check_code(
        &track(&corrupt_image_folder(dir.path(), 3), &out, &[]),
        2,
        &[
            "decoding stopped at frame 3",
            "in000003.png",
            "not a readable image",
        ],
    );
}

#[test]
fn bad_parameter_files_name_the_file_key_and_range() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for (name, text, needles) in [
        (
            "malformed.json",
            "{\"c\": 2.1,\n \"alpha\" 0.1}",
            vec!["malformed.json", "line 2"],
        ),
        (
            "unknown.json",
            r#"{"colour": 1}"#,
            vec!["unknown.json", "unknown parameter `colour`"],
        ),
        (
            "type.json",
            r#"{"merge_split": "yes"}"#,
            vec!["type.json", "merge_split", "true or false"],
        ),
        (
            "range.json",
            r#"{"alpha": 1.5}"#,
            vec!["range.json", "`alpha`", "1.5", "[0, 1]"],
        ),
        ("empty.json", "", vec!["empty.json", "not valid JSON"]),
    ] {
        let p = text_file(dir.path(), name, text);
        check(&track(&highway(), &out, &["--params", s(&p)]), &needles);
    }
}

const PRED: &str = "1,1,10,10,20,20,1,3,-1,-1\n2,1,11,10,20,20,1,3,-1,-1\n";

fn eval(gt: &Path, pred: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["eval", "--gt", s(gt), "--pred", s(pred)];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn bad_ground_truth_names_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let pred = text_file(d, "pred.txt", PRED);
    let hw = |objects: &str| gt_json("highway.mp4", 700, 320, 240, objects);
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        ("missing.json", String::new(), vec!["missing.json"]),
        ("empty.txt", String::new(), vec!["empty.txt:1", "the file is empty"]),
        (
            "broken.json",
            hw(&gt_object(1, 5, "1", "2", "3", "4")).replace("\"boxes\": [", "\"boxes\": [[,"),
            vec!["broken.json:6", "column"],
        ),
        (
            "type.json",
            hw(&gt_object(1, 5, "1", "2", "\"wide\"", "4")),
            vec!["type.json:7", "field \"w\"", "wide"],
        ),
        (
            "nan.json",
            hw(&gt_object(1, 5, "NaN", "2", "3", "4")),
            vec!["nan.json:7", "field \"x\""],
        ),
        (
            "negative.json",
            hw(&gt_object(1, 5, "1", "2", "-3", "4")),
            vec!["negative.json:", "object 1, frame 5", "negative width"],
        ),
        (
            "zero.json",
            hw(&gt_object(1, 5, "1", "2", "3", "0")),
            vec!["zero.json:", "object 1, frame 5", "zero width or height"],
        ),
        (
            "dup.json",
            hw(&format!(
                "{},\n{}",
                gt_object(1, 5, "1", "2", "3", "4"),
                gt_object(1, 6, "1", "2", "3", "4")
            )),
            vec!["dup.json", "object id 1 is used twice"],
        ),
        (
            "beyond.json",
            hw(&gt_object(1, 800, "1", "2", "3", "4")),
            vec!["beyond.json", "object 1", "frame 800 is beyond the clip highway.mp4 (700 frames)"],
        ),
        (
            "bad.txt",
            "1,1,10,10,20,20,1,3,1\n2,1,abc,10,20,20,1,3,1\n".into(),
            vec!["bad.txt:2", "column 3 (left)", "'abc' is not a number"],
        ),
        (
            "nan.txt",
            "1,1,10,10,20,20,1,3,1\n2,1,10,nan,20,20,1,3,1\n".into(),
            vec!["nan.txt:2", "column 4 (top)", "not a finite number"],
        ),
        (
            "neg.txt",
            "1,1,10,10,-20,20,1,3,1\n".into(),
            vec!["neg.txt:1", "column 5 (width)", "negative"],
        ),
        (
            "zero.txt",
            "1,1,10,10,20,20,1,3,1\n1,2,10,10,20,0,1,3,1\n".into(),
            vec!["zero.txt:2", "column 6 (height)", "zero height"],
        ),
        (
            "dup.txt",
            "1,1,10,10,20,20,1,3,1\n1,1,30,10,20,20,1,3,1\n".into(),
            vec!["dup.txt:2", "id 1 already has a box in frame 1 (line 1)"],
        ),
        (
            "bad.xml",
            "<annotations>\n<version>1.1</version>\n<track id=\"0\" label=\"car\">\n<box frame=\"0\" outside=\"0\" occluded=\"0\" keyframe=\"1\" xtl=\"a\" ytl=\"1\" xbr=\"5\" ybr=\"5\"/>\n</track>\n</annotations>\n".into(),
            vec!["bad.xml:4", "xtl"],
        ),
    ];
    for (name, text, needles) in cases {
        let p = d.join(name);
        if name != "missing.json" {
            std::fs::write(&p, text).unwrap();
        }
        check(&eval(&p, &pred, &[]), &needles);
    }
}

#[test]
fn ground_truth_for_another_clip_is_refused_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let pred = text_file(d, "pred.txt", PRED);
    let obj = gt_object(1, 1, "10", "10", "20", "20");
    let hw = highway();
    let clip = ["--clip", s(&hw)];
    // Another clip's name, frame count or size.
    for (name, gt, what) in [
        (
            "name.json",
            gt_json("other.mp4", 700, 320, 240, &obj),
            "other.mp4",
        ),
        (
            "frames.json",
            gt_json("highway.mp4", 900, 320, 240, &obj),
            "900 frames",
        ),
        (
            "size.json",
            gt_json("highway.mp4", 700, 640, 480, &obj),
            "640x480",
        ),
    ] {
        let p = text_file(d, name, &gt);
        check(
            &eval(&p, &pred, &clip),
            &[
                name,
                "does not fit the clip",
                "different clips",
                what,
                "--force",
            ],
        );
        let o = eval(&p, &pred, &["--clip", s(&hw), "--force"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // MOT text names no clip: its frames beyond the clip's end give it away.
    let p = text_file(
        d,
        "beyond.txt",
        "1,1,10,10,20,20,1,3,1\n800,1,10,10,20,20,1,3,1\n",
    );
    check(
        &eval(&p, &pred, &clip),
        &[
            "beyond.txt",
            "frame 800, beyond the end of the clip highway.mp4 (700 frames)",
        ],
    );
    // The right clip passes.
    let p = text_file(
        d,
        "right.json",
        &gt_json("highway.mp4", 700, 320, 240, &obj),
    );
    let o = eval(&p, &pred, &clip);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Predictions whose counts.json names another clip.
    let other = d.join("other");
    std::fs::create_dir_all(&other).unwrap();
    let pred2 = text_file(&other, "tracks.txt", PRED);
    text_file(&other, "counts.json", r#"{"source": "/x/vtest.avi"}"#);
    check(
        &eval(&p, &pred2, &[]),
        &["vtest.avi", "highway.mp4", "--force"],
    );
    assert!(eval(&p, &pred2, &["--force"]).status.success());
}

#[test]
fn a_frame_window_outside_the_clip_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let pred = text_file(d, "pred.txt", PRED);
    let gt = text_file(
        d,
        "gt.json",
        &gt_json(
            "highway.mp4",
            700,
            320,
            240,
            &gt_object(1, 1, "10", "10", "20", "20"),
        ),
    );
    check(
        &eval(&gt, &pred, &["--frames", "650..800"]),
        &[
            "frame window 650..800 is outside the clip highway.mp4",
            "1..700",
        ],
    );
    check(
        &eval(&gt, &pred, &["--frames", "0..5"]),
        &["--frames", "1-based"],
    );
    check(&eval(&gt, &pred, &["--frames", "9..5"]), &["9..5"]);
    check(
        &eval(&gt, &pred, &["--frames", "x"]),
        &["'x' is not a frame number"],
    );
}

/// Every file `track` writes, by relative path.
fn outputs(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files = vec![
        (
            PathBuf::from("tracks.txt"),
            std::fs::read(dir.join("tracks.txt")).unwrap(),
        ),
        (
            PathBuf::from("counts.json"),
            std::fs::read(dir.join("counts.json")).unwrap(),
        ),
    ];
    let mut masks: Vec<_> = std::fs::read_dir(dir.join("masks"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    masks.sort();
    for m in masks {
        let rel = m.strip_prefix(dir).unwrap().to_path_buf();
        files.push((rel, std::fs::read(&m).unwrap()));
    }
    files
}

#[test]
fn same_clip_and_params_give_byte_identical_tracks_counts_and_masks() {
    let dir = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for (i, threads) in ["1", "2", "2", "1"].iter().enumerate() {
        let out = dir.path().join(format!("r{i}"));
        let o = bin()
            .env("RAYON_NUM_THREADS", threads)
            .args(["track", s(&highway()), "--out", s(&out), "--masks"])
            .args(["--max-frames", "180", "-q"])
            .output_bounded()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        runs.push(outputs(&out));
    }
    let first = &runs[0];
    assert_eq!(first.len(), 2 + 180, "tracks, counts and 180 masks");
    assert!(
        first[0].1.len() > 1000,
        "the run tracked objects: {} bytes of tracks",
        first[0].1.len()
    );
    for (i, r) in runs.iter().enumerate().skip(1) {
        assert_eq!(r.len(), first.len());
        for ((pa, a), (pb, b)) in first.iter().zip(r) {
            assert_eq!(pa, pb);
            assert!(a == b, "run {i}: {} differs", pa.display());
        }
    }
}
