//! The last rough edges of the hands-on trial: the sweep's readout letting go of the
//! plot, the chooser's folders (each once, the last one used first, a new one made), a click
//! that closes a menu doing nothing else, the counts plot's values, the help in a small window.

use super::support::*;
use crate::app::*;
use egui::Key;
use egui_kittest::kittest::{NodeT, Queryable};
use egui_kittest::Harness;
use std::path::{Path, PathBuf};
use trafficscope::experiment::sweep::SweepRow;

fn harness(size: (f32, f32)) -> Harness<'static, TrafficscopeApp> {
    app_harness(
        size,
        StartOptions {
            source: Some(bundled()),
            ..Default::default()
        },
    )
}

/// The timeline slider's rect (the widest of the nodes named "Frame": the other is its text).
fn frame_slider(h: &Harness<'static, TrafficscopeApp>) -> egui::Rect {
    h.get_all_by_label("Frame")
        .map(|n| n.rect())
        .max_by(|a, b| a.width().total_cmp(&b.width()))
        .unwrap()
}

fn row(value: f64, total: u32) -> SweepRow {
    SweepRow {
        value,
        car: total,
        bike: 0,
        pedestrian: 0,
        total,
        f_measure: None,
        mota: None,
        idf1: None,
        hota: None,
        l_over_k: None,
        tp: None,
        fp: None,
        fn_: None,
        stage: None,
        frames_rerun: 0,
        seconds: 0.0,
    }
}

/// The labels shown that start with `prefix`.
fn labels_starting(h: &Harness<'static, TrafficscopeApp>, prefix: &str) -> Vec<String> {
    h.query_all_by_label_contains(prefix)
        // A label's text is its value in AccessKit.
        .filter_map(|n| {
            n.accesskit_node()
                .label()
                .or_else(|| n.accesskit_node().value())
        })
        .filter(|l| l.starts_with(prefix))
        .collect()
}

/// The readout names the point under the pointer while it is over the plot, and the
/// current value's once it leaves (it used to keep the point nearest the pointer's last x).
#[test]
fn the_sweep_readout_follows_the_pointer_and_lets_go_when_it_leaves() {
    let mut h = harness((1280.0, 1400.0));
    shown(&mut h);
    let c = clip(&h).params.get("c").unwrap();
    let rows = vec![row(c - 0.5, 10), row(c, 20), row(c + 0.5, 30)];
    *h.state().sweep.result.lock().unwrap() = Some(Ok(rows));
    h.key_press(Key::P);
    h.run_steps(2);
    h.get_by_label("Sweep").click();
    h.run_steps(3);
    let current = format!("current: c = {c}: ");
    assert_eq!(labels_starting(&h, &current).len(), 1, "before any hover");
    // The plot is above the readout, 160 points high.
    let readout = h.get_by_label_contains(&current).rect();
    let hint = h.get_by_label_contains("Click the plot").rect();
    let (y, right) = (readout.top() - 60.0, hint.left() + 250.0);
    h.hover_at(egui::pos2(right, y));
    h.run_steps(3);
    let hovered = labels_starting(&h, &format!("c = {}: ", c + 0.5));
    assert_eq!(hovered.len(), 1, "the hovered point: {hovered:?}");
    assert!(hovered[0].ends_with(" 30"), "{hovered:?}");
    // Out of the plot, to its left (over the frame): back to the current value, on the same
    // line (nothing below moves).
    h.hover_at(egui::pos2(200.0, 300.0));
    h.run_steps(3);
    assert_eq!(h.get_by_label_contains("Click the plot").rect(), hint);
    assert!(labels_starting(&h, &format!("c = {}: ", c - 0.5)).is_empty());
    assert_eq!(
        labels_starting(&h, &current).len(),
        1,
        "back to the current"
    );
    // Out of the window: the same.
    h.hover_at(egui::pos2(right, y));
    h.run_steps(2);
    h.remove_cursor();
    h.run_steps(3);
    assert_eq!(labels_starting(&h, &current).len(), 1, "the pointer gone");
}

fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap()
}

/// A folder reached by several paths (`..`, a link) is one shortcut.
#[test]
fn the_chooser_shows_each_folder_once_however_it_was_reached() {
    let dir = tempfile::tempdir().unwrap();
    let clips = dir.path().join("clips");
    std::fs::create_dir(&clips).unwrap();
    std::os::unix::fs::symlink(&clips, dir.path().join("link")).unwrap();
    let mut h = harness((1100.0, 720.0));
    h.step();
    h.state_mut().settings.recent_dirs = vec![
        clips.clone(),
        clips.join("..").join("clips"),
        dir.path().join("link"),
        dir.path().join("gone"),
    ];
    h.state_mut().command(Command::LoadGroundTruthDialog);
    // The window settles (its size is known after a pass or two).
    h.run_steps(6);
    assert!(h.state().chooser.is_some());
    assert_eq!(h.query_all_by_label("clips").count(), 1, "one chip");
    assert_eq!(h.query_all_by_label("link").count(), 0);
    assert_eq!(
        h.query_all_by_label("gone").count(),
        0,
        "a folder not there"
    );
    let chip = h.get_by_label("clips").rect().center();
    click_at(&mut h, chip);
    let text = h.state().chooser.as_ref().map(|c| c.text.clone());
    assert_eq!(text, Some(format!("{}/", canonical(&clips).display())));
}

/// Every dialog starts in the folder a file was last chosen in (kept in the settings),
/// not the clip's.
#[test]
fn the_chooser_starts_in_the_folder_used_last() {
    let dir = tempfile::tempdir().unwrap();
    let gt = dir.path().join("gt.json");
    let bundled_gt = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ground_truth/highway.json");
    std::fs::copy(bundled_gt, &gt).unwrap();
    let mut h = harness((1100.0, 720.0));
    shown(&mut h);
    h.state_mut().command(Command::LoadGroundTruthDialog);
    h.run_steps(2);
    retype(&mut h, "Path:", &gt.display().to_string());
    h.get_by_label("Open").click();
    h.run_steps(3);
    assert!(h.state().chooser.is_none(), "{:?}", h.state().chooser);
    assert_eq!(h.state().settings.last_dir, Some(canonical(dir.path())));
    let start = format!("{}/", canonical(dir.path()).display());
    for cmd in [Command::LoadGroundTruthDialog, Command::OpenFileDialog] {
        h.state_mut().command(cmd);
        h.run_steps(2);
        let text = h.state().chooser.as_ref().map(|c| c.text.clone());
        assert_eq!(text, Some(start.clone()), "starts in the folder used last");
        h.get_by_label("Cancel").click();
        h.run_steps(2);
    }
    // A save proposes its file there too.
    h.state_mut().command(Command::SaveParamsDialog);
    h.run_steps(2);
    let text = h.state().chooser.as_ref().map(|c| c.text.clone());
    assert_eq!(text, Some(format!("{start}highway-params.json")));
}

/// "New folder" makes a folder where the chooser is and goes into it (a save keeps its
/// file name); an existing name and a folder that cannot be written are refused with a message.
#[test]
fn the_chooser_makes_a_new_folder_and_says_why_it_cannot() {
    use std::os::unix::fs::PermissionsExt;
    let (dir, _copy) = clip_in_tempdir();
    let mut h = harness((1100.0, 720.0));
    shown(&mut h);
    h.state_mut().command(Command::SaveParamsDialog);
    h.run_steps(2);
    let file = format!("{}/p.json", dir.path().display());
    retype(&mut h, "Path:", &file);
    h.get_by_label("New folder").click();
    h.run_steps(2);
    h.get_by_label("Folder name:").type_text("exports");
    h.step();
    h.get_by_label("Create").click();
    h.run_steps(2);
    let made = dir.path().join("exports");
    assert!(
        made.is_dir(),
        "{:?}",
        h.state().chooser.as_ref().map(|c| &c.error)
    );
    let text = h.state().chooser.as_ref().map(|c| c.text.clone());
    assert_eq!(text, Some(made.join("p.json").display().to_string()));
    // The same name again, in the same folder: refused.
    retype(&mut h, "Path:", &file);
    h.get_by_label("New folder").click();
    h.run_steps(2);
    h.get_by_label("Folder name:").type_text("exports");
    h.step();
    h.get_by_label("Create").click();
    h.run_steps(2);
    let error = h.state().chooser.as_ref().and_then(|c| c.error.clone());
    assert!(
        error
            .as_deref()
            .is_some_and(|e| e.contains("already a folder named \"exports\"")),
        "{error:?}"
    );
    h.get_by_label_contains("already a folder named");
    // A folder the user cannot write.
    let ro = dir.path().join("ro");
    std::fs::create_dir(&ro).unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    retype(&mut h, "Path:", &format!("{}/p.json", ro.display()));
    h.get_by_label("Folder name:").click();
    h.step();
    h.key_press_modifiers(egui::Modifiers::COMMAND, Key::A);
    h.step();
    h.get_by_label("Folder name:").type_text("sub");
    h.step();
    h.get_by_label("Create").click();
    h.run_steps(2);
    let error = h.state().chooser.as_ref().and_then(|c| c.error.clone());
    assert!(
        error.as_deref().is_some_and(|e| e.contains("cannot write")),
        "{error:?}"
    );
    assert!(!ro.join("sub").exists());
    // Escape closes the name field (and its message), not the chooser.
    h.key_press(Key::Escape);
    h.run_steps(2);
    assert!(h.query_by_label("Folder name:").is_none());
    assert!(h.state().chooser.is_some(), "the chooser stays");
    assert_eq!(
        h.state().chooser.as_ref().and_then(|c| c.error.clone()),
        None
    );
    // Into the new folder, and saved there.
    retype(&mut h, "Path:", &made.join("p.json").display().to_string());
    h.get_by_label("Save").click();
    h.run_steps(3);
    assert!(
        made.join("p.json").is_file(),
        "{:?}",
        h.state().error_text()
    );
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
}

/// The click that closes a menu (pressed outside it) does nothing to what is beneath:
/// no seek on the timeline, no button pressed; the next click does.
#[test]
fn a_click_that_closes_a_menu_does_nothing_beneath() {
    let mut h = harness((1280.0, 800.0));
    analysed(&mut h);
    shown(&mut h);
    let slider = frame_slider(&h);
    let on_slider = egui::pos2(slider.left() + slider.width() * 0.5, slider.center().y);
    h.get_by_label("File").click();
    h.run_steps(3);
    assert!(egui::Popup::is_any_open(&h.ctx), "the File menu opened");
    click_at(&mut h, on_slider);
    assert!(
        !egui::Popup::is_any_open(&h.ctx),
        "the click closed the menu"
    );
    assert_eq!(clip(&h).time.frame_idx, 0, "and did not seek");
    // A button under the closing click is not pressed either.
    let plus10 = h.get_by_label("+10").rect().center();
    h.get_by_label("View").click();
    h.run_steps(3);
    assert!(egui::Popup::is_any_open(&h.ctx), "the View menu opened");
    click_at(&mut h, plus10);
    assert!(!egui::Popup::is_any_open(&h.ctx));
    assert_eq!(clip(&h).time.frame_idx, 0, "+10 was not pressed");
    // With no menu open, a click acts again.
    click_at(&mut h, plus10);
    assert_eq!(clip(&h).time.frame_idx, 10);
    click_at(&mut h, on_slider);
    assert!(clip(&h).time.frame_idx > 100, "the slider seeks");
}

/// The counts plot writes its whole counts (the grid's values, inside the plot at its
/// left edge) and reads out the counts of the frame under the pointer.
#[test]
fn the_counts_plot_shows_its_counts_and_reads_out_the_frame_under_the_pointer() {
    let mut h = harness((1280.0, 800.0));
    analysed(&mut h);
    shown(&mut h);
    h.run_steps(2);
    let legend = h.get_by_label("cars in frame").rect();
    let slider = frame_slider(&h);
    let mut values: Vec<(u32, f32)> = Vec::new();
    for s in &h.output().shapes {
        if let egui::Shape::Text(t) = &s.shape {
            let Ok(v) = t.galley.text().trim().parse::<u32>() else {
                continue;
            };
            let inside = t.pos.y > legend.bottom() && t.pos.y < slider.top();
            if inside && (t.pos.x - slider.left()).abs() < 20.0 {
                values.push((v, t.pos.y));
            }
        }
    }
    assert!(values.len() >= 2, "the y values: {values:?}");
    // Higher counts higher up.
    values.sort_by_key(|v| v.0);
    assert!(values.windows(2).all(|w| w[1].1 < w[0].1), "{values:?}");
    // The hover readout: the counts of the frame under the pointer.
    let y = legend.bottom() + 30.0;
    h.hover_at(egui::pos2(slider.left() + slider.width() * 0.5, y));
    h.run_steps(4);
    let readout = labels_starting(&h, "frame ");
    let mut readout: Vec<_> = readout.iter().filter(|l| l.contains(" car")).collect();
    readout.dedup();
    assert_eq!(readout.len(), 1, "{readout:?}");
    assert!(readout[0].contains("bike") && readout[0].contains("pedestrian"));
}

/// The help fits a small window (800×500) and scrolls to its last line.
#[test]
fn the_help_fits_a_small_window_and_scrolls() {
    let mut h = harness((800.0, 500.0));
    shown(&mut h);
    h.key_press(Key::F1);
    h.run_steps(4);
    assert!(h.state().help_open);
    let screen = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(800.0, 500.0));
    let window = h
        .ctx
        .memory(|m| m.area_rect(egui::Id::unique(crate::app::panels::HELP_WINDOW)))
        .expect("the help window");
    assert!(screen.contains_rect(window), "{window:?} in {screen:?}");
    let last = crate::app::labels::LABEL_SHORTCUTS.last().unwrap().0;
    let before = h.get_by_label(last).rect();
    assert!(
        before.top() > window.bottom(),
        "the last line is below: {before:?}"
    );
    for _ in 0..20 {
        h.hover_at(window.center());
        h.event(egui::Event::MouseWheel {
            unit: egui::MouseWheelUnit::Point,
            delta: egui::vec2(0.0, -200.0),
            modifiers: egui::Modifiers::NONE,
            phase: egui::TouchPhase::Move,
            source: egui::MouseWheelSource::Unknown,
        });
        h.step();
    }
    h.run_steps(3);
    let after = h.get_by_label(last).rect();
    assert!(
        window.contains_rect(after),
        "scrolled into the window: {after:?} in {window:?}"
    );
}

/// With the default preset, the parameters panel says what the clip's scene measured and which
/// values the run used instead of the sliders'.
#[test]
fn the_parameters_panel_shows_what_the_scene_measured_and_changed() {
    // Tall enough for the Background sliders to be drawn below the sweep and tuning.
    let mut h = app_harness(
        (1100.0, 2400.0),
        StartOptions {
            source: Some(bundled()),
            params: Some(Params::recommended()),
            show_params_panel: true,
            ..Default::default()
        },
    );
    analysed(&mut h);
    h.run_steps(3);
    // The bundled clip is darker than PETS in its exposure: the std floor is lowered.
    let m = clip(&h).store.scene.expect("the run measured the scene");
    let p = clip(&h).params.clone();
    let (_, a) = m.adapt(
        &p.clone()
            .at_frame_size(clip(&h).info.width, clip(&h).info.height),
    );
    let floor = a
        .changes
        .iter()
        .find(|c| c.key == "min_std")
        .expect("the bundled clip's floor is lowered");
    let beside = format!("-> {:.2}", floor.to);
    assert!(
        h.query_by_label(&beside).is_some(),
        "no {beside:?} beside the min_std slider"
    );
    let header = match a.changes.len() {
        1 => "The clip's scene: 1 value relaxed".to_string(),
        n => format!("The clip's scene: {n} values relaxed"),
    };
    h.get_by_label(&header).click();
    h.run_steps(3);
    h.get_by_label_contains("background median grey");
    h.get_by_label_contains("adapt_to_scene: min_std 20 ->");
}

/// The controls after the frame number stay put: neither a frame number a digit longer nor
/// "Pause" in place of "Play" moves them (a second trial found "Go to:" jumping sideways).
#[test]
fn the_playback_controls_stay_put_as_the_frame_number_grows_and_play_starts() {
    let mut h = harness((1280.0, 800.0));
    analysed(&mut h);
    h.run_steps(2);
    let at = |h: &Harness<'static, TrafficscopeApp>| h.get_by_label("Go to:").rect();
    let first = at(&h);
    h.get_by_label("Last").click();
    h.run_steps(3);
    assert!(h.query_by_label_contains("frame 700 / 700").is_some());
    assert_eq!(at(&h), first, "a longer frame number moved the controls");
    h.get_by_label("First").click();
    h.run_steps(2);
    h.get_by_label("Play").click();
    h.run_steps(2);
    assert!(h.query_by_label("Pause").is_some());
    assert_eq!(at(&h), first, "Pause in place of Play moved the controls");
    h.get_by_label("Pause").click();
    h.run_steps(2);
}

/// At 800×500 the side panel's table and filter buttons fit the panel (the counts table's
/// long words had widened its contents: "pedestrians" and the Pedestrians filter ran off the
/// window's right edge).
#[test]
fn the_side_panel_fits_a_small_window() {
    let mut h = harness((800.0, 500.0));
    analysed(&mut h);
    h.run_steps(3);
    let right = |h: &Harness<'static, TrafficscopeApp>, label: &str| {
        h.get_all_by_label(label)
            .map(|n| n.rect().right())
            .fold(f32::MIN, f32::max)
    };
    for label in ["Pedestrians", "Groups", "bikes"] {
        let r = right(&h, label);
        assert!(r <= 800.0, "{label} ends at x {r}, beyond the window");
    }
    assert!(h.query_by_label("peds").is_some());
    // A wide window keeps the whole words.
    let mut wide = harness((1400.0, 800.0));
    analysed(&mut wide);
    wide.run_steps(3);
    assert!(wide.query_by_label("pedestrians").is_some());
    assert!(wide.query_by_label("counted so far").is_some());
}

/// The camera-motion plot of a stabilised clip lines up with the timeline's slider: a click on
/// it above a point of the slider goes to that point's frame (it had a y axis and margins of
/// its own, and a click at frame 350 of the slider went some 30 frames off).
#[test]
fn the_motion_plot_lines_up_with_the_timeline() {
    use trafficscope::params::StabilizeKind;
    let mut h = harness((1280.0, 900.0));
    analysed(&mut h);
    let p = Params {
        stabilize: StabilizeKind::Translation,
        ..clip(&h).params.clone()
    };
    h.state_mut().command(Command::SetParams(p));
    h.step();
    step_until(&mut h, "the stabilised run", |app| {
        app.clip
            .as_ref()
            .is_some_and(|c| c.store.finished && c.store.ran.is_some_and(|r| r.background > 0))
    });
    h.run_steps(3);
    let n = clip(&h).info.frame_count;
    let slider = frame_slider(&h);
    let legend = h.get_by_label("camera shift x (px)").rect();
    for target in [100usize, 350, 600] {
        // The slider's handle travels its width less the handle's own.
        let r = slider.height() / 2.0;
        let x =
            slider.left() + r + (target - 1) as f32 / (n - 1) as f32 * (slider.width() - 2.0 * r);
        click_at(&mut h, egui::pos2(x, legend.bottom() + 25.0));
        h.run_steps(2);
        let at = clip(&h).time.frame_idx + 1;
        assert!(
            at.abs_diff(target) <= 4,
            "a click on the motion plot above frame {target} of the slider went to frame {at}"
        );
    }
}

/// The selected label's Propagate row wraps inside the side panel (at 1280×800 "forward (F)"
/// ran past the window's right edge).
#[test]
fn the_propagate_buttons_stay_inside_the_side_panel() {
    let (_dir, copy) = clip_in_tempdir();
    let mut h = app_harness(
        (1280.0, 800.0),
        StartOptions {
            source: Some(copy),
            label_mode: true,
            ..Default::default()
        },
    );
    shown(&mut h);
    h.step();
    drag_pixels(&mut h, (100.0, 100.0), (160.0, 150.0));
    h.run_steps(3);
    let r = h.get_by_label("forward (F)").rect();
    assert!(r.right() <= 1280.0, "forward (F) ends at x {}", r.right());
}
