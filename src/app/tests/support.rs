//! What every kittest scenario needs: the app on a clip in a harness, stepping it until
//! something holds, and the open clip.

use crate::app::{Clip, StartOptions, TrafficscopeApp};
use egui_kittest::Harness;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use trafficscope::Params;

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
