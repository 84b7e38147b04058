//! What every kittest scenario needs: the app on a clip in a harness, stepping it until
//! something holds, and the open clip.

use crate::app::{Clip, StartOptions, TrafficscopeApp};
use egui_kittest::Harness;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use trafficscope::Params;

/// A clip of `../shared/data` (its folder, e.g. `pets2009-s2l1`), or `None` where it is not
/// there (a user's clone): CI has `../shared`, so there its absence fails the test.
pub fn shared_data(name: &str) -> Option<PathBuf> {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data")
        .join(name);
    if data.is_dir() {
        return Some(data);
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "{} is missing on CI",
        data.display()
    );
    eprintln!("skipped: {} is not there", data.display());
    None
}

/// The app on the bundled clip, with nothing else given, in a window of `size`.
pub fn bundled_harness(size: (f32, f32)) -> Harness<'static, TrafficscopeApp> {
    app_harness(
        size,
        StartOptions {
            source: Some(bundled()),
            ..Default::default()
        },
    )
}

/// The bundled clip in the repository.
pub fn bundled() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/highway.mp4")
}

/// The real app, started with `start` (fresh settings), in a window of `size` points. With no
/// parameters in `start`, the paper's method (`--preset paper`): the scenarios' expected
/// figures are the paper's; the app's own default is checked on its own.
pub fn app_harness(size: (f32, f32), start: StartOptions) -> Harness<'static, TrafficscopeApp> {
    Harness::builder()
        .with_size(egui::Vec2::new(size.0, size.1))
        .build_eframe(move |cc| {
            TrafficscopeApp::new(
                cc,
                StartOptions {
                    fresh_settings: true,
                    // A native dialog would block the test: the in-app chooser, always.
                    builtin_file_dialog: true,
                    params: start.params.clone().or_else(|| Some(Params::paper())),
                    ..start
                },
            )
        })
}

/// The real app as a user starts it: no parameters given (the default preset).
pub fn default_app_harness(source: PathBuf) -> Harness<'static, TrafficscopeApp> {
    Harness::builder()
        .with_size(egui::Vec2::new(1100.0, 720.0))
        .build_eframe(move |cc| {
            TrafficscopeApp::new(
                cc,
                StartOptions {
                    source: Some(source),
                    fresh_settings: true,
                    builtin_file_dialog: true,
                    ..Default::default()
                },
            )
        })
}

/// Steps the app (with a little wall time for the workers) until `done` holds.
pub fn step_until(
    h: &mut Harness<'static, TrafficscopeApp>,
    what: &str,
    mut done: impl FnMut(&TrafficscopeApp) -> bool,
) {
    let start = Instant::now();
    while !done(h.state()) {
        assert!(
            start.elapsed() < Duration::from_secs(180),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(5));
        h.step();
    }
}

/// The open clip.
pub fn clip<'h>(h: &'h Harness<'static, TrafficscopeApp>) -> &'h Clip {
    h.state().clip.as_ref().expect("a clip is open")
}

/// The open clip's label editor (labels open).
pub fn editor<'h>(h: &'h Harness<'static, TrafficscopeApp>) -> &'h trafficscope::labelling::Editor {
    &clip(h).labels.as_ref().expect("labels are open").editor
}

/// [`editor`], to change.
pub fn editor_mut<'h>(
    h: &'h mut Harness<'static, TrafficscopeApp>,
) -> &'h mut trafficscope::labelling::Editor {
    let clip = h.state_mut().clip.as_mut().expect("a clip is open");
    &mut clip.labels.as_mut().expect("labels are open").editor
}

/// Until the whole clip is analysed.
pub fn analysed(h: &mut Harness<'static, TrafficscopeApp>) {
    step_until(h, "the analysis", |a| {
        a.clip.as_ref().is_some_and(|c| c.store.finished)
    });
}

/// Until the frame asked for is the one on screen.
pub fn shown(h: &mut Harness<'static, TrafficscopeApp>) {
    step_until(h, "the current frame on screen", |a| {
        a.clip.as_ref().is_some_and(|c| c.is_current_shown())
    });
}

/// The bundled clip and its ground truth copied into a fresh folder (`ground_truth/` beside the
/// clip, where the app finds it), so that a scenario can write beside the clip.
pub fn clip_in_tempdir() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let clip = dir.path().join("highway.mp4");
    std::fs::copy(bundled(), &clip).expect("the bundled clip copied");
    let gt = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("ground_truth/highway.json");
    std::fs::create_dir_all(dir.path().join("ground_truth")).expect("ground_truth/");
    std::fs::copy(gt, dir.path().join("ground_truth/highway.json")).expect("its ground truth");
    (dir, clip)
}

/// Selects all the text of the focused field and types `text` over it.
pub fn retype(h: &mut Harness<'static, TrafficscopeApp>, label: &str, text: &str) {
    use egui_kittest::kittest::Queryable;
    h.run_steps(2);
    if !h.get_by_label(label).is_focused() {
        h.get_by_label(label).click();
        h.step();
    }
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.step();
    h.get_by_label(label).type_text(text);
    h.step();
}

/// Screen position of an image pixel.
pub fn pixel_at(h: &Harness<'static, TrafficscopeApp>, x: f32, y: f32) -> egui::Pos2 {
    let r = clip(h).image_rect.expect("the frame is drawn");
    let s = r.width() / clip(h).info.width as f32;
    r.min + egui::Vec2::new(x * s, y * s)
}

/// A primary-button drag from one image point to another, in a few moves.
pub fn drag_pixels(h: &mut Harness<'static, TrafficscopeApp>, from: (f32, f32), to: (f32, f32)) {
    let a = pixel_at(h, from.0, from.1);
    let b = pixel_at(h, to.0, to.1);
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
    h.step();
}

/// The evaluation's report for the app's window (computed when due), as the panel shows it.
pub fn report(app: &mut TrafficscopeApp) -> Option<&Result<trafficscope::eval::Report, String>> {
    crate::app::eval_panel::report(app.clip.as_ref(), &mut app.eval)
}

/// The objects the side panel lists.
pub fn listed_ids(app: &TrafficscopeApp) -> Vec<u32> {
    crate::app::panels::listed_ids(app.clip.as_ref(), app.object_filter, &app.lanes.hidden)
}

/// The pipeline's tracks written as another tracker's results (`tracks.txt` and its
/// `classes.csv`), shifted by `dx` pixels: every result box lies on a pipeline box.
pub fn tracks_as_results(
    h: &Harness<'static, TrafficscopeApp>,
    dir: &std::path::Path,
    dx: f64,
) -> PathBuf {
    use std::fmt::Write as _;
    let c = clip(h);
    let mut lines = String::new();
    for k in 0..c.info.frame_count {
        let Some(r) = c.store.record(k) else { continue };
        for o in &r.objects {
            let b = o.bbox;
            let _ = writeln!(
                lines,
                "{},{},{},{},{},{},1,-1,-1,-1",
                k + 1,
                o.id,
                b.x + dx,
                b.y,
                b.w,
                b.h
            );
        }
    }
    let path = dir.join("tracks.txt");
    std::fs::write(&path, lines).unwrap();
    std::fs::write(dir.join("classes.csv"), "id,class,first,last\n").unwrap();
    path
}

/// The texts of the notices shown (banners), newest first.
pub fn notice_texts(h: &Harness<'static, TrafficscopeApp>) -> Vec<String> {
    h.state()
        .notices
        .shown()
        .iter()
        .map(|n| n.banner_text())
        .collect()
}

/// A press and a release at `pos`, the pointer resting there first.
pub fn click_at(h: &mut Harness<'static, TrafficscopeApp>, pos: egui::Pos2) {
    h.hover_at(pos);
    h.step();
    h.drag_at(pos);
    h.step();
    h.drop_at(pos);
    h.run_steps(2);
}
