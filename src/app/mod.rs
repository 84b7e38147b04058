//! The desktop app: an eframe application over the library.
//!
//! Layout follows egui's conventions: `logic()` drains the workers (analysis, frames) and
//! advances playback; `ui()` lays out the menu bar, the timeline at the bottom, the side panel and
//! the frame view last. UI code records what the user asked for as [`Command`]s, applied by one
//! function at the end of the frame.

mod banners;
mod chooser;
mod clip;
mod command;
mod compare;
mod dialogs;
mod eval_panel;
mod eval_report;
mod foreign;
mod gt_class;
pub mod labels;
pub mod lanes;
mod lines;
mod motion_plot;
pub mod notices;
mod paint;
pub(crate) mod panels;
mod params_panel;
mod popup_guard;
pub mod project;
mod queue;
pub(crate) mod regions;
pub mod settings;
mod shortcuts;
mod sweep_panel;
mod tag_layout;
mod tags;
mod theme;
mod timeline;
mod tune_panel;
mod view;
mod widths;

#[cfg(test)]
mod tests;

pub use clip::{ClassFilter, Clip, Pinned, ViewTransform};
pub use command::Command;
use settings::Settings;
use std::path::{Path, PathBuf};
use trafficscope::analysis::{AnalysisHandle, Request};
use trafficscope::viewer::playback::TimeCommand;
use trafficscope::Params;

pub(crate) const SETTINGS_KEY: &str = "trafficscope-settings";

/// How the app is started.
#[derive(Debug, Clone, Default)]
pub struct StartOptions {
    /// The clip to open (None: the bundled clip).
    pub source: Option<PathBuf>,
    pub ground_truth: Option<PathBuf>,
    pub params: Option<Params>,
    /// 1-based frame to show first.
    pub frame_no: Option<usize>,
    /// Ignore persisted settings (tests).
    pub fresh_settings: bool,
    /// Open the parameters panel.
    pub show_params_panel: bool,
    /// Where the labels are saved (loaded first when the file exists); default: the clip's
    /// ground-truth file found beside it, else `ground_truth/<clip>.json` beside the clip.
    pub label_file: Option<PathBuf>,
    /// Start in label mode.
    pub label_mode: bool,
    /// Counting lines to load (a lines file).
    pub lines_file: Option<PathBuf>,
    /// Where each clip's project is kept (label file, ground truth, lines, regions,
    /// parameters). Default: the app's data folder, or none with `fresh_settings` (tests).
    pub project_dir: Option<PathBuf>,
    /// The in-app file chooser instead of the native dialog (also `TRAFFICSCOPE_FILE_DIALOG=builtin`).
    pub builtin_file_dialog: bool,
    /// The class of objects in ground truth that has none (MOT15), `open --class`.
    pub gt_class: Option<trafficscope::class::Class>,
    /// Another tracker's results to review over the clip.
    pub results_file: Option<PathBuf>,
    /// A batch's output folder to review, clip by clip (instead of `source`).
    pub batch: Option<PathBuf>,
}

/// The application.
pub struct TrafficscopeApp {
    pub settings: Settings,
    pub clip: Option<Clip>,
    /// The messages for the user (errors, warnings, what was done), shown as banners under
    /// the menu bar.
    pub notices: notices::Notices,
    /// The in-app file chooser, while open.
    pub chooser: Option<chooser::Chooser>,
    /// The native file dialog is not used (asked for, or it could not open).
    pub builtin_file_dialog: bool,
    /// Ground truth waiting for the class of its objects.
    pub gt_question: Option<gt_class::ClassQuestion>,
    /// The class given at start for ground truth that has none.
    pub gt_class: Option<trafficscope::class::Class>,
    /// The window title set last.
    pub title: String,
    /// Whether a menu or popup was open in the previous frame (its closing click is not a click
    /// on the frame).
    pub popup_was_open: bool,
    /// The label files' stamps as the settings last written to disk hold them: while
    /// `settings.label_stamps` differs (a label file was just saved), the settings are written
    /// in this very frame ([`eframe::App::auto_save_interval`] 0), not up to
    /// [`settings::AUTOSAVE_EVERY`] later. An app killed in between forgot the stamp, and the next
    /// start said the file had "changed on disk since Trafficscope saved it last", offering its
    /// backup (the version before the last edits) in its place.
    pub persisted_stamps:
        std::collections::BTreeMap<String, trafficscope::ground_truth::store::Stamp>,
    /// The pointer went down while a menu was open: that press (and its drag) closes the menu
    /// and does nothing on the frame.
    pub press_blocked: bool,
    pub help_open: bool,
    pub object_filter: ClassFilter,
    pub goto_text: String,
    pub focus_goto: bool,
    pub sweep: sweep_panel::SweepState,
    pub tune: tune_panel::TuneState,
    pub eval: eval_panel::EvalState,
    pub labelling: labels::LabelState,
    pub lines: lines::LinesState,
    pub regions: regions::RegionsState,
    pub lanes: lanes::LanesState,
    pub project: project::ProjectState,
    /// A batch's results under review, clip by clip.
    pub queue: queue::QueueState,
    /// The parameters the next clip opened takes, and what they are (a batch's clip: those it
    /// was run with).
    pub(crate) open_with: Option<(Params, String)>,
    /// The app's data folder: label files of clips in folders the user cannot write go to its
    /// `labels/` (the folder of [`StartOptions::project_dir`] when given, else eframe's).
    pub data_dir: Option<PathBuf>,
    /// The parameters given at the start win over a project's at the first open.
    start_params: bool,
    /// What [`Self::default_params`] are, as the parameters panel names them.
    default_origin: String,
    commands: Vec<Command>,
    /// The parameters of a clip that has none of its own: those given at the start, else the
    /// default preset. Never another clip's.
    default_params: Params,
    egui_ctx: egui::Context,
}

impl TrafficscopeApp {
    /// Creates the app and opens the start clip.
    pub fn new(cc: &eframe::CreationContext<'_>, start: StartOptions) -> Self {
        cc.egui_ctx.set_fonts(theme::fonts());
        let settings = if start.fresh_settings {
            Settings::default()
        } else {
            cc.storage
                .and_then(|s| eframe::get_value(s, SETTINGS_KEY))
                .unwrap_or_default()
        };
        let mut settings = settings;
        settings.show_params_panel |= start.show_params_panel;
        let mut app = Self {
            persisted_stamps: settings.label_stamps.clone(),
            settings,
            clip: None,
            notices: notices::Notices::default(),
            chooser: None,
            builtin_file_dialog: start.builtin_file_dialog
                || std::env::var("TRAFFICSCOPE_FILE_DIALOG").is_ok_and(|v| v == "builtin"),
            gt_question: None,
            gt_class: start.gt_class,
            title: String::new(),
            popup_was_open: false,
            press_blocked: false,
            help_open: false,
            object_filter: ClassFilter::All,
            goto_text: String::new(),
            focus_goto: false,
            sweep: sweep_panel::SweepState::default(),
            tune: tune_panel::TuneState::default(),
            eval: eval_panel::EvalState::default(),
            labelling: labels::LabelState {
                mode: start.label_mode,
                ..Default::default()
            },
            lines: lines::LinesState::default(),
            regions: regions::RegionsState::default(),
            lanes: lanes::LanesState::default(),
            project: project::ProjectState {
                dir: start
                    .project_dir
                    .clone()
                    .or_else(|| (!start.fresh_settings).then(project::default_dir).flatten()),
                ..Default::default()
            },
            queue: queue::QueueState::default(),
            open_with: None,
            // The folder that holds the projects (tests give one), else eframe's.
            data_dir: start
                .project_dir
                .as_ref()
                .and_then(|d| d.parent().map(Path::to_path_buf))
                .or_else(|| eframe::storage_dir("trafficscope")),
            start_params: start.params.is_some(),
            default_origin: project::default_origin(start.params.as_ref()),
            commands: Vec::new(),
            default_params: start.params.clone().unwrap_or_else(Params::recommended),
            egui_ctx: cc.egui_ctx.clone(),
        };
        let source = match (start.source, &start.batch) {
            (_, Some(b)) => {
                app.open_batch(b);
                None
            }
            (Some(p), None) => Some(p),
            (None, None) => match trafficscope::video::sample::sample_clip_path() {
                Ok(p) => Some(p),
                Err(e) => {
                    app.notices
                        .error("clip", format!("The bundled clip is not available: {e}"));
                    None
                }
            },
        };
        if let Some(p) = source {
            app.open(&p);
        }
        let gt_given = start.ground_truth.is_some();
        if let Some(gt) = start.ground_truth {
            app.load_ground_truth(&gt);
        }
        if let Some(f) = start.label_file {
            if !gt_given && !f.exists() {
                app.forget_projects_labels();
            }
            app.use_label_file(&f);
        }
        if let Some(f) = start.lines_file {
            let load = lines::LineCmd::Load(f);
            lines::apply(&mut app.lines, app.clip.as_ref(), &mut app.notices, load);
        }
        if let Some(f) = start.results_file {
            app.open_results(&f);
        }
        if let (Some(k), Some(clip)) = (start.frame_no, app.clip.as_mut()) {
            if k == 0 || k > clip.info.frame_count {
                app.notices.error(
                    "clip",
                    format!(
                        "There is no frame {k}: the clip has frames 1 to {}.",
                        clip.info.frame_count
                    ),
                );
            } else {
                clip.time.apply(TimeCommand::Seek(k - 1));
            }
        }
        app
    }

    /// The errors and warnings shown (oldest first, in one text), `None` when there is none.
    #[cfg(test)]
    pub fn error_text(&self) -> Option<String> {
        self.notices.errors_text()
    }

    /// The newest notice of what was done, if one is shown.
    #[cfg(test)]
    pub fn notice_text(&self) -> Option<String> {
        let n = self.notices.latest(notices::Level::Info);
        n.map(|n| n.text.clone())
    }

    /// Queues a command (applied at the end of the frame).
    pub fn command(&mut self, c: Command) {
        self.commands.push(c);
    }

    /// Uses new parameters: re-runs the analysis from the earliest stage they change (and the
    /// stage a run still in progress started from), no further; previews the current frame.
    pub fn apply_params(&mut self, new: Params) {
        if let Err(e) = new.validate() {
            self.notices
                .error("parameters", format!("Parameters refused: {e}"));
            return;
        }
        let Some(clip) = self.clip.as_mut() else {
            return;
        };
        let old = clip.params.clone();
        use trafficscope::analysis::rerun;
        let Some(plan) = rerun::plan(&clip.store, clip.info.frame_count, &old, &new) else {
            return;
        };
        let ctx = self.egui_ctx.clone();
        let notify = move || ctx.request_repaint();
        clip.generation += 1;
        if plan != rerun::Rerun::Reclassify {
            clip.settle();
        }
        // The old run stops; the store knows at once that a new one is under way.
        if let Some(a) = clip.analysis.take() {
            a.cancel();
        }
        let (path, cache) = (clip.path.clone(), clip.frames.cache());
        let roi = self
            .regions
            .roi(clip.info.width, clip.info.height)
            .ok()
            .flatten();
        let r = roi.clone();
        let full = |p: Params| {
            AnalysisHandle::start(
                Request::clip(path).within(r).filling(cache),
                p,
                notify.clone(),
            )
        };
        clip.analysis = rerun::start(plan, &mut clip.store, &new, roi, full, notify.clone());
        clip.params = new.clone();
        // The current frame previewed at once, from the results as they are now.
        clip.update_preview();
        clip.params_origin = "changed in this session".into();
    }

    /// Drains the workers, advances playback, keeps the frame on screen up to date.
    fn update_clip(&mut self, ctx: &egui::Context) {
        let dt = ctx.input(|i| i.stable_dt).min(0.25) as f64;
        let Some(clip) = self.clip.as_mut() else {
            return;
        };
        if let Some(a) = &clip.analysis {
            for e in a.drain() {
                clip.store.apply(e);
            }
        }
        compare::update_comparison(clip);
        tune_panel::poll(&mut self.tune);
        let Some(clip) = self.clip.as_mut() else {
            return;
        };
        if self.sweep.running
            && self
                .sweep
                .result
                .lock()
                .map(|r| r.is_some())
                .unwrap_or(false)
        {
            self.sweep.running = false;
        }
        // The panels show the new results once they are complete.
        if clip.store.finished {
            clip.settled = None;
        }
        if let Some(e) = clip.store.error.take() {
            self.notices
                .error("analysis", format!("Analysis failed: {e}"));
        }
        // A truncated file ends before the frame count its header gave: the clip is the frames
        // that decoded (the timeline, playback and the evaluation window stop there).
        let decoded = clip.store.records.len();
        if clip.store.finished
            && clip.store.from == Some(trafficscope::params::Stage::Background)
            && decoded > 0
            && decoded < clip.info.frame_count
        {
            clip.info.frame_count = decoded;
            clip.time.set_frame_count(decoded);
        }
        if clip.store.finished && !clip.store.warnings.is_empty() {
            // For example a truncated video: the frames that decoded are analysed.
            let w = std::mem::take(&mut clip.store.warnings);
            self.notices
                .error("analysis", format!("Warning: {}", w.join("; ")));
        }
        for (k, e) in clip.frames.take_errors() {
            // A frame past the end of a truncated file: the truncation warning says it all.
            if k < clip.info.frame_count {
                // The newest such error only: a damaged file does not fill the queue.
                self.notices.dismiss_what("decode");
                let e = format!("Cannot decode frame {}: {e}", k + 1);
                self.notices.error("decode", e);
            }
        }
        // Advance only once the current frame is on screen, so no frame is skipped unseen.
        if clip.time.playing && clip.is_current_shown() {
            clip.time.advance(dt, 1);
        }
        let ahead = if clip.time.playing {
            (clip.time.fps * clip.time.speed).ceil() as usize + 8
        } else {
            4
        };
        if let Some(img) = clip.frames.get(clip.time.frame_idx, ahead) {
            clip.shown = Some((clip.time.frame_idx, img));
        }
        // The current frame previewed until the re-analysis reaches it.
        clip.update_preview();
        if clip.time.playing || (clip.analysis.is_some() && !clip.store.finished) {
            ctx.request_repaint();
        }
    }
}

impl eframe::App for TrafficscopeApp {
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        // Files dropped on the window.
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .filter_map(|f| Some(f.path().to_path_buf()).filter(|p| !p.as_os_str().is_empty()))
                .collect()
        });
        for p in dropped {
            // Ground-truth files load onto the open clip; anything else is opened as a clip.
            let ext = p
                .extension()
                .map(|e| e.to_string_lossy().to_ascii_lowercase())
                .unwrap_or_default();
            if self.clip.is_some() && p.is_file() && matches!(ext.as_str(), "json" | "txt" | "xml")
            {
                self.command(Command::LoadGroundTruth(p));
            } else {
                self.command(Command::Open(p));
                break;
            }
        }
        if ctx.input(|i| i.pointer.any_pressed()) {
            self.press_blocked = self.popup_was_open;
        }
        let asking = self.chooser.is_some() || self.gt_question.is_some();
        let (st, help) = (&self.labelling, self.help_open);
        shortcuts::shortcuts(ctx, st, asking, help, &mut self.commands);
        self.apply_commands(ctx);
        // The window's title names the clip.
        let title = match &self.clip {
            Some(c) => format!("{} — Trafficscope", c.info.file_name()),
            None => "Trafficscope".to_string(),
        };
        if title != self.title {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.title = title;
        }
        self.update_clip(ctx);
        // Notices of what was done go after a while, without waiting for input.
        if self.notices.tick(ctx.input(|i| i.time)) {
            ctx.request_repaint_after(std::time::Duration::from_millis(250));
        }
        self.autosave_labels(false);
        self.autosave_project();
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let cmds = &mut self.commands;
        let mut menu = panels::MenuView {
            settings: &mut self.settings,
            clip: self.clip.as_ref(),
            line_tool: self.lines.tool,
            region_tool: self.regions.tool,
            lanes_open: &mut self.lanes.open,
            label_mode: self.labelling.mode,
            queue: self.queue.review.as_ref().map(|_| self.queue.open),
        };
        panels::menu_bar_ui(&mut menu, ui, cmds);
        // The banners lie over the frame's top, under the menu bar: they never move it.
        let top = ui.available_rect_before_wrap().top();
        let under_menu_bar = ui.ctx().content_rect().with_min_y(top);
        banners::banners_ui(ui, top, &self.notices, cmds);
        let goto = timeline::GoTo {
            text: &mut self.goto_text,
            focus: &mut self.focus_goto,
        };
        let (clip, show_plot) = (self.clip.as_ref(), self.settings.show_plot);
        timeline::timeline_ui(clip, show_plot, &mut self.eval, goto, ui, cmds);
        // The docks under the frame share what is left above the frame's minimum height.
        let docks = usize::from(self.eval.open) + usize::from(self.lanes.open);
        if self.eval.open {
            let max_h = view::dock_room(ui, docks);
            eval_panel::eval_ui(clip, &mut self.eval, max_h, ui, cmds);
        }
        if self.lanes.open {
            let (selected, max_h) = (self.labelling.selected, view::dock_room(ui, 1));
            let lanes = &mut self.lanes;
            lanes::lanes_ui(lanes, clip, &mut self.eval, (selected, max_h), ui, cmds);
        } else {
            lanes::refresh(&mut self.lanes, clip, &mut self.eval);
        }
        if self.settings.show_params_panel {
            params_panel::params_panel_ui(clip, &self.sweep, &self.tune, ui, cmds);
        }
        queue::queue_ui(&self.queue, clip.map(|c| c.path.as_path()), ui, cmds);
        if self.settings.show_side_panel {
            let mut side = panels::SideView {
                clip,
                eval_window: self.eval.window_asked(),
                labelling: &mut self.labelling,
                lines: &mut self.lines,
                regions: &self.regions,
                object_filter: &mut self.object_filter,
                hidden: &self.lanes.hidden,
            };
            panels::side_panel_ui(&mut side, ui, cmds);
        }
        let view = view::ViewParts {
            clip: self.clip.as_mut(),
            overlays: &self.settings.overlays,
            lines: &mut self.lines,
            regions: &mut self.regions,
            labelling: &mut self.labelling,
            lanes: &self.lanes,
            eval: &self.eval,
            press_blocked: self.press_blocked,
        };
        view::central_ui(view, ui, cmds);
        if self.help_open {
            panels::help_ui(ui, cmds);
        }
        labels::question_ui(&self.labelling, ui, cmds);
        gt_class::question_ui(&mut self.gt_question, ui, cmds);
        let clip_path = self.clip.as_ref().map(|c| c.path.as_path());
        let recent_dirs = &self.settings.recent_dirs;
        chooser::chooser_ui(&mut self.chooser, recent_dirs, clip_path, ui, cmds);
        if self.chooser.is_some() || self.gt_question.is_some() {
            // A window that opened at the end of a pass shows without waiting for input.
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(150));
        }
        let ctx = ui.ctx().clone();
        popup_guard::guard_ui(&ctx, under_menu_bar);
        self.popup_was_open = egui::Popup::is_any_open(&ctx);
        self.apply_commands(&ctx);
    }

    /// Settings (and labels, projects) are written every few seconds, so that little is lost
    /// when the app is killed rather than closed.
    fn auto_save_interval(&self) -> std::time::Duration {
        if self.settings.label_stamps != self.persisted_stamps {
            std::time::Duration::ZERO
        } else {
            settings::AUTOSAVE_EVERY
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.autosave_labels(true);
        self.autosave_project();
        eframe::set_value(storage, SETTINGS_KEY, &self.settings);
        self.persisted_stamps = self.settings.label_stamps.clone();
    }

    fn on_exit(&mut self) {
        if let Some(m) = self.rescue_labels() {
            eprintln!("trafficscope: {m}");
        }
    }
}

/// Runs the app in a native window.
pub fn run(start: StartOptions) -> anyhow::Result<()> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("Trafficscope")
            .with_inner_size([1280.0, 800.0])
            .with_min_inner_size([640.0, 400.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        "trafficscope",
        options,
        Box::new(move |cc| Ok(Box::new(TrafficscopeApp::new(cc, start)))),
    )
    .map_err(|e| anyhow::anyhow!("cannot start the window: {e}"))
}
