//! Widths that several panels share, so that what they draw lines up.

/// The width of the timeline's frame slider, and of the plots above it (the counts plot and
/// the camera-motion plot), so that a frame has the same x in all three.
pub fn slider_width(ui: &egui::Ui) -> f32 {
    (ui.available_width() - 140.0).max(100.0)
}
