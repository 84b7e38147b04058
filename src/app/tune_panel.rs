//! The "Tune…" section of the parameters panel: a search for the parameters that score best on
//! the clip's ground truth (`trafficscope::experiment::tune`, as `trafficscope tune` runs it),
//! on a worker thread, with its progress and the best score so far plotted as it goes; the
//! result can be taken as B, the current parameters pinned as A.

use super::clip::Clip;
use super::command::Command;
use super::theme;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use trafficscope::experiment::tune::{self, space, Budget, Holdout, Score, TuneResult, TuneSpec};

/// The scores the app offers (box ground truth: the app's labels).
pub const SCORES: [Score; 4] = [Score::Mota, Score::Idf1, Score::Hota, Score::Count];

/// How far the worker has got: sets scored, the budget, the best score after each set.
#[derive(Debug, Clone, Default)]
pub struct Live {
    pub sets: usize,
    pub budget: usize,
    pub best: Vec<[f64; 2]>,
}

/// A search under way or done.
pub struct TuneState {
    pub score: Score,
    /// The keys to search, `k1,k2,…` (empty: those that matter for the score).
    pub keys: String,
    pub budget: usize,
    pub live: Arc<Mutex<Live>>,
    pub result: Arc<Mutex<Option<Result<TuneResult, String>>>>,
    pub stop: Arc<AtomicBool>,
    pub running: bool,
}

impl Default for TuneState {
    fn default() -> Self {
        Self {
            score: Score::Mota,
            keys: String::new(),
            budget: 60,
            live: Arc::new(Mutex::new(Live::default())),
            result: Arc::new(Mutex::new(None)),
            stop: Arc::new(AtomicBool::new(false)),
            running: false,
        }
    }
}

fn spec_of(clip: Option<&Clip>, s: &TuneState) -> Result<TuneSpec, String> {
    let clip = clip.ok_or("no clip is open")?;
    let gt = clip
        .ground_truth
        .clone()
        .ok_or("tuning needs ground truth (File > Load ground truth…, or label frames)")?;
    let window = gt
        .default_window()
        .ok_or("the ground truth has no labelled frame")?;
    let keys = if s.keys.trim().is_empty() {
        space::default_keys(&clip.params, s.score)
    } else {
        space::parse_keys(&s.keys).map_err(|e| e.to_string())?
    };
    let path = clip.path.clone();
    Ok(TuneSpec {
        open: Arc::new(move || trafficscope::video::open(&path)),
        start: clip.params.clone(),
        keys,
        score: s.score,
        truth: tune::Truth::Boxes(gt),
        window,
        holdout: Holdout::LastThird,
        budget: Budget {
            sets: Some(s.budget.max(1)),
            seconds: None,
        },
        seed: 1,
        roi: None,
    })
}

/// Starts the search on a worker thread named `tune`.
pub fn start(
    s: &mut TuneState,
    clip: Option<&Clip>,
    notices: &mut crate::app::notices::Notices,
    ctx: &egui::Context,
) {
    let spec = match spec_of(clip, s) {
        Ok(s) => s,
        Err(e) => {
            notices.error("tune", format!("Tune: {e}"));
            return;
        }
    };
    s.stop.store(false, Ordering::Relaxed);
    if let Ok(mut l) = s.live.lock() {
        *l = Live {
            budget: s.budget,
            ..Default::default()
        };
    }
    if let Ok(mut r) = s.result.lock() {
        *r = None;
    }
    let (live, result, stop) = (s.live.clone(), s.result.clone(), s.stop.clone());
    let ctx = ctx.clone();
    s.running = true;
    let work = move || {
        let out = tune::run(&spec, &stop, |p| {
            if let Ok(mut l) = live.lock() {
                l.sets = p.sets;
                l.best.push([p.sets as f64, p.best]);
            }
            ctx.request_repaint();
        });
        if let Ok(mut r) = result.lock() {
            *r = Some(out.map_err(|e| match e {
                trafficscope::Error::Cancelled => {
                    "stopped before the start point was scored".into()
                }
                e => e.to_string(),
            }));
        }
        ctx.request_repaint();
    };
    if std::thread::Builder::new()
        .name("tune".into())
        .spawn(work)
        .is_err()
    {
        notices.error("tune", "Tune: cannot start a thread");
        s.running = false;
    }
}

/// Asks the search to stop (it keeps the best set so far).
pub fn stop(s: &TuneState) {
    s.stop.store(true, Ordering::Relaxed);
}

/// Whether the worker has delivered (called each frame).
pub fn poll(s: &mut TuneState) {
    if s.running && s.result.lock().map(|r| r.is_some()).unwrap_or(false) {
        s.running = false;
    }
}

fn settings_ui(s: &TuneState, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
    let (mut score, mut keys, mut budget) = (s.score, s.keys.clone(), s.budget);
    egui::ComboBox::from_label("Tune score")
        .selected_text(score.name())
        .show_ui(ui, |ui| {
            for sc in SCORES {
                ui.selectable_value(&mut score, sc, sc.name());
            }
        });
    ui.horizontal(|ui| {
        let l = ui.label("keys");
        ui.add(
            egui::TextEdit::singleline(&mut keys)
                .hint_text("those that matter for the score")
                .desired_width(220.0),
        )
        .labelled_by(l.id);
    });
    ui.horizontal(|ui| {
        let l = ui.label("budget (sets)");
        ui.add(egui::DragValue::new(&mut budget).range(1..=10_000))
            .labelled_by(l.id);
    });
    if (score, &keys, budget) != (s.score, &s.keys, s.budget) {
        cmds.push(Command::TuneSettings {
            score,
            keys,
            budget,
        });
    }
}

/// `pinned`: a set is pinned as A already (Use as B keeps it).
fn result_ui(r: &TuneResult, pinned: bool, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
    let h = |v: Option<f64>| v.map(|v| format!("{v:.3}")).unwrap_or_else(|| "–".into());
    egui::Grid::new("tune_result").striped(true).show(ui, |ui| {
        ui.label("");
        ui.label(format!("searched {}", r.tuned_frames));
        ui.label(format!("held out {}", r.held_frames));
        ui.end_row();
        ui.label("start");
        ui.label(format!("{:.3}", r.start.score));
        ui.label(h(r.start.holdout));
        ui.end_row();
        ui.label("tuned");
        ui.label(format!("{:.3}", r.best.score));
        ui.label(h(r.best.holdout));
        ui.end_row();
    });
    ui.weak(format!(
        "{} sets in {:.1} s: {}",
        r.trail.len(),
        r.seconds,
        r.stop.describe()
    ));
    for w in r.warnings.iter().cloned().chain(r.holdout_warning()) {
        ui.colored_label(theme::ERROR_TEXT, format!("Warning: {w}"));
    }
    let changed: Vec<String> = r
        .keys
        .iter()
        .filter(|k| r.start.params.get(k) != r.best.params.get(k))
        .map(|k| {
            format!(
                "{k}: {} to {}",
                r.start.params.display_value(k),
                r.best.params.display_value(k)
            )
        })
        .collect();
    for c in &changed {
        ui.label(c);
    }
    if changed.is_empty() {
        ui.weak("No change scored better than the start point.");
    } else if ui
        .button("Use as B")
        .on_hover_text(if pinned {
            "Use the tuned parameters (B); the pinned A stays; Save… keeps them"
        } else {
            "Pin the current parameters as A and use the tuned ones (B); Save… keeps them"
        })
        .clicked()
    {
        // A set pinned already stays A (it is not replaced without a word).
        if !pinned {
            cmds.push(Command::PinA);
        }
        cmds.push(Command::SetParams(r.best.params.clone()));
    }
}

pub fn tune_ui(clip: &Clip, s: &TuneState, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
    egui::CollapsingHeader::new("Tune…")
        .default_open(false)
        .show(ui, |ui| {
            settings_ui(s, ui, cmds);
            if clip.ground_truth.is_none() {
                ui.weak("Tuning scores against ground truth: load or label some first.");
            }
            let live = s.live.lock().map(|l| l.clone()).unwrap_or_default();
            if s.running {
                ui.horizontal(|ui| {
                    ui.add(
                        egui::ProgressBar::new(live.sets as f32 / live.budget.max(1) as f32)
                            .text(format!("set {} of {}", live.sets, live.budget))
                            .desired_width(200.0),
                    );
                    if ui.button("Stop tuning").clicked() {
                        cmds.push(Command::StopTune);
                    }
                });
            } else if ui.button("Run tuning").clicked() {
                cmds.push(Command::RunTune);
            }
            if !live.best.is_empty() {
                egui_plot::Plot::new("tune_plot")
                    .height(100.0)
                    .allow_drag(false)
                    .allow_zoom(false)
                    .allow_scroll(false)
                    .x_axis_label("sets")
                    .y_axis_label(format!("best {}", s.score.name()))
                    .show(ui, |p| {
                        p.line(egui_plot::Line::new("best so far", live.best.clone()));
                    });
            }
            let result = s.result.lock().ok().and_then(|r| r.clone());
            match result {
                Some(Err(e)) => {
                    ui.colored_label(theme::ERROR_TEXT, format!("Tuning failed: {e}"));
                }
                Some(Ok(r)) => result_ui(&r, clip.pinned.is_some(), ui, cmds),
                None => {}
            }
        });
}
