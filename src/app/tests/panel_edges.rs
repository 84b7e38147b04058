//! The parameters panel keeps each row within its width: what does not fit beside a slider
//! (its unit, the paper's value, `reset`) goes on under it. At 1280×800 the rows of the long
//! names ran past the panel's edge: "l/m" for "I/mean", "= pa" for "= paper", and a changed
//! value's `reset` out of sight and out of reach.

use super::support::*;
use crate::app::*;
use egui_kittest::kittest::{NodeT, Queryable};

#[test]
fn every_parameter_row_fits_the_panel() {
    rows_fit((1280.0, 800.0));
    rows_fit((900.0, 600.0));
}

fn rows_fit(size: (f32, f32)) {
    let mut h = app_harness(
        size,
        StartOptions {
            source: Some(bundled()),
            show_params_panel: true,
            ..Default::default()
        },
    );
    analysed(&mut h);
    let mut p = clip(&h).params.clone();
    for (key, v) in [
        ("shadow_min_brightness", 0.45),
        ("shadow_max_chroma", 0.1),
        ("absorb_frames", 20.0),
        ("stabilized_match_radius", 2.0),
    ] {
        assert_ne!(p.get(key), Some(v), "{key}");
        p.set(key, v).unwrap();
    }
    h.state_mut().command(Command::SetParams(p));
    h.run_steps(4);
    let right = crate::app::params_panel::params_width(size.0);
    let resets: Vec<egui::Rect> = h.get_all_by_label("reset").map(|n| n.rect()).collect();
    assert!(resets.len() >= 4, "{} reset buttons", resets.len());
    for r in &resets {
        assert!(
            r.max.x <= right + 1.0,
            "a reset button past the panel's edge: {r:?}"
        );
    }
    let notes: Vec<egui::Rect> = h
        .get_all_by_label_contains("paper")
        .filter(|n| {
            let a = n.accesskit_node();
            a.label()
                .or_else(|| a.value())
                .is_some_and(|l| l.starts_with("paper ") || l == "= paper")
        })
        .map(|n| n.rect())
        .collect();
    assert!(notes.len() >= 10, "{} paper values", notes.len());
    for r in &notes {
        assert!(
            r.max.x <= right + 1.0,
            "a paper value past the panel's edge: {r:?}"
        );
    }
}
