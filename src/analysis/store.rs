//! The compact per-frame store the viewer reads, built from the worker's events.

use super::RleMask;
use super::{AnalysisEvent, FrameRecord, StagesRan};
use crate::class::Class;
use crate::params::Stage;
use crate::pipeline::background::BackgroundModel;
use crate::pipeline::{Blob, Counts, TrackObservation};
use crate::video::SourceInfo;
use crate::Params;
use std::collections::BTreeMap;
use std::sync::Arc;

/// One point of an object's path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    pub frame_idx: usize,
    pub x: f64,
    pub y: f64,
    pub detected: bool,
}

impl PathPoint {
    /// The point of observation `o` in frame `frame_idx`: its box's centre.
    fn of(frame_idx: usize, o: &TrackObservation) -> Self {
        let (x, y) = o.bbox.center();
        PathPoint {
            frame_idx,
            x,
            y,
            detected: o.detected,
        }
    }
}

/// An object as known so far.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectSummary {
    pub id: u32,
    pub class: Class,
    pub is_group: bool,
    /// First and last frame it was detected in (0-based).
    pub first_frame_idx: usize,
    pub last_frame_idx: usize,
    pub path: Vec<PathPoint>,
    /// Once the run is over: the object it is counted as, when the two were only ever slices
    /// of one blob ([`crate::pipeline::ObjectRecord::same_blob_as`]).
    pub counted_as: Option<u32>,
}

impl ObjectSummary {
    /// The points from `from` to `to` (inclusive, 0-based frames).
    pub fn path_between(&self, from: usize, to: usize) -> &[PathPoint] {
        let a = self.path.partition_point(|p| p.frame_idx < from);
        let b = self.path.partition_point(|p| p.frame_idx <= to);
        &self.path[a..b.max(a)]
    }
}

/// Per-class numbers of one frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FrameCounts {
    /// Objects detected in this frame, per class (car, bike, pedestrian), groups excluded.
    pub visible: [u32; 3],
    /// Objects counted up to and including this frame, per class.
    pub cumulative: [u32; 3],
}

pub(crate) fn class_index(c: Class) -> usize {
    match c {
        Class::Car => 0,
        Class::Bike => 1,
        Class::Pedestrian => 2,
    }
}

/// Everything the viewer shows, built from [`AnalysisEvent`]s.
#[derive(Debug, Default, Clone)]
pub struct AnalysisStore {
    pub info: Option<SourceInfo>,
    pub params: Option<Params>,
    /// Per-frame results. During a re-run, frames from [`AnalysisStore::frames_done`] on still
    /// hold the previous run's results (see [`AnalysisStore::is_fresh`]).
    pub records: Vec<FrameRecord>,
    pub frame_counts: Vec<FrameCounts>,
    pub objects: BTreeMap<u32, ObjectSummary>,
    pub totals: Counts,
    pub finished: bool,
    /// Why the run failed ([`AnalysisEvent::Failed`]): the library's error.
    pub error: Option<std::sync::Arc<crate::Error>>,
    pub warnings: Vec<String>,
    pub seconds: f64,
    /// Where the current run started from (a full analysis starts from the background).
    pub from: Option<Stage>,
    /// What the last finished run (or reclassification) processed.
    pub ran: Option<StagesRan>,
    /// The paper's background model after the initialisation frames (for previews; during a
    /// re-run from the background, the previous run's until the new one has its own).
    pub init_model: Option<Arc<BackgroundModel>>,
    /// Ids of tentative objects re-identified as earlier ones, with the earlier one's id
    /// (known once the run has finished).
    pub aliases: BTreeMap<u32, u32>,
    /// What the last run from the background measured of the clip's first frames
    /// (`adapt_to_scene`), kept through re-runs of later stages.
    pub scene: Option<crate::params::scene::SceneMeasure>,
    /// The stabilisation the last run from the background chose for `stabilize: auto`.
    pub decided_stabilize: Option<crate::params::StabilizeKind>,
    /// Frames of the current run received so far.
    fresh: usize,
}

impl AnalysisStore {
    /// Takes in one event.
    pub fn apply(&mut self, event: AnalysisEvent) {
        match event {
            AnalysisEvent::Started { info, params, from } => {
                self.begin(from);
                self.info = Some(info);
                self.params = Some(params);
                // A run from the background keeps the previous run's initial model until it
                // sends its own: the previews of changes made meanwhile use it (approximate, as
                // they say), instead of showing none.
            }
            AnalysisEvent::Model(m) => self.init_model = Some(m),
            AnalysisEvent::Scene { measure, stabilize } => {
                self.scene = measure.map(|m| *m);
                self.decided_stabilize = stabilize;
            }
            AnalysisEvent::Frame(r) => self.add_frame(r),
            AnalysisEvent::Finished {
                objects,
                counts,
                seconds,
                warnings,
                ran,
            } => {
                self.aliases = objects
                    .iter()
                    .flat_map(|r| r.aliases.iter().map(|&a| (a, r.id)))
                    .collect();
                // The boxes a linked fragment's took the place of are not shown or scored.
                let superseded = crate::pipeline::tracker::superseded_boxes(&objects);
                for &(f, id) in &superseded {
                    if let Some(r) = self.records.get_mut(f).filter(|r| r.frame_idx == f) {
                        r.objects.retain(|o| o.id != id);
                    }
                    if let Some(s) = self.objects.get_mut(&id) {
                        s.path.retain(|p| p.frame_idx != f);
                    }
                }
                // A fragment linked to an earlier object (or a tentative one re-identified as
                // it) is shown and listed as that object, as tracks.txt writes it.
                for r in &mut self.records {
                    for o in &mut r.objects {
                        if let Some(&head) = self.aliases.get(&o.id) {
                            o.id = head;
                        }
                    }
                }
                for (&alias, &head) in &self.aliases {
                    let Some(part) = self.objects.remove(&alias) else {
                        continue;
                    };
                    let s = self.objects.entry(head).or_insert_with(|| ObjectSummary {
                        id: head,
                        path: Vec::new(),
                        ..part.clone()
                    });
                    s.first_frame_idx = s.first_frame_idx.min(part.first_frame_idx);
                    s.last_frame_idx = s.last_frame_idx.max(part.last_frame_idx);
                    s.path.extend(part.path);
                    s.path.sort_by_key(|p| p.frame_idx);
                }
                self.show_as_written(&objects);
                self.totals = counts;
                // A tentative object is listed from the frame it was confirmed in; once the run
                // is over its span starts where tracks.txt and counts.json start it: its first
                // detection.
                for o in &objects {
                    if let Some(s) = self.objects.get_mut(&o.id) {
                        s.first_frame_idx = s.first_frame_idx.min(o.first_frame_idx);
                        s.counted_as = o.same_blob_as;
                    }
                }
                let counted = objects.iter().filter(|o| o.counted());
                self.recount_so_far(counted.map(|o| (o.first_frame_idx, o.class)));
                self.finished = true;
                self.seconds = seconds;
                self.warnings = warnings;
                self.ran = Some(ran);
            }
            AnalysisEvent::Failed(e) => self.error = Some(e),
        }
    }

    /// Once the run is over, every object is shown as tracks.txt and classes.csv write it:
    /// - an object confirmed after its first detections from its first detection: its
    ///   observations of before (tentative while it ran) become confirmed and join its
    ///   trajectory. Objects never confirmed stay tentative (faint, "(tentative)", not written).
    ///   (A frame where the object already has a confirmed observation — an earlier object
    ///   coasting while the one re-identified as it was tentative — keeps that one alone as
    ///   confirmed.)
    /// - with its final class in every frame (while it ran, a pedestrian whose blob merged with
    ///   others for a while could be a car there), so that its tag, the list and the counts
    ///   agree; the counts "in this frame" are those of the boxes shown.
    fn show_as_written(&mut self, objects: &[crate::pipeline::ObjectRecord]) {
        let final_class: std::collections::HashMap<u32, Class> = objects
            .iter()
            .filter(|o| !o.is_group)
            .map(|o| (o.id, o.class))
            .collect();
        let confirmed: std::collections::HashSet<u32> = objects
            .iter()
            .filter(|o| o.confirmed)
            .map(|o| o.id)
            .collect();
        let mut touched = std::collections::BTreeSet::new();
        for r in &mut self.records {
            let k = r.frame_idx;
            let shown: Vec<u32> = r
                .objects
                .iter()
                .filter(|o| o.confirmed)
                .map(|o| o.id)
                .collect();
            for o in &mut r.objects {
                if let Some(&c) = final_class.get(&o.id) {
                    o.class = c;
                }
                if o.confirmed || !confirmed.contains(&o.id) || shown.contains(&o.id) {
                    continue;
                }
                o.confirmed = true;
                if let Some(s) = self.objects.get_mut(&o.id) {
                    s.path.push(PathPoint::of(k, o));
                    touched.insert(o.id);
                }
            }
            if let Some(fc) = self.frame_counts.get_mut(k) {
                fc.visible = [0; 3];
                for o in r
                    .objects
                    .iter()
                    .filter(|o| o.confirmed && o.detected && !o.is_group)
                {
                    fc.visible[class_index(o.class)] += 1;
                }
            }
        }
        for (&id, &c) in &final_class {
            if let Some(s) = self.objects.get_mut(&id) {
                s.class = c;
            }
        }
        for id in touched {
            if let Some(s) = self.objects.get_mut(&id) {
                s.path.sort_by_key(|p| p.frame_idx);
            }
        }
    }

    /// The counts so far follow the objects' final classes, as the whole clip's do: each counted
    /// object (confirmed, not a group) counts from its first frame with its final class, so that
    /// the last frame's running count is the whole clip's.
    fn recount_so_far(&mut self, counted: impl Iterator<Item = (usize, Class)>) {
        let n = self.frame_counts.len();
        let mut starts = vec![[0u32; 3]; n];
        for (first, class) in counted {
            if let Some(s) = starts.get_mut(first) {
                s[class_index(class)] += 1;
            }
        }
        let mut run = [0u32; 3];
        for (fc, s) in self.frame_counts.iter_mut().zip(starts) {
            for i in 0..3 {
                run[i] += s[i];
            }
            fc.cumulative = run;
        }
    }

    /// Marks the start of a new run from `from`: the previous results stay (for display) but
    /// are no longer fresh, and the object index and counts start over. Called when a run is
    /// started, so that nothing reads the old run as the finished new one in between.
    pub fn begin(&mut self, from: Stage) {
        self.fresh = 0;
        self.finished = false;
        self.from = Some(from);
        self.ran = None;
        self.error = None;
        self.objects.clear();
        self.frame_counts.clear();
        self.totals = Counts::default();
        self.warnings.clear();
        self.aliases.clear();
        if from == Stage::Background {
            self.scene = None;
            self.decided_stabilize = None;
        }
    }

    /// `params` as the re-runs of later stages use them after the last run from the
    /// background: `stabilize: auto` replaced by the mode that run chose, and with
    /// `adapt_to_scene` the scene it measured (so [`Params::resolved`] makes its changes). A
    /// change of a background parameter re-runs from the background, which decides again.
    pub fn settle(&self, params: &Params) -> Params {
        let mut p = params.clone();
        if p.stabilize == crate::params::StabilizeKind::Auto {
            if let Some(k) = self.decided_stabilize {
                p.stabilize = k;
            }
        }
        if p.adapt_to_scene {
            p.scene = self.scene.map(Box::new);
        }
        p
    }

    fn add_frame(&mut self, r: FrameRecord) {
        let k = r.frame_idx;
        let mut counts = FrameCounts {
            cumulative: self
                .frame_counts
                .last()
                .map(|c| c.cumulative)
                .unwrap_or_default(),
            ..Default::default()
        };
        // Tentative objects (not confirmed yet) are neither listed nor counted.
        for o in r.objects.iter().filter(|o| o.confirmed) {
            let entry = self.objects.entry(o.id).or_insert_with(|| {
                if !o.is_group {
                    counts.cumulative[class_index(o.class)] += 1;
                    match o.class {
                        Class::Car => self.totals.car += 1,
                        Class::Bike => self.totals.bike += 1,
                        Class::Pedestrian => self.totals.pedestrian += 1,
                    }
                }
                ObjectSummary {
                    id: o.id,
                    class: o.class,
                    is_group: o.is_group,
                    first_frame_idx: k,
                    last_frame_idx: k,
                    path: Vec::new(),
                    counted_as: None,
                }
            });
            entry.class = o.class;
            if o.detected {
                entry.last_frame_idx = k;
                if !o.is_group {
                    counts.visible[class_index(o.class)] += 1;
                }
            }
            entry.path.push(PathPoint::of(k, o));
        }
        self.frame_counts.truncate(k);
        self.frame_counts.push(counts);
        if k < self.records.len() {
            self.records[k] = r;
        } else {
            self.records.push(r);
        }
        self.fresh = k + 1;
    }

    /// Frames of the current run done so far.
    pub fn frames_done(&self) -> usize {
        self.fresh
    }

    /// Whether frame `k`'s record comes from the current run (not a previous run's).
    pub fn is_fresh(&self, frame_idx: usize) -> bool {
        frame_idx < self.fresh
    }

    /// The record of a frame, if analysed (possibly by the previous run during a re-run).
    pub fn record(&self, frame_idx: usize) -> Option<&FrameRecord> {
        self.records.get(frame_idx)
    }

    /// Whether the analysis finished and every frame kept its raw mask (so that detection can
    /// be re-run without the background model).
    pub fn has_all_raw_masks(&self) -> bool {
        self.finished && self.records.iter().all(|r| r.raw.is_some())
    }

    /// The raw masks of every frame, for [`Request::masks`](super::Request::masks).
    pub fn raw_masks(&self) -> Option<Vec<Arc<RleMask>>> {
        self.records.iter().map(|r| r.raw.clone()).collect()
    }

    /// The detections of every frame, for [`Request::detections`](super::Request::detections).
    pub fn detections(&self) -> Vec<super::StoredDetections> {
        self.records
            .iter()
            .map(|r| {
                (
                    r.raw.clone(),
                    r.mask.clone(),
                    r.detections.clone(),
                    r.appearances.clone(),
                )
            })
            .collect()
    }

    /// Recognition and counting again with new thresholds, from each object's first box: what a
    /// change of a recognition parameter invalidates. Synchronous: it touches no pixel.
    pub fn reclassify(&mut self, params: &Params) {
        use crate::pipeline::classify::{classify, classify_over_time, Shape};
        let given = params;
        // At no size before anything was analysed (the values as given).
        let (w, h) = self.info.as_ref().map_or((0, 0), |i| (i.width, i.height));
        let params = &params.clone().resolved(w, h);
        // Each object's class at each frame, as the tracker decides it: its first box, then
        // (with `classify_after`) the median shape of its detections so far.
        let mut state: BTreeMap<u32, (Class, Vec<Shape>)> = BTreeMap::new();
        let mut records = std::mem::take(&mut self.records);
        for r in &mut records {
            for o in &mut r.objects {
                if o.is_group {
                    continue;
                }
                if o.detected {
                    let e = state
                        .entry(o.id)
                        .or_insert_with(|| (classify(&o.bbox, params), Vec::new()));
                    e.1.push(Shape::of(&o.bbox, o.area));
                    if let Some(c) = classify_over_time(&e.1, params) {
                        e.0 = c;
                    }
                }
                if let Some((c, _)) = state.get(&o.id) {
                    o.class = *c;
                }
            }
        }
        let confirmed: std::collections::BTreeSet<u32> = records
            .iter()
            .flat_map(|r| r.objects.iter().filter(|o| o.confirmed).map(|o| o.id))
            .collect();
        let classes: BTreeMap<u32, Class> = state
            .iter()
            .filter(|(id, _)| confirmed.contains(id))
            .map(|(id, (c, _))| (*id, *c))
            .collect();
        // Rebuild the object index and the counts from the relabelled records.
        let fresh = self.fresh;
        self.objects.clear();
        self.frame_counts.clear();
        self.totals = Counts::default();
        for r in records {
            self.add_frame(r);
        }
        self.fresh = fresh;
        // Counting follows the final class.
        let firsts: Vec<(usize, Class)> = classes
            .iter()
            .filter_map(|(id, c)| self.objects.get(id).map(|o| (o.first_frame_idx, *c)))
            .collect();
        self.recount_so_far(firsts.into_iter());
        self.totals = Counts::default();
        for c in classes.values() {
            match c {
                Class::Car => self.totals.car += 1,
                Class::Bike => self.totals.bike += 1,
                Class::Pedestrian => self.totals.pedestrian += 1,
            }
        }
        if let Some(p) = self.params.as_mut() {
            p.car_max_ratio = given.car_max_ratio;
            p.pedestrian_min_ratio = given.pedestrian_min_ratio;
            p.classify_after = given.classify_after;
            p.car_min_area = given.car_min_area;
        }
        self.ran = Some(StagesRan {
            recognition: classes.len(),
            ..Default::default()
        });
    }

    /// Approximate memory held by the per-frame records, in bytes.
    pub fn heap_bytes(&self) -> usize {
        self.records
            .iter()
            .map(|r| {
                std::mem::size_of::<FrameRecord>()
                    + r.mask.heap_bytes()
                    + r.raw.as_ref().map_or(0, |m| m.heap_bytes())
                    + r.detections.capacity() * std::mem::size_of::<Blob>()
                    + r.objects.capacity() * std::mem::size_of::<TrackObservation>()
            })
            .sum()
    }
}
