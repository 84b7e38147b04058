//! Keyframes and linear interpolation between them, on one ground-truth object.

use crate::geometry::BBox;
use crate::ground_truth::{BoxKind, GtBox, GtObject};

/// Turns the boxes of `o` into few keyframes with interpolation between them: in each run of
/// consecutive frames the first and the last box stay keyframes, and a box in between is kept as
/// a keyframe (recursively, where interpolation is worst first) only when interpolating from the
/// keyframes on either side would give a box with IoU below `min_iou` with it. The other boxes
/// are replaced by the interpolated ones (marked so).
pub fn simplify_keyframes(o: &mut GtObject, min_iou: f64) {
    fn lerp_box(a: &GtBox, b: &GtBox, f: usize) -> BBox {
        let t = (f - a.frame) as f64 / (b.frame - a.frame) as f64;
        let l = |p: f64, q: f64| p + (q - p) * t;
        BBox::new(
            l(a.bbox.x, b.bbox.x),
            l(a.bbox.y, b.bbox.y),
            l(a.bbox.w, b.bbox.w),
            l(a.bbox.h, b.bbox.h),
        )
    }
    fn keep(boxes: &[GtBox], lo: usize, hi: usize, min_iou: f64, kept: &mut Vec<bool>) {
        if hi <= lo + 1 {
            return;
        }
        let worst = (lo + 1..hi)
            .map(|i| {
                (
                    i,
                    lerp_box(&boxes[lo], &boxes[hi], boxes[i].frame).iou(&boxes[i].bbox),
                )
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, iou)) = worst {
            if iou < min_iou {
                kept[i] = true;
                keep(boxes, lo, i, min_iou, kept);
                keep(boxes, i, hi, min_iou, kept);
            }
        }
    }
    let n = o.boxes.len();
    let mut kept = vec![false; n];
    let mut start = 0;
    for i in 0..n {
        let run_ends = i + 1 == n || o.boxes[i + 1].frame != o.boxes[i].frame + 1;
        if run_ends {
            kept[start] = true;
            kept[i] = true;
            keep(&o.boxes, start, i, min_iou, &mut kept);
            start = i + 1;
        }
    }
    let orig = o.boxes.clone();
    let mut prev_key = 0;
    for i in 0..n {
        if kept[i] {
            prev_key = i;
            o.boxes[i].kind = BoxKind::Keyframe;
            continue;
        }
        if let Some(next_key) = (i + 1..n).find(|&j| kept[j]) {
            o.boxes[i].bbox = lerp_box(&orig[prev_key], &orig[next_key], orig[i].frame);
            o.boxes[i].kind = BoxKind::Interpolated;
        }
    }
}

/// Puts a keyframe box in `frame`, replacing what was there.
pub(super) fn put_keyframe(o: &mut GtObject, frame: usize, bbox: BBox) {
    match o.boxes.binary_search_by_key(&frame, |b| b.frame) {
        Ok(i) => {
            o.boxes[i].bbox = bbox;
            o.boxes[i].kind = BoxKind::Keyframe;
        }
        Err(i) => o.boxes.insert(i, GtBox::keyframe(frame, bbox)),
    }
}

/// Recomputes the interpolated runs on either side of the keyframe in `frame`.
pub(super) fn reinterpolate_around(o: &mut GtObject, frame: usize) {
    let keys: Vec<usize> = o.keyframe_frames().collect();
    let Ok(k) = keys.binary_search(&frame) else {
        return;
    };
    let mut segments = Vec::new();
    if k > 0 {
        segments.push((keys[k - 1], frame));
    }
    if k + 1 < keys.len() {
        segments.push((frame, keys[k + 1]));
    }
    for (a, b) in segments {
        // (estimates between have been moved by the correction: they keep their shape)
        if o.boxes
            .iter()
            .any(|x| x.frame > a && x.frame < b && x.kind == BoxKind::Interpolated && !x.estimate)
        {
            fill_segment(o, a, b);
        }
    }
}

/// Fills every frame strictly between keyframes `a` and `b` with interpolated boxes.
pub(super) fn fill_segment(o: &mut GtObject, a: usize, b: usize) {
    let (Some(ka), Some(kb)) = (o.box_at(a).copied(), o.box_at(b).copied()) else {
        return;
    };
    o.boxes.retain(|x| x.frame <= a || x.frame >= b);
    let gap = (b - a) as f64;
    let at = o.boxes.partition_point(|x| x.frame <= a);
    let new: Vec<GtBox> = (a + 1..b)
        .map(|f| {
            let t = (f - a) as f64 / gap;
            let lerp = |p: f64, q: f64| p + (q - p) * t;
            GtBox {
                frame: f,
                bbox: BBox::new(
                    lerp(ka.bbox.x, kb.bbox.x),
                    lerp(ka.bbox.y, kb.bbox.y),
                    lerp(ka.bbox.w, kb.bbox.w),
                    lerp(ka.bbox.h, kb.bbox.h),
                ),
                kind: BoxKind::Interpolated,
                // Between a draft's estimates (or one of them and a checked box) they are
                // estimates too.
                estimate: ka.estimate || kb.estimate,
                ..ka
            }
        })
        .collect();
    o.boxes.splice(at..at, new);
}

/// How far in time (frames) a correction of a draft spreads by default: its weight at `d`
/// frames from the correction is `exp(-d / SPREAD_FRAMES)` (times the linear fall to the
/// nearest checked box).
pub const SPREAD_FRAMES: f64 = 10.0;

/// Moves the estimates of `o` (boxes with [`GtBox::estimate`]) by the correction of its box in
/// `frame` from `before` to `after`: the centre shifted and the size scaled as that box's were,
/// times a weight that is 1 at `frame`, falls linearly to 0 at the nearest checked keyframe on
/// either side (so the boxes checked stay, and corrections re-fit the draft between them), and
/// fades as `exp(-d / fade)` at `d` frames. The box in `frame` becomes checked.
pub(super) fn spread_correction(
    o: &mut GtObject,
    frame: usize,
    (before, after): (&BBox, &BBox),
    fade: f64,
) {
    let checked = |b: &GtBox| b.kind == BoxKind::Keyframe && !b.estimate && b.frame != frame;
    let prev = o
        .boxes
        .iter()
        .filter(|b| b.frame < frame && checked(b))
        .map(|b| b.frame)
        .max();
    let next = o
        .boxes
        .iter()
        .filter(|b| b.frame > frame && checked(b))
        .map(|b| b.frame)
        .min();
    let (c0, c1) = (before.center(), after.center());
    let (dx, dy) = (c1.0 - c0.0, c1.1 - c0.1);
    let (sw, sh) = ((after.w / before.w).ln(), (after.h / before.h).ln());
    if ![dx, dy, sw, sh].iter().all(|v| v.is_finite()) {
        return;
    }
    for b in o.boxes.iter_mut() {
        if b.frame == frame {
            b.estimate = false;
            continue;
        }
        if !b.estimate {
            continue;
        }
        let anchor = if b.frame < frame { prev } else { next };
        let d = b.frame.abs_diff(frame) as f64;
        let linear = match anchor {
            Some(a) if (b.frame < frame && b.frame <= a) || (b.frame > frame && b.frame >= a) => {
                0.0
            }
            Some(a) => 1.0 - d / a.abs_diff(frame) as f64,
            None => 1.0,
        };
        let weight = if fade > 0.0 {
            linear * (-d / fade).exp()
        } else {
            0.0
        };
        if weight <= 0.0 {
            continue;
        }
        let (cx, cy) = b.bbox.center();
        let w = b.bbox.w * (weight * sw).exp();
        let h = b.bbox.h * (weight * sh).exp();
        b.bbox = BBox::new(cx + weight * dx - w / 2.0, cy + weight * dy - h / 2.0, w, h);
    }
}

/// Makes `o` a straight line from its first to its last box (both keyframes, every frame
/// between interpolated). Returns the number of boxes between.
pub(super) fn straighten_object(o: &mut GtObject) -> usize {
    let (Some(a), Some(b)) = (o.boxes.first().copied(), o.boxes.last().copied()) else {
        return 0;
    };
    if b.frame <= a.frame + 1 {
        return 0;
    }
    for i in [0, o.boxes.len() - 1] {
        o.boxes[i].kind = BoxKind::Keyframe;
    }
    fill_segment(o, a.frame, b.frame);
    b.frame - a.frame - 1
}
