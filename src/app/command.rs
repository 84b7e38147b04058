//! What the user asked for, recorded while the frame is drawn and applied by one function at
//! the end of the frame.

use super::chooser;
use super::dialogs::Purpose;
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
    LoadParams(PathBuf),
    SaveParams(PathBuf),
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
    ExportEvalTo(PathBuf, trafficscope::eval::ReportFormat),
    /// A labelling action.
    Label(labels::LabelCmd),
    /// A counting-line action.
    Lines(lines::LineCmd),
    /// A track-lanes action.
    Lanes(lanes::LaneCmd),
    /// A region-of-interest action.
    Regions(regions::RegionCmd),
    /// Go to the next (true) or previous frame of the evaluation window with this issue.
    JumpToIssue(eval_panel::IssueKind, bool),
    /// Put the keyboard focus in the "go to frame" field.
    FocusGoTo,
    ResetView,
    DismissError,
    DismissNotice,
    /// The class of the objects of a ground-truth file that has none, remembered or not.
    GroundTruthClass(PathBuf, trafficscope::class::Class, bool),
    /// A file chosen (in a dialog) for this purpose.
    Chosen(Purpose, PathBuf),
    Quit,
}

impl TrafficscopeApp {
    /// Applies the commands queued during the frame, in order.
    pub(super) fn apply_commands(&mut self, ctx: &egui::Context) {
        let cmds = std::mem::take(&mut self.commands);
        if !cmds.is_empty() {
            // What they changed (a chooser opened, a question, a message) is drawn at once,
            // not at the next input event.
            ctx.request_repaint();
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
        }
        for c in cmds {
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
            | Command::SaveParamsDialog
            | Command::LoadParams(..)
            | Command::SaveParams(..) => self.file_command(c),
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
            Command::Lanes(c) => lanes::apply(self, c),
            Command::FocusGoTo => self.focus_goto = true,
            Command::DismissError => self.error = None,
            Command::DismissNotice => self.notice = None,
            Command::GroundTruthClass(p, c, remember) => {
                super::gt_class::answer(self, &p, c, remember)
            }
            Command::Chosen(purpose, p) => {
                let c = self.chosen(purpose, p);
                self.apply_command(c, ctx);
            }
            Command::Quit => ctx.send_viewport_cmd(egui::ViewportCommand::Close),
        }
    }

    /// Files in and out: clips, ground truth, parameters (native dialogs or given paths).
    fn file_command(&mut self, c: Command) {
        match c {
            Command::Open(p) => self.open(&p),
            Command::OpenFileDialog => chooser::choose(self, Purpose::OpenVideo),
            Command::OpenFolderDialog => chooser::choose(self, Purpose::OpenFolder),
            Command::LoadGroundTruth(p) => self.load_ground_truth(&p),
            Command::LoadGroundTruthDialog => chooser::choose(self, Purpose::LoadGroundTruth),
            Command::LoadParamsDialog => chooser::choose(self, Purpose::LoadParams),
            Command::SaveParamsDialog => chooser::choose(self, Purpose::SaveParams),
            Command::LoadParams(p) => match Params::from_file(&p) {
                Ok(params) => {
                    self.apply_params(params);
                    self.notice = Some(format!("Loaded the parameters of {}", p.display()));
                }
                Err(e) => self.error = Some(format!("Cannot load parameters: {e}")),
            },
            Command::OpenResults(p) => foreign::open(self, &p),
            Command::OpenResultsDialog => chooser::choose(self, Purpose::OpenResults),
            Command::CloseResults => {
                if let Some(c) = self.clip.as_mut() {
                    c.foreign = None;
                }
            }
            Command::SaveParams(p) => {
                if let Some(clip) = &self.clip {
                    match trafficscope::files::write_atomic(
                        &p,
                        clip.params.to_json_pretty().as_bytes(),
                    ) {
                        Ok(()) => {
                            self.notice = Some(format!("Saved the parameters to {}", p.display()))
                        }
                        Err(e) => self.error = Some(format!("Cannot save parameters: {e}")),
                    }
                }
            }
            _ => {}
        }
    }

    /// What a file chosen for `purpose` leads to.
    fn chosen(&self, purpose: Purpose, p: PathBuf) -> Command {
        use labels::LabelCmd as L;
        use lines::LineCmd;
        use regions::RegionCmd;
        use Purpose as P;
        match purpose {
            P::OpenVideo | P::OpenFolder => Command::Open(p),
            P::LoadGroundTruth => Command::LoadGroundTruth(p),
            P::LoadParams => Command::LoadParams(p),
            P::SaveParams => Command::SaveParams(p),
            P::ImportLabels => Command::Label(L::Import(p)),
            P::ExportLabels(f) => Command::Label(L::Export(p, f)),
            P::SaveLabelsAs => Command::Label(L::SaveAs(p)),
            P::ExportEval(f) => Command::ExportEvalTo(p, f),
            P::LoadLines => Command::Lines(LineCmd::Load(p)),
            P::SaveLines => Command::Lines(LineCmd::Save(p)),
            P::ExportLines => Command::Lines(LineCmd::Export(p)),
            P::LoadRegions => Command::Regions(RegionCmd::Load(p)),
            P::SaveRegions => Command::Regions(RegionCmd::Save(p)),
            P::OpenResults => Command::OpenResults(p),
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
