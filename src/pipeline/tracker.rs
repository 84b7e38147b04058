//! Tracking (§3), occlusion handling (§4), recognition at first detection (§5) and counting (§6).
//!
//! Each frame:
//! 1. every live object is predicted with its Kalman filter;
//! 2. with `merge_split` on, splits and then merges are found first (see below);
//! 3. detections are associated with predictions inside each prediction's square search window
//!    (half-size `search_window`, on the bounding-box centre). Where several detections fall in a
//!    window, or several windows hold one detection, the association is the optimal one-to-one
//!    assignment (most pairs, then least total distance) — the paper only says "a detection found
//!    there corresponds";
//! 4. an associated object is updated with the detection's centre and takes its box;
//! 5. an object not detected takes its prediction as its state and increments its NotDetected
//!    counter; after `max_missed` consecutive misses it is deleted from the live list and kept,
//!    with its whole trajectory, in the list of all objects;
//! 6. every detection left over starts a new object, recognised from its box and counted.
//!
//! # Merges and splits (`merge_split`, off by default as in the paper's final system)
//!
//! A *group* is an object standing for several objects hidden in one blob, its *children*
//! (any number of them; a child may itself be a group). Groups are tracked like any object
//! (Kalman filter, search window, deletion) but are neither recognised nor counted. Children
//! are not shown while hidden; each keeps its own Kalman filter, which goes on predicting with
//! the child's velocity from before the merge, the predicted centre kept inside its group's box
//! (so a child that crosses its partner inside the group comes out on the far side).
//!
//! - **Merge.** Two or more visible objects not yet associated this frame whose predicted
//!   centres are within `merge_distance` of the centroid of one bigger blob, or inside that
//!   blob's box, and for each of which that blob is the nearest: if one of them is a group
//!   (the one with most children), it takes the others in as further children and follows the
//!   blob — so a newly appeared object walking into a group, or a group into a group, keeps its
//!   identity (nothing is flattened). Otherwise a new group is made from the blob, with those
//!   objects as its children, if each of them has been detected at least
//!   [`MIN_DETECTIONS_TO_GROUP`] times (a one-frame fragment of an object re-joining it is not a
//!   merge).
//! - **Split.** Two or more blobs, each smaller than the group's last blob, whose centroids lie
//!   within `merge_distance` of the group's predicted box (a blob that another visible object
//!   predicts better is left to that object). The children are given those blobs by an optimal
//!   one-to-one assignment on predicted position (distance over the child's box diagonal) and
//!   size (|ln| of the area ratio, the paper's area metric; pairs whose areas differ by more
//!   than [`MAX_SPLIT_AREA_RATIO`] are not made); it is a split when at least two blobs get a
//!   child. Children left over (more children than blobs) go with the blob that suits them best. A blob with one child: that child is
//!   detected there again, with its old id. A blob with several: they stay a group — the one
//!   with the most children continues the old group (a partial split: one child of three leaves,
//!   the other two stay the group), any other becomes a new group. The old group ends when no
//!   blob keeps two of its children. Blobs with no child are left to the usual association
//!   (and become new objects).
//!
//! Every merge and split is kept as a [`GroupLink`] (group, child, frame of the merge, frame
//! of the split) in both objects' [`ObjectRecord::links`]; [`ObjectRecord::children`] and
//! [`ObjectRecord::parents`] list the ids ([`links_at`] gives every link of a frame). In each
//! frame, a visible group's [`TrackObservation::children`] are its children then (direct ones:
//! a child may be a group) and [`TrackObservation::hidden`] every object hidden in it at any
//! depth, with its estimated box (what to draw the group-to-child links to).

use super::blobs::{BBox, Blob};
use super::classify::classify;
use super::kalman::{Estimate, KalmanModel};
use crate::class::Class;
use crate::params::Params;
use pathfinding::kuhn_munkres::kuhn_munkres;
use pathfinding::matrix::Matrix;
use serde::{Deserialize, Serialize};

/// Detections an object needs before it can form a new group with another one (see the module
/// documentation). Joining an existing group needs only one.
pub const MIN_DETECTIONS_TO_GROUP: usize = 3;

/// At a split, a child is given a blob only if their areas differ by at most this factor (a
/// small fragment near a group is not one of its children coming out).
pub const MAX_SPLIT_AREA_RATIO: f64 = 4.0;

/// One object as seen in one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackObservation {
    /// 1-based object id.
    pub id: u32,
    pub class: Class,
    /// The detected box, or, when not detected, the last box centred on the prediction.
    pub bbox: BBox,
    /// Whether a detection was associated with the object in this frame.
    pub detected: bool,
    /// The Kalman prediction for this frame (before the update).
    pub predicted: (f64, f64),
    /// Estimated velocity after this frame, px/frame.
    pub velocity: (f64, f64),
    /// Consecutive frames without detection, this one included.
    pub missed: u32,
    /// Area of the last associated detection, px.
    pub area: u32,
    /// For a group (merged objects): the ids of the children hidden in it in this frame (a
    /// child may itself be a group).
    pub children: Vec<u32>,
    pub is_group: bool,
    /// For a group: every object (not group) hidden in it, at any depth, with its estimated box
    /// in this frame (its own prediction kept inside the group's box). Empty otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub hidden: Vec<HiddenObject>,
}

/// An object hidden in a group, as estimated in one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HiddenObject {
    pub id: u32,
    pub class: Class,
    /// Its last detected box, centred on its estimated centre.
    pub bbox: BBox,
}

/// One point of an object's trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// 0-based frame index.
    pub frame_idx: usize,
    /// The centre of the object's box (measured, or the prediction when not detected; for a
    /// child hidden in a group, its prediction kept inside the group's box).
    pub x: f64,
    pub y: f64,
    pub detected: bool,
}

/// One stay of a child in a group: who, and from which frame to which.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct GroupLink {
    /// The group's id.
    pub parent: u32,
    /// The child's id.
    pub child: u32,
    /// 0-based index of the frame of the merge (the first frame the child is hidden in the group).
    pub merged_frame_idx: usize,
    /// 0-based index of the frame the child left the group (it was detected on its own again,
    /// or moved to another group in a partial split); `None` while it is in it, and when the
    /// group ended (deleted, or the end of the clip) with the child inside.
    pub split_frame_idx: Option<usize>,
}

impl GroupLink {
    /// Whether the child is in the group in frame `frame_idx` (0-based).
    pub fn active_at(&self, frame_idx: usize) -> bool {
        self.merged_frame_idx <= frame_idx && self.split_frame_idx.is_none_or(|s| frame_idx < s)
    }
}

/// An object over its whole life.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectRecord {
    pub id: u32,
    pub class: Class,
    /// 0-based index of the frame of its first and of its last detection.
    pub first_frame_idx: usize,
    pub last_frame_idx: usize,
    /// Box of the first detection (the one its class was decided from).
    pub first_bbox: BBox,
    /// Every frame from the first to the last detection.
    pub trajectory: Vec<TrajectoryPoint>,
    pub is_group: bool,
    /// A group's children: the ids of every object that was merged into it, in order.
    pub children: Vec<u32>,
    /// The groups this object was merged into, in order.
    pub parents: Vec<u32>,
    /// The merges and splits it took part in: for a group, one link per stay of a child in it;
    /// for a child, one per stay in a group. Empty without `merge_split`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub links: Vec<GroupLink>,
}

impl ObjectRecord {
    /// A group's children in frame `frame_idx` (0-based), from its links.
    pub fn children_at(&self, frame_idx: usize) -> Vec<u32> {
        self.links
            .iter()
            .filter(|l| l.parent == self.id && l.active_at(frame_idx))
            .map(|l| l.child)
            .collect()
    }

    /// The group this object is hidden in in frame `frame_idx` (0-based), if any.
    pub fn parent_at(&self, frame_idx: usize) -> Option<u32> {
        self.links
            .iter()
            .find(|l| l.child == self.id && l.active_at(frame_idx))
            .map(|l| l.parent)
    }
}

/// Every group-to-child link active in frame `frame_idx` (0-based), over a run's objects:
/// what to draw between a group and its hidden children.
pub fn links_at(objects: &[ObjectRecord], frame_idx: usize) -> Vec<GroupLink> {
    objects
        .iter()
        .filter(|r| r.is_group)
        .flat_map(|r| {
            r.links
                .iter()
                .filter(move |l| l.parent == r.id && l.active_at(frame_idx))
                .copied()
        })
        .collect()
}

/// Number of objects counted per class.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counts {
    pub car: u32,
    pub bike: u32,
    pub pedestrian: u32,
}

impl Counts {
    pub fn get(&self, class: Class) -> u32 {
        match class {
            Class::Car => self.car,
            Class::Bike => self.bike,
            Class::Pedestrian => self.pedestrian,
        }
    }

    pub(crate) fn add(&mut self, class: Class) {
        match class {
            Class::Car => self.car += 1,
            Class::Bike => self.bike += 1,
            Class::Pedestrian => self.pedestrian += 1,
        }
    }

    fn remove(&mut self, class: Class) {
        match class {
            Class::Car => self.car = self.car.saturating_sub(1),
            Class::Bike => self.bike = self.bike.saturating_sub(1),
            Class::Pedestrian => self.pedestrian = self.pedestrian.saturating_sub(1),
        }
    }

    pub fn total(&self) -> u32 {
        self.car + self.bike + self.pedestrian
    }
}

#[derive(Debug, Clone)]
struct Track {
    record: ObjectRecord,
    est: Estimate,
    predicted: (f64, f64),
    bbox: BBox,
    area: u32,
    missed: u32,
    /// The group this object is hidden in, while merged.
    hidden_in: Option<u32>,
    /// A group's children hidden in it now (ids).
    members: Vec<u32>,
    /// The shape of each of its detections (for recognition over time).
    shapes: Vec<super::classify::Shape>,
}

impl Track {
    fn id(&self) -> u32 {
        self.record.id
    }

    fn observation(&self, detected: bool) -> TrackObservation {
        TrackObservation {
            id: self.record.id,
            class: self.record.class,
            bbox: self.bbox,
            detected,
            predicted: self.predicted,
            velocity: self.est.velocity(),
            missed: self.missed,
            area: self.area,
            children: self.members.clone(),
            is_group: self.record.is_group,
            hidden: Vec::new(),
        }
    }
}

/// The multi-object tracker: live objects, the list of all finished objects, the counts.
#[derive(Debug, Clone)]
pub struct Tracker {
    model: KalmanModel,
    search_window: f64,
    max_missed: u32,
    merge_split: bool,
    merge_distance: f64,
    params: Params,
    next_id: u32,
    live: Vec<Track>,
    finished: Vec<ObjectRecord>,
    counts: Counts,
}

fn dist(a: (f64, f64), b: (f64, f64)) -> f64 {
    ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt()
}

/// Distance from a point to a box (0 inside or on it).
fn box_dist(b: &BBox, p: (f64, f64)) -> f64 {
    let dx = (b.x - p.0).max(p.0 - (b.x + b.w)).max(0.0);
    let dy = (b.y - p.1).max(p.1 - (b.y + b.h)).max(0.0);
    dx.hypot(dy)
}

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

/// Optimal one-to-one assignment: `feasible(i, j)` gives a cost or `None`; returns pairs that
/// maximise the number of matches and then minimise the total cost.
pub fn assign(
    rows: usize,
    cols: usize,
    cost: impl Fn(usize, usize) -> Option<f64>,
) -> Vec<(usize, usize)> {
    if rows == 0 || cols == 0 {
        return Vec::new();
    }
    const BIG: i64 = 1_000_000_000_000;
    let n = rows.max(cols);
    let mut m = Matrix::new(n, n, 0i64);
    let mut any = false;
    for i in 0..rows {
        for j in 0..cols {
            if let Some(c) = cost(i, j) {
                let c = (c.max(0.0) * 1000.0).round().min(1e9) as i64;
                m[(i, j)] = BIG - c;
                any = true;
            }
        }
    }
    if !any {
        return Vec::new();
    }
    let (_, cols_of_rows) = kuhn_munkres(&m);
    cols_of_rows
        .into_iter()
        .enumerate()
        .filter(|&(i, j)| i < rows && j < cols && m[(i, j)] > 0)
        .collect()
}

impl Tracker {
    /// A tracker with no objects.
    pub fn new(params: &Params) -> Self {
        Self {
            model: KalmanModel::from_params(params),
            search_window: params.search_window,
            max_missed: params.max_missed,
            merge_split: params.merge_split,
            merge_distance: params.merge_distance,
            params: params.clone(),
            next_id: 1,
            live: Vec::new(),
            finished: Vec::new(),
            counts: Counts::default(),
        }
    }

    /// Objects counted so far, per class.
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// Number of live objects (visible or hidden in a group).
    pub fn live_count(&self) -> usize {
        self.live.len()
    }

    fn index_of(&self, id: u32) -> Option<usize> {
        self.live.iter().position(|t| t.id() == id)
    }

    /// One frame: predict, associate, update, delete, create. Returns every visible object.
    pub fn step(&mut self, frame_idx: usize, detections: &[Blob]) -> Vec<TrackObservation> {
        for t in &mut self.live {
            t.est = self.model.predict(&t.est);
            t.predicted = t.est.position();
        }
        let mut det_used = vec![false; detections.len()];
        // Ids of the objects detected in this frame.
        let mut detected_ids: Vec<u32> = Vec::new();

        if self.merge_split {
            self.splits(frame_idx, detections, &mut det_used, &mut detected_ids);
            self.merges(frame_idx, detections, &mut det_used, &mut detected_ids);
        }

        // Association inside the search windows.
        let rows: Vec<usize> = (0..self.live.len())
            .filter(|&i| {
                self.live[i].hidden_in.is_none() && !detected_ids.contains(&self.live[i].id())
            })
            .collect();
        let cols: Vec<usize> = (0..detections.len()).filter(|&j| !det_used[j]).collect();
        let w = self.search_window;
        let pairs = assign(rows.len(), cols.len(), |r, c| {
            let p = self.live[rows[r]].predicted;
            let d = detections[cols[c]].bbox.center();
            ((p.0 - d.0).abs() <= w && (p.1 - d.1).abs() <= w).then(|| dist(p, d))
        });
        for (r, c) in pairs {
            let (i, j) = (rows[r], cols[c]);
            det_used[j] = true;
            self.apply_detection(i, frame_idx, &detections[j]);
            detected_ids.push(self.live[i].id());
        }

        // Objects not detected: coast on the prediction; delete after max_missed misses.
        let mut observations = Vec::new();
        let mut deleted_groups = Vec::new();
        for t in &mut self.live {
            let detected = detected_ids.contains(&t.id());
            if !detected {
                t.missed += 1;
                if t.hidden_in.is_none() {
                    t.bbox = t.bbox.centered_at(t.predicted.0, t.predicted.1);
                    t.record.trajectory.push(TrajectoryPoint {
                        frame_idx,
                        x: t.predicted.0,
                        y: t.predicted.1,
                        detected: false,
                    });
                }
            }
            if t.hidden_in.is_none() {
                observations.push(t.observation(detected));
            }
        }
        if self.merge_split {
            self.place_hidden(frame_idx);
            for o in observations.iter_mut().filter(|o| o.is_group) {
                o.hidden = self.hidden_in_group(o.id);
            }
        }
        let max_missed = self.max_missed;
        let mut i = 0;
        while i < self.live.len() {
            let t = &self.live[i];
            if t.hidden_in.is_none() && t.missed >= max_missed {
                let t = self.live.remove(i);
                if t.record.is_group {
                    deleted_groups.push(t.id());
                }
                self.finished.push(finish_record(t));
            } else {
                i += 1;
            }
        }
        // Children of a deleted group end with it (and theirs, for a group in a group).
        while let Some(g) = deleted_groups.pop() {
            let mut i = 0;
            while i < self.live.len() {
                if self.live[i].hidden_in == Some(g) {
                    let t = self.live.remove(i);
                    if t.record.is_group {
                        deleted_groups.push(t.id());
                    }
                    self.finished.push(finish_record(t));
                } else {
                    i += 1;
                }
            }
        }

        // New objects.
        for (j, d) in detections.iter().enumerate() {
            if det_used[j] {
                continue;
            }
            let class = classify(&d.bbox, &self.params);
            self.counts.add(class);
            let t = self.new_track(frame_idx, d, class, false);
            self.live.push(t);
            let i = self.live.len() - 1;
            self.revise_class(i);
            observations.push(self.live[i].observation(true));
        }
        observations
    }

    fn new_track(&mut self, frame_idx: usize, d: &Blob, class: Class, is_group: bool) -> Track {
        let id = self.next_id;
        self.next_id += 1;
        let (cx, cy) = d.bbox.center();
        let est = self.model.initial(cx, cy);
        Track {
            record: ObjectRecord {
                id,
                class,
                first_frame_idx: frame_idx,
                last_frame_idx: frame_idx,
                first_bbox: d.bbox,
                trajectory: vec![TrajectoryPoint {
                    frame_idx,
                    x: cx,
                    y: cy,
                    detected: true,
                }],
                is_group,
                children: Vec::new(),
                parents: Vec::new(),
                links: Vec::new(),
            },
            est,
            predicted: (cx, cy),
            bbox: d.bbox,
            area: d.area,
            missed: 0,
            hidden_in: None,
            members: Vec::new(),
            shapes: vec![super::classify::Shape::of(&d.bbox, d.area)],
        }
    }

    /// Recognition over time: with `classify_after`, the class is revised from the shapes of the
    /// object's detections so far, and the counts follow the revision.
    fn revise_class(&mut self, i: usize) {
        let t = &mut self.live[i];
        if t.record.is_group {
            return;
        }
        if let Some(c) = super::classify::classify_over_time(&t.shapes, &self.params) {
            if c != t.record.class {
                self.counts.remove(t.record.class);
                self.counts.add(c);
                t.record.class = c;
            }
        }
    }

    fn apply_detection(&mut self, i: usize, frame_idx: usize, d: &Blob) {
        let c = d.bbox.center();
        let t = &mut self.live[i];
        t.est = self
            .model
            .update(&t.est, c)
            .unwrap_or_else(|| self.model.initial(c.0, c.1));
        t.bbox = d.bbox;
        t.area = d.area;
        t.missed = 0;
        t.shapes.push(super::classify::Shape::of(&d.bbox, d.area));
        t.record.last_frame_idx = frame_idx;
        t.record.trajectory.push(TrajectoryPoint {
            frame_idx,
            x: c.0,
            y: c.1,
            detected: true,
        });
        self.revise_class(i);
    }

    /// A child detected on its own again after a split: a fresh filter at the blob's centre,
    /// keeping its velocity.
    fn revive(&mut self, i: usize, frame_idx: usize, d: &Blob) {
        let (cx, cy) = d.bbox.center();
        let velocity = self.live[i].est.velocity();
        let mut est = self.model.initial(cx, cy);
        est.state[2] = velocity.0;
        est.state[3] = velocity.1;
        let t = &mut self.live[i];
        t.hidden_in = None;
        t.est = est;
        t.bbox = d.bbox;
        t.area = d.area;
        t.missed = 0;
        t.shapes.push(super::classify::Shape::of(&d.bbox, d.area));
        t.record.last_frame_idx = frame_idx;
        t.record.trajectory.push(TrajectoryPoint {
            frame_idx,
            x: cx,
            y: cy,
            detected: true,
        });
        self.revise_class(i);
    }

    /// Hides the object `child` in the group `parent` from frame `frame_idx` on.
    fn link(&mut self, parent: u32, child: u32, frame_idx: usize) {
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
    fn unlink(&mut self, parent: u32, child: u32, frame_idx: usize) {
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
    fn new_group(&mut self, frame_idx: usize, d: &Blob, members: &[usize]) -> u32 {
        let mut group = self.new_track(frame_idx, d, classify(&d.bbox, &self.params), true);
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
    fn merges(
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
    fn splits(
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
            let g = &self.live[gi];
            let gbox = g.bbox.centered_at(g.predicted.0, g.predicted.1);
            let garea = g.area;
            let members: Vec<usize> = g.members.iter().filter_map(|&c| self.index_of(c)).collect();
            if members.is_empty() {
                continue;
            }
            let w = self.search_window;
            let pieces: Vec<usize> = (0..dets.len())
                .filter(|&j| {
                    let c = dets[j].centroid;
                    if det_used[j]
                        || dets[j].area >= garea
                        || box_dist(&gbox, c) > self.merge_distance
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
                .collect();
            if pieces.len() < 2 {
                continue;
            }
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
                continue;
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
            let by_piece: Vec<(usize, Vec<usize>)> = used
                .iter()
                .map(|&p| {
                    let ms = (0..members.len())
                        .filter(|&m| piece_of[m] == Some(p))
                        .map(|m| members[m])
                        .collect();
                    (p, ms)
                })
                .collect();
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
    }

    /// Each hidden child's state, box and trajectory point: its own prediction, kept inside its
    /// group's box (groups in groups first).
    fn place_hidden(&mut self, frame_idx: usize) {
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
    fn hidden_in_group(&self, gid: u32) -> Vec<HiddenObject> {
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

    /// Every object, finished or live, sorted by id, with the counts.
    pub fn finish(mut self) -> (Vec<ObjectRecord>, Counts) {
        for t in self.live.drain(..) {
            self.finished.push(finish_record(t));
        }
        self.finished.sort_by_key(|r| r.id);
        (self.finished, self.counts)
    }

    /// The objects finished so far (deleted from the live list).
    pub fn finished(&self) -> &[ObjectRecord] {
        &self.finished
    }
}

/// The record of an ended object, its trajectory cut after the last detection.
fn finish_record(t: Track) -> ObjectRecord {
    let mut r = t.record;
    let last = r.last_frame_idx;
    r.trajectory.retain(|p| p.frame_idx <= last);
    r
}
#[cfg(test)]
mod tests {
    use super::*;

    fn blob(x: f64, y: f64, w: f64, h: f64) -> Blob {
        Blob {
            area: (w * h) as u32,
            bbox: BBox::new(x, y, w, h),
            centroid: (x + w / 2.0, y + h / 2.0),
        }
    }

    /// A box moving at constant velocity, in frames `from..to`.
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

    /// Runs the tracker over the movers for `frames` frames; returns, for each mover, the ids
    /// of the visible objects whose box is exactly its box in frames where it is a blob of its
    /// own, and the tracker's records.
    fn run_movers(
        p: &Params,
        movers: &[Mover],
        frames: usize,
        mut each: impl FnMut(usize, &[TrackObservation]),
    ) -> (Vec<std::collections::BTreeSet<u32>>, Vec<ObjectRecord>) {
        let mut t = Tracker::new(p);
        let mut ids = vec![std::collections::BTreeSet::new(); movers.len()];
        for k in 0..frames {
            let present: Vec<(usize, BBox)> = movers
                .iter()
                .enumerate()
                .filter_map(|(i, m)| m.at(k).map(|b| (i, b)))
                .collect();
            let boxes: Vec<BBox> = present.iter().map(|&(_, b)| b).collect();
            let (blobs, alone) = blobs_of(&boxes);
            let obs = t.step(k, &blobs);
            for (n, &(i, b)) in present.iter().enumerate() {
                if alone[n] {
                    let o = obs.iter().find(|o| o.detected && o.bbox == b);
                    let o =
                        o.unwrap_or_else(|| panic!("frame {k}: mover {i} not detected: {obs:?}"));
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
            ..Params::default()
        }
    }

    #[test]
    fn keeps_ids_while_moving_and_counts_once() {
        let p = Params::default();
        let mut t = Tracker::new(&p);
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
            ..Params::default()
        };
        let mut t = Tracker::new(&p);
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
            ..Params::default()
        };
        let mut t = Tracker::new(&p);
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
            ..Params::default()
        };
        let mut t = Tracker::new(&p);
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
}
