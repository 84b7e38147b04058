//! The parameters panel: every parameter of the method, grouped by stage, with its unit, the
//! paper's value marked, and a reset; presets; save and load; pin as A for an A/B comparison.

use super::{theme, Command, TrafficscopeApp};
use trafficscope::params::{self, Kind, Params, Stage, SPECS};

/// Named parameter sets offered in the panel.
pub fn presets() -> Vec<(&'static str, Params)> {
    vec![
        ("Paper (defaults)", Params::default()),
        (
            // Measured on the two real clips (README, "Presets"): fewer fragments and ghosts.
            "Steadier (c 2.5, std floor 12, close 3)",
            Params {
                c: 2.5,
                min_std: 12.0,
                close_radius: 3,
                ..Params::default()
            },
        ),
        (
            "OpenCV MOG2",
            Params {
                background_model: params::BackgroundModelKind::Mog2,
                ..Params::default()
            },
        ),
        (
            "OpenCV KNN",
            Params {
                background_model: params::BackgroundModelKind::Knn,
                ..Params::default()
            },
        ),
    ]
}

fn stage_name(s: Stage) -> &'static str {
    match s {
        Stage::Background => "Background",
        Stage::Detection => "Detection",
        Stage::Tracking => "Tracking",
        Stage::Recognition => "Recognition",
    }
}

/// One parameter's widget; returns the new value when the user changed it.
fn param_ui(ui: &mut egui::Ui, p: &Params, spec: &params::ParamSpec) -> Option<f64> {
    let value = p.get(spec.key)?;
    let mut out = None;
    ui.horizontal(|ui| {
        let label = ui.label(spec.key).on_hover_text(spec.doc);
        match spec.kind {
            Kind::Bool => {
                let mut b = value != 0.0;
                if ui.checkbox(&mut b, "").labelled_by(label.id).changed() {
                    out = Some(f64::from(u8::from(b)));
                }
            }
            Kind::Choice(names) => {
                let mut i = value as usize;
                egui::ComboBox::from_id_salt(spec.key)
                    .selected_text(names.get(i).copied().unwrap_or("?"))
                    .show_ui(ui, |ui| {
                        for (j, n) in names.iter().enumerate() {
                            ui.selectable_value(&mut i, j, *n);
                        }
                    });
                if i as f64 != value {
                    out = Some(i as f64);
                }
            }
            Kind::Int => {
                let mut v = value as i64;
                let (lo, hi) = (spec.min as i64, slider_max(spec) as i64);
                let r = ui
                    .add(
                        egui::Slider::new(&mut v, lo..=hi)
                            .clamping(egui::SliderClamping::Never)
                            .logarithmic(hi > 1000),
                    )
                    .labelled_by(label.id);
                if r.changed() {
                    out = Some((v as f64).clamp(spec.min, spec.max));
                }
            }
            Kind::Float => {
                let mut v = value;
                let log = spec.min > 0.0 && spec.max / spec.min > 1e3;
                let r = ui
                    .add(
                        egui::Slider::new(&mut v, spec.min..=slider_max(spec))
                            .clamping(egui::SliderClamping::Never)
                            .logarithmic(log)
                            .max_decimals(4),
                    )
                    .labelled_by(label.id);
                if r.changed() {
                    out = Some(v.clamp(spec.min, spec.max));
                }
            }
        }
        if !spec.unit.is_empty() {
            ui.weak(spec.unit);
        }
        if let Some(paper) = spec.paper {
            let text = match spec.kind {
                Kind::Choice(n) => n.get(paper as usize).copied().unwrap_or("?").to_string(),
                Kind::Bool => (paper != 0.0).to_string(),
                _ => format!("{paper}"),
            };
            if value == paper {
                ui.colored_label(theme::PAPER_VALUE, "= paper");
            } else {
                ui.weak(format!("paper {text}"));
            }
        }
        let default = Params::default().get(spec.key);
        if default != Some(value)
            && ui
                .small_button("reset")
                .on_hover_text("back to the default")
                .clicked()
        {
            out = default;
        }
    });
    out
}

/// The slider's upper end: the allowed maximum, or a practical one for huge ranges (typed
/// values beyond it are still accepted up to the allowed maximum).
fn slider_max(spec: &params::ParamSpec) -> f64 {
    match spec.key {
        "init_frames" => 500.0,
        "absorb_frames" => 500.0,
        "min_area" => 5000.0,
        "search_window" => 200.0,
        "max_missed" => 100.0,
        "merge_distance" => 100.0,
        "mog2_history" | "knn_history" => 5000.0,
        _ => spec.max,
    }
}

pub fn params_panel_ui(app: &mut TrafficscopeApp, ui: &mut egui::Ui) {
    let mut cmds = Vec::new();
    egui::Panel::left("params_panel")
        .resizable(true)
        .default_size(380.0)
        .show(ui, |ui| {
            let Some(clip) = app.clip.as_ref() else {
                ui.label("No clip open.");
                return;
            };
            let current = clip.params.clone();
            let mut new = current.clone();
            let store = &clip.store;
            let mut status = Vec::new();
            if let Some(pv) = &clip.preview {
                if !store.is_fresh(pv.frame_idx) {
                    status.push(format!(
                        "Preview of frame {} ({}, {:.1} ms); re-analysing: {} of {} frames",
                        pv.frame_idx + 1,
                        if pv.exact { "exact" } else { "approximate" },
                        pv.millis,
                        store.frames_done(),
                        clip.info.frame_count
                    ));
                }
            } else if !store.finished {
                status.push(format!(
                    "Analysing: {} of {} frames",
                    store.frames_done(),
                    clip.info.frame_count
                ));
            }
            if let Some(ran) = store.ran.filter(|_| store.finished) {
                status.push(format!(
                "Last run: background {} frames, detection {}, tracking {}, recognition {} objects",
                ran.background, ran.detection, ran.tracking, ran.recognition
            ));
            }
            ui.heading("Parameters");
            ui.horizontal_wrapped(|ui| {
                egui::ComboBox::from_label("Preset")
                    .selected_text("choose…")
                    .show_ui(ui, |ui| {
                        for (name, p) in presets() {
                            if ui.selectable_label(p == current, name).clicked() {
                                new = p;
                            }
                        }
                    });
                if ui.button("Load…").clicked() {
                    cmds.push(Command::LoadParamsDialog);
                }
                if ui.button("Save…").clicked() {
                    cmds.push(Command::SaveParamsDialog);
                }
            });
            for line in status {
                ui.weak(line);
            }
            ui.separator();
            ab_ui(app, ui, &mut cmds);
            super::sweep_panel::sweep_ui(app, ui, &mut cmds);
            ui.separator();
            egui::ScrollArea::vertical()
                .id_salt("params_scroll")
                .show(ui, |ui| {
                    for stage in [
                        Stage::Background,
                        Stage::Detection,
                        Stage::Tracking,
                        Stage::Recognition,
                    ] {
                        egui::CollapsingHeader::new(stage_name(stage))
                            .default_open(true)
                            .show(ui, |ui| {
                                for spec in SPECS.iter().filter(|s| s.stage == stage) {
                                    if let Some(v) = param_ui(ui, &new, spec) {
                                        // The range comes from the validation: an out-of-range value is refused.
                                        let _ = new.set(spec.key, v);
                                    }
                                }
                            });
                    }
                });
            if new != current && new.validate().is_ok() {
                cmds.push(Command::SetParams(new));
            }
        });
    for c in cmds {
        app.command(c);
    }
}

fn ab_ui(app: &TrafficscopeApp, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
    let Some(clip) = app.clip.as_ref() else {
        return;
    };
    ui.heading("A/B comparison");
    ui.horizontal(|ui| {
        if ui
            .button("Pin as A")
            .on_hover_text("keep these parameters and their results as A")
            .clicked()
        {
            cmds.push(Command::PinA);
        }
        if clip.pinned.is_some() {
            let label = if clip.show_pinned {
                "Showing A (V: show B)"
            } else {
                "Showing B (V: show A)"
            };
            if ui.button(label).clicked() {
                cmds.push(Command::ToggleAB);
            }
            if ui.button("Unpin").clicked() {
                cmds.push(Command::Unpin);
            }
        }
    });
    super::compare::compare_ui(clip, ui, cmds);
}
