//! All colours and strokes of the app in one place.

use egui::Color32;
use trafficscope::class::Class;

/// Box and path colour of a detected class.
pub fn class_color(class: Class) -> Color32 {
    match class {
        Class::Car => Color32::from_rgb(255, 170, 40),
        Class::Bike => Color32::from_rgb(80, 220, 120),
        Class::Pedestrian => Color32::from_rgb(90, 170, 255),
    }
}

/// Merged objects (groups).
pub const GROUP: Color32 = Color32::from_rgb(230, 90, 230);
/// Ground-truth boxes (drawn dashed).
pub const GROUND_TRUTH: Color32 = Color32::from_rgb(255, 255, 255);
/// Ground-truth ignore regions.
pub const GROUND_TRUTH_IGNORE: Color32 = Color32::from_rgb(150, 150, 150);
/// Kalman predictions and their search windows.
pub const PREDICTION: Color32 = Color32::from_rgb(255, 60, 60);
/// The foreground mask tint.
pub const MASK: Color32 = Color32::from_rgb(255, 40, 200);
/// Selection and hover highlights.
pub const SELECTED: Color32 = Color32::from_rgb(255, 255, 0);
pub const HOVERED: Color32 = Color32::from_rgb(255, 255, 180);
/// Error banner.
pub const ERROR_BG: Color32 = Color32::from_rgb(120, 20, 20);
