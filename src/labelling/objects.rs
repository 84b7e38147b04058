//! The ground-truth objects as a reviewer lists them (class, span, keyframes, draft state) and
//! the frames the keyframe navigation goes to.

use crate::ground_truth::{GtObject, Label};

/// One object of the list.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectRow {
    pub id: u32,
    pub label: Label,
    /// First and last frame with a box (1-based).
    pub first: usize,
    pub last: usize,
    pub boxes: usize,
    pub keyframes: usize,
    pub draft: bool,
}

/// Every object with at least one box, in order of first frame then id.
pub fn object_rows<'a>(objects: impl Iterator<Item = &'a GtObject>) -> Vec<ObjectRow> {
    let mut rows: Vec<ObjectRow> = objects
        .filter_map(|o| {
            Some(ObjectRow {
                id: o.id,
                label: o.label,
                first: o.boxes.first()?.frame,
                last: o.boxes.last()?.frame,
                boxes: o.boxes.len(),
                keyframes: o.keyframe_frames().count(),
                draft: o.draft,
            })
        })
        .collect();
    rows.sort_by_key(|r| (r.first, r.id));
    rows
}

/// Where keyframe navigation goes from a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Jump {
    PreviousKeyframe,
    NextKeyframe,
    /// The object's first box.
    Start,
    /// The object's last box.
    End,
}

/// The 1-based frame `jump` goes to from `frame` for object `o`: the nearest keyframe strictly
/// before / after it, or its first / last box; `None` when there is none.
pub fn jump_target(o: &GtObject, frame: usize, jump: Jump) -> Option<usize> {
    let mut keys = o.keyframe_frames();
    match jump {
        Jump::PreviousKeyframe => keys.rev().find(|&f| f < frame),
        Jump::NextKeyframe => keys.find(|&f| f > frame),
        Jump::Start => o.boxes.first().map(|b| b.frame),
        Jump::End => o.boxes.last().map(|b| b.frame),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::BBox;
    use crate::ground_truth::GtBox;

    #[test]
    fn rows_and_keyframe_jumps() {
        let mut a = GtObject::new(7, Label::Car);
        for f in [10, 20, 30] {
            a.boxes
                .push(GtBox::keyframe(f, BBox::new(0.0, 0.0, 5.0, 5.0)));
        }
        a.fill_interpolated();
        a.draft = true;
        let mut b = GtObject::new(2, Label::Pedestrian);
        b.boxes
            .push(GtBox::keyframe(40, BBox::new(0.0, 0.0, 5.0, 5.0)));
        let empty = GtObject::new(9, Label::Bike);
        let rows = object_rows([&b, &a, &empty].into_iter());
        assert_eq!(rows.len(), 2, "an object without boxes is not listed");
        assert_eq!(
            rows[0],
            ObjectRow {
                id: 7,
                label: Label::Car,
                first: 10,
                last: 30,
                boxes: 21,
                keyframes: 3,
                draft: true
            }
        );
        assert_eq!(rows[1].id, 2);
        use Jump::*;
        assert_eq!(jump_target(&a, 15, PreviousKeyframe), Some(10));
        assert_eq!(jump_target(&a, 20, PreviousKeyframe), Some(10));
        assert_eq!(jump_target(&a, 10, PreviousKeyframe), None);
        assert_eq!(jump_target(&a, 20, NextKeyframe), Some(30));
        assert_eq!(jump_target(&a, 30, NextKeyframe), None);
        assert_eq!(jump_target(&a, 1, NextKeyframe), Some(10));
        assert_eq!(jump_target(&a, 15, Start), Some(10));
        assert_eq!(jump_target(&a, 15, End), Some(30));
        assert_eq!(jump_target(&empty, 15, End), None);
    }
}
