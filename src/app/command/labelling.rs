//! Label mode: the labelling commands applied (the edits themselves are in
//! [`crate::app::labels`]).

use crate::app::dialogs::Purpose;
use crate::app::labels::{self, LabelCmd};
use crate::app::TrafficscopeApp;

impl TrafficscopeApp {
    /// What saving the labels needs of the app besides the clip.
    fn save_parts(&mut self) -> (Option<&mut crate::app::Clip>, labels::SaveParts<'_>) {
        let parts = labels::SaveParts {
            st: &mut self.labelling,
            settings: &mut self.settings,
            notices: &mut self.notices,
            ctx: &self.egui_ctx,
        };
        (self.clip.as_mut(), parts)
    }

    /// Saves the labels when due (every frame), or now (`force`).
    pub(crate) fn autosave_labels(&mut self, force: bool) {
        let (clip, mut parts) = self.save_parts();
        labels::autosave(clip, &mut parts, force);
    }

    /// Saves the labels before they are replaced, else keeps them in a recovery file; says
    /// where when they could not be saved.
    pub(crate) fn rescue_labels(&mut self) -> Option<String> {
        let (clip, mut parts) = self.save_parts();
        labels::rescue(clip, &mut parts)
    }

    /// Applies one labelling command.
    pub(crate) fn apply_label(&mut self, cmd: LabelCmd) {
        let Some(cmd) = self.label_without_clip(cmd) else {
            return;
        };
        let Some(clip) = self.clip.as_mut() else {
            self.notices.error("labels", "Open a clip to label it.");
            return;
        };
        let frame = clip.time.frame_idx + 1;
        let st = &mut self.labelling;
        let eval_window = self.eval.window_asked();
        use LabelCmd as C;
        let is_file = matches!(cmd, C::Import(_) | C::Export(..) | C::SaveAs(_));
        let result = match cmd {
            C::PromoteTracks { .. }
            | C::PromoteDetections
            | C::Split
            | C::Join(_)
            | C::SetId(_)
            | C::Accept { .. }
            | C::Undo
            | C::Redo => labels::edit_objects(clip, st, frame, eval_window, cmd),
            C::Import(_) | C::Export(..) | C::SaveAs(_) => labels::label_files(clip, cmd),
            _ => labels::edit_boxes(clip, st, frame, cmd),
        };
        match result {
            Ok(msg) => {
                if let Some(m) = msg.clone().filter(|_| is_file) {
                    self.notices.info("labels", m);
                }
                if msg.is_some() {
                    st.message = msg;
                }
            }
            Err(e) => {
                if is_file {
                    self.notices.error("labels", format!("Labels file: {e}"));
                }
                st.message = Some(format!("Not done: {e}"));
            }
        }
        if clip.labels.is_some()
            && clip.labels.as_ref().map(|l| l.editor.revision()) != Some(clip.labels_seen)
        {
            clip.labels_seen = clip.labels.as_ref().map_or(0, |l| l.editor.revision());
            labels::labels_changed(clip);
        }
        if let (Some(l), Some(id)) = (clip.labels.as_ref(), st.selected) {
            if l.editor.object(id).is_none() {
                st.selected = None;
            }
        }
    }

    /// The commands that need no clip (mode, dialogs, answers to a question about the file);
    /// the others come back.
    fn label_without_clip(&mut self, cmd: LabelCmd) -> Option<LabelCmd> {
        use LabelCmd as C;
        match cmd {
            C::ToggleMode => {
                self.labelling.mode = !self.labelling.mode;
                self.labelling.gesture = None;
                return None;
            }
            C::ImportDialog => {
                self.choose(Purpose::ImportLabels);
                return None;
            }
            C::ExportDialog(format) => {
                self.choose(Purpose::ExportLabels(format));
                return None;
            }
            C::SaveAsDialog => {
                self.choose(Purpose::SaveLabelsAs);
                return None;
            }
            C::Resolve(r) => {
                labels::resolve(
                    self.clip.as_mut(),
                    &mut self.labelling,
                    &mut self.notices,
                    r,
                );
                return None;
            }
            _ => {}
        }
        Some(cmd)
    }
}
