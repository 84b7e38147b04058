//! Menu bar, error banner, side panel (selection, counts, objects) and the help overlay.

use super::clip::{ClassFilter, Clip};
use super::command::Command;
use super::labels::LabelState;
use super::lines::LinesState;
use super::regions::RegionsState;
use super::settings::{Overlay, Settings};
use super::shortcuts::SHORTCUTS;
use super::theme;
use std::collections::HashSet;
use trafficscope::class::Class;

/// What the menus show and change.
pub struct MenuView<'a> {
    pub settings: &'a mut Settings,
    pub clip: Option<&'a Clip>,
    pub line_tool: bool,
    pub region_tool: bool,
    pub lanes_open: &'a mut bool,
    pub label_mode: bool,
    /// A batch is under review, and its queue is shown.
    pub queue: Option<bool>,
}

/// What the side panel shows and changes.
pub struct SideView<'a> {
    pub clip: Option<&'a Clip>,
    /// The evaluation window as chosen (what Shift+R promotes by default).
    pub eval_window: Option<(usize, usize)>,
    pub labelling: &'a mut LabelState,
    pub lines: &'a mut LinesState,
    pub regions: &'a RegionsState,
    pub object_filter: &'a mut ClassFilter,
    /// Tracks the lanes' minimum length hides.
    pub hidden: &'a HashSet<u32>,
}

/// The menu bar, and the clip and its ground truth named at its right.
pub fn menu_bar_ui(app: &mut MenuView<'_>, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
    egui::Panel::top("menu_bar").show(ui, |ui| {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| file_menu_ui(app, ui, cmds));
            ui.menu_button("View", |ui| view_menu_ui(app, ui, cmds));
            ui.menu_button("Edit", |ui| edit_menu_ui(app, ui, cmds));
            ui.menu_button("Evaluate", |ui| {
                if ui.button("A-L table (E)").clicked() {
                    cmds.push(Command::ToggleEvaluation);
                }
            });
            ui.menu_button("Help", |ui| {
                if ui.button("Keyboard shortcuts (F1)").clicked() {
                    cmds.push(Command::ToggleHelp);
                }
            });
            if let Some(clip) = app.clip {
                ui.separator();
                ui.label(format!(
                    "{}  {}×{}  {} frames{}",
                    clip.info.file_name(),
                    clip.info.width,
                    clip.info.height,
                    clip.info.frame_count,
                    clip.info
                        .fps
                        .map(|f| format!("  {f:.2} fps"))
                        .unwrap_or_default()
                ));
                // Only ground truth that loaded is named.
                if let Some(p) = clip
                    .ground_truth_path
                    .as_ref()
                    .filter(|_| clip.ground_truth.is_some())
                {
                    ui.label(format!(
                        "  GT: {}",
                        p.file_name()
                            .map(|n| n.to_string_lossy())
                            .unwrap_or_default()
                    ));
                }
            }
        });
    });
}

fn file_menu_ui(app: &MenuView<'_>, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
    if ui.button("Open video…").clicked() {
        cmds.push(Command::OpenFileDialog);
    }
    if ui.button("Open image folder…").clicked() {
        cmds.push(Command::OpenFolderDialog);
    }
    if ui.button("Load ground truth…").clicked() {
        cmds.push(Command::LoadGroundTruthDialog);
    }
    if ui
        .button("Open results…")
        .on_hover_text("another tracker's results (MOT, KITTI) to review over the clip and score")
        .clicked()
    {
        cmds.push(Command::OpenResultsDialog);
    }
    if app.clip.is_some_and(|c| c.foreign.is_some()) && ui.button("Close results").clicked() {
        cmds.push(Command::CloseResults);
    }
    use super::command::QueueCmd;
    if ui
        .button("Open batch results…")
        .on_hover_text(
            "the folder `trafficscope batch --out DIR` wrote: its clips as a review queue",
        )
        .clicked()
    {
        cmds.push(Command::Queue(QueueCmd::OpenBatchDialog));
    }
    if app.queue.is_some() && ui.button("Close review queue").clicked() {
        cmds.push(Command::Queue(QueueCmd::Close));
    }
    ui.separator();
    use super::labels::LabelCmd;
    use trafficscope::ground_truth::Format;
    if ui
        .button("Import labels (JSON, MOT, CVAT XML)…")
        .on_hover_text(
            "replaces the labels; Ctrl+Z undoes. CVAT labels truck, bus and van are read as car",
        )
        .clicked()
    {
        cmds.push(Command::Label(LabelCmd::ImportDialog));
    }
    ui.menu_button("Export labels", |ui| {
        for f in [
            Format::Json,
            Format::Mot16,
            Format::MotResults,
            Format::Cvat,
        ] {
            if ui.button(format!("{}…", f.display_name())).clicked() {
                cmds.push(Command::Label(LabelCmd::ExportDialog(f)));
            }
        }
    });
    if ui.button("Save labels as…").clicked() {
        cmds.push(Command::Label(LabelCmd::SaveAsDialog));
    }
    ui.menu_button("Recent", |ui| {
        if app.settings.recent.is_empty() {
            ui.label("(none)");
        }
        for p in app.settings.recent.clone() {
            if ui.button(p.display().to_string()).clicked() {
                cmds.push(Command::Open(p));
            }
        }
    });
    ui.separator();
    if ui.button("Quit").clicked() {
        cmds.push(Command::Quit);
    }
}

fn view_menu_ui(app: &mut MenuView<'_>, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
    let o = &mut app.settings.overlays;
    ui.checkbox(&mut o.mask, "Foreground mask (M)");
    ui.add(egui::Slider::new(&mut o.mask_opacity, 0.05..=1.0).text("Mask opacity"));
    ui.checkbox(&mut o.boxes, "Boxes and ids (B)");
    ui.checkbox(&mut o.trajectories, "Trajectories (T)");
    ui.add(egui::Slider::new(&mut o.trajectory_len, 2..=500).text("Trajectory length (frames)"));
    ui.checkbox(&mut o.predictions, "Kalman predictions (K)");
    ui.checkbox(&mut o.links, "Merge/split links (J)");
    ui.checkbox(&mut o.ground_truth, "Ground truth (G)");
    picture_ui(&mut o.picture, ui);
    if ui
        .selectable_label(app.line_tool, "Counting-line tool (Shift+L)")
        .clicked()
    {
        cmds.push(Command::Lines(super::lines::LineCmd::ToggleTool));
    }
    if ui
        .selectable_label(app.region_tool, "Region-of-interest tool")
        .clicked()
    {
        cmds.push(Command::Regions(super::regions::RegionCmd::ToggleTool));
    }
    ui.checkbox(app.lanes_open, "Track lanes (N)");
    if let Some(shown) = app.queue {
        if ui.selectable_label(shown, "Review queue (Q)").clicked() {
            cmds.push(Command::Queue(super::command::QueueCmd::TogglePanel));
        }
    }
    ui.separator();
    ui.checkbox(&mut app.settings.show_params_panel, "Parameters (P)");
    ui.checkbox(&mut app.settings.show_side_panel, "Side panel");
    ui.checkbox(&mut app.settings.show_plot, "Counts plot");
    ui.horizontal(|ui| {
        let l = ui.label("Frame cache (MiB)");
        let r = ui
            .add(
                egui::DragValue::new(&mut app.settings.frame_cache_mib)
                    .range(64..=65_536)
                    .speed(16),
            )
            .labelled_by(l.id);
        if r.changed() {
            if let Some(clip) = app.clip {
                clip.frames.set_budget(app.settings.frame_cache_mib << 20);
            }
        }
    });
    if ui.button("Reset zoom (0)").clicked() {
        cmds.push(Command::ResetView);
    }
}

/// Brightness, contrast and gamma of the picture (the view only).
fn picture_ui(p: &mut trafficscope::viewer::adjust::ViewAdjust, ui: &mut egui::Ui) {
    use trafficscope::viewer::adjust::ViewAdjust;
    ui.label("Picture (the view only, not the analysis):");
    ui.add(egui::Slider::new(&mut p.brightness, ViewAdjust::BRIGHTNESS).text("Brightness"));
    ui.add(egui::Slider::new(&mut p.contrast, ViewAdjust::CONTRAST).text("Contrast"));
    ui.add(
        egui::Slider::new(&mut p.gamma, ViewAdjust::GAMMA)
            .logarithmic(true)
            .text("Gamma"),
    );
    if ui
        .add_enabled(!p.is_identity(), egui::Button::new("Reset picture"))
        .clicked()
    {
        *p = ViewAdjust::default();
    }
}

fn edit_menu_ui(app: &MenuView<'_>, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
    use super::labels::LabelCmd;
    let (undo, redo) = app
        .clip
        .and_then(|c| c.labels.as_ref())
        .map(|l| {
            (
                l.editor.undo_name().map(String::from),
                l.editor.redo_name().map(String::from),
            )
        })
        .unwrap_or((None, None));
    if ui
        .add_enabled(
            undo.is_some(),
            egui::Button::new(format!("Undo {} (Ctrl+Z)", undo.unwrap_or_default())),
        )
        .clicked()
    {
        cmds.push(Command::Label(LabelCmd::Undo));
    }
    if ui
        .add_enabled(
            redo.is_some(),
            egui::Button::new(format!("Redo {} (Ctrl+Shift+Z)", redo.unwrap_or_default())),
        )
        .clicked()
    {
        cmds.push(Command::Label(LabelCmd::Redo));
    }
    ui.separator();
    let mut mode = app.label_mode;
    if ui.checkbox(&mut mode, "Label mode (A)").changed() {
        cmds.push(Command::Label(LabelCmd::ToggleMode));
    }
}

/// A row of the counts; `stale`: greyed (a re-run is updating them).
fn class_row(ui: &mut egui::Ui, name: &str, values: [u32; 3], stale: bool) {
    ui.label(name);
    for v in values {
        let text = egui::RichText::new(v.to_string());
        ui.label(if stale { text.weak() } else { text });
    }
    ui.end_row();
}

pub fn side_panel_ui(app: &mut SideView<'_>, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
    // A fixed width (it follows the window only): what it shows never widens it and so never
    // rescales the frame; its contents scroll inside.
    let w = side_width(ui.ctx().content_rect().width());
    egui::Panel::right("side_panel")
        .resizable(false)
        .exact_size(w)
        .show(ui, |ui| {
            let panel_h = ui.available_height();
            fixed_width_scroll(ui, "side_scroll", |ui| {
                side_contents_ui(app, ui, panel_h, cmds)
            });
        });
}

/// A side panel's contents: whatever is wider than the panel scrolls sideways rather
/// than widening the panel (which would move and rescale the frame).
pub fn fixed_width_scroll(ui: &mut egui::Ui, id: &str, add: impl FnOnce(&mut egui::Ui)) {
    let w = ui.available_width();
    egui::ScrollArea::both()
        .id_salt(id)
        .auto_shrink([false, false])
        .show(ui, |ui| {
            ui.set_max_width(w);
            add(ui)
        });
}

/// The side panel's width for a window `window_w` points wide.
pub fn side_width(window_w: f32) -> f32 {
    (window_w * 0.28).clamp(220.0, 330.0)
}

fn side_contents_ui(
    app: &mut SideView<'_>,
    ui: &mut egui::Ui,
    panel_h: f32,
    cmds: &mut Vec<Command>,
) {
    {
        {
            if let (true, Some(clip)) = (app.labelling.mode, app.clip) {
                super::labels::panel_ui(clip, app.labelling, app.eval_window, ui, cmds);
            }
            if let (true, Some(clip)) = (app.lines.in_use(), app.clip) {
                super::lines::panel_ui(app.lines, clip, ui, cmds);
            }
            let regions = app.regions;
            let any = !(regions.file.include.is_empty() && regions.file.exclude.is_empty());
            if (regions.tool || any || regions.cdnet.is_some()) && app.clip.is_some() {
                super::regions::panel_ui(regions, ui, cmds);
            }
            let Some(clip) = app.clip else {
                ui.label("No clip open.");
                return;
            };
            let k = clip
                .shown
                .as_ref()
                .map(|(k, _)| *k)
                .unwrap_or(clip.time.frame_idx);

            if clip.show_pinned && clip.pinned.is_some() {
                ui.colored_label(theme::ERROR_TEXT, "Showing A (the pinned results): V for B");
            }
            ui.heading("Counts");
            // During a re-run: the last finished run's counts, greyed, until the new ones
            // are complete (nothing drops to 0, nothing moves).
            let (counts, updating) = clip.panel_store();
            let fc = counts.frame_counts.get(k).copied().unwrap_or_default();
            let t = counts.totals;
            // Short words in a narrow panel: the table fits it rather than scroll sideways
            // (and widen what is below it: the filter buttons ran off the panel at 800 px).
            let narrow = ui.available_width() < 280.0;
            let [this, so_far, whole, peds] = if narrow {
                ["this frame", "so far", "whole clip", "peds"]
            } else {
                [
                    "in this frame",
                    "counted so far",
                    "whole clip",
                    "pedestrians",
                ]
            };
            egui::Grid::new("counts")
                .num_columns(4)
                .striped(true)
                .show(ui, |ui| {
                    ui.label("");
                    ui.label("cars");
                    ui.label("bikes");
                    ui.label(peds).on_hover_text("pedestrians");
                    ui.end_row();
                    class_row(ui, this, fc.visible, updating);
                    class_row(ui, so_far, fc.cumulative, updating);
                    class_row(ui, whole, [t.car, t.bike, t.pedestrian], updating);
                });
            // With `stabilize` on: this frame's estimated camera motion and its fit.
            if let Some(r) = clip.shown_store().record(k) {
                super::motion_plot::motion_label_ui(ui, r);
            }
            // One line, always: its coming and going would move what is below.
            let done = clip.shown_store().frames_done();
            ui.weak(if updating {
                format!("(updating: frame {done} of {})", clip.info.frame_count)
            } else if !clip.shown_store().finished {
                format!("(analysis at frame {done} of {})", clip.info.frame_count)
            } else {
                format!("(all {done} frames analysed)")
            });

            ui.separator();
            ui.heading("Selection");
            match clip.selected.or(clip.hovered) {
                None => {
                    ui.label("Click an object (or pick one below).");
                }
                Some(id) => selection_ui(clip, ui, id, k),
            }

            ui.separator();
            // The list fills the panel's height below what is above it (at least 3 rows).
            let list_h = (panel_h - ui.min_rect().height() - 30.0).max(60.0);
            objects_ui(clip, app.object_filter, app.hidden, ui, list_h, cmds);
        }
    }
}

fn selection_ui(clip: &Clip, ui: &mut egui::Ui, id: u32, k: usize) {
    let Some(summary) = clip.panel_store().0.objects.get(&id) else {
        ui.label(format!("Object {id} (not analysed yet)"));
        return;
    };
    let obs = clip
        .shown_store()
        .record(k)
        .and_then(|r| r.objects.iter().find(|o| o.id == id));
    egui::Grid::new("selection").num_columns(2).show(ui, |ui| {
        ui.label("id");
        ui.label(id.to_string());
        ui.end_row();
        ui.label("class");
        ui.colored_label(
            theme::class_color(summary.class),
            if summary.is_group {
                "group".to_string()
            } else {
                summary.class.to_string()
            },
        );
        ui.end_row();
        ui.label("first frame");
        ui.label((summary.first_frame_idx + 1).to_string());
        ui.end_row();
        ui.label("last frame");
        ui.label((summary.last_frame_idx + 1).to_string());
        ui.end_row();
        if let Some(head) = summary.counted_as {
            ui.label("counted");
            ui.label(format!("as #{head} (one blob)")).on_hover_text(
                "Born in one frame from slices of one blob cut as wide enough for two, \
                     and never detected apart: one thing (a person by an open car boot), \
                     counted once",
            );
            ui.end_row();
        }
        match obs {
            Some(o) => {
                ui.label("area");
                ui.label(format!("{} px", o.area));
                ui.end_row();
                ui.label("aspect ratio h/w");
                ui.label(format!("{:.2}", o.bbox.h / o.bbox.w.max(1e-9)));
                ui.end_row();
                ui.label("velocity");
                ui.label(format!(
                    "({:.1}, {:.1}) px/frame",
                    o.velocity.0, o.velocity.1
                ));
                ui.end_row();
                ui.label("missed frames");
                ui.label(o.missed.to_string());
                ui.end_row();
                if !o.children.is_empty() {
                    ui.label("children");
                    ui.label(
                        o.children
                            .iter()
                            .map(|c| c.to_string())
                            .collect::<Vec<_>>()
                            .join(", "),
                    );
                    ui.end_row();
                }
            }
            None => {
                ui.label("in this frame");
                ui.label("no");
                ui.end_row();
            }
        }
    });
}

/// The objects the list shows: the class filter's, less the tracks the lanes' minimum length
/// hides.
pub fn listed_ids(clip: Option<&Clip>, filter: ClassFilter, hidden: &HashSet<u32>) -> Vec<u32> {
    let Some(clip) = clip else {
        return Vec::new();
    };
    clip.panel_store()
        .0
        .objects
        .values()
        .filter(|o| !hidden.contains(&o.id))
        .filter(|o| match filter {
            ClassFilter::All => true,
            ClassFilter::Only(c) => !o.is_group && o.class == c,
            ClassFilter::Groups => o.is_group,
        })
        .map(|o| o.id)
        .collect()
}

fn objects_ui(
    clip: &Clip,
    filter: &mut ClassFilter,
    hidden: &HashSet<u32>,
    ui: &mut egui::Ui,
    list_h: f32,
    cmds: &mut Vec<Command>,
) {
    // The heading counts what the list shows (filtered), the whole beside it when it differs.
    let all = clip.panel_store().0.objects.len();
    let ids = listed_ids(Some(clip), *filter, hidden);
    ui.heading(if ids.len() == all {
        format!("Objects ({all})")
    } else {
        format!("Objects ({} of {all})", ids.len())
    });
    ui.horizontal_wrapped(|ui| {
        for (label, f) in [
            ("All", ClassFilter::All),
            ("Cars", ClassFilter::Only(Class::Car)),
            ("Bikes", ClassFilter::Only(Class::Bike)),
            ("Pedestrians", ClassFilter::Only(Class::Pedestrian)),
            ("Groups", ClassFilter::Groups),
        ] {
            ui.selectable_value(&mut *filter, f, label);
        }
    });
    let ids = listed_ids(Some(clip), *filter, hidden);
    if ids.is_empty() {
        ui.weak("None of this kind.");
    }
    let row_height = ui.text_style_height(&egui::TextStyle::Body) + 4.0;
    let mut jump = None;
    egui::ScrollArea::vertical()
        .auto_shrink([false, false])
        .max_height(list_h)
        .min_scrolled_height(list_h)
        .show_rows(ui, row_height, ids.len(), |ui, range| {
            for id in &ids[range] {
                let Some(o) = clip.panel_store().0.objects.get(id) else {
                    continue;
                };
                let kind = if o.is_group {
                    "group".to_string()
                } else {
                    o.class.to_string()
                };
                let mut text = format!(
                    "#{id} {kind}  frames {}–{}",
                    o.first_frame_idx + 1,
                    o.last_frame_idx + 1
                );
                if let Some(head) = o.counted_as {
                    text.push_str(&format!("  (counted as #{head})"));
                }
                let selected = clip.selected == Some(*id);
                if ui
                    .selectable_label(
                        selected,
                        egui::RichText::new(text).color(theme::class_color(o.class)),
                    )
                    .clicked()
                {
                    jump = Some(*id);
                }
            }
        });
    if let Some(id) = jump {
        cmds.push(Command::JumpToObject(id));
    }
}

/// The help window's id.
pub const HELP_WINDOW: &str = "help-window";

pub fn help_ui(ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
    let mut open = true;
    // Never larger than the window: what does not fit scrolls (both tables side by side only
    // where they fit, else one under the other).
    let room = ui.ctx().content_rect().size() - egui::vec2(24.0, 24.0);
    let room = room.max(egui::vec2(160.0, 120.0));
    let side_by_side = room.x >= 1100.0;
    // As wide as the tables want (their descriptions wrap in a narrower window).
    let width = room.x.min(if side_by_side { 1100.0 } else { 760.0 });
    egui::Window::new("Keyboard shortcuts")
        .id(egui::Id::unique(HELP_WINDOW))
        .open(&mut open)
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
        .max_size(room)
        .min_width(width)
        .scroll([false, true])
        .show(ui.ctx(), |ui| {
            ui.label("Overlays can also be switched in the View menu.");
            let labelling = |ui: &mut egui::Ui| {
                ui.vertical(|ui| {
                    ui.strong("Labelling");
                    shortcut_grid(ui, "label_shortcuts", super::labels::LABEL_SHORTCUTS);
                });
            };
            if side_by_side {
                ui.horizontal_top(|ui| {
                    shortcut_grid(ui, "shortcuts", SHORTCUTS);
                    ui.separator();
                    labelling(ui);
                });
            } else {
                shortcut_grid(ui, "shortcuts", SHORTCUTS);
                ui.separator();
                labelling(ui);
            }
        });
    if !open {
        cmds.push(Command::ToggleHelp);
    }
    let _ = Overlay::Mask;
}

/// One table of shortcuts: the keys, what they do.
fn shortcut_grid(ui: &mut egui::Ui, id: &str, rows: &[(&str, &str)]) {
    egui::Grid::new(id)
        .num_columns(2)
        .striped(true)
        .show(ui, |ui| {
            for (k, what) in rows {
                ui.monospace(*k);
                ui.add(egui::Label::new(*what).wrap());
                ui.end_row();
            }
        });
}
