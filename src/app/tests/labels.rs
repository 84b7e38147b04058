//! egui_kittest scenarios of label mode and the evaluation panel: each drives the real app on
//! the bundled clip with pointer and key events and asserts on the resulting ground truth, the
//! label file on disk, or the exported table.

use super::support::{analysed, app_harness, bundled, clip, editor, editor_mut, step_until};
use crate::app::eval_panel::IssueKind;
use crate::app::labels::{LabelCmd, Resolution};
use crate::app::*;
use egui::{Key, Modifiers, Pos2};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use trafficscope::geometry::BBox;
use trafficscope::ground_truth::{store, BoxKind, Label};

fn harness(label_file: PathBuf, frame: usize) -> Harness<'static, TrafficscopeApp> {
    app_harness(
        (1200.0, 800.0),
        StartOptions {
            source: Some(bundled()),
            label_file: Some(label_file),
            label_mode: true,
            frame_no: Some(frame),
            ..Default::default()
        },
    )
}

/// The frame asked for on screen, and one more step (its label overlays drawn).
fn shown(h: &mut Harness<'static, TrafficscopeApp>) {
    super::support::shown(h);
    h.step();
}

fn saved(h: &mut Harness<'static, TrafficscopeApp>) {
    step_until(h, "the autosave", |a| {
        a.clip
            .as_ref()
            .and_then(|c| c.labels.as_ref())
            .is_some_and(|l| l.is_saved())
    });
}

/// Screen position of an image pixel.
fn at(h: &Harness<'static, TrafficscopeApp>, x: f32, y: f32) -> Pos2 {
    let r = clip(h).image_rect.expect("the frame is drawn");
    let s = r.width() / clip(h).info.width as f32;
    r.min + egui::Vec2::new(x * s, y * s)
}

/// A primary-button drag from one image point to another, in a few moves.
fn drag(h: &mut Harness<'static, TrafficscopeApp>, from: (f32, f32), to: (f32, f32), shift: bool) {
    let a = at(h, from.0, from.1);
    let b = at(h, to.0, to.1);
    if shift {
        h.event(egui::Event::ModifiersChanged(Modifiers::SHIFT));
    }
    h.hover_at(a);
    h.step();
    h.drag_at(a);
    h.step();
    for k in 1..=4 {
        h.hover_at(a + (b - a) * (k as f32 / 4.0));
        h.step();
    }
    h.drop_at(b);
    h.step();
    if shift {
        h.event(egui::Event::ModifiersChanged(Modifiers::NONE));
    }
    h.step();
}

fn near(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1.0
}

#[test]
fn label_a_box_move_resize_change_its_class_undo_redo_and_find_it_saved() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("highway.json");
    let mut h = harness(file.clone(), 100);
    shown(&mut h);
    let before = editor(&h).objects().count();
    // Draw: a new object in frame 100 with the current class (car).
    drag(&mut h, (40.0, 60.0), (80.0, 100.0), false);
    let id = h
        .state()
        .labelling
        .selected
        .expect("the new box is selected");
    let o = editor(&h).object(id).unwrap();
    assert_eq!(editor(&h).objects().count(), before + 1);
    assert_eq!(o.label, Label::Car);
    let b = o.box_at(100).unwrap().bbox;
    assert!(
        near(b.x, 40.0) && near(b.y, 60.0) && near(b.w, 40.0) && near(b.h, 40.0),
        "{b:?}"
    );
    // Move it by dragging its inside, resize it by its bottom-right handle.
    drag(&mut h, (60.0, 80.0), (70.0, 85.0), false);
    let b = editor(&h).object(id).unwrap().box_at(100).unwrap().bbox;
    assert!(
        near(b.x, 50.0) && near(b.y, 65.0) && near(b.w, 40.0),
        "{b:?}"
    );
    drag(&mut h, (90.0, 105.0), (100.0, 125.0), false);
    let b = editor(&h).object(id).unwrap().box_at(100).unwrap().bbox;
    assert!(
        near(b.x, 50.0) && near(b.w, 50.0) && near(b.h, 60.0),
        "{b:?}"
    );
    // Class by key.
    h.key_press(Key::Num3);
    h.run_steps(2);
    assert_eq!(editor(&h).object(id).unwrap().label, Label::Pedestrian);
    // Undo twice: the class, then the resize (one step for the whole drag).
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert_eq!(editor(&h).object(id).unwrap().label, Label::Car);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    let b = editor(&h).object(id).unwrap().box_at(100).unwrap().bbox;
    assert!(near(b.w, 40.0) && near(b.h, 40.0), "{b:?}");
    // Redo both, two presses reaching one frame (a slow frame, quick taps): each counts.
    let redo = egui::Event::Key {
        key: Key::Z,
        physical_key: None,
        pressed: true,
        repeat: false,
        modifiers: Modifiers::COMMAND | Modifiers::SHIFT,
    };
    h.input_mut().events.extend([redo.clone(), redo]);
    h.run_steps(2);
    let o = editor(&h).object(id).unwrap().clone();
    assert_eq!(o.label, Label::Pedestrian);
    assert!(near(o.box_at(100).unwrap().bbox.h, 60.0));
    // Saved by itself, atomically, to the label file.
    saved(&mut h);
    let on_disk = store::load(&file).unwrap().ground_truth;
    assert_eq!(on_disk.objects.iter().find(|x| x.id == id), Some(&o));
    // Delete the box: the object goes (it had one box), and that is saved too.
    h.key_press(Key::Delete);
    h.run_steps(2);
    assert!(editor(&h).object(id).is_none());
    saved(&mut h);
    let on_disk = store::load(&file).unwrap().ground_truth;
    assert!(on_disk.objects.iter().all(|x| x.id != id));
    // The version before is the backup.
    let bak = store::load_backup(&file).unwrap().ground_truth;
    assert_eq!(bak.objects.iter().find(|x| x.id == id), Some(&o));
}

#[test]
fn interpolate_between_two_keyframes_and_edit_an_interpolated_box() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("highway.json");
    let mut h = harness(file.clone(), 200);
    shown(&mut h);
    drag(&mut h, (20.0, 100.0), (60.0, 130.0), false);
    let id = h.state().labelling.selected.unwrap();
    // Ten frames on, Shift+drag places the selected object's box (a second keyframe).
    for _ in 0..10 {
        h.key_press(Key::ArrowRight);
    }
    h.run_steps(2);
    shown(&mut h);
    assert_eq!(clip(&h).time.frame_no(), 210);
    drag(&mut h, (120.0, 100.0), (160.0, 130.0), true);
    assert_eq!(editor(&h).object(id).unwrap().boxes.len(), 2);
    h.key_press(Key::I);
    h.run_steps(2);
    let o = editor(&h).object(id).unwrap().clone();
    assert_eq!(o.boxes.len(), 11);
    let mid = o.box_at(205).unwrap();
    assert_eq!(mid.kind, BoxKind::Interpolated);
    assert!(near(mid.bbox.x, 70.0) && near(mid.bbox.w, 40.0), "{mid:?}");
    // Editing an interpolated box makes it a keyframe, and its neighbours follow.
    h.state_mut().command(Command::Time(
        trafficscope::viewer::playback::TimeCommand::Seek(204),
    ));
    h.step();
    shown(&mut h);
    let b = o.box_at(205).unwrap().bbox;
    let c = ((b.x + b.w / 2.0) as f32, (b.y + b.h / 2.0) as f32);
    drag(&mut h, c, (c.0, c.1 + 30.0), false);
    let o = editor(&h).object(id).unwrap().clone();
    assert_eq!(o.box_at(205).unwrap().kind, BoxKind::Keyframe);
    assert!(near(o.box_at(205).unwrap().bbox.y, 130.0));
    assert!(
        near(o.box_at(203).unwrap().bbox.y, 118.0),
        "{:?}",
        o.box_at(203)
    );
    saved(&mut h);
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.contains("\"kind\":\"interpolated\""), "{text}");
    assert_eq!(
        store::load(&file)
            .unwrap()
            .ground_truth
            .objects
            .iter()
            .find(|x| x.id == id),
        Some(&o)
    );
    // Ctrl+I straightens it: a line from its first to its last box, the keyframe between gone.
    h.key_press_modifiers(Modifiers::COMMAND, Key::I);
    h.run_steps(2);
    let o = editor(&h).object(id).unwrap().clone();
    assert_eq!(o.boxes.len(), 11);
    let keys: Vec<usize> = o.keyframe_frames().collect();
    assert_eq!(keys, vec![200, 210]);
    assert!(near(o.box_at(205).unwrap().bbox.y, 100.0), "{o:?}");
}

#[test]
fn ctrl_shift_i_straightens_every_draft_and_leaves_them_drafts() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path().join("highway.json"), 200);
    shown(&mut h);
    // An object of the user's, with a keyframe off the line between its ends.
    drag(&mut h, (20.0, 100.0), (60.0, 130.0), false);
    let mine = h.state().labelling.selected.unwrap();
    let e = editor_mut(&mut h);
    e.set_box(mine, 202, BBox::new(80.0, 100.0, 40.0, 30.0), None)
        .unwrap();
    e.set_box(mine, 204, BBox::new(30.0, 100.0, 40.0, 30.0), None)
        .unwrap();
    // A noisy draft, as promoting a track gives.
    let boxes = [(200, 0.0), (201, 90.0), (202, 20.0), (205, 50.0)]
        .map(|(f, x)| (f, BBox::new(300.0 + x, 200.0, 40.0, 30.0)))
        .to_vec();
    let cand = trafficscope::labelling::Candidate {
        source_id: 7,
        label: Label::Car,
        boxes,
    };
    let draft = e.promote(&[cand]).unwrap()[0];
    let before = editor(&h).object(mine).unwrap().clone();
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::I);
    h.run_steps(2);
    let o = editor(&h).object(draft).unwrap().clone();
    assert!(o.draft, "it stays a draft");
    let keys: Vec<usize> = o.keyframe_frames().collect();
    assert_eq!(keys, vec![200, 205]);
    assert_eq!(o.boxes.len(), 6);
    assert!(near(o.box_at(201).unwrap().bbox.x, 310.0), "{o:?}");
    assert!(near(o.box_at(203).unwrap().bbox.x, 330.0), "{o:?}");
    // Not a draft: untouched (Ctrl+I alone would straighten the selected object).
    assert_eq!(editor(&h).object(mine), Some(&before));
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert!(near(
        editor(&h)
            .object(draft)
            .unwrap()
            .box_at(201)
            .unwrap()
            .bbox
            .x,
        390.0
    ));
}

#[test]
fn promote_tracks_as_drafts_correct_one_and_accept_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("highway.json");
    let mut h = harness(file.clone(), 1);
    analysed(&mut h);
    // A frame before the bundled ground truth (frames 470–700) with several tracked cars.
    let k = clip(&h)
        .store
        .records
        .iter()
        .take(469)
        .max_by_key(|r| {
            r.objects
                .iter()
                .filter(|o| o.detected && !o.is_group)
                .count()
        })
        .unwrap()
        .frame_idx;
    // The tracks' boxes there, each track smoothed over the clip (as drafts are promoted).
    let w = trafficscope::ground_truth::FrameRange::new(k + 1, k + 1).unwrap();
    let smooth = trafficscope::analysis::smooth::SmoothParams::default();
    let expected: Vec<_> =
        trafficscope::labelling::smoothed_track_candidates(&clip(&h).store, w, &smooth)
            .into_iter()
            .flat_map(|c| c.boxes.into_iter().map(|(_, b)| b))
            .collect();
    let raw = clip(&h).store.records[k]
        .objects
        .iter()
        .filter(|o| o.detected && !o.is_group)
        .count();
    assert_eq!(expected.len(), raw);
    assert!(expected.len() >= 2, "{expected:?}");
    h.state_mut().command(Command::Time(
        trafficscope::viewer::playback::TimeCommand::Seek(k),
    ));
    h.step();
    shown(&mut h);
    let before = editor(&h).objects().count();
    h.key_press(Key::R);
    h.run_steps(2);
    let frame = k + 1;
    let drafts: Vec<_> = editor(&h)
        .objects()
        .filter(|o| o.draft)
        .map(|o| (o.id, o.boxes.clone()))
        .collect();
    assert_eq!(drafts.len(), expected.len());
    assert_eq!(editor(&h).objects().count(), before + expected.len());
    for (_, boxes) in &drafts {
        assert_eq!(boxes.len(), 1);
        assert_eq!(boxes[0].frame, frame);
        assert!(expected.contains(&boxes[0].bbox));
    }
    // Promoting again adds nothing: those boxes are labelled now.
    h.key_press(Key::R);
    h.run_steps(2);
    assert_eq!(editor(&h).objects().count(), before + expected.len());
    // Correct one draft (move it): it is no longer a draft; accept the rest with Shift+Enter.
    let (id, boxes) = drafts[0].clone();
    let b = boxes[0].bbox;
    let c = ((b.x + b.w / 2.0) as f32, (b.y + b.h / 2.0) as f32);
    drag(&mut h, c, (c.0 + 3.0, c.1 + 3.0), false);
    assert!(!editor(&h).object(id).unwrap().draft);
    assert_eq!(
        editor(&h).objects().filter(|o| o.draft).count(),
        drafts.len() - 1
    );
    h.key_press_modifiers(Modifiers::SHIFT, Key::Enter);
    h.run_steps(2);
    assert_eq!(editor(&h).objects().filter(|o| o.draft).count(), 0);
    saved(&mut h);
    let on_disk = store::load(&file).unwrap().ground_truth;
    assert_eq!(on_disk.objects.len(), before + expected.len());
    assert!(on_disk.objects.iter().all(|o| !o.draft));
    // Undo the acceptance: the drafts come back, and are saved as drafts.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    saved(&mut h);
    let on_disk = store::load(&file).unwrap().ground_truth;
    assert_eq!(
        on_disk.objects.iter().filter(|o| o.draft).count(),
        drafts.len() - 1
    );
}

#[test]
fn the_evaluation_window_is_chosen_on_the_timeline_and_the_table_exported() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("highway.json");
    std::fs::copy(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ground_truth/highway.json"),
        &file,
    )
    .unwrap();
    let mut h = harness(file.clone(), 480);
    analysed(&mut h);
    h.key_press(Key::E);
    h.run_steps(3);
    assert_eq!((h.state().eval.first, h.state().eval.last), (470, 700));
    // Drag on the strip under the timeline slider: about frames 500 to 600.
    let strip = h.get_by_label_contains("evaluation window").rect();
    let x = |f: f32| strip.left() + strip.width() * (f - 1.0) / 699.0;
    let y = strip.center().y;
    h.hover_at(Pos2::new(x(500.0), y));
    h.step();
    h.drag_at(Pos2::new(x(500.0), y));
    h.step();
    for f in [520.0, 560.0, 600.0] {
        h.hover_at(Pos2::new(x(f), y));
        h.step();
    }
    h.drop_at(Pos2::new(x(600.0), y));
    h.run_steps(3);
    let (a, b) = (h.state().eval.first, h.state().eval.last);
    assert!(a.abs_diff(500) <= 2 && b.abs_diff(600) <= 2, "{a}..{b}");
    // Export: the file is the table `trafficscope eval` renders for these files.
    let out = dir.path().join("table.csv");
    h.state_mut().command(Command::ExportEvalTo(
        out.clone(),
        trafficscope::eval::ReportFormat::Csv,
    ));
    h.run_steps(2);
    let text = std::fs::read_to_string(&out).unwrap();
    let tracks = dir.path().join("tracks.txt");
    let mut lines = String::new();
    for d in &trafficscope::experiment::compare::predictions(&clip(&h).store).detections {
        let bb = d.bbox;
        lines.push_str(&format!(
            "{},{},{},{},{},{},1,{},-1,-1\n",
            d.frame,
            d.id,
            bb.x,
            bb.y,
            bb.w,
            bb.h,
            d.class.map_or(-1, |c| c.mot_id() as i64)
        ));
    }
    std::fs::write(&tracks, lines).unwrap();
    let opts = trafficscope::ground_truth::ReadOptions::default();
    let gt = trafficscope::ground_truth::read_ground_truth(&file, &opts).unwrap();
    let pred = trafficscope::ground_truth::read_predictions(&tracks, &opts).unwrap();
    let cli = trafficscope::eval::evaluate(
        &gt,
        &pred,
        &trafficscope::eval::EvalOptions {
            window: Some(trafficscope::ground_truth::FrameRange::new(a, b).unwrap()),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(
        text,
        trafficscope::eval::report::render(&cli, trafficscope::eval::ReportFormat::Csv)
    );
    assert_eq!(
        text.lines()
            .filter(|l| l.starts_with(char::is_numeric))
            .count(),
        b - a + 1
    );
    // A label change updates the table at once: delete every object in the window.
    let before = super::support::report(h.state_mut())
        .cloned()
        .unwrap()
        .unwrap();
    assert!(before.total.k > 0);
    let ids: Vec<u32> = editor(&h)
        .objects()
        .filter(|o| o.boxes.iter().any(|x| (a..=b).contains(&x.frame)))
        .map(|o| o.id)
        .collect();
    for id in ids {
        h.state_mut()
            .command(Command::Label(LabelCmd::Select(Some(id))));
        h.state_mut()
            .command(Command::Label(LabelCmd::DeleteObject));
    }
    h.run_steps(2);
    let after = super::support::report(h.state_mut())
        .cloned()
        .unwrap()
        .unwrap();
    assert_eq!(after.total.k, 0);
    assert_eq!(after.clear.fp, after.total.j);
}

#[test]
fn jumps_to_the_next_false_positive_and_miss_and_they_agree_with_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("highway.json");
    std::fs::copy(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ground_truth/highway.json"),
        &file,
    )
    .unwrap();
    let mut h = harness(file, 470);
    analysed(&mut h);
    h.key_press(Key::E);
    h.run_steps(3);
    let report = super::support::report(h.state_mut())
        .cloned()
        .unwrap()
        .unwrap();
    for kind in [IssueKind::FalsePositive, IssueKind::Miss] {
        h.state_mut().command(Command::Time(
            trafficscope::viewer::playback::TimeCommand::Seek(469),
        ));
        h.step();
        let mut frames = Vec::new();
        loop {
            let from = clip(&h).time.frame_no();
            h.state_mut().command(Command::JumpToIssue(kind, true));
            h.step();
            let to = clip(&h).time.frame_no();
            if to == from {
                break;
            }
            frames.push(to);
        }
        // Every frame jumped to has that issue in the table, and every such frame is visited.
        let expected: Vec<usize> = report
            .per_frame
            .iter()
            .filter(|r| match kind {
                IssueKind::FalsePositive => r.columns.fp > 0,
                _ => r.columns.fn_ > 0,
            })
            .map(|r| r.frame)
            .filter(|&f| f > 470)
            .collect();
        assert_eq!(frames, expected, "{kind:?}");
        assert!(!frames.is_empty());
    }
    // Back: the previous frame with a miss.
    let last = clip(&h).time.frame_no();
    h.state_mut()
        .command(Command::JumpToIssue(IssueKind::Miss, false));
    h.step();
    assert!(clip(&h).time.frame_no() < last);
}

#[test]
fn a_label_file_changed_on_disk_is_not_overwritten_without_asking() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("highway.json");
    std::fs::copy(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ground_truth/highway.json"),
        &file,
    )
    .unwrap();
    let mut h = harness(file.clone(), 100);
    shown(&mut h);
    // Another program rewrites the file (one object fewer).
    let mut theirs = store::load(&file).unwrap().ground_truth;
    theirs.objects.pop();
    trafficscope::ground_truth::json::write(&file, &theirs).unwrap();
    // Our edit's save is refused, and the app asks.
    drag(&mut h, (40.0, 60.0), (80.0, 100.0), false);
    step_until(&mut h, "the question", |a| a.labelling.question.is_some());
    assert_eq!(
        store::load(&file).unwrap().ground_truth,
        theirs,
        "not overwritten"
    );
    h.run_steps(2);
    h.get_by_label("Save mine over it");
    let ours = editor(&h).ground_truth();
    h.state_mut()
        .command(Command::Label(LabelCmd::Resolve(Resolution::Overwrite)));
    h.run_steps(2);
    assert_eq!(store::load(&file).unwrap().ground_truth, ours);
    assert_eq!(store::load_backup(&file).unwrap().ground_truth, theirs);
}

#[test]
fn a_damaged_label_file_offers_its_backup_and_restores_it() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("highway.json");
    let hw = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ground_truth/highway.json");
    let good = store::load(&hw).unwrap().ground_truth;
    let mut newer = good.clone();
    newer.objects.pop();
    store::save(&file, &good).unwrap();
    store::save(&file, &newer).unwrap();
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&file, &text[..text.len() / 2]).unwrap();
    let mut h = harness(file.clone(), 100);
    shown(&mut h);
    assert!(matches!(
        h.state().labelling.question,
        Some(crate::app::labels::Question::Damaged {
            backup_ok: true,
            ..
        })
    ));
    h.get_by_label_contains("Restore the backup");
    let said = |h: &Harness<'static, TrafficscopeApp>| h.state().notices.errors_text();
    assert!(
        said(&h).is_some_and(|t| t.contains("Cannot load ground truth")),
        "{:?}",
        said(&h)
    );
    h.state_mut()
        .command(Command::Label(LabelCmd::Resolve(Resolution::UseBackup)));
    h.run_steps(2);
    // Answered: the error saying it could not be loaded is gone.
    assert!(
        !said(&h).is_some_and(|t| t.contains("Cannot load ground truth")),
        "{:?}",
        said(&h)
    );
    assert_eq!(clip(&h).ground_truth.as_ref(), Some(&good));
    assert_eq!(store::load(&file).unwrap().ground_truth, good);
    let kept = dir.path().join("highway.json.damaged");
    assert_eq!(
        std::fs::read_to_string(kept).unwrap(),
        &text[..text.len() / 2]
    );
}

#[test]
fn leaving_a_damaged_label_file_says_which_labels_stay_open() {
    let dir = tempfile::tempdir().unwrap();
    let good_file = dir.path().join("mine.json");
    let hw = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ground_truth/highway.json");
    let good = store::load(&hw).unwrap().ground_truth;
    store::save(&good_file, &good).unwrap();
    let broken = dir.path().join("broken.json");
    let text = std::fs::read_to_string(&good_file).unwrap();
    std::fs::write(&broken, &text[..text.len() / 3]).unwrap();
    let mut h = harness(good_file.clone(), 100);
    shown(&mut h);
    h.state_mut()
        .command(Command::LoadGroundTruth(broken.clone()));
    h.run_steps(2);
    assert!(matches!(
        &h.state().labelling.question,
        Some(crate::app::labels::Question::Damaged { editing: Some(e), .. }) if *e == good_file
    ));
    // The window says the damaged file is not loaded, and which labels are still open.
    h.get_by_label_contains("the labels open are still those of");
    h.get_by_label("Leave it").click();
    h.run_steps(3);
    assert!(h.state().labelling.question.is_none());
    let message = h.state().labelling.message.clone().unwrap_or_default();
    assert!(
        message.contains("broken.json left as it is") && message.contains("mine.json"),
        "{message}"
    );
    // The error banner gives way to a notice saying the same, in any mode.
    let notices = super::support::notice_texts(&h).join(" | ");
    assert!(!notices.contains("Cannot load ground truth"), "{notices}");
    assert!(notices.contains("the labels open are still"), "{notices}");
    let open = clip(&h)
        .labels
        .as_ref()
        .map(|l| l.file.path().to_path_buf());
    assert_eq!(open.as_deref(), Some(good_file.as_path()));
    assert_eq!(clip(&h).ground_truth.as_ref(), Some(&good));
    // Neither file changed.
    assert_eq!(
        std::fs::read_to_string(&broken).unwrap(),
        &text[..text.len() / 3]
    );
    assert_eq!(store::load(&good_file).unwrap().ground_truth, good);
}

#[test]
fn autosave_is_due_within_two_seconds_of_an_edit() {
    use crate::app::labels::Labels;
    use trafficscope::ground_truth::store::LabelFile;
    use trafficscope::labelling::session::{SAVE_AT_MOST, SAVE_QUIET};
    let mut e = trafficscope::labelling::Editor::for_clip(trafficscope::ground_truth::ClipInfo {
        file_name: "a.mp4".into(),
        frame_count: 10,
        width: 10,
        height: 10,
    });
    // A path under a regular file: no save can succeed.
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, "not a folder").unwrap();
    let mut l = Labels::new(e.clone(), LabelFile::new(&blocker.join("x.json")));
    let t0 = Instant::now();
    assert!(!l.due(t0), "nothing to save");
    e.add_object(
        Label::Car,
        1,
        trafficscope::geometry::BBox::new(1.0, 1.0, 2.0, 2.0),
    )
    .unwrap();
    l.editor = e;
    l.touched(t0);
    assert!(!l.due(t0));
    assert!(l.due(t0 + SAVE_QUIET));
    // Edits every 100 ms (a long drag) still save within SAVE_AT_MOST of the first.
    for k in 1..30 {
        l.touched(t0 + Duration::from_millis(100 * k));
    }
    assert!(l.due(t0 + SAVE_AT_MOST));
    assert!(SAVE_AT_MOST + SAVE_QUIET < Duration::from_secs(2));
    // A failed save keeps the labels and is tried again later.
    assert!(l.save(t0).is_err());
    assert!(!l.is_saved() && l.save_error.is_some());
    assert!(!l.due(t0 + Duration::from_millis(500)));
    assert!(l.due(t0 + Duration::from_secs(3)));
}

/// eframe's storage, in memory (what `App::save` writes).
#[derive(Default)]
struct MemoryStorage(std::collections::HashMap<String, String>);

impl eframe::Storage for MemoryStorage {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_owned(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

#[test]
fn a_label_file_saved_has_its_stamp_written_to_the_settings_at_once() {
    use eframe::App;
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("new.json");
    let mut h = harness(file.clone(), 100);
    shown(&mut h);
    assert_eq!(
        h.state().auto_save_interval(),
        crate::app::settings::AUTOSAVE_EVERY
    );
    drag(&mut h, (100.0, 100.0), (140.0, 160.0), false);
    saved(&mut h);
    // Saved: eframe is asked to write the settings now (a zero interval), so that an app killed
    // right after an edit does not take its own file for one changed elsewhere next time.
    assert_eq!(h.state().auto_save_interval(), Duration::ZERO);
    let mut storage = MemoryStorage::default();
    h.state_mut().save(&mut storage);
    assert_eq!(
        h.state().auto_save_interval(),
        crate::app::settings::AUTOSAVE_EVERY
    );
    let written: crate::app::settings::Settings =
        eframe::get_value(&storage, crate::app::SETTINGS_KEY).expect("the settings are written");
    let key = file.canonicalize().unwrap().display().to_string();
    assert_eq!(
        written.label_stamps.get(&key).copied(),
        trafficscope::ground_truth::store::Stamp::of_file(&file).unwrap()
    );
}

#[test]
fn opening_labels_changed_since_the_app_saved_them_offers_the_backup() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("highway.json");
    let hw = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ground_truth/highway.json");
    let ours = store::load(&hw).unwrap().ground_truth;
    let mut theirs = ours.clone();
    theirs.objects.truncate(2);
    // The app saved `ours` there; then another program saved `theirs` (ours is the backup).
    let stamp = store::save(&file, &ours).unwrap();
    store::save(&file, &theirs).unwrap();
    let mut h = harness(dir.path().join("other.json"), 100);
    shown(&mut h);
    h.state_mut().settings.remember_labels(&file, stamp);
    h.state_mut().load_ground_truth(&file);
    h.run_steps(2);
    assert!(matches!(
        h.state().labelling.question,
        Some(crate::app::labels::Question::ChangedSinceLastSave {
            has_backup: true,
            ..
        })
    ));
    h.get_by_label_contains("Use the backup");
    assert_eq!(
        clip(&h).ground_truth.as_ref(),
        Some(&theirs),
        "nothing replaced yet"
    );
    h.state_mut()
        .command(Command::Label(LabelCmd::Resolve(Resolution::UseBackup)));
    h.run_steps(2);
    assert_eq!(
        clip(&h).ground_truth.as_ref().map(|g| &g.objects),
        Some(&ours.objects)
    );
    saved(&mut h);
    assert_eq!(
        store::load(&file).unwrap().ground_truth.objects,
        ours.objects
    );
    // Their version is now the backup, and undo brings it back.
    assert_eq!(store::load_backup(&file).unwrap().ground_truth, theirs);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert_eq!(
        clip(&h).ground_truth.as_ref().map(|g| &g.objects),
        Some(&theirs.objects)
    );
}

#[test]
fn a_counting_line_drawn_on_the_view_counts_as_track_does() {
    use trafficscope::analysis::counting::{count_objects, CountingLine};
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path().join("labels.json"), 300);
    h.state_mut().labelling.mode = false;
    shown(&mut h);
    // The line tool, and a line across the road, drawn left to right.
    h.key_press_modifiers(Modifiers::SHIFT, Key::L);
    h.run_steps(2);
    assert!(h.state().lines.tool);
    drag(&mut h, (60.0, 150.0), (300.0, 150.0), false);
    assert_eq!(h.state().lines.lines.len(), 1);
    let l = h.state().lines.lines[0].clone();
    assert!(
        near(l.a.0, 60.0) && near(l.a.1, 150.0) && near(l.b.0, 300.0),
        "{l:?}"
    );
    analysed(&mut h);
    h.run_steps(2);
    // What `track --line` counts on the same clip (its whole-result counter).
    let source = trafficscope::video::open(&bundled()).unwrap();
    let summary =
        trafficscope::analysis::run::run(source, &trafficscope::Params::paper(), None, |_| Ok(()))
            .unwrap();
    let line = CountingLine::new(l.name.clone(), l.a, l.b);
    let expected = count_objects(&[line], &summary.objects);
    let app_counts = {
        let app = h.state_mut();
        let clip = app.clip.as_ref().unwrap();
        app.lines.counter(clip).counts()
    };
    assert_eq!(app_counts, expected.counts());
    let total = expected.counts()[0].total();
    assert!(total.car >= 3, "cars cross the road line: {total:?}");
    // Live: at the first frame nothing has crossed yet.
    let first = {
        let app = h.state_mut();
        let clip = app.clip.as_ref().unwrap();
        app.lines.counter(clip).counts_through(0)
    };
    assert_eq!(first[0].total().car, 0);
    // Export: lines.json with the crossings.
    let out = dir.path().join("lines.json");
    h.state_mut()
        .command(Command::Lines(crate::app::lines::LineCmd::Export(
            out.clone(),
        )));
    h.run_steps(2);
    let report: trafficscope::analysis::counting::LinesReport =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let want = trafficscope::analysis::counting::LinesReport::new(
        report.source.clone(),
        report.frames,
        &expected,
    );
    assert_eq!(report, want);
    assert_eq!(report.frames, 700);
}

#[test]
fn a_cdnet_folder_gets_its_pixel_scores_in_the_evaluation_window() {
    let Some(data) = super::support::shared_data("cdnet-highway") else {
        return;
    };
    let mut h = Harness::builder()
        .with_size(egui::Vec2::new(1200.0, 800.0))
        .build_eframe(move |cc| {
            TrafficscopeApp::new(
                cc,
                StartOptions {
                    params: Some(trafficscope::Params::paper()),
                    source: Some(data.join("input")),
                    fresh_settings: true,
                    ..Default::default()
                },
            )
        });
    analysed(&mut h);
    h.key_press(Key::E);
    h.run_steps(3);
    // The window defaults to CDnet's temporalROI; the scores are those `eval-masks` computes
    // (tests/cdnet.rs checks that figure on the same frames: F 0.8767).
    assert_eq!(
        (h.state().eval.first, h.state().eval.last),
        (470, 1700.min(clip(&h).info.frame_count))
    );
    let (c, s, n) = h.state().eval.pixel.clone().unwrap().1.unwrap();
    assert_eq!(n, h.state().eval.last - 469);
    assert!((s.f_measure - 0.8767).abs() < 0.001, "{s:?}");
    assert!(c.tp > 0 && c.tn > c.tp);
    h.get_by_label_contains("CDnet pixel scores over");
}

#[test]
fn bad_counting_line_files_and_lines_are_refused_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path().join("labels.json"), 100);
    shown(&mut h);
    let bad = dir.path().join("lines.json");
    std::fs::write(
        &bad,
        "{\"lines\": [\n {\"name\": \"x\", \"a\": [1, 2]}\n]}\n",
    )
    .unwrap();
    h.state_mut()
        .command(Command::Lines(crate::app::lines::LineCmd::Load(
            bad.clone(),
        )));
    h.run_steps(2);
    let e = h.state().error_text().unwrap_or_default();
    assert!(e.contains("lines.json:2") && e.contains("`b`"), "{e}");
    assert!(h.state().lines.lines.is_empty());
    // A line entirely outside the frame is refused too.
    std::fs::write(
        &bad,
        r#"{"lines": [{"name": "far", "a": [1000, 1000], "b": [2000, 1000]}]}"#,
    )
    .unwrap();
    h.state_mut()
        .command(Command::Lines(crate::app::lines::LineCmd::Load(bad)));
    h.run_steps(2);
    let e = h.state().error_text().unwrap_or_default();
    assert!(e.contains("far") && e.contains("outside"), "{e}");
    assert!(h.state().lines.lines.is_empty());
    // A good one loads.
    let good = dir.path().join("good.json");
    std::fs::write(
        &good,
        r#"{"lines": [{"name": "road", "a": [0, 150], "b": [320, 150]}]}"#,
    )
    .unwrap();
    h.state_mut()
        .command(Command::Lines(crate::app::lines::LineCmd::Load(good)));
    h.run_steps(2);
    assert_eq!(h.state().lines.lines.len(), 1);
}

#[test]
fn labels_that_cannot_be_saved_are_kept_in_a_recovery_file_when_another_clip_opens() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("highway.json");
    std::fs::copy(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ground_truth/highway.json"),
        &file,
    )
    .unwrap();
    let mut h = harness(file.clone(), 100);
    shown(&mut h);
    // Another program changes the file; our edit's save is held behind the question…
    let mut theirs = store::load(&file).unwrap().ground_truth;
    theirs.objects.pop();
    trafficscope::ground_truth::json::write(&file, &theirs).unwrap();
    drag(&mut h, (40.0, 60.0), (80.0, 100.0), false);
    step_until(&mut h, "the question", |a| a.labelling.question.is_some());
    let ours = editor(&h).ground_truth();
    // …and the user opens another clip without answering: ours go to a recovery file.
    h.state_mut().command(Command::Open(bundled()));
    h.run_steps(2);
    let kept = dir.path().join("highway.json.unsaved.json");
    assert_eq!(store::load(&kept).unwrap().ground_truth, ours);
    assert_eq!(
        store::load(&file).unwrap().ground_truth,
        theirs,
        "theirs untouched"
    );
    let e = h.state().error_text().unwrap_or_default();
    assert!(e.contains("highway.json.unsaved.json"), "{e}");
    assert!(h.state().labelling.question.is_none());
}

#[test]
fn correcting_a_draft_moves_its_other_boxes_and_one_undo_takes_it_back() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(dir.path().join("highway.json"), 200);
    shown(&mut h);
    // A draft as promoting a track gives: 30 px left of where the object is, all along.
    let boxes: Vec<_> = (195..=215)
        .map(|f| {
            let jitter = if f % 2 == 0 { 2.0 } else { -2.0 };
            (
                f,
                BBox::new(100.0 + 3.0 * (f - 195) as f64 + jitter, 120.0, 40.0, 30.0),
            )
        })
        .collect();
    let cand = trafficscope::labelling::Candidate {
        source_id: 7,
        label: Label::Car,
        boxes,
    };
    // (a box of the user's first, far from it: the labels exist)
    drag(&mut h, (250.0, 20.0), (280.0, 40.0), false);
    let e = editor_mut(&mut h);
    let draft = e.promote(&[cand]).unwrap()[0];
    h.run_steps(2);
    let before = editor(&h).object(draft).unwrap().clone();
    let steps = editor(&h).undo_len();
    // Drag its box in frame 200 30 px right.
    let b = before.box_at(200).unwrap().bbox;
    let c = ((b.x + b.w / 2.0) as f32, (b.y + b.h / 2.0) as f32);
    drag(&mut h, c, (c.0 + 30.0, c.1), false);
    let o = editor(&h).object(draft).unwrap().clone();
    assert!(near(o.box_at(200).unwrap().bbox.x, b.x + 30.0), "{o:?}");
    // Its neighbours, not touched, moved nearly as much, less and less with time.
    let fade = trafficscope::labelling::SPREAD_FRAMES;
    let moved_by = (o.box_at(200).unwrap().bbox.x - b.x) as f64;
    for f in [195, 198, 199, 201, 203, 215] {
        let moved = o.box_at(f).unwrap().bbox.x - before.box_at(f).unwrap().bbox.x;
        let want = moved_by * (-(f.abs_diff(200) as f64) / fade).exp();
        assert!(
            (moved - want).abs() < 0.5,
            "frame {f}: moved {moved}, not {want}"
        );
    }
    assert!(o.box_at(201).unwrap().bbox.x - before.box_at(201).unwrap().bbox.x > 20.0);
    assert_eq!(
        editor(&h).undo_len(),
        steps + 1,
        "the drag and its spread: one step"
    );
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert_eq!(editor(&h).object(draft), Some(&before));
}
