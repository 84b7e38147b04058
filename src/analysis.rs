//! Whole-clip analysis in the background, and the compact per-frame store the viewer reads.
//!
//! [`AnalysisHandle::start`] runs the pipeline over a clip on a named worker thread and sends
//! [`AnalysisEvent`]s; [`AnalysisStore::apply`] turns them into per-frame records (masks
//! run-length encoded, so a one-hour clip fits in memory), an index of all objects with their
//! trajectories, and per-frame counts. Nothing here knows about a user interface: the caller
//! passes a `notify` callback (the GUI's "request repaint").

use crate::class::Class;
use crate::image::Mask;
use crate::params::Stage;
use crate::pipeline::background::BackgroundModel;
use crate::pipeline::Tracker;
use crate::pipeline::{Blob, Counts, ObjectRecord, TrackObservation};
use crate::video::{FrameSource, SourceInfo};
use crate::{Error, Params};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver};
use std::sync::Arc;
use std::thread::JoinHandle;

/// A binary mask as runs of foreground pixels over the row-major pixel order.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RleMask {
    pub width: u32,
    pub height: u32,
    /// (start, length) of each run of foreground pixels, in increasing order.
    pub runs: Vec<(u32, u32)>,
}

impl RleMask {
    /// Encodes a mask.
    pub fn encode(mask: &Mask) -> Self {
        let mut runs = Vec::new();
        let mut start = None;
        for (i, &v) in mask.data.iter().enumerate() {
            match (v != 0, start) {
                (true, None) => start = Some(i as u32),
                (false, Some(s)) => {
                    runs.push((s, i as u32 - s));
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start {
            runs.push((s, mask.data.len() as u32 - s));
        }
        Self {
            width: mask.width as u32,
            height: mask.height as u32,
            runs,
        }
    }

    /// Decodes back to a mask.
    pub fn decode(&self) -> Mask {
        let mut m = Mask::new(self.width as usize, self.height as usize);
        for &(s, l) in &self.runs {
            m.data[s as usize..(s + l) as usize].fill(255);
        }
        m
    }

    /// Number of foreground pixels.
    pub fn count(&self) -> u64 {
        self.runs.iter().map(|&(_, l)| u64::from(l)).sum()
    }

    /// Bytes used on the heap.
    pub fn heap_bytes(&self) -> usize {
        self.runs.capacity() * std::mem::size_of::<(u32, u32)>()
    }
}

/// What the pipeline found in one frame, kept compactly.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameRecord {
    pub frame_idx: usize,
    /// The raw foreground mask (before morphology), kept so that a change of a detection
    /// parameter re-runs only detection and tracking.
    pub raw: Option<Arc<RleMask>>,
    /// The final mask (after morphology and the area filter).
    pub mask: RleMask,
    pub detections: Vec<Blob>,
    pub objects: Vec<TrackObservation>,
    /// The frame's estimated global motion when stabilising ([`FrameResult::motion`]); the
    /// masks and boxes above are in the frame's coordinates either way.
    ///
    /// [`FrameResult::motion`]: crate::pipeline::FrameResult::motion
    pub motion: Option<crate::pipeline::Motion>,
    /// How well that motion fits and whether it is reliable ([`FrameResult::motion_fit`]).
    ///
    /// [`FrameResult::motion_fit`]: crate::pipeline::FrameResult::motion_fit
    pub motion_fit: Option<crate::pipeline::MotionFit>,
}

/// How many frames each stage processed in a run (what a parameter change re-ran).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StagesRan {
    pub background: usize,
    pub detection: usize,
    pub tracking: usize,
    /// Objects whose class was decided again.
    pub recognition: usize,
}

/// Raw masks beyond this many bytes in all are not kept (a detection change then re-runs the
/// background model too).
pub const RAW_MASK_BUDGET_BYTES: usize = 768 << 20;

/// Messages from the analysis worker.
#[derive(Debug, Clone)]
pub enum AnalysisEvent {
    /// The clip opened, or a re-run began (from `from`).
    Started {
        info: SourceInfo,
        params: Params,
        from: Stage,
    },
    /// The paper's background model as it stood after the initialisation frames (used to
    /// preview a background-parameter change on one frame).
    Model(Arc<BackgroundModel>),
    /// The results of one frame (frames arrive in order).
    Frame(FrameRecord),
    /// The whole clip is done.
    Finished {
        objects: Vec<ObjectRecord>,
        counts: Counts,
        seconds: f64,
        warnings: Vec<String>,
        ran: StagesRan,
    },
    /// The clip could not be analysed.
    Failed(String),
}

/// A running (or finished) analysis or re-run.
pub struct AnalysisHandle {
    rx: Receiver<AnalysisEvent>,
    cancel: Arc<AtomicBool>,
    frames_done: Arc<AtomicUsize>,
    thread: Option<JoinHandle<()>>,
}

type Emit<'a> = &'a mut dyn FnMut(AnalysisEvent) -> crate::Result<()>;

impl AnalysisHandle {
    /// Opens `path` on a worker thread named `analysis` and analyses the whole clip.
    pub fn start(
        path: std::path::PathBuf,
        params: Params,
        notify: impl Fn() + Send + 'static,
    ) -> Self {
        Self::start_source(move || crate::video::open(&path), params, notify)
    }

    /// Like [`AnalysisHandle::start`], and every decoded frame is also offered to `cache` (the
    /// viewer's), which keeps it while it has room: the analysis decodes every frame anyway.
    pub fn start_filling(
        path: std::path::PathBuf,
        params: Params,
        cache: Arc<std::sync::Mutex<crate::frames::FrameCache>>,
        notify: impl Fn() + Send + 'static,
    ) -> Self {
        let open = move || {
            crate::video::open(&path).map(|s| {
                Box::new(TeeSource {
                    inner: s,
                    cache,
                    next: 0,
                    full: false,
                }) as Box<dyn FrameSource>
            })
        };
        Self::start_source(open, params, notify)
    }

    /// Analyses an already opened source (tests, synthetic clips).
    pub fn start_with_source(
        source: Box<dyn FrameSource>,
        params: Params,
        notify: impl Fn() + Send + 'static,
    ) -> Self {
        Self::start_source(move || Ok(source), params, notify)
    }

    fn start_source(
        open: impl FnOnce() -> crate::Result<Box<dyn FrameSource>> + Send + 'static,
        params: Params,
        notify: impl Fn() + Send + 'static,
    ) -> Self {
        Self::spawn(params, notify, move |params, emit| {
            let source = open()?;
            emit(AnalysisEvent::Started {
                info: source.info().clone(),
                params: params.clone(),
                from: Stage::Background,
            })?;
            let mut raw_bytes = 0usize;
            let mut frames = 0usize;
            let model = std::cell::RefCell::new(None);
            let summary = crate::run::run_observed(
                source,
                params,
                None,
                true,
                |m| *model.borrow_mut() = Some(Arc::new(m.clone())),
                |r| {
                    if let Some(m) = model.borrow_mut().take() {
                        emit(AnalysisEvent::Model(m))?;
                    }
                    let raw = r.raw.as_ref().map(RleMask::encode).filter(|m| {
                        raw_bytes += m.heap_bytes();
                        raw_bytes <= RAW_MASK_BUDGET_BYTES
                    });
                    frames += 1;
                    emit(AnalysisEvent::Frame(FrameRecord {
                        frame_idx: r.frame_idx,
                        raw: raw.map(Arc::new),
                        mask: RleMask::encode(&r.mask),
                        detections: r.detections.clone(),
                        objects: r.objects.clone(),
                        motion: r.motion,
                        motion_fit: r.motion_fit,
                    }))
                },
            )?;
            if let Some(m) = model.borrow_mut().take() {
                emit(AnalysisEvent::Model(m))?;
            }
            Ok(AnalysisEvent::Finished {
                objects: summary.objects,
                counts: summary.counts,
                seconds: summary.seconds,
                warnings: summary.warnings,
                ran: StagesRan {
                    background: frames,
                    detection: frames,
                    tracking: frames,
                    recognition: 0,
                },
            })
        })
    }

    /// Re-runs detection and tracking (and recognition and counting with them) on stored raw
    /// masks: what a change of a detection parameter invalidates.
    pub fn rerun_detection(
        info: SourceInfo,
        raw: Vec<Arc<RleMask>>,
        params: Params,
        notify: impl Fn() + Send + 'static,
    ) -> Self {
        Self::spawn(params, notify, move |params, emit| {
            let start = std::time::Instant::now();
            emit(AnalysisEvent::Started {
                info,
                params: params.clone(),
                from: Stage::Detection,
            })?;
            let mut tracker = Tracker::new(params);
            let mut scratch = crate::pipeline::DetectScratch::default();
            let mut ran = StagesRan::default();
            for (k, raw) in raw.into_iter().enumerate() {
                let (mask, detections) =
                    crate::pipeline::detect_with(&raw.decode(), params, &mut scratch)?;
                ran.detection += 1;
                let objects = tracker.step(k, &detections);
                ran.tracking += 1;
                emit(AnalysisEvent::Frame(FrameRecord {
                    frame_idx: k,
                    raw: Some(raw),
                    mask: RleMask::encode(&mask),
                    detections,
                    objects,
                    motion: None,
                    motion_fit: None,
                }))?;
            }
            Ok(finished(tracker, start, ran))
        })
    }

    /// Re-runs tracking (and recognition and counting with it) on stored detections: what a
    /// change of a tracking parameter invalidates.
    pub fn rerun_tracking(
        info: SourceInfo,
        frames: Vec<(Option<Arc<RleMask>>, RleMask, Vec<Blob>)>,
        params: Params,
        notify: impl Fn() + Send + 'static,
    ) -> Self {
        Self::spawn(params, notify, move |params, emit| {
            let start = std::time::Instant::now();
            emit(AnalysisEvent::Started {
                info,
                params: params.clone(),
                from: Stage::Tracking,
            })?;
            let mut tracker = Tracker::new(params);
            let mut ran = StagesRan::default();
            for (k, (raw, mask, detections)) in frames.into_iter().enumerate() {
                let objects = tracker.step(k, &detections);
                ran.tracking += 1;
                emit(AnalysisEvent::Frame(FrameRecord {
                    frame_idx: k,
                    raw,
                    mask,
                    detections,
                    objects,
                    motion: None,
                    motion_fit: None,
                }))?;
            }
            Ok(finished(tracker, start, ran))
        })
    }

    /// Runs `work` on a worker thread named `analysis`; `work` emits events and returns the
    /// final one. A cancelled run ends silently; an error becomes [`AnalysisEvent::Failed`].
    fn spawn(
        params: Params,
        notify: impl Fn() + Send + 'static,
        work: impl FnOnce(&Params, Emit<'_>) -> crate::Result<AnalysisEvent> + Send + 'static,
    ) -> Self {
        let (tx, rx) = mpsc::channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let frames_done = Arc::new(AtomicUsize::new(0));
        let (c, done) = (cancel.clone(), frames_done.clone());
        let worker = move || {
            let mut emit = |e: AnalysisEvent| -> crate::Result<()> {
                if c.load(Ordering::Relaxed) {
                    return Err(Error::Cancelled);
                }
                if matches!(e, AnalysisEvent::Frame(_)) {
                    done.fetch_add(1, Ordering::Relaxed);
                }
                tx.send(e).map_err(|_| Error::Cancelled)?;
                notify();
                Ok(())
            };
            let last = match work(&params, &mut emit) {
                Ok(e) => e,
                Err(Error::Cancelled) => return,
                Err(e) => AnalysisEvent::Failed(e.to_string()),
            };
            let _ = emit(last);
        };
        match std::thread::Builder::new()
            .name("analysis".into())
            .spawn(worker)
        {
            Ok(t) => Self {
                rx,
                cancel,
                frames_done,
                thread: Some(t),
            },
            Err(e) => {
                // Could not start a thread: say so through a channel of our own.
                let (tx, rx) = mpsc::channel();
                let _ = tx.send(AnalysisEvent::Failed(format!(
                    "cannot start the analysis thread: {e}"
                )));
                Self {
                    rx,
                    cancel,
                    frames_done,
                    thread: None,
                }
            }
        }
    }

    /// The events that arrived since the last call.
    pub fn drain(&self) -> Vec<AnalysisEvent> {
        self.rx.try_iter().collect()
    }

    /// Frames processed so far.
    pub fn frames_done(&self) -> usize {
        self.frames_done.load(Ordering::Relaxed)
    }

    /// Asks the worker to stop; it stops before its next frame.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Waits for the worker to end (after [`AnalysisHandle::cancel`] or at the end of the clip).
    pub fn join(mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn finished(tracker: Tracker, start: std::time::Instant, ran: StagesRan) -> AnalysisEvent {
    let (objects, counts) = tracker.finish();
    AnalysisEvent::Finished {
        objects,
        counts,
        seconds: start.elapsed().as_secs_f64(),
        warnings: Vec::new(),
        ran,
    }
}

impl Drop for AnalysisHandle {
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
}

/// A source that offers each frame it decodes in order to a frame cache.
struct TeeSource {
    inner: Box<dyn FrameSource>,
    cache: Arc<std::sync::Mutex<crate::frames::FrameCache>>,
    next: usize,
    full: bool,
}

impl FrameSource for TeeSource {
    fn info(&self) -> &SourceInfo {
        self.inner.info()
    }

    fn next_frame(&mut self) -> crate::Result<Option<crate::image::ColorImage>> {
        let f = self.inner.next_frame()?;
        if let (Some(img), false) = (&f, self.full) {
            if let Ok(mut c) = self.cache.lock() {
                self.full = !c.insert_if_room(self.next, Arc::new(img.clone()));
            }
        }
        self.next += 1;
        Ok(f)
    }

    fn read_frame(&mut self, frame_idx: usize) -> crate::Result<crate::image::ColorImage> {
        self.next = frame_idx + 1;
        self.inner.read_frame(frame_idx)
    }
}

/// One point of an object's path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    pub frame_idx: usize,
    pub x: f64,
    pub y: f64,
    pub detected: bool,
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

fn class_index(c: Class) -> usize {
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
    pub error: Option<String>,
    pub warnings: Vec<String>,
    pub seconds: f64,
    /// Where the current run started from (a full analysis starts from the background).
    pub from: Option<Stage>,
    /// What the last finished run (or reclassification) processed.
    pub ran: Option<StagesRan>,
    /// The paper's background model after the initialisation frames (for previews).
    pub init_model: Option<Arc<BackgroundModel>>,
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
                if from == Stage::Background {
                    self.init_model = None;
                }
            }
            AnalysisEvent::Model(m) => self.init_model = Some(m),
            AnalysisEvent::Frame(r) => self.add_frame(r),
            AnalysisEvent::Finished {
                counts,
                seconds,
                warnings,
                ran,
                ..
            } => {
                self.totals = counts;
                self.finished = true;
                self.seconds = seconds;
                self.warnings = warnings;
                self.ran = Some(ran);
            }
            AnalysisEvent::Failed(e) => self.error = Some(e),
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
        for o in &r.objects {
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
                }
            });
            entry.class = o.class;
            let (cx, cy) = o.bbox.center();
            if o.detected {
                entry.last_frame_idx = k;
                if !o.is_group {
                    counts.visible[class_index(o.class)] += 1;
                }
            }
            entry.path.push(PathPoint {
                frame_idx: k,
                x: cx,
                y: cy,
                detected: o.detected,
            });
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

    /// The raw masks of every frame, for [`AnalysisHandle::rerun_detection`].
    pub fn raw_masks(&self) -> Option<Vec<Arc<RleMask>>> {
        self.records.iter().map(|r| r.raw.clone()).collect()
    }

    /// The detections of every frame, for [`AnalysisHandle::rerun_tracking`].
    pub fn detections(&self) -> Vec<(Option<Arc<RleMask>>, RleMask, Vec<Blob>)> {
        self.records
            .iter()
            .map(|r| (r.raw.clone(), r.mask.clone(), r.detections.clone()))
            .collect()
    }

    /// Recognition and counting again with new thresholds, from each object's first box: what a
    /// change of a recognition parameter invalidates. Synchronous: it touches no pixel.
    pub fn reclassify(&mut self, params: &Params) {
        use crate::pipeline::classify::{classify, classify_over_time, Shape};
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
        let classes: BTreeMap<u32, Class> = state.iter().map(|(id, (c, _))| (*id, *c)).collect();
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
        self.totals = Counts::default();
        for c in classes.values() {
            match c {
                Class::Car => self.totals.car += 1,
                Class::Bike => self.totals.bike += 1,
                Class::Pedestrian => self.totals.pedestrian += 1,
            }
        }
        if let Some(p) = self.params.as_mut() {
            p.car_max_ratio = params.car_max_ratio;
            p.pedestrian_min_ratio = params.pedestrian_min_ratio;
            p.classify_after = params.classify_after;
            p.car_min_area = params.car_min_area;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rle_round_trip() {
        let m = Mask::from_ascii(&["##..#", ".....", "....#", "#...."]);
        let r = RleMask::encode(&m);
        assert_eq!(r.runs, vec![(0, 2), (4, 1), (14, 2)]);
        assert_eq!(r.decode(), m);
        assert_eq!(r.count(), 5);
        let full = Mask::from_ascii(&["###", "###"]);
        assert_eq!(RleMask::encode(&full).runs, vec![(0, 6)]);
        assert_eq!(RleMask::encode(&Mask::new(3, 2)).runs, vec![]);
    }

    #[test]
    fn analysis_of_a_synthetic_clip_fills_the_store() {
        let spec = crate::synth::three_objects_scene(None);
        let h =
            AnalysisHandle::start_with_source(Box::new(spec.source()), Params::default(), || {});
        let mut store = AnalysisStore::default();
        let start = std::time::Instant::now();
        while !store.finished {
            for e in h.drain() {
                store.apply(e);
            }
            assert!(store.error.is_none(), "{:?}", store.error);
            assert!(start.elapsed().as_secs() < 120, "analysis finishes");
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        assert_eq!(store.frames_done(), spec.frames);
        assert_eq!(
            (store.totals.car, store.totals.bike, store.totals.pedestrian),
            (1, 1, 1)
        );
        assert_eq!(store.objects.len(), 3);
        let last = store.frame_counts.last().unwrap();
        assert_eq!(last.cumulative, [1, 1, 1]);
        // The mask of a frame decodes to the pipeline's mask: it holds the objects' pixels.
        let r = store.record(120).unwrap();
        assert!(r.mask.count() > 500);
        let ped = store
            .objects
            .values()
            .find(|o| o.class == Class::Pedestrian)
            .unwrap();
        assert_eq!(ped.first_frame_idx, 100);
        assert!(!ped.path_between(110, 120).is_empty());
    }

    #[test]
    fn a_missing_clip_fails_with_its_name() {
        let h = AnalysisHandle::start("/no/such/clip.avi".into(), Params::default(), || {});
        let t = std::time::Instant::now();
        loop {
            let events = h.drain();
            if let Some(AnalysisEvent::Failed(e)) = events
                .into_iter()
                .find(|e| matches!(e, AnalysisEvent::Failed(_)))
            {
                assert!(e.contains("/no/such/clip.avi"), "{e}");
                break;
            }
            assert!(t.elapsed().as_secs() < 10);
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }

    #[test]
    fn cancel_stops_the_worker() {
        let spec = crate::synth::three_objects_scene(None);
        let h =
            AnalysisHandle::start_with_source(Box::new(spec.source()), Params::default(), || {});
        h.cancel();
        let t = std::time::Instant::now();
        h.join();
        assert!(t.elapsed().as_secs() < 30);
    }
}

/// One frame's results with new parameters, computed at once while the whole clip is being
/// re-analysed. Exact for detection parameters (from the kept raw mask); for background
/// parameters of the paper's model it judges the frame against the model as it stood after the
/// initialisation frames (the running update needs the whole history, which the re-run
/// computes); for tracking and recognition parameters it shows the detections, classified by
/// the new thresholds.
#[derive(Debug, Clone, PartialEq)]
pub struct Preview {
    pub frame_idx: usize,
    pub params: Params,
    pub mask: RleMask,
    pub detections: Vec<(Blob, Class)>,
    /// Whether the preview is exact for this frame (see above).
    pub exact: bool,
    /// How long it took to compute, in milliseconds.
    pub millis: f64,
}

/// Computes a [`Preview`] of frame `frame_idx` (whose pixels are `frame`) with `params`.
/// `None` when no preview can be made (nothing analysed there yet, or a MOG2/KNN model).
pub fn preview(
    store: &AnalysisStore,
    frame_idx: usize,
    frame: Option<&crate::image::ColorImage>,
    params: &Params,
) -> crate::Result<Option<Preview>> {
    let start = std::time::Instant::now();
    let record = store.record(frame_idx);
    let base = store.params.clone().unwrap_or_default();
    let classify = |d: &Blob| (*d, crate::pipeline::classify::classify(&d.bbox, params));
    let (mask, detections, exact) = match base.rerun_from(params) {
        None => return Ok(None),
        Some(Stage::Tracking) | Some(Stage::Recognition) => {
            let Some(r) = record else { return Ok(None) };
            (
                r.mask.clone(),
                r.detections.iter().map(classify).collect(),
                false,
            )
        }
        Some(Stage::Detection) => {
            let Some(raw) = record.and_then(|r| r.raw.clone()) else {
                return Ok(None);
            };
            let (mask, dets) = crate::pipeline::detect(&raw.decode(), params)?;
            (
                RleMask::encode(&mask),
                dets.iter().map(classify).collect(),
                true,
            )
        }
        Some(Stage::Background) => {
            // MOG2/KNN have no initial model to preview with; stabilising needs the motion of
            // the frame, which only the run estimates.
            if params.background_model != crate::params::BackgroundModelKind::Paper
                || params.stabilize != crate::params::StabilizeKind::Off
                || base.stabilize != crate::params::StabilizeKind::Off
            {
                return Ok(None);
            }
            let (Some(model), Some(frame)) = (store.init_model.as_ref(), frame) else {
                return Ok(None);
            };
            let mut model = (**model).clone();
            let raw = model.apply(frame, params)?;
            let (mask, dets) = crate::pipeline::detect(&raw, params)?;
            (
                RleMask::encode(&mask),
                dets.iter().map(classify).collect(),
                false,
            )
        }
    };
    Ok(Some(Preview {
        frame_idx,
        params: params.clone(),
        mask,
        detections,
        exact,
        millis: start.elapsed().as_secs_f64() * 1000.0,
    }))
}
