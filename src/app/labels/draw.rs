//! Label mode: the ground truth drawn over the frame.

use super::input::{handles, HANDLE};
use super::*;
use crate::app::clip::Clip;
use crate::app::paint::{dashed_rect, Mapping};
use crate::app::tags::{label_style, priority, TagLayer, LABEL_TAG};
use crate::app::theme;
use egui::{Color32, Rect, Stroke, StrokeKind, Vec2};
use trafficscope::ground_truth::{self, BoxKind, Label};

fn label_color(label: Label) -> Color32 {
    match label.class() {
        Some(c) => theme::class_color(c),
        None => theme::GROUND_TRUTH_IGNORE,
    }
}

/// Draws the ground truth of the frame in label mode: solid keyframes, dashed interpolated boxes,
/// drafts marked, the selection with its handles (kept clear of tags), and the gesture under
/// way; the labels' tags go to `tags`.
pub fn draw(
    clip: &Clip,
    st: &LabelState,
    painter: &egui::Painter,
    (m, frame): (&Mapping, usize),
    tags: &mut TagLayer,
) {
    let font = egui::FontId::monospace(12.0);
    let objs: Vec<(&ground_truth::GtObject, &ground_truth::GtBox)> =
        match (&clip.labels, &clip.ground_truth) {
            (Some(l), _) => l.editor.boxes_at(frame),
            (None, Some(g)) => g
                .objects
                .iter()
                .filter_map(|o| o.box_at(frame).map(|b| (o, b)))
                .collect(),
            _ => Vec::new(),
        };
    let gesture_id = st.gesture.and_then(|g| match g.kind {
        GestureKind::Move { id, .. } | GestureKind::Resize { id, .. } => Some(id),
        GestureKind::Draw => None,
    });
    for (o, b) in objs {
        let r = m.to_screen(&b.bbox);
        let selected = st.selected == Some(o.id);
        // Ground truth in white (ignore grey, drafts cyan), the class on its tag.
        let ignore = o.is_ignore(b);
        let tag_color = label_color(if ignore { Label::Ignore } else { o.label });
        let mut color = if ignore {
            theme::GROUND_TRUTH_IGNORE
        } else if o.draft {
            theme::DRAFT
        } else {
            theme::GROUND_TRUTH
        };
        if selected {
            color = theme::SELECTED;
        }
        let width = if selected { 2.5 } else { 1.8 };
        match b.kind {
            BoxKind::Keyframe => {
                painter.rect_stroke(r, 0.0, Stroke::new(width, color), StrokeKind::Middle);
            }
            BoxKind::Interpolated => {
                dashed_rect(painter, r, Stroke::new(width, color.gamma_multiply(0.8)));
            }
        }
        if o.draft {
            painter.rect_filled(r, 0.0, theme::DRAFT.gamma_multiply(0.15));
        }
        // A label's tag: `G<id>`, dark, outlined in its box's colour (written in the class's
        // while it is plain ground truth), unlike the pipeline's filled tags.
        let mut text = format!("G{} {}", o.id, o.label.name());
        if b.kind == BoxKind::Interpolated {
            text.push_str(" interp.");
        }
        if o.draft {
            text.push_str(" draft");
        }
        let text_color = if color == theme::GROUND_TRUTH {
            tag_color
        } else {
            color
        };
        let rank = if selected {
            priority::SELECTED
        } else {
            priority::FOREGROUND
        };
        let text = (text, format!("G{}", o.id));
        let handled = selected && gesture_id.is_none_or(|g| g == o.id);
        // The selected box's tag goes just outside its handles (which no tag may cover: every
        // spot touching a narrow box would, and its tag was always left out).
        let anchor = if handled {
            r.expand(HANDLE / 2.0 + 2.0)
        } else {
            r
        };
        tags.push_at(
            LABEL_TAG,
            anchor,
            text,
            label_style(color, text_color, &font),
            rank,
        );
        if handled {
            for (h, _) in handles(r) {
                tags.keep_clear(Rect::from_center_size(h, Vec2::splat(HANDLE + 2.0)));
                painter.rect_filled(
                    Rect::from_center_size(h, Vec2::splat(HANDLE)),
                    1.0,
                    theme::SELECTED,
                );
                painter.rect_stroke(
                    Rect::from_center_size(h, Vec2::splat(HANDLE)),
                    1.0,
                    Stroke::new(1.0, Color32::BLACK),
                    StrokeKind::Middle,
                );
            }
        }
    }
    if let Some(g) = st.gesture.filter(|g| g.kind == GestureKind::Draw) {
        let r = m.to_screen(&g.current);
        painter.rect_stroke(
            r,
            0.0,
            Stroke::new(2.0, theme::SELECTED),
            StrokeKind::Middle,
        );
    }
}
