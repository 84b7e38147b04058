//! The commands applied, in order, at the end of the frame: the one place that changes the app
//! for what the user asked for.

use super::super::*;
use super::{Command, LineCmd, RegionCmd};
use crate::app::dialogs::Purpose;
use trafficscope::experiment::batch::review;

impl TrafficscopeApp {
    /// Applies the commands queued during the frame, in order.
    pub(crate) fn apply_commands(&mut self, ctx: &egui::Context) {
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
            Command::RunSweep => {
                let (clip, ctx) = (self.clip.as_ref(), &self.egui_ctx);
                sweep_panel::start(&mut self.sweep, clip, &mut self.notices, ctx)
            }
            Command::TuneSettings {
                score,
                keys,
                budget,
            } => (self.tune.score, self.tune.keys, self.tune.budget) = (score, keys, budget),
            Command::RunTune => {
                let (clip, ctx) = (self.clip.as_ref(), &self.egui_ctx);
                tune_panel::start(&mut self.tune, clip, &mut self.notices, ctx)
            }
            Command::StopTune => tune_panel::stop(&self.tune),
            Command::ToggleEvaluation => self.eval.open = !self.eval.open,
            Command::ExportEval(f) => self.export_eval(Some(f), ctx),
            Command::CopyEval => self.export_eval(None, ctx),
            Command::ExportEvalTo(p, f) => self.export_eval_to(&p, f),
            Command::Label(c) => self.apply_label(c),
            Command::Lines(c) => self.line_command(c),
            Command::Regions(c) => self.region_command(c),
            Command::Queue(c) => self.queue_command(c),
            Command::Lanes(c) => {
                lanes::apply(&mut self.lanes, self.clip.as_mut(), &mut self.labelling, c)
            }
            Command::FocusGoTo => self.focus_goto = true,
            Command::DismissNotice(id) => self.notices.dismiss(id),
            Command::DismissNotices => self.notices.dismiss_all(),
            Command::ExpandNotices(all) => self.notices.expanded = all,
            Command::ShowError(e) => self.notices.error("app", e),
            Command::GroundTruthClass(p, c, remember) => self.answer_class(&p, c, remember),
            Command::Chosen(purpose, p) => {
                self.settings.remember_chosen(&p);
                let c = self.chosen(purpose, p);
                self.apply_command(c, ctx);
            }
            Command::Quit => ctx.send_viewport_cmd(egui::ViewportCommand::Close),
        }
    }

    /// Files in and out: clips, ground truth, parameters (native dialogs or given paths).
    fn file_command(&mut self, c: Command) {
        match c {
            // A batch's output folder (File > Open image folder…, Recent, a drop) is reviewed.
            Command::Open(p) if review::is_batch_output(&p) => self.open_batch(&p),
            Command::Open(p) => self.open(&p),
            Command::OpenFileDialog => self.choose(Purpose::OpenVideo),
            Command::OpenFolderDialog => self.choose(Purpose::OpenFolder),
            Command::LoadGroundTruth(p) => self.load_ground_truth(&p),
            Command::LoadGroundTruthDialog => self.choose(Purpose::LoadGroundTruth),
            Command::LoadParamsDialog => self.choose(Purpose::LoadParams),
            Command::SaveParamsDialog => self.choose(Purpose::SaveParams),
            Command::LoadParams(p) => match Params::from_file(&p) {
                Ok(params) => {
                    self.apply_params(params);
                    self.notices.info(
                        "parameters",
                        format!("Loaded the parameters of {}", p.display()),
                    );
                }
                Err(e) => self
                    .notices
                    .error("parameters", format!("Cannot load parameters: {e}")),
            },
            Command::OpenResults(p) => self.open_results(&p),
            Command::OpenResultsDialog => self.choose(Purpose::OpenResults),
            Command::CloseResults => {
                if let Some(c) = self.clip.as_mut() {
                    c.foreign = None;
                }
            }
            Command::SaveParams(p) => {
                if let Some(clip) = &self.clip {
                    let written = trafficscope::files::write_atomic(
                        &p,
                        clip.params.to_json_pretty().as_bytes(),
                    );
                    self.notices.report(
                        "parameters",
                        written,
                        || format!("Saved the parameters to {}", p.display()),
                        "Cannot save parameters",
                    );
                }
            }
            _ => {}
        }
    }

    /// What a file chosen for `purpose` leads to.
    fn chosen(&self, purpose: Purpose, p: PathBuf) -> Command {
        use labels::LabelCmd as L;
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
            P::OpenBatch => Command::Queue(super::QueueCmd::OpenBatch(p)),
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
                        self.notices.error(
                            "app",
                            format!(
                                "There is no frame {n}: the clip has frames 1 to {}.",
                                clip.info.frame_count
                            ),
                        );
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

    /// A counting-lines command: the dialogs here, the rest in [`lines::apply`].
    fn line_command(&mut self, c: LineCmd) {
        match c {
            LineCmd::LoadDialog => self.choose(Purpose::LoadLines),
            LineCmd::SaveDialog => self.choose(Purpose::SaveLines),
            LineCmd::ExportDialog => self.choose(Purpose::ExportLines),
            c => lines::apply(&mut self.lines, self.clip.as_ref(), &mut self.notices, c),
        }
    }

    /// A regions command (none without a clip): the dialogs here, the rest in
    /// [`regions::apply`].
    fn region_command(&mut self, c: RegionCmd) {
        if self.clip.is_none() {
            return;
        }
        match c {
            RegionCmd::LoadDialog => self.choose(Purpose::LoadRegions),
            RegionCmd::SaveDialog => self.choose(Purpose::SaveRegions),
            c => regions::apply(&mut self.regions, self.clip.as_mut(), &self.egui_ctx, c),
        }
    }

    /// The sweep's settings; a new parameter gets a range around its current value.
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
}
