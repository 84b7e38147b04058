//! The app's keyboard shortcuts (label mode adds its own, see `labels::shortcuts`).

use super::command::{Command, LaneCmd, LineCmd, QueueCmd};
use super::labels::{self, LabelState};
use super::settings::Overlay;
use trafficscope::viewer::playback::TimeCommand;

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
    (
        "N",
        "track lanes: every track and ground-truth object over the clip",
    ),
    (
        "Page Down / Page Up",
        "review queue: next / previous clip of the batch",
    ),
    ("Q", "review queue panel (a batch open)"),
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

/// Keyboard shortcuts (see [`SHORTCUTS`]). Ignored while a text field has focus or a window
/// that asks something (`asking`) is open; Escape closes the help (`help_open`) first.
pub fn shortcuts(
    ctx: &egui::Context,
    labelling: &LabelState,
    asking: bool,
    help_open: bool,
    out: &mut Vec<Command>,
) {
    {
        // An open menu takes the keys (Escape closes it), not the shortcuts.
        if ctx.egui_wants_keyboard_input() || asking || egui::Popup::is_any_open(ctx) {
            return;
        }
        use egui::{Key, Modifiers};
        let mut cmds = Vec::new();
        let label_mode = labelling.mode;
        ctx.input_mut(|i| {
            labels::shortcuts(labelling, i, &mut cmds);
            // Frame steps count every press: two taps that reach one frame (a slow frame, a
            // fast labeller) are two frames, not one.
            for (m, k, step) in [
                (Modifiers::SHIFT, Key::ArrowRight, 10),
                (Modifiers::SHIFT, Key::ArrowLeft, -10),
                (Modifiers::NONE, Key::ArrowRight, 1),
                (Modifiers::NONE, Key::ArrowLeft, -1),
            ] {
                let n = i.count_and_consume_key(m, k);
                if n > 0 {
                    cmds.push(Command::Time(TimeCommand::Step(step * n as i64)));
                }
            }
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
                cmds.push(Command::Lines(LineCmd::ToggleTool));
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
            if press(Modifiers::NONE, Key::N) {
                cmds.push(Command::Lanes(LaneCmd::Toggle));
            }
            if press(Modifiers::NONE, Key::V) {
                cmds.push(Command::ToggleAB);
            }
            if press(Modifiers::NONE, Key::PageDown) {
                cmds.push(Command::Queue(QueueCmd::Step(true)));
            }
            if press(Modifiers::NONE, Key::PageUp) {
                cmds.push(Command::Queue(QueueCmd::Step(false)));
            }
            if press(Modifiers::NONE, Key::Q) {
                cmds.push(Command::Queue(QueueCmd::TogglePanel));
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
        if cmds.contains(&Command::Select(None)) && help_open {
            cmds.retain(|c| c != &Command::Select(None));
            cmds.push(Command::ToggleHelp);
        }
        out.extend(cmds);
    }
}
