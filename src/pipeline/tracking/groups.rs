//! Merges and splits (`merge_split`): groups of objects hidden in one blob (see the module
//! documentation of [`crate::pipeline::tracking`]).

use super::assignment::{assign, box_dist, dist};
use super::axes::frame_box;
use super::records::{GroupLink, HiddenObject, TrajectoryPoint};
use super::tracker::{finish_record, Track, Tracker};
use crate::pipeline::blobs::{BBox, Blob};
use crate::pipeline::classify::classify;

/// Detections an object needs before it can form a new group with another one (see the module
/// documentation). Joining an existing group needs only one.
pub const MIN_DETECTIONS_TO_GROUP: usize = 3;

/// At a split, a child is given a blob only if their areas differ by at most this factor (a
/// small fragment near a group is not one of its children coming out).
pub const MAX_SPLIT_AREA_RATIO: f64 = 4.0;

/// `c` moved the least to put a box of size `inner` centred on it inside `outer` (the centre of
/// `outer` on an axis where `inner` is the bigger).
fn clamp_into(c: (f64, f64), inner: &BBox, outer: &BBox) -> (f64, f64) {
    let axis = |v: f64, half: f64, lo: f64, len: f64| {
        let (a, b) = (lo + half, lo + len - half);
        if a > b {
            lo + len / 2.0
        } else {
            v.clamp(a, b)
        }
    };
    (
        axis(c.0, inner.w / 2.0, outer.x, outer.w),
        axis(c.1, inner.h / 2.0, outer.y, outer.h),
    )
}

impl Tracker {
    /// Hides the object `child` in the group `parent` from frame `frame_idx` on.
    pub(super) fn link(&mut self, parent: u32, child: u32, frame_idx: usize) {
        let link = GroupLink {
            parent,
            child,
            merged_frame_idx: frame_idx,
            split_frame_idx: None,
        };
        if let Some(p) = self.index_of(parent) {
            let g = &mut self.live[p];
            g.members.push(child);
            if !g.record.children.contains(&child) {
                g.record.children.push(child);
            }
            g.record.links.push(link);
        }
        if let Some(c) = self.index_of(child) {
            let t = &mut self.live[c];
            t.hidden_in = Some(parent);
            if !t.record.parents.contains(&parent) {
                t.record.parents.push(parent);
            }
            t.record.links.push(link);
        }
    }

    /// Takes `child` out of the group `parent` in frame `frame_idx` (it is visible again).
    pub(super) fn unlink(&mut self, parent: u32, child: u32, frame_idx: usize) {
        let close = |links: &mut Vec<GroupLink>| {
            if let Some(l) = links
                .iter_mut()
                .rev()
                .find(|l| l.parent == parent && l.child == child && l.split_frame_idx.is_none())
            {
                l.split_frame_idx = Some(frame_idx);
            }
        };
        if let Some(p) = self.index_of(parent) {
            let g = &mut self.live[p];
            g.members.retain(|&m| m != child);
            close(&mut g.record.links);
        }
        if let Some(c) = self.index_of(child) {
            let t = &mut self.live[c];
            if t.hidden_in == Some(parent) {
                t.hidden_in = None;
            }
            close(&mut t.record.links);
        }
    }

    /// A new group from blob `d` with the visible objects `members` (indices into `live`) as
    /// its children; its velocity is their mean. Returns its id.
    pub(super) fn new_group(&mut self, frame_idx: usize, d: &Blob, members: &[usize]) -> u32 {
        let mut group = self.new_track(
            frame_idx,
            d,
            classify(&frame_box(self.params.frame_axes, &d.bbox), &self.params),
            true,
        );
        let n = members.len().max(1) as f64;
        let (mut vx, mut vy) = (0.0, 0.0);
        for &i in members {
            let (ax, ay) = self.live[i].est.velocity();
            vx += ax / n;
            vy += ay / n;
        }
        group.est.state[2] = vx;
        group.est.state[3] = vy;
        let gid = group.id();
        let ids: Vec<u32> = members.iter().map(|&i| self.live[i].id()).collect();
        self.live.push(group);
        for id in ids {
            self.link(gid, id, frame_idx);
        }
        gid
    }

    /// Merges: two or more visible objects whose predictions are within `merge_distance` of a
    /// bigger blob's centroid or inside its box, that blob being the nearest for each of them.
    pub(super) fn merges(
        &mut self,
        frame_idx: usize,
        dets: &[Blob],
        det_used: &mut [bool],
        detected: &mut Vec<u32>,
    ) {
        // How near a prediction is to a blob: distance to its box, then to its centroid.
        let nearness = |p: (f64, f64), o: &Blob| (box_dist(&o.bbox, p), dist(p, o.centroid));
        for (j, d) in dets.iter().enumerate() {
            if det_used[j] {
                continue;
            }
            let members: Vec<usize> = (0..self.live.len())
                .filter(|&i| {
                    let t = &self.live[i];
                    if t.hidden_in.is_some() || detected.contains(&t.id()) || t.area >= d.area {
                        return false;
                    }
                    let p = t.predicted;
                    if dist(p, d.centroid) > self.merge_distance && box_dist(&d.bbox, p) > 0.0 {
                        return false;
                    }
                    // d must be the nearest unused blob to this prediction.
                    let near = nearness(p, d);
                    !dets
                        .iter()
                        .enumerate()
                        .any(|(k, o)| k != j && !det_used[k] && nearness(p, o) < near)
                })
                .collect();
            if members.len() < 2 {
                continue;
            }
            // The group with the most children takes the others in.
            let absorber = members
                .iter()
                .copied()
                .filter(|&i| self.live[i].record.is_group)
                .max_by_key(|&i| {
                    (
                        self.live[i].members.len(),
                        std::cmp::Reverse(self.live[i].id()),
                    )
                });
            match absorber {
                Some(a) => {
                    let gid = self.live[a].id();
                    let others: Vec<u32> = members
                        .iter()
                        .filter(|&&i| i != a)
                        .map(|&i| self.live[i].id())
                        .collect();
                    for id in others {
                        self.link(gid, id, frame_idx);
                    }
                    self.apply_detection(a, frame_idx, d);
                    detected.push(gid);
                }
                None => {
                    if members
                        .iter()
                        .any(|&i| self.live[i].shapes.len() < MIN_DETECTIONS_TO_GROUP)
                    {
                        continue;
                    }
                    let gid = self.new_group(frame_idx, d, &members);
                    detected.push(gid);
                }
            }
            det_used[j] = true;
        }
    }

    /// Splits: two or more smaller blobs near a group's predicted box.
    pub(super) fn splits(
        &mut self,
        frame_idx: usize,
        dets: &[Blob],
        det_used: &mut [bool],
        detected: &mut Vec<u32>,
    ) {
        let groups: Vec<u32> = self
            .live
            .iter()
            .filter(|t| t.record.is_group && t.hidden_in.is_none())
            .map(|t| t.id())
            .collect();
        for gid in groups {
            let Some(gi) = self.index_of(gid) else {
                continue;
            };
            if detected.contains(&gid) {
                continue;
            }
            let members: Vec<usize> = self.live[gi]
                .members
                .iter()
                .filter_map(|&c| self.index_of(c))
                .collect();
            if members.is_empty() {
                continue;
            }
            let pieces = self.split_pieces(gi, &members, dets, det_used, detected);
            if pieces.len() < 2 {
                continue;
            }
            let Some(by_piece) = self.children_by_piece(&members, &pieces, dets) else {
                continue;
            };
            self.apply_split(
                gid, gi, frame_idx, &pieces, &by_piece, dets, det_used, detected,
            );
        }
    }

    /// The blobs that may be pieces of group `gi` (index into `live`) with children `members`:
    /// smaller than its last blob, within `merge_distance` of its predicted box, and not
    /// predicted better by another visible object.
    fn split_pieces(
        &self,
        gi: usize,
        members: &[usize],
        dets: &[Blob],
        det_used: &[bool],
        detected: &[u32],
    ) -> Vec<usize> {
        let g = &self.live[gi];
        let gid = g.id();
        let gbox = g.bbox.centered_at(g.predicted.0, g.predicted.1);
        let garea = g.area;
        let w = self.search_window;
        (0..dets.len())
            .filter(|&j| {
                let c = dets[j].centroid;
                if det_used[j] || dets[j].area >= garea || box_dist(&gbox, c) > self.merge_distance
                {
                    return false;
                }
                // A blob another visible object predicts better is that object's.
                let own = members
                    .iter()
                    .map(|&i| dist(self.live[i].predicted, c))
                    .fold(f64::INFINITY, f64::min);
                !self.live.iter().any(|t| {
                    let p = t.predicted;
                    t.id() != gid
                        && t.hidden_in.is_none()
                        && !detected.contains(&t.id())
                        && (p.0 - c.0).abs() <= w
                        && (p.1 - c.1).abs() <= w
                        && dist(p, c) < own
                })
            })
            .collect()
    }

    /// The children of a group given to the pieces (optimal assignment on predicted position
    /// and size; children left over go with the piece that suits them best): for each piece
    /// used, (its index in `pieces`, the children's indices into `live`). `None` unless at
    /// least two pieces get a child.
    fn children_by_piece(
        &self,
        members: &[usize],
        pieces: &[usize],
        dets: &[Blob],
    ) -> Option<Vec<(usize, Vec<usize>)>> {
        let cost = |m: usize, p: usize| {
            let (t, d) = (&self.live[members[m]], &dets[pieces[p]]);
            let diag = t.bbox.w.hypot(t.bbox.h).max(1.0);
            let size = (f64::from(t.area.max(1)) / f64::from(d.area.max(1)))
                .ln()
                .abs();
            dist(t.predicted, d.centroid) / diag + size
        };
        let max_size = MAX_SPLIT_AREA_RATIO.ln();
        let pairs = assign(members.len(), pieces.len(), |m, p| {
            let (a, b) = (self.live[members[m]].area, dets[pieces[p]].area);
            let size = (f64::from(a.max(1)) / f64::from(b.max(1))).ln().abs();
            (size <= max_size).then(|| cost(m, p))
        });
        let mut piece_of: Vec<Option<usize>> = vec![None; members.len()];
        for &(m, p) in &pairs {
            piece_of[m] = Some(p);
        }
        let mut used: Vec<usize> = pairs.iter().map(|&(_, p)| p).collect();
        used.sort_unstable();
        used.dedup();
        if used.len() < 2 {
            return None;
        }
        // Children left over go with the blob that suits them best.
        for (m, slot) in piece_of.iter_mut().enumerate() {
            if slot.is_none() {
                *slot = used
                    .iter()
                    .copied()
                    .min_by(|&a, &b| cost(m, a).total_cmp(&cost(m, b)));
            }
        }
        Some(
            used.iter()
                .map(|&p| {
                    let ms = (0..members.len())
                        .filter(|&m| piece_of[m] == Some(p))
                        .map(|m| members[m])
                        .collect();
                    (p, ms)
                })
                .collect(),
        )
    }

    /// Carries out a split of group `gid` (index `gi` into `live`): the piece keeping the most
    /// children (at least two) continues the group; a piece with one child revives it, one with
    /// several makes a new group; the group ends when no piece keeps two of its children.
    #[allow(clippy::too_many_arguments)]
    fn apply_split(
        &mut self,
        gid: u32,
        gi: usize,
        frame_idx: usize,
        pieces: &[usize],
        by_piece: &[(usize, Vec<usize>)],
        dets: &[Blob],
        det_used: &mut [bool],
        detected: &mut Vec<u32>,
    ) {
        // The blob keeping the most children (at least two) continues the group.
        let keep = by_piece
            .iter()
            .enumerate()
            .filter(|(_, (_, ms))| ms.len() >= 2)
            .max_by_key(|&(k, (_, ms))| (ms.len(), std::cmp::Reverse(k)))
            .map(|(k, _)| k);
        for (k, (p, ms)) in by_piece.iter().enumerate() {
            let j = pieces[*p];
            det_used[j] = true;
            if Some(k) == keep {
                self.apply_detection(gi, frame_idx, &dets[j]);
                detected.push(gid);
                continue;
            }
            let ids: Vec<u32> = ms.iter().map(|&i| self.live[i].id()).collect();
            for &id in &ids {
                self.unlink(gid, id, frame_idx);
            }
            if let [i] = ms[..] {
                self.revive(i, frame_idx, &dets[j]);
                detected.push(ids[0]);
            } else {
                // Several children in one blob that is not the group's: a new group.
                let nid = self.new_group(frame_idx, &dets[j], ms);
                detected.push(nid);
            }
        }
        if keep.is_none() {
            if let Some(gi) = self.index_of(gid) {
                let g = self.live.remove(gi);
                self.finished.push(finish_record(g));
            }
        }
    }

    /// Each hidden child's state, box and trajectory point: its own prediction, kept inside its
    /// group's box (groups in groups first).
    pub(super) fn place_hidden(&mut self, frame_idx: usize) {
        let depth = |t: &Track| {
            let mut d = 0;
            let mut p = t.hidden_in;
            while let Some(id) = p {
                d += 1;
                if d > self.live.len() {
                    break;
                }
                p = self
                    .live
                    .iter()
                    .find(|o| o.id() == id)
                    .and_then(|o| o.hidden_in);
            }
            d
        };
        let mut order: Vec<(usize, usize)> = (0..self.live.len())
            .filter(|&i| self.live[i].hidden_in.is_some())
            .map(|i| (depth(&self.live[i]), i))
            .collect();
        order.sort_unstable();
        for (_, i) in order {
            let Some(parent) = self.live[i].hidden_in.and_then(|p| self.index_of(p)) else {
                // Cannot happen (a group's children leave or end with it); if it did, the
                // object would be visible again rather than hidden for ever.
                self.live[i].hidden_in = None;
                continue;
            };
            let outer = self.live[parent].bbox;
            let t = &mut self.live[i];
            let (x, y) = clamp_into(t.est.position(), &t.bbox, &outer);
            t.est.state[0] = x;
            t.est.state[1] = y;
            t.bbox = t.bbox.centered_at(x, y);
            t.record.trajectory.push(TrajectoryPoint {
                frame_idx,
                x,
                y,
                detected: false,
            });
        }
    }

    /// The objects (not groups) hidden in group `gid`, at any depth.
    pub(super) fn hidden_in_group(&self, gid: u32) -> Vec<HiddenObject> {
        let mut out = Vec::new();
        let mut groups = vec![gid];
        let mut seen = 0;
        while let Some(g) = groups.pop() {
            seen += 1;
            if seen > self.live.len() + 1 {
                break;
            }
            for t in self.live.iter().filter(|t| t.hidden_in == Some(g)) {
                if t.record.is_group {
                    groups.push(t.id());
                } else {
                    out.push(HiddenObject {
                        id: t.id(),
                        class: t.record.class,
                        bbox: t.bbox,
                    });
                }
            }
        }
        out.sort_by_key(|h| h.id);
        out
    }
}
