//! The tracker: live objects, their frame step (predict, associate, update, delete, create)
//! and the list of all finished objects.

use super::assignment::{assign, dist};
use super::kalman::{Estimate, KalmanModel};
use super::records::{Counts, ObjectRecord, TrackObservation, TrajectoryPoint};
use crate::class::Class;
use crate::params::Params;
use crate::pipeline::blobs::{BBox, Blob};
use crate::pipeline::classify::{classify, Shape};

#[derive(Debug, Clone)]
pub(super) struct Track {
    pub(super) record: ObjectRecord,
    pub(super) est: Estimate,
    pub(super) predicted: (f64, f64),
    pub(super) bbox: BBox,
    pub(super) area: u32,
    pub(super) missed: u32,
    /// The group this object is hidden in, while merged.
    pub(super) hidden_in: Option<u32>,
    /// A group's children hidden in it now (ids).
    pub(super) members: Vec<u32>,
    /// The shape of each of its detections (for recognition over time).
    pub(super) shapes: Vec<Shape>,
}

impl Track {
    pub(super) fn id(&self) -> u32 {
        self.record.id
    }

    pub(super) fn observation(&self, detected: bool) -> TrackObservation {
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
    pub(super) model: KalmanModel,
    pub(super) search_window: f64,
    pub(super) max_missed: u32,
    pub(super) merge_split: bool,
    pub(super) merge_distance: f64,
    pub(super) params: Params,
    pub(super) next_id: u32,
    pub(super) live: Vec<Track>,
    pub(super) finished: Vec<ObjectRecord>,
    pub(super) counts: Counts,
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

    pub(super) fn index_of(&self, id: u32) -> Option<usize> {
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

    pub(super) fn new_track(
        &mut self,
        frame_idx: usize,
        d: &Blob,
        class: Class,
        is_group: bool,
    ) -> Track {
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
            shapes: vec![Shape::of(&d.bbox, d.area)],
        }
    }

    /// Recognition over time: with `classify_after`, the class is revised from the shapes of the
    /// object's detections so far, and the counts follow the revision.
    pub(super) fn revise_class(&mut self, i: usize) {
        let t = &mut self.live[i];
        if t.record.is_group {
            return;
        }
        if let Some(c) = crate::pipeline::classify::classify_over_time(&t.shapes, &self.params) {
            if c != t.record.class {
                self.counts.remove(t.record.class);
                self.counts.add(c);
                t.record.class = c;
            }
        }
    }

    pub(super) fn apply_detection(&mut self, i: usize, frame_idx: usize, d: &Blob) {
        let c = d.bbox.center();
        let t = &mut self.live[i];
        t.est = self
            .model
            .update(&t.est, c)
            .unwrap_or_else(|| self.model.initial(c.0, c.1));
        t.bbox = d.bbox;
        t.area = d.area;
        t.missed = 0;
        t.shapes.push(Shape::of(&d.bbox, d.area));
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
    pub(super) fn revive(&mut self, i: usize, frame_idx: usize, d: &Blob) {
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
        t.shapes.push(Shape::of(&d.bbox, d.area));
        t.record.last_frame_idx = frame_idx;
        t.record.trajectory.push(TrajectoryPoint {
            frame_idx,
            x: cx,
            y: cy,
            detected: true,
        });
        self.revise_class(i);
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
pub(super) fn finish_record(t: Track) -> ObjectRecord {
    let mut r = t.record;
    let last = r.last_frame_idx;
    r.trajectory.retain(|p| p.frame_idx <= last);
    r
}
