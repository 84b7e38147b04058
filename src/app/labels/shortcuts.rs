//! Label mode: its keyboard shortcuts.

use super::*;
use crate::app::command::Command;
use trafficscope::ground_truth::Label;

pub fn shortcuts(st: &LabelState, i: &mut egui::InputState, cmds: &mut Vec<Command>) {
    use egui::{Key, Modifiers};
    // Macros, not closures: both take the input mutably, in turn.
    macro_rules! press {
        ($m:expr, $k:expr) => {
            i.consume_key($m, $k)
        };
    }
    // Steps a user repeats (undo, the next keyframe, copy to the next frame) count every press
    // that reaches one frame.
    macro_rules! presses {
        ($m:expr, $k:expr) => {
            i.count_and_consume_key($m, $k)
        };
    }
    let mut push = |c: LabelCmd| cmds.push(Command::Label(c));
    let redo = presses!(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z)
        + presses!(Modifiers::COMMAND, Key::Y);
    for _ in 0..redo {
        push(LabelCmd::Redo);
    }
    for _ in 0..presses!(Modifiers::COMMAND, Key::Z) {
        push(LabelCmd::Undo);
    }
    if press!(Modifiers::NONE, Key::A) {
        push(LabelCmd::ToggleMode);
    }
    if !st.mode {
        return;
    }
    for (k, label) in [
        (Key::Num1, Label::Car),
        (Key::Num2, Label::Bike),
        (Key::Num3, Label::Pedestrian),
        (Key::Num4, Label::Ignore),
    ] {
        if press!(Modifiers::NONE, k) {
            push(LabelCmd::SetLabel(label));
        }
    }
    use trafficscope::labelling::objects::Jump;
    for (k, to) in [
        (Key::ArrowLeft, Jump::PreviousKeyframe),
        (Key::ArrowRight, Jump::NextKeyframe),
        (Key::Home, Jump::Start),
        (Key::End, Jump::End),
    ] {
        for _ in 0..presses!(Modifiers::COMMAND, k) {
            push(LabelCmd::Jump(to));
        }
    }
    if press!(Modifiers::SHIFT, Key::Delete) || press!(Modifiers::SHIFT, Key::Backspace) {
        push(LabelCmd::DeleteObject);
    }
    if press!(Modifiers::NONE, Key::Delete) || press!(Modifiers::NONE, Key::Backspace) {
        push(LabelCmd::DeleteBox);
    }
    for _ in 0..presses!(Modifiers::SHIFT, Key::C) {
        push(LabelCmd::CopyToNext { all: true });
    }
    for _ in 0..presses!(Modifiers::NONE, Key::C) {
        push(LabelCmd::CopyToNext {
            all: st.selected.is_none(),
        });
    }
    let n = st.propagate_n;
    if press!(Modifiers::SHIFT, Key::F) {
        push(LabelCmd::Propagate(-n));
    }
    if press!(Modifiers::NONE, Key::F) {
        push(LabelCmd::Propagate(n));
    }
    if press!(Modifiers::COMMAND | Modifiers::SHIFT, Key::I) {
        push(LabelCmd::StraightenDrafts);
    }
    if press!(Modifiers::COMMAND, Key::I) {
        push(LabelCmd::Straighten);
    }
    if press!(Modifiers::SHIFT, Key::I) {
        push(LabelCmd::Interpolate { all: true });
    }
    if press!(Modifiers::NONE, Key::I) {
        push(LabelCmd::Interpolate { all: false });
    }
    if press!(Modifiers::COMMAND, Key::R) {
        push(LabelCmd::PromoteTracks {
            frames: Promote::Ahead,
        });
    }
    if press!(Modifiers::SHIFT, Key::R) {
        push(LabelCmd::PromoteTracks {
            frames: Promote::Window,
        });
    }
    if press!(Modifiers::NONE, Key::R) {
        push(LabelCmd::PromoteTracks {
            frames: Promote::Here,
        });
    }
    if press!(Modifiers::NONE, Key::D) {
        push(LabelCmd::PromoteDetections);
    }
    if press!(Modifiers::NONE, Key::S) {
        push(LabelCmd::Split);
    }
    if press!(Modifiers::SHIFT, Key::Enter) {
        push(LabelCmd::Accept { all: true });
    }
    if press!(Modifiers::NONE, Key::Enter) {
        push(LabelCmd::Accept { all: false });
    }
}

/// The labelling shortcuts, for the help overlay and the README.
pub const LABEL_SHORTCUTS: &[(&str, &str)] = &[
    ("A", "label mode on / off"),
    (
        "Drag (label mode)",
        "draw a new box (new object, the current class)",
    ),
    (
        "Shift+drag",
        "draw the selected object's box in this frame (a keyframe)",
    ),
    (
        "Drag a box / a handle",
        "move it / resize it (makes it a keyframe)",
    ),
    (
        "Click / Shift+click",
        "select a box / join the clicked object into the selected",
    ),
    ("Right- or middle-drag", "pan the frame (label mode)"),
    (
        "1 2 3 4",
        "class: car, bike, pedestrian, ignore (of the selection, or of new boxes)",
    ),
    (
        "Delete / Shift+Delete",
        "delete the box in this frame / the whole object",
    ),
    (
        "C / Shift+C",
        "copy the selected (or all) boxes to the next frame and go there",
    ),
    (
        "F / Shift+F",
        "propagate the selected box N frames forward / back, following the object",
    ),
    (
        "I / Shift+I",
        "interpolate between keyframes: the selected / all objects",
    ),
    (
        "Ctrl+I",
        "straighten the selected object: a line from its first to its last box",
    ),
    (
        "Ctrl+Shift+I",
        "straighten every draft (they stay drafts, to correct at their ends)",
    ),
    (
        "R / Shift+R / Ctrl+R",
        "promote the pipeline's tracks: this frame / the panel's window / the next N frames",
    ),
    ("D", "promote the pipeline's detections on this frame"),
    (
        "S",
        "split the selected object here (a new id from this frame)",
    ),
    (
        "Enter / Shift+Enter",
        "accept the selected draft / all drafts",
    ),
    (
        "Ctrl+Left / Ctrl+Right",
        "the selected object's previous / next keyframe",
    ),
    (
        "Ctrl+Home / Ctrl+End",
        "the selected object's first / last box (start / end of its track)",
    ),
    ("Ctrl+Z / Ctrl+Shift+Z (Ctrl+Y)", "undo / redo"),
];
