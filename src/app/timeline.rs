//! The bottom panel: playback controls, the timeline slider, the counts plot, analysis progress.

use super::clip::Clip;
use super::command::Command;
use super::eval_panel::EvalState;
use super::theme;
use trafficscope::analysis::AnalysisStore;
use trafficscope::class::Class;
use trafficscope::viewer::playback::{format_time, TimeCommand, SPEEDS};

/// The counts plot's height: 80 points, less in a low window (the frame keeps its room).
fn plot_height(ui: &egui::Ui) -> f32 {
    (ui.ctx().content_rect().height() * 0.1).clamp(40.0, 80.0)
}

/// The "go to frame" field: its text, and whether it takes the keyboard focus.
pub struct GoTo<'a> {
    pub text: &'a mut String,
    pub focus: &'a mut bool,
}

/// The bottom panel.
pub fn timeline_ui(
    clip: Option<&Clip>,
    show_plot: bool,
    eval: &mut EvalState,
    mut goto: GoTo<'_>,
    ui: &mut egui::Ui,
    cmds: &mut Vec<Command>,
) {
    egui::Panel::bottom("timeline")
        .resizable(false)
        .show(ui, |ui| {
            let Some(clip) = clip else {
                ui.label("No clip");
                return;
            };
            let frame_count = clip.info.frame_count.max(1);
            let (playing, speed, looping, frame_no, time_secs) = (
                clip.time.playing,
                clip.time.speed,
                clip.time.looping,
                clip.time.frame_no(),
                clip.time.time_secs(),
            );

            // After V: A's totals (the run under way, if any, is B's). During a re-run: the
            // last finished run's, greyed, with the re-run's progress beside them.
            let (shown, updating) = clip.panel_store();
            let progress = if clip.show_pinned {
                clip.shown_store()
            } else {
                &clip.store
            };
            let row_h = ui.spacing().interact_size.y;
            ui.horizontal(|ui| {
                ui.set_min_height(row_h);
                if updating {
                    updating_ui(shown, progress.frames_done(), frame_count, ui);
                } else {
                    progress_ui(progress, frame_count, ui);
                }
            });

            // Counts over the clip, aligned with the slider below.
            // Counts of what the view shows (A after V); during a re-run, the last finished
            // run's. Before any count the plot's place is kept (the layout does not jump).
            if show_plot && !shown.frame_counts.is_empty() {
                counts_plot_ui(shown, updating, frame_count, frame_no, ui, cmds);
            } else if show_plot {
                // The plot's legend line and its height, so that the frame above does not move
                // when the first counts arrive.
                ui.horizontal(|ui| {
                    for c in Class::ALL {
                        ui.colored_label(theme::MUTED, format!("{c}s in frame"));
                    }
                });
                let (r, _) = ui.allocate_exact_size(
                    egui::vec2(super::widths::slider_width(ui), plot_height(ui)),
                    egui::Sense::hover(),
                );
                ui.painter().text(
                    r.center(),
                    egui::Align2::CENTER_CENTER,
                    "counts appear as the analysis proceeds",
                    egui::FontId::proportional(13.0),
                    theme::MUTED,
                );
            }
            // The camera motion over the clip, when stabilising.
            if show_plot && super::motion_plot::has_motion(&clip.store) {
                let store = &clip.store;
                super::motion_plot::motion_plot_ui(store, frame_count, frame_no, ui, cmds);
            }

            // The timeline slider, 1-based.
            let mut slider_value = frame_no;
            ui.spacing_mut().slider_width = super::widths::slider_width(ui);
            let r = ui.add(
                egui::Slider::new(&mut slider_value, 1..=frame_count)
                    .text("Frame")
                    .clamping(egui::SliderClamping::Always),
            );
            if r.changed() {
                cmds.push(Command::Time(TimeCommand::Seek(slider_value - 1)));
            }
            if eval.open {
                let w = ui.spacing().slider_width;
                super::eval_panel::window_strip_ui(clip, eval, ui, w);
            }

            controls_ui(
                frame_count,
                &mut goto,
                ui,
                cmds,
                (playing, speed, looping, frame_no, time_secs),
            );
        });
}

/// The analysis's progress, or what it found once finished.
fn progress_ui(store: &AnalysisStore, frame_count: usize, ui: &mut egui::Ui) {
    if !store.finished {
        let done = store.frames_done();
        let frac = done as f32 / frame_count as f32;
        ui.add(
            egui::ProgressBar::new(frac)
                .text(format!("Analysing: frame {done} of {frame_count}"))
                .show_percentage(),
        );
    } else {
        ui.label(format!(
            "Analysed {} frames in {:.1} s — {}",
            store.frames_done(),
            store.seconds,
            found(store)
        ));
    }
}

/// A re-run under way: its progress, small, beside what the last finished run found (greyed).
fn updating_ui(settled: &AnalysisStore, done: usize, frame_count: usize, ui: &mut egui::Ui) {
    let h = ui.text_style_height(&egui::TextStyle::Body);
    ui.add(egui::Spinner::new().size(h));
    ui.label(format!("Updating: frame {done} of {frame_count}"));
    ui.weak(format!("— previous run: {}", found(settled)));
}

/// What a finished run counted, in words.
fn found(store: &AnalysisStore) -> String {
    let n = |k: u32, one: &str| format!("{k} {one}{}", if k == 1 { "" } else { "s" });
    format!(
        "counted {}, {}, {}",
        n(store.totals.car, "car"),
        n(store.totals.bike, "bike"),
        n(store.totals.pedestrian, "pedestrian")
    )
}

/// Objects per class in each frame over the clip (a click goes to a frame); `stale`: greyed,
/// a re-run is updating them.
fn counts_plot_ui(
    store: &AnalysisStore,
    stale: bool,
    frame_count: usize,
    frame_no: usize,
    ui: &mut egui::Ui,
    cmds: &mut Vec<Command>,
) {
    let mut seek = None;
    let series = |c: usize| -> Vec<[f64; 2]> {
        store
            .frame_counts
            .iter()
            .enumerate()
            .map(|(k, fc)| [(k + 1) as f64, f64::from(fc.visible[c])])
            .collect()
    };
    // The legend is a line of text above (never over the first frames); the plot is as wide as
    // the slider below, with no y axis beside it and no side margins, so that a frame is where
    // the slider has it; its whole counts are written inside, at the left edge.
    let color = |c: Class| {
        let col = theme::class_color(c);
        if stale {
            col.gamma_multiply(0.35)
        } else {
            col
        }
    };
    ui.horizontal(|ui| {
        for c in Class::ALL {
            ui.colored_label(color(c), format!("{c}s in frame"));
        }
        if stale {
            ui.weak("(previous run; updating)");
        }
    });
    let plot = egui_plot::Plot::new("counts_plot")
        .height(plot_height(ui))
        .width(super::widths::slider_width(ui))
        .include_x(1.0)
        .include_x(frame_count as f64)
        .include_y(0.0)
        .set_margin_fraction(egui::Vec2::new(0.0, 0.1))
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .show_axes([true, false])
        // Whole counts only: the grid's lines at integers, labelled inside the plot (below).
        .y_grid_spacer(count_marks)
        .show_x(false)
        .show_y(false);
    let resp = plot.show(ui, |p| {
        for (i, c) in Class::ALL.iter().enumerate() {
            p.line(egui_plot::Line::new(format!("{c}s in frame"), series(i)).color(color(*c)));
        }
        p.vline(egui_plot::VLine::new("current frame", frame_no as f64).color(theme::SELECTED));
        if p.response().clicked() {
            seek = p.pointer_coordinate().map(|c| c.x);
        }
    });
    count_labels(ui, &resp.transform);
    // The counts of the frame under the pointer.
    if let Some(pos) = resp.response.hover_pos() {
        let k = resp.transform.value_from_position(pos).x.round().max(1.0) as usize;
        if let Some(fc) = store.frame_counts.get(k - 1) {
            let n = |i: usize, one: &str| {
                let v = fc.visible[i];
                format!("{v} {one}{}", if v == 1 { "" } else { "s" })
            };
            let text = format!(
                "frame {k}: {}, {}, {}",
                n(0, "car"),
                n(1, "bike"),
                n(2, "pedestrian")
            );
            resp.response.on_hover_text_at_pointer(text);
        }
    }
    if let Some(x) = seek {
        cmds.push(Command::GoTo(
            (x.round().max(1.0) as usize).min(frame_count),
        ));
    }
}

/// The counts plot's grid: whole counts, a step of 1, 2, 5, 10, … so that at most four lines
/// show.
fn count_marks(input: egui_plot::GridInput) -> Vec<egui_plot::GridMark> {
    let top = input.bounds.1.max(1.0);
    let step = [1.0, 2.0, 5.0]
        .into_iter()
        .flat_map(|m| (0..6).map(move |e| m * 10f64.powi(e)))
        .filter(|s| top / s <= 4.0)
        .fold(f64::INFINITY, f64::min);
    let step = if step.is_finite() { step } else { top };
    (0..)
        .map(|i| f64::from(i) * step)
        .take_while(|v| *v <= top)
        .map(|value| egui_plot::GridMark {
            value,
            step_size: step,
        })
        .collect()
}

/// The y values of the grid, written inside the plot at its left edge (a y axis beside the plot
/// would move it off the slider's frames).
fn count_labels(ui: &egui::Ui, t: &egui_plot::PlotTransform) {
    let (frame, b) = (*t.frame(), t.bounds());
    let input = egui_plot::GridInput {
        bounds: (b.min()[1], b.max()[1]),
        base_step_size: 1.0,
    };
    let painter = ui.painter().with_clip_rect(frame);
    let font = egui::FontId::proportional(10.0);
    // Zero is the plot's floor; the values above it are labelled, each on a dark chip so that
    // it reads over the lines.
    for m in count_marks(input).into_iter().filter(|m| m.value > 0.0) {
        let y = t.position_from_point_y(m.value);
        if y < frame.top() + 5.0 || y > frame.bottom() - 5.0 {
            continue;
        }
        let galley = painter.layout_no_wrap(format!("{}", m.value), font.clone(), theme::MUTED);
        let at = egui::pos2(frame.left() + 2.0, y - galley.size().y / 2.0);
        let chip = egui::Rect::from_min_size(at, galley.size()).expand(1.0);
        painter.rect_filled(chip, 2.0, theme::STATUS_BG);
        painter.galley(at, galley, theme::MUTED);
    }
}

/// The width of `text` in the body font.
fn text_width(ui: &egui::Ui, text: &str) -> f32 {
    let font = egui::TextStyle::Body.resolve(ui.style());
    ui.painter()
        .layout_no_wrap(text.to_string(), font, egui::Color32::WHITE)
        .size()
        .x
}

/// Playing, speed, looping, frame number (1-based) and time of the timeline.
type TimeState = (bool, f64, bool, usize, f64);

/// The playback buttons, the frame and time, go to a frame, speed, loop, help.
fn controls_ui(
    frame_count: usize,
    goto: &mut GoTo<'_>,
    ui: &mut egui::Ui,
    cmds: &mut Vec<Command>,
    state: TimeState,
) {
    let (playing, speed, looping, frame_no, time_secs) = state;
    // Wrapped: in a narrow window the controls take two rows rather than run off the edge.
    ui.horizontal_wrapped(|ui| {
        if ui.button("First").clicked() {
            cmds.push(Command::Time(TimeCommand::First));
        }
        if ui.button("-10").clicked() {
            cmds.push(Command::Time(TimeCommand::Step(-10)));
        }
        if ui.button("-1").clicked() {
            cmds.push(Command::Time(TimeCommand::Step(-1)));
        }
        // As wide as "Pause" either way: the controls after it do not move when play starts.
        let pause = text_width(ui, "Pause") + 2.0 * ui.spacing().button_padding.x;
        let size = [pause, ui.spacing().interact_size.y];
        let label = if playing { "Pause" } else { "Play" };
        if ui.add_sized(size, egui::Button::new(label)).clicked() {
            cmds.push(Command::Time(TimeCommand::TogglePlay));
        }
        if ui.button("+1").clicked() {
            cmds.push(Command::Time(TimeCommand::Step(1)));
        }
        if ui.button("+10").clicked() {
            cmds.push(Command::Time(TimeCommand::Step(10)));
        }
        if ui.button("Last").clicked() {
            cmds.push(Command::Time(TimeCommand::Last));
        }
        ui.separator();
        // A fixed width (that of the last frame's number, every digit an 8): the controls
        // after it stay put as the frame number grows a digit.
        let time = format_time(time_secs);
        let widest: String = format!("frame {frame_count} / {frame_count}   {time}")
            .chars()
            .map(|c| if c.is_ascii_digit() { '8' } else { c })
            .collect();
        let size = [text_width(ui, &widest), ui.spacing().interact_size.y];
        ui.add_sized(
            size,
            egui::Label::new(format!("frame {frame_no} / {frame_count}   {time}")),
        );
        ui.separator();
        let goto_label = ui.label("Go to:");
        let field = ui
            .add(
                egui::TextEdit::singleline(&mut *goto.text)
                    .desired_width(60.0)
                    .hint_text("frame"),
            )
            .labelled_by(goto_label.id);
        if *goto.focus {
            field.request_focus();
            *goto.focus = false;
        }
        if field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
            match goto.text.trim().parse::<usize>() {
                Ok(n) => cmds.push(Command::GoTo(n)),
                Err(_) => {
                    if !goto.text.trim().is_empty() {
                        cmds.push(Command::ShowError(format!(
                            "\"{}\" is not a frame number.",
                            goto.text.trim()
                        )));
                    }
                }
            }
            goto.text.clear();
        }
        ui.separator();
        let mut s = speed;
        egui::ComboBox::from_label("Speed")
            .selected_text(format!("{s}×"))
            .show_ui(ui, |ui| {
                for v in SPEEDS {
                    ui.selectable_value(&mut s, v, format!("{v}×"));
                }
            });
        if s != speed {
            cmds.push(Command::Time(TimeCommand::SetSpeed(s)));
        }
        let mut l = looping;
        if ui.checkbox(&mut l, "Loop").changed() {
            cmds.push(Command::Time(TimeCommand::ToggleLoop));
        }
        ui.separator();
        if ui.button("Help").clicked() {
            cmds.push(Command::ToggleHelp);
        }
    });
}
