//! The desktop app: an eframe application over the library.
//!
//! Layout follows egui's conventions: `logic()` drains the workers (analysis, frames) and
//! advances playback; `ui()` lays out the menu bar, the timeline at the bottom, the side panel and
//! the frame view last. UI code records what the user asked for as [`Command`]s, applied by one
//! function at the end of the frame.

mod compare;
mod eval_panel;
pub mod labels;
mod lines;
mod panels;
mod params_panel;
pub mod settings;
mod sweep_panel;
mod theme;
mod timeline;
mod view;

#[cfg(test)]
mod label_tests;
#[cfg(test)]
mod robust_tests;
#[cfg(test)]
mod tests;

use settings::{Overlay, Settings};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use trafficscope::analysis::{AnalysisHandle, AnalysisStore};
use trafficscope::frames::FrameServer;
use trafficscope::ground_truth::{self, GroundTruth};
use trafficscope::image::ColorImage;
use trafficscope::playback::{TimeCommand, TimeControl};
use trafficscope::video::SourceInfo;
use trafficscope::Params;

const SETTINGS_KEY: &str = "trafficscope-settings";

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
}

/// Everything the user can ask for.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    Open(PathBuf),
    OpenFileDialog,
    OpenFolderDialog,
    LoadGroundTruth(PathBuf),
    LoadGroundTruthDialog,
    Time(TimeCommand),
    /// Go to a 1-based frame typed by the user.
    GoTo(usize),
    Select(Option<u32>),
    /// Select an object and show its first frame.
    JumpToObject(u32),
    ToggleOverlay(Overlay),
    ToggleHelp,
    /// Use these parameters (B): re-analyse from the earliest stage they change.
    SetParams(Params),
    LoadParamsDialog,
    SaveParamsDialog,
    /// Keep the current parameters and results as A.
    PinA,
    Unpin,
    /// Show A or B in the view.
    ToggleAB,
    ToggleParamsPanel,
    SweepSettings {
        param: String,
        from: f64,
        to: f64,
        step: f64,
        score: sweep_panel::Score,
    },
    RunSweep,
    ToggleEvaluation,
    /// Export the evaluation table (a save dialog).
    ExportEval(trafficscope::eval::ReportFormat),
    /// Copy the evaluation table (Markdown) to the clipboard.
    CopyEval,
    /// Write the evaluation table to a file (what the export dialog does).
    #[cfg_attr(not(test), allow(dead_code))]
    ExportEvalTo(PathBuf, trafficscope::eval::ReportFormat),
    /// A labelling action.
    Label(labels::LabelCmd),
    /// A counting-line action.
    Lines(lines::LineCmd),
    /// Go to the next (true) or previous frame of the evaluation window with this issue.
    JumpToIssue(eval_panel::IssueKind, bool),
    /// Put the keyboard focus in the "go to frame" field.
    FocusGoTo,
    ResetView,
    DismissError,
    Quit,
}

/// Which objects the list shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ClassFilter {
    #[default]
    All,
    Only(trafficscope::class::Class),
    Groups,
}

/// Zoom and pan of the frame view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewTransform {
    /// 1 = the frame fits the view.
    pub zoom: f32,
    /// Offset of the frame's centre from the view's centre, in screen points.
    pub pan: egui::Vec2,
}

impl Default for ViewTransform {
    fn default() -> Self {
        Self {
            zoom: 1.0,
            pan: egui::Vec2::ZERO,
        }
    }
}

/// A pinned parameter set with its results (the "A" of an A/B comparison).
pub struct Pinned {
    pub params: Params,
    pub store: AnalysisStore,
    pub generation: u64,
}

/// The cached result of comparing A and B.
pub struct Comparison {
    pub key: (u64, u64),
    pub diffs: Vec<trafficscope::compare::FrameDifferences>,
    pub a: Option<compare::Scores>,
    pub b: Option<compare::Scores>,
}

/// An open clip and everything derived from it.
pub struct Clip {
    pub path: PathBuf,
    pub info: SourceInfo,
    pub frames: FrameServer,
    pub analysis: Option<AnalysisHandle>,
    pub store: AnalysisStore,
    pub time: TimeControl,
    pub params: Params,
    /// The frame on screen (its index and pixels): overlays are drawn for this frame, which is
    /// the requested one as soon as it is decoded.
    pub shown: Option<(usize, Arc<ColorImage>)>,
    pub texture: Option<egui::TextureHandle>,
    texture_frame: Option<usize>,
    pub mask_texture: Option<egui::TextureHandle>,
    /// (frame, generation, source) of the mask texture.
    mask_frame: Option<(usize, u64, u8)>,
    pub selected: Option<u32>,
    pub hovered: Option<u32>,
    pub view: ViewTransform,
    /// Where the frame was drawn last, in screen points.
    pub image_rect: Option<egui::Rect>,
    /// The ground truth the view and the evaluation use (the labels' current state).
    pub ground_truth: Option<GroundTruth>,
    pub ground_truth_path: Option<PathBuf>,
    /// The labels being edited, and the file they are saved to.
    pub labels: Option<labels::Labels>,
    /// The editor revision `ground_truth` was taken at.
    labels_seen: u64,
    /// Increases whenever the ground truth changes (for caches of derived results).
    pub labels_revision: u64,
    /// The current frame with changed parameters, until the re-analysis reaches it.
    pub preview: Option<trafficscope::analysis::Preview>,
    pub pinned: Option<Pinned>,
    /// Whether the view shows A (the pinned set) instead of B.
    pub show_pinned: bool,
    pub comparison: Option<Comparison>,
    /// Increases with every new run (for caches of derived results).
    pub generation: u64,
}

impl Clip {
    /// The results the view shows: A's when it is asked for and pinned, else the current ones.
    pub fn shown_store(&self) -> &AnalysisStore {
        match (&self.pinned, self.show_pinned) {
            (Some(p), true) => &p.store,
            _ => &self.store,
        }
    }

    /// Whether the frame on screen is the current frame of the timeline.
    pub fn is_current_shown(&self) -> bool {
        self.shown.as_ref().map(|(k, _)| *k) == Some(self.time.frame_idx)
    }
}

/// The application.
pub struct TrafficscopeApp {
    pub settings: Settings,
    pub clip: Option<Clip>,
    /// The message shown in the error banner.
    pub error: Option<String>,
    pub help_open: bool,
    pub object_filter: ClassFilter,
    pub goto_text: String,
    pub focus_goto: bool,
    pub sweep: sweep_panel::SweepState,
    pub eval: eval_panel::EvalState,
    pub labelling: labels::LabelState,
    pub lines: lines::LinesState,
    commands: Vec<Command>,
    default_params: Params,
    egui_ctx: egui::Context,
}

impl TrafficscopeApp {
    /// Creates the app and opens the start clip.
    pub fn new(cc: &eframe::CreationContext<'_>, start: StartOptions) -> Self {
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
            settings,
            clip: None,
            error: None,
            help_open: false,
            object_filter: ClassFilter::All,
            goto_text: String::new(),
            focus_goto: false,
            sweep: sweep_panel::SweepState::default(),
            eval: eval_panel::EvalState::default(),
            labelling: labels::LabelState {
                mode: start.label_mode,
                ..Default::default()
            },
            lines: lines::LinesState::default(),
            commands: Vec::new(),
            default_params: start.params.clone().unwrap_or_default(),
            egui_ctx: cc.egui_ctx.clone(),
        };
        let source = match start.source {
            Some(p) => Some(p),
            None => match trafficscope::assets::sample_clip_path() {
                Ok(p) => Some(p),
                Err(e) => {
                    app.error = Some(format!("The bundled clip is not available: {e}"));
                    None
                }
            },
        };
        if let Some(p) = source {
            app.open(&p);
        }
        if let Some(gt) = start.ground_truth {
            app.load_ground_truth(&gt);
        }
        if let Some(f) = start.label_file {
            app.use_label_file(&f);
        }
        if let Some(f) = start.lines_file {
            lines::load_at_start(&mut app, &f);
        }
        if let (Some(k), Some(clip)) = (start.frame_no, app.clip.as_mut()) {
            if k == 0 || k > clip.info.frame_count {
                app.error = Some(format!(
                    "There is no frame {k}: the clip has frames 1 to {}.",
                    clip.info.frame_count
                ));
            } else {
                clip.time.apply(TimeCommand::Seek(k - 1));
            }
        }
        app
    }

    /// Queues a command (applied at the end of the frame).
    pub fn command(&mut self, c: Command) {
        self.commands.push(c);
    }

    /// Opens a clip: the viewer's frame server and the background analysis. On failure the
    /// message is shown and the current clip stays.
    pub fn open(&mut self, path: &Path) {
        // Unsaved labels of the clip open now are saved first (or kept in a recovery file).
        let rescued = labels::rescue(self);
        let source = match trafficscope::video::open(path) {
            Ok(s) => s,
            Err(e) => {
                self.error = Some(match rescued {
                    Some(m) => format!("Cannot open the clip: {e}. {m}"),
                    None => format!("Cannot open the clip: {e}"),
                });
                return;
            }
        };
        let info = source.info().clone();
        let ctx = self.egui_ctx.clone();
        let frames = FrameServer::new(
            source,
            self.settings.frame_cache_mib * 1024 * 1024,
            move || ctx.request_repaint(),
        );
        let params = self.default_params.clone();
        let ctx = self.egui_ctx.clone();
        let analysis = AnalysisHandle::start(path.to_path_buf(), params.clone(), move || {
            ctx.request_repaint()
        });
        self.clip = Some(Clip {
            path: path.to_path_buf(),
            time: TimeControl::new(info.frame_count, info.fps),
            info,
            frames,
            analysis: Some(analysis),
            store: AnalysisStore::default(),
            params,
            shown: None,
            texture: None,
            texture_frame: None,
            mask_texture: None,
            mask_frame: None,
            selected: None,
            hovered: None,
            view: ViewTransform::default(),
            image_rect: None,
            ground_truth: None,
            ground_truth_path: None,
            labels: None,
            labels_seen: 0,
            labels_revision: 0,
            preview: None,
            pinned: None,
            show_pinned: false,
            comparison: None,
            generation: 0,
        });
        self.settings.remember(path);
        self.error = rescued;
        self.labelling.question = None;
        self.labelling.selected = None;
        self.labelling.gesture = None;
        self.lines.changed();
        // Ground truth kept next to the project for this clip, if any.
        if let Some(clip) = &self.clip {
            let name = clip.info.file_name();
            let stem = Path::new(&name)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or(name);
            for dir in [
                Some(PathBuf::from("ground_truth")),
                clip.path.parent().map(|p| p.join("ground_truth")),
                // A clip in a project's assets/ folder: the project's ground_truth/.
                clip.path
                    .parent()
                    .and_then(|p| p.parent())
                    .map(|p| p.join("ground_truth")),
            ]
            .into_iter()
            .flatten()
            {
                let candidate = dir.join(format!("{stem}.json"));
                if candidate.is_file() {
                    self.load_ground_truth(&candidate);
                    break;
                }
            }
        }
    }

    /// Uses new parameters: re-runs the analysis from the earliest stage they change (and the
    /// stage a run still in progress started from), no further; previews the current frame.
    pub fn apply_params(&mut self, new: Params) {
        if let Err(e) = new.validate() {
            self.error = Some(format!("Parameters refused: {e}"));
            return;
        }
        let Some(clip) = self.clip.as_mut() else {
            return;
        };
        let old = clip.params.clone();
        let Some(mut stage) = old.rerun_from(&new) else {
            return;
        };
        let running = !clip.store.finished;
        if running {
            stage = stage.min(
                clip.store
                    .from
                    .unwrap_or(trafficscope::params::Stage::Background),
            );
        }
        use trafficscope::params::Stage;
        // Every frame has a record whose earlier stages are valid (a run in progress from a
        // later stage than the change leaves them so).
        let complete =
            clip.store.finished || (running && clip.store.records.len() >= clip.info.frame_count);
        let ctx = self.egui_ctx.clone();
        let notify = move || ctx.request_repaint();
        // The preview first, from the results as they are now.
        let frame = clip
            .shown
            .as_ref()
            .filter(|(k, _)| *k == clip.time.frame_idx)
            .map(|(_, f)| f.clone());
        clip.preview = trafficscope::analysis::preview(
            &clip.store,
            clip.time.frame_idx,
            frame.as_deref(),
            &new,
        )
        .ok()
        .flatten();
        let info = clip.info.clone();
        clip.generation += 1;
        let all_raw = clip.store.records.iter().all(|r| r.raw.is_some());
        let from = match stage {
            Stage::Recognition if !running => None,
            Stage::Recognition | Stage::Tracking if complete => Some(Stage::Tracking),
            Stage::Recognition | Stage::Tracking | Stage::Detection if complete && all_raw => {
                Some(Stage::Detection)
            }
            _ => Some(Stage::Background),
        };
        // The old run stops; the store knows at once that a new one is under way.
        if let Some(a) = clip.analysis.take() {
            a.cancel();
        }
        match from {
            None => {
                clip.store.reclassify(&new);
                clip.preview = None;
            }
            Some(Stage::Tracking) => {
                let detections = clip.store.detections();
                clip.store.begin(Stage::Tracking);
                clip.analysis = Some(AnalysisHandle::rerun_tracking(
                    info,
                    detections,
                    new.clone(),
                    notify,
                ));
            }
            Some(Stage::Detection) => {
                let raw = clip.store.raw_masks().unwrap_or_default();
                clip.store.begin(Stage::Detection);
                clip.analysis = Some(AnalysisHandle::rerun_detection(
                    info,
                    raw,
                    new.clone(),
                    notify,
                ));
            }
            Some(_) => {
                clip.store.begin(Stage::Background);
                clip.analysis = Some(AnalysisHandle::start_filling(
                    clip.path.clone(),
                    new.clone(),
                    clip.frames.cache(),
                    notify,
                ));
            }
        }
        clip.params = new.clone();
        self.default_params = new;
    }

    fn sweep_settings(
        &mut self,
        param: String,
        from: f64,
        to: f64,
        step: f64,
        score: sweep_panel::Score,
    ) {
        use trafficscope::params::Kind;
        let s = &mut self.sweep;
        s.score = score;
        if s.param == param {
            (s.from, s.to, s.step) = (from, to, step);
            return;
        }
        // A new parameter: a range around its current value, within its limits.
        if let (Some(spec), Some(clip)) = (trafficscope::params::spec(&param), &self.clip) {
            let v = clip.params.get(&param).unwrap_or(spec.min);
            s.from = (v * 0.5).max(spec.min);
            s.to = (v * 1.5).min(spec.max).max(s.from);
            s.step = ((s.to - s.from) / 8.0).max(1e-6);
            if spec.kind == Kind::Int {
                s.from = s.from.round();
                s.to = s.to.round().max(s.from);
                s.step = s.step.round().max(1.0);
            }
        }
        s.param = param;
    }

    /// Loads ground truth for the open clip (refused, with a message, when made for another clip).
    /// The project's JSON becomes the clip's label file (edits are saved to it); other formats
    /// are read, and edits to them saved to the clip's own label file.
    pub fn load_ground_truth(&mut self, path: &Path) {
        if self.clip.is_none() {
            self.error = Some("Open a clip before loading its ground truth.".into());
            return;
        }
        // Unsaved edits of the labels open now are saved first (or kept in a recovery file).
        if let Some(m) = labels::rescue(self) {
            self.error = Some(m);
        }
        let is_json = ground_truth::detect_format(path).ok() == Some(ground_truth::Format::Json);
        let gt = if is_json {
            None
        } else {
            match ground_truth::read_ground_truth(path, &ground_truth::ReadOptions::default()) {
                Ok(gt) => {
                    if let Some(clip) = &self.clip {
                        if let Err(e) = gt.check_fits(&labels::clip_info(clip)) {
                            self.error = Some(format!(
                                "Ground truth {} is for another clip: {e}",
                                path.display()
                            ));
                            return;
                        }
                    }
                    Some(gt)
                }
                Err(e) => {
                    self.error = Some(format!("Cannot load ground truth: {e}"));
                    return;
                }
            }
        };
        if let Err(e) = labels::open_label_file(self, path, gt) {
            self.error = Some(e);
        }
    }

    /// Labels are saved to `path` (loaded from it first when it exists).
    pub fn use_label_file(&mut self, path: &Path) {
        if path.exists() {
            self.load_ground_truth(path);
            if ground_truth::detect_format(path).ok() == Some(ground_truth::Format::Json) {
                return;
            }
        }
        let Some(clip) = self.clip.as_mut() else {
            return;
        };
        // Labels imported from another format go to this file on the first edit.
        let editor = match &clip.ground_truth {
            Some(gt) => {
                let mut gt = gt.clone();
                gt.clip = Some(labels::clip_info(clip));
                trafficscope::labelling::Editor::new(gt)
            }
            None => trafficscope::labelling::Editor::for_clip(labels::clip_info(clip)),
        };
        let l = labels::Labels::new(
            editor,
            trafficscope::ground_truth::store::LabelFile::new(path),
        );
        clip.labels_seen = l.editor.revision();
        clip.labels = Some(l);
        clip.ground_truth_path = Some(path.to_path_buf());
    }

    fn apply_commands(&mut self, ctx: &egui::Context) {
        for c in std::mem::take(&mut self.commands) {
            match c {
                Command::Open(p) => self.open(&p),
                Command::OpenFileDialog => {
                    if let Some(p) = rfd::FileDialog::new()
                        .add_filter(
                            "Video",
                            &[
                                "mp4", "avi", "mkv", "mov", "webm", "m4v", "mpg", "mpeg", "wmv",
                            ],
                        )
                        .add_filter("All files", &["*"])
                        .pick_file()
                    {
                        self.open(&p);
                    }
                }
                Command::OpenFolderDialog => {
                    if let Some(p) = rfd::FileDialog::new().pick_folder() {
                        self.open(&p);
                    }
                }
                Command::LoadGroundTruth(p) => self.load_ground_truth(&p),
                Command::LoadGroundTruthDialog => {
                    if let Some(p) = rfd::FileDialog::new()
                        .add_filter("Ground truth", &["json", "txt", "xml"])
                        .add_filter("All files", &["*"])
                        .pick_file()
                    {
                        self.load_ground_truth(&p);
                    }
                }
                Command::Time(t) => {
                    if let Some(clip) = self.clip.as_mut() {
                        clip.time.apply(t);
                    }
                }
                Command::GoTo(n) => {
                    if let Some(clip) = self.clip.as_mut() {
                        if n == 0 || n > clip.info.frame_count {
                            self.error = Some(format!(
                                "There is no frame {n}: the clip has frames 1 to {}.",
                                clip.info.frame_count
                            ));
                        } else {
                            clip.time.apply(TimeCommand::Seek(n - 1));
                        }
                    }
                }
                Command::Select(id) => {
                    if let Some(clip) = self.clip.as_mut() {
                        clip.selected = id;
                    }
                }
                Command::JumpToObject(id) => {
                    if let Some(clip) = self.clip.as_mut() {
                        clip.selected = Some(id);
                        if let Some(o) = clip.store.objects.get(&id) {
                            clip.time.apply(TimeCommand::Pause);
                            clip.time.apply(TimeCommand::Seek(o.first_frame_idx));
                        }
                    }
                }
                Command::ToggleOverlay(o) => self.settings.overlays.toggle(o),
                Command::ToggleHelp => self.help_open = !self.help_open,
                Command::SetParams(p) => self.apply_params(p),
                Command::LoadParamsDialog => {
                    if let Some(p) = rfd::FileDialog::new()
                        .add_filter("Parameters", &["json"])
                        .pick_file()
                    {
                        match Params::from_file(&p) {
                            Ok(params) => self.apply_params(params),
                            Err(e) => self.error = Some(format!("Cannot load parameters: {e}")),
                        }
                    }
                }
                Command::SaveParamsDialog => {
                    if let Some(clip) = &self.clip {
                        if let Some(p) = rfd::FileDialog::new()
                            .add_filter("Parameters", &["json"])
                            .set_file_name("params.json")
                            .save_file()
                        {
                            if let Err(e) = trafficscope::output::write_atomic(
                                &p,
                                clip.params.to_json_pretty().as_bytes(),
                            ) {
                                self.error = Some(format!("Cannot save parameters: {e}"));
                            }
                        }
                    }
                }
                Command::PinA => {
                    if let Some(clip) = self.clip.as_mut() {
                        clip.pinned = Some(Pinned {
                            params: clip.params.clone(),
                            store: clip.store.clone(),
                            generation: clip.generation,
                        });
                        clip.show_pinned = false;
                        clip.comparison = None;
                    }
                }
                Command::Unpin => {
                    if let Some(clip) = self.clip.as_mut() {
                        clip.pinned = None;
                        clip.show_pinned = false;
                        clip.comparison = None;
                    }
                }
                Command::ToggleAB => {
                    if let Some(clip) = self.clip.as_mut() {
                        clip.show_pinned = clip.pinned.is_some() && !clip.show_pinned;
                    }
                }
                Command::ToggleParamsPanel => {
                    self.settings.show_params_panel = !self.settings.show_params_panel
                }
                Command::SweepSettings {
                    param,
                    from,
                    to,
                    step,
                    score,
                } => self.sweep_settings(param, from, to, step, score),
                Command::RunSweep => sweep_panel::start(self),
                Command::ToggleEvaluation => self.eval.open = !self.eval.open,
                Command::ExportEval(f) => eval_panel::export(self, Some(f), ctx),
                Command::CopyEval => eval_panel::export(self, None, ctx),
                Command::ExportEvalTo(p, f) => eval_panel::export_to(self, &p, f),
                Command::Label(c) => labels::apply(self, c),
                Command::Lines(c) => lines::apply(self, c),
                Command::JumpToIssue(kind, forward) => {
                    if let Some(clip) = self.clip.as_mut() {
                        let from = clip.time.frame_no();
                        match eval_panel::next_issue(&self.eval, kind, from, forward) {
                            Some(f) => {
                                clip.time.apply(TimeCommand::Pause);
                                clip.time.apply(TimeCommand::Seek(f - 1));
                            }
                            None => {
                                self.labelling.message = Some(format!(
                                    "no {} {} frame {from} in the evaluation window",
                                    kind.name(),
                                    if forward { "after" } else { "before" }
                                ))
                            }
                        }
                    }
                }
                Command::FocusGoTo => self.focus_goto = true,
                Command::ResetView => {
                    if let Some(clip) = self.clip.as_mut() {
                        clip.view = ViewTransform::default();
                    }
                }
                Command::DismissError => self.error = None,
                Command::Quit => ctx.send_viewport_cmd(egui::ViewportCommand::Close),
            }
        }
    }

    /// Keyboard shortcuts (see [`SHORTCUTS`]). Ignored while a text field has focus.
    fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        use egui::{Key, Modifiers};
        let mut cmds = Vec::new();
        let label_mode = self.labelling.mode;
        ctx.input_mut(|i| {
            labels::shortcuts(self, i, &mut cmds);
            let mut press = |m: Modifiers, k: Key| i.consume_key(m, k);
            if press(Modifiers::COMMAND, Key::G) {
                cmds.push(Command::FocusGoTo);
            }
            if press(Modifiers::COMMAND, Key::O) {
                cmds.push(Command::OpenFileDialog);
            }
            if press(Modifiers::NONE, Key::Space) {
                cmds.push(Command::Time(TimeCommand::TogglePlay));
            }
            if press(Modifiers::SHIFT, Key::ArrowRight) {
                cmds.push(Command::Time(TimeCommand::Step(10)));
            }
            if press(Modifiers::SHIFT, Key::ArrowLeft) {
                cmds.push(Command::Time(TimeCommand::Step(-10)));
            }
            if press(Modifiers::NONE, Key::ArrowRight) {
                cmds.push(Command::Time(TimeCommand::Step(1)));
            }
            if press(Modifiers::NONE, Key::ArrowLeft) {
                cmds.push(Command::Time(TimeCommand::Step(-1)));
            }
            if press(Modifiers::NONE, Key::Home) {
                cmds.push(Command::Time(TimeCommand::First));
            }
            if press(Modifiers::NONE, Key::End) {
                cmds.push(Command::Time(TimeCommand::Last));
            }
            if press(Modifiers::NONE, Key::CloseBracket)
                || press(Modifiers::NONE, Key::Plus)
                || press(Modifiers::NONE, Key::Equals)
            {
                cmds.push(Command::Time(TimeCommand::Faster));
            }
            if press(Modifiers::NONE, Key::OpenBracket) || press(Modifiers::NONE, Key::Minus) {
                cmds.push(Command::Time(TimeCommand::Slower));
            }
            if press(Modifiers::SHIFT, Key::L) {
                cmds.push(Command::Lines(lines::LineCmd::ToggleTool));
            }
            if press(Modifiers::NONE, Key::L) {
                cmds.push(Command::Time(TimeCommand::ToggleLoop));
            }
            for (key, o) in [
                (Key::M, Overlay::Mask),
                (Key::B, Overlay::Boxes),
                (Key::T, Overlay::Trajectories),
                (Key::K, Overlay::Predictions),
                (Key::J, Overlay::Links),
                (Key::G, Overlay::GroundTruth),
            ] {
                if press(Modifiers::NONE, key) {
                    cmds.push(Command::ToggleOverlay(o));
                }
            }
            if press(Modifiers::NONE, Key::F1)
                || press(Modifiers::NONE, Key::H)
                || press(Modifiers::SHIFT, Key::Slash)
            {
                cmds.push(Command::ToggleHelp);
            }
            if press(Modifiers::NONE, Key::P) {
                cmds.push(Command::ToggleParamsPanel);
            }
            if press(Modifiers::NONE, Key::E) {
                cmds.push(Command::ToggleEvaluation);
            }
            if press(Modifiers::NONE, Key::V) {
                cmds.push(Command::ToggleAB);
            }
            if press(Modifiers::NONE, Key::Num0) {
                cmds.push(Command::ResetView);
            }
            if press(Modifiers::NONE, Key::Escape) {
                cmds.push(Command::Select(None));
                if label_mode {
                    cmds.push(Command::Label(labels::LabelCmd::Select(None)));
                }
            }
        });
        if cmds.contains(&Command::Select(None)) && self.help_open {
            cmds.retain(|c| c != &Command::Select(None));
            cmds.push(Command::ToggleHelp);
        }
        self.commands.extend(cmds);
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
        // The preview gives way once the re-analysis has reached its frame.
        if clip
            .preview
            .as_ref()
            .is_some_and(|p| clip.store.is_fresh(p.frame_idx) || p.frame_idx != clip.time.frame_idx)
        {
            clip.preview = None;
        }
        if let Some(e) = clip.store.error.take() {
            self.error = Some(format!("Analysis failed: {e}"));
        }
        if clip.store.finished && !clip.store.warnings.is_empty() {
            // For example a truncated video: the frames that decoded are analysed.
            let w = std::mem::take(&mut clip.store.warnings);
            self.error = Some(format!("Warning: {}", w.join("; ")));
        }
        for (k, e) in clip.frames.take_errors() {
            self.error = Some(format!("Cannot decode frame {}: {e}", k + 1));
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
        if clip.time.playing || (clip.analysis.is_some() && !clip.store.finished) {
            ctx.request_repaint();
        }
    }
}

/// The shortcuts, for the help overlay (and the README).
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("Space", "play / pause"),
    ("Left / Right", "previous / next frame"),
    ("Shift+Left / Shift+Right", "10 frames back / forward"),
    ("Home / End", "first / last frame"),
    ("[ / ]  (or - / +)", "slower / faster (0.25× … 8×)"),
    ("L", "loop on / off"),
    (
        "Shift+L",
        "counting-line tool: drag on the frame to draw a line",
    ),
    ("Ctrl+G", "go to a frame (type its number)"),
    ("M", "foreground mask overlay"),
    ("B", "boxes and ids"),
    ("T", "trajectories"),
    ("K", "Kalman predictions and search windows"),
    ("J", "merge / split links"),
    ("G", "ground-truth boxes"),
    ("P", "parameters panel"),
    ("V", "show A / B (after Pin as A)"),
    ("E", "evaluation: the A-L table for a window of frames"),
    ("0", "reset zoom and pan"),
    (
        "Mouse wheel / drag",
        "zoom / pan the frame; double-click resets",
    ),
    ("Click", "select the object under the pointer"),
    ("Esc", "clear the selection / close this help"),
    ("Ctrl+O", "open a video"),
    ("F1, H or ?", "this help"),
];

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
        self.shortcuts(ctx);
        self.apply_commands(ctx);
        self.update_clip(ctx);
        labels::autosave(self, false);
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        panels::menu_bar_ui(self, ui);
        if let Some(msg) = self.error.clone() {
            panels::error_banner_ui(self, ui, &msg);
        }
        timeline::timeline_ui(self, ui);
        if self.settings.show_params_panel {
            params_panel::params_panel_ui(self, ui);
        }
        if self.settings.show_side_panel {
            panels::side_panel_ui(self, ui);
        }
        view::central_ui(self, ui);
        if self.eval.open {
            eval_panel::eval_ui(self, ui);
        }
        if self.help_open {
            panels::help_ui(self, ui);
        }
        labels::question_ui(self, ui);
        let ctx = ui.ctx().clone();
        self.apply_commands(&ctx);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        labels::autosave(self, true);
        eframe::set_value(storage, SETTINGS_KEY, &self.settings);
    }

    fn on_exit(&mut self) {
        if let Some(m) = labels::rescue(self) {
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
