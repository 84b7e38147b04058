//! Whole-clip analysis in the background, and the compact per-frame store the viewer reads.
//!
//! [`AnalysisHandle::start`] runs the pipeline over a clip on a named worker thread and sends
//! [`AnalysisEvent`]s; [`AnalysisStore::apply`] turns them into per-frame records (masks
//! run-length encoded, so a one-hour clip fits in memory), an index of all objects with their
//! trajectories, and per-frame counts. Nothing here knows about a user interface: the caller
//! passes a `notify` callback (the GUI's "request repaint").

pub mod counting;
pub mod external;
pub mod intervals;
pub mod output;
mod predictions;
mod preview;
pub mod render;
pub mod rerun;
pub mod results;
mod rle;
pub mod run;
pub mod smooth;
mod store;

pub use predictions::predictions;
pub use preview::{preview, preview_from, Preview};
pub use rle::RleMask;
pub use store::{AnalysisStore, FrameCounts, ObjectSummary, PathPoint};

use crate::params::Stage;
use crate::pipeline::background::BackgroundModel;
use crate::pipeline::tracking::appearance::Appearance;
use crate::pipeline::{Blob, Counts, ObjectRecord, TrackObservation};
use crate::pipeline::{Roi, Tracker};
use crate::video::{FrameSource, SourceInfo};
use crate::{Error, Params};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::thread::JoinHandle;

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
    /// Each detection's colour histogram (re-identification; empty unless `reid_frames`).
    pub appearances: Vec<Appearance>,
}

/// What a re-run of tracking needs of one frame: the raw mask, the final mask, the
/// detections and their appearances.
pub type StoredDetections = (Option<Arc<RleMask>>, RleMask, Vec<Blob>, Vec<Appearance>);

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
    /// What a run from the background decided from the clip's first frames: the scene it
    /// measured (`adapt_to_scene`) and the stabilisation it chose for `stabilize: auto`. The
    /// re-runs of later stages apply them ([`AnalysisStore::settle`]).
    Scene {
        measure: Option<Box<crate::params::scene::SceneMeasure>>,
        stabilize: Option<crate::params::StabilizeKind>,
    },
    /// The whole clip is done.
    Finished {
        objects: Vec<ObjectRecord>,
        counts: Counts,
        seconds: f64,
        warnings: Vec<String>,
        ran: StagesRan,
    },
    /// The clip could not be analysed: the library's error, as the worker met it (shared, so
    /// that events and stores can be cloned).
    Failed(Arc<Error>),
}

/// A running (or finished) analysis or re-run.
pub struct AnalysisHandle {
    rx: Receiver<AnalysisEvent>,
    cancel: Arc<AtomicBool>,
    frames_done: Arc<AtomicUsize>,
    thread: Option<JoinHandle<()>>,
}

type Emit<'a> = &'a mut dyn FnMut(AnalysisEvent) -> crate::Result<()>;

/// Opens a clip's frames on the worker thread.
type Open = Box<dyn FnOnce() -> crate::Result<Box<dyn FrameSource>> + Send>;

/// What an analysis works on: a clip to analyse from its first frame, or the stored results of
/// one to re-run from a later stage ([`rerun::start`] chooses which).
enum Input {
    /// Opened on the worker, decoded and analysed from the background model on.
    Frames(Open),
    /// The raw foreground masks of every frame: detection and what follows re-run.
    Masks {
        info: SourceInfo,
        raw: Vec<Arc<RleMask>>,
    },
    /// The detections of every frame: tracking and what follows re-run.
    Detections {
        info: SourceInfo,
        frames: Vec<StoredDetections>,
    },
}

/// One analysis to start ([`AnalysisHandle::start`]): its input, and where detection looks.
pub struct Request {
    input: Input,
    roi: Option<Arc<Roi>>,
    cache: Option<Arc<std::sync::Mutex<crate::viewer::frames::FrameCache>>>,
}

impl Request {
    /// The whole clip at `path` (a video file or an image folder), opened on the worker.
    pub fn clip(path: impl Into<std::path::PathBuf>) -> Self {
        let path = path.into();
        Self::open(move || crate::video::open(&path))
    }

    /// An already opened source (tests, synthetic clips).
    pub fn source(source: Box<dyn FrameSource>) -> Self {
        Self::open(move || Ok(source))
    }

    /// A source that `open` opens on the worker thread (a clip's first frames, a variant).
    pub fn open(
        open: impl FnOnce() -> crate::Result<Box<dyn FrameSource>> + Send + 'static,
    ) -> Self {
        Self::from(Input::Frames(Box::new(open)))
    }

    /// Detection, tracking, recognition and counting again on a run's stored raw masks
    /// ([`AnalysisStore::raw_masks`]): what a change of a detection parameter invalidates.
    pub fn masks(info: SourceInfo, raw: Vec<Arc<RleMask>>) -> Self {
        Self::from(Input::Masks { info, raw })
    }

    /// Tracking, recognition and counting again on a run's stored detections
    /// ([`AnalysisStore::detections`]): what a change of a tracking parameter invalidates. A
    /// region of interest has no effect: the detections were made within it.
    pub fn detections(info: SourceInfo, frames: Vec<StoredDetections>) -> Self {
        Self::from(Input::Detections { info, frames })
    }

    /// Detection restricted to `roi` (none: the whole frame).
    pub fn within(mut self, roi: Option<Arc<Roi>>) -> Self {
        self.roi = roi;
        self
    }

    /// Every frame decoded is also offered to `cache` (the viewer's), which keeps it while it
    /// has room: the analysis decodes every frame anyway. Re-runs decode none.
    pub fn filling(
        mut self,
        cache: Arc<std::sync::Mutex<crate::viewer::frames::FrameCache>>,
    ) -> Self {
        self.cache = Some(cache);
        self
    }

    fn from(input: Input) -> Self {
        Self {
            input,
            roi: None,
            cache: None,
        }
    }
}

impl AnalysisHandle {
    /// Starts `request` with `params` on a worker thread named `analysis`; `notify` is called
    /// after every event sent.
    pub fn start(request: Request, params: Params, notify: impl Fn() + Send + 'static) -> Self {
        let Request { input, roi, cache } = request;
        match input {
            Input::Frames(open) => {
                let open: Open = match cache {
                    None => open,
                    Some(cache) => Box::new(move || {
                        open().map(|inner| {
                            Box::new(TeeSource {
                                inner,
                                cache,
                                next: 0,
                                full: false,
                            }) as Box<dyn FrameSource>
                        })
                    }),
                };
                Self::analyse(open, params, roi, notify)
            }
            Input::Masks { info, raw } => Self::rerun_detection(info, raw, params, roi, notify),
            Input::Detections { info, frames } => {
                Self::rerun_tracking(info, frames, params, notify)
            }
        }
    }

    /// Opens a source with `open` on the worker thread and analyses it (within `roi`).
    fn analyse(
        open: Open,
        params: Params,
        roi: Option<Arc<Roi>>,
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
            let summary = crate::analysis::run::run_observed(
                source,
                params,
                roi,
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
                        appearances: r.appearances.clone(),
                    }))
                },
            )?;
            if let Some(m) = model.borrow_mut().take() {
                emit(AnalysisEvent::Model(m))?;
            }
            emit(AnalysisEvent::Scene {
                measure: summary.scene.as_ref().map(|a| Box::new(a.measure)),
                stabilize: summary.shake.as_ref().map(|s| {
                    if s.stabilize == "off" {
                        crate::params::StabilizeKind::Off
                    } else {
                        crate::params::StabilizeKind::Affine
                    }
                }),
            })?;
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
    /// masks, within `roi`.
    fn rerun_detection(
        info: SourceInfo,
        raw: Vec<Arc<RleMask>>,
        params: Params,
        roi: Option<Arc<Roi>>,
        notify: impl Fn() + Send + 'static,
    ) -> Self {
        Self::spawn(params, notify, move |params, emit| {
            let start = std::time::Instant::now();
            let params = &started(emit, &info, params, Stage::Detection)?;
            let mut tracker = Tracker::new(params);
            let mut scratch = crate::pipeline::DetectScratch::default();
            let mut ran = StagesRan::default();
            for (k, raw) in raw.into_iter().enumerate() {
                let (mask, detections) = crate::pipeline::detect_in(
                    &raw.decode(),
                    params,
                    roi.as_deref(),
                    &mut scratch,
                )?;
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
                    appearances: Vec::new(),
                }))?;
            }
            Ok(finished(tracker, start, ran))
        })
    }

    /// Re-runs tracking (and recognition and counting with it) on stored detections.
    fn rerun_tracking(
        info: SourceInfo,
        frames: Vec<StoredDetections>,
        params: Params,
        notify: impl Fn() + Send + 'static,
    ) -> Self {
        Self::spawn(params, notify, move |params, emit| {
            let start = std::time::Instant::now();
            let params = &started(emit, &info, params, Stage::Tracking)?;
            let mut tracker = Tracker::new(params);
            let mut ran = StagesRan::default();
            for (k, (raw, mask, detections, appearances)) in frames.into_iter().enumerate() {
                let objects = tracker.step_with(k, &detections, &appearances);
                ran.tracking += 1;
                emit(AnalysisEvent::Frame(FrameRecord {
                    frame_idx: k,
                    raw,
                    mask,
                    detections,
                    objects,
                    motion: None,
                    motion_fit: None,
                    appearances,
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
                Err(e) => AnalysisEvent::Failed(Arc::new(e)),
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
                let _ = tx.send(AnalysisEvent::Failed(Arc::new(Error::Invalid(format!(
                    "cannot start the analysis thread: {e}"
                )))));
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

    /// Waits at most `timeout` for the next event: `Ok(None)` when none came in that time. An
    /// error once the worker has ended without a last event (`Finished` or `Failed`): it was
    /// cancelled ([`Error::Cancelled`]) or it panicked, so that a caller waiting for the end
    /// never waits for an event that cannot come.
    pub fn next_event(&self, timeout: std::time::Duration) -> crate::Result<Option<AnalysisEvent>> {
        match self.rx.recv_timeout(timeout) {
            Ok(e) => Ok(Some(e)),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) if self.cancel.load(Ordering::Relaxed) => {
                Err(Error::Cancelled)
            }
            Err(RecvTimeoutError::Disconnected) => Err(Error::Invalid(
                "the analysis stopped without a result (its worker thread panicked)".into(),
            )),
        }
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

/// Says a re-run from `from` began, and gives the parameters at the clip's frame size.
fn started(
    emit: Emit<'_>,
    info: &SourceInfo,
    params: &Params,
    from: Stage,
) -> crate::Result<crate::params::Resolved> {
    emit(AnalysisEvent::Started {
        info: info.clone(),
        params: params.clone(),
        from,
    })?;
    Ok(params.clone().resolved(info.width, info.height))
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

/// How long dropping a handle waits for its cancelled worker to end (it stops at its next
/// event, a frame's work away; a worker still at it after this is left to end by itself).
const DROP_WAIT: std::time::Duration = std::time::Duration::from_millis(500);

impl Drop for AnalysisHandle {
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
        // A worker left decoding while the process exits can crash in the video library's
        // teardown (a test binary did, at exit): wait for it, briefly.
        if let Some(t) = self.thread.take() {
            let start = std::time::Instant::now();
            while !t.is_finished() && start.elapsed() < DROP_WAIT {
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
            if t.is_finished() {
                let _ = t.join();
            }
        }
    }
}

/// A source that offers each frame it decodes in order to a frame cache.
struct TeeSource {
    inner: Box<dyn FrameSource>,
    cache: Arc<std::sync::Mutex<crate::viewer::frames::FrameCache>>,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::class::Class;

    #[test]
    fn analysis_of_a_synthetic_clip_fills_the_store() {
        let spec = crate::video::synth::three_objects_scene(None);
        let h = AnalysisHandle::start(
            Request::source(Box::new(spec.source())),
            Params::paper(),
            || {},
        );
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

    /// The whole analysis of a synthetic clip, objects confirmed after 3 detections and classed
    /// over their whole track, into a store as the app keeps it. The wait ends at the clip's end
    /// or, should the analysis hang, after 120 s.
    fn analysed_with_tentative_objects(spec: &crate::video::synth::SceneSpec) -> AnalysisStore {
        let params = Params {
            confirm_hits: 3,
            confirm_window: 5,
            classify_after: 1,
            ..Params::paper()
        };
        let h = AnalysisHandle::start(Request::source(Box::new(spec.source())), params, || {});
        let mut store = AnalysisStore::default();
        let stop = std::sync::Arc::new(AtomicBool::new(false));
        let timer = std::sync::Arc::clone(&stop);
        std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_secs(120));
            timer.store(true, Ordering::Relaxed);
        });
        assert!(
            h.wait_into_unless(&mut store, &stop).unwrap(),
            "the analysis of the synthetic clip did not finish within 120 s"
        );
        store
    }

    #[test]
    fn the_running_counts_end_at_the_whole_clips_by_final_class() {
        // Objects confirmed after a few detections, classes decided over the whole track: the
        // last frame's count so far is the whole clip's count, class by class.
        let store =
            analysed_with_tentative_objects(&crate::video::synth::three_objects_scene(None));
        let t = store.totals;
        let last = store.frame_counts.last().unwrap().cumulative;
        assert_eq!(last, [t.car, t.bike, t.pedestrian]);
        assert!(t.total() > 0);
        // Never above the final count on the way.
        for fc in &store.frame_counts {
            assert!(fc.cumulative.iter().zip(&last).all(|(a, b)| a <= b));
        }
        // The listed spans start at each object's first detection, as in tracks.txt, not at
        // the frame it was confirmed in (3 detections later); so do its boxes shown as
        // confirmed, its trajectory and the counts in its frames.
        let confirmed_at = |k: usize, id: u32| {
            store.records[k]
                .objects
                .iter()
                .any(|o| o.id == id && o.confirmed)
        };
        for o in store.objects.values().filter(|o| !o.is_group) {
            let k = o.first_frame_idx;
            assert!(
                confirmed_at(k, o.id),
                "#{} not shown in its first frame {k}",
                o.id
            );
            assert_eq!(o.path.first().map(|p| p.frame_idx), Some(k), "#{}", o.id);
        }
        for (r, fc) in store.records.iter().zip(&store.frame_counts) {
            let shown = r
                .objects
                .iter()
                .filter(|o| o.confirmed && o.detected && !o.is_group);
            assert_eq!(
                fc.visible.iter().sum::<u32>() as usize,
                shown.clone().count()
            );
            // By class: each box with its object's final class, as listed and written.
            let mut by_class = [0u32; 3];
            for o in shown {
                assert_eq!(
                    Some(o.class),
                    store.objects.get(&o.id).map(|s| s.class),
                    "#{}",
                    o.id
                );
                by_class[store::class_index(o.class)] += 1;
            }
            assert_eq!(fc.visible, by_class);
        }
    }

    #[test]
    fn a_track_is_shown_with_its_final_class_in_every_frame() {
        // Two people side by side part: their first blobs are one wide box (a car's shape), so
        // the track born there is a car for its first frames and a pedestrian once most of its
        // boxes are a person's. Once the run is over it is a pedestrian in every frame: its
        // tags, the list and "in this frame" agree with tracks.txt's class.
        use crate::video::synth::{SceneSpec, SynthObject};
        let person = |x: f64, vx: f64, color: [u8; 3]| SynthObject {
            x,
            y: 100.0,
            w: 16.0,
            h: 34.0,
            vx,
            vy: 0.0,
            start_frame: 100,
            end_frame: 150,
            color,
        };
        let spec = SceneSpec {
            width: 320,
            height: 240,
            frames: 150,
            objects: vec![
                person(140.0, -2.5, [250, 250, 250]),
                person(156.0, 2.5, [240, 240, 240]),
            ],
            noise: 3,
            seed: 7,
            jerk: None,
        };
        let store = analysed_with_tentative_objects(&spec);
        assert_eq!(store.totals.pedestrian, 2, "{:?}", store.totals);
        assert_eq!(store.totals.car, 0, "{:?}", store.totals);
        for r in &store.records {
            for o in r.objects.iter().filter(|o| o.confirmed && !o.is_group) {
                assert_eq!(
                    o.class,
                    Class::Pedestrian,
                    "#{} in frame {}",
                    o.id,
                    r.frame_idx + 1
                );
            }
        }
        assert!(store.frame_counts.iter().all(|fc| fc.visible[0] == 0));
    }

    #[test]
    fn a_missing_clip_fails_with_its_name() {
        let h = AnalysisHandle::start(Request::clip("/no/such/clip.avi"), Params::paper(), || {});
        let t = std::time::Instant::now();
        loop {
            let events = h.drain();
            if let Some(AnalysisEvent::Failed(e)) = events
                .into_iter()
                .find(|e| matches!(e, AnalysisEvent::Failed(_)))
            {
                assert!(
                    matches!(&*e, Error::Source { path, .. } if path.ends_with("clip.avi")),
                    "{e:?}"
                );
                assert!(e.to_string().contains("/no/such/clip.avi"), "{e}");
                break;
            }
            assert!(t.elapsed().as_secs() < 10);
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }

    #[test]
    fn cancel_stops_the_worker() {
        // A clip far longer than the time limit allows to analyse: only a cancel ends it.
        let mut spec = crate::video::synth::three_objects_scene(None);
        spec.frames = 1_000_000;
        let h = AnalysisHandle::start(
            Request::source(Box::new(spec.source())),
            Params::paper(),
            || {},
        );
        let t = std::time::Instant::now();
        while h.frames_done() < 5 {
            assert!(t.elapsed().as_secs() < 60, "the analysis starts");
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        h.cancel();
        let done_at_cancel = h.frames_done();
        let frames = std::sync::Arc::clone(&h.frames_done);
        // Joined on another thread, so that a worker that never stops fails the test.
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            h.join();
            let _ = tx.send(());
        });
        assert!(
            rx.recv_timeout(std::time::Duration::from_secs(30)).is_ok(),
            "the worker stops soon after a cancel"
        );
        let done = frames.load(Ordering::Relaxed);
        assert!(
            done < done_at_cancel + 1_000,
            "it stopped at frame {done}, soon after the cancel at {done_at_cancel}"
        );
    }
}
