//! The rough edges a new user ran into, each driven as the user did.

use super::support::*;
use crate::app::*;
use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use std::path::PathBuf;
use trafficscope::Params;

fn harness(source: PathBuf, size: (f32, f32)) -> Harness<'static, TrafficscopeApp> {
    app_harness(
        size,
        StartOptions {
            source: Some(source),
            ..Default::default()
        },
    )
}

/// With no native dialog, Ctrl+O opens the in-app chooser; a typed folder, Tab
/// completion and Open load the clip; an evaluation export is proposed beside the clip and the
/// app says where it wrote it.
#[test]
fn the_in_app_chooser_opens_a_clip_and_writes_an_export_beside_it() {
    let (dir, copy) = clip_in_tempdir();
    let mut h = harness(bundled(), (1100.0, 720.0));
    h.step();
    h.key_press_modifiers(Modifiers::COMMAND, Key::O);
    h.run_steps(2);
    assert!(h.state().chooser.is_some(), "Ctrl+O shows a chooser");
    retype(&mut h, "Path:", &format!("{}/high", dir.path().display()));
    // The listing shows the folder typed; Tab completes the name.
    h.get_by_label("ground_truth/");
    h.key_press(Key::Tab);
    h.run_steps(2);
    let text = h.state().chooser.as_ref().map(|c| c.text.clone());
    assert_eq!(text.as_deref(), Some(copy.to_str().unwrap()));
    h.get_by_label("Open").click();
    h.run_steps(3);
    assert!(h.state().chooser.is_none());
    assert_eq!(clip(&h).path, copy);
    assert!(clip(&h).ground_truth.is_some(), "its ground truth loads");
    // The folder is remembered among the chooser's shortcuts.
    assert_eq!(
        h.state().settings.recent_dirs.first(),
        Some(&dir.path().to_path_buf())
    );
    analysed(&mut h);
    h.state_mut()
        .command(Command::ExportEval(trafficscope::eval::ReportFormat::Csv));
    h.run_steps(3);
    let proposed = dir.path().join("highway-evaluation.csv");
    let text = h.state().chooser.as_ref().map(|c| c.text.clone());
    assert_eq!(
        text,
        Some(proposed.display().to_string()),
        "proposed beside the clip"
    );
    h.get_by_label("Save").click();
    h.run_steps(3);
    let csv = std::fs::read_to_string(&proposed).expect("the export is written");
    assert!(csv.contains("MOTA") || csv.lines().count() > 2, "{csv}");
    let notice = h.state().notice_text().unwrap_or_default();
    assert!(notice.contains(&proposed.display().to_string()), "{notice}");
    h.get_by_label_contains("Wrote the evaluation to");
}

/// A path that does not exist is refused in the chooser with a message, not silently.
#[test]
fn the_chooser_refuses_a_missing_file_and_cancels() {
    let mut h = harness(bundled(), (1100.0, 720.0));
    h.step();
    h.state_mut().command(Command::LoadGroundTruthDialog);
    h.run_steps(2);
    retype(&mut h, "Path:", "/nonexistent/gt.txt");
    assert_eq!(
        h.state().chooser.as_ref().map(|c| c.text.as_str()),
        Some("/nonexistent/gt.txt")
    );
    h.get_by_label("Open").click();
    h.run_steps(2);
    h.get_by_label_contains("There is no file /nonexistent/gt.txt");
    h.get_by_label("Cancel").click();
    h.run_steps(2);
    assert!(h.state().chooser.is_none());
}

/// A MOT15 file (ten columns, no class) written from the bundled clip's ground truth.
fn mot15_of_bundled(dir: &std::path::Path) -> PathBuf {
    let json = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ground_truth/highway.json");
    let gt = trafficscope::ground_truth::read_ground_truth(&json, &Default::default()).unwrap();
    let p = dir.join("gt.txt");
    std::fs::write(&p, trafficscope::ground_truth::mot::to_mot15(&gt)).unwrap();
    p
}

/// A MOT15 file loads in the app: a small window asks for the class of its objects, the
/// answer is remembered for the file; the title names only ground truth that loaded.
#[test]
fn mot15_ground_truth_asks_for_its_class_once_and_loads() {
    let dir = tempfile::tempdir().unwrap();
    let gt = mot15_of_bundled(dir.path());
    let copy = dir.path().join("clip.mp4");
    std::fs::copy(bundled(), &copy).unwrap();
    let mut h = harness(copy, (1100.0, 720.0));
    h.step();
    assert!(clip(&h).ground_truth.is_none());
    // A file that does not load is not named in the title bar.
    h.state_mut()
        .command(Command::LoadGroundTruth(dir.path().join("missing.txt")));
    h.run_steps(2);
    assert!(h.query_by_label_contains("GT:").is_none());
    h.state_mut().command(Command::DismissNotices);
    h.state_mut().command(Command::LoadGroundTruth(gt.clone()));
    h.run_steps(3);
    assert!(h.state().gt_question.is_some(), "the class is asked for");
    assert!(h.query_by_label_contains("GT:").is_none());
    h.get_by_label("car").click();
    h.run_steps(3);
    let c = clip(&h);
    let loaded = c.ground_truth.as_ref().expect("the MOT15 file loads");
    assert!(!loaded.objects.is_empty());
    assert!(loaded
        .objects
        .iter()
        .all(|o| o.label == trafficscope::ground_truth::Label::Car));
    h.get_by_label_contains("GT: gt.txt");
    // Remembered: loading it again asks nothing.
    h.state_mut().command(Command::LoadGroundTruth(gt.clone()));
    h.run_steps(2);
    assert!(h.state().gt_question.is_none());
    assert!(
        h.state().error_text().is_none(),
        "{:?}",
        h.state().error_text()
    );
}

/// `open --class` answers in advance.
#[test]
fn open_with_a_class_loads_mot15_without_asking() {
    let dir = tempfile::tempdir().unwrap();
    let gt = mot15_of_bundled(dir.path());
    let mut h = app_harness(
        (1100.0, 720.0),
        StartOptions {
            source: Some(bundled()),
            ground_truth: Some(gt),
            gt_class: Some(trafficscope::class::Class::Pedestrian),
            ..Default::default()
        },
    );
    h.run_steps(2);
    assert!(h.state().gt_question.is_none());
    let loaded = clip(&h).ground_truth.as_ref().expect("loaded");
    assert!(loaded
        .objects
        .iter()
        .all(|o| o.label == trafficscope::ground_truth::Label::Pedestrian));
}

/// A clip in a folder the user cannot write (as root: its bits say read-only) gets its
/// labels in the app's data folder, and the panel says so; nothing is created beside the clip.
#[test]
fn labels_of_a_clip_in_a_read_only_folder_go_to_the_data_folder() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let name = format!("rough-readonly-{}", std::process::id());
    let copy = dir.path().join(format!("{name}.mp4"));
    std::fs::copy(bundled(), &copy).unwrap();
    std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o555)).unwrap();
    let mut h = app_harness(
        (1200.0, 800.0),
        StartOptions {
            source: Some(copy.clone()),
            label_mode: true,
            ..Default::default()
        },
    );
    shown(&mut h);
    h.step();
    drag_pixels(&mut h, (100.0, 100.0), (160.0, 150.0));
    let path = clip(&h)
        .labels
        .as_ref()
        .map(|l| l.file.path().to_path_buf())
        .expect("a box makes labels");
    step_until(&mut h, "the autosave", |a| {
        a.clip
            .as_ref()
            .and_then(|c| c.labels.as_ref())
            .is_some_and(|l| l.is_saved())
    });
    std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o755)).unwrap();
    assert!(!path.starts_with(dir.path()), "{}", path.display());
    assert!(!dir.path().join("ground_truth").exists());
    // Keyed by the clip's full path: `labels/<stem>-<hash>.json`.
    let file_name = path.file_name().unwrap().to_string_lossy().into_owned();
    assert!(
        path.parent().is_some_and(|d| d.ends_with("labels"))
            && file_name.starts_with(&format!("{name}-"))
            && file_name.ends_with(".json"),
        "{}",
        path.display()
    );
    assert!(path.is_file());
    h.get_by_label_contains("in the app's data folder");
    let _ = std::fs::remove_file(&path);
    let _ = std::fs::remove_file(trafficscope::ground_truth::store::backup_path(&path));
}

fn finished_rerun(h: &mut Harness<'static, TrafficscopeApp>, from: trafficscope::params::Stage) {
    step_until(h, "the re-analysis", |a| {
        a.clip
            .as_ref()
            .is_some_and(|c| c.store.finished && c.store.from == Some(from))
    });
}

/// In label mode, drawing a box and selecting it does not move the frame: the side
/// panel keeps its width, the image its place and scale.
#[test]
fn the_frame_stays_put_while_labelling() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app_harness(
        (1280.0, 800.0),
        StartOptions {
            source: Some(bundled()),
            label_file: Some(dir.path().join("labels.json")),
            label_mode: true,
            frame_no: Some(100),
            ..Default::default()
        },
    );
    shown(&mut h);
    h.run_steps(3);
    let before = clip(&h).image_rect.expect("drawn");
    drag_pixels(&mut h, (50.0, 60.0), (130.0, 120.0));
    h.run_steps(3);
    assert!(
        h.state().labelling.selected.is_some(),
        "the new box is selected"
    );
    let after = clip(&h).image_rect.expect("drawn");
    assert_eq!(
        before, after,
        "the image moved or rescaled under the pointer"
    );
    // A second box lands where it is drawn.
    drag_pixels(&mut h, (200.0, 150.0), (260.0, 200.0));
    h.run_steps(3);
    assert_eq!(clip(&h).image_rect, Some(before));
    let gt = clip(&h).labels.as_ref().unwrap().editor.ground_truth();
    let b = gt.objects.iter().max_by_key(|o| o.id).unwrap().boxes[0].bbox;
    assert!(
        (b.x - 200.0).abs() < 2.0 && (b.y - 150.0).abs() < 2.0,
        "{b:?}"
    );
}

/// The evaluation is docked under the frame, never over it.
#[test]
fn the_evaluation_is_docked_under_the_frame() {
    let mut h = harness(bundled(), (1280.0, 800.0));
    analysed(&mut h);
    shown(&mut h);
    h.key_press(Key::E);
    h.run_steps(4);
    let image = clip(&h).image_rect.expect("drawn");
    let title = h.get_by_label("Evaluation").rect();
    assert!(
        title.min.y >= image.max.y - 1.0,
        "the evaluation ({title:?}) covers the frame ({image:?})"
    );
    // The timeline's buttons stay reachable below it.
    let play = h.get_by_label("Play").rect();
    assert!(play.max.y <= 800.0 && play.min.y >= title.max.y, "{play:?}");
}

/// After Pin as A, the disagreement list is a bounded, collapsible
/// section: the sweep and the parameters stay in reach.
#[test]
fn a_long_disagreement_list_leaves_the_sweep_in_reach() {
    let mut h = harness(bundled(), (1280.0, 800.0));
    analysed(&mut h);
    h.key_press(Key::P);
    h.run_steps(2);
    h.get_by_label("Pin as A").click();
    h.step();
    let p = Params {
        min_area: 1500,
        ..clip(&h).params.clone()
    };
    h.state_mut().command(Command::SetParams(p));
    h.step();
    finished_rerun(&mut h, trafficscope::params::Stage::Detection);
    h.run_steps(3);
    let n = clip(&h).comparison.as_ref().map_or(0, |c| c.diffs.len());
    assert!(n > 20, "a long list: {n}");
    let header = h
        .get_by_label_contains("frames where A and B disagree")
        .rect();
    let sweep = h.get_by_label("Sweep").rect();
    assert!(sweep.max.y < 800.0, "the sweep is on screen: {sweep:?}");
    assert!(
        sweep.min.y - header.max.y < 200.0,
        "the list is bounded: {header:?} {sweep:?}"
    );
    // Collapsed, it takes one line.
    h.get_by_label_contains("frames where A and B disagree")
        .click();
    h.run_steps(3);
    let sweep2 = h.get_by_label("Sweep").rect();
    assert!(sweep2.min.y < sweep.min.y - 50.0, "{sweep2:?}");
}

/// Types `text` into the field `label` one key at a time, then Enter.
fn type_frame(h: &mut Harness<'static, TrafficscopeApp>, label: &str, text: &str) {
    h.get_by_label(label).click();
    h.step();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.step();
    for ch in text.chars() {
        h.get_by_label(label).type_text(&ch.to_string());
        h.step();
    }
    h.key_press(Key::Enter);
    h.run_steps(3);
}

/// The evaluation window's fields take typing (applied on Enter, not clamped at each
/// keystroke), and a window beyond the ground truth's annotated frames (470–700 on the bundled
/// clip) is clipped with a message or refused — frames without ground truth are never scored.
#[test]
fn the_frame_window_takes_typing_and_never_scores_frames_without_ground_truth() {
    let mut h = harness(bundled(), (1280.0, 800.0));
    analysed(&mut h);
    h.key_press(Key::E);
    h.run_steps(4);
    assert_eq!((h.state().eval.first, h.state().eval.last), (470, 700));
    type_frame(&mut h, "to", "650");
    assert_eq!(h.state().eval.last, 650, "typed digit by digit");
    type_frame(&mut h, "Frames", "500");
    assert_eq!((h.state().eval.first, h.state().eval.last), (500, 650));
    // Beyond the annotated frames: clipped, and said.
    type_frame(&mut h, "Frames", "101");
    assert_eq!((h.state().eval.first, h.state().eval.last), (470, 650));
    h.get_by_label_contains("is clipped to 470–650");
    // An end before the start: refused, said.
    type_frame(&mut h, "to", "300");
    assert_eq!((h.state().eval.first, h.state().eval.last), (470, 650));
    h.get_by_label_contains("ends before it starts");
    // A window with no annotated frame at all is refused (the annotated frames instead).
    let w = trafficscope::ground_truth::FrameRange::new(470, 700).unwrap();
    let (f, l, note) = crate::app::eval_panel::clip_to_annotated(101, 110, w);
    assert_eq!((f, l), (470, 700));
    assert!(note.unwrap().contains("have no ground truth"));
    let r = super::support::report(h.state_mut())
        .cloned()
        .unwrap()
        .unwrap();
    assert_eq!((r.window.first, r.window.last), (470, 650));
}

/// A's and B's results on the bundled clip: pinned A (the paper), B with a larger minimum area.
fn pinned_and_changed(h: &mut Harness<'static, TrafficscopeApp>) {
    analysed(h);
    h.state_mut().command(Command::PinA);
    h.step();
    let p = Params {
        min_area: 1500,
        ..clip(h).params.clone()
    };
    h.state_mut().command(Command::SetParams(p));
    h.step();
    finished_rerun(h, trafficscope::params::Stage::Detection);
    h.run_steps(3);
}

/// V shows A everywhere: the counts, the object list, the plot's data and
/// the status, not only the picture.
#[test]
fn v_shows_a_in_the_counts_the_list_and_the_status() {
    let mut h = harness(bundled(), (1280.0, 800.0));
    pinned_and_changed(&mut h);
    let (a, b) = {
        let c = clip(&h);
        let a = c.pinned.as_ref().unwrap().store.objects.len();
        (a, c.store.objects.len())
    };
    assert_ne!(a, b, "A and B differ");
    h.get_by_label(&format!("Objects ({b})"));
    h.key_press(Key::V);
    h.run_steps(3);
    assert!(clip(&h).show_pinned);
    h.get_by_label(&format!("Objects ({a})"));
    h.get_by_label_contains("Showing A");
    let totals_a = clip(&h).pinned.as_ref().unwrap().store.totals;
    let whole = format!("{}", totals_a.car);
    assert!(h.query_all_by_label(&whole).count() > 0, "A's counts shown");
    h.key_press(Key::V);
    h.run_steps(3);
    h.get_by_label(&format!("Objects ({b})"));
}

/// The sweep plot has a y axis and a readout of the value under the
/// pointer.
#[test]
fn the_sweep_plot_reads_out_the_value_under_the_pointer() {
    let mut h = harness(bundled(), (1280.0, 800.0));
    analysed(&mut h);
    h.key_press(Key::P);
    h.run_steps(2);
    // The first choice of a parameter proposes a range; the second sets it.
    for _ in 0..2 {
        h.state_mut().command(Command::SweepSettings {
            param: "car_max_ratio".into(),
            from: 0.6,
            to: 1.4,
            step: 0.2,
            score: crate::app::sweep_panel::Score::Counted,
        });
        h.step();
    }
    h.get_by_label("Sweep").click();
    h.run_steps(2);
    h.state_mut().command(Command::RunSweep);
    h.step();
    step_until(&mut h, "the sweep", |a| {
        !a.sweep.running && a.sweep.result.lock().is_ok_and(|r| r.is_some())
    });
    h.run_steps(3);
    // Without the pointer on it: the current value's score.
    h.get_by_label_contains("car_max_ratio = ");
    let r = h.get_by_label_contains("car_max_ratio = ").rect();
    // The plot is just above the readout: its left end reads the first value, its right end
    // the last.
    h.hover_at(egui::pos2(r.min.x + 50.0, r.min.y - 80.0));
    h.run_steps(3);
    h.get_by_label_contains("car_max_ratio = 0.6: objects counted");
    // (Inside the plot: off it, the readout goes back to the current value.)
    h.hover_at(egui::pos2(r.min.x + 300.0, r.min.y - 80.0));
    h.run_steps(3);
    h.get_by_label_contains("car_max_ratio = 1.4: objects counted");
}

/// In a crowded frame no two tags overlap; the selected object's tag is
/// always shown.
#[test]
fn tags_never_overlap_and_the_selected_one_shows() {
    let mut h = harness(bundled(), (800.0, 500.0));
    analysed(&mut h);
    // The frame with the most objects.
    let (k, id) = {
        let c = clip(&h);
        let (k, r) = (0..c.info.frame_count)
            .filter_map(|k| c.store.record(k).map(|r| (k, r)))
            .max_by_key(|(_, r)| r.objects.len())
            .unwrap();
        (k, r.objects.last().unwrap().id)
    };
    h.state_mut().command(Command::Time(TimeCommand::Seek(k)));
    h.state_mut().command(Command::Select(Some(id)));
    h.step();
    shown(&mut h);
    h.run_steps(2);
    let tags = clip(&h).tags_drawn.clone();
    assert!(tags.len() >= 2, "{tags:?}");
    for (i, (_, a)) in tags.iter().enumerate() {
        for (_, b) in &tags[i + 1..] {
            assert!(
                !a.shrink(0.5).intersects(b.shrink(0.5)),
                "{a:?} overlaps {b:?}"
            );
        }
    }
    assert!(
        tags.iter().any(|(t, _)| *t == id),
        "the selected object's tag shows"
    );
}

/// Tags bound to their boxes: another tracker's results drawn over the pipeline's (here the
/// pipeline's own tracks written out as results, so every result box lies on a pipeline box)
/// keep their tags inside their boxes, and the pipeline's tags keep clear of them.
#[test]
fn the_pipelines_tags_keep_clear_of_the_results_tags() {
    let mut h = harness(bundled(), (1280.0, 800.0));
    analysed(&mut h);
    let (k, n) = {
        let c = clip(&h);
        (0..c.info.frame_count)
            .filter_map(|k| c.store.record(k).map(|r| (k, r.objects.len())))
            .fold(
                (0, 0),
                |best, (k, n)| if n > best.1 { (k, n) } else { best },
            )
    };
    let dir = tempfile::tempdir().unwrap();
    let path = tracks_as_results(&h, dir.path(), 0.0);
    h.state_mut().command(Command::OpenResults(path));
    h.state_mut().command(Command::Time(TimeCommand::Seek(k)));
    h.step();
    shown(&mut h);
    h.run_steps(2);
    assert!(
        h.state().error_text().is_none(),
        "{:?}",
        h.state().error_text()
    );
    let tags = clip(&h).tags_drawn.clone();
    let results: Vec<_> = tags
        .iter()
        .filter(|(id, _)| *id == crate::app::tags::RESULT_TAG)
        .collect();
    assert_eq!(results.len(), n, "every result's tag is reserved: {tags:?}");
    for (id, a) in tags
        .iter()
        .filter(|(id, _)| *id != crate::app::tags::RESULT_TAG)
    {
        for (_, r) in &results {
            assert!(
                !a.shrink(0.5).intersects(r.shrink(0.5)),
                "the tag of {id} at {a:?} overlaps a result's at {r:?}"
            );
        }
    }
}

/// Tags bound to their boxes: the evaluation's outline tags ("FP: track 4", "missed: GT 7") are
/// placed among the frame's other tags, never over one of them.
#[test]
fn the_evaluation_outline_tags_keep_clear_of_the_other_tags() {
    let mut h = harness(bundled(), (1280.0, 800.0));
    analysed(&mut h);
    h.key_press(Key::E);
    h.run_steps(3);
    // The frame with the most errors (the bundled clip's ground truth covers 470-700).
    let issue = {
        let issues = &h.state().eval.issues.as_ref().expect("issues").1;
        let n = |i: &trafficscope::eval::FrameIssues| {
            i.false_positives.len() + i.misses.len() + i.wrong_class.len() + i.id_switches.len()
        };
        issues
            .iter()
            .max_by_key(|i| n(i))
            .cloned()
            .expect("an error")
    };
    let errors = issue.false_positives.len()
        + issue.misses.len()
        + issue.wrong_class.len()
        + issue.id_switches.len();
    h.state_mut()
        .command(Command::Time(TimeCommand::Seek(issue.frame - 1)));
    h.step();
    shown(&mut h);
    h.run_steps(2);
    let tags = clip(&h).tags_drawn.clone();
    let outline = crate::app::tags::OUTLINE_TAG;
    assert_eq!(
        tags.iter().filter(|(id, _)| *id == outline).count(),
        errors,
        "every outline's tag is placed: {tags:?}"
    );
    for (i, (p, a)) in tags.iter().enumerate() {
        for (q, b) in &tags[i + 1..] {
            assert!(
                !a.shrink(0.5).intersects(b.shrink(0.5)),
                "{p}'s tag {a:?} overlaps {q}'s {b:?}"
            );
        }
    }
}

/// Shift+drag on a slider moves it in fine steps (a tenth of the pointer's motion).
#[test]
fn shift_drag_moves_a_slider_in_fine_steps() {
    let v = crate::app::params_panel::fine_drag(2.1, 15.0, 0.1, 20.0, 100.0);
    // Without Shift the same 15 px on a 100 px slider moves c by about 3.
    assert!((v - 2.1 - 0.2985).abs() < 1e-9, "{v}");
    let mut h = harness(bundled(), (1280.0, 800.0));
    h.key_press(Key::P);
    h.run_steps(3);
    let before = clip(&h).params.c;
    // The label "c" and its slider (labelled by it): the second.
    let slider = h
        .query_all_by_label("c")
        .nth(1)
        .expect("the slider of c")
        .rect();
    let start = slider.center();
    h.event(egui::Event::ModifiersChanged(Modifiers::SHIFT));
    h.hover_at(start);
    h.step();
    h.drag_at(start);
    h.step();
    for k in 1..=3 {
        h.hover_at(start + egui::vec2(5.0 * k as f32, 0.0));
        h.step();
    }
    h.drop_at(start + egui::vec2(15.0, 0.0));
    h.step();
    h.event(egui::Event::ModifiersChanged(Modifiers::NONE));
    h.run_steps(2);
    let after = clip(&h).params.c;
    assert!(after > before && after - before < 0.5, "{before} → {after}");
}

/// At 800×500 with both panels open the frame is usable, the bottom bar is
/// whole, and a long banner wraps with its Dismiss button on screen.
#[test]
fn a_small_window_keeps_the_frame_the_bottom_bar_and_the_banner_usable() {
    let mut h = harness(bundled(), (800.0, 500.0));
    h.key_press(Key::P);
    shown(&mut h);
    h.run_steps(3);
    let image = clip(&h).image_rect.expect("drawn");
    assert!(image.width() > 250.0 && image.height() > 150.0, "{image:?}");
    for b in ["First", "Last", "Help", "Loop"] {
        // The last of that name ("Help" is also a menu): the bottom bar's.
        let r = h.query_all_by_label(b).last().expect(b).rect();
        assert!(r.max.x <= 800.0 && r.max.y <= 500.0, "{b} cut off: {r:?}");
    }
    h.state_mut()
        .notices
        .error("test", format!("Warning: {}", "a long message ".repeat(30)));
    h.run_steps(3);
    let d = h.get_by_label("Dismiss").rect();
    assert!(d.max.x <= 800.0 && d.min.x >= 0.0, "{d:?}");
    assert!(
        h.query_by_label_contains("Error: Warning").is_none(),
        "\"Error: Warning:\""
    );
    h.get_by_label("Dismiss").click();
    h.run_steps(2);
    assert!(h.state().error_text().is_none());
}

/// "Save mine over it" that succeeded leaves no "not saved".
#[test]
fn saving_mine_over_a_changed_file_clears_not_saved() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("highway.json");
    let hw = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ground_truth/highway.json");
    std::fs::copy(hw, &file).unwrap();
    let mut h = app_harness(
        (1280.0, 800.0),
        StartOptions {
            source: Some(bundled()),
            label_file: Some(file.clone()),
            label_mode: true,
            frame_no: Some(100),
            ..Default::default()
        },
    );
    shown(&mut h);
    h.step();
    let mut theirs = trafficscope::ground_truth::store::load(&file)
        .unwrap()
        .ground_truth;
    theirs.objects.pop();
    trafficscope::ground_truth::json::write(&file, &theirs).unwrap();
    drag_pixels(&mut h, (40.0, 60.0), (80.0, 100.0));
    step_until(&mut h, "the question", |a| a.labelling.question.is_some());
    h.run_steps(2);
    h.get_by_label("Save mine over it").click();
    h.run_steps(3);
    let l = clip(&h).labels.as_ref().unwrap();
    assert!(l.is_saved() && l.save_error.is_none(), "{:?}", l.save_error);
    assert!(h.query_by_label_contains("not saved").is_none());
}

/// A press just beside a resize handle resizes; a tiny drag draws nothing;
/// New boxes follow the clip's labels (pedestrians here).
#[test]
fn near_misses_do_not_draw_tiny_boxes_and_new_boxes_follow_the_labels() {
    let dir = tempfile::tempdir().unwrap();
    let gt = mot15_of_bundled(dir.path());
    let mut h = app_harness(
        (1280.0, 800.0),
        StartOptions {
            source: Some(bundled()),
            ground_truth: Some(gt),
            gt_class: Some(trafficscope::class::Class::Pedestrian),
            label_file: Some(dir.path().join("labels.json")),
            label_mode: true,
            frame_no: Some(100),
            ..Default::default()
        },
    );
    shown(&mut h);
    h.step();
    assert_eq!(
        h.state().labelling.new_label,
        trafficscope::ground_truth::Label::Pedestrian
    );
    let count = |h: &Harness<'static, TrafficscopeApp>| {
        clip(h)
            .labels
            .as_ref()
            .map_or(0, |l| l.editor.objects().count())
    };
    let n0 = count(&h);
    drag_pixels(&mut h, (100.0, 100.0), (160.0, 150.0));
    let n1 = count(&h);
    assert_eq!(n1, n0 + 1);
    // 10 screen points beside the bottom-right handle (beyond the old 7-point reach): a resize.
    let s = clip(&h).image_rect.unwrap().width() / clip(&h).info.width as f32;
    let off = 10.0 / s;
    drag_pixels(
        &mut h,
        (160.0 + off * 0.7, 150.0 + off * 0.7),
        (180.0, 170.0),
    );
    assert_eq!(count(&h), n1, "no new box");
    let id = h.state().labelling.selected.unwrap();
    let l = clip(&h).labels.as_ref().unwrap();
    let b = l.editor.object(id).unwrap().boxes[0].bbox;
    assert!((b.x + b.w - 180.0).abs() < 2.0, "{b:?}");
    // A slip of 2 pixels draws nothing.
    drag_pixels(&mut h, (250.0, 30.0), (252.0, 33.0));
    assert_eq!(count(&h), n1);
}

/// The click that closes a menu does not also select what is under it; the
/// window's title names the clip; MOG2/KNN keys only show with their model.
#[test]
fn a_menu_closing_click_selects_nothing_and_the_title_names_the_clip() {
    let mut h = harness(bundled(), (1280.0, 800.0));
    analysed(&mut h);
    assert_eq!(h.state().title, "highway.mp4 — Trafficscope");
    let (k, o) = {
        let c = clip(&h);
        let r = c
            .store
            .records
            .iter()
            .find(|r| r.objects.iter().any(|o| o.detected && o.area > 800))
            .unwrap();
        let o = r
            .objects
            .iter()
            .find(|o| o.detected && o.area > 800)
            .unwrap()
            .clone();
        (r.frame_idx, o)
    };
    h.state_mut().command(Command::Time(TimeCommand::Seek(k)));
    h.step();
    shown(&mut h);
    h.step();
    let c = o.bbox.center();
    let pos = pixel_at(&h, c.0 as f32, c.1 as f32);
    h.get_by_label("View").click();
    h.run_steps(3);
    h.hover_at(pos);
    h.step();
    h.drag_at(pos);
    h.step();
    h.drop_at(pos);
    h.run_steps(3);
    assert_eq!(clip(&h).selected, None, "the click only closed the menu");
    // The next click selects.
    h.drag_at(pos);
    h.step();
    h.drop_at(pos);
    h.run_steps(2);
    assert_eq!(clip(&h).selected, Some(o.id));
    // The parameters panel: no MOG2 keys with the paper's model.
    h.key_press(Key::P);
    h.run_steps(2);
    assert_eq!(h.query_all_by_label("mog2_history").count(), 0);
    let mut p = clip(&h).params.clone();
    p.set("background_model", 1.0).unwrap();
    h.state_mut().command(Command::SetParams(p));
    h.run_steps(3);
    assert!(h.query_all_by_label("mog2_history").count() > 0);
}

/// The counts plot's place is kept before the first counts: the frame does not move or
/// rescale when they arrive (the placeholder was 5 px shorter than the plot, which made
/// `the_frame_stays_put_while_labelling` fail whenever the analysis got that far meanwhile).
#[test]
fn the_frame_stays_put_when_the_first_counts_arrive() {
    let mut h = app_harness(
        (1280.0, 800.0),
        StartOptions {
            source: Some(bundled()),
            frame_no: Some(100),
            ..Default::default()
        },
    );
    // Deterministic whatever the analysis's speed (it used to be asserted that no counts had
    // arrived yet, which a fast run broke): the whole clip analysed, its counts taken away
    // (the placeholder, as before the first counts), then given back.
    analysed(&mut h);
    shown(&mut h);
    let counts = std::mem::take(
        &mut h
            .state_mut()
            .clip
            .as_mut()
            .expect("a clip is open")
            .store
            .frame_counts,
    );
    assert!(!counts.is_empty(), "the analysis counted");
    h.run_steps(3);
    let before = clip(&h).image_rect.expect("drawn");
    h.state_mut()
        .clip
        .as_mut()
        .expect("a clip is open")
        .store
        .frame_counts = counts;
    h.run_steps(3);
    assert!(!clip(&h).store.frame_counts.is_empty());
    assert_eq!(clip(&h).image_rect, Some(before), "the frame moved");
}
