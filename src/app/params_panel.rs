//! The parameters panel: every parameter of the method, grouped by stage, with its unit, the
//! paper's value marked, and a reset; presets; save and load; pin as A for an A/B comparison.

use super::clip::Clip;
use super::command::Command;
use super::sweep_panel::SweepState;
use super::theme;
use super::tune_panel::TuneState;
use trafficscope::params::{self, Kind, Params, Stage, SPECS};

/// Named parameter sets offered in the panel (the library's [`params::PRESETS`]), each with
/// the scores measured with it on the two real clips.
pub fn presets() -> Vec<(&'static str, Params, String)> {
    params::PRESETS
        .iter()
        .map(|p| {
            (
                p.label,
                p.params(),
                format!("{}. Measured: {}", p.doc, p.scores.summary()),
            )
        })
        .collect()
}

/// Whether a parameter does anything with these parameters: the MOG2 and KNN keys only with
/// their model (`learning_rate` with either).
fn applies(key: &str, p: &Params) -> bool {
    let model = p.get("background_model").unwrap_or(0.0) as i64;
    match key {
        k if k.starts_with("mog2_") => model == 1,
        k if k.starts_with("knn_") => model == 2,
        "learning_rate" => model != 0,
        _ => true,
    }
}

/// A Shift+drag on a slider: the value moves a tenth as fast as the pointer (fine steps).
pub fn fine_drag(value: f64, delta_px: f32, lo: f64, hi: f64, width_px: f32) -> f64 {
    let per_px = (hi - lo) / f64::from(width_px.max(1.0));
    (value + f64::from(delta_px) * per_px * 0.1).clamp(lo, hi)
}

/// A Shift+drag on a parameter's slider: the value from where the drag started (or Shift was
/// pressed) plus a tenth of the pointer's motion since, linear or logarithmic as the slider
/// is; `None` when it is not such a drag (the slider's own value applies).
fn fine_steps(
    ui: &egui::Ui,
    r: &egui::Response,
    spec: &params::ParamSpec,
    value: f64,
    log: bool,
) -> Option<f64> {
    let id = r.id.with("fine_drag");
    let shift = ui.input(|i| i.modifiers.shift);
    if !(shift && r.dragged()) {
        ui.data_mut(|d| d.remove::<(f64, f32)>(id));
        return None;
    }
    let (start, moved) = ui
        .data(|d| d.get_temp::<(f64, f32)>(id))
        .unwrap_or((value, 0.0));
    let moved = moved + r.drag_delta().x;
    ui.data_mut(|d| d.insert_temp(id, (start, moved)));
    let (lo, hi) = (spec.min, slider_max(spec));
    let w = ui.spacing().slider_width;
    let fine = if log {
        // In the slider's own (logarithmic) scale.
        let l = |v: f64| v.max(1e-9).max(lo.max(1e-9)).ln();
        fine_drag(l(start), moved, l(lo), l(hi), w).exp()
    } else {
        fine_drag(start, moved, lo, hi, w)
    };
    Some(fine.clamp(spec.min, spec.max))
}

fn stage_name(s: Stage) -> &'static str {
    match s {
        Stage::Background => "Background",
        Stage::Detection => "Detection",
        Stage::Tracking => "Tracking",
        Stage::Recognition => "Recognition",
    }
}

/// Beside a pixel size that scales with the frame: its value at the open clip's size (across ×
/// down with `scale_axes` on another aspect), the whole description on hover.
fn pixel_value_ui(ui: &mut egui::Ui, p: &Params, spec: &params::ParamSpec, size: (usize, usize)) {
    let scaled = params::scale::pixel_power(spec.key).is_some();
    if !p.scale_to_frame || !scaled {
        return;
    }
    let num = |v: f64| {
        if v.fract() == 0.0 {
            format!("{v}")
        } else {
            format!("{v:.1}")
        }
    };
    let shown = match p.across_down(spec.key, size.0, size.1) {
        Some((x, y)) => Some(format!("{}×{}", num(x), num(y))),
        None => p.pixel_value(spec.key, size.0, size.1).map(num),
    };
    if let Some(v) = shown {
        // The whole description only while hovered (it scales every pixel size).
        let text = format!("= {v} {} at {}x{}", spec.unit, size.0, size.1);
        fitted(ui, egui::RichText::new(text).weak()).on_hover_ui(|ui| {
            let detail = p
                .describe_pixels(size.0, size.1)
                .into_iter()
                .find(|l| l.starts_with(&format!("{} =", spec.key)))
                .unwrap_or_default();
            ui.label(format!(
                "the value used at this clip's frame size (scale_to_frame): {detail}"
            ));
        });
    }
}

/// One parameter's widget; returns the new value when the user changed it. `size` is the open
/// clip's frame size (a pixel size that scales with the frame shows its value there).
fn param_ui(
    ui: &mut egui::Ui,
    p: &Params,
    spec: &params::ParamSpec,
    size: (usize, usize),
    scene: Option<&params::scene::Change>,
) -> Option<f64> {
    let value = p.get(spec.key)?;
    let mut out = None;
    // Wrapped: what does not fit the panel's width (the unit, the paper's value, `reset`) goes
    // on under the slider rather than past the panel's edge, out of sight and out of reach.
    ui.horizontal_wrapped(|ui| {
        // Each piece whole on one row ("= paper" was cut into "=" and "paper" on two).
        ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Extend);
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
                wrap_unless_slider_fits(ui);
                let mut v = value as i64;
                let (lo, hi) = (spec.min as i64, slider_max(spec) as i64);
                let log = hi > 1000;
                let r = ui
                    .add(
                        egui::Slider::new(&mut v, lo..=hi)
                            .clamping(egui::SliderClamping::Never)
                            .logarithmic(log),
                    )
                    .labelled_by(label.id)
                    .on_hover_text("Shift+drag: fine steps");
                out = match fine_steps(ui, &r, spec, value, log) {
                    Some(fine) => Some(fine.round()),
                    None => r.changed().then(|| (v as f64).clamp(spec.min, spec.max)),
                }
                .filter(|f| *f != value);
            }
            Kind::Float => {
                wrap_unless_slider_fits(ui);
                let mut v = value;
                let log = spec.min > 0.0 && spec.max / spec.min > 1e3;
                let r = ui
                    .add(
                        egui::Slider::new(&mut v, spec.min..=slider_max(spec))
                            .clamping(egui::SliderClamping::Never)
                            .logarithmic(log)
                            .max_decimals(4),
                    )
                    .labelled_by(label.id)
                    .on_hover_text("Shift+drag: fine steps");
                out = match fine_steps(ui, &r, spec, value, log) {
                    Some(fine) => Some(fine),
                    None => r.changed().then(|| v.clamp(spec.min, spec.max)),
                }
                .filter(|f| *f != value);
            }
        }
        if let Some(v) = notes_ui(ui, spec, value, (p, size), scene) {
            out = Some(v);
        }
    });
    out
}

/// After a parameter's widget: its unit, its value at the clip's size, what the scene made of
/// it, the paper's value, and `reset` (returns the default when clicked).
fn notes_ui(
    ui: &mut egui::Ui,
    spec: &params::ParamSpec,
    value: f64,
    (p, size): (&Params, (usize, usize)),
    scene: Option<&params::scene::Change>,
) -> Option<f64> {
    if !spec.unit.is_empty() {
        fitted(ui, egui::RichText::new(spec.unit).weak());
    }
    pixel_value_ui(ui, p, spec, size);
    if let Some(c) = scene {
        let to = match spec.kind {
            Kind::Bool => if c.to != 0.0 { "on" } else { "off" }.to_string(),
            _ => params::scene::short_number(c.to),
        };
        let text = egui::RichText::new(format!("-> {to}")).color(theme::SCENE_VALUE);
        fitted(ui, text).on_hover_text(format!(
            "adapt_to_scene: the run used {to} at this clip's frame size: {}",
            c.why
        ));
    }
    if let Some(paper) = spec.paper {
        let text = match spec.kind {
            Kind::Choice(n) => n.get(paper as usize).copied().unwrap_or("?").to_string(),
            Kind::Bool => (paper != 0.0).to_string(),
            _ => format!("{paper}"),
        };
        if value == paper {
            fitted(ui, egui::RichText::new("= paper").color(theme::PAPER_VALUE));
        } else {
            fitted(ui, egui::RichText::new(format!("paper {text}")).weak());
        }
    }
    let default = Params::recommended().get(spec.key);
    if default == Some(value) {
        return None;
    }
    wrap_unless_fits(ui, "reset", 2.0 * ui.spacing().button_padding.x);
    ui.small_button("reset")
        .on_hover_text("back to the default (the best measured preset)")
        .clicked()
        .then_some(default)
        .flatten()
}

/// A label, on a new row unless it fits on this one.
fn fitted(ui: &mut egui::Ui, text: egui::RichText) -> egui::Response {
    wrap_unless_fits(ui, text.text(), 0.0);
    ui.label(text)
}

/// The room left on this row, up to what is in sight: a wrapped row's `available_width` is a
/// whole row's, and the scrolled area is as wide as anything that ever went past the panel.
fn room(ui: &egui::Ui) -> f32 {
    ui.clip_rect().right().min(ui.max_rect().right()) - ui.cursor().min.x
}

/// A new row unless `text` (and `extra` points, a button's padding) fits on this one.
fn wrap_unless_fits(ui: &mut egui::Ui, text: &str, extra: f32) {
    let font = egui::TextStyle::Body.resolve(ui.style());
    let w = ui
        .painter()
        .layout_no_wrap(text.to_string(), font, egui::Color32::WHITE)
        .size()
        .x;
    if room(ui) < w + extra {
        ui.end_row();
    }
}

/// A new row unless a slider and its value box fit beside the name: egui lays a slider out in
/// a horizontal of its own, which a wrapped row does not move down whole (at a narrow panel the
/// value box was cut off at its edge).
fn wrap_unless_slider_fits(ui: &mut egui::Ui) {
    let s = ui.spacing();
    let need = s.slider_width + s.interact_size.x + 2.0 * s.item_spacing.x;
    if room(ui) < need {
        ui.end_row();
    }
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

/// The parameters panel's width for a window `window_w` points wide.
pub fn params_width(window_w: f32) -> f32 {
    (window_w * 0.28).clamp(220.0, 360.0)
}

pub fn params_panel_ui(
    clip: Option<&Clip>,
    sweep: &SweepState,
    tune: &TuneState,
    ui: &mut egui::Ui,
    cmds: &mut Vec<Command>,
) {
    // A fixed width that follows the window only; everything below the presets scrolls.
    let w = params_width(ui.ctx().content_rect().width());
    egui::Panel::left("params_panel")
        .resizable(false)
        .exact_size(w)
        .show(ui, |ui| {
            let Some(clip) = clip else {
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
            let all = presets();
            let chosen = all.iter().find(|(_, p, _)| *p == current);
            ui.horizontal_wrapped(|ui| {
                egui::ComboBox::from_label("Preset")
                    .selected_text(chosen.map_or("custom", |(name, _, _)| *name))
                    .show_ui(ui, |ui| {
                        for (name, p, scores) in all.iter().cloned() {
                            if ui
                                .selectable_label(p == current, name)
                                .on_hover_text(scores)
                                .clicked()
                            {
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
            // Two lines, always (the full text on hover): a change that makes the set custom,
            // or starts a re-run, does not move the sliders under the pointer.
            let description = chosen.map_or("custom parameters", |(_, _, s)| s.as_str());
            let status = status.join("; ");
            let origin = format!("In use: {}", clip.params_origin);
            for text in [origin.as_str(), description, status.as_str()] {
                let label = egui::Label::new(egui::RichText::new(text).weak()).truncate();
                let r = ui.add(label);
                if !text.is_empty() {
                    r.on_hover_text(text);
                }
            }
            ui.separator();
            super::panels::fixed_width_scroll(ui, "params_scroll", |ui| {
                ab_ui(clip, ui, cmds);
                super::sweep_panel::sweep_ui(clip, sweep, ui, cmds);
                ui.separator();
                // Tuning's results can be long: they scroll with the parameters.
                super::tune_panel::tune_ui(clip, tune, ui, cmds);
                let scene = scene_ui(clip, &current, ui);
                for stage in [
                    Stage::Background,
                    Stage::Detection,
                    Stage::Tracking,
                    Stage::Recognition,
                ] {
                    egui::CollapsingHeader::new(stage_name(stage))
                        .default_open(true)
                        .show(ui, |ui| {
                            let shown = |s: &&params::ParamSpec| {
                                s.stage == stage && applies(s.key, &current)
                            };
                            for spec in SPECS.iter().filter(shown) {
                                let size = (clip.info.width, clip.info.height);
                                let change = scene.iter().find(|c| c.key == spec.key);
                                if let Some(v) = param_ui(ui, &new, spec, size, change) {
                                    // A value typed out of the range is refused, and says so.
                                    if let Err(e) = new.set(spec.key, v) {
                                        cmds.push(Command::ShowError(e.to_string()));
                                    }
                                }
                            }
                        });
                }
            });
            if new != current && new.validate().is_ok() {
                cmds.push(Command::SetParams(new));
            }
        });
}

/// What the last run from the background measured of the clip and what it changed
/// (`adapt_to_scene`), as `params --describe` prints it.
fn scene_ui(clip: &Clip, current: &Params, ui: &mut egui::Ui) -> Vec<params::scene::Change> {
    if !current.adapt_to_scene {
        return Vec::new();
    }
    let Some(m) = clip.store.scene else {
        return Vec::new();
    };
    let (_, a) = m.adapt(
        &current
            .clone()
            .at_frame_size(clip.info.width, clip.info.height),
    );
    let changed = a.changes.len();
    let title = match changed {
        0 => "The clip's scene: every value kept".to_string(),
        1 => "The clip's scene: 1 value relaxed".to_string(),
        n => format!("The clip's scene: {n} values relaxed"),
    };
    egui::CollapsingHeader::new(title)
        .id_salt("scene_measure")
        .default_open(false)
        .show(ui, |ui| {
            ui.weak("Measured on the initialisation frames (adapt_to_scene); the sliders show the values given, the run uses these:");
            for line in a.describe() {
                ui.label(line);
            }
        });
    a.changes
}

fn ab_ui(clip: &Clip, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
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
