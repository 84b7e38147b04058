//! What the app shows while a re-run after a parameter change is under way —
//! the previous results, marked as being updated (nothing drops to 0, nothing moves), and the
//! approximate preview of the current frame until the re-run reaches it.

use super::support::*;
use crate::app::*;
use egui_kittest::kittest::{self, NodeT, Queryable};
use egui_kittest::Harness;
use trafficscope::params::Stage;
use trafficscope::Params;

fn harness() -> Harness<'static, TrafficscopeApp> {
    app_harness(
        (1280.0, 800.0),
        StartOptions {
            source: Some(bundled()),
            frame_no: Some(630),
            ..Default::default()
        },
    )
}

/// The texts of the side panel's counts row `name` ("whole clip", …): the labels on its line,
/// left to right.
fn counts_row(h: &Harness<'static, TrafficscopeApp>, name: &str) -> Vec<String> {
    let row = h.get_by_label(name).rect();
    let mut cells: Vec<(f32, String)> = h
        .query_all(kittest::by().role(egui::accesskit::Role::Label))
        .filter(|n| {
            let r = n.rect();
            (r.center().y - row.center().y).abs() < 3.0 && r.min.x > row.max.x
        })
        .filter_map(|n| {
            let label = n.accesskit_node().value()?;
            Some((n.rect().min.x, label.to_string()))
        })
        .collect();
    cells.sort_by(|a, b| a.0.total_cmp(&b.0));
    cells.into_iter().map(|(_, l)| l).collect()
}

/// Until a re-run from `from` has started (its first frames in) and is not finished.
fn rerun_under_way(h: &mut Harness<'static, TrafficscopeApp>, from: Stage) {
    step_until(h, "the re-run under way", |a| {
        a.clip.as_ref().is_some_and(|c| {
            !c.store.finished && c.store.from == Some(from) && c.store.frames_done() > 0
        })
    });
    h.run_steps(2);
}

/// While a background re-run is under way, the counts, the object list, the counts plot and the
/// bottom bar keep the previous run's results and places (marked as being updated); once it is
/// finished they show the new ones.
#[test]
fn a_rerun_keeps_the_previous_counts_and_the_layout_until_it_is_done() {
    let mut h = harness();
    analysed(&mut h);
    shown(&mut h);
    h.run_steps(3);
    let before_row = counts_row(&h, "whole clip");
    let t = clip(&h).store.totals;
    assert_eq!(
        before_row,
        vec![
            t.car.to_string(),
            t.bike.to_string(),
            t.pedestrian.to_string()
        ]
    );
    assert!(t.car > 0, "{t:?}");
    let objects = clip(&h).store.objects.len();
    let play = h.get_by_label("Play").rect();
    let slider = h.get_all_by_label("Frame").last().unwrap().rect();
    let legend = h.get_by_label("cars in frame").rect();
    let heading = h.get_by_label(&format!("Objects ({objects})")).rect();

    // A background parameter: the whole clip again.
    let p = Params {
        c: clip(&h).params.c + 1.5,
        ..clip(&h).params.clone()
    };
    h.state_mut().command(Command::SetParams(p));
    h.step();
    rerun_under_way(&mut h, Stage::Background);
    assert!(
        clip(&h).store.frames_done() < clip(&h).info.frame_count,
        "caught under way"
    );
    assert_eq!(
        counts_row(&h, "whole clip"),
        before_row,
        "the whole clip's counts kept"
    );
    assert_eq!(
        h.get_by_label(&format!("Objects ({objects})")).rect(),
        heading
    );
    // Marked as being updated, with a small progress indicator instead of a progress bar.
    h.get_by_label_contains("Updating: frame");
    h.get_by_label_contains("(previous run; updating)");
    assert!(h.query_by_label_contains("Analysing: frame").is_none());
    // Nothing moved.
    assert_eq!(h.get_by_label("cars in frame").rect(), legend);
    assert_eq!(h.get_all_by_label("Frame").last().unwrap().rect(), slider);
    assert_eq!(h.get_by_label("Play").rect(), play);

    // Done: the new results.
    step_until(&mut h, "the re-run", |a| {
        a.clip.as_ref().is_some_and(|c| c.store.finished)
    });
    h.run_steps(3);
    let t2 = clip(&h).store.totals;
    assert_ne!(t, t2, "the change changes the counts");
    assert_eq!(
        counts_row(&h, "whole clip"),
        vec![
            t2.car.to_string(),
            t2.bike.to_string(),
            t2.pedestrian.to_string()
        ]
    );
    assert!(h.query_by_label_contains("Updating: frame").is_none());
    assert_eq!(h.get_by_label("Play").rect(), play);
}

/// After a background change (`c`, the paper's model), the current frame shows the approximate
/// preview, labelled as such, until the re-run reaches it — also for a second change made while
/// the first one's re-run is under way (before it has its own initial model), and for a frame
/// gone to during the re-run.
#[test]
fn the_preview_shows_after_each_background_change_until_the_rerun_reaches_the_frame() {
    let mut h = harness();
    analysed(&mut h);
    shown(&mut h);
    h.key_press(egui::Key::P);
    h.run_steps(2);
    let pin = h.get_by_label("Pin as A").rect();
    let c0 = clip(&h).params.c;
    let p = Params {
        c: c0 + 1.0,
        ..clip(&h).params.clone()
    };
    h.state_mut().command(Command::SetParams(p));
    h.step();
    let pv = clip(&h)
        .preview
        .clone()
        .expect("a preview of the first change");
    assert!(!pv.exact && pv.frame_idx == 629);
    // The first change's run has started (the store has its parameters) and has no initial
    // model of its own yet: a second change.
    step_until(&mut h, "the first re-run started", |a| {
        a.clip
            .as_ref()
            .is_some_and(|c| c.store.params.as_ref().map(|p| p.c) == Some(c0 + 1.0))
    });
    assert!(
        clip(&h).store.frames_done() < 100,
        "within the initial frames"
    );
    let p = Params {
        alpha: clip(&h).params.alpha * 0.5,
        ..clip(&h).params.clone()
    };
    h.state_mut().command(Command::SetParams(p));
    h.run_steps(2);
    let pv2 = clip(&h)
        .preview
        .clone()
        .expect("a preview of the second change");
    assert_eq!(pv2.params, clip(&h).params, "of the second change");
    assert!(!pv2.exact && pv2.frame_idx == 629);
    h.get_by_label_contains("Preview of frame 630 (approximate");
    // The parameters panel did not move (the preset became custom, a re-run started).
    assert_eq!(h.get_by_label("Pin as A").rect(), pin);
    // Another frame during the re-run: previewed too, once it is on screen.
    h.state_mut().command(Command::Time(
        trafficscope::viewer::playback::TimeCommand::Seek(660),
    ));
    h.step();
    shown(&mut h);
    step_until(&mut h, "the preview of frame 661", |a| {
        let c = a.clip.as_ref().unwrap();
        c.store.is_fresh(660) || c.preview.as_ref().is_some_and(|p| p.frame_idx == 660)
    });
    assert!(
        clip(&h).store.is_fresh(660) || clip(&h).preview.is_some(),
        "previewed"
    );
    // It gives way once the re-run has reached the frame.
    step_until(&mut h, "the re-run at the frame", |a| {
        a.clip.as_ref().unwrap().store.is_fresh(660)
    });
    h.step();
    assert!(clip(&h).preview.is_none());
    assert!(h
        .query_by_label_contains("preview with the new parameters")
        .is_none());
}
