//! The tracker: live objects, their frame step (predict, associate, update, delete, create)
//! and the list of all finished objects.

use super::appearance::Appearance;
use super::assignment::{assign, dist};
use super::axes::frame_box;
use super::kalman::{Estimate, KalmanModel};
use super::records::{Counts, ObjectRecord, TrackObservation, TrajectoryPoint};
use crate::class::Class;
use crate::params::Resolved;
use crate::pipeline::blobs::{BBox, Blob};
use crate::pipeline::classify::{classify, classify_over_time, Shape};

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
    /// Whether it is confirmed (`confirm_hits` detections; always, with the paper's 1).
    pub(super) confirmed: bool,
    /// Its running colour histogram (re-identification).
    pub(super) appearance: Appearance,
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
            confirmed: self.confirmed,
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
    pub(super) params: Resolved,
    pub(super) next_id: u32,
    pub(super) live: Vec<Track>,
    pub(super) finished: Vec<ObjectRecord>,
    pub(super) counts: Counts,
    /// Detections needed to confirm a new object.
    pub(super) confirm_hits: u32,
    /// Confirmed objects lost, waiting to be re-identified (`reid_frames`).
    pub(super) lost: Vec<Track>,
    /// The appearance of each detection of the current frame (empty when unknown).
    pub(super) appearances: Vec<Appearance>,
    /// Objects confirmed in this frame, to re-identify at its end (`reid_frames`).
    pub(super) pending_reid: Vec<u32>,
    /// One pedestrian's size across the frame, learnt (`split_wide_after`).
    pub(super) sizes: super::sizes::SizeModel,
    /// What each object that ended looked like, for linking fragments (`reid_frames`).
    pub(super) endings: std::collections::HashMap<u32, super::records::Ending>,
}

/// Weight of a new detection in an object's running colour histogram.
const APPEARANCE_RATE: f32 = 0.3;

impl Tracker {
    /// A tracker with no objects, with parameters resolved at the frames' size (its lengths
    /// in their pixels; an object through the frame's edge is gone for re-identification).
    pub fn new(params: &Resolved) -> Self {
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
            confirm_hits: params.confirm_hits,
            lost: Vec::new(),
            appearances: Vec::new(),
            sizes: Default::default(),
            pending_reid: Vec::new(),
            endings: Default::default(),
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
        self.step_with(frame_idx, detections, &[])
    }

    /// [`Tracker::step`] with each detection's appearance (for re-identification; `appearances`
    /// empty when unknown: re-identification then goes by position alone).
    pub fn step_with(
        &mut self,
        frame_idx: usize,
        detections: &[Blob],
        appearances: &[Appearance],
    ) -> Vec<TrackObservation> {
        match self.params.frame_axes {
            Some(a) => {
                let axes = super::axes::Axes::of(&a);
                let inside: Vec<Blob> = detections.iter().map(|d| axes.blob_in(d)).collect();
                let mut out = self.step_inside(frame_idx, &inside, appearances);
                out.iter_mut().for_each(|o| axes.observation_out(o));
                out
            }
            None => self.step_inside(frame_idx, detections, appearances),
        }
    }

    /// [`Tracker::step_with`] in the tracker's own coordinates (those of the frame, or with
    /// `scale_axes` on a stretched frame, [`super::axes`]).
    fn step_inside(
        &mut self,
        frame_idx: usize,
        detections: &[Blob],
        appearances: &[Appearance],
    ) -> Vec<TrackObservation> {
        let (split, sliced) = self.split_wide(detections);
        let detections: &[Blob] = split.as_deref().unwrap_or(detections);
        self.appearances = detection_appearances(appearances, &sliced, detections.len());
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
        self.associate(frame_idx, detections, &mut det_used, &mut detected_ids);
        let mut observations = self.coast(frame_idx, &detected_ids);
        if self.merge_split {
            self.place_hidden(frame_idx);
            for o in observations.iter_mut().filter(|o| o.is_group) {
                o.hidden = self.hidden_in_group(o.id);
            }
        }
        self.delete(frame_idx);
        self.age_lost(frame_idx);
        self.reidentify(frame_idx, detections, &mut det_used, &mut observations);
        self.reidentify_confirmed(&mut observations);

        // New objects.
        let mut born_slices: Vec<(u32, usize)> = Vec::new();
        for (j, d) in detections.iter().enumerate() {
            if det_used[j] {
                continue;
            }
            let class = classify(&frame_box(self.params.frame_axes, &d.bbox), &self.params);
            let mut t = self.new_track(frame_idx, d, class, false);
            t.confirmed = self.confirm_hits <= 1;
            t.record.confirmed = t.confirmed;
            if t.confirmed {
                self.counts.add(class);
            }
            if let Some(&(blob, true)) = sliced.get(j) {
                born_slices.push((t.record.id, blob));
            }
            self.live.push(t);
            let i = self.live.len() - 1;
            self.observe_appearance(i, j);
            self.revise_class(i);
            observations.push(self.live[i].observation(true));
        }
        if self.params.split_wide_after > 0 {
            self.follow_blob_mates(detections, &sliced, &born_slices);
            let slice_boxes: Vec<BBox> = sliced
                .iter()
                .zip(detections)
                .filter(|((_, s), _)| *s)
                .map(|(_, d)| d.bbox)
                .collect();
            self.learn_sizes(&observations, &slice_boxes);
        }
        observations
    }

    /// `split_wide_after`: the detections with each blob of several people side by side cut
    /// into one slice per person (see [`super::sizes`]), or `None` when none is; and for each
    /// detection then, the index of the blob it comes from and whether it is a slice.
    fn split_wide(&self, detections: &[Blob]) -> (Option<Vec<Blob>>, Vec<(usize, bool)>) {
        let after = self.params.split_wide_after as usize;
        if after == 0 || self.sizes.samples() < after {
            return (None, Vec::new());
        }
        let mut out = Vec::with_capacity(detections.len());
        let mut from = Vec::with_capacity(detections.len());
        for (j, d) in detections.iter().enumerate() {
            let n = self.sizes.people_in(&d.bbox);
            if n > 1 {
                for s in super::sizes::slices(d, n) {
                    out.push(s);
                    from.push((j, true));
                }
            } else {
                out.push(*d);
                from.push((j, false));
            }
        }
        if from.iter().all(|&(_, s)| !s) {
            return (None, Vec::new());
        }
        (Some(out), from)
    }

    /// One person's size where each confirmed pedestrian detected whole in this frame stands.
    fn learn_sizes(&mut self, observations: &[TrackObservation], slice_boxes: &[BBox]) {
        for o in observations {
            if o.detected
                && o.confirmed
                && !o.is_group
                && o.class == Class::Pedestrian
                && !slice_boxes.contains(&o.bbox)
            {
                self.sizes.add(&o.bbox);
            }
        }
    }

    /// Association inside the search windows (and, with `gate_iou`, of overlapping boxes): the
    /// optimal assignment of the visible objects not yet detected to the detections left.
    fn associate(
        &mut self,
        frame_idx: usize,
        detections: &[Blob],
        det_used: &mut [bool],
        detected_ids: &mut Vec<u32>,
    ) {
        let rows: Vec<usize> = (0..self.live.len())
            .filter(|&i| {
                self.live[i].hidden_in.is_none() && !detected_ids.contains(&self.live[i].id())
            })
            .collect();
        let cols: Vec<usize> = (0..detections.len()).filter(|&j| !det_used[j]).collect();
        let w = self.search_window;
        let (iou_weight, gate_iou) = (self.params.iou_weight, self.params.gate_iou);
        let paper = iou_weight == 0.0 && gate_iou == 0.0;
        let pairs = assign(rows.len(), cols.len(), |r, c| {
            let t = &self.live[rows[r]];
            if !self.colours_agree(t, cols[c]) {
                return None;
            }
            let p = t.predicted;
            let det = &detections[cols[c]];
            let d = det.bbox.center();
            let inside = (p.0 - d.0).abs() <= w && (p.1 - d.1).abs() <= w;
            if paper {
                return inside.then(|| dist(p, d));
            }
            let iou = t.bbox.centered_at(p.0, p.1).iou(&det.bbox);
            let gated = inside || (gate_iou > 0.0 && iou >= gate_iou);
            gated.then(|| (1.0 - iou_weight) * dist(p, d) / w + iou_weight * (1.0 - iou))
        });
        for (r, c) in pairs {
            let (i, j) = (rows[r], cols[c]);
            det_used[j] = true;
            self.apply_detection(i, frame_idx, &detections[j]);
            self.observe_appearance(i, j);
            detected_ids.push(self.live[i].id());
        }
    }

    /// Whether confirmed pedestrian `t` may take detection `j` by their colours (with
    /// `reid_frames`, colours known on both sides): no farther apart than a re-identification
    /// allows (`reid_max_distance`; its default, 0.35, is as far as a linked fragment may be,
    /// [`super::fragments::LINK_MAX_COLOUR`]; 1 accepts any colours). A person does not turn into someone
    /// dressed otherwise from one frame to the next; without this, on PETS, a passer-by took
    /// over the track of one of two people standing together (see docs/figures.md,
    /// "Identities"). Cars are left out: seen far apart in time (every 4th frame of the NGSIM
    /// freeway) their colours change with the light across the road.
    fn colours_agree(&self, t: &Track, j: usize) -> bool {
        if self.params.reid_frames == 0
            || !t.confirmed
            || t.record.class != Class::Pedestrian
            || t.appearance.is_empty()
        {
            return true;
        }
        self.appearances.get(j).is_none_or(|a| {
            a.is_empty() || t.appearance.distance(a) <= self.params.reid_max_distance
        })
    }

    /// Objects not detected coast on their prediction; every visible object's observation.
    fn coast(&mut self, frame_idx: usize, detected_ids: &[u32]) -> Vec<TrackObservation> {
        let mut observations = Vec::new();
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
        observations
    }

    /// Whether a tentative object can no longer reach `confirm_hits` detections within
    /// `confirm_window` frames of its first.
    fn hopeless(&self, t: &Track, frame_idx: usize) -> bool {
        if t.confirmed || t.record.is_group {
            return false;
        }
        let need = self.confirm_hits as usize;
        let window = (self.params.confirm_window as usize).max(need);
        let age = frame_idx + 1 - t.record.first_frame_idx.min(frame_idx);
        let hits = t.shapes.len();
        hits + window.saturating_sub(age) < need
    }

    /// Deletes the visible objects missed `max_missed` times in a row (a confirmed one is kept
    /// for re-identification with `reid_frames`) and the tentative ones that cannot be
    /// confirmed any more; the children of a deleted group end with it.
    fn delete(&mut self, frame_idx: usize) {
        let mut deleted_groups = Vec::new();
        let max_missed = self.max_missed;
        let mut i = 0;
        while i < self.live.len() {
            let t = &self.live[i];
            if t.hidden_in.is_none() && (t.missed >= max_missed || self.hopeless(t, frame_idx)) {
                let t = self.live.remove(i);
                if t.record.is_group {
                    deleted_groups.push(t.id());
                }
                if self.params.reid_frames > 0 && t.confirmed && !t.record.is_group {
                    self.lost.push(t);
                } else {
                    self.retire(t);
                }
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
                    self.retire(t);
                } else {
                    i += 1;
                }
            }
        }
    }

    /// Lost objects go on predicting (hidden); those lost for more than `reid_frames` frames end.
    fn age_lost(&mut self, frame_idx: usize) {
        let limit = self.max_missed as usize + self.params.reid_frames as usize;
        let mut i = 0;
        while i < self.lost.len() {
            if frame_idx - self.lost[i].record.last_frame_idx.min(frame_idx) > limit {
                let t = self.lost.remove(i);
                self.retire(t);
                continue;
            }
            let t = &mut self.lost[i];
            if t.record
                .trajectory
                .last()
                .is_some_and(|p| p.frame_idx < frame_idx)
            {
                t.est = self.model.predict(&t.est);
                t.predicted = t.est.position();
                t.missed += 1;
                t.bbox = t.bbox.centered_at(t.predicted.0, t.predicted.1);
                t.record.trajectory.push(TrajectoryPoint {
                    frame_idx,
                    x: t.predicted.0,
                    y: t.predicted.1,
                    detected: false,
                });
            }
            i += 1;
        }
    }

    /// The running colour histogram of object `i` takes in detection `j`'s.
    pub(super) fn observe_appearance(&mut self, i: usize, j: usize) {
        if let (Some(a), Some(t)) = (self.appearances.get(j), self.live.get_mut(i)) {
            if !t.record.is_group {
                t.appearance = t.appearance.blend(a, APPEARANCE_RATE);
            }
        }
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
                confirmed: true,
                aliases: Vec::new(),
                linked: Vec::new(),
                same_blob_as: None,
                blob_mates: Vec::new(),
            },
            est,
            predicted: (cx, cy),
            bbox: d.bbox,
            area: d.area,
            missed: 0,
            hidden_in: None,
            members: Vec::new(),
            shapes: vec![Shape::of(
                &frame_box(self.params.frame_axes, &d.bbox),
                d.area,
            )],
            confirmed: true,
            appearance: Appearance::default(),
        }
    }

    /// Recognition over time: with `classify_after`, the class is revised from the shapes of the
    /// object's detections so far, and the counts follow the revision.
    pub(super) fn revise_class(&mut self, i: usize) {
        let t = &mut self.live[i];
        if t.record.is_group {
            return;
        }
        if let Some(c) = classify_over_time(&t.shapes, &self.params) {
            if c != t.record.class {
                // Confirmed in this frame and waiting for re-identification: not counted yet
                // (it is counted at the end of the frame, in the class it has then).
                if t.confirmed && !self.pending_reid.contains(&t.record.id) {
                    self.counts.remove(t.record.class);
                    self.counts.add(c);
                }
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
        t.shapes.push(Shape::of(
            &frame_box(self.params.frame_axes, &d.bbox),
            d.area,
        ));
        t.record.last_frame_idx = frame_idx;
        t.record.trajectory.push(TrajectoryPoint {
            frame_idx,
            x: c.0,
            y: c.1,
            detected: true,
        });
        self.confirm_if_due(i);
        self.revise_class(i);
    }

    /// A tentative object with `confirm_hits` detections becomes confirmed, and is counted.
    fn confirm_if_due(&mut self, i: usize) {
        let need = self.confirm_hits as usize;
        let t = &mut self.live[i];
        if !t.confirmed && !t.record.is_group && t.shapes.len() >= need {
            t.confirmed = true;
            t.record.confirmed = true;
            if self.params.reid_frames > 0 {
                // Counted at the end of the frame unless it is an earlier object back.
                self.pending_reid.push(t.record.id);
            } else {
                self.counts.add(t.record.class);
            }
        }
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
        t.shapes.push(Shape::of(
            &frame_box(self.params.frame_axes, &d.bbox),
            d.area,
        ));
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
        let lost = std::mem::take(&mut self.lost);
        let live = std::mem::take(&mut self.live);
        for t in live.into_iter().chain(lost) {
            self.retire(t);
        }
        self.finished.sort_by_key(|r| r.id);
        if self.params.reid_frames > 0 {
            self.link_fragments();
        }
        self.count_blob_mates_once();
        if let Some(a) = self.params.frame_axes {
            let axes = super::axes::Axes::of(&a);
            self.finished.iter_mut().for_each(|r| axes.record_out(r));
        }
        (self.finished, self.counts)
    }
}

impl Tracker {
    /// An object ends: its record goes to the list of all objects (with `reid_frames`, what
    /// it looked like is kept for linking fragments).
    fn retire(&mut self, t: Track) {
        if self.params.reid_frames > 0 {
            self.note_ending(&t);
        }
        self.finished.push(finish_record(t));
    }
}

/// The appearance of each detection from those of the blobs (`appearances`, one per blob, or
/// none when unknown): with blobs cut into slices (`sliced`: each detection's blob and whether
/// it is a slice, empty when none was cut), each slice has its blob's. Empty when unknown or
/// when the counts do not agree. (Before 2026-12-25 any frame with a blob cut into slices had
/// no colours at all: re-identification there went by place alone and no object's running
/// histogram learnt from it — on PETS, the frames of the people standing side by side.)
pub(super) fn detection_appearances(
    appearances: &[Appearance],
    sliced: &[(usize, bool)],
    detections: usize,
) -> Vec<Appearance> {
    if !sliced.is_empty() {
        if sliced.len() == detections && sliced.iter().all(|&(j, _)| j < appearances.len()) {
            return sliced.iter().map(|&(j, _)| appearances[j]).collect();
        }
        return Vec::new();
    }
    if appearances.len() == detections {
        appearances.to_vec()
    } else {
        Vec::new()
    }
}

/// The record of an ended object, its trajectory cut after the last detection.
pub(super) fn finish_record(t: Track) -> ObjectRecord {
    let mut r = t.record;
    r.confirmed = t.confirmed;
    let last = r.last_frame_idx;
    r.trajectory.retain(|p| p.frame_idx <= last);
    r
}
