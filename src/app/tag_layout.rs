//! Where the frame's tags go: each by its own box and touching it, none over another. Pure:
//! screen rectangles in, screen rectangles out (the drawing is in `tags.rs`).
//!
//! A greedy layout: the tags are taken in order — those whose box is under the pointer first
//! (the innermost box first), then by priority (the selection, the evaluation's errors, …), then the smaller box first (it
//! has the fewer spots) — and each takes the first free spot of its box: above it, below it,
//! beside it, inside it, preferring a spot clear of its neighbours' boxes, where it would read
//! as theirs. A tag with no free spot is shortened to its id; one
//! with no room even so is left out (counted, and shown when the pointer is on its box).

use egui::{Pos2, Rect, Vec2};

/// One tag to place.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TagRequest {
    /// The box the tag names, on screen.
    pub anchor: Rect,
    /// The whole tag's size.
    pub full: Vec2,
    /// The short tag's (its id only); the same as `full` when it has no shorter form.
    pub short: Vec2,
    /// Higher is placed first.
    pub priority: u8,
}

/// Where a tag went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placed {
    pub rect: Rect,
    /// Shortened to its id (no room for the whole tag).
    pub short: bool,
}

/// Below this overlap two boxes are neighbours, not the same object seen twice (a track and
/// the result or label on the same car): a tag over a neighbour's box would read as its.
const SAME_OBJECT_IOU: f32 = 0.3;

/// The space kept between two tags side by side, so that two never read as one.
const GAP: f32 = 1.0;

/// Where each request's tag goes, in the order of `requests` (`None`: left out). `bounds`: where
/// tags may go (the view); `taken`: rectangles no tag may cover (the status, handles);
/// `pointer`: the tags of the boxes under it are placed first.
pub fn layout(
    requests: &[TagRequest],
    bounds: Rect,
    taken: &[Rect],
    pointer: Option<Pos2>,
) -> Vec<Option<Placed>> {
    let under = |r: &TagRequest| pointer.is_some_and(|p| r.anchor.contains(p));
    let mut order: Vec<usize> = (0..requests.len()).collect();
    // Under the pointer, the innermost box first (the one pointed at), whatever its priority.
    order.sort_by(|&a, &b| {
        let (ra, rb) = (&requests[a], &requests[b]);
        let area = ra.anchor.area().total_cmp(&rb.anchor.area());
        let (ua, ub) = (under(ra), under(rb));
        ub.cmp(&ua)
            .then(if ua && ub {
                area
            } else {
                std::cmp::Ordering::Equal
            })
            .then(rb.priority.cmp(&ra.priority))
            .then(area)
            .then(a.cmp(&b))
    });
    let mut placed: Vec<Rect> = taken.to_vec();
    let mut out = vec![None; requests.len()];
    for i in order {
        let r = &requests[i];
        let neighbours: Vec<Rect> = requests
            .iter()
            .enumerate()
            .filter(|&(j, q)| j != i && iou(q.anchor, r.anchor) < SAME_OBJECT_IOU)
            .map(|(_, q)| q.anchor.shrink(1.0))
            .collect();
        let free = |rect: &Rect, clear: bool| {
            bounds.contains_rect(*rect)
                && !placed.iter().any(|q| clash(*rect, *q))
                && !(clear && neighbours.iter().any(|q| overlaps(*rect, *q)))
        };
        // The whole tag clear of the neighbours, the short one clear of them, then either over
        // a neighbour's box; the whole tag first wherever it fits for a box pointed at.
        let (full, short) = ((r.full, false), (r.short, true));
        let tries = if under(r) {
            [(full, true), (full, false), (short, true), (short, false)]
        } else {
            [(full, true), (short, true), (full, false), (short, false)]
        };
        let spot = tries.into_iter().find_map(|((size, short), clear)| {
            spots(r.anchor, size, bounds)
                .into_iter()
                .find(|s| free(s, clear))
                .map(|rect| Placed { rect, short })
        });
        if let Some(p) = spot {
            placed.push(p.rect);
            out[i] = Some(p);
        }
    }
    out
}

/// The spots of a tag of `size` by `anchor`, each touching it: above and below it (left-, then
/// right-aligned), beside it, then inside it where the tag is no taller than the box.
/// Moved into `bounds` where the tag still touches its box (sideways, then, for a box the
/// view's edge cuts, up or down).
pub fn spots(anchor: Rect, size: Vec2, bounds: Rect) -> Vec<Rect> {
    let (l, t, r, b) = (anchor.left(), anchor.top(), anchor.right(), anchor.bottom());
    let mut corners = vec![
        Pos2::new(l, t - size.y),
        Pos2::new(l, b),
        Pos2::new(r - size.x, t - size.y),
        Pos2::new(r - size.x, b),
        // Beside it, against its side at the top or the bottom.
        Pos2::new(r, t),
        Pos2::new(l - size.x, t),
        Pos2::new(r, b - size.y),
        Pos2::new(l - size.x, b - size.y),
    ];
    if size.y <= anchor.height() {
        corners.extend([
            // Inside it.
            Pos2::new(l, t),
            Pos2::new(l, b - size.y),
            Pos2::new(r - size.x, t),
            Pos2::new(r - size.x, b - size.y),
        ]);
    }
    // Moved sideways into the view first; then also up or down into it (a box cut by the
    // view's edge), last.
    let mut out: Vec<Rect> = Vec::with_capacity(2 * corners.len());
    for vertical in [false, true] {
        for p in &corners {
            let x =
                p.x.clamp(bounds.left(), (bounds.right() - size.x).max(bounds.left()));
            let y = if vertical {
                p.y.clamp(bounds.top(), (bounds.bottom() - size.y).max(bounds.top()))
            } else {
                p.y
            };
            let rect = Rect::from_min_size(Pos2::new(x, y), size);
            if rect.intersects(anchor) && !out.contains(&rect) {
                out.push(rect);
            }
        }
    }
    out
}

/// Two tags collide: they overlap, or sit side by side on one row with less than [`GAP`]
/// between them (reading as one tag).
fn clash(a: Rect, b: Rect) -> bool {
    let row = a.expand2(Vec2::new(GAP, 0.0)).intersect(b);
    overlaps(a, b) || (row.width() > 0.0 && row.height() > 0.5 * a.height().min(b.height()))
}

/// Two rectangles share some area (touching edges do not).
fn overlaps(a: Rect, b: Rect) -> bool {
    let i = a.intersect(b);
    i.width() > 0.0 && i.height() > 0.0
}

fn iou(a: Rect, b: Rect) -> f32 {
    let i = a.intersect(b);
    let inter = if i.width() > 0.0 && i.height() > 0.0 {
        i.area()
    } else {
        0.0
    };
    let union = a.area() + b.area() - inter;
    if union > 0.0 {
        inter / union
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BOUNDS: Rect = Rect {
        min: Pos2::new(0.0, 0.0),
        max: Pos2::new(400.0, 300.0),
    };

    /// A tag touches its box: it shares an edge with it or lies over it.
    fn touches(tag: Rect, anchor: Rect) -> bool {
        tag.intersects(anchor)
    }

    fn rect(x: f32, y: f32, w: f32, h: f32) -> Rect {
        Rect::from_min_size(Pos2::new(x, y), Vec2::new(w, h))
    }

    fn req(anchor: Rect, full: f32, priority: u8) -> TagRequest {
        TagRequest {
            anchor,
            full: Vec2::new(full, 14.0),
            short: Vec2::new(16.0, 14.0),
            priority,
        }
    }

    fn apart(placed: &[Option<Placed>]) {
        let rects: Vec<Rect> = placed.iter().flatten().map(|p| p.rect).collect();
        for (i, a) in rects.iter().enumerate() {
            for b in &rects[i + 1..] {
                assert!(!overlaps(*a, *b), "{a:?} overlaps {b:?}");
            }
        }
    }

    #[test]
    fn a_lone_tag_sits_on_its_boxs_top_edge() {
        let a = rect(100.0, 100.0, 40.0, 30.0);
        let out = layout(&[req(a, 60.0, 0)], BOUNDS, &[], None);
        let p = out[0].expect("placed");
        assert_eq!(p.rect, rect(100.0, 86.0, 60.0, 14.0));
        assert!(!p.short);
        assert_eq!(p.rect.bottom(), a.top(), "touching the box");
    }

    #[test]
    fn at_the_top_of_the_view_the_tag_goes_below_and_at_its_side_it_moves_in() {
        let top = rect(10.0, 0.0, 40.0, 30.0);
        let right = rect(380.0, 100.0, 20.0, 30.0);
        let out = layout(&[req(top, 60.0, 0), req(right, 60.0, 0)], BOUNDS, &[], None);
        assert_eq!(out[0].unwrap().rect.top(), top.bottom());
        let r = out[1].unwrap().rect;
        assert_eq!(r.right(), BOUNDS.right(), "moved into the view");
        assert!(touches(r, right) && r.left() < right.right());
    }

    #[test]
    fn two_boxes_side_by_side_take_other_spots_than_over_each_other() {
        // Boxes 20 apart, tags 60 wide: both above would overlap.
        let a = rect(100.0, 100.0, 20.0, 40.0);
        let b = rect(140.0, 100.0, 20.0, 40.0);
        let out = layout(&[req(a, 60.0, 0), req(b, 60.0, 0)], BOUNDS, &[], None);
        apart(&out);
        for (p, r) in out.iter().zip([a, b]) {
            let p = p.expect("both placed");
            assert!(touches(p.rect, r), "{p:?} touches {r:?}");
        }
    }

    #[test]
    fn a_tag_keeps_off_a_neighbours_box_and_shortens_before_it_covers_it() {
        // A flat box between two others: above it one neighbour, below it the next.
        let upper = rect(100.0, 60.0, 30.0, 40.0);
        let lower = rect(100.0, 100.0, 80.0, 12.0);
        let under = rect(100.0, 112.0, 30.0, 40.0);
        let reqs = [
            req(lower, 60.0, 1),
            req(upper, 60.0, 0),
            req(under, 60.0, 0),
        ];
        let out = layout(&reqs, BOUNDS, &[], None);
        apart(&out);
        // The whole tag beside it, clear of both.
        let p = out[0].expect("placed");
        assert_eq!(p.rect, rect(180.0, 100.0, 60.0, 14.0));
        assert!(!p.short);
        // With its sides taken too, shortened to its id, which fits above it clear of them
        // (right-aligned, its box being wider than the neighbour over it).
        let sides = [rect(30.0, 95.0, 70.0, 30.0), rect(182.0, 95.0, 70.0, 30.0)];
        let out = layout(&reqs, BOUNDS, &sides, None);
        apart(&out);
        let p = out[0].expect("placed");
        assert!(p.short && touches(p.rect, lower), "{p:?}");
        for n in [upper, under] {
            assert!(!overlaps(p.rect, n.shrink(1.0)), "{p:?} over {n:?}");
        }
        // Pointed at, the whole tag, over a neighbour's box.
        let at = Some(Pos2::new(170.0, 105.0));
        let p = layout(&reqs, BOUNDS, &sides, at)[0].expect("placed");
        assert!(!p.short && touches(p.rect, lower), "{p:?}");
    }

    #[test]
    fn in_a_crowd_no_two_tags_overlap_every_placed_one_touches_its_box_and_some_are_left_out() {
        let mut reqs = Vec::new();
        for row in 0..4 {
            for col in 0..8 {
                let a = rect(
                    20.0 + 22.0 * col as f32,
                    40.0 + 30.0 * row as f32,
                    14.0,
                    34.0,
                );
                reqs.push(req(a, 90.0, 0));
            }
        }
        let out = layout(&reqs, BOUNDS, &[], None);
        apart(&out);
        for (p, r) in out.iter().zip(&reqs) {
            if let Some(p) = p {
                assert!(touches(p.rect, r.anchor));
                assert!(BOUNDS.contains_rect(p.rect));
            }
        }
        let hidden = out.iter().filter(|p| p.is_none()).count();
        assert!(hidden > 0 && hidden < reqs.len(), "{hidden} left out");
        assert!(out.iter().flatten().any(|p| p.short), "some shortened");
    }

    #[test]
    fn the_first_in_priority_or_under_the_pointer_gets_its_first_spot() {
        let a = rect(100.0, 100.0, 20.0, 40.0);
        let b = rect(110.0, 100.0, 20.0, 40.0);
        // Same boxes, b's tag first: it sits above, a's goes elsewhere.
        let out = layout(&[req(a, 60.0, 0), req(b, 60.0, 2)], BOUNDS, &[], None);
        assert_eq!(out[1].unwrap().rect.min, Pos2::new(110.0, 86.0));
        assert_ne!(out[0].unwrap().rect.min, Pos2::new(100.0, 86.0));
        // The pointer on a (and not b): a first, whatever the priorities.
        let p = Some(Pos2::new(105.0, 120.0));
        let out = layout(&[req(a, 60.0, 0), req(b, 60.0, 2)], BOUNDS, &[], p);
        assert_eq!(out[0].unwrap().rect.min, Pos2::new(100.0, 86.0));
        apart(&out);
        // On a box inside another: the inner one's first, whatever the priorities.
        let outer = rect(100.0, 100.0, 60.0, 60.0);
        let inner = rect(110.0, 110.0, 20.0, 20.0);
        let p = Some(Pos2::new(120.0, 120.0));
        let out = layout(&[req(outer, 60.0, 5), req(inner, 60.0, 0)], BOUNDS, &[], p);
        assert_eq!(out[1].unwrap().rect.min, Pos2::new(110.0, 96.0));
        apart(&out);
    }

    #[test]
    fn tags_flush_on_one_row_clash_others_touching_do_not() {
        let a = rect(100.0, 100.0, 60.0, 14.0);
        assert!(
            clash(a, rect(160.0, 100.0, 60.0, 14.0)),
            "would read as one"
        );
        assert!(clash(a, rect(160.5, 102.0, 60.0, 14.0)));
        assert!(!clash(a, rect(161.5, 100.0, 60.0, 14.0)));
        assert!(
            !clash(a, rect(100.0, 114.0, 60.0, 14.0)),
            "one over the other"
        );
        assert!(
            !clash(a, rect(160.0, 111.0, 60.0, 14.0)),
            "corner to corner"
        );
    }

    #[test]
    fn a_taken_rectangle_is_kept_clear() {
        let a = rect(10.0, 30.0, 40.0, 40.0);
        let status = rect(0.0, 0.0, 120.0, 24.0);
        let out = layout(&[req(a, 60.0, 0)], BOUNDS, &[status], None);
        let p = out[0].unwrap().rect;
        assert!(!overlaps(p, status), "{p:?}");
        assert!(touches(p, a));
    }

    #[test]
    fn the_same_object_twice_is_no_neighbour() {
        // A track and the result on the same car: each tag may sit over the other's box.
        let track = rect(100.0, 100.0, 40.0, 30.0);
        let result = rect(102.0, 100.0, 40.0, 30.0);
        let out = layout(
            &[req(track, 60.0, 0), req(result, 60.0, 0)],
            BOUNDS,
            &[],
            None,
        );
        apart(&out);
        assert!(out.iter().all(|p| p.is_some_and(|p| !p.short)), "{out:?}");
    }

    #[test]
    fn spots_touch_the_box_and_inside_ones_only_fit_its_height() {
        let a = rect(100.0, 100.0, 40.0, 10.0);
        let s = spots(a, Vec2::new(30.0, 14.0), BOUNDS);
        assert_eq!(s.len(), 8, "above, below and beside only: {s:?}");
        assert!(s.iter().all(|r| touches(*r, a)));
        let tall = rect(100.0, 100.0, 40.0, 60.0);
        let s = spots(tall, Vec2::new(30.0, 14.0), BOUNDS);
        assert_eq!(s.len(), 12);
        assert!(s.iter().all(|r| touches(*r, tall)));
    }

    #[test]
    fn a_box_cut_by_the_views_edge_gets_a_tag_on_what_shows_of_it() {
        // 8 points of it show: no room below, nor beside or inside it; above it is taken.
        let a = rect(100.0, 292.0, 40.0, 30.0);
        let above = rect(90.0, 264.0, 120.0, 20.0);
        let out = layout(&[req(a, 60.0, 0)], BOUNDS, &[above], None);
        let p = out[0].expect("placed").rect;
        assert!(BOUNDS.contains_rect(p) && touches(p, a), "{p:?}");
        assert_eq!(p.bottom(), BOUNDS.bottom());
    }
}
