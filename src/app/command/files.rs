//! Files in and out that need more of the app than one panel's state: the file dialogs (native
//! or the in-app chooser), another tracker's results, ground truth's class, the evaluation's
//! export.

use crate::app::command::Command;
use crate::app::dialogs::{self, Mode, Purpose};
use crate::app::foreign::ForeignResults;
use crate::app::project;
use crate::app::{chooser::Chooser, eval_panel, gt_class, TrafficscopeApp};
use std::path::Path;
use trafficscope::class::Class;
use trafficscope::eval::report::{render, ReportFormat};
use trafficscope::labelling::project::ClipProject;

impl TrafficscopeApp {
    /// Asks for a file for `purpose`: the native dialog when it can open, else the in-app chooser;
    /// the command it leads to is queued once one is chosen.
    pub(crate) fn choose(&mut self, purpose: Purpose) {
        let clip_path = self.clip.as_ref().map(|c| c.path.as_path());
        let proposed = dialogs::proposed_path(clip_path, &purpose);
        if !self.builtin_file_dialog {
            match dialogs::native_choice(&purpose, &proposed) {
                Ok(Some(p)) => return self.command(Command::Chosen(purpose, p)),
                Ok(None) => return,
                // It could not open: the in-app chooser, now and for the rest of the session.
                Err(()) => self.builtin_file_dialog = true,
            }
        }
        if purpose.mode() == Mode::Save {
            if let Some(d) = proposed.parent() {
                let _ = std::fs::create_dir_all(d);
            }
        }
        self.chooser = Some(Chooser::new(purpose, &proposed));
    }

    /// Loads `path` as the clip's foreign results (a message in the window when it cannot).
    pub(crate) fn open_results(&mut self, path: &Path) {
        let Some(clip) = self.clip.as_mut() else {
            self.error = Some("Open a clip before opening results to review over it.".into());
            return;
        };
        let revision = clip.foreign.as_ref().map_or(1, |f| f.revision + 1);
        match ForeignResults::read(path, revision) {
            Ok(f) => {
                if let Some(last) = f.predictions.last_frame() {
                    if last > clip.info.frame_count {
                        self.error = Some(format!(
                        "The results {} reach frame {last}, but the clip has {} frames: they belong to another clip.",
                        path.display(),
                        clip.info.frame_count
                    ));
                        return;
                    }
                }
                clip.foreign = Some(f);
            }
            Err(e) => self.error = Some(e),
        }
    }

    /// The answer: remembered (when asked) and the file loaded with it.
    pub(crate) fn answer_class(&mut self, path: &Path, class: Class, remember: bool) {
        if remember {
            self.settings
                .gt_classes
                .insert(gt_class::key(path), class.name().to_string());
        }
        self.load_ground_truth_with(path, Some(class));
    }

    /// Writes the report in `format` (a save dialog) or copies it.
    pub(crate) fn export_eval(&mut self, format: Option<ReportFormat>, ctx: &egui::Context) {
        let text = match eval_panel::report(self.clip.as_ref(), &mut self.eval) {
            Some(Ok(r)) => eval_panel::with_pixel_rows(
                render(r, format.unwrap_or(ReportFormat::Markdown)),
                &self.eval,
                format,
            ),
            Some(Err(e)) => {
                self.error = Some(format!("Cannot evaluate: {e}"));
                return;
            }
            None => {
                self.error = Some("Load ground truth to evaluate.".into());
                return;
            }
        };
        let Some(format) = format else {
            ctx.copy_text(text);
            return;
        };
        self.choose(Purpose::ExportEval(format));
    }

    /// Writes the report in `format` to `path` (the export dialog's second half).
    pub(crate) fn export_eval_to(&mut self, path: &Path, format: ReportFormat) {
        let text = match eval_panel::report(self.clip.as_ref(), &mut self.eval) {
            Some(Ok(r)) => eval_panel::with_pixel_rows(render(r, format), &self.eval, Some(format)),
            Some(Err(e)) => {
                self.error = Some(format!("Cannot evaluate: {e}"));
                return;
            }
            None => {
                self.error = Some("Load ground truth to evaluate.".into());
                return;
            }
        };
        match trafficscope::files::write_atomic(path, text.as_bytes()) {
            Ok(()) => self.notice = Some(format!("Wrote the evaluation to {}", path.display())),
            Err(e) => self.error = Some(format!("Cannot export the table: {e}")),
        }
    }

    /// Restores what [`project::load`] found, once the clip is open: the ground truth and the
    /// label file (the lines, regions and parameters were taken when the clip was opened).
    pub(crate) fn restore_project_files(&mut self, p: &ClipProject) {
        if let Some(g) = p.ground_truth.as_ref().filter(|g| g.exists()) {
            self.load_ground_truth(g);
        }
        if let Some(l) = &p.label_file {
            self.use_label_file(l);
        }
        self.project.last = project::snapshot(self.clip.as_ref(), &self.lines, &self.regions);
    }

    /// Writes the open clip's project when it changed since it was last written or read.
    pub(crate) fn autosave_project(&mut self) {
        let clip = self.clip.as_ref();
        project::autosave(&mut self.project, clip, &self.lines, &self.regions);
    }
}
