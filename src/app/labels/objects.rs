//! Label mode: the list of the ground-truth objects (class, span, keyframes, draft state), each
//! selectable, with its draft accepted or the object deleted from its row; the keyframe
//! navigation of the selected object.

use super::*;
use crate::app::clip::Clip;
use crate::app::command::Command;
use crate::app::theme;
use trafficscope::labelling::objects::{jump_target, object_rows, Jump};
use trafficscope::viewer::playback::TimeCommand;

/// The objects' list in the labelling panel.
pub fn objects_ui(clip: &Clip, st: &LabelState, ui: &mut egui::Ui, out: &mut Vec<Command>) {
    let Some(l) = clip.labels.as_ref() else {
        return;
    };
    let rows = object_rows(l.editor.objects());
    let selected = st.selected;
    let frame = clip.time.frame_idx + 1;
    let mut cmds = Vec::new();
    ui.separator();
    let drafts = rows.iter().filter(|r| r.draft).count();
    ui.strong(format!(
        "Ground-truth objects ({}, {drafts} drafts)",
        rows.len()
    ));
    ui.horizontal_wrapped(|ui| {
        let on = selected.is_some();
        for (text, jump) in [
            ("Start (Ctrl+Home)", Jump::Start),
            ("Previous keyframe (Ctrl+Left)", Jump::PreviousKeyframe),
            ("Next keyframe (Ctrl+Right)", Jump::NextKeyframe),
            ("End (Ctrl+End)", Jump::End),
        ] {
            if ui.add_enabled(on, egui::Button::new(text)).clicked() {
                cmds.push(LabelCmd::Jump(jump));
            }
        }
    });
    let row_height = ui.spacing().interact_size.y + 2.0;
    egui::ScrollArea::vertical()
        .id_salt("gt-objects")
        .max_height(260.0)
        .auto_shrink([false, true])
        .show_rows(ui, row_height, rows.len(), |ui, range| {
            for r in &rows[range] {
                ui.horizontal(|ui| {
                    let color = match r.label.class() {
                        Some(c) => theme::class_color(c),
                        None => theme::GROUND_TRUTH_IGNORE,
                    };
                    // Short, so that its buttons stay in the panel; the keyframes in words on
                    // hover ("2 kf" said nothing).
                    let text = format!(
                        "#{} {}  {}–{}{}",
                        r.id,
                        r.label.name(),
                        r.first,
                        r.last,
                        if r.draft { "  draft" } else { "" }
                    );
                    let text =
                        egui::RichText::new(text).color(if r.draft { theme::DRAFT } else { color });
                    let row = ui
                        .selectable_label(selected == Some(r.id), text)
                        .on_hover_text(format!(
                            "frames {}–{}, {} keyframe{}{}",
                            r.first,
                            r.last,
                            r.keyframes,
                            if r.keyframes == 1 { "" } else { "s" },
                            if r.draft {
                                ": a draft from the pipeline, not checked yet"
                            } else {
                                ""
                            }
                        ));
                    if row.clicked() {
                        cmds.push(LabelCmd::Pick(r.id));
                    }
                    // Track-level edits (right click): accept, cut here, join into the selected.
                    row.context_menu(|ui| row_menu(ui, r, selected, frame, &mut cmds));
                    if r.draft && ui.small_button(format!("Accept #{}", r.id)).clicked() {
                        cmds.push(LabelCmd::Select(Some(r.id)));
                        cmds.push(LabelCmd::Accept { all: false });
                    }
                    if ui.small_button(format!("Delete #{}", r.id)).clicked() {
                        cmds.push(LabelCmd::Select(Some(r.id)));
                        cmds.push(LabelCmd::DeleteObject);
                    }
                });
            }
        });
    for c in cmds {
        out.push(Command::Label(c));
    }
}

/// An object's menu in the list: accept its draft, cut it at the frame showing (`frame`,
/// 1-based), join it into the object selected (its boxes taken for that one).
fn row_menu(
    ui: &mut egui::Ui,
    r: &trafficscope::labelling::objects::ObjectRow,
    selected: Option<u32>,
    frame: usize,
    cmds: &mut Vec<LabelCmd>,
) {
    let id = r.id;
    if r.draft && ui.button(format!("Accept draft #{id}")).clicked() {
        cmds.extend([LabelCmd::Select(Some(id)), LabelCmd::Accept { all: false }]);
        ui.close();
    }
    if r.first < frame
        && frame <= r.last
        && ui.button(format!("Cut #{id} at frame {frame}")).clicked()
    {
        cmds.extend([LabelCmd::Select(Some(id)), LabelCmd::Split]);
        ui.close();
    }
    if let Some(keep) = selected.filter(|k| *k != id) {
        if ui
            .button(format!("Join #{id} into #{keep} (its boxes for #{keep})"))
            .clicked()
        {
            cmds.push(LabelCmd::Join(id));
            ui.close();
        }
    }
}

/// Selects an object. When it has no box in this frame: if one of its boxes is near (within
/// the panel's *Propagate N frames*) it stays here — the labeller is about to draw its box here
/// (Shift+drag), extending it — and says where its nearest box is; else it shows its first
/// frame.
pub fn pick(
    clip: &mut Clip,
    st: &mut LabelState,
    id: u32,
    frame: usize,
) -> Result<Option<String>, String> {
    let o = clip
        .labels
        .as_ref()
        .and_then(|l| l.editor.object(id))
        .ok_or_else(|| format!("there is no object {id}"))?;
    st.selected = Some(id);
    if o.box_at(frame).is_some() {
        return Ok(None);
    }
    let nearest = o
        .boxes
        .iter()
        .map(|b| b.frame)
        .min_by_key(|f| f.abs_diff(frame));
    if let Some(f) = nearest.filter(|f| f.abs_diff(frame) <= st.propagate_n.max(1) as usize) {
        return Ok(Some(format!(
            "#{id} has no box in frame {frame} (its nearest is in frame {f}): Shift+drag draws it here"
        )));
    }
    if let Some(f) = jump_target(o, frame, Jump::Start) {
        clip.time.apply(TimeCommand::Pause);
        clip.time.apply(TimeCommand::Seek(f - 1));
    }
    Ok(None)
}

/// Shows the selected object's previous / next keyframe, or its first / last box.
pub fn jump(
    clip: &mut Clip,
    st: &LabelState,
    frame: usize,
    to: Jump,
) -> Result<Option<String>, String> {
    let id = st.selected.ok_or("select an object first")?;
    let o = clip
        .labels
        .as_ref()
        .and_then(|l| l.editor.object(id))
        .ok_or_else(|| format!("there is no object {id}"))?;
    let what = match to {
        Jump::PreviousKeyframe => "no keyframe before this frame",
        Jump::NextKeyframe => "no keyframe after this frame",
        Jump::Start | Jump::End => "no box",
    };
    let f = jump_target(o, frame, to).ok_or_else(|| format!("object {id}: {what}"))?;
    clip.time.apply(TimeCommand::Pause);
    clip.time.apply(TimeCommand::Seek(f - 1));
    Ok(None)
}

/// The most frames one F follows (decoding them blocks the window meanwhile).
const MAX_FOLLOW: usize = 500;

/// F / Shift+F: the selected box follows its object `n` frames forward (back when negative),
/// as estimates of a draft, until the object is lost.
pub fn follow(
    clip: &mut Clip,
    sel: Option<u32>,
    frame: usize,
    n: i64,
) -> Result<Option<String>, String> {
    use trafficscope::labelling::follow::{follow_object, FollowParams};
    let id = sel.ok_or("select a box first")?;
    let start = clip
        .labels
        .as_ref()
        .and_then(|l| l.editor.object(id))
        .and_then(|o| o.box_at(frame))
        .map(|b| b.bbox)
        .ok_or_else(|| format!("object {id} has no box in frame {frame}"))?;
    let count = (n.unsigned_abs() as usize).min(MAX_FOLLOW);
    let last = clip.info.frame_count;
    let targets: Vec<usize> = (1..=count)
        .map_while(|i| {
            let f = if n >= 0 {
                frame + i
            } else {
                frame.checked_sub(i)?
            };
            (f >= 1 && f <= last).then_some(f)
        })
        .collect();
    let wait = std::time::Duration::from_secs(5);
    let count = targets.len();
    let frames = &mut clip.frames;
    let placed = follow_object(
        &clip.store,
        frame,
        start,
        count,
        n < 0,
        &FollowParams::default(),
        |f| frames.get_blocking(f - 1, wait),
    )
    .map_err(|e| e.to_string())?;
    let k = super::ensure_labels(clip)
        .editor
        .place_followed(id, &placed)
        .map_err(|e| e.to_string())?;
    let dir = if n >= 0 { "forward" } else { "back" };
    Ok(Some(if k < count {
        format!("object {id}: followed {k} frame(s) {dir}, then lost (drafts to check)")
    } else {
        format!("object {id}: followed {k} frame(s) {dir} (drafts to check)")
    }))
}
