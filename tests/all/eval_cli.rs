//! The `eval`, `eval-masks` and `convert` commands, run as the built binary.

use crate::common::run::Bounded;
use opencv::core::Vector;
use opencv::prelude::*;
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_trafficscope"));
    c.env("OPENCV_LOG_LEVEL", "ERROR");
    c
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/eval")
}

fn run(args: &[&str]) -> (bool, String, String) {
    let out = bin().args(args).output_bounded().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn eval_json_has_the_documented_keys_and_matches_the_library() {
    let gt = fixtures().join("motmetrics/switches.gt.txt");
    let pred = fixtures().join("motmetrics/switches.pred.txt");
    let (ok, out, err) = run(&[
        "eval",
        "--gt",
        gt.to_str().unwrap(),
        "--pred",
        pred.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // HOTA as {hota, deta, assa, loca}, each in [0, 1].
    let h = v["hota"].as_object().unwrap();
    assert_eq!(
        h.keys().map(String::as_str).collect::<Vec<_>>(),
        ["assa", "deta", "hota", "loca"]
    );
    assert!(
        h.values()
            .all(|x| (0.0..=1.0).contains(&x.as_f64().unwrap())),
        "{h:?}"
    );
    let want: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(fixtures().join("motmetrics/expected.json")).unwrap(),
    )
    .unwrap();
    let want = &want["fixtures"]["switches"];
    // The default window is the ground truth's box range; the predictions do not go beyond it here.
    for k in ["tp", "fp", "fn", "idsw"] {
        assert_eq!(v["clear"][k], want[k], "{k}");
    }
    assert!((v["clear"]["mota"].as_f64().unwrap() - want["mota"].as_f64().unwrap()).abs() < 1e-6);
    assert!(
        v["per_frame"].as_array().unwrap().len()
            == v["window"]["frames"].as_u64().unwrap() as usize
    );
    for k in ["A", "L", "tp"] {
        assert!(v["total"].get(k).is_some() && v["mean"].get(k).is_some());
    }
    // Counting accuracy: the distinct ids of each file in the window, with the error.
    let ids = |path: &std::path::Path| {
        let text = std::fs::read_to_string(path).unwrap();
        let set: std::collections::BTreeSet<&str> =
            text.lines().filter_map(|l| l.split(',').nth(1)).collect();
        set.len() as i64
    };
    let c = &v["counts"];
    let (g, p) = (ids(&gt), ids(&pred));
    assert_eq!(c["gt"]["total"].as_i64(), Some(g), "{c}");
    assert_eq!(c["pred"]["total"].as_i64(), Some(p), "{c}");
    assert_eq!(c["error"]["total"].as_i64(), Some(p - g), "{c}");
    for k in ["car", "bike", "pedestrian"] {
        assert!(
            c["gt"].get(k).is_some() && c["pred"].get(k).is_some() && c["error"].get(k).is_some()
        );
    }
    for fmt in ["md", "csv", "latex"] {
        let (ok, out, err) = run(&[
            "eval",
            "--gt",
            gt.to_str().unwrap(),
            "--pred",
            pred.to_str().unwrap(),
            "--format",
            fmt,
        ]);
        assert!(ok, "{err}");
        assert!(out.contains("Mean") || out.contains("mean"), "{fmt}: {out}");
        assert!(out.contains("MOTA"), "{fmt}");
        for k in ["HOTA", "DetA", "AssA", "LocA"] {
            assert!(out.contains(k), "{fmt}: {k}");
        }
    }
}

#[test]
fn bad_files_exit_non_zero_with_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.txt");
    std::fs::write(&bad, "1,1,10,20,30,60,1,1,1\n2,1,10,20,thirty,60,1,1,1\n").unwrap();
    let pred = fixtures().join("motmetrics/easy.pred.txt");
    let (ok, _, err) = run(&[
        "eval",
        "--gt",
        bad.to_str().unwrap(),
        "--pred",
        pred.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        err.contains("bad.txt:2") && err.contains("column 5 (width)") && err.contains("thirty"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // A JSON ground truth of a newer version.
    let j = dir.path().join("gt.json");
    std::fs::write(
        &j,
        r#"{"format": "trafficscope-ground-truth", "version": 9, "clip": {}, "objects": []}"#,
    )
    .unwrap();
    let (ok, _, err) = run(&[
        "eval",
        "--gt",
        j.to_str().unwrap(),
        "--pred",
        pred.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(err.contains("version 9 is newer"), "{err}");
    // A missing file.
    let (ok, _, err) = run(&[
        "eval",
        "--gt",
        "/nonexistent/gt.txt",
        "--pred",
        pred.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("/nonexistent/gt.txt"), "{err}");
    // A bad option value.
    let gt = fixtures().join("motmetrics/easy.gt.txt");
    let (ok, _, err) = run(&[
        "eval",
        "--gt",
        gt.to_str().unwrap(),
        "--pred",
        pred.to_str().unwrap(),
        "--frames",
        "9..2",
    ]);
    assert!(!ok && err.contains("frame"), "{err}");
}

#[test]
fn convert_mot_to_json_and_back() {
    let dir = tempfile::tempdir().unwrap();
    let src = fixtures().join("gt/mot16.txt");
    let j = dir.path().join("seq.json");
    let (ok, _, err) = run(&["convert", src.to_str().unwrap(), j.to_str().unwrap()]);
    assert!(!ok && err.contains("--clip"), "JSON needs the clip: {err}");
    let (ok, _, err) = run(&[
        "convert",
        src.to_str().unwrap(),
        j.to_str().unwrap(),
        "--clip-name",
        "seq.mp4",
        "--clip-frames",
        "3",
        "--clip-size",
        "640x480",
    ]);
    assert!(ok, "{err}");
    let back = dir.path().join("back.txt");
    let (ok, _, err) = run(&["convert", j.to_str().unwrap(), back.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert_eq!(
        std::fs::read_to_string(back).unwrap(),
        std::fs::read_to_string(src).unwrap()
    );
    let xml = dir.path().join("seq.xml");
    let (ok, _, err) = run(&["convert", j.to_str().unwrap(), xml.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(std::fs::read_to_string(xml)
        .unwrap()
        .contains("<source>seq.mp4</source>"));
}

fn write_png(path: &Path, w: i32, data: &[u8]) {
    let m = Mat::new_rows_cols_with_data(data.len() as i32 / w, w, data).unwrap();
    assert!(opencv::imgcodecs::imwrite(path.to_str().unwrap(), &m, &Vector::new()).unwrap());
}

/// A CDnet-layout folder: video/groundtruth/gt00000k.png, video/ROI.bmp, video/temporalROI.txt,
/// and masks/bin00000k.png. 4x2 images, frames 1–3, temporal ROI 2–3.
fn cdnet_layout(root: &Path) -> (PathBuf, PathBuf) {
    let gt = root.join("video/groundtruth");
    let masks = root.join("masks");
    std::fs::create_dir_all(&gt).unwrap();
    std::fs::create_dir_all(&masks).unwrap();
    std::fs::write(root.join("video/temporalROI.txt"), "2 3\n").unwrap();
    // ROI excludes the last column.
    write_png(
        &root.join("video/ROI.png"),
        4,
        &[255, 255, 255, 0, 255, 255, 255, 0],
    );
    std::fs::rename(root.join("video/ROI.png"), root.join("video/ROI.bmp")).unwrap();
    // Frame 1 would be all wrong, but it is outside the temporal ROI.
    write_png(&gt.join("gt000001.png"), 4, &[255; 8]);
    write_png(&masks.join("bin000001.png"), 4, &[0; 8]);
    // Frame 2:   gt 255 0 50 255 | 85 170 255 0     pred 255 255 255 255 | 255 255 0 255
    write_png(
        &gt.join("gt000002.png"),
        4,
        &[255, 0, 50, 255, 85, 170, 255, 0],
    );
    write_png(
        &masks.join("bin000002.png"),
        4,
        &[255, 255, 255, 255, 255, 255, 0, 255],
    );
    // Frame 3:   gt all 0 but one 255 in the corner;  pred nothing.
    write_png(&gt.join("gt000003.png"), 4, &[255, 0, 0, 0, 0, 0, 0, 0]);
    write_png(&masks.join("bin000003.png"), 4, &[0; 8]);
    (gt, masks)
}

#[test]
fn eval_masks_on_a_hand_made_pair() {
    let dir = tempfile::tempdir().unwrap();
    let (gt, masks) = cdnet_layout(dir.path());
    let (ok, out, err) = run(&[
        "eval-masks",
        "--gt",
        gt.to_str().unwrap(),
        "--pred",
        masks.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["window"]["first"], 2, "temporalROI.txt sets the frames");
    // Frame 2 inside the ROI (columns 0–2): (255,p) TP; (0,p) FP; (50,p) FP; 85 and 170 ignored;
    // (255, no) FN. Frame 3: (255, no) FN; five 0s not predicted: TN.
    let f2 = &v["per_frame"][0];
    assert_eq!(
        (
            f2["tp"].as_u64(),
            f2["fp"].as_u64(),
            f2["tn"].as_u64(),
            f2["fn"].as_u64()
        ),
        (Some(1), Some(2), Some(0), Some(1))
    );
    let t = &v["total"];
    assert_eq!(
        (
            t["tp"].as_u64(),
            t["fp"].as_u64(),
            t["tn"].as_u64(),
            t["fn"].as_u64()
        ),
        (Some(1), Some(2), Some(5), Some(2))
    );
    assert!((t["recall"].as_f64().unwrap() - 1.0 / 3.0).abs() < 1e-12);
    assert!((t["precision"].as_f64().unwrap() - 1.0 / 3.0).abs() < 1e-12);
    assert!((t["pwc"].as_f64().unwrap() - 40.0).abs() < 1e-12);
    assert!((t["f_measure"].as_f64().unwrap() - 1.0 / 3.0).abs() < 1e-12);
    // Without the ROI file (explicit frames 2..2): column 3 counts too: (255,p) TP, (0,p) FP.
    std::fs::remove_file(dir.path().join("video/ROI.bmp")).unwrap();
    let (ok, out, err) = run(&[
        "eval-masks",
        "--gt",
        gt.to_str().unwrap(),
        "--pred",
        masks.to_str().unwrap(),
        "--frames",
        "2..2",
        "--format",
        "json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        (v["total"]["tp"].as_u64(), v["total"]["fp"].as_u64()),
        (Some(2), Some(3))
    );
    // A missing mask is an error naming it.
    std::fs::remove_file(masks.join("bin000003.png")).unwrap();
    let (ok, _, err) = run(&[
        "eval-masks",
        "--gt",
        gt.to_str().unwrap(),
        "--pred",
        masks.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("bin000003.png"), "{err}");
}

#[test]
fn convert_cdnet_masks_to_boxes() {
    let dir = tempfile::tempdir().unwrap();
    let gt = dir.path().join("v/groundtruth");
    std::fs::create_dir_all(&gt).unwrap();
    // 8x4: a 3x2 blob of 255 (6 px) with a 170 border pixel, and a single 255 pixel.
    #[rustfmt::skip]
    let img = [
        0,   0,   0,   0, 0, 0, 0, 255,
        0, 255, 255, 255, 170, 0, 0, 0,
        0, 255, 255, 255, 0, 0, 0, 0,
        0,   0,   0,   0, 0, 0, 0, 0,
    ];
    write_png(&gt.join("gt000001.png"), 8, &img);
    write_png(&gt.join("gt000002.png"), 8, &img);
    let out = dir.path().join("gt.json");
    let (ok, _, err) = run(&[
        "convert",
        gt.to_str().unwrap(),
        out.to_str().unwrap(),
        "--min-area",
        "4",
        "--class",
        "car",
    ]);
    assert!(ok, "{err}");
    let g = trafficscope::ground_truth::json::read(&out).unwrap();
    assert_eq!(
        g.objects.len(),
        1,
        "one object across both frames; the 1-pixel component is dropped"
    );
    assert_eq!(g.objects[0].boxes.len(), 2);
    assert_eq!(
        g.objects[0].boxes[0].bbox,
        trafficscope::geometry::BBox::new(1.0, 1.0, 3.0, 2.0)
    );
    assert!(g.provenance.unwrap().contains("derived from CDnet"));
}

#[test]
fn huge_frame_numbers_and_windows_are_refused_not_allocated() {
    let d = tempfile::tempdir().unwrap();
    let one = d.path().join("one.txt");
    std::fs::write(&one, "1,1,10,10,20,20,1,-1,-1,-1\n").unwrap();
    let stray = d.path().join("stray.txt");
    std::fs::write(
        &stray,
        "1,1,10,10,20,20,1,-1,-1,-1\n4294967295,1,10,10,20,20,1,-1,-1,-1\n",
    )
    .unwrap();
    let (o, s) = (one.to_str().unwrap(), stray.to_str().unwrap());
    for args in [
        vec!["eval", "--gt", s, "--pred", s, "--class", "pedestrian"],
        vec![
            "eval",
            "--gt",
            o,
            "--pred",
            o,
            "--class",
            "pedestrian",
            "--frames",
            "1..18446744073709551615",
        ],
        vec![
            "eval",
            "--gt",
            o,
            "--pred",
            o,
            "--class",
            "pedestrian",
            "--frames",
            "1..4000000000",
        ],
    ] {
        let out = bin().args(&args).output_bounded().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        let limit = format!("at most {}", trafficscope::eval::MAX_WINDOW_FRAMES);
        assert!(err.contains(&limit), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // A window within the limit still scores (the frames without boxes are empty rows).
    let (ok, out, err) = run(&[
        "eval",
        "--gt",
        o,
        "--pred",
        o,
        "--class",
        "pedestrian",
        "--frames",
        "1..1000",
        "--format",
        "json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["window"]["frames"], 1000);
}
