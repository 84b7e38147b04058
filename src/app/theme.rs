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

/// Another tracker's results (File → Open results…).
pub const FOREIGN: Color32 = Color32::from_rgb(255, 80, 200);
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
/// Ground truth promoted from the pipeline and not yet checked.
pub const DRAFT: Color32 = Color32::from_rgb(80, 230, 255);
/// Evaluation highlights: false positive, missed object, wrong class, id switch.
pub const EVAL_FP: Color32 = Color32::from_rgb(255, 50, 50);
pub const EVAL_MISS: Color32 = Color32::from_rgb(255, 140, 0);
pub const EVAL_CLASS: Color32 = Color32::from_rgb(200, 80, 255);
pub const EVAL_IDSW: Color32 = Color32::from_rgb(40, 210, 110);
/// Counting lines.
pub const LINE: Color32 = Color32::from_rgb(255, 235, 120);
/// Regions of interest: included, excluded.
pub const REGION_INCLUDE: Color32 = Color32::from_rgb(120, 255, 160);
pub const REGION_EXCLUDE: Color32 = Color32::from_rgb(255, 90, 90);
/// Error banner.
pub const ERROR_BG: Color32 = Color32::from_rgb(120, 20, 20);
/// The background of a warning's banner.
pub const WARNING_BG: Color32 = Color32::from_rgb(110, 75, 0);
/// Behind the frame view.
pub const VIEW_BG: Color32 = Color32::from_gray(24);
/// Behind the status text over the frame.
pub const STATUS_BG: Color32 = Color32::from_black_alpha(160);
/// Placeholder text ("Loading…").
pub const MUTED: Color32 = Color32::GRAY;
/// The camera motion plot: shift x and y.
pub const MOTION_X: Color32 = Color32::from_rgb(90, 170, 255);
pub const MOTION_Y: Color32 = Color32::from_rgb(255, 170, 60);
/// The paper's value marked beside a parameter.
pub const PAPER_VALUE: Color32 = Color32::from_rgb(120, 200, 120);
/// A value the clip's scene changed for the run (`adapt_to_scene`), beside its slider.
pub const SCENE_VALUE: Color32 = Color32::from_rgb(230, 180, 90);
/// Text of an error shown in a panel.
pub const ERROR_TEXT: Color32 = Color32::LIGHT_RED;
/// Text on the error banner.
pub const ERROR_FG: Color32 = Color32::WHITE;
/// Behind the evaluation-window strip under the timeline.
pub const STRIP_BG: Color32 = Color32::from_gray(45);

/// The app's fonts: egui's own, the proportional text falling back on its monospace font
/// (Hack) for the glyphs Ubuntu Light lacks — the arrows (→ ⇒ ←) of the parameters' help, the
/// label maps and the motion plot were drawn as empty boxes.
pub fn fonts() -> egui::FontDefinitions {
    let mut f = egui::FontDefinitions::default();
    let mono = f
        .families
        .get(&egui::FontFamily::Monospace)
        .and_then(|m| m.first())
        .cloned();
    if let (Some(mono), Some(p)) = (mono, f.families.get_mut(&egui::FontFamily::Proportional)) {
        if !p.contains(&mono) {
            p.push(mono);
        }
    }
    f
}
