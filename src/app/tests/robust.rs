//! Bad input through the app's open and ground-truth import paths: each leaves a message that
//! says what and where in the error banner, no panic, and the app usable (the current clip
//! stays open).

use super::support::{app_harness, step_until};
use crate::app::*;
use egui_kittest::Harness;
use std::path::PathBuf;

#[path = "../../../tests/common/bad_inputs.rs"]
mod bad_inputs;
use bad_inputs::*;

fn harness(source: Option<PathBuf>, frame_no: Option<usize>) -> Harness<'static, TrafficscopeApp> {
    app_harness(
        (900.0, 600.0),
        StartOptions {
            source: Some(source.unwrap_or_else(highway)),
            frame_no,
            ..Default::default()
        },
    )
}

#[track_caller]
fn error_of(app: &TrafficscopeApp, needles: &[&str]) {
    let e = app.error_text().unwrap_or_default();
    for n in needles {
        assert!(e.contains(n), "banner lacks {n:?}: {e:?}");
    }
}

#[test]
fn bad_clips_are_refused_with_a_message_and_the_open_clip_stays() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut h = harness(None, None);
    h.step();
    let cases: Vec<(PathBuf, Vec<&str>)> = vec![
        (d.join("missing.mp4"), vec!["missing.mp4", "no such file"]),
        (
            empty_file(d, "empty.mp4"),
            vec!["empty.mp4", "the file is empty"],
        ),
        (random_mp4(d), vec!["random.mp4", "not a video"]),
        (truncated_mp4(d), vec!["truncated.mp4", "damaged"]),
        (
            zero_frame_avi(d),
            vec!["zero.avi", "no frame that can be decoded"],
        ),
        (empty_folder(d), vec!["empty_folder", "holds no images"]),
        (
            corrupt_image_folder(d, 1),
            vec!["in000001.png", "not a readable image"],
        ),
        (
            over_limit_folder(d),
            vec!["in000001.png", "1x16385", "limit of 16384"],
        ),
    ];
    for (path, needles) in cases {
        h.state_mut().open(&path);
        h.step();
        let app = h.state();
        error_of(app, &needles);
        assert!(app
            .error_text()
            .as_deref()
            .unwrap()
            .starts_with("Cannot open the clip"));
        let clip = app.clip.as_ref().expect("the bundled clip is still open");
        assert_eq!(clip.info.file_name(), "highway.mp4");
    }
}

#[test]
fn a_truncated_video_opens_and_its_analysis_warns_where_decoding_stopped() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(Some(truncated_avi(dir.path(), 60)), None);
    step_until(&mut h, "the analysis", |a| {
        a.clip.as_ref().is_some_and(|c| c.store.finished) && a.error_text().is_some()
    });
    let app = h.state();
    let done = app.clip.as_ref().unwrap().store.frames_done();
    assert!((10..60).contains(&done), "{done} frames analysed");
    error_of(
        app,
        &["Warning:", &format!("decoding stopped after frame {done}")],
    );
    // The clip is the frames that decoded: the timeline ends there, a seek past it lands on
    // the last of them, and playing stops at it instead of waiting for a frame that never comes.
    let c = app.clip.as_ref().unwrap();
    assert_eq!((c.info.frame_count, c.time.frame_count), (done, done));
    h.state_mut().command(Command::Time(
        trafficscope::viewer::playback::TimeCommand::Seek(40),
    ));
    h.step();
    assert_eq!(h.state().clip.as_ref().unwrap().time.frame_idx, done - 1);
    h.state_mut().command(Command::Time(
        trafficscope::viewer::playback::TimeCommand::TogglePlay,
    ));
    step_until(&mut h, "the last frame on screen, playback stopped", |a| {
        let c = a.clip.as_ref().unwrap();
        c.is_current_shown() && !c.time.playing
    });
    let c = h.state().clip.as_ref().unwrap();
    assert_eq!(c.shown.as_ref().map(|(k, _)| *k), Some(done - 1));
    // A frame past the end asked for (End pressed before the truncation was known): its
    // decoding error does not replace the truncation warning.
    if let Some(c) = h.state_mut().clip.as_mut() {
        let _ = c.frames.get(done + 5, 0);
    }
    for _ in 0..100 {
        std::thread::sleep(std::time::Duration::from_millis(10));
        h.step();
    }
    error_of(
        h.state(),
        &["Warning:", &format!("decoding stopped after frame {done}")],
    );
}

#[test]
fn an_image_folder_with_a_bad_frame_is_analysed_up_to_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(Some(mixed_sizes_folder(dir.path())), None);
    step_until(&mut h, "the analysis", |a| {
        a.clip.as_ref().is_some_and(|c| c.store.finished) && a.error_text().is_some()
    });
    let app = h.state();
    assert_eq!(app.clip.as_ref().unwrap().store.frames_done(), 3);
    // The analysis's warning ("decoding stopped at frame 4: …") or the viewer's ("Cannot decode
    // frame 4: …"), whichever came last: both say what and where.
    error_of(app, &["frame 4", "in000004.png", "32x24", "64x48"]);
}

#[test]
fn a_start_frame_outside_the_clip_is_refused() {
    let mut h = harness(None, Some(800));
    h.step();
    error_of(h.state(), &["There is no frame 800", "1 to 700"]);
    assert_eq!(h.state().clip.as_ref().unwrap().time.frame_idx, 0);
    h.state_mut().command(Command::GoTo(701));
    h.step();
    error_of(h.state(), &["There is no frame 701"]);
}

#[test]
fn bad_ground_truth_is_refused_on_import_with_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut h = harness(None, None);
    h.step();
    let hw = |objects: &str| gt_json("highway.mp4", 700, 320, 240, objects);
    let one = gt_object(1, 5, "1", "2", "3", "4");
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        ("missing.json", String::new(), vec!["missing.json"]),
        ("empty.json", String::new(), vec!["empty.json:1", "empty"]),
        (
            "broken.json",
            hw(&one).replace("\"boxes\": [", "\"boxes\": [[,"),
            vec!["broken.json:6"],
        ),
        (
            "type.json",
            hw(&gt_object(1, 5, "1", "2", "3", "\"tall\"")),
            vec!["type.json:7", "field \"h\""],
        ),
        (
            "nan.txt",
            "1,1,nan,10,20,20,1,3,1\n".into(),
            vec!["nan.txt:1", "column 3 (left)", "not a finite number"],
        ),
        (
            "negative.json",
            hw(&gt_object(1, 5, "1", "2", "3", "-4")),
            vec!["negative.json:", "negative width or height"],
        ),
        (
            "zero.txt",
            "1,1,10,10,0,20,1,3,1\n".into(),
            vec!["zero.txt:1", "zero width"],
        ),
        (
            "dup.txt",
            "3,7,10,10,20,20,1,3,1\n3,7,40,10,20,20,1,3,1\n".into(),
            vec!["dup.txt:2", "id 7 already has a box in frame 3"],
        ),
        (
            "beyond.json",
            hw(&gt_object(1, 701, "1", "2", "3", "4")),
            vec!["beyond.json", "frame 701 is beyond the clip"],
        ),
        (
            "beyond.txt",
            "701,1,10,10,20,20,1,3,1\n".into(),
            vec!["beyond.txt", "another clip", "frame 701"],
        ),
        (
            "other.json",
            gt_json("vtest.avi", 795, 768, 576, &one),
            vec!["other.json", "another clip", "vtest.avi"],
        ),
        (
            "size.json",
            gt_json("highway.mp4", 700, 640, 480, &one),
            vec!["size.json", "another clip", "640x480"],
        ),
    ];
    for (name, text, needles) in cases {
        let p = d.join(name);
        if name != "missing.json" {
            std::fs::write(&p, text).unwrap();
        }
        h.state_mut().load_ground_truth(&p);
        h.step();
        let app = h.state();
        error_of(app, &needles);
        let clip = app.clip.as_ref().expect("the clip stays open");
        assert!(
            clip.ground_truth_path.as_deref() != Some(p.as_path()),
            "{name} was not loaded"
        );
        h.state_mut().notices.dismiss_all();
    }
    // A good file still loads afterwards.
    let good = d.join("good.json");
    std::fs::write(&good, hw(&one)).unwrap();
    h.state_mut().load_ground_truth(&good);
    assert_eq!(h.state().error_text(), None);
    assert_eq!(
        h.state()
            .clip
            .as_ref()
            .unwrap()
            .ground_truth_path
            .as_deref(),
        Some(good.as_path())
    );
}

#[test]
fn a_damaged_label_file_says_so_and_names_its_backup() {
    use trafficscope::ground_truth::{json, store};
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("highway.json");
    let hw = |objects: &str| gt_json("highway.mp4", 700, 320, 240, objects);
    let v1 = json::parse(&p, &hw(&gt_object(1, 5, "1", "2", "3", "4"))).unwrap();
    let v2 = json::parse(&p, &hw(&gt_object(2, 6, "1", "2", "3", "4"))).unwrap();
    store::save(&p, &v1).unwrap();
    store::save(&p, &v2).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    std::fs::write(&p, &text[..text.len() - 20]).unwrap();
    let mut h = harness(None, None);
    h.step();
    h.state_mut().load_ground_truth(&p);
    error_of(
        h.state(),
        &[
            "highway.json:",
            "damaged",
            "highway.json.bak",
            "reads correctly",
        ],
    );
    // Restoring the backup makes it load.
    store::restore_backup(&p).unwrap();
    h.state_mut().notices.dismiss_all();
    h.state_mut().load_ground_truth(&p);
    assert_eq!(h.state().error_text(), None);
    assert_eq!(
        h.state().clip.as_ref().unwrap().ground_truth.as_ref(),
        Some(&v1)
    );
}
