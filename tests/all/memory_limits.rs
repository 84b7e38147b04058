//! Inputs that would ask for huge allocations (frame numbers up to u64::MAX, windows of
//! billions of frames, CVAT gaps worth tens of GB of interpolated boxes), run through the built
//! binary under a virtual-memory limit (`ulimit -v`): each must exit with the CLI's error code
//! 1 and a message naming the limit or the bad value, never a panic (exit 101) or an abort (a
//! signal, e.g. SIGABRT from a failed allocation). A normal small evaluation under the same
//! limit is the control: it shows the limit leaves room for the binary itself (it links OpenCV)
//! and so is not why the others fail.

use crate::common::run::Bounded;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use trafficscope::eval::MAX_WINDOW_FRAMES;

/// The address-space limit, in KiB (`ulimit -v`): 2 GB. The binary starts and scores a small
/// file well inside it; the inputs below would ask for tens to hundreds of GB without limits.
const LIMIT_KIB: u64 = 2_000_000;

/// `trafficscope ARGS` under `ulimit -v LIMIT_KIB`.
fn run_limited(args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {LIMIT_KIB} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_trafficscope"))
        .args(args)
        .env("OPENCV_LOG_LEVEL", "ERROR")
        // rayon's threads each reserve stack address space: keep the count fixed.
        .env("RAYON_NUM_THREADS", "2")
        .output_bounded()
        .unwrap()
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/eval/motmetrics")
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

/// "at most 1000000", the evaluation's window limit as its message prints it.
fn window_limit() -> String {
    format!("at most {MAX_WINDOW_FRAMES} are scored")
}

/// Exit code 1 (the CLI's error), not a signal, not a panic; stderr names every `words`.
fn assert_refused(out: &Output, words: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.signal(),
        None,
        "killed by a signal (an abort on allocation?): {err}"
    );
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for w in words {
        assert!(err.contains(w), "stderr does not name {w:?}: {err}");
    }
}

#[test]
fn a_small_eval_runs_under_the_limit() {
    // The control: the same limit, a normal evaluation, success and a report.
    let gt = fixtures().join("switches.gt.txt");
    let pred = fixtures().join("switches.pred.txt");
    let out = run_limited(&[
        "eval",
        "--gt",
        gt.to_str().unwrap(),
        "--pred",
        pred.to_str().unwrap(),
        "--format",
        "json",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{:?}: {err}", out.status);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["hota"]["hota"].as_f64().unwrap() > 0.0, "{v}");
}

#[test]
fn a_ground_truth_frame_of_4294967295_is_refused_within_the_limit() {
    // Two lines, frames 1 and 4294967295: the default window (the box range) would be 4.3e9
    // per-frame rows; this aborted with "memory allocation of 343597383600 bytes failed".
    let dir = tempfile::tempdir().unwrap();
    let gt = write(
        dir.path(),
        "gt.txt",
        "1,1,10,10,20,20,1,1,1\n4294967295,1,10,10,20,20,1,1,1\n",
    );
    let pred = write(dir.path(), "pred.txt", "1,1,10,10,20,20,1,-1,-1,-1\n");
    let out = run_limited(&["eval", "--gt", &gt, "--pred", &pred]);
    assert_refused(&out, &["4294967295", &window_limit()]);
}

#[test]
fn frames_up_to_u64_max_are_refused_within_the_limit() {
    // This was a panic (exit 101) on an overflow.
    let gt = fixtures().join("switches.gt.txt");
    let pred = fixtures().join("switches.pred.txt");
    let out = run_limited(&[
        "eval",
        "--gt",
        gt.to_str().unwrap(),
        "--pred",
        pred.to_str().unwrap(),
        "--frames",
        "1..18446744073709551615",
    ]);
    assert_refused(&out, &["18446744073709551615", &window_limit()]);
}

#[test]
fn a_window_of_four_billion_frames_on_a_one_line_file_is_refused_within_the_limit() {
    // This aborted on allocation.
    let dir = tempfile::tempdir().unwrap();
    let gt = write(dir.path(), "gt.txt", "1,1,10,10,20,20,1,1,1\n");
    let out = run_limited(&[
        "eval",
        "--gt",
        &gt,
        "--pred",
        &gt,
        "--frames",
        "1..4000000000",
    ]);
    assert_refused(&out, &["4000000000", &window_limit()]);
}

#[test]
fn a_window_at_the_limit_fits_the_budget_and_one_more_frame_is_refused() {
    // The limit is a memory budget only if a window right at it fits: each frame of the window
    // costs memory even without boxes (the limit was 10,000,000 frames, 5 GB: an abort here).
    let dir = tempfile::tempdir().unwrap();
    let gt = write(dir.path(), "gt.txt", "1,1,10,10,20,20,1,1,1\n");
    let at = format!("1..{MAX_WINDOW_FRAMES}");
    let out = run_limited(&[
        "eval", "--gt", &gt, "--pred", &gt, "--frames", &at, "--format", "json",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{:?}: {err}", out.status);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["window"]["frames"], MAX_WINDOW_FRAMES, "{err}");
    assert_eq!(v["clear"]["tp"], 1);
    let over = format!("1..{}", MAX_WINDOW_FRAMES + 1);
    let out = run_limited(&["eval", "--gt", &gt, "--pred", &gt, "--frames", &over]);
    assert_refused(&out, &[&over, &window_limit()]);
}

#[test]
fn a_small_cvat_file_asking_for_tens_of_gb_of_interpolation_is_refused_within_the_limit() {
    // 30 tracks of two keyframes 999,999 frames apart: each gap is within the per-gap limit,
    // together they ask for 30 million interpolated boxes (tens of GB with the evaluation's
    // per-frame rows) from a few kB of XML.
    let dir = tempfile::tempdir().unwrap();
    let bx = |f: u32| {
        format!("<box frame=\"{f}\" outside=\"0\" occluded=\"0\" keyframe=\"1\" xtl=\"1\" ytl=\"1\" xbr=\"5\" ybr=\"5\"/>")
    };
    let mut xml = String::from("<annotations><version>1.1</version>");
    for id in 0..30 {
        xml.push_str(&format!(
            "<track id=\"{id}\" label=\"car\">{}{}</track>",
            bx(0),
            bx(999_999)
        ));
    }
    xml.push_str("</annotations>");
    assert!(xml.len() < 8_000);
    let gt = write(dir.path(), "gt.xml", &xml);
    let pred = write(dir.path(), "pred.txt", "1,1,1,1,4,4,1,-1,-1,-1\n");
    let out = run_limited(&["eval", "--gt", &gt, "--pred", &pred]);
    assert_refused(
        &out,
        &[
            "interpolated boxes in all",
            "more than 10000000",
            "id=\"10\"",
        ],
    );
}
