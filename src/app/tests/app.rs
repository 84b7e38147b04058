//! egui_kittest scenarios driving the real app on the bundled clip: each asserts on the app's
//! state (and a few render small snapshots headless on lavapipe).

use super::support::*;
use crate::app::settings::Overlay;
use crate::app::*;
use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use std::path::PathBuf;

fn harness(source: PathBuf) -> Harness<'static, TrafficscopeApp> {
    app_harness(
        (1100.0, 720.0),
        StartOptions {
            source: Some(source),
            ..Default::default()
        },
    )
}

#[test]
fn the_app_starts_with_the_best_measured_preset() {
    let mut h = default_app_harness(bundled());
    h.step();
    assert_eq!(clip(&h).params, trafficscope::Params::recommended());
    assert_ne!(clip(&h).params, trafficscope::Params::paper());
    analysed(&mut h);
    // On the bundled highway clip (cars only) it counts no pedestrian or bike.
    let t = clip(&h).store.totals;
    assert!(t.car > 0 && t.bike == 0 && t.pedestrian == 0, "{t:?}");
}

#[test]
fn opens_the_bundled_clip_and_analyses_it_in_the_background() {
    let mut h = harness(bundled());
    h.step();
    // The UI runs while the analysis is still going.
    assert_eq!(clip(&h).info.frame_count, 700);
    analysed(&mut h);
    let c = clip(&h);
    assert_eq!(c.store.frames_done(), 700);
    assert!(
        c.store.totals.car > 10,
        "cars are counted: {:?}",
        c.store.totals
    );
    assert!(!c.store.objects.is_empty());
    h.get_by_label_contains("Analysed 700 frames");
}

#[test]
fn play_pause_step_and_scrub_are_frame_exact() {
    let mut h = harness(bundled());
    analysed(&mut h);
    shown(&mut h);
    h.get_by_label("Play").click();
    h.step();
    assert!(clip(&h).time.playing);
    step_until(&mut h, "playback to advance", |a| {
        a.clip.as_ref().unwrap().time.frame_idx >= 5
    });
    h.get_by_label("Pause").click();
    h.step();
    assert!(!clip(&h).time.playing);
    let k = clip(&h).time.frame_idx;
    h.key_press(Key::ArrowRight);
    h.step();
    assert_eq!(clip(&h).time.frame_idx, k + 1);
    h.key_press_modifiers(Modifiers::SHIFT, Key::ArrowRight);
    h.step();
    assert_eq!(clip(&h).time.frame_idx, k + 11);
    h.key_press(Key::ArrowLeft);
    h.step();
    assert_eq!(clip(&h).time.frame_idx, k + 10);
    h.get_by_label("+10").click();
    h.step();
    assert_eq!(clip(&h).time.frame_idx, k + 20);
    // Presses that reach one frame (a slow frame, quick taps) each count: three Right and two
    // Shift+Left in one frame's input.
    let press = |key: Key, modifiers: Modifiers| egui::Event::Key {
        key,
        physical_key: None,
        pressed: true,
        repeat: false,
        modifiers,
    };
    let events = &mut h.input_mut().events;
    events.extend(std::iter::repeat_n(
        press(Key::ArrowRight, Modifiers::NONE),
        3,
    ));
    events.extend(std::iter::repeat_n(
        press(Key::ArrowLeft, Modifiers::SHIFT),
        2,
    ));
    h.step();
    assert_eq!(clip(&h).time.frame_idx, k + 3);
    h.input_mut().events.extend(std::iter::repeat_n(
        press(Key::ArrowRight, Modifiers::NONE),
        17,
    ));
    h.step();
    assert_eq!(clip(&h).time.frame_idx, k + 20);
    h.key_press(Key::End);
    h.step();
    assert_eq!(clip(&h).time.frame_no(), 700);
    h.key_press(Key::Home);
    h.step();
    assert_eq!(clip(&h).time.frame_idx, 0);
    // Type a frame number.
    let field = h.get_by_label("Go to:");
    field.click();
    field.type_text("437");
    h.step();
    h.key_press(Key::Enter);
    h.step();
    h.step();
    assert_eq!(clip(&h).time.frame_no(), 437);
    // Scrub backwards and forwards; whatever the path, the pixels on screen are the frame's.
    let mut reference = trafficscope::video::VideoFileSource::open(&bundled()).unwrap();
    use trafficscope::video::FrameSource;
    for k in [436usize, 600, 12, 13, 350, 699] {
        h.state_mut().command(Command::Time(TimeCommand::Seek(k)));
        h.step();
        shown(&mut h);
        let (idx, img) = clip(&h).shown.clone().unwrap();
        assert_eq!(idx, k);
        assert!(
            *img == reference.read_frame(k).unwrap(),
            "frame {} on screen differs from the decoded frame",
            k + 1
        );
    }
    // Speed and loop.
    h.key_press(Key::CloseBracket);
    h.step();
    assert_eq!(clip(&h).time.speed, 2.0);
    h.key_press(Key::L);
    h.step();
    assert!(clip(&h).time.looping);
}

#[test]
fn each_overlay_toggles_by_key_and_menu() {
    let mut h = harness(bundled());
    h.step();
    for (key, o) in [
        (Key::M, Overlay::Mask),
        (Key::B, Overlay::Boxes),
        (Key::T, Overlay::Trajectories),
        (Key::K, Overlay::Predictions),
        (Key::J, Overlay::Links),
        (Key::G, Overlay::GroundTruth),
    ] {
        let before = h.state().settings.overlays.get(o);
        h.key_press(key);
        h.step();
        assert_eq!(h.state().settings.overlays.get(o), !before, "{o:?}");
    }
    h.get_by_label("View").click();
    h.run_steps(3);
    h.get_by_label("Trajectories (T)").click();
    h.step();
    assert!(
        h.state().settings.overlays.trajectories,
        "menu checkbox toggles it back on"
    );
    h.key_press(Key::F1);
    h.step();
    assert!(h.state().help_open);
    h.get_by_label("Keyboard shortcuts");
    h.key_press(Key::Escape);
    h.step();
    assert!(!h.state().help_open);
}

#[test]
fn selecting_an_object_by_click_and_from_the_list() {
    let mut h = harness(bundled());
    analysed(&mut h);
    // A frame with a detected car, and the car's position on screen.
    let (k, id, centre) = {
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
            .unwrap();
        (r.frame_idx, o.id, o.bbox.center())
    };
    h.state_mut().command(Command::Time(TimeCommand::Seek(k)));
    h.step();
    shown(&mut h);
    h.step();
    let rect = clip(&h).image_rect.unwrap();
    let scale = rect.width() / 320.0;
    let pos = rect.min + egui::Vec2::new(centre.0 as f32 * scale, centre.1 as f32 * scale);
    h.hover_at(pos);
    h.step();
    assert_eq!(clip(&h).hovered, Some(id));
    h.drag_at(pos);
    h.step();
    h.drop_at(pos);
    h.step();
    h.step();
    assert_eq!(clip(&h).selected, Some(id), "clicking the car selects it");
    h.get_by_label_contains("aspect ratio");
    // The object list: pick the first pedestrian-or-other object and jump to its first frame.
    let (other, first) = {
        let c = clip(&h);
        let o = c.store.objects.values().find(|o| o.id != id).unwrap();
        (o.id, o.first_frame_idx)
    };
    h.get_by_label_contains(&format!("#{other} ")).click();
    h.step();
    h.step();
    assert_eq!(clip(&h).selected, Some(other));
    assert_eq!(clip(&h).time.frame_idx, first);
    h.key_press(Key::Escape);
    h.step();
    assert_eq!(clip(&h).selected, None);
}

#[test]
fn a_clip_that_cannot_be_opened_shows_an_error_and_the_app_keeps_running() {
    let mut h = harness(PathBuf::from("/no/such/clip.mp4"));
    h.step();
    let err = h.state().error_text().expect("an error is shown");
    assert!(err.contains("/no/such/clip.mp4"), "{err}");
    h.get_by_label_contains("no such file");
    assert!(h.state().clip.is_none());
    // Not a video.
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("notes.mp4");
    std::fs::write(&junk, b"this is not a video").unwrap();
    h.state_mut().command(Command::Open(junk));
    h.step();
    h.step();
    assert!(h
        .state()
        .error_text()
        .as_ref()
        .unwrap()
        .contains("notes.mp4"));
    // Both errors are shown (the second does not replace the first).
    h.get_by_label_contains("no such file");
    h.get_by_label("Dismiss all").click();
    h.step();
    h.step();
    assert!(h.state().error_text().is_none());
    // And a good clip still opens afterwards.
    h.state_mut().command(Command::Open(bundled()));
    h.step();
    h.step();
    assert!(h.state().clip.is_some());
    assert!(h.state().error_text().is_none());
}

#[test]
fn going_to_a_frame_outside_the_clip_is_refused() {
    let mut h = harness(bundled());
    h.step();
    h.state_mut().command(Command::GoTo(701));
    h.step();
    assert!(h
        .state()
        .error_text()
        .as_ref()
        .unwrap()
        .contains("frames 1 to 700"));
    assert_eq!(clip(&h).time.frame_idx, 0);
}

/// Small snapshots of the view, rendered headless with wgpu (lavapipe here). Regenerate with
/// `UPDATE_SNAPSHOTS=1 cargo test --bin trafficscope snapshot`.
#[test]
fn snapshot_of_the_view_with_overlays() {
    let mut h = Harness::builder()
        .with_size(egui::Vec2::new(760.0, 520.0))
        .wgpu()
        .build_eframe(|cc| {
            TrafficscopeApp::new(
                cc,
                StartOptions {
                    source: Some(bundled()),
                    ground_truth: Some(
                        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ground_truth/highway.json"),
                    ),
                    params: Some(trafficscope::Params::paper()),
                    frame_no: Some(630),
                    fresh_settings: true,
                    ..Default::default()
                },
            )
        });
    analysed(&mut h);
    shown(&mut h);
    {
        let app = h.state_mut();
        app.settings.overlays.predictions = true;
        app.settings.show_side_panel = false;
        // The analysis time varies from run to run; the picture should not.
        app.clip.as_mut().unwrap().store.seconds = 0.0;
    }
    assert!(
        clip(&h).ground_truth.is_some(),
        "{:?}",
        h.state().error_text()
    );
    h.run_steps(3);
    h.snapshot("view_frame_630_overlays");
    h.key_press(Key::F1);
    h.run_steps(3);
    h.snapshot("help_overlay");
}

/// Waits for the re-run that started from `from` to finish; returns what it ran.
fn finished_run(
    h: &mut Harness<'static, TrafficscopeApp>,
    from: trafficscope::params::Stage,
) -> trafficscope::analysis::StagesRan {
    step_until(h, "the re-analysis", |a| {
        a.clip
            .as_ref()
            .map(|c| c.store.finished && c.store.from == Some(from))
            .unwrap_or(false)
    });
    clip(h).store.ran.expect("a finished run says what it ran")
}

#[test]
fn parameter_changes_rerun_only_their_stages_and_preview_at_once() {
    use trafficscope::params::Stage;
    let mut h = harness(bundled());
    analysed(&mut h);
    h.key_press(Key::P);
    h.run_steps(2);
    assert!(h.state().settings.show_params_panel);
    assert!(h.get_all_by_label("min_area").count() >= 1);
    h.get_by_label("Background");
    // A frame with moving cars.
    h.state_mut().command(Command::Time(TimeCommand::Seek(629)));
    h.step();
    shown(&mut h);
    let n = clip(&h).info.frame_count;
    let before_mask = clip(&h).store.record(629).unwrap().mask.clone();

    // Detection: the preview is there at once (exact), then only detection and tracking re-run.
    let p = Params {
        min_area: 1500,
        ..clip(&h).params.clone()
    };
    h.state_mut().command(Command::SetParams(p));
    h.step();
    let pv = clip(&h)
        .preview
        .clone()
        .expect("a preview right after the change");
    assert!(pv.exact && pv.frame_idx == 629);
    assert_ne!(pv.mask, before_mask, "the preview shows the new parameters");
    assert!(pv.millis < 200.0, "preview took {} ms", pv.millis);
    let ran = finished_run(&mut h, Stage::Detection);
    assert_eq!((ran.background, ran.detection, ran.tracking), (0, n, n));
    assert_eq!(
        clip(&h).store.record(629).unwrap().mask,
        pv.mask,
        "the re-run agrees with the preview"
    );

    // Tracking: only tracking.
    let p = Params {
        search_window: 12.0,
        ..clip(&h).params.clone()
    };
    h.state_mut().command(Command::SetParams(p));
    h.step();
    let ran = finished_run(&mut h, Stage::Tracking);
    assert_eq!((ran.background, ran.detection, ran.tracking), (0, 0, n));

    // Recognition: reclassified at once, nothing re-run.
    let p = Params {
        car_max_ratio: 1.45,
        ..clip(&h).params.clone()
    };
    h.state_mut().command(Command::SetParams(p));
    h.step();
    let ran = clip(&h).store.ran.unwrap();
    assert_eq!((ran.background, ran.detection, ran.tracking), (0, 0, 0));
    assert!(ran.recognition > 0);

    // Background: everything, with an (approximate) preview from the model after initialisation.
    let p = Params {
        c: 3.0,
        ..clip(&h).params.clone()
    };
    h.state_mut().command(Command::SetParams(p));
    h.step();
    let pv = clip(&h)
        .preview
        .clone()
        .expect("a preview of a background change");
    assert!(!pv.exact);
    let ran = finished_run(&mut h, Stage::Background);
    assert_eq!((ran.background, ran.detection, ran.tracking), (n, n, n));

    // An invalid set is refused with a message, and nothing changes.
    let bad = Params {
        c: -1.0,
        ..clip(&h).params.clone()
    };
    h.state_mut().command(Command::SetParams(bad));
    h.step();
    assert!(h.state().error_text().as_ref().unwrap().contains("`c`"));
    assert_eq!(clip(&h).params.c, 3.0);
}

#[test]
fn with_stabilize_on_the_motion_is_shown_and_detection_changes_rerun_from_the_background() {
    use trafficscope::params::{StabilizeKind, Stage};
    let mut h = harness(bundled());
    analysed(&mut h);
    let n = clip(&h).info.frame_count;
    let p = Params {
        stabilize: StabilizeKind::Translation,
        ..clip(&h).params.clone()
    };
    h.state_mut().command(Command::SetParams(p));
    h.step();
    assert!(
        clip(&h).preview.is_none(),
        "no one-frame preview while stabilising"
    );
    let ran = finished_run(&mut h, Stage::Background);
    assert_eq!((ran.background, ran.detection, ran.tracking), (n, n, n));
    assert!(clip(&h).store.records.iter().all(|r| r.motion.is_some()));
    h.state_mut().command(Command::Time(TimeCommand::Seek(300)));
    h.step();
    shown(&mut h);
    h.run_steps(2);
    assert!(h.query_by_label_contains("camera motion: shift").is_some());
    // The frame's fit (reliable or not, with its residual) and the motion plot's legend.
    let fit = clip(&h)
        .store
        .record(300)
        .and_then(|r| r.motion_fit)
        .unwrap();
    let word = if fit.reliable {
        "reliable —"
    } else {
        "UNRELIABLE —"
    };
    assert!(h.query_by_label_contains(word).is_some(), "{fit:?}");
    assert!(h.query_by_label_contains("corners agree").is_some());
    assert!(h.query_by_label_contains("camera shift x (px)").is_some());
    // A detection change re-runs from the background while stabilising.
    let p = Params {
        min_area: 1500,
        ..clip(&h).params.clone()
    };
    h.state_mut().command(Command::SetParams(p));
    h.step();
    assert!(clip(&h).preview.is_none());
    let ran = finished_run(&mut h, Stage::Background);
    assert_eq!((ran.background, ran.detection, ran.tracking), (n, n, n));
}

#[test]
fn a_b_pin_toggle_and_differences() {
    use trafficscope::params::Stage;
    let mut h = harness(bundled());
    analysed(&mut h);
    h.key_press(Key::P);
    h.run_steps(2);
    h.get_by_label("Pin as A").click();
    h.step();
    assert!(clip(&h).pinned.is_some());
    // B: a larger minimum area loses the small cars.
    let p = Params {
        min_area: 1200,
        ..clip(&h).params.clone()
    };
    h.state_mut().command(Command::SetParams(p));
    h.step();
    finished_run(&mut h, Stage::Detection);
    h.run_steps(2);
    let cmp = clip(&h).comparison.as_ref().expect("A and B compared");
    assert!(!cmp.diffs.is_empty());
    let frame = cmp.diffs[0].frame_idx;
    assert!(cmp
        .diffs
        .iter()
        .flat_map(|d| &d.differences)
        .any(|d| matches!(
            d,
            trafficscope::experiment::compare::Difference::OnlyA { .. }
        )));
    // Scores with the bundled ground truth (loaded with the clip).
    assert!(
        cmp.a.is_some() && cmp.b.is_some(),
        "ground truth loaded: {:?}",
        clip(&h).ground_truth_path
    );
    h.get_by_label_contains("min_area: 200 -> 1200");
    // Toggle the view between A and B.
    h.key_press(Key::V);
    h.step();
    assert!(clip(&h).show_pinned);
    h.key_press(Key::V);
    h.step();
    assert!(!clip(&h).show_pinned);
    // A difference is a click away.
    h.get_by_label_contains(&format!("frame {}: ", frame + 1))
        .click();
    h.run_steps(2);
    assert_eq!(clip(&h).time.frame_idx, frame);
}

#[test]
fn a_sweep_runs_in_the_background_and_plots_each_value() {
    let mut h = harness(bundled());
    analysed(&mut h);
    h.key_press(Key::P);
    h.run_steps(2);
    h.state_mut().command(Command::SweepSettings {
        param: "min_area".into(),
        from: 0.0,
        to: 0.0,
        step: 0.0,
        score: crate::app::sweep_panel::Score::Mota,
    });
    h.step();
    // A new parameter gets a range around its value (200): 100 … 300.
    let s = &h.state().sweep;
    assert_eq!((s.param.as_str(), s.from, s.to), ("min_area", 100.0, 300.0));
    h.get_by_label("Sweep").click();
    h.run_steps(2);
    h.get_by_label("Run sweep").click();
    h.step();
    assert!(h.state().sweep.running);
    step_until(&mut h, "the sweep", |a| !a.sweep.running);
    let rows = h
        .state()
        .sweep
        .result
        .lock()
        .unwrap()
        .clone()
        .unwrap()
        .unwrap();
    assert_eq!(rows.len(), 9, "100, 125, … 300");
    // Only detection re-ran (and nothing for the current value, 200); every value is scored.
    for r in &rows {
        let expected = if r.value == 200.0 {
            None
        } else {
            Some(trafficscope::params::Stage::Detection)
        };
        assert_eq!(r.stage, expected, "{r:?}");
        assert!(r.mota.is_some());
    }
    h.get_by_label_contains("Click the plot");
}

#[test]
fn the_evaluation_window_shows_the_a_l_table_as_eval_computes_it() {
    let mut h = harness(bundled());
    analysed(&mut h);
    assert!(
        clip(&h).ground_truth.is_some(),
        "ground_truth/highway.json loads with the clip"
    );
    h.key_press(Key::E);
    h.run_steps(3);
    assert!(h.state().eval.open);
    h.get_by_label("Export CSV…");
    let report = super::support::report(h.state_mut())
        .cloned()
        .unwrap()
        .unwrap();
    assert_eq!(
        (
            report.window.first,
            report.window.last,
            report.per_frame.len()
        ),
        (470, 700, 231)
    );
    // The same numbers as `trafficscope eval` on a tracks file written from these results.
    let dir = tempfile::tempdir().unwrap();
    let tracks = dir.path().join("tracks.txt");
    let mut text = String::new();
    for r in &clip(&h).store.records {
        for o in r.objects.iter().filter(|o| o.detected) {
            let b = o.bbox;
            text.push_str(&format!(
                "{},{},{},{},{},{},1,{},-1,-1\n",
                r.frame_idx + 1,
                o.id,
                b.x,
                b.y,
                b.w,
                b.h,
                o.class.mot_id()
            ));
        }
    }
    std::fs::write(&tracks, text).unwrap();
    let gt_path = clip(&h).ground_truth_path.clone().unwrap();
    // What `trafficscope eval --gt GT --pred tracks.txt` computes: the files read back, the
    // ground truth's window.
    let opts = trafficscope::ground_truth::ReadOptions::default();
    let gt = trafficscope::ground_truth::read_ground_truth(&gt_path, &opts).unwrap();
    let pred = trafficscope::ground_truth::read_predictions(&tracks, &opts).unwrap();
    let cli = trafficscope::eval::evaluate(&gt, &pred, &trafficscope::eval::EvalOptions::default())
        .unwrap();
    assert_eq!(cli.total, report.total);
    assert_eq!(cli.per_frame, report.per_frame);
    assert!(
        (cli.clear.mota - report.clear.mota).abs() < 1e-12
            && (cli.clear.idf1 - report.clear.idf1).abs() < 1e-12
    );
    // Counting accuracy: the objects counted in the window against the ground truth's.
    assert_eq!(cli.counts, report.counts);
    h.get_by_label_contains(&format!(
        "Objects in the window: counted {} of {}",
        report.counts.pred.total, report.counts.gt.total
    ));
    // A row of the table is a click away.
    h.get_by_label("472").click();
    h.run_steps(2);
    assert_eq!(clip(&h).time.frame_no(), 472);
}

#[test]
fn the_a_l_table_scrolls_to_the_frame_shown() {
    let mut h = harness(bundled());
    analysed(&mut h);
    h.key_press(Key::E);
    h.run_steps(3);
    // The window is frames 470–700: row k is frame 470 + k.
    let rows = |h: &Harness<'static, TrafficscopeApp>| h.state().eval.table.rows.clone();
    assert!(rows(&h).contains(&0), "{:?}", rows(&h));
    for frame in [650, 480, 700] {
        h.state_mut().command(Command::GoTo(frame));
        h.run_steps(3);
        assert!(
            rows(&h).contains(&(frame - 470)),
            "frame {frame}: rows {:?} shown",
            rows(&h)
        );
    }
}
