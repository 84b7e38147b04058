//! Label mode: the side panel and the question window.

use super::*;
use crate::app::clip::Clip;
use crate::app::command::Command;
use crate::app::theme;
use trafficscope::ground_truth::store::{self};
use trafficscope::ground_truth::{BoxKind, Label};

/// The label mode's side panel: the file and its state, the class of new boxes, the selected
/// object's tools, promotion from the pipeline, undo and redo. Pushes label commands.
/// `eval_window`: the evaluation window as chosen (the default frames Shift+R promotes).
pub fn panel_ui(
    clip: &Clip,
    st: &mut LabelState,
    eval_window: Option<(usize, usize)>,
    ui: &mut egui::Ui,
    out: &mut Vec<Command>,
) {
    let mut cmds: Vec<LabelCmd> = Vec::new();
    let frame = clip.time.frame_idx + 1;
    ui.heading("Labelling");
    file_status_ui(clip, frame, st.question.is_some(), ui);
    // Shown as a drag would draw them, not the starting car.
    super::apply::settle_new_label(clip, st);
    new_label_ui(st, ui, &mut cmds);
    let sel = st
        .selected
        .and_then(|id| clip.labels.as_ref().and_then(|l| l.editor.object(id)));
    if let Some(o) = sel {
        selected_ui(o, frame, st, ui, &mut cmds);
    }
    let n = clip.info.frame_count.max(1);
    pipeline_ui(st, eval_window, (frame, n), ui, &mut cmds);
    undo_ui(clip, ui, &mut cmds);
    if let Some(m) = &st.message {
        ui.weak(m.clone());
    }
    out.extend(cmds.into_iter().map(Command::Label));
    super::objects::objects_ui(clip, st, ui, out);
    ui.separator();
}

/// The label file and whether it is saved (`asking`: a question about the file is open, which
/// holds the saves); how much is labelled.
fn file_status_ui(clip: &Clip, frame: usize, asking: bool, ui: &mut egui::Ui) {
    match &clip.labels {
        Some(l) => {
            let status = if let Some(e) = &l.save_error {
                format!("not saved: {e}")
            } else if !l.is_saved() && asking {
                "unsaved changes: not saved until the question about the label file is answered"
                    .to_string()
            } else if !l.is_saved() {
                "unsaved changes (saving…)".to_string()
            } else if let Some(t) = l.last_saved {
                format!("saved {:.0} s ago", t.elapsed().as_secs_f32())
            } else {
                "saved".to_string()
            };
            ui.add(egui::Label::new(format!("File: {}", l.file.path().display())).wrap());
            // Said only of a file the app put in its data folder (not of one given elsewhere).
            let clip_dir = clip.path.parent().filter(|d| !d.as_os_str().is_empty());
            let in_data = clip
                .data_dir
                .as_ref()
                .is_some_and(|d| l.file.path().starts_with(d));
            if in_data && clip_dir.is_some_and(|d| !l.file.path().starts_with(d)) {
                ui.add(
                    egui::Label::new(
                        egui::RichText::new(
                            "in the app's data folder: you cannot write the clip's folder",
                        )
                        .weak(),
                    )
                    .wrap(),
                );
            }
            ui.label(status);
            let drafts = l.editor.objects().filter(|o| o.draft).count();
            ui.label(format!(
                "{} objects, {} boxes, {} drafts; in this frame: {}",
                l.editor.objects().count(),
                l.editor.objects().map(|o| o.boxes.len()).sum::<usize>(),
                drafts,
                l.editor.boxes_at(frame).len()
            ));
        }
        None => {
            ui.label(
                "No labels yet: draw a box (drag on the frame) or promote the pipeline's results.",
            );
        }
    }
}

/// The class of new boxes.
fn new_label_ui(st: &LabelState, ui: &mut egui::Ui, cmds: &mut Vec<LabelCmd>) {
    ui.horizontal(|ui| {
        ui.label("New boxes:");
        for label in [Label::Car, Label::Bike, Label::Pedestrian, Label::Ignore] {
            if ui
                .selectable_label(st.new_label == label && st.selected.is_none(), label.name())
                .clicked()
            {
                if st.selected.is_some() {
                    cmds.push(LabelCmd::Select(None));
                }
                cmds.push(LabelCmd::SetLabel(label));
            }
        }
    });
}

/// The selected object: what it is, its class and id, its tools.
fn selected_ui(
    o: &trafficscope::ground_truth::GtObject,
    frame: usize,
    st: &mut LabelState,
    ui: &mut egui::Ui,
    cmds: &mut Vec<LabelCmd>,
) {
    ui.separator();
    let at = o.box_at(frame);
    ui.strong(format!(
        "Object {} ({}){}",
        o.id,
        o.label.name(),
        if o.draft { ", draft" } else { "" }
    ));
    ui.label(format!(
        "frames {}–{}, {} boxes ({} keyframes); here: {}",
        o.boxes.first().map_or(0, |b| b.frame),
        o.boxes.last().map_or(0, |b| b.frame),
        o.boxes.len(),
        o.keyframe_frames().count(),
        match at {
            Some(b) if b.kind == BoxKind::Keyframe => format!(
                "keyframe {:.0},{:.0} {:.0}×{:.0}",
                b.bbox.x, b.bbox.y, b.bbox.w, b.bbox.h
            ),
            Some(b) => format!(
                "interpolated {:.0},{:.0} {:.0}×{:.0}",
                b.bbox.x, b.bbox.y, b.bbox.w, b.bbox.h
            ),
            None => "no box".into(),
        }
    ));
    ui.horizontal(|ui| {
        for label in [Label::Car, Label::Bike, Label::Pedestrian, Label::Ignore] {
            if ui
                .selectable_label(o.label == label, label.name())
                .clicked()
            {
                cmds.push(LabelCmd::SetLabel(label));
            }
        }
    });
    if st.id_text_of != st.selected {
        st.id_text = st.selected.map(|i| i.to_string()).unwrap_or_default();
        st.id_text_of = st.selected;
    }
    ui.horizontal(|ui| {
        let l = ui.label("Id");
        ui.add(egui::TextEdit::singleline(&mut st.id_text).desired_width(50.0))
            .labelled_by(l.id);
        let parsed = st.id_text.trim().parse::<u32>().ok().filter(|&n| n > 0);
        if ui
            .add_enabled(parsed.is_some(), egui::Button::new("Change id"))
            .on_hover_text("a taken id joins the two objects")
            .clicked()
        {
            if let Some(n) = parsed {
                cmds.push(LabelCmd::SetId(n));
            }
        }
        if ui
            .add_enabled(
                parsed.is_some_and(|n| n != o.id),
                egui::Button::new("Join that id into this"),
            )
            .clicked()
        {
            if let Some(n) = parsed {
                cmds.push(LabelCmd::Join(n));
            }
        }
    });
    ui.horizontal_wrapped(|ui| {
        if ui.button("Copy to next (C)").clicked() {
            cmds.push(LabelCmd::CopyToNext { all: false });
        }
        if ui.button("Interpolate (I)").clicked() {
            cmds.push(LabelCmd::Interpolate { all: false });
        }
        if ui.button("Straighten (Ctrl+I)").clicked() {
            cmds.push(LabelCmd::Straighten);
        }
        if ui.button("Split here (S)").clicked() {
            cmds.push(LabelCmd::Split);
        }
        if o.draft && ui.button("Accept (Enter)").clicked() {
            cmds.push(LabelCmd::Accept { all: false });
        }
        if ui.button("Delete box (Del)").clicked() {
            cmds.push(LabelCmd::DeleteBox);
        }
        if ui.button("Delete object").clicked() {
            cmds.push(LabelCmd::DeleteObject);
        }
    });
    // Wrapped: in a side panel of the smallest width "forward (F)" ran off its edge.
    ui.horizontal_wrapped(|ui| {
        let l = ui.label("Propagate");
        ui.add(egui::DragValue::new(&mut st.propagate_n).range(1..=10_000))
            .labelled_by(l.id);
        ui.label("frames:");
        if ui.button("back (Shift+F)").clicked() {
            cmds.push(LabelCmd::Propagate(-st.propagate_n));
        }
        if ui.button("forward (F)").clicked() {
            cmds.push(LabelCmd::Propagate(st.propagate_n));
        }
    });
}

/// Promotion of the pipeline's results as drafts, and the whole-frame tools.
/// `(frame, frame count)`: the current frame and the clip's length.
fn pipeline_ui(
    st: &mut LabelState,
    eval_window: Option<(usize, usize)>,
    (frame, n): (usize, usize),
    ui: &mut egui::Ui,
    cmds: &mut Vec<LabelCmd>,
) {
    ui.separator();
    ui.label("From the pipeline, as drafts to correct:");
    // The frames Shift+R promotes: chosen here, else the evaluation window as chosen (labelled
    // frames or not).
    let (mut a, mut b) = st.draft_window.or(eval_window).unwrap_or((frame, frame));
    ui.horizontal(|ui| {
        let la = ui.label("Window: frames");
        let ra = ui
            .add(egui::DragValue::new(&mut a).range(1..=n))
            .labelled_by(la.id);
        let lb = ui.label("through");
        let rb = ui
            .add(egui::DragValue::new(&mut b).range(1..=n))
            .labelled_by(lb.id);
        if ra.changed() || rb.changed() {
            st.draft_window = Some((a.min(b), a.max(b)));
        }
    });
    ui.horizontal_wrapped(|ui| {
        if ui
            .button("Tracks here (R)")
            .on_hover_text("with a draft selected: its track's box here, added to it")
            .clicked()
        {
            cmds.push(LabelCmd::PromoteTracks {
                frames: Promote::Here,
            });
        }
        if ui
            .button(format!("Tracks in {}–{} (Shift+R)", a.min(b), a.max(b)))
            .on_hover_text("tracks promoted before extend their drafts")
            .clicked()
        {
            cmds.push(LabelCmd::PromoteTracks {
                frames: Promote::Window,
            });
        }
        let (_, ahead) = st.ahead(frame, n);
        if ui
            .button(format!("Tracks in {frame}–{ahead} (Ctrl+R)"))
            .on_hover_text("the next Propagate-N frames from this one")
            .clicked()
        {
            cmds.push(LabelCmd::PromoteTracks {
                frames: Promote::Ahead,
            });
        }
        if ui.button("Detections here (D)").clicked() {
            cmds.push(LabelCmd::PromoteDetections);
        }
        if ui.button("Accept all drafts").clicked() {
            cmds.push(LabelCmd::Accept { all: true });
        }
    });
    ui.horizontal_wrapped(|ui| {
        if ui.button("Copy all to next (Shift+C)").clicked() {
            cmds.push(LabelCmd::CopyToNext { all: true });
        }
        if ui.button("Interpolate all (Shift+I)").clicked() {
            cmds.push(LabelCmd::Interpolate { all: true });
        }
        if ui
            .button("Straighten drafts (Ctrl+Shift+I)")
            .on_hover_text("every draft a line from its first to its last box")
            .clicked()
        {
            cmds.push(LabelCmd::StraightenDrafts);
        }
    });
}

/// Undo and redo, with the names of the steps.
fn undo_ui(clip: &Clip, ui: &mut egui::Ui, cmds: &mut Vec<LabelCmd>) {
    let (undo, redo) = clip
        .labels
        .as_ref()
        .map(|l| {
            (
                l.editor.undo_name().map(String::from),
                l.editor.redo_name().map(String::from),
            )
        })
        .unwrap_or((None, None));
    ui.horizontal(|ui| {
        if ui
            .add_enabled(undo.is_some(), egui::Button::new("Undo"))
            .on_hover_text(undo.unwrap_or_default())
            .clicked()
        {
            cmds.push(LabelCmd::Undo);
        }
        if ui
            .add_enabled(redo.is_some(), egui::Button::new("Redo"))
            .on_hover_text(redo.unwrap_or_default())
            .clicked()
        {
            cmds.push(LabelCmd::Redo);
        }
    });
}

/// The question about the label file, when there is one.
pub fn question_ui(st: &LabelState, ui: &mut egui::Ui, out: &mut Vec<Command>) {
    let Some(q) = st.question.clone() else {
        return;
    };
    let mut answer = None;
    egui::Window::new("Label file").collapsible(false).resizable(false).anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0]).show(ui.ctx(), |ui| {
        match &q {
            Question::ChangedWhileOpen { path, by_app } => {
                ui.label(if *by_app {
                    format!("{} was saved by Trafficscope itself (for another clip, or in another window) since this clip's labels were loaded or saved.", path.display())
                } else {
                    format!("{} was changed on disk by another program since Trafficscope loaded or saved it.", path.display())
                });
                ui.label("Your labels are not saved until you choose:");
                ui.horizontal(|ui| {
                    if ui.button("Save mine over it").on_hover_text("the version on disk is kept as the .bak backup").clicked() {
                        answer = Some(Resolution::Overwrite);
                    }
                    if ui.button("Load the version on disk").on_hover_text("yours stays in the undo history (Ctrl+Z)").clicked() {
                        answer = Some(Resolution::TakeDisk);
                    }
                });
            }
            Question::ChangedSinceLastSave { path, has_backup } => {
                ui.label(format!("{} has changed on disk since Trafficscope saved it last.", path.display()));
                ui.horizontal(|ui| {
                    if ui.button("Keep the version on disk").clicked() {
                        answer = Some(Resolution::Dismiss);
                    }
                    if *has_backup && ui.button(format!("Use the backup {}", store::backup_path(path).display())).clicked() {
                        answer = Some(Resolution::UseBackup);
                    }
                });
            }
            Question::Damaged { path, message, backup_ok, editing } => {
                ui.colored_label(theme::ERROR_TEXT, format!("{} is damaged: {message}", path.display()));
                ui.label(match editing {
                    Some(e) => format!("It is not loaded: the labels open are still those of {}.", e.display()),
                    None => "It is not loaded: no labels are open.".to_owned(),
                });
                ui.horizontal(|ui| {
                    if *backup_ok && ui.button(format!("Restore the backup {}", store::backup_path(path).display())).on_hover_text("the damaged file is kept as .damaged").clicked() {
                        answer = Some(Resolution::UseBackup);
                    }
                    if ui.button("Start with no labels").on_hover_text("the damaged file is kept as .damaged").clicked() {
                        answer = Some(Resolution::StartEmpty);
                    }
                    let leave = match editing {
                        Some(e) => format!("leave the damaged file as it is and go on with {}", e.display()),
                        None => "leave the damaged file as it is, with no labels open".to_owned(),
                    };
                    if ui.button("Leave it").on_hover_text(leave).clicked() {
                        answer = Some(Resolution::Dismiss);
                    }
                });
            }
        }
    });
    if let Some(a) = answer {
        out.push(Command::Label(LabelCmd::Resolve(a)));
    }
}
