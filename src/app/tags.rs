//! The frame's tags: every overlay hands its tags to one [`TagLayer`], which places them all at
//! once ([`tag_layout::layout`]: by its own box, touching it, none over another) and paints
//! them over the frame. Each source has a look of its own, in its box's colour: the pipeline's
//! tracks filled (`12 car`), ground truth and labels dark with an outline (`G7 car`), another
//! tracker's results a pill (`R4 car`), the evaluation's errors filled in the error's colour
//! (`FP: R4`).

use super::paint::{tag, tag_size, TagStyle};
use super::tag_layout::{self, TagRequest};
use super::theme;
use egui::{Color32, Painter, Pos2, Rect, Stroke, Vec2};

/// What a tag names in the record of the tags drawn (`Clip::tags_drawn`), beside the
/// pipeline's objects (their ids).
pub const GROUND_TRUTH_TAG: u32 = u32::MAX;
pub const RESULT_TAG: u32 = u32::MAX - 1;
pub const OUTLINE_TAG: u32 = u32::MAX - 2;
pub const LABEL_TAG: u32 = u32::MAX - 3;
pub const MEMBER_TAG: u32 = u32::MAX - 4;
pub const PREVIEW_TAG: u32 = u32::MAX - 5;

/// The order tags are placed in (higher first; the tags of the boxes under the pointer before
/// all of them).
pub mod priority {
    /// The selected (or hovered) object's.
    pub const SELECTED: u8 = 6;
    /// The evaluation's errors.
    pub const OUTLINE: u8 = 5;
    /// Labels in label mode, and another tracker's results.
    pub const FOREGROUND: u8 = 4;
    /// The pipeline's objects, ground truth, previews.
    pub const OBJECT: u8 = 3;
    /// Objects hidden inside a group.
    pub const MEMBER: u8 = 2;
    /// The pipeline's objects dimmed under labels or results.
    pub const DIMMED: u8 = 1;
}

struct Item {
    id: u32,
    anchor: Rect,
    full: String,
    short: String,
    style: TagStyle,
    priority: u8,
}

/// The tags of one frame, collected while the overlays draw, placed and painted at the end.
#[derive(Default)]
pub struct TagLayer {
    items: Vec<Item>,
    taken: Vec<Rect>,
}

/// What [`TagLayer::finish`] drew.
#[derive(Debug, Default)]
pub struct Drawn {
    /// Each tag painted: what it names and its rectangle.
    pub placed: Vec<(u32, Rect)>,
    /// Tags left out for want of room.
    pub hidden: usize,
}

impl TagLayer {
    /// A tag reading `full` (or `short`, its id, where the whole does not fit) for the box
    /// `anchor` on screen.
    pub fn push(&mut self, id: u32, anchor: Rect, text: (String, String), style: TagStyle) {
        self.push_at(id, anchor, text, style, priority::OBJECT);
    }

    /// [`push`](Self::push) with a priority of its own.
    pub fn push_at(
        &mut self,
        id: u32,
        anchor: Rect,
        (full, short): (String, String),
        style: TagStyle,
        priority: u8,
    ) {
        self.items.push(Item {
            id,
            anchor,
            full,
            short,
            style,
            priority,
        });
    }

    /// A rectangle no tag may cover (the status, a selected label's handles).
    pub fn keep_clear(&mut self, rect: Rect) {
        self.taken.push(rect);
    }

    /// Places every tag inside `bounds` and paints the placed ones; the tags of the boxes under
    /// `pointer` go first.
    pub fn finish(mut self, painter: &Painter, bounds: Rect, pointer: Option<Pos2>) -> Drawn {
        // A box out of the view (zoomed in, panned) has no tag to place: it is not one left
        // out for want of room ("5 tags hidden: point at a box" with one box in sight).
        self.items.retain(|it| it.anchor.intersects(bounds));
        let requests: Vec<TagRequest> = self
            .items
            .iter()
            .map(|it| TagRequest {
                anchor: it.anchor,
                full: tag_size(painter, &it.full, &it.style),
                short: tag_size(painter, &it.short, &it.style),
                priority: it.priority,
            })
            .collect();
        let spots = tag_layout::layout(&requests, bounds, &self.taken, pointer);
        let mut drawn = Drawn::default();
        for (it, spot) in self.items.into_iter().zip(spots) {
            let Some(p) = spot else {
                drawn.hidden += 1;
                continue;
            };
            let text = if p.short { it.short } else { it.full };
            let rect = tag(painter, text, &it.style, |_| p.rect.min);
            drawn.placed.push((it.id, rect));
        }
        drawn
    }
}

/// A pipeline track's tag: filled with its box's colour, black text, square.
pub fn track_style(color: Color32, font: &egui::FontId) -> TagStyle {
    TagStyle::on(color, font.clone())
}

/// A ground-truth object's or a label's tag: dark, outlined in its box's colour (`edge`),
/// written in `text`.
pub fn label_style(edge: Color32, text: Color32, font: &egui::FontId) -> TagStyle {
    TagStyle {
        text,
        stroke: Stroke::new(1.0, edge),
        rounding: 2.0,
        ..TagStyle::on(Color32::from_black_alpha(200), font.clone())
    }
}

/// Another tracker's result's tag: a pill in the results' colour, white text.
pub fn result_style(font: &egui::FontId) -> TagStyle {
    TagStyle {
        text: Color32::WHITE,
        rounding: 7.0,
        pad: Vec2::new(8.0, 0.0),
        ..TagStyle::on(theme::FOREIGN, font.clone())
    }
}

/// An evaluation outline's tag: filled with the error's colour.
pub fn outline_style(color: Color32) -> TagStyle {
    TagStyle {
        rounding: 2.0,
        ..TagStyle::on(color, egui::FontId::proportional(13.0))
    }
}
