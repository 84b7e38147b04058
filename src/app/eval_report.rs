//! The evaluation window's report: the scores, identity purity, the counts and the A–L table,
//! a row per frame (which follows the frame shown).

use super::command::Command;
use super::theme;

/// The frame the A–L table last followed (1-based) and the rows it showed last: when the frame
/// shown changes to one whose row is out of sight, the table scrolls to it; left where the user
/// scrolls it until then.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TableFollow {
    pub frame: usize,
    pub rows: std::ops::Range<usize>,
}

/// The scores, the counts and the A–L table of a report; a click on a frame goes there.
/// `at`: the frame shown and the one the table last scrolled to (see [`table_ui`]).
pub fn report_ui(
    ui: &mut egui::Ui,
    r: &trafficscope::eval::Report,
    at: (usize, &mut TableFollow),
    cmds: &mut Vec<Command>,
) {
    let c = &r.clear;
    // The scores and counts beside the table (the dock is wide, not tall).
    ui.horizontal_top(|ui| {
        ui.vertical(|ui| {
            ui.set_max_width(330.0);
            ui.add(
                egui::Label::new(format!(
                    "Frames {}–{}: MOTA {:.3}  MOTP {:.3}  IDF1 {:.3}  TP {}  FP {}  FN {}  ID switches {}",
                    r.window.first, r.window.last, c.mota, c.motp, c.idf1, c.tp, c.fp, c.fn_, c.idsw
                ))
                .wrap(),
            );
            let h = &r.hota;
            ui.label(format!(
                "HOTA {:.3}  DetA {:.3}  AssA {:.3}  LocA {:.3}",
                h.hota, h.deta, h.assa, h.loca
            ));
            let d = &r.detection;
            ui.label(format!(
                "Detection at IoU {}: precision {:.3}  recall {:.3}  F1 {:.3}  count error {:+.2}/frame",
                d.iou_threshold, d.precision, d.recall, d.f1, d.count_error_mean
            ));
            purity_ui(ui, &r.purity, cmds);
            counts_ui(ui, &r.counts);
        });
        ui.separator();
        ui.vertical(|ui| table_ui(ui, r, at, cmds));
    });
}

/// Identity purity, and for each mixed object the frames where the person it follows changes
/// (a click selects the object and goes there).
fn purity_ui(ui: &mut egui::Ui, p: &trafficscope::eval::purity::Purity, cmds: &mut Vec<Command>) {
    ui.label(format!(
        "Identity purity {:.3}: {} of {} objects follow two or more people ({}+ frames each)",
        p.purity, p.mixed, p.matched_objects, p.min_frames
    ))
    .on_hover_text("The share of each object's matched frames on its main ground-truth object, weighted by frames");
    for o in p.objects.iter().filter(|o| o.mixed) {
        ui.horizontal_wrapped(|ui| {
            let on: Vec<String> = o
                .matched
                .iter()
                .take(3)
                .map(|m| format!("{}×{}", m.gt, m.frames))
                .collect();
            ui.label(format!("#{} ({}): changes at", o.id, on.join(", ")));
            for &f in o.changes.iter().take(8) {
                if ui
                    .small_button(f.to_string())
                    .on_hover_text(format!("Select #{} and go to frame {f}", o.id))
                    .clicked()
                {
                    cmds.push(Command::Select(Some(o.id)));
                    cmds.push(Command::GoTo(f));
                }
            }
        });
    }
}

/// The A–L table, a row per frame; a click on a frame goes there. The row of the frame shown
/// (`current`, 1-based) is highlighted, and when that frame changes (a jump to the next error,
/// playback, a click on the timeline) to one whose row is out of sight, the table scrolls to it.
fn table_ui(
    ui: &mut egui::Ui,
    r: &trafficscope::eval::Report,
    (current, followed): (usize, &mut TableFollow),
    cmds: &mut Vec<Command>,
) {
    let names = [
        "A", "B", "C", "D", "E", "F", "G", "H", "I", "J", "K", "L", "TP", "FP", "FN",
    ];
    egui::Grid::new("al_head").num_columns(16).show(ui, |ui| {
        ui.strong("frame");
        for n in names {
            ui.strong(n);
        }
        ui.end_row();
        ui.strong("mean");
        for v in r.mean.values() {
            ui.strong(format!("{v:.2}"));
        }
        ui.end_row();
        ui.label("total");
        for v in r.total.values() {
            ui.label(v.to_string());
        }
        ui.end_row();
    });
    let mut goto = None;
    let row_h = ui.text_style_height(&egui::TextStyle::Body) + 4.0;
    let mut area = egui::ScrollArea::vertical()
        .id_salt("al_rows")
        .max_height(ui.available_height().clamp(80.0, 400.0));
    let row = r.per_frame.iter().position(|row| row.frame == current);
    if current != followed.frame {
        // Out of sight (a row cut by the edge counts as out): two rows above it in view.
        let seen = followed.rows.start + 1..followed.rows.end.saturating_sub(1);
        if let Some(k) = row.filter(|k| !seen.contains(k)) {
            let step = row_h + ui.spacing().item_spacing.y;
            area = area.vertical_scroll_offset(k.saturating_sub(2) as f32 * step);
        }
        followed.frame = current;
    }
    area.show_rows(ui, row_h, r.per_frame.len(), |ui, range| {
        followed.rows = range.clone();
        egui::Grid::new("al_rows_grid")
            .num_columns(16)
            .striped(true)
            .show(ui, |ui| {
                for row in &r.per_frame[range] {
                    let here = row.frame == current;
                    let text = egui::RichText::new(row.frame.to_string());
                    let text = if here {
                        text.strong().color(theme::SELECTED)
                    } else {
                        text
                    };
                    if ui.link(text).clicked() {
                        goto = Some(row.frame);
                    }
                    for v in row.columns.values() {
                        if here {
                            ui.strong(v.to_string());
                        } else {
                            ui.label(v.to_string());
                        }
                    }
                    ui.end_row();
                }
            });
    });
    if let Some(n) = goto {
        cmds.push(Command::GoTo(n));
    }
}

/// Objects counted in the window against the ground truth, per class and in total.
fn counts_ui(ui: &mut egui::Ui, c: &trafficscope::eval::counts::CountReport) {
    ui.label(format!(
        "Objects in the window: counted {} of {} (error {:+}, {} over the classes{})",
        c.pred.total,
        c.gt.total,
        c.error.total,
        c.error.abs,
        c.error
            .relative
            .map(|r| format!(", {:.0} %", 100.0 * r))
            .unwrap_or_default()
    ));
    egui::Grid::new("eval_counts")
        .num_columns(5)
        .show(ui, |ui| {
            for h in ["", "car", "bike", "pedestrian", "total"] {
                ui.strong(h);
            }
            ui.end_row();
            let rows = [
                (
                    "actual",
                    [
                        c.gt.car as i64,
                        c.gt.bike as i64,
                        c.gt.pedestrian as i64,
                        c.gt.total as i64,
                    ],
                ),
                (
                    "counted",
                    [
                        c.pred.car as i64,
                        c.pred.bike as i64,
                        c.pred.pedestrian as i64,
                        c.pred.total as i64,
                    ],
                ),
                (
                    "error",
                    [c.error.car, c.error.bike, c.error.pedestrian, c.error.total],
                ),
            ];
            for (name, values) in rows {
                ui.label(name);
                for v in values {
                    ui.label(if name == "error" {
                        format!("{v:+}")
                    } else {
                        v.to_string()
                    });
                }
                ui.end_row();
            }
        });
}
