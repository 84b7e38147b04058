//! The review queue over a real batch: `trafficscope batch` (the CLI's own function) run over a
//! manifest of two short image folders cut from the bundled clip — one with ground truth cut
//! from the bundled ground truth, one with counting lines — and a corrupt file, then the app
//! opened on its output folder: the queue lists the clips with their status, Page Down / Page
//! Up open the next / previous clip with its results, ground truth and lines, a failed clip is
//! shown failed and skipped (or opened, with a message), a clip whose source is gone is a
//! message, a folder that is no batch's is a message.

use super::support::{app_harness, clip, step_until};
use crate::app::command::QueueCmd;
use crate::app::*;
use crate::cli::batch::{run, BatchArgs};
use egui::Key;
use egui_kittest::kittest::Queryable;
use opencv::prelude::*;
use std::path::{Path, PathBuf};

/// Frames `first..first+n` (1-based) of the bundled clip as `dir/in000001.png …`.
fn cut(dir: &Path, first: usize, n: usize) {
    std::fs::create_dir_all(dir).unwrap();
    let path = super::support::bundled();
    let mut cap = opencv::videoio::VideoCapture::from_file(
        path.to_str().unwrap(),
        opencv::videoio::CAP_FFMPEG,
    )
    .unwrap();
    let mut m = opencv::core::Mat::default();
    for k in 1..first + n {
        assert!(cap.read(&mut m).unwrap());
        if k >= first {
            let f = dir.join(format!("in{:06}.png", k - first + 1));
            let v = opencv::core::Vector::new();
            assert!(opencv::imgcodecs::imwrite(f.to_str().unwrap(), &m, &v).unwrap());
        }
    }
}

/// The bundled ground truth of frames `first..first+n`, renumbered from 1, as MOT16 text.
fn cut_ground_truth(path: &Path, first: usize, n: usize) {
    let gt_file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ground_truth/highway.json");
    let mut gt = trafficscope::ground_truth::json::read(&gt_file).unwrap();
    for o in &mut gt.objects {
        o.boxes.retain(|b| b.frame >= first && b.frame < first + n);
        for b in &mut o.boxes {
            b.frame -= first - 1;
        }
    }
    gt.objects.retain(|o| !o.boxes.is_empty());
    (gt.clip, gt.annotated) = (None, None);
    assert!(gt.objects.len() > 2, "cars in those frames");
    std::fs::write(path, trafficscope::ground_truth::mot::to_mot16(&gt)).unwrap();
}

/// A batch of three clips: `north` (lines), `south` (ground truth), `zbroken` (corrupt).
fn make_batch(dir: &Path) -> PathBuf {
    cut(&dir.join("north"), 1, 40);
    cut(&dir.join("south"), 470, 40);
    cut_ground_truth(&dir.join("south-gt.txt"), 470, 40);
    std::fs::write(dir.join("zbroken.mp4"), [7u8; 4096]).unwrap();
    std::fs::write(
        dir.join("lines.json"),
        r#"{"lines": [{"name": "mid", "a": [0, 120], "b": [320, 120]}]}"#,
    )
    .unwrap();
    let manifest = dir.join("clips.csv");
    std::fs::write(
        &manifest,
        "clip,gt,lines\nnorth,,lines.json\nsouth,south-gt.txt,\nzbroken.mp4,,\n",
    )
    .unwrap();
    let out = dir.join("out");
    let args = BatchArgs {
        input: manifest,
        out: out.clone(),
        shard: None,
        force: false,
        summary_only: false,
        params: None,
        preset: Some("paper".into()),
        roi: None,
        lines_file: None,
        masks: false,
        max_frames: None,
        format: "mot".into(),
        per_class: false,
        interval: None,
        quiet: true,
    };
    run(args).expect("the batch runs");
    out
}

fn on_screen(h: &egui_kittest::Harness<'static, TrafficscopeApp>) -> Option<PathBuf> {
    h.state().clip.as_ref().map(|c| c.path.clone())
}

#[test]
fn a_batch_opens_as_a_review_queue_clip_by_clip() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().canonicalize().unwrap();
    let out = make_batch(&d);
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(
        summary.contains("zbroken,") && summary.contains(",failed,"),
        "{summary}"
    );
    let mut h = app_harness(
        (1280.0, 800.0),
        StartOptions {
            batch: Some(out.clone()),
            ..Default::default()
        },
    );
    h.run_steps(3);
    // The queue lists the clips, the failed one shown failed.
    for name in ["north", "south", "zbroken"] {
        h.get_by_label(name);
    }
    h.get_by_label("failed");
    h.get_by_label_contains("3 clips: 2 done, 1 failed");
    // Each clip's status as the count says it: "done" (run now, or kept up to date).
    assert_eq!(h.query_all_by_label("done").count(), 2);
    assert!(h.query_by_label("ok").is_none());
    use trafficscope::experiment::batch::summary::Status;
    for (s, name) in [
        (Status::Ok, "done"),
        (Status::Skipped, "done"),
        (Status::Failed, "failed"),
        (Status::Pending, "pending"),
    ] {
        assert_eq!(crate::app::queue::status_name(s), name);
    }
    // The first clip is open with the batch's results and lines, and the parameters it was
    // run with.
    assert_eq!(on_screen(&h), Some(d.join("north")));
    assert_eq!(h.state().queue.current, Some(0));
    let c = clip(&h);
    let results = c
        .foreign
        .as_ref()
        .expect("the batch's results are under review");
    assert_eq!(results.path, out.join("north/tracks.txt"));
    assert!(results.predictions.last_frame().unwrap_or(0) <= 40);
    assert_eq!(c.params, trafficscope::Params::paper());
    assert!(
        c.params_origin.contains("the batch's"),
        "{}",
        c.params_origin
    );
    let lines: Vec<&str> = h
        .state()
        .lines
        .lines
        .iter()
        .map(|l| l.name.as_str())
        .collect();
    assert_eq!(lines, ["mid"]);
    assert!(
        h.state().error_text().is_none(),
        "{:?}",
        h.state().error_text()
    );

    // Page Down: the next clip, with its results and its ground truth.
    h.key_press(Key::PageDown);
    h.run_steps(2);
    assert_eq!(on_screen(&h), Some(d.join("south")));
    assert_eq!(h.state().queue.current, Some(1));
    let c = clip(&h);
    assert_eq!(
        c.foreign.as_ref().map(|f| f.path.clone()),
        Some(out.join("south/tracks.txt"))
    );
    assert_eq!(c.ground_truth_path, Some(d.join("south-gt.txt")));
    assert!(c.ground_truth.as_ref().is_some_and(|g| g.objects.len() > 2));
    assert!(
        h.state().lines.lines.is_empty(),
        "no lines of the clip before"
    );
    assert!(
        h.state().error_text().is_none(),
        "{:?}",
        h.state().error_text()
    );
    // Its row shows its score, as the summary has it.
    let scores = h
        .state()
        .queue
        .clip(1)
        .and_then(|c| c.result.as_ref()?.scores);
    let mota = scores.and_then(|s| s.mota).expect("south was scored");
    assert!(summary.contains(&format!("{mota:.4}")), "{summary}");
    h.get_by_label(&format!("{mota:.3}"));
    // The evaluation window scores the batch's results as the batch did.
    h.key_press(Key::E);
    h.run_steps(3);
    h.get_by_label_contains("Scoring the results");
    let r = super::support::report(h.state_mut())
        .cloned()
        .unwrap()
        .unwrap();
    assert!(
        (r.clear.mota - mota).abs() < 1e-9,
        "{} vs {mota}",
        r.clear.mota
    );
    h.key_press(Key::E);

    // Page Down again: the failed clip is skipped, so this is the last one.
    h.key_press(Key::PageDown);
    h.run_steps(2);
    assert_eq!(h.state().queue.current, Some(1));
    assert!(h
        .state()
        .notice_text()
        .as_deref()
        .unwrap_or("")
        .contains("No clip after"));
    // Unskipped, it opens: it fails to open, with a message, no clip shown.
    h.get_by_label("Skip failed clips").click();
    h.run_steps(2);
    assert!(!h.state().queue.skip_failed);
    h.key_press(Key::PageDown);
    h.run_steps(2);
    assert_eq!(h.state().queue.current, Some(2));
    let e = h.state().error_text().unwrap_or_default();
    assert!(e.contains("zbroken failed in the batch"), "{e}");
    assert!(h.state().clip.is_none());
    h.get_by_label_contains("Failed: ");
    // Page Up: back to the clip before it; a click on a row opens that clip.
    h.key_press(Key::PageUp);
    h.run_steps(2);
    assert_eq!(on_screen(&h), Some(d.join("south")));
    h.get_by_label("north").click();
    h.run_steps(2);
    assert_eq!(on_screen(&h), Some(d.join("north")));
    assert_eq!(h.state().queue.current, Some(0));

    // A clip whose source is gone: a message, no panic, no clip shown.
    std::fs::rename(d.join("south"), d.join("south-moved")).unwrap();
    h.get_by_label("south").click();
    h.run_steps(2);
    let e = h.state().error_text().unwrap_or_default();
    assert!(e.contains("The source of south is missing"), "{e}");
    assert!(h.state().clip.is_none());
    h.get_by_label("The source is missing.");

    // A folder that is no batch's output: a message; the queue stays.
    h.state_mut()
        .command(Command::Queue(QueueCmd::OpenBatch(d.join("north"))));
    h.run_steps(2);
    let e = h.state().error_text().unwrap_or_default();
    assert!(e.contains("is not a batch's results"), "{e}");
    assert!(h.state().queue.review.is_some());
    step_until(&mut h, "the last analysis to end", |a| {
        a.clip.as_ref().is_none_or(|c| c.store.finished)
    });
}
