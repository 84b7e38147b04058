//! A double click on a folder in the in-app chooser goes into it and picks nothing there: the
//! first click enters, and the second landed on the file listed first in the folder, which it
//! picked (its path in the field, to be opened by the next Enter or double click).

use super::support::*;
use crate::app::*;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;

#[test]
fn a_double_click_on_a_folder_enters_it_and_picks_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    std::fs::write(sub.join("a.json"), "{}").unwrap();
    // Frames a 60th of a second apart (the harness's default is a quarter), as a double click
    // is: its two clicks within `max_double_click_delay` (0.3 s).
    let mut h = Harness::builder()
        .with_size(egui::Vec2::new(1100.0, 720.0))
        .with_step_dt(1.0 / 60.0)
        .build_eframe(|cc| {
            TrafficscopeApp::new(
                cc,
                StartOptions {
                    source: Some(bundled()),
                    fresh_settings: true,
                    builtin_file_dialog: true,
                    ..Default::default()
                },
            )
        });
    shown(&mut h);
    h.state_mut().command(Command::LoadGroundTruthDialog);
    h.run_steps(2);
    let top = format!("{}/", dir.path().display());
    retype(&mut h, "Path:", &top);
    h.run_steps(3);
    let at = h.get_by_label("sub/").rect().center();
    click_at(&mut h, at);
    assert!(
        h.query_by_label("a.json").is_some(),
        "in sub/ after the first click"
    );
    // The second click of the double click, where the first was: on a.json now.
    click_at(&mut h, at);
    h.run_steps(2);
    let text = h.state().chooser.as_ref().map(|c| c.text.clone());
    assert_eq!(
        text,
        Some(format!("{}/", sub.display())),
        "nothing picked in sub/"
    );
    // A click there afterwards picks the file, as ever.
    h.run_steps(30); // half a second
    let file = h.get_by_label("a.json").rect().center();
    click_at(&mut h, file);
    let text = h.state().chooser.as_ref().map(|c| c.text.clone());
    assert_eq!(text, Some(sub.join("a.json").display().to_string()));
}
