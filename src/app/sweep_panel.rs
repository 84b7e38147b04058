//! The sweep section of the parameters panel: a parameter, a range and a step; the clip is run
//! for each value in the background (re-running only the stages the parameter invalidates, from
//! the analysis already done) and a score is plotted against the value, the current one marked.

use super::clip::Clip;
use super::command::Command;
pub use super::command::Score;
use super::theme;
use std::sync::{Arc, Mutex};
use trafficscope::experiment::sweep::{SweepRow, SweepSpec};
use trafficscope::params::{Kind, SPECS};

/// A sweep under way or done.
pub struct SweepState {
    pub param: String,
    pub from: f64,
    pub to: f64,
    pub step: f64,
    pub score: Score,
    /// (values done, values in all) and the result, filled by the worker.
    pub progress: Arc<Mutex<(usize, usize)>>,
    pub result: SharedResult,
    pub running: bool,
}

/// A sweep's rows (or why it failed), filled by the worker thread.
pub type SharedResult = Arc<Mutex<Option<Result<Vec<SweepRow>, String>>>>;

impl Default for SweepState {
    fn default() -> Self {
        Self {
            param: "c".into(),
            from: 1.5,
            to: 4.0,
            step: 0.25,
            score: Score::Counted,
            progress: Arc::new(Mutex::new((0, 0))),
            result: Arc::new(Mutex::new(None)),
            running: false,
        }
    }
}

/// Starts the sweep on a worker thread named `sweep`.
pub fn start(
    s: &mut SweepState,
    clip: Option<&Clip>,
    notices: &mut crate::app::notices::Notices,
    ctx: &egui::Context,
) {
    let Some(clip) = clip else {
        return;
    };
    let values = match trafficscope::experiment::sweep::values(s.from, s.to, s.step) {
        Ok(v) => v,
        Err(e) => {
            notices.error("sweep", format!("Sweep: {e}"));
            return;
        }
    };
    let spec = SweepSpec {
        source: clip.path.clone(),
        base: clip.params.clone(),
        param: s.param.clone(),
        values,
        ground_truth: clip.ground_truth.clone(),
        cdnet: None,
        roi: None,
    };
    let base = clip.store.finished.then(|| clip.store.clone());
    let (progress, result) = (s.progress.clone(), s.result.clone());
    let ctx = ctx.clone();
    if let Ok(mut r) = result.lock() {
        *r = None;
    }
    s.running = true;
    let work = move || {
        let on_progress = |done, total| {
            if let Ok(mut p) = progress.lock() {
                *p = (done, total);
            }
            ctx.request_repaint();
        };
        let out = match &base {
            Some(b) => trafficscope::experiment::sweep::run_with_base(&spec, b, on_progress),
            None => trafficscope::experiment::sweep::run(&spec, on_progress),
        };
        if let Ok(mut r) = result.lock() {
            *r = Some(out.map_err(|e| e.to_string()));
        }
        ctx.request_repaint();
    };
    if std::thread::Builder::new()
        .name("sweep".into())
        .spawn(work)
        .is_err()
    {
        notices.error("sweep", "Sweep: cannot start a thread");
        s.running = false;
    }
}

pub fn sweep_ui(clip: &Clip, s: &SweepState, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
    egui::CollapsingHeader::new("Sweep")
        .default_open(false)
        .show(ui, |ui| {
            let mut param = s.param.clone();
            let (mut from, mut to, mut step, mut score) = (s.from, s.to, s.step, s.score);
            ui.horizontal(|ui| {
                egui::ComboBox::from_label("Sweep parameter")
                    .selected_text(param.clone())
                    .show_ui(ui, |ui| {
                        for spec in SPECS
                            .iter()
                            .filter(|s| matches!(s.kind, Kind::Float | Kind::Int))
                        {
                            ui.selectable_value(&mut param, spec.key.to_string(), spec.key);
                        }
                    });
            });
            ui.horizontal(|ui| {
                let l = ui.label("from");
                ui.add(egui::DragValue::new(&mut from).speed(0.05))
                    .labelled_by(l.id);
                let l = ui.label("to");
                ui.add(egui::DragValue::new(&mut to).speed(0.05))
                    .labelled_by(l.id);
                let l = ui.label("step");
                ui.add(
                    egui::DragValue::new(&mut step)
                        .speed(0.01)
                        .range(1e-6..=1e9),
                )
                .labelled_by(l.id);
            });
            egui::ComboBox::from_label("Score")
                .selected_text(score.name())
                .show_ui(ui, |ui| {
                    for sc in [
                        Score::Counted,
                        Score::Mota,
                        Score::Idf1,
                        Score::Hota,
                        Score::LOverK,
                    ] {
                        ui.selectable_value(&mut score, sc, sc.name());
                    }
                });
            if clip.ground_truth.is_none() && score != Score::Counted {
                ui.weak("MOTA, IDF1 and L/K need ground truth (File > Load ground truth…).");
            }
            if (param.clone(), from, to, step, score)
                != (s.param.clone(), s.from, s.to, s.step, s.score)
            {
                cmds.push(Command::SweepSettings {
                    param,
                    from,
                    to,
                    step,
                    score,
                });
            }
            let progress = s.progress.lock().map(|p| *p).unwrap_or_default();
            if s.running {
                ui.add(
                    egui::ProgressBar::new(progress.0 as f32 / progress.1.max(1) as f32)
                        .text(format!("value {} of {}", progress.0, progress.1)),
                );
            } else if ui.button("Run sweep").clicked() {
                cmds.push(Command::RunSweep);
            }
            let result = s.result.lock().ok().and_then(|r| r.clone());
            match result {
                Some(Err(e)) => {
                    ui.colored_label(theme::ERROR_TEXT, format!("Sweep failed: {e}"));
                }
                Some(Ok(rows)) => plot_ui(clip, s, &rows, ui, cmds),
                None => {}
            }
        });
}

/// The sweep's plot: the score against the value, the current value marked, a readout of the
/// value under the pointer; a click uses the nearest value.
fn plot_ui(
    clip: &Clip,
    s: &SweepState,
    rows: &[SweepRow],
    ui: &mut egui::Ui,
    cmds: &mut Vec<Command>,
) {
    let points: Vec<[f64; 2]> = rows
        .iter()
        .filter_map(|r| s.score.of(r).map(|y| [r.value, y]))
        .collect();
    let current = clip.params.get(&s.param).unwrap_or(0.0);
    let mut pick = None;
    let mut hover = None;
    let nearest = |x: f64| {
        rows.iter()
            .filter(|r| s.score.of(r).is_some())
            .min_by(|a, b| (a.value - x).abs().total_cmp(&(b.value - x).abs()))
    };
    egui_plot::Plot::new("sweep_plot")
        .height(160.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .show_axes([true, true])
        .y_axis_min_width(36.0)
        .x_axis_label(s.param.clone())
        .y_axis_label(s.score.name())
        .show(ui, |p| {
            // The pointer's last position is known wherever it is: only over the plot is a
            // point hovered.
            if let Some(c) = p.pointer_coordinate().filter(|_| p.response().hovered()) {
                hover = nearest(c.x).map(|r| (r.value, s.score.of(r)));
            }
            p.line(egui_plot::Line::new(s.score.name(), points.clone()));
            p.points(egui_plot::Points::new("values", points.clone()).radius(3.0));
            p.vline(egui_plot::VLine::new("current value", current));
            if p.response().clicked() {
                if let Some(c) = p.pointer_coordinate() {
                    pick = rows
                        .iter()
                        .min_by(|a, b| (a.value - c.x).abs().total_cmp(&(b.value - c.x).abs()))
                        .map(|r| r.value);
                }
            }
        });
    // The readout of the value under the pointer, else the current value's (when it was swept).
    let at_current = || {
        nearest(current)
            .filter(|r| (r.value - current).abs() <= 1e-9 * current.abs().max(1.0))
            .map(|r| (r.value, s.score.of(r)))
    };
    let (readout, what) = match hover {
        Some(h) => (Some(h), ""),
        None => (at_current(), "current: "),
    };
    if let Some((v, Some(y))) = readout {
        let y = if y.fract() == 0.0 {
            format!("{y:.0}")
        } else {
            format!("{y:.3}")
        };
        ui.label(format!("{what}{} = {v}: {} {y}", s.param, s.score.name()));
    } else {
        // The readout's line is kept, so that what is below does not jump as the pointer
        // comes and goes.
        ui.weak("Point at the plot to read a value.");
    }
    ui.weak("Click the plot to use the nearest value.");
    if let Some(v) = pick {
        let mut p = clip.params.clone();
        if p.set(&s.param, v).is_ok() {
            cmds.push(Command::SetParams(p));
        }
    }
}
