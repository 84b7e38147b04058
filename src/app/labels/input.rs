//! Label mode: pointer gestures on the frame (draw, select, move, resize).

use super::*;
use crate::app::clip::Clip;
use crate::app::command::Command;
use crate::app::paint::Mapping;
use egui::{Pos2, Rect};
use trafficscope::geometry::BBox;

pub(super) fn handles(r: Rect) -> [(Pos2, [bool; 4]); 8] {
    let (l, t, rr, b) = (r.left(), r.top(), r.right(), r.bottom());
    let (cx, cy) = (r.center().x, r.center().y);
    [
        (Pos2::new(l, t), [true, true, false, false]),
        (Pos2::new(cx, t), [false, true, false, false]),
        (Pos2::new(rr, t), [false, true, true, false]),
        (Pos2::new(rr, cy), [false, false, true, false]),
        (Pos2::new(rr, b), [false, false, true, true]),
        (Pos2::new(cx, b), [false, false, false, true]),
        (Pos2::new(l, b), [true, false, false, true]),
        (Pos2::new(l, cy), [true, false, false, false]),
    ]
}

fn rect_box(a: Pos2, b: Pos2) -> BBox {
    let (x0, x1) = (a.x.min(b.x), a.x.max(b.x));
    let (y0, y1) = (a.y.min(b.y), a.y.max(b.y));
    BBox::new(x0 as f64, y0 as f64, (x1 - x0) as f64, (y1 - y0) as f64)
}

pub(super) const HANDLE: f32 = 7.0;
/// The smallest new box drawn, in screen points (either side).
const MIN_DRAWN: f32 = 10.0;

/// Pointer input on the view in label mode: draw, select, move, resize, join. Pushes commands.
pub fn view_input(
    clip: &Clip,
    st: &mut LabelState,
    response: &egui::Response,
    m: &Mapping,
    cmds: &mut Vec<Command>,
) {
    let frame = clip.time.frame_idx + 1;
    let shift = response.ctx.input(|i| i.modifiers.shift);
    let boxes = boxes_at(clip, frame);
    let under = |p: Pos2| box_under(&boxes, m.to_image(p));
    let primary = egui::PointerButton::Primary;
    if response.drag_started_by(primary) {
        if let Some(p) = response.interact_pointer_pos() {
            // Where the press was, not where the drag was recognised.
            let p = response
                .ctx
                .input(|i| i.pointer.press_origin())
                .unwrap_or(p);
            start_gesture(st, &boxes, m, p, shift);
        }
    }
    if let (Some(g), Some(p)) = (st.gesture.as_mut(), response.interact_pointer_pos()) {
        if response.dragged_by(primary) || response.drag_stopped_by(primary) {
            let new = gesture_box(g, m, m.clamp(m.to_image(p)));
            let changed = new != g.current;
            g.current = new;
            let big = new.w >= 2.0 && new.h >= 2.0;
            match g.kind {
                GestureKind::Move { id, .. } | GestureKind::Resize { id, .. } => {
                    if changed && big {
                        cmds.push(Command::Label(LabelCmd::SetBox {
                            id,
                            frame,
                            bbox: new,
                            coalesce: Some(g.key),
                        }));
                    }
                }
                GestureKind::Draw => {
                    // A new box smaller than this on screen is a slip, not a box.
                    let drawn =
                        new.w as f32 * m.scale >= MIN_DRAWN && new.h as f32 * m.scale >= MIN_DRAWN;
                    if response.drag_stopped_by(primary) && big && drawn {
                        match (g.for_selected, st.selected) {
                            (true, Some(id)) => cmds.push(Command::Label(LabelCmd::SetBox {
                                id,
                                frame,
                                bbox: new,
                                coalesce: None,
                            })),
                            _ => cmds.push(Command::Label(LabelCmd::Draw { frame, bbox: new })),
                        }
                    }
                }
            }
        }
    }
    if response.drag_stopped_by(primary) {
        st.gesture = None;
    }
    if response.clicked_by(primary) {
        let hit = response.interact_pointer_pos().and_then(under);
        match (hit, st.selected, shift) {
            (Some(other), Some(keep), true) if other != keep => {
                cmds.push(Command::Label(LabelCmd::Join(other)))
            }
            _ => cmds.push(Command::Label(LabelCmd::Select(hit))),
        }
    }
}

/// The ground-truth boxes of `frame` (1-based): the labels', else the loaded ground truth's.
fn boxes_at(clip: &Clip, frame: usize) -> Vec<(u32, BBox)> {
    clip.labels
        .as_ref()
        .map(|l| {
            l.editor
                .boxes_at(frame)
                .iter()
                .map(|(o, b)| (o.id, b.bbox))
                .collect()
        })
        .or_else(|| {
            clip.ground_truth.as_ref().map(|g| {
                g.objects
                    .iter()
                    .filter_map(|o| o.box_at(frame).map(|b| (o.id, b.bbox)))
                    .collect()
            })
        })
        .unwrap_or_default()
}

/// The object whose box holds image point `q` (the smallest such box).
fn box_under(boxes: &[(u32, BBox)], q: Pos2) -> Option<u32> {
    boxes
        .iter()
        .filter(|(_, b)| {
            (q.x as f64) >= b.x
                && (q.x as f64) <= b.x + b.w
                && (q.y as f64) >= b.y
                && (q.y as f64) <= b.y + b.h
        })
        .min_by(|a, b| a.1.area().total_cmp(&b.1.area()))
        .map(|(id, _)| *id)
}

/// A press at screen point `p` starts a gesture: a handle of the selected box resizes it, a
/// box moves (unless Shift), anywhere else draws.
fn start_gesture(st: &mut LabelState, boxes: &[(u32, BBox)], m: &Mapping, p: Pos2, shift: bool) {
    st.gesture_seq += 1;
    let key = st.gesture_seq;
    let sel_box = st
        .selected
        .and_then(|id| boxes.iter().find(|(i, _)| *i == id).copied());
    let handle = sel_box.and_then(|(id, b)| {
        // The nearest handle, with some slack: a near miss resizes rather than drawing a
        // tiny new box.
        handles(m.to_screen(&b))
            .into_iter()
            .filter(|(h, _)| h.distance(p) <= 2.0 * HANDLE)
            .min_by(|a, b| a.0.distance(p).total_cmp(&b.0.distance(p)))
            .map(|(_, edges)| (id, b, edges))
    });
    let start = m.clamp(m.to_image(p));
    let kind = if let Some((id, orig, edges)) = handle {
        GestureKind::Resize { id, orig, edges }
    } else if let (Some(id), false) = (box_under(boxes, m.to_image(p)), shift) {
        let orig = boxes
            .iter()
            .find(|(i, _)| *i == id)
            .map(|(_, b)| *b)
            .unwrap_or(BBox::new(0.0, 0.0, 1.0, 1.0));
        GestureKind::Move { id, orig }
    } else {
        GestureKind::Draw
    };
    let current = match kind {
        GestureKind::Move { orig, .. } | GestureKind::Resize { orig, .. } => orig,
        GestureKind::Draw => BBox::new(start.x as f64, start.y as f64, 0.0, 0.0),
    };
    if let GestureKind::Move { id, .. } | GestureKind::Resize { id, .. } = kind {
        st.selected = Some(id);
    }
    st.gesture = Some(Gesture {
        kind,
        start,
        current,
        key,
        for_selected: shift && st.selected.is_some(),
    });
}

/// The box a gesture gives with the pointer at image point `q`.
fn gesture_box(g: &Gesture, m: &Mapping, q: Pos2) -> BBox {
    match g.kind {
        GestureKind::Draw => rect_box(g.start, q),
        GestureKind::Move { orig, .. } => {
            let d = q - g.start;
            let x = (orig.x + d.x as f64).clamp(0.0, (m.size.x as f64 - orig.w).max(0.0));
            let y = (orig.y + d.y as f64).clamp(0.0, (m.size.y as f64 - orig.h).max(0.0));
            BBox::new(x, y, orig.w, orig.h)
        }
        GestureKind::Resize { orig, edges, .. } => {
            let mut l = orig.x as f32;
            let mut t = orig.y as f32;
            let mut r = (orig.x + orig.w) as f32;
            let mut b = (orig.y + orig.h) as f32;
            if edges[0] {
                l = q.x;
            }
            if edges[1] {
                t = q.y;
            }
            if edges[2] {
                r = q.x;
            }
            if edges[3] {
                b = q.y;
            }
            rect_box(Pos2::new(l, t), Pos2::new(r, b))
        }
    }
}
