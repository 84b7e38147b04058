//! One notice queue: a second message does not replace the first, the same message
//! is shown once, notices of what was done go after a few seconds while errors stay, and the
//! banners lie over the frame without moving it.

use super::support::{app_harness, bundled, bundled_harness, clip, shown};
use crate::app::notices::INFO_SECS;
use crate::app::*;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;

fn harness() -> Harness<'static, TrafficscopeApp> {
    let mut h = bundled_harness((1280.0, 800.0));
    shown(&mut h);
    h.run_steps(3);
    h
}

#[test]
fn two_errors_in_a_row_stay_until_dismissed_one_by_one() {
    let mut h = harness();
    // A file error, then a parameters error right after it.
    let missing = std::path::PathBuf::from("/no/such/ground_truth.json");
    h.state_mut().command(Command::LoadGroundTruth(missing));
    h.state_mut().command(Command::ShowError(
        "Parameters refused: bad threshold".into(),
    ));
    h.run_steps(3);
    h.get_by_label_contains("/no/such/ground_truth.json");
    h.get_by_label_contains("Parameters refused: bad threshold");
    assert_eq!(h.query_all_by_label("Dismiss").count(), 2);
    h.get_by_label("Dismiss all");

    // The newest is on top: its Dismiss is the first.
    let top = h.get_by_label_contains("Parameters refused").rect();
    let dismiss = h
        .query_all_by_label("Dismiss")
        .min_by(|a, b| a.rect().min.y.total_cmp(&b.rect().min.y))
        .expect("a Dismiss");
    assert!((dismiss.rect().center().y - top.center().y).abs() < top.height());
    dismiss.click();
    h.run_steps(3);
    assert!(h.query_by_label_contains("Parameters refused").is_none());
    h.get_by_label_contains("/no/such/ground_truth.json");
    assert!(h.query_by_label("Dismiss all").is_none());

    h.get_by_label("Dismiss").click();
    h.run_steps(3);
    assert!(h.query_by_label_contains("ground_truth.json").is_none());
    assert!(h.query_by_label("Dismiss").is_none());
    assert_eq!(h.state().error_text(), None);
}

#[test]
fn the_same_error_twice_is_shown_once() {
    let mut h = harness();
    for _ in 0..2 {
        h.state_mut()
            .command(Command::ShowError("the disk is full".into()));
        h.run_steps(2);
    }
    assert_eq!(h.query_all_by_label_contains("the disk is full").count(), 1);
    h.get_by_label_contains("Error: the disk is full (2 times)");
    assert_eq!(h.query_all_by_label("Dismiss").count(), 1);
}

#[test]
fn a_notice_goes_after_a_few_seconds_and_an_error_stays() {
    let mut h = harness();
    h.state_mut()
        .notices
        .info("test", "Saved the parameters to p.json");
    h.state_mut().command(Command::ShowError(
        "Cannot load ground truth: damaged".into(),
    ));
    h.run_steps(2);
    h.get_by_label_contains("Saved the parameters to p.json");
    h.get_by_label_contains("Cannot load ground truth: damaged");
    // The harness's clock moves a quarter of a second a step.
    let steps = (INFO_SECS / 0.25) as usize + 4;
    h.run_steps(steps);
    assert!(h.query_by_label_contains("Saved the parameters").is_none());
    assert_eq!(h.state().notice_text(), None);
    h.get_by_label_contains("Cannot load ground truth: damaged");
    h.run_steps(steps);
    h.get_by_label_contains("Cannot load ground truth: damaged");
}

#[test]
fn notices_appearing_and_listed_do_not_move_the_frame() {
    let mut h = harness();
    let before = clip(&h).image_rect.expect("the frame drawn");
    for k in 0..4 {
        h.state_mut()
            .command(Command::ShowError(format!("error number {k}")));
    }
    h.state_mut().notices.info("test", "wrote something");
    h.state_mut()
        .notices
        .error("test", "Warning: the clip ends early");
    h.run_steps(3);
    // Errors first (newest first), then the warning, then the notice: the first three shown.
    h.get_by_label_contains("error number 3");
    h.get_by_label_contains("error number 1");
    assert!(h.query_by_label_contains("error number 0").is_none());
    assert!(h.query_by_label_contains("the clip ends early").is_none());
    assert_eq!(
        clip(&h).image_rect.unwrap(),
        before,
        "banners moved the frame"
    );

    h.get_by_label("+3 more").click();
    h.run_steps(3);
    h.get_by_label_contains("error number 0");
    h.get_by_label_contains("Warning: the clip ends early");
    h.get_by_label_contains("wrote something");
    assert_eq!(h.query_all_by_label("Dismiss").count(), 6);
    assert_eq!(
        clip(&h).image_rect.unwrap(),
        before,
        "banners moved the frame"
    );
    h.get_by_label("Fewer").click();
    h.run_steps(3);
    assert!(h.query_by_label_contains("error number 0").is_none());
    h.get_by_label("+3 more");

    h.get_by_label("Dismiss all").click();
    h.run_steps(3);
    assert!(h.query_by_label("Dismiss").is_none());
    assert!(h.state().notices.is_empty());
    assert_eq!(clip(&h).image_rect.unwrap(), before);
}

/// The project that cannot be written was a message nobody saw: it is an error banner now,
/// shown with the error that came before it.
#[test]
fn a_project_that_cannot_be_saved_is_an_error_beside_the_others() {
    let dir = tempfile::tempdir().unwrap();
    // A file where the projects' folder should be: nothing can be written in it.
    let blocked = dir.path().join("not-a-folder");
    std::fs::write(&blocked, b"a file").unwrap();
    let mut h = app_harness(
        (1280.0, 800.0),
        StartOptions {
            source: Some(bundled()),
            project_dir: Some(blocked.join("projects")),
            ..Default::default()
        },
    );
    shown(&mut h);
    h.state_mut().command(Command::ShowError(
        "Cannot load ground truth: damaged".into(),
    ));
    h.state_mut()
        .command(Command::Lines(crate::app::lines::LineCmd::Add {
            a: (0.0, 120.0),
            b: (320.0, 120.0),
        }));
    h.run_steps(4);
    h.get_by_label_contains("The clip's project could not be saved");
    h.get_by_label_contains("Cannot load ground truth: damaged");
}

/// A notice of what was done lies over the panels on an opaque background, its text readable
/// over theirs (the dark theme's faint background is see-through).
#[test]
fn a_notice_is_drawn_on_an_opaque_background() {
    let mut h = harness();
    h.state_mut()
        .notices
        .info("files", "something was done, said over the panels");
    h.run_steps(2);
    let text = h.get_by_label_contains("something was done").rect();
    // The banner: the smallest rectangle across the window behind the text.
    let banner = h
        .output()
        .shapes
        .iter()
        .filter_map(|s| match &s.shape {
            egui::Shape::Rect(r) if r.rect.contains_rect(text) && r.rect.width() > 1200.0 => {
                Some((r.rect, r.fill))
            }
            _ => None,
        })
        .min_by(|a, b| a.0.area().total_cmp(&b.0.area()))
        .expect("a banner behind the text");
    assert_eq!(banner.1.a(), 255, "the banner's fill {:?}", banner.1);
}
