//! The banners of the notice queue ([`super::notices`]), stacked under the menu bar over the
//! frame's top (they never push it down): errors first, then warnings, then notices of what was
//! done, each with its own Dismiss button; under two or more, a row with "Dismiss all" and,
//! beyond the first few, "+N more" (which lists the rest).

use super::command::Command;
use super::notices::{Level, Notice, Notices};
use super::theme;

/// How many banners are shown before "+N more".
pub const FIRST: usize = 3;

/// Draws the queue's banners from `top` down.
pub fn banners_ui(ui: &mut egui::Ui, top: f32, notices: &Notices, cmds: &mut Vec<Command>) {
    let shown = notices.shown();
    let bottom = ui.ctx().content_rect().bottom();
    let mut top = top;
    let mut drawn = 0;
    for n in &shown {
        // Collapsed: the first few; expanded: as many as fit.
        if (!notices.expanded && drawn == FIRST) || top > bottom - 60.0 {
            break;
        }
        // A thin gap tells one banner from the next.
        top += notice_ui(ui, top, n, cmds) + 2.0;
        drawn += 1;
    }
    let (rest, expanded) = (shown.len() - drawn, notices.expanded);
    if shown.len() < 2 {
        return;
    }
    let screen = ui.ctx().content_rect();
    egui::Area::new(egui::Id::unique("notice_banners_more"))
        .order(egui::Order::Foreground)
        .fixed_pos(egui::pos2(screen.left(), top))
        .show(ui.ctx(), |ui| {
            egui::Frame::default()
                .fill(ui.visuals().window_fill())
                .inner_margin(4.0)
                .show(ui, |ui| {
                    ui.horizontal(|ui| {
                        if rest > 0 && ui.button(format!("+{rest} more")).clicked() {
                            cmds.push(Command::ExpandNotices(true));
                        }
                        if expanded && ui.button("Fewer").clicked() {
                            cmds.push(Command::ExpandNotices(false));
                        }
                        if ui.button("Dismiss all").clicked() {
                            cmds.push(Command::DismissNotices);
                        }
                    });
                });
        });
}

/// One banner, its top at `top`; returns its height.
fn notice_ui(ui: &mut egui::Ui, top: f32, n: &Notice, cmds: &mut Vec<Command>) -> f32 {
    let (bg, fg) = match n.level {
        Level::Error => (theme::ERROR_BG, theme::ERROR_FG),
        Level::Warning => (theme::WARNING_BG, theme::ERROR_FG),
        // Opaque: the dark theme's faint background is additive (see-through), and a notice
        // over the panels' text could not be read.
        Level::Info => (ui.visuals().window_fill(), ui.visuals().text_color()),
    };
    let mut text = n.banner_text();
    if n.repeats > 0 {
        text.push_str(&format!(" ({} times)", n.repeats + 1));
    }
    let id = egui::Id::unique(("notice_banner", n.id));
    banner_ui(ui, top, id, (bg, fg), &text, || {
        cmds.push(Command::DismissNotice(n.id))
    })
}

/// A banner across the window, over what is under the menu bar (it never pushes the frame
/// down): the Dismiss button first (always reachable), the text wrapped. Returns its height.
fn banner_ui(
    ui: &mut egui::Ui,
    top: f32,
    id: egui::Id,
    (bg, fg): (egui::Color32, egui::Color32),
    text: &str,
    dismiss: impl FnOnce(),
) -> f32 {
    let screen = ui.ctx().content_rect();
    let r = egui::Area::new(id)
        .order(egui::Order::Foreground)
        .fixed_pos(egui::pos2(screen.left(), top))
        .show(ui.ctx(), |ui| {
            egui::Frame::default()
                .fill(bg)
                .inner_margin(6.0)
                .show(ui, |ui| {
                    ui.set_width(screen.width() - 12.0);
                    ui.horizontal(|ui| {
                        if ui.button("Dismiss").clicked() {
                            dismiss();
                        }
                        ui.add(egui::Label::new(egui::RichText::new(text).color(fg)).wrap());
                    });
                });
        });
    r.response.rect.height()
}
