//! The A/B part of the parameters panel: both sets' scores side by side with their differences,
//! and the frames where the two analyses disagree, each a click away.

pub use super::clip::Scores;
use super::clip::{Clip, Comparison};
use super::command::Command;
use trafficscope::eval;
use trafficscope::experiment::compare;

pub fn scores(
    gt: &trafficscope::ground_truth::GroundTruth,
    store: &trafficscope::analysis::AnalysisStore,
) -> Option<Scores> {
    let summary = eval::Summary::of(gt, &trafficscope::analysis::predictions(store)).ok()?;
    Some(Scores {
        summary,
        counted: store.totals.total(),
    })
}

/// Computes (when A or B changed) the comparison the panel shows.
pub fn update_comparison(clip: &mut Clip) {
    let Some(pinned) = clip.pinned.as_ref() else {
        return;
    };
    if !(pinned.store.finished && clip.store.finished) {
        return;
    }
    let key = (pinned.generation, clip.generation);
    if clip.comparison.as_ref().map(|c| c.key) != Some(key) {
        let diffs = compare::differences(&pinned.store, &clip.store, 0.5);
        let (a, b) = match &clip.ground_truth {
            Some(gt) => (scores(gt, &pinned.store), scores(gt, &clip.store)),
            None => (None, None),
        };
        clip.comparison = Some(Comparison { key, diffs, a, b });
    }
}

pub fn compare_ui(clip: &Clip, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
    let Some(pinned) = clip.pinned.as_ref() else {
        ui.weak("Pin the current parameters as A, change them into B, then compare.");
        return;
    };
    if !(pinned.store.finished && clip.store.finished) {
        ui.label("Comparison when both analyses have finished…");
        return;
    }
    let changed = pinned.params.differences(&clip.params);
    ui.label(if changed.is_empty() {
        "A and B have the same parameters.".to_string()
    } else {
        format!("B differs from A in {}", changed.join(", "))
    });
    let Some(cmp) = clip.comparison.as_ref() else {
        return;
    };
    let (ta, tb) = (pinned.store.totals, clip.store.totals);
    egui::Grid::new("ab_scores")
        .num_columns(4)
        .striped(true)
        .show(ui, |ui| {
            ui.label("");
            ui.strong("A");
            ui.strong("B");
            ui.strong("B - A");
            ui.end_row();
            let mut row = |name: &str, a: f64, b: f64, digits: usize| {
                ui.label(name);
                ui.label(format!("{a:.digits$}"));
                ui.label(format!("{b:.digits$}"));
                ui.label(format!("{:+.digits$}", b - a));
                ui.end_row();
            };
            row("cars counted", f64::from(ta.car), f64::from(tb.car), 0);
            row("bikes counted", f64::from(ta.bike), f64::from(tb.bike), 0);
            row(
                "pedestrians counted",
                f64::from(ta.pedestrian),
                f64::from(tb.pedestrian),
                0,
            );
            if let (Some(a), Some(b)) = (cmp.a, cmp.b) {
                row("MOTA", a.mota, b.mota, 3);
                row("IDF1", a.idf1, b.idf1, 3);
                row("HOTA", a.hota, b.hota, 3);
                row("L/K", a.l_over_k, b.l_over_k, 3);
                row("TP", a.tp as f64, b.tp as f64, 0);
                row("FP", a.fp as f64, b.fp as f64, 0);
                row("FN", a.fn_ as f64, b.fn_ as f64, 0);
            }
        });
    if cmp.a.is_none() {
        ui.weak("Load ground truth to compare scores too.");
    }
    // Its own collapsible section of bounded height: a long list never pushes the sliders away.
    let mut goto = None;
    egui::CollapsingHeader::new(format!("{} frames where A and B disagree", cmp.diffs.len()))
        .id_salt("ab_diffs_section")
        .default_open(true)
        .show(ui, |ui| {
            let row_h = ui.text_style_height(&egui::TextStyle::Body) + 4.0;
            egui::ScrollArea::vertical()
                .id_salt("ab_diffs")
                .max_height(160.0)
                .min_scrolled_height(160.0)
                .auto_shrink([false, true])
                .show_rows(ui, row_h, cmp.diffs.len(), |ui, range| {
                    for f in &cmp.diffs[range] {
                        let text: Vec<String> =
                            f.differences.iter().map(|d| d.to_string()).collect();
                        let r = ui.add(
                            egui::Button::selectable(
                                false,
                                format!("frame {}: {}", f.frame_idx + 1, text.join("; ")),
                            )
                            .truncate(),
                        );
                        if r.clicked() {
                            goto = Some(f.frame_idx + 1);
                        }
                    }
                });
        });
    if let Some(n) = goto {
        cmds.push(Command::GoTo(n));
    }
}
