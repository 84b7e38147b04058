//! What the user asked for, recorded while the frame is drawn and applied by one function at
//! the end of the frame.

use super::*;

/// Everything the user can ask for.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    Open(PathBuf),
    OpenFileDialog,
    OpenFolderDialog,
    LoadGroundTruth(PathBuf),
    LoadGroundTruthDialog,
    /// Review another tracker's results over the clip.
    #[cfg_attr(not(test), allow(dead_code))]
    OpenResults(PathBuf),
    OpenResultsDialog,
    CloseResults,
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
    TuneSettings {
        score: trafficscope::experiment::tune::Score,
        keys: String,
        budget: usize,
    },
    RunTune,
    StopTune,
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
    /// A region-of-interest action.
    Regions(regions::RegionCmd),
    /// Go to the next (true) or previous frame of the evaluation window with this issue.
    JumpToIssue(eval_panel::IssueKind, bool),
    /// Put the keyboard focus in the "go to frame" field.
    FocusGoTo,
    ResetView,
    DismissError,
    Quit,
}

impl TrafficscopeApp {
    /// Applies the commands queued during the frame, in order.
    pub(super) fn apply_commands(&mut self, ctx: &egui::Context) {
        for c in std::mem::take(&mut self.commands) {
            self.apply_command(c, ctx);
        }
    }

    fn apply_command(&mut self, c: Command, ctx: &egui::Context) {
        match c {
            Command::Open(..)
            | Command::OpenFileDialog
            | Command::OpenFolderDialog
            | Command::LoadGroundTruth(..)
            | Command::LoadGroundTruthDialog
            | Command::OpenResults(..)
            | Command::OpenResultsDialog
            | Command::CloseResults
            | Command::LoadParamsDialog
            | Command::SaveParamsDialog => self.file_command(c),
            Command::Time(..)
            | Command::GoTo(..)
            | Command::Select(..)
            | Command::JumpToObject(..)
            | Command::JumpToIssue(..)
            | Command::ResetView => self.clip_command(c),
            Command::PinA | Command::Unpin | Command::ToggleAB => self.ab_command(c),
            Command::ToggleOverlay(o) => self.settings.overlays.toggle(o),
            Command::ToggleHelp => self.help_open = !self.help_open,
            Command::SetParams(p) => self.apply_params(p),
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
            Command::TuneSettings {
                score,
                keys,
                budget,
            } => (self.tune.score, self.tune.keys, self.tune.budget) = (score, keys, budget),
            Command::RunTune => tune_panel::start(self),
            Command::StopTune => tune_panel::stop(self),
            Command::ToggleEvaluation => self.eval.open = !self.eval.open,
            Command::ExportEval(f) => eval_panel::export(self, Some(f), ctx),
            Command::CopyEval => eval_panel::export(self, None, ctx),
            Command::ExportEvalTo(p, f) => eval_panel::export_to(self, &p, f),
            Command::Label(c) => labels::apply(self, c),
            Command::Lines(c) => lines::apply(self, c),
            Command::Regions(c) => regions::apply(self, c),
            Command::FocusGoTo => self.focus_goto = true,
            Command::DismissError => self.error = None,
            Command::Quit => ctx.send_viewport_cmd(egui::ViewportCommand::Close),
        }
    }

    /// Files in and out: clips, ground truth, parameters (native dialogs or given paths).
    fn file_command(&mut self, c: Command) {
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
            Command::OpenResults(p) => foreign::open(self, &p),
            Command::OpenResultsDialog => foreign::open_dialog(self),
            Command::CloseResults => {
                if let Some(c) = self.clip.as_mut() {
                    c.foreign = None;
                }
            }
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
                        if let Err(e) = trafficscope::analysis::output::write_atomic(
                            &p,
                            clip.params.to_json_pretty().as_bytes(),
                        ) {
                            self.error = Some(format!("Cannot save parameters: {e}"));
                        }
                    }
                }
            }
            _ => {}
        }
    }

    /// The clip's timeline, selection and view.
    fn clip_command(&mut self, c: Command) {
        match c {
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
            Command::ResetView => {
                if let Some(clip) = self.clip.as_mut() {
                    clip.view = ViewTransform::default();
                }
            }
            _ => {}
        }
    }

    /// A/B: pin the current parameters and results as A, unpin, switch the view.
    fn ab_command(&mut self, c: Command) {
        match c {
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
            _ => {}
        }
    }
}
