//! A click outside an open menu (a popup, a context menu, a combo box's list) closes it and does
//! nothing else. egui closes the menu on such a click but also hands the click to the widget
//! under it (a seek on the timeline, a selection on the frame); so while a menu is open, a
//! transparent layer over the window under the menu bar takes the pointer. Menus lie above it;
//! the menu bar stays outside it, so moving to a neighbouring menu still works.

use egui::{Area, Context, Id, Order, Rect, Sense};

/// Covers `rect` (the window under the menu bar) while a menu or popup is open; at the end of a
/// pass, so that the next press meets it.
pub fn guard_ui(ctx: &Context, rect: Rect) {
    if !egui::Popup::is_any_open(ctx) {
        return;
    }
    let shown = Area::new(Id::unique("popup-click-guard"))
        .order(Order::Middle)
        .fixed_pos(rect.min)
        .constrain(false)
        .interactable(true)
        .show(ctx, |ui| {
            ui.allocate_exact_size(rect.size(), Sense::click_and_drag());
        });
    // Above every window (they share the middle layer), under the menus (the foreground).
    ctx.move_to_top(shown.response.layer_id);
}
