//! Drawing helpers shared by every overlay: the one image ↔ screen mapping, dashed and
//! bracketed rectangles and text tags on a filled background.

use egui::{Color32, Painter, Pos2, Rect, Stroke, Vec2};
use trafficscope::geometry::BBox;

/// Image pixels → screen points and back, for the frame as the view shows it now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mapping {
    /// Where the whole image is on screen.
    pub image_rect: Rect,
    /// Screen points per image pixel.
    pub scale: f32,
    /// The image's size in pixels.
    pub size: Vec2,
}

impl Mapping {
    /// A box in image pixels, on screen.
    pub fn to_screen(self, b: &BBox) -> Rect {
        Rect::from_min_max(self.point(b.x, b.y), self.point(b.x + b.w, b.y + b.h))
    }

    /// A point in image pixels, on screen.
    pub fn point(&self, x: f64, y: f64) -> Pos2 {
        self.image_rect.min + Vec2::new(x as f32, y as f32) * self.scale
    }

    /// A screen point, in image pixels.
    pub fn to_image(self, p: Pos2) -> Pos2 {
        ((p - self.image_rect.min) / self.scale).to_pos2()
    }

    /// A point in image pixels, kept inside the image.
    pub fn clamp(&self, p: Pos2) -> Pos2 {
        Pos2::new(p.x.clamp(0.0, self.size.x), p.y.clamp(0.0, self.size.y))
    }
}

/// A rectangle outlined with dashes (predicted boxes, ground truth, interpolated boxes).
pub fn dashed_rect(painter: &Painter, r: Rect, stroke: Stroke) {
    let corners = [
        r.left_top(),
        r.right_top(),
        r.right_bottom(),
        r.left_bottom(),
        r.left_top(),
    ];
    for w in corners.windows(2) {
        painter.extend(egui::Shape::dashed_line(&[w[0], w[1]], stroke, 6.0, 4.0));
    }
}

/// A rectangle drawn as a thin outline with thick corner brackets (another tracker's results,
/// apart from the pipeline's solid boxes and the ground truth's dashed ones).
pub fn bracket_rect(painter: &Painter, r: Rect, stroke: Stroke) {
    let thin = Stroke::new(1.0, stroke.color);
    painter.rect_stroke(r, 0.0, thin, egui::StrokeKind::Middle);
    let arm = (r.width().min(r.height()) / 3.0).clamp(3.0, 14.0);
    let corners = [
        (r.left_top(), Vec2::new(1.0, 1.0)),
        (r.right_top(), Vec2::new(-1.0, 1.0)),
        (r.right_bottom(), Vec2::new(-1.0, -1.0)),
        (r.left_bottom(), Vec2::new(1.0, -1.0)),
    ];
    for (c, d) in corners {
        let pts = vec![
            c + Vec2::new(d.x * arm, 0.0),
            c,
            c + Vec2::new(0.0, d.y * arm),
        ];
        painter.add(egui::Shape::line(pts, stroke));
    }
}

/// How a text tag looks.
#[derive(Debug, Clone)]
pub struct TagStyle {
    pub font: egui::FontId,
    pub fill: Color32,
    pub text: Color32,
    pub rounding: f32,
    /// Added to the text's size; the text sits in the middle.
    pub pad: Vec2,
    /// An outline inside the tag's edge (none: `Stroke::NONE`).
    pub stroke: Stroke,
}

impl TagStyle {
    /// Black text on `fill`, padded 2 px left and right, square, no outline.
    pub fn on(fill: Color32, font: egui::FontId) -> Self {
        Self {
            font,
            fill,
            text: Color32::BLACK,
            rounding: 0.0,
            pad: Vec2::new(4.0, 0.0),
            stroke: Stroke::NONE,
        }
    }
}

/// Draws `text` on a filled background; `place` gets the tag's size and returns its top-left
/// corner. Returns the tag's rectangle.
pub fn tag(
    painter: &Painter,
    text: String,
    style: &TagStyle,
    place: impl FnOnce(Vec2) -> Pos2,
) -> Rect {
    let galley = painter.layout_no_wrap(text, style.font.clone(), style.text);
    let size = galley.size() + style.pad;
    let bg = Rect::from_min_size(place(size), size);
    painter.rect_filled(bg, style.rounding, style.fill);
    if style.stroke.width > 0.0 {
        painter.rect_stroke(bg, style.rounding, style.stroke, egui::StrokeKind::Inside);
    }
    painter.galley(bg.min + style.pad * 0.5, galley, style.text);
    bg
}

/// A tag's size in `style`.
pub fn tag_size(painter: &Painter, text: &str, style: &TagStyle) -> Vec2 {
    painter
        .layout_no_wrap(text.to_string(), style.font.clone(), style.text)
        .size()
        + style.pad
}

/// A drag on the view drawing from its press point to the pointer, in image pixels:
/// `drawing` holds the two ends while the drag lasts; returns them when it ends.
pub fn drag_ends(
    response: &egui::Response,
    m: &Mapping,
    drawing: &mut Option<(Pos2, Pos2)>,
) -> Option<(Pos2, Pos2)> {
    let primary = egui::PointerButton::Primary;
    if response.drag_started_by(primary) {
        if let Some(p) = response.ctx.input(|i| i.pointer.press_origin()) {
            let q = m.to_image(p);
            *drawing = Some((q, q));
        }
    }
    let (Some((a, _)), Some(p)) = (*drawing, response.interact_pointer_pos()) else {
        return None;
    };
    let q = m.to_image(p);
    *drawing = Some((a, q));
    if response.drag_stopped_by(primary) {
        *drawing = None;
        return Some((a, q));
    }
    None
}
