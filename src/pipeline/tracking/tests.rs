use super::*;
use crate::class::Class;
use crate::params::Params;
use crate::pipeline::blobs::{BBox, Blob};

/// A tracker with `p` at no frame size (`(0, 0)`: these scenes have no edge to leave by).
fn tracker(p: &Params) -> Tracker {
    Tracker::new(&p.clone().at_frame_size(0, 0))
}

fn blob(x: f64, y: f64, w: f64, h: f64) -> Blob {
    Blob {
        area: (w * h) as u32,
        bbox: BBox::new(x, y, w, h),
        centroid: (x + w / 2.0, y + h / 2.0),
    }
}

/// A box moving at constant velocity, in frames `from..to`.
#[derive(Clone, Copy)]
struct Mover {
    x: f64,
    y: f64,
    w: f64,
    h: f64,
    vx: f64,
    vy: f64,
    from: usize,
    to: usize,
}

impl Mover {
    fn ped(x: f64, y: f64, vx: f64, vy: f64) -> Self {
        Mover {
            x,
            y,
            w: 10.0,
            h: 30.0,
            vx,
            vy,
            from: 0,
            to: usize::MAX,
        }
    }

    fn at(&self, k: usize) -> Option<BBox> {
        if k < self.from || k >= self.to {
            return None;
        }
        let t = (k - self.from) as f64;
        Some(BBox::new(
            self.x + self.vx * t,
            self.y + self.vy * t,
            self.w,
            self.h,
        ))
    }
}

fn touch(a: &BBox, b: &BBox) -> bool {
    a.x <= b.x + b.w && b.x <= a.x + a.w && a.y <= b.y + b.h && b.y <= a.y + a.h
}

/// The blobs of a frame: boxes that overlap or touch (transitively) are one blob, with the
/// union box, the summed area and the area-weighted centroid. Also, for each box, whether
/// it is a blob of its own.
fn blobs_of(boxes: &[BBox]) -> (Vec<Blob>, Vec<bool>) {
    let n = boxes.len();
    let mut root: Vec<usize> = (0..n).collect();
    fn find(r: &mut [usize], mut i: usize) -> usize {
        while r[i] != i {
            i = r[i];
        }
        i
    }
    for i in 0..n {
        for j in i + 1..n {
            if touch(&boxes[i], &boxes[j]) {
                let (a, b) = (find(&mut root, i), find(&mut root, j));
                root[a.max(b)] = a.min(b);
            }
        }
    }
    let mut blobs = Vec::new();
    let mut alone = vec![false; n];
    for r in 0..n {
        let idx: Vec<usize> = (0..n).filter(|&i| find(&mut root, i) == r).collect();
        if idx.is_empty() {
            continue;
        }
        if let [only] = idx[..] {
            alone[only] = true;
        }
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
        for &i in &idx {
            let b = boxes[i];
            x0 = x0.min(b.x);
            y0 = y0.min(b.y);
            x1 = x1.max(b.x + b.w);
            y1 = y1.max(b.y + b.h);
            let (c, ba) = (b.center(), b.area());
            a += ba;
            cx += c.0 * ba;
            cy += c.1 * ba;
        }
        blobs.push(Blob {
            area: a as u32,
            bbox: BBox::new(x0, y0, x1 - x0, y1 - y0),
            centroid: (cx / a, cy / a),
        });
    }
    (blobs, alone)
}

/// The movers in frame `k`: index and box.
fn present_at(movers: &[Mover], k: usize) -> Vec<(usize, BBox)> {
    movers
        .iter()
        .enumerate()
        .filter_map(|(i, m)| m.at(k).map(|b| (i, b)))
        .collect()
}

/// Runs the tracker over the movers for `frames` frames; returns, for each mover, the ids
/// of the visible objects whose box is exactly its box in frames where it is a blob of its
/// own, and the tracker's records.
fn run_movers(
    p: &Params,
    movers: &[Mover],
    frames: usize,
    mut each: impl FnMut(usize, &[TrackObservation]),
) -> (Vec<std::collections::BTreeSet<u32>>, Vec<ObjectRecord>) {
    let mut t = tracker(p);
    let mut ids = vec![std::collections::BTreeSet::new(); movers.len()];
    for k in 0..frames {
        let present = present_at(movers, k);
        let boxes: Vec<BBox> = present.iter().map(|&(_, b)| b).collect();
        let (blobs, alone) = blobs_of(&boxes);
        let obs = t.step(k, &blobs);
        for (n, &(i, b)) in present.iter().enumerate() {
            if alone[n] {
                let o = obs.iter().find(|o| o.detected && o.bbox == b);
                let o = o.unwrap_or_else(|| panic!("frame {k}: mover {i} not detected: {obs:?}"));
                ids[i].insert(o.id);
            }
        }
        each(k, &obs);
    }
    (ids, t.finish().0)
}

fn merge_split_params() -> Params {
    Params {
        merge_split: true,
        ..Params::paper()
    }
}

#[test]
fn keeps_ids_while_moving_and_counts_once() {
    let p = Params::paper();
    let mut t = tracker(&p);
    for k in 0..20 {
        let f = f64::from(k);
        let obs = t.step(
            k as usize,
            &[
                blob(10.0 + 5.0 * f, 50.0, 40.0, 20.0),
                blob(200.0, 10.0 + 2.0 * f, 10.0, 30.0),
            ],
        );
        assert_eq!(obs.len(), 2);
        assert!(obs.iter().all(|o| o.detected));
        let ids: Vec<u32> = obs.iter().map(|o| o.id).collect();
        assert!(ids.contains(&1) && ids.contains(&2), "{ids:?}");
    }
    assert_eq!(
        t.counts(),
        Counts {
            car: 1,
            bike: 0,
            pedestrian: 1
        }
    );
    let (objects, _) = t.finish();
    assert_eq!(objects.len(), 2);
    assert_eq!(objects[0].class, Class::Car);
    assert_eq!(objects[1].class, Class::Pedestrian);
    assert_eq!(objects[0].trajectory.len(), 20);
    assert_eq!(objects[0].last_frame_idx, 19);
}

#[test]
fn deleted_after_max_missed_and_recounted_when_back() {
    let p = Params {
        max_missed: 5,
        ..Params::paper()
    };
    let mut t = tracker(&p);
    t.step(0, &[blob(100.0, 100.0, 30.0, 10.0)]);
    for k in 1..=4 {
        let obs = t.step(k, &[]);
        assert_eq!(obs.len(), 1);
        assert!(!obs[0].detected);
        assert_eq!(obs[0].missed, k as u32);
    }
    // Comes back inside the window on the 5th frame: same object.
    let obs = t.step(5, &[blob(100.0, 100.0, 30.0, 10.0)]);
    assert_eq!(obs[0].id, 1);
    assert!(obs[0].detected);
    for k in 6..=10 {
        t.step(k, &[]);
    }
    assert_eq!(t.live_count(), 0, "deleted after 5 consecutive misses");
    let obs = t.step(11, &[blob(100.0, 100.0, 30.0, 10.0)]);
    assert_eq!(obs[0].id, 2);
    assert_eq!(
        t.counts().car,
        2,
        "a lost object is counted again (as in the paper)"
    );
    let (objects, _) = t.finish();
    // The record of object 1 spans frames 0..=5, gaps predicted.
    assert_eq!(objects[0].trajectory.len(), 6);
    assert_eq!(
        objects[0].trajectory.iter().filter(|p| p.detected).count(),
        2
    );
}

#[test]
fn detection_outside_the_search_window_starts_a_new_object() {
    let p = Params {
        search_window: 10.0,
        ..Params::paper()
    };
    let mut t = tracker(&p);
    t.step(0, &[blob(0.0, 0.0, 20.0, 10.0)]);
    let obs = t.step(1, &[blob(11.0, 0.0, 20.0, 10.0)]);
    assert!(obs.iter().any(|o| o.id == 2 && o.detected));
    assert!(obs.iter().any(|o| o.id == 1 && !o.detected));
}

#[test]
fn assignment_prefers_the_nearer_pairing() {
    // Two tracks, two detections, each within both windows; the optimum is the crossing-free one.
    let pairs = assign(2, 2, |i, j| Some(if i == j { 1.0 } else { 5.0 }));
    assert_eq!(pairs, vec![(0, 0), (1, 1)]);
    let pairs = assign(2, 3, |i, j| (i == 0 && j == 2).then_some(1.0));
    assert_eq!(pairs, vec![(0, 2)]);
    assert!(assign(0, 3, |_, _| Some(0.0)).is_empty());
}

#[test]
fn two_merge_then_split_keep_their_ids() {
    let p = Params {
        merge_split: true,
        merge_distance: 15.0,
        ..Params::paper()
    };
    let mut t = tracker(&p);
    // Two pedestrians walking towards each other.
    for k in 0..5 {
        let f = f64::from(k);
        t.step(
            k as usize,
            &[
                blob(100.0 + 3.0 * f, 100.0, 10.0, 30.0),
                blob(130.0 - 3.0 * f, 100.0, 10.0, 30.0),
            ],
        );
    }
    // Merged blob at the middle.
    let obs = t.step(5, &[blob(110.0, 100.0, 25.0, 30.0)]);
    let group: Vec<_> = obs.iter().filter(|o| o.is_group).collect();
    assert_eq!(group.len(), 1, "{obs:?}");
    assert_eq!(group[0].children.len(), 2);
    assert_eq!(obs.len(), 1, "children hidden while merged");
    t.step(6, &[blob(110.0, 100.0, 25.0, 30.0)]);
    // Split: two blobs near the group's centre; child 1 was the one on the left.
    let obs = t.step(
        7,
        &[
            blob(106.0, 100.0, 10.0, 30.0),
            blob(120.0, 100.0, 12.0, 30.0),
        ],
    );
    let ids: Vec<u32> = obs.iter().filter(|o| o.detected).map(|o| o.id).collect();
    assert!(ids.contains(&1) && ids.contains(&2), "{obs:?}");
    assert_eq!(t.counts().pedestrian, 2, "groups are not counted");
}

#[test]
fn three_merge_into_one_blob_then_split_keep_their_ids() {
    // A from the left, B from the right, C from above: all three meet at (115, 115) at
    // frame 12.5, are one blob in frames 10–15, and come out crossed.
    let movers = [
        Mover::ped(60.0, 100.0, 4.0, 0.0),
        Mover::ped(160.0, 100.0, -4.0, 0.0),
        Mover::ped(110.0, 50.0, 0.0, 4.0),
    ];
    let mut groups = std::collections::BTreeSet::new();
    let (ids, records) = run_movers(&merge_split_params(), &movers, 30, |k, obs| {
        if (10..=15).contains(&k) {
            assert_eq!(
                obs.len(),
                1,
                "frame {k}: one group, children hidden: {obs:?}"
            );
            assert!(obs[0].is_group);
            assert_eq!(obs[0].children, vec![1, 2, 3], "frame {k}");
            let ids: Vec<u32> = obs[0].hidden.iter().map(|h| h.id).collect();
            assert_eq!(ids, vec![1, 2, 3], "frame {k}");
            let g = obs[0].bbox;
            for h in &obs[0].hidden {
                let b = h.bbox;
                assert!(
                    b.x >= g.x - 1e-9 && b.x + b.w <= g.x + g.w + 1e-9,
                    "frame {k}: hidden box inside the group's: {b:?} {g:?}"
                );
            }
            groups.insert(obs[0].id);
        } else {
            assert!(obs.iter().all(|o| !o.is_group), "frame {k}: {obs:?}");
        }
    });
    assert_eq!(groups.len(), 1, "one group throughout");
    for (i, s) in ids.iter().enumerate() {
        assert_eq!(s.len(), 1, "mover {i} keeps one id: {s:?}");
        assert_eq!(s.first(), Some(&(i as u32 + 1)));
    }
    let g = records.iter().find(|r| r.is_group).unwrap();
    assert_eq!(g.children, vec![1, 2, 3]);
    assert_eq!(g.first_frame_idx, 10);
    assert_eq!(g.last_frame_idx, 15);
    for l in &g.links {
        assert_eq!((l.merged_frame_idx, l.split_frame_idx), (10, Some(16)));
    }
    assert_eq!(g.links.len(), 3);
    for r in records.iter().filter(|r| !r.is_group) {
        assert_eq!(r.parents, vec![g.id]);
        assert_eq!(r.parent_at(13), Some(g.id));
        assert_eq!(r.parent_at(16), None);
        assert!(r
            .trajectory
            .iter()
            .all(|p| p.detected != (10..=15).contains(&p.frame_idx)));
    }
    assert_eq!(g.children_at(9), Vec::<u32>::new());
    assert_eq!(g.children_at(15), vec![1, 2, 3]);
    assert_eq!(links_at(&records, 12).len(), 3);
    assert!(links_at(&records, 16).is_empty());
}

#[test]
fn a_newcomer_joins_a_group_leaves_it_and_keeps_its_id() {
    // A catches up with B (one blob in frames 20–40); C appears below them in frame 23,
    // walks up into the group (frame 26) and out of its top (frame 36): a partial split,
    // A and B stay the group; then A, faster, leaves B (frame 41).
    let movers = [
        Mover::ped(40.0, 100.0, 3.0, 0.0),
        Mover::ped(70.0, 100.0, 2.0, 0.0),
        Mover {
            from: 23,
            ..Mover::ped(117.0, 146.0, 2.5, -6.0)
        },
    ];
    let mut group_ids = std::collections::BTreeSet::new();
    let mut children = std::collections::BTreeMap::new();
    let (ids, records) = run_movers(&merge_split_params(), &movers, 60, |k, obs| {
        for o in obs.iter().filter(|o| o.is_group) {
            group_ids.insert(o.id);
            children.insert(k, o.children.clone());
        }
    });
    for (i, s) in ids.iter().enumerate() {
        assert_eq!(s.len(), 1, "mover {i} keeps one id: {s:?}");
    }
    let (a, b, c) = (ids[0].first(), ids[1].first(), ids[2].first());
    let (a, b, c) = (*a.unwrap(), *b.unwrap(), *c.unwrap());
    assert_eq!(group_ids.len(), 1, "the group keeps its id: {group_ids:?}");
    assert_eq!(children[&22], vec![a, b]);
    assert_eq!(children[&30], vec![a, b, c], "the newcomer is a child");
    assert_eq!(
        children[&38],
        vec![a, b],
        "partial split: A and B stay the group"
    );
    assert!(
        !children.contains_key(&41),
        "the group ends when A leaves B"
    );
    let g = records.iter().find(|r| r.is_group).unwrap();
    assert_eq!(g.children, vec![a, b, c]);
    let rc = records.iter().find(|r| r.id == c).unwrap();
    assert_eq!(rc.parents, vec![g.id]);
    let l = rc.links[0];
    assert_eq!(l.parent, g.id);
    assert!(
        l.merged_frame_idx <= 26 && l.split_frame_idx == Some(36),
        "{l:?}"
    );
}

#[test]
fn a_group_absorbs_a_group_and_both_come_out_whole() {
    // Pairs (A, B) and (C, D) each merge (frames 40–80); the two groups meet (about frame
    // 53), cross and part (about frame 62), then each pair splits.
    let movers = [
        Mover::ped(40.0, 100.0, 2.5, 0.0),
        Mover::ped(70.0, 100.0, 2.0, 0.0),
        Mover::ped(330.0, 100.0, -2.5, 0.0),
        Mover::ped(300.0, 100.0, -2.0, 0.0),
    ];
    let mut nested = false;
    let (ids, records) = run_movers(&merge_split_params(), &movers, 100, |_, obs| {
        let groups: Vec<_> = obs.iter().filter(|o| o.is_group).collect();
        if groups.len() == 1 && obs.len() == 1 {
            let ch = &groups[0].children;
            nested |= ch.len() == 3;
        }
    });
    assert!(
        nested,
        "one group with two children and a group as its third"
    );
    for (i, s) in ids.iter().enumerate() {
        assert_eq!(s.len(), 1, "mover {i} keeps one id: {s:?}");
    }
    let groups: Vec<_> = records.iter().filter(|r| r.is_group).collect();
    assert_eq!(groups.len(), 2, "{groups:?}");
    let inner = groups.iter().find(|g| !g.parents.is_empty()).unwrap();
    assert_eq!(inner.children.len(), 2);
}

/// Two objects standing still, one big and one small, beside each other; then detections a
/// few pixels off each, placed so that centroid distance alone pairs them crossed.
fn crossed_by_distance(p: &Params) -> Vec<TrackObservation> {
    let mut t = tracker(p);
    for k in 0..10 {
        // A: 60x30 centred on (100, 100); B: 10x30 centred on (110, 100).
        t.step(
            k,
            &[blob(70.0, 85.0, 60.0, 30.0), blob(105.0, 85.0, 10.0, 30.0)],
        );
    }
    // The big one now centred on (106, 100), the small one on (104, 100).
    t.step(
        10,
        &[blob(76.0, 85.0, 60.0, 30.0), blob(99.0, 85.0, 10.0, 30.0)],
    )
}

#[test]
fn box_overlap_in_the_association_keeps_big_and_small_apart() {
    let obs = crossed_by_distance(&Params::paper());
    let big = obs.iter().find(|o| o.bbox.w == 60.0).unwrap();
    assert_eq!(
        big.id, 2,
        "by distance alone the small object takes the big box"
    );
    let p = Params {
        iou_weight: 0.5,
        ..Params::paper()
    };
    let obs = crossed_by_distance(&p);
    let big = obs.iter().find(|o| o.bbox.w == 60.0).unwrap();
    let small = obs.iter().find(|o| o.bbox.w == 10.0).unwrap();
    assert_eq!((big.id, small.id), (1, 2), "{obs:?}");
}

#[test]
fn an_overlapping_box_gates_in_beyond_the_search_window() {
    // A 100-px-wide object jumps 40 px (more than the 30-px window) but still overlaps.
    let run = |p: &Params| {
        let mut t = tracker(p);
        t.step(0, &[blob(0.0, 0.0, 100.0, 40.0)]);
        t.step(1, &[blob(40.0, 0.0, 100.0, 40.0)])
    };
    let obs = run(&Params::paper());
    assert!(obs.iter().any(|o| o.id == 2 && o.detected), "{obs:?}");
    let obs = run(&Params {
        gate_iou: 0.3,
        ..Params::paper()
    });
    assert_eq!(obs.len(), 1, "{obs:?}");
    assert_eq!((obs[0].id, obs[0].detected), (1, true));
}

#[test]
fn tentative_until_enough_detections_then_counted_once() {
    let p = Params {
        confirm_hits: 3,
        confirm_window: 4,
        ..Params::paper()
    };
    let mut t = tracker(&p);
    // A one-frame blip and an object seen in frames 0, 1, 3 (3 detections within 4 frames).
    let obs = t.step(
        0,
        &[blob(0.0, 0.0, 10.0, 30.0), blob(200.0, 0.0, 30.0, 10.0)],
    );
    assert!(obs.iter().all(|o| !o.confirmed));
    t.step(1, &[blob(0.0, 0.0, 10.0, 30.0)]);
    assert_eq!(t.counts().total(), 0, "nothing counted while tentative");
    t.step(2, &[]);
    let obs = t.step(3, &[blob(0.0, 0.0, 10.0, 30.0)]);
    let o = obs.iter().find(|o| o.id == 1).unwrap();
    assert!(o.confirmed);
    assert_eq!(t.counts().pedestrian, 1);
    assert_eq!(t.counts().total(), 1);
    assert!(
        !obs.iter().any(|o| o.id == 2),
        "the blip was dropped: {obs:?}"
    );
    let (records, counts) = t.finish();
    assert_eq!(counts.total(), 1);
    let blip = records.iter().find(|r| r.id == 2).unwrap();
    assert!(!blip.confirmed && !blip.counted());
    assert!(records.iter().find(|r| r.id == 1).unwrap().counted());
    // Detected in frames 0 and 2 only of a 3-frame window: never confirmed.
    let mut t = tracker(&Params {
        confirm_hits: 3,
        confirm_window: 3,
        ..Params::paper()
    });
    t.step(0, &[blob(0.0, 0.0, 10.0, 30.0)]);
    t.step(1, &[]);
    t.step(2, &[blob(0.0, 0.0, 10.0, 30.0)]);
    assert_eq!(t.counts().total(), 0);
}

#[test]
fn a_lost_object_is_reidentified_near_its_prediction() {
    let p = Params {
        max_missed: 3,
        reid_frames: 20,
        ..Params::paper()
    };
    let mut t = tracker(&p);
    for k in 0..10 {
        t.step(k, &[blob(10.0 + 3.0 * k as f64, 50.0, 10.0, 30.0)]);
    }
    for k in 10..22 {
        let obs = t.step(k, &[]);
        assert!(
            k < 13 || obs.is_empty(),
            "frame {k}: lost, not shown: {obs:?}"
        );
    }
    let obs = t.step(22, &[blob(10.0 + 3.0 * 22.0, 50.0, 10.0, 30.0)]);
    assert_eq!(obs.len(), 1);
    assert_eq!(obs[0].id, 1, "re-identified");
    assert_eq!(t.counts().total(), 1);
    // Without re-identification: a new object, counted again.
    let mut t = tracker(&Params {
        max_missed: 3,
        ..Params::paper()
    });
    for k in 0..10 {
        t.step(k, &[blob(10.0 + 3.0 * k as f64, 50.0, 10.0, 30.0)]);
    }
    for k in 10..22 {
        t.step(k, &[]);
    }
    let obs = t.step(22, &[blob(10.0 + 3.0 * 22.0, 50.0, 10.0, 30.0)]);
    assert_eq!(obs[0].id, 2);
    assert_eq!(t.counts().total(), 2);
}

#[test]
fn a_class_revised_as_the_object_is_confirmed_is_counted_once() {
    // Confirmed at its third detection, which turns its class from car to bike (median
    // height/width of 0.33, 1.3 and 4); with re-identification on, its count waits for the end
    // of that frame.
    let p = Params {
        confirm_hits: 3,
        confirm_window: 3,
        reid_frames: 10,
        classify_after: 1,
        search_window: 50.0,
        ..Params::paper()
    };
    let boxes = [(30.0, 10.0), (20.0, 26.0), (10.0, 40.0)];
    let mut t = tracker(&p);
    for (k, &(w, h)) in boxes.iter().enumerate() {
        t.step(k, &[blob(100.0 - w / 2.0, 100.0 - h / 2.0, w, h)]);
    }
    let counted_now = t.counts();
    let (records, counts) = t.finish();
    assert_eq!(records.len(), 1, "{records:?}");
    assert_eq!(records[0].class, Class::Bike);
    assert_eq!((counts.car, counts.bike, counts.pedestrian), (0, 1, 0));
    assert_eq!(counted_now, counts);
}

#[test]
fn an_object_back_where_it_was_last_seen_is_re_identified_though_its_prediction_ran_off() {
    // Still at x = 100 for 10 frames, then three detections 28 px apart to the right (each
    // within the search window: they throw the velocity), gone for 9 frames (its prediction runs
    // on to the right, beyond the search window and its spread), back at x = 184 where it was
    // last detected.
    let p = Params {
        confirm_hits: 3,
        confirm_window: 3,
        max_missed: 3,
        reid_frames: 60,
        search_window: 30.0,
        ..Params::paper()
    };
    let mut t = tracker(&p);
    let mut ids = Vec::new();
    for k in 0..40usize {
        let x = match k {
            0..=9 => Some(100.0),
            10..=12 => Some(100.0 + 28.0 * (k - 9) as f64),
            13..=21 => None,
            _ => Some(184.0),
        };
        let dets: Vec<Blob> = x.map(|x| blob(x, 100.0, 10.0, 30.0)).into_iter().collect();
        let obs = t.step(k, &dets);
        ids.extend(
            obs.iter()
                .filter(|o| o.detected && o.confirmed)
                .map(|o| o.id),
        );
    }
    ids.dedup();
    assert_eq!(ids, vec![1], "ids of the confirmed detections, in order");
    let (records, counts) = t.finish();
    assert_eq!(counts.total(), 1);
    assert_eq!(
        records.iter().filter(|r| r.counted()).count(),
        1,
        "{records:?}"
    );
}

#[test]
fn a_lost_person_is_not_taken_for_someone_who_appears_beyond_their_reach() {
    // A person walks right at 2 px a frame for 20 frames and is lost. 40 frames after their
    // last detection someone appears 480 px below where they were last seen: inside the
    // widened window around their prediction (three standard deviations after 40 frames), but
    // beyond their reach (their search window of 60 plus 2 × their speed, at least 60/12 = 5
    // px, per frame: 460 px): a new object, counted. The same person back 100 px on is taken
    // back.
    let p = Params {
        confirm_hits: 3,
        confirm_window: 3,
        max_missed: 3,
        reid_frames: 60,
        search_window: 60.0,
        ..Params::paper()
    };
    let run = |x: f64, y: f64| {
        let mut t = tracker(&p);
        let mut ids = Vec::new();
        for k in 0..70usize {
            let at = match k {
                0..=19 => Some((100.0 + 2.0 * k as f64, 100.0)),
                20..=58 => None,
                _ => Some((x, y)),
            };
            let dets: Vec<Blob> = at
                .map(|(x, y)| blob(x, y, 10.0, 30.0))
                .into_iter()
                .collect();
            let obs = t.step(k, &dets);
            ids.extend(
                obs.iter()
                    .filter(|o| o.detected && o.confirmed)
                    .map(|o| o.id),
            );
        }
        ids.dedup();
        (ids, t.finish().1.total())
    };
    let (ids, counted) = run(138.0, 580.0);
    assert_eq!(ids, vec![1, 2], "another person: a new id");
    assert_eq!(counted, 2);
    let (ids, counted) = run(238.0, 100.0);
    assert_eq!(ids, vec![1], "the same person back: the same id");
    assert_eq!(counted, 1);
}

/// Runs the tracker with each mover's colours (`bins[i]`: the colour bin all its pixels fall
/// in): a blob's appearance is the area-weighted mix of its movers' colours. Returns, per
/// mover, the ids of the confirmed detected objects whose box is its own box.
fn run_coloured(
    p: &Params,
    movers: &[Mover],
    bins: &[usize],
    frames: usize,
) -> (Vec<std::collections::BTreeSet<u32>>, Counts) {
    let (ids, _, counts) = run_coloured_records(p, movers, bins, frames);
    (ids, counts)
}

/// [`run_coloured`], with the tracker's records.
fn run_coloured_records(
    p: &Params,
    movers: &[Mover],
    bins: &[usize],
    frames: usize,
) -> (
    Vec<std::collections::BTreeSet<u32>>,
    Vec<ObjectRecord>,
    Counts,
) {
    use super::appearance::Appearance;
    let mut t = tracker(p);
    let mut ids = vec![std::collections::BTreeSet::new(); movers.len()];
    for k in 0..frames {
        let present = present_at(movers, k);
        let boxes: Vec<BBox> = present.iter().map(|&(_, b)| b).collect();
        let (blobs, alone) = blobs_of(&boxes);
        let looks: Vec<Appearance> = blobs
            .iter()
            .map(|bl| {
                let mut a = Appearance::default();
                let inside: Vec<&(usize, BBox)> =
                    present.iter().filter(|(_, b)| touch(b, &bl.bbox)).collect();
                let total: f64 = inside.iter().map(|(_, b)| b.area()).sum();
                for (i, b) in inside {
                    a.hist[bins[*i]] += (b.area() / total) as f32;
                }
                a
            })
            .collect();
        let obs = t.step_with(k, &blobs, &looks);
        for (n, &(i, b)) in present.iter().enumerate() {
            if alone[n] {
                if let Some(o) = obs
                    .iter()
                    .find(|o| o.detected && o.confirmed && o.bbox == b)
                {
                    ids[i].insert(o.id);
                }
            }
        }
    }
    let (records, counts) = t.finish();
    (ids, records, counts)
}

/// The final identity of each id seen: the object whose id or alias it is.
fn final_ids(records: &[ObjectRecord], ids: &std::collections::BTreeSet<u32>) -> Vec<u32> {
    let mut out: Vec<u32> = ids
        .iter()
        .filter_map(|&id| {
            records
                .iter()
                .find(|r| r.id == id || r.aliases.contains(&id))
                .map(|r| r.id)
        })
        .collect();
    out.dedup();
    out
}

/// The default preset's tracking, at 640×480.
fn tuned_tracking() -> Params {
    Params {
        confirm_hits: 8,
        confirm_window: 12,
        max_missed: 10,
        reid_frames: 60,
        search_window: 60.0,
        ..Params::paper()
    }
}

#[test]
fn one_person_leaves_and_another_enters_near_the_same_place_two_identities() {
    // A (red) walks right and is gone at frame 30, at x ≈ 190; B (blue) steps out at frame 40
    // 10 px on and walks back left: near where A was last seen and within A's reach, but
    // another person by their colours.
    let a = Mover {
        to: 30,
        ..Mover::ped(100.0, 100.0, 3.0, 0.0)
    };
    let b = Mover {
        from: 40,
        to: 90,
        ..Mover::ped(200.0, 100.0, -3.0, 0.0)
    };
    let (ids, counts) = run_coloured(&tuned_tracking(), &[a, b], &[3, 48], 90);
    assert_eq!(ids[0].len(), 1, "A: {ids:?}");
    assert_eq!(ids[1].len(), 1, "B: {ids:?}");
    assert!(
        ids[0].is_disjoint(&ids[1]),
        "one identity lent to two people: {ids:?}"
    );
    assert_eq!(counts.total(), 2);
    // The same person back (red again): taken back, one identity, counted once.
    let (ids, counts) = run_coloured(&tuned_tracking(), &[a, b], &[3, 3], 90);
    assert_eq!(ids[0], ids[1], "{ids:?}");
    assert_eq!(counts.total(), 1);
}

#[test]
fn two_people_who_cross_and_part_keep_one_identity_each() {
    // A (red) walks right, B (blue) left on the same line; their blobs are one for about 8
    // frames as they pass, then part.
    let a = Mover::ped(100.0, 100.0, 2.5, 0.0);
    let b = Mover::ped(300.0, 100.0, -2.5, 0.0);
    let (ids, counts) = run_coloured(&tuned_tracking(), &[a, b], &[3, 48], 80);
    assert_eq!(ids[0].len(), 1, "A: {ids:?}");
    assert_eq!(ids[1].len(), 1, "B: {ids:?}");
    assert!(ids[0].is_disjoint(&ids[1]), "{ids:?}");
    assert_eq!(counts.total(), 2);
}

#[test]
fn a_person_back_after_re_identification_gave_up_is_linked_once_the_clip_is_over() {
    // A (red) walks right until frame 29 and comes out 65 frames later 40 px below, walking
    // down: its new object is confirmed after A's wait for re-identification ran out (70
    // frames), so it is a new object while tracking; within reach of where A was last seen,
    // alike in colour and size, it is linked to A at the end and counted once, the link
    // saying why. Dressed otherwise (blue), it is someone else.
    let a = Mover {
        to: 30,
        ..Mover::ped(100.0, 100.0, 3.0, 0.0)
    };
    let back = Mover {
        from: 94,
        to: 150,
        ..Mover::ped(185.0, 140.0, 0.0, 3.0)
    };
    let p = tuned_tracking();
    let (ids, records, counts) = run_coloured_records(&p, &[a, back], &[3, 3], 150);
    let (fa, fb) = (final_ids(&records, &ids[0]), final_ids(&records, &ids[1]));
    assert_eq!(fa.len(), 1, "{ids:?}");
    assert_eq!(fa, fb, "{ids:?} {records:?}");
    assert!(
        ids[0].is_disjoint(&ids[1]),
        "two objects while tracking: {ids:?}"
    );
    assert_eq!(counts.total(), 1);
    let r = records.iter().find(|r| r.id == fa[0]).unwrap();
    let link = &r.linked[..];
    assert_eq!(link.len(), 1, "{r:?}");
    assert_eq!((link[0].after, link[0].from), (29, 94));
    assert!(
        link[0].distance <= link[0].reach && link[0].colour < 0.01,
        "{link:?}"
    );
    assert!(r.aliases.contains(&link[0].id));
    let (ids, records, counts) = run_coloured_records(&p, &[a, back], &[3, 48], 150);
    assert_ne!(final_ids(&records, &ids[0]), final_ids(&records, &ids[1]));
    assert!(records.iter().all(|r| r.linked.is_empty()));
    assert_eq!(counts.total(), 2);
}

/// One colour (bin 3) for every blob of a frame.
fn plain_looks(blobs: &[Blob]) -> Vec<super::appearance::Appearance> {
    let mut a = super::appearance::Appearance::default();
    a.hist[3] = 1.0;
    vec![a; blobs.len()]
}

#[test]
fn a_person_gone_through_the_frames_edge_is_not_taken_back_by_one_entering_there() {
    // A walks right and out through the right edge of a 640×480 frame (its last box touches
    // it in frame 21); B, dressed alike and of A's size, steps in there 10 frames later, 15 px
    // lower, walking back left: near where A was last seen, within A's reach, alike in colour
    // and size — all a re-identification asks — but A left the frame: B is someone else.
    let a = Mover {
        to: 22,
        ..Mover::ped(560.0, 100.0, 3.0, 0.0)
    };
    let b = Mover {
        from: 32,
        to: 90,
        ..Mover::ped(622.0, 115.0, -3.0, 0.0)
    };
    let p = tuned_tracking();
    let run = |frame: (usize, usize)| {
        let mut t = Tracker::new(&p.clone().at_frame_size(frame.0, frame.1));
        let mut ids = vec![std::collections::BTreeSet::new(); 2];
        for k in 0..90 {
            for (i, m) in [a, b].iter().enumerate() {
                let Some(bx) = m.at(k) else { continue };
                let blobs = vec![blob(bx.x, bx.y, bx.w, bx.h)];
                let looks = plain_looks(&blobs);
                for o in t.step_with(k, &blobs, &looks) {
                    if o.detected && o.confirmed {
                        ids[i].insert(o.id);
                    }
                }
            }
            if a.at(k).is_none() && b.at(k).is_none() {
                t.step_with(k, &[], &[]);
            }
        }
        let (records, counts) = t.finish();
        let f: Vec<Vec<u32>> = ids.iter().map(|s| final_ids(&records, s)).collect();
        (f, counts)
    };
    let (ids, counts) = run((640, 480));
    assert_eq!(ids[0].len(), 1, "{ids:?}");
    assert_eq!(ids[1].len(), 1, "{ids:?}");
    assert_ne!(
        ids[0], ids[1],
        "an identity lent across the frame's edge: {ids:?}"
    );
    assert_eq!(counts.total(), 2);
    // With no frame to leave (no frame size), the same scene is one person back.
    let (ids, counts) = run((0, 0));
    assert_eq!(ids[0], ids[1], "{ids:?}");
    assert_eq!(counts.total(), 1);
}

#[test]
fn a_person_whose_blob_splits_in_two_for_two_frames_stays_one_object_once_the_clip_is_over() {
    // A walks right; in frames 40 and 41 its blob is cut in two (a post in front of it): a
    // narrow left half, on which A stays, and a right half, on which a new object starts.
    // From frame 42 only the right half's object goes on (A's half is gone): the same person,
    // linked once the clip is over, the new object's boxes taking the place of A's in the
    // two frames both were detected in — one box per object and frame.
    let p = tuned_tracking();
    let mut t = tracker(&p);
    let mut seen: Vec<(usize, u32, BBox)> = Vec::new();
    for k in 0..100usize {
        let x = 100.0 + 3.0 * k as f64;
        let blobs = match k {
            0..=39 => vec![blob(x, 100.0, 10.0, 30.0)],
            40 | 41 => vec![
                blob(x - 2.0, 100.0, 5.0, 30.0),
                blob(x + 5.0, 100.0, 10.0, 30.0),
            ],
            _ => vec![blob(x + 5.0, 100.0, 10.0, 30.0)],
        };
        let looks = plain_looks(&blobs);
        for o in t.step_with(k, &blobs, &looks) {
            if o.detected {
                seen.push((k, o.id, o.bbox));
            }
        }
    }
    let (records, counts) = t.finish();
    assert_eq!(counts.total(), 1, "{records:?}");
    let head = records.iter().find(|r| r.counted()).unwrap();
    assert_eq!(head.linked.len(), 1, "{head:?}");
    let link = &head.linked[0];
    assert_eq!((link.from, link.after), (40, 41), "{link:?}");
    assert_eq!(link.supersedes, Some(head.id), "{link:?}");
    assert_eq!(head.last_frame_idx, 99);
    // What is written: every confirmed object's boxes under its final id, less the superseded.
    let gone = superseded_boxes(&records);
    assert_eq!(gone.len(), 2, "{gone:?}");
    let mut written = std::collections::BTreeMap::new();
    for &(k, id, b) in &seen {
        let Some(r) = records
            .iter()
            .find(|r| r.id == id || r.aliases.contains(&id))
        else {
            continue;
        };
        if !r.confirmed || gone.contains(&(k, id)) {
            continue;
        }
        assert!(
            written.insert((k, r.id), b).is_none(),
            "frame {k}: two boxes for object {}",
            r.id
        );
    }
    assert_eq!(written.len(), 100, "one box per frame");
    // In the split frames the box written is the right half, the one that went on.
    assert_eq!(written[&(40, head.id)].x, 100.0 + 120.0 + 5.0);
}

#[test]
fn slices_of_a_blob_have_its_colours() {
    use super::appearance::Appearance;
    use super::tracker::detection_appearances;
    let look = |bin: usize| {
        let mut a = Appearance::default();
        a.hist[bin] = 1.0;
        a
    };
    let blobs = [look(3), look(48)];
    // Blob 1 cut into three slices: four detections, each with its blob's colours.
    let sliced = [(0, false), (1, true), (1, true), (1, true)];
    let got = detection_appearances(&blobs, &sliced, 4);
    assert_eq!(got, vec![look(3), look(48), look(48), look(48)]);
    // Nothing cut: one per blob, as given.
    assert_eq!(detection_appearances(&blobs, &[], 2), blobs.to_vec());
    // Colours unknown, or not one per blob: none.
    assert!(detection_appearances(&[], &sliced, 4).is_empty());
    assert!(detection_appearances(&blobs, &[], 3).is_empty());
    assert!(detection_appearances(&blobs[..1], &sliced, 4).is_empty());
}

#[test]
fn a_person_hidden_is_not_continued_by_someone_dressed_otherwise_who_steps_out_there() {
    // A (red) walks right and is hidden from frame 30 on (behind a post); in that frame B
    // steps out 5 px beyond where A would be, walking on as A did: by place and motion alone
    // A's object takes B on. Dressed otherwise (blue), B is someone else: A's object coasts
    // and ends, B gets an object of its own. Dressed alike, B is taken for A.
    let a = Mover {
        to: 30,
        ..Mover::ped(100.0, 100.0, 3.0, 0.0)
    };
    let b = Mover {
        from: 30,
        to: 90,
        ..Mover::ped(195.0, 100.0, 3.0, 0.0)
    };
    let (ids, counts) = run_coloured(&tuned_tracking(), &[a, b], &[3, 48], 90);
    assert_eq!(ids[0].len(), 1, "A: {ids:?}");
    assert_eq!(ids[1].len(), 1, "B: {ids:?}");
    assert!(
        ids[0].is_disjoint(&ids[1]),
        "A's identity lent to B: {ids:?}"
    );
    assert_eq!(counts.total(), 2);
    let (ids, counts) = run_coloured(&tuned_tracking(), &[a, b], &[3, 3], 90);
    assert_eq!(ids[0], ids[1], "{ids:?}");
    assert_eq!(counts.total(), 1);
}

#[test]
fn one_wide_thing_cut_in_two_and_never_apart_is_counted_once_two_who_part_twice() {
    // P walks alone and teaches the tracker a person's size (10 × 30). From frame 40, W, a
    // box twice a person's width (a person by an open car boot), is cut into two slices that
    // are born together and never detected apart: counted once. A and B, two people side by
    // side in frame 40, are cut the same way but part from the next frame on: counted twice.
    let p = Params {
        split_wide_after: 20,
        ..tuned_tracking()
    };
    let walker = Mover::ped(20.0, 100.0, 2.0, 0.0);
    let wide = Mover {
        w: 20.0,
        from: 40,
        to: 80,
        ..Mover::ped(400.0, 100.0, 0.2, 0.0)
    };
    let (_, records, counts) = run_coloured_records(&p, &[walker, wide], &[3, 48], 80);
    assert_eq!(counts.pedestrian, 2, "{records:#?}");
    let slices: Vec<&ObjectRecord> = records
        .iter()
        .filter(|r| r.confirmed && r.first_frame_idx == 40)
        .collect();
    assert_eq!(slices.len(), 2, "W is cut in two: {records:#?}");
    assert_eq!(slices[0].same_blob_as, None);
    assert_eq!(slices[1].same_blob_as, Some(slices[0].id));
    assert!(slices[0].counted() && !slices[1].counted());

    let a = Mover {
        from: 40,
        to: 80,
        ..Mover::ped(400.0, 100.0, 0.0, 0.0)
    };
    let b = Mover {
        from: 40,
        to: 80,
        ..Mover::ped(410.0, 100.0, 0.5, 0.0)
    };
    let (_, records, counts) = run_coloured_records(&p, &[walker, a, b], &[3, 48, 12], 80);
    assert_eq!(counts.pedestrian, 3, "{records:#?}");
    assert!(records.iter().all(|r| r.same_blob_as.is_none()));
    assert_eq!(
        records
            .iter()
            .filter(|r| r.confirmed && r.first_frame_idx == 40)
            .count(),
        2,
        "A and B are cut apart in their first frame: {records:#?}"
    );
}
