//! With `stabilize` on: the camera motion the analysis estimated. A plot over the clip of each
//! frame's shift (x and y, px) and rotation (tenths of a degree), the frames whose motion could
//! not be estimated marked in red (a click goes to a frame), and this frame's estimate with its
//! fit for the side panel.

use super::command::Command;
use super::theme;
use trafficscope::analysis::{AnalysisStore, FrameRecord};

/// A point of frame `from`'s coordinates in those of the frame `shown` (a trajectory on a
/// shaking camera: each point was recorded where its own frame showed it; through the
/// background's coordinates, where the scene stands still, it goes to where this frame shows
/// that place). Unchanged without motions.
pub fn to_shown(
    store: &AnalysisStore,
    shown: &FrameRecord,
    from: usize,
    (x, y): (f64, f64),
) -> (f64, f64) {
    let motion = |r: Option<&FrameRecord>| r.and_then(|r| r.motion);
    match (
        motion(Some(shown)),
        motion(store.record(from)).and_then(|m| m.inverse()),
    ) {
        (Some(to), Some(back)) => {
            let (bx, by) = back.apply(x, y);
            to.apply(bx, by)
        }
        _ => (x, y),
    }
}

/// The rotation of a motion's linear part, degrees.
fn rotation_deg(m: &trafficscope::pipeline::Motion) -> f64 {
    m.m[3].atan2(m.m[0]).to_degrees()
}

/// Whether any analysed frame has a motion (the clip was stabilised).
pub fn has_motion(store: &AnalysisStore) -> bool {
    store.records.iter().any(|r| r.motion.is_some())
}

/// The motion plot, under the counts plot.
pub fn motion_plot_ui(
    store: &AnalysisStore,
    frame_count: usize,
    frame_no: usize,
    ui: &mut egui::Ui,
    cmds: &mut Vec<Command>,
) {
    let series = |f: &dyn Fn(&FrameRecord) -> Option<f64>| -> Vec<[f64; 2]> {
        store
            .records
            .iter()
            .filter_map(|r| f(r).map(|v| [(r.frame_idx + 1) as f64, v]))
            .collect()
    };
    let dx = series(&|r| r.motion.map(|m| m.shift().0));
    let dy = series(&|r| r.motion.map(|m| m.shift().1));
    let rot = series(&|r| r.motion.map(|m| 10.0 * rotation_deg(&m)));
    let unreliable = series(&|r| {
        r.motion_fit
            .filter(|f| !f.reliable)
            .and(r.motion.map(|m| m.shift().0))
    });
    let mut seek = None;
    // Laid out as the counts plot is, so that a frame is at the same x in both and on the
    // timeline's slider below them: the slider's width, no x margin, no y axis beside it (the
    // values show under the pointer).
    egui_plot::Plot::new("motion_plot")
        .height(80.0)
        .width(super::widths::slider_width(ui))
        .include_x(1.0)
        .include_x(frame_count as f64)
        .include_y(0.0)
        .set_margin_fraction(egui::Vec2::new(0.0, 0.1))
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .show_axes([true, false])
        .legend(egui_plot::Legend::default().position(egui_plot::Corner::LeftTop))
        .show(ui, |p| {
            p.line(egui_plot::Line::new("camera shift x (px)", dx).color(theme::MOTION_X));
            p.line(egui_plot::Line::new("shift y (px)", dy).color(theme::MOTION_Y));
            p.line(egui_plot::Line::new("rotation (0.1°)", rot).color(theme::MUTED));
            p.points(
                egui_plot::Points::new("unreliable", unreliable)
                    .color(theme::EVAL_FP)
                    .radius(3.0),
            );
            p.vline(egui_plot::VLine::new("current frame", frame_no as f64).color(theme::SELECTED));
            if p.response().clicked() {
                seek = p.pointer_coordinate().map(|c| c.x);
            }
        });
    if let Some(x) = seek {
        cmds.push(Command::GoTo(
            (x.round().max(1.0) as usize).min(frame_count),
        ));
    }
}

/// This frame's estimated camera motion and how well it fits (side panel).
pub fn motion_label_ui(ui: &mut egui::Ui, record: &FrameRecord) {
    let Some(m) = record.motion else { return };
    let (tx, ty) = m.shift();
    let [a, b, _, c, d, _] = m.m;
    let linear = (a - 1.0).abs() + b.abs() + c.abs() + (d - 1.0).abs() > 1e-9;
    ui.label(if linear {
        format!(
            "camera motion: shift ({tx:.2}, {ty:.2}) px, rotation {:.2}°, scale {:.4}",
            rotation_deg(&m),
            (a * d - b * c).abs().sqrt()
        )
    } else {
        format!("camera motion: shift ({tx:.2}, {ty:.2}) px")
    })
    .on_hover_text(
        "estimated by stabilize (background → frame); boxes and masks are drawn in the frame's coordinates",
    );
    if let Some(f) = record.motion_fit {
        let text = format!(
            "{} — residual {:.2} grey levels, {} of {} corners agree",
            if f.reliable { "reliable" } else { "UNRELIABLE" },
            f.residual,
            f.inliers,
            f.tracked
        );
        let label = if f.reliable {
            egui::RichText::new(text)
        } else {
            egui::RichText::new(text).color(theme::EVAL_FP)
        };
        ui.label(label).on_hover_text(
            "unreliable: too few tracked corners agree on the motion, or the aligned frame differs \
             from the background much more than usual; such a frame does not update the background model",
        );
    }
}
