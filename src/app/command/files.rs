//! Files in and out that need more of the app than one panel's state: opening a clip (with its
//! project), ground truth and the label file, the file dialogs (native or the in-app chooser),
//! another tracker's results, ground truth's class, the evaluation's export.

use crate::app::command::Command;
use crate::app::dialogs::{self, Mode, Purpose};
use crate::app::foreign::ForeignResults;
use crate::app::project;
use crate::app::{chooser::Chooser, eval_panel, gt_class, TrafficscopeApp};
use crate::app::{labels, regions, Clip, ViewTransform};
use std::path::Path;
use trafficscope::analysis::{AnalysisHandle, AnalysisStore, Request};
use trafficscope::class::Class;
use trafficscope::eval::report::{render, ReportFormat};
use trafficscope::ground_truth;
use trafficscope::labelling::project::ClipProject;
use trafficscope::viewer::frames::FrameServer;
use trafficscope::viewer::playback::TimeControl;

impl TrafficscopeApp {
    /// Asks for a file for `purpose`: the native dialog when it can open, else the in-app chooser;
    /// the command it leads to is queued once one is chosen.
    pub(crate) fn choose(&mut self, purpose: Purpose) {
        let clip_path = self.clip.as_ref().map(|c| c.path.as_path());
        let last_dir = self.settings.last_dir.as_deref();
        let proposed = dialogs::proposed_path(clip_path, last_dir, &purpose);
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
            self.notices.error(
                "files",
                "Open a clip before opening results to review over it.",
            );
            return;
        };
        let revision = clip.foreign.as_ref().map_or(1, |f| f.revision + 1);
        match ForeignResults::read(path, revision) {
            Ok(f) => {
                if let Some(last) = f.predictions.last_frame() {
                    if last > clip.info.frame_count {
                        self.notices.error("files", format!(
                        "The results {} reach frame {last}, but the clip has {} frames: they belong to another clip.",
                        path.display(),
                        clip.info.frame_count
                    ));
                        return;
                    }
                }
                clip.foreign = Some(f);
            }
            Err(e) => self.notices.error("files", e),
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
                self.notices.error("files", format!("Cannot evaluate: {e}"));
                return;
            }
            None => {
                self.notices
                    .error("files", "Load ground truth to evaluate.");
                return;
            }
        };
        let Some(format) = format else {
            let rows = text.lines().count();
            ctx.copy_text(text);
            self.notices.info(
                "files",
                format!("Copied the evaluation table ({rows} lines of Markdown) to the clipboard."),
            );
            return;
        };
        self.choose(Purpose::ExportEval(format));
    }

    /// Writes the report in `format` to `path` (the export dialog's second half).
    pub(crate) fn export_eval_to(&mut self, path: &Path, format: ReportFormat) {
        let text = match eval_panel::report(self.clip.as_ref(), &mut self.eval) {
            Some(Ok(r)) => eval_panel::with_pixel_rows(render(r, format), &self.eval, Some(format)),
            Some(Err(e)) => {
                self.notices.error("files", format!("Cannot evaluate: {e}"));
                return;
            }
            None => {
                self.notices
                    .error("files", "Load ground truth to evaluate.");
                return;
            }
        };
        self.notices.report(
            "files",
            trafficscope::files::write_atomic(path, text.as_bytes()),
            || format!("Wrote the evaluation to {}", path.display()),
            "Cannot export the table",
        );
    }

    /// Restores what [`project::load`] found, once the clip is open: the ground truth and the
    /// label file (the lines, regions and parameters were taken when the clip was opened).
    pub(crate) fn restore_project_files(&mut self, p: &ClipProject) {
        use trafficscope::labelling::project::resolve;
        let clip = p.clip.clone();
        self.project.restored_labels = p.label_file.as_ref().map(|l| resolve(&clip, l));
        if let Some(g) = p.ground_truth.as_ref().map(|g| resolve(&clip, g)) {
            if g.exists() {
                self.load_ground_truth(&g);
            } else {
                self.notices.error("files", format!(
                    "The clip's project names the ground truth {}, which is not there: load it again (File > Load ground truth…).",
                    g.display()
                ));
            }
        }
        if let Some(l) = p.label_file.as_ref().map(|l| resolve(&clip, l)) {
            if !l.exists() && p.label_file.as_ref().is_some_and(|f| f.is_relative()) {
                self.notices.error(
                    "files",
                    format!(
                        "The clip's project names the label file {}, which is not there.",
                        l.display()
                    ),
                );
            }
            self.use_label_file(&l);
        }
        self.project.last = project::snapshot(self.clip.as_ref(), &self.lines, &self.regions);
    }

    /// Writes the open clip's project when it changed since it was last written or read.
    pub(crate) fn autosave_project(&mut self) {
        let clip = self.clip.as_ref();
        match project::autosave(&mut self.project, clip, &self.lines, &self.regions) {
            Some(Err(e)) => self.notices.error("project", e),
            // Written: an earlier failure no longer holds.
            Some(Ok(())) => self.notices.dismiss_what("project"),
            None => {}
        }
    }

    /// Opens a clip: the viewer's frame server and the background analysis. On failure the
    /// message is shown and the current clip stays.
    pub fn open(&mut self, path: &Path) {
        // Kept absolute: the project, Recent and the title do not depend on the folder the app
        // was started from.
        let path = &trafficscope::labelling::project::absolute(path);
        // Unsaved labels of the clip open now are saved first (or kept in a recovery file).
        let rescued = self.rescue_labels();
        let source = match trafficscope::video::open(path) {
            Ok(s) => s,
            Err(e) => {
                self.notices.error(
                    "files",
                    match rescued {
                        Some(m) => format!("Cannot open the clip: {e}. {m}"),
                        None => format!("Cannot open the clip: {e}"),
                    },
                );
                return;
            }
        };
        let info = source.info().clone();
        // What was set up on this clip before: its parameters, regions and lines now, its
        // files once it is open.
        let mut problem = None;
        let kept = project::load(&self.project, &mut problem, path);
        let (params, params_origin) = self.params_for(kept.as_ref(), &mut problem);
        let ctx = self.egui_ctx.clone();
        let frames = FrameServer::new(
            source,
            self.settings.frame_cache_mib * 1024 * 1024,
            move || ctx.request_repaint(),
        );
        let ctx = self.egui_ctx.clone();
        self.regions = regions::RegionsState::for_clip(path, info.width, info.height);
        if let Some(k) = &kept {
            self.regions.file = k.regions.clone();
        }
        let roi = self.regions.roi(info.width, info.height).ok().flatten();
        let analysis =
            AnalysisHandle::start(Request::clip(path).within(roi), params.clone(), move || {
                ctx.request_repaint()
            });
        self.clip = Some(Clip {
            path: path.to_path_buf(),
            data_dir: self.data_dir.clone(),
            time: TimeControl::new(info.frame_count, info.fps),
            info,
            frames,
            analysis: Some(analysis),
            store: AnalysisStore::default(),
            params,
            params_origin,
            shown: None,
            texture: None,
            texture_frame: None,
            texture_picture: Default::default(),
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
            tags_drawn: Vec::new(),
            foreign: None,
            settled: None,
            preview_tried: None,
        });
        self.settings.remember(path);
        // Whatever went wrong with the project, and where unsaved labels of the last clip went.
        // What the last clip's analysis said is about it.
        self.notices.dismiss_what("analysis");
        self.notices.dismiss_what("decode");
        match (problem, rescued) {
            (Some(a), Some(b)) => self.notices.error("files", format!("{a} {b}")),
            (Some(m), None) | (None, Some(m)) => self.notices.error("files", m),
            (None, None) => {}
        }
        self.labelling.question = None;
        self.labelling.draft_sources.clear();
        self.labelling.draft_window = None;
        // The evaluation window follows the new clip's labels until one is chosen.
        self.eval.asked = None;
        self.labelling.selected = None;
        self.labelling.gesture = None;
        if let Some(k) = &kept {
            self.lines.lines = k.lines.clone();
        }
        self.lines.changed();
        // Ground truth kept next to the project for this clip, if any.
        let found = self.clip.as_ref().and_then(|clip| {
            trafficscope::labelling::session::find_ground_truth(&clip.path, &clip.info.file_name())
        });
        if let Some(candidate) = found {
            self.load_ground_truth(&candidate);
        }
        match &kept {
            Some(k) => self.restore_project_files(k),
            // The state now counts as written (a clip just opened with no project).
            None => {
                self.project.restored_labels = None;
                self.project.last =
                    project::snapshot(self.clip.as_ref(), &self.lines, &self.regions)
            }
        }
    }

    /// Loads ground truth for the open clip (refused, with a message, when made for another clip).
    /// The project's JSON becomes the clip's label file (edits are saved to it); other formats
    /// are read, and edits to them saved to the clip's own label file.
    pub fn load_ground_truth(&mut self, path: &Path) {
        let class = gt_class::known_class(&self.settings, self.gt_class, path);
        self.load_ground_truth_with(path, class);
    }

    /// [`Self::load_ground_truth`] with the class of objects in files that have none (MOT15);
    /// without one, such a file is asked about.
    pub fn load_ground_truth_with(
        &mut self,
        path: &Path,
        class: Option<trafficscope::class::Class>,
    ) {
        let path = &trafficscope::labelling::project::absolute(path);
        if self.clip.is_none() {
            self.notices
                .error("files", "Open a clip before loading its ground truth.");
            return;
        }
        // Unsaved edits of the labels open now are saved first (or kept in a recovery file).
        if let Some(m) = self.rescue_labels() {
            self.notices.error("files", m);
        }
        let is_json = ground_truth::detect_format(path).ok() == Some(ground_truth::Format::Json);
        let gt = if is_json {
            None
        } else {
            let opts = ground_truth::ReadOptions {
                class,
                ..Default::default()
            };
            match ground_truth::read_ground_truth(path, &opts) {
                Ok(gt) => {
                    if let Some(clip) = &self.clip {
                        if let Err(e) = gt.check_fits(&labels::clip_info(clip)) {
                            self.notices.error(
                                "files",
                                format!("Ground truth {} is for another clip: {e}", path.display()),
                            );
                            return;
                        }
                    }
                    Some(gt)
                }
                Err(e) if gt_class::needs_class(path, class) => {
                    self.gt_question = Some(gt_class::ClassQuestion {
                        path: path.to_path_buf(),
                        reason: e.to_string(),
                        remember: true,
                    });
                    return;
                }
                Err(e) => {
                    self.notices
                        .error("files", format!("Cannot load ground truth: {e}"));
                    return;
                }
            }
        };
        let (settings, st) = (&self.settings, &mut self.labelling);
        match labels::open_label_file(self.clip.as_mut(), settings, st, path, gt) {
            Err(e) => self.notices.error("files", e),
            Ok(()) => labels::new_boxes_like_the_labels(self.clip.as_ref(), &mut self.labelling),
        }
    }

    /// A new label file named on the command line (`--labels NEW.json`, no `--gt`) starts empty:
    /// the command line wins over the project, whose labels stay in their own file rather than
    /// being copied into the new one on the first edit. (`--gt FILE --labels NEW.json` still
    /// imports FILE into NEW.json.)
    pub fn forget_projects_labels(&mut self) {
        let Some(from) = self.project.restored_labels.clone() else {
            return;
        };
        if let Some(clip) = self.clip.as_mut() {
            let theirs = clip
                .labels
                .as_ref()
                .is_some_and(|l| l.is_saved() && same_file(l.file.path(), &from));
            if theirs {
                clip.labels = None;
                clip.ground_truth = None;
                clip.ground_truth_path = None;
                clip.labels_revision += 1;
            }
        }
    }

    /// Labels are saved to `path` (loaded from it first when it exists).
    pub fn use_label_file(&mut self, path: &Path) {
        let path = &trafficscope::labelling::project::absolute(path);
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

    /// The parameters a clip opens with, and what they are: those given at the start at the
    /// first open, else the clip's own (its project), else the default ones — never the last
    /// clip's. Says so when they differ from the clip open before.
    fn params_for(
        &mut self,
        kept: Option<&ClipProject>,
        problem: &mut Option<String>,
    ) -> (trafficscope::Params, String) {
        let first = std::mem::take(&mut self.start_params);
        let own = match kept.and_then(|k| k.params()) {
            Some(Ok(p)) => Some(p),
            Some(Err(e)) => {
                *problem = Some(format!(
                    "The clip's project has bad parameters ({e}); it opens with {}.",
                    self.default_origin
                ));
                None
            }
            None => None,
        };
        let (params, origin) = match (self.open_with.take(), own.filter(|_| !first)) {
            // A batch's clip: the parameters it was run with.
            (Some(with), _) => with,
            (None, Some(p)) => (p, "the clip's own, kept in its project".to_string()),
            (None, None) => (self.default_params.clone(), self.default_origin.clone()),
        };
        // Its own parameters, tuned in an earlier session: said, or its counts would differ
        // from the preset's with nothing on screen to say why.
        let changed = self.default_params.differences(&params);
        if origin.starts_with("the clip's own") && !changed.is_empty() {
            self.notices.info(
                "files",
                format!(
                    "Parameters: the clip's own, kept in its project; unlike {} in {} (P shows them, its Preset menu resets them).",
                    self.default_origin.split(" (").next().unwrap_or_default(),
                    changed.join(", ")
                ),
            );
        }
        if let Some(before) = self.clip.as_ref().filter(|c| c.params != params) {
            self.notices.info(
                "files",
                format!(
                    "Parameters: {origin}; the last clip, {}, had others.",
                    before.info.file_name()
                ),
            );
        }
        (params, origin)
    }
}

/// Whether two paths name one file (as they resolve, else as written).
fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}
