//! The evaluation window: the paper's A–L table for a window of frames (one row per frame, then
//! the total and the mean row), with TP, FP, FN, MOTA and IDF1, computed from the current results
//! against the loaded ground truth; it follows re-runs. Export as CSV, Markdown, LaTeX or JSON
//! (the same text as `trafficscope eval`), or copy it.

use super::{Command, TrafficscopeApp};
use trafficscope::eval::report::{render, ReportFormat};
use trafficscope::eval::{self, EvalOptions, Report};
use trafficscope::ground_truth::FrameRange;

/// The window chosen and the last report (recomputed when the results or the window change).
#[derive(Default)]
pub struct EvalState {
    pub open: bool,
    /// 1-based, inclusive; 0 = the ground truth's annotated frames.
    pub first: usize,
    pub last: usize,
    pub report: Option<(u64, usize, usize, usize, Result<Report, String>)>,
}

/// The report for the current window, cached on (generation, frames done, window).
pub fn report(app: &mut TrafficscopeApp) -> Option<&Result<Report, String>> {
    let clip = app.clip.as_ref()?;
    let gt = clip.ground_truth.as_ref()?;
    let st = &mut app.eval;
    if st.first == 0 {
        let w = gt.default_window()?;
        (st.first, st.last) = (w.first, w.last);
    }
    let key = (clip.generation, clip.store.frames_done(), st.first, st.last);
    if st.report.as_ref().map(|r| (r.0, r.1, r.2, r.3)) != Some(key) {
        let result = FrameRange::new(st.first, st.last)
            .map_err(|e| e.to_string())
            .and_then(|window| {
                let pred = trafficscope::compare::predictions(&clip.store);
                eval::evaluate(
                    gt,
                    &pred,
                    &EvalOptions {
                        window: Some(window),
                        ..Default::default()
                    },
                )
                .map_err(|e| e.to_string())
            });
        st.report = Some((key.0, key.1, key.2, key.3, result));
    }
    st.report.as_ref().map(|r| &r.4)
}

pub fn eval_ui(app: &mut TrafficscopeApp, ui: &mut egui::Ui) {
    let mut open = app.eval.open;
    let mut cmds = Vec::new();
    let frame_count = app.clip.as_ref().map(|c| c.info.frame_count).unwrap_or(1);
    let has_gt = app.clip.as_ref().is_some_and(|c| c.ground_truth.is_some());
    let partial = app.clip.as_ref().is_some_and(|c| !c.store.finished);
    // The report first: it sets the default window (the ground truth's annotated frames).
    let report = report(app).cloned();
    let (mut first, mut last) = (app.eval.first, app.eval.last);
    egui::Window::new("Evaluation").open(&mut open).default_size([720.0, 420.0]).show(ui.ctx(), |ui| {
        if !has_gt {
            ui.label("Load ground truth (File > Load ground truth…) to evaluate.");
            return;
        }
        ui.horizontal(|ui| {
            let l = ui.label("Frames");
            ui.add(egui::DragValue::new(&mut first).range(1..=frame_count)).labelled_by(l.id);
            let l = ui.label("to");
            ui.add(egui::DragValue::new(&mut last).range(1..=frame_count)).labelled_by(l.id);
            for (label, format) in [("CSV", ReportFormat::Csv), ("Markdown", ReportFormat::Markdown), ("LaTeX", ReportFormat::Latex), ("JSON", ReportFormat::Json)] {
                if ui.button(format!("Export {label}…")).clicked() {
                    cmds.push(Command::ExportEval(format));
                }
            }
            if ui.button("Copy").on_hover_text("the table as Markdown").clicked() {
                cmds.push(Command::CopyEval);
            }
        });
        if partial {
            ui.weak("The analysis is still running: the table covers the frames analysed so far.");
        }
        match &report {
            None => {}
            Some(Err(e)) => {
                ui.colored_label(egui::Color32::LIGHT_RED, e);
            }
            Some(Ok(r)) => {
                let c = &r.clear;
                ui.label(format!(
                    "Frames {}–{}: MOTA {:.3}  MOTP {:.3}  IDF1 {:.3}  TP {}  FP {}  FN {}  ID switches {}",
                    r.window.first, r.window.last, c.mota, c.motp, c.idf1, c.tp, c.fp, c.fn_, c.idsw
                ));
                let names = ["A", "B", "C", "D", "E", "F", "G", "H", "I", "J", "K", "L", "TP", "FP", "FN"];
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
                egui::ScrollArea::vertical().id_salt("al_rows").max_height(260.0).show_rows(ui, row_h, r.per_frame.len(), |ui, range| {
                    egui::Grid::new("al_rows_grid").num_columns(16).striped(true).show(ui, |ui| {
                        for row in &r.per_frame[range] {
                            if ui.link(row.frame.to_string()).clicked() {
                                goto = Some(row.frame);
                            }
                            for v in row.columns.values() {
                                ui.label(v.to_string());
                            }
                            ui.end_row();
                        }
                    });
                });
                if let Some(n) = goto {
                    cmds.push(Command::GoTo(n));
                }
            }
        }
    });
    app.eval.open = open;
    if (first, last) != (app.eval.first, app.eval.last) {
        (app.eval.first, app.eval.last) = (first, last.max(first));
    }
    for c in cmds {
        app.command(c);
    }
}

/// Writes the report in `format` (a save dialog) or copies it.
pub fn export(app: &mut TrafficscopeApp, format: Option<ReportFormat>, ctx: &egui::Context) {
    let text = match report(app) {
        Some(Ok(r)) => render(r, format.unwrap_or(ReportFormat::Markdown)),
        Some(Err(e)) => {
            app.error = Some(format!("Cannot evaluate: {e}"));
            return;
        }
        None => {
            app.error = Some("Load ground truth to evaluate.".into());
            return;
        }
    };
    let Some(format) = format else {
        ctx.copy_text(text);
        return;
    };
    let ext = match format {
        ReportFormat::Csv => "csv",
        ReportFormat::Markdown => "md",
        ReportFormat::Latex => "tex",
        ReportFormat::Json => "json",
    };
    if let Some(p) = rfd::FileDialog::new()
        .add_filter(ext, &[ext])
        .set_file_name(format!("evaluation.{ext}"))
        .save_file()
    {
        if let Err(e) = trafficscope::output::write_atomic(&p, text.as_bytes()) {
            app.error = Some(format!("Cannot export the table: {e}"));
        }
    }
}
