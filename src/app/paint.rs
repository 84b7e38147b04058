//! Drawing helpers shared by every overlay: the one image ↔ screen mapping, dashed rectangles
//! and text tags on a filled background.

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

/// How a text tag looks.
#[derive(Debug, Clone)]
pub struct TagStyle {
    pub font: egui::FontId,
    pub fill: Color32,
    pub text: Color32,
    pub rounding: f32,
    /// Added to the text's size; the text sits in the middle.
    pub pad: Vec2,
}

impl TagStyle {
    /// Black monospace-free text on `fill`, padded 2 px left and right.
    pub fn on(fill: Color32, font: egui::FontId) -> Self {
        Self {
            font,
            fill,
            text: Color32::BLACK,
            rounding: 0.0,
            pad: Vec2::new(4.0, 0.0),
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
    painter.galley(bg.min + style.pad * 0.5, galley, style.text);
    bg
}

/// Places the tags of one frame so that none overlaps another: each tag takes the first free
/// spot around its box (above, below, inside, to either side); a tag with no free spot is left
/// out, except the ones that must show (the selected and hovered objects'), which are placed
/// first so that the others make room for them.
#[derive(Debug)]
pub struct TagPlacer {
    bounds: Rect,
    /// The tags placed so far, with the object they name.
    pub placed: Vec<(u32, Rect)>,
}

impl TagPlacer {
    pub fn new(bounds: Rect) -> Self {
        Self {
            bounds,
            placed: Vec::new(),
        }
    }

    /// Takes `rect` for a tag drawn where it must be (bound inside its box): the tags placed
    /// after it keep clear of it.
    pub fn reserve(&mut self, id: u32, rect: Rect) {
        self.placed.push((id, rect));
    }

    /// The top-left corner for a tag of `size` naming `id` by `anchor` (its box on screen), or
    /// `None` when every spot is taken (and `force` is false).
    pub fn place(&mut self, id: u32, anchor: Rect, size: Vec2, force: bool) -> Option<Pos2> {
        let (l, t, r, b) = (anchor.left(), anchor.top(), anchor.right(), anchor.bottom());
        let spots = [
            Pos2::new(l, t - size.y),
            Pos2::new(l, b),
            Pos2::new(l, t),
            Pos2::new(r - size.x, t - size.y),
            Pos2::new(r - size.x, b),
            Pos2::new(r, t),
            Pos2::new(l - size.x, t),
        ];
        let free = |p: &Pos2| {
            let rect = Rect::from_min_size(*p, size);
            self.bounds.contains_rect(rect)
                && !self
                    .placed
                    .iter()
                    .any(|(_, q)| q.shrink(0.5).intersects(rect.shrink(0.5)))
        };
        // A tag that must show and has no free spot by its box: the nearest free place above or
        // below its first spot, stepping by its height (a leader is not drawn: it stays within
        // a few rows of its box); only then over another tag.
        let stacked = || {
            (1..=8).find_map(|k| {
                let dy = size.y * k as f32;
                [spots[0].y - dy + size.y, spots[1].y + dy - size.y]
                    .into_iter()
                    .map(|y| Pos2::new(spots[0].x, y))
                    .find(free)
            })
        };
        let spot = spots
            .iter()
            .copied()
            .find(free)
            .or_else(|| force.then(stacked).flatten())
            .or_else(|| {
                force.then(|| {
                    let p = spots[0];
                    Pos2::new(
                        p.x.clamp(
                            self.bounds.left(),
                            (self.bounds.right() - size.x).max(self.bounds.left()),
                        ),
                        p.y.clamp(
                            self.bounds.top(),
                            (self.bounds.bottom() - size.y).max(self.bounds.top()),
                        ),
                    )
                })
            })?;
        self.placed.push((id, Rect::from_min_size(spot, size)));
        Some(spot)
    }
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
