//! Tracking (§3), occlusion handling (§4), recognition at first detection (§5) and counting (§6).
//!
//! Each frame:
//! 1. every live object is predicted with its Kalman filter;
//! 2. with `merge_split` on, merges and splits are found first (see below);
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
//! Merges and splits (`merge_split`, off by default as in the paper's final system): when the
//! predicted centres of two or more objects lie within `merge_distance` of the centroid of one
//! bigger blob (and that blob is the nearest one for each), the blob becomes a new *group* object,
//! parent of those children, which are hidden (predicted, not shown) while merged. A group merging
//! with further objects takes their children too. When two or more smaller blobs lie within
//! `merge_distance` of a group's predicted centre, the group ends and its children are given
//! those blobs by the least total area difference. Groups are neither recognised nor counted.

use super::blobs::{BBox, Blob};
use super::classify::classify;
use super::kalman::{Estimate, KalmanModel};
use crate::class::Class;
use crate::params::Params;
use pathfinding::kuhn_munkres::kuhn_munkres;
use pathfinding::matrix::Matrix;
use serde::{Deserialize, Serialize};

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
    /// For a group (merged objects): the ids of its hidden children.
    pub children: Vec<u32>,
    pub is_group: bool,
}

/// One point of an object's trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// 0-based frame index.
    pub frame_idx: usize,
    /// The centre of the object's box (measured, or the prediction when not detected).
    pub x: f64,
    pub y: f64,
    pub detected: bool,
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
    /// A group's children (ids of the objects merged into it).
    pub children: Vec<u32>,
    /// The groups this object was merged into.
    pub parents: Vec<u32>,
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

    fn add(&mut self, class: Class) {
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
            children: self.record.children.clone(),
            is_group: self.record.is_group,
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

    /// One frame: predict, associate, update, delete, create. Returns every visible object.
    pub fn step(&mut self, frame_idx: usize, detections: &[Blob]) -> Vec<TrackObservation> {
        for t in &mut self.live {
            t.est = self.model.predict(&t.est);
            t.predicted = t.est.position();
        }
        let mut det_used = vec![false; detections.len()];
        // Index into `live` of the track each detection went to, with whether it was detected.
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
                t.bbox = t.bbox.centered_at(t.predicted.0, t.predicted.1);
                t.record.trajectory.push(TrajectoryPoint {
                    frame_idx,
                    x: t.predicted.0,
                    y: t.predicted.1,
                    detected: false,
                });
            }
            if t.hidden_in.is_none() {
                observations.push(t.observation(detected));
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
        // Children of a deleted group end with it.
        while let Some(g) = deleted_groups.pop() {
            let mut i = 0;
            while i < self.live.len() {
                if self.live[i].hidden_in == Some(g) {
                    let t = self.live.remove(i);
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
            },
            est,
            predicted: (cx, cy),
            bbox: d.bbox,
            area: d.area,
            missed: 0,
            hidden_in: None,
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

    /// Merges: two or more visible objects whose predictions are within `merge_distance` of a
    /// bigger blob's centroid, that blob being the nearest for each of them.
    fn merges(
        &mut self,
        frame_idx: usize,
        dets: &[Blob],
        det_used: &mut [bool],
        detected: &mut Vec<u32>,
    ) {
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
                    if dist(t.predicted, d.centroid) > self.merge_distance {
                        return false;
                    }
                    // d must be the nearest unused blob to this prediction.
                    let dj = dist(t.predicted, d.centroid);
                    !dets
                        .iter()
                        .enumerate()
                        .any(|(k, o)| k != j && !det_used[k] && dist(t.predicted, o.centroid) < dj)
                })
                .collect();
            if members.len() < 2 {
                continue;
            }
            det_used[j] = true;
            let mut group = self.new_track(frame_idx, d, classify(&d.bbox, &self.params), true);
            let gid = group.id();
            let n = members.len() as f64;
            let (mut vx, mut vy) = (0.0, 0.0);
            let mut children = Vec::new();
            for &i in &members {
                let (ax, ay) = self.live[i].est.velocity();
                vx += ax / n;
                vy += ay / n;
                if self.live[i].record.is_group {
                    // A group merging again: its children move to the new group; it ends.
                    let old = self.live[i].id();
                    for t in &mut self.live {
                        if t.hidden_in == Some(old) {
                            t.hidden_in = Some(gid);
                            t.record.parents.push(gid);
                            children.push(t.id());
                        }
                    }
                } else {
                    children.push(self.live[i].id());
                }
            }
            group.est.state[2] = vx;
            group.est.state[3] = vy;
            group.record.children = children.clone();
            let mut ended = Vec::new();
            for &i in &members {
                let t = &mut self.live[i];
                if t.record.is_group {
                    ended.push(t.id());
                } else {
                    t.hidden_in = Some(gid);
                    t.record.parents.push(gid);
                }
            }
            // Groups merged into the new one end here (their children live on in it).
            let mut k = 0;
            while k < self.live.len() {
                if ended.contains(&self.live[k].id()) {
                    let t = self.live.remove(k);
                    self.finished.push(finish_record(t));
                } else {
                    k += 1;
                }
            }
            detected.push(gid);
            self.live.push(group);
        }
    }

    /// Splits: two or more smaller blobs within `merge_distance` of a group's prediction.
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
            let Some(gi) = self.live.iter().position(|t| t.id() == gid) else {
                continue;
            };
            let (gp, garea) = (self.live[gi].predicted, self.live[gi].area);
            let blobs: Vec<usize> = (0..dets.len())
                .filter(|&j| {
                    !det_used[j]
                        && dets[j].area < garea
                        && dist(gp, dets[j].centroid) <= self.merge_distance
                })
                .collect();
            if blobs.len() < 2 {
                continue;
            }
            let children: Vec<usize> = (0..self.live.len())
                .filter(|&i| self.live[i].hidden_in == Some(gid))
                .collect();
            // The area metric of the paper; the distance to the child's own prediction breaks ties.
            let pairs = assign(children.len(), blobs.len(), |c, b| {
                let (child, blob) = (&self.live[children[c]], &dets[blobs[b]]);
                let area = (f64::from(child.area) - f64::from(blob.area)).abs();
                Some(area + 1e-3 * dist(child.predicted, blob.centroid))
            });
            for &(c, b) in &pairs {
                let (i, j) = (children[c], blobs[b]);
                det_used[j] = true;
                let d = &dets[j];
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
                detected.push(t.id());
                self.revise_class(i);
            }
            // Children without a blob reappear as missed objects.
            for &i in &children {
                if self.live[i].hidden_in == Some(gid) {
                    self.live[i].hidden_in = None;
                }
            }
            if let Some(gi) = self.live.iter().position(|t| t.id() == gid) {
                let g = self.live.remove(gi);
                self.finished.push(finish_record(g));
            }
        }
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
}
