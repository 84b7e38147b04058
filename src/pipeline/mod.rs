//! The method's pipeline, one pure module per step, values in and out.
//!
//! [`Pipeline`] strings the steps together for a stream of frames:
//! background subtraction ([`background`], with [`shadow`] suppression) → the region of
//! interest ([`roi`]), closing and opening ([`morphology`]), connected components and the area
//! filter ([`blobs`]), together [`detect`] → Kalman tracking ([`tracking`]) →
//! recognition and counting ([`classify`]).

pub mod background;
pub mod bitmask;
pub mod blobs;
pub mod classify;
pub mod detect;
pub mod morphology;
pub mod roi;
pub mod scene;
pub mod shadow;
pub mod stabilize;
pub mod subtractor;
pub mod tracking;

use crate::image::{ColorImage, Mask};
use crate::params::{Params, Resolved, StabilizeKind};
use crate::Result;
use bitmask::BitImage;
pub use blobs::{BBox, Blob};
pub use detect::{detect, detect_in, detect_packed, detect_with, DetectScratch};
pub use roi::Roi;
pub use stabilize::{Motion, MotionFit};
use std::sync::Arc;
pub use tracking as tracker;
/// The old paths of the tracker's modules (before it became [`tracking`]).
pub use tracking::kalman;
pub use tracking::{Counts, ObjectRecord, TrackObservation, Tracker};

/// Everything the pipeline knows about one frame.
#[derive(Debug, Clone)]
pub struct FrameResult {
    /// 0-based index of the frame in the source.
    pub frame_idx: usize,
    /// The final foreground mask (after morphology and the area filter).
    pub mask: Mask,
    /// Connected components that passed the area filter.
    pub detections: Vec<Blob>,
    /// Every live object in this frame (detected or predicted).
    pub objects: Vec<TrackObservation>,
    /// The raw foreground mask (before morphology), when asked for
    /// ([`Pipeline::keep_raw_masks`]).
    pub raw: Option<Mask>,
    /// With `stabilize` on: the frame's estimated global motion (background → frame
    /// coordinates); `None` when off. Everything else here is in the frame's coordinates
    /// either way (masks warped back, boxes mapped), so overlays line up with the frame shown.
    pub motion: Option<Motion>,
    /// With `stabilize` on: how well the motion fits, and whether it could be estimated (an
    /// unreliable frame did not update the background model).
    pub motion_fit: Option<MotionFit>,
    /// Each detection's colour histogram, for re-identification (empty unless `reid_frames`).
    pub appearances: Vec<tracking::appearance::Appearance>,
}

/// Hands memory freed by the allocator back to the system. The initialisation frames are the
/// peak of a run (100 frames: 620 MB at 1080p); glibc keeps such freed blocks in its arenas, so
/// without this the resident size stays at that peak for the rest of the run.
fn release_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        extern "C" {
            fn malloc_trim(pad: usize) -> std::os::raw::c_int;
        }
        // SAFETY: glibc's malloc_trim has no preconditions.
        unsafe {
            malloc_trim(0);
        }
    }
}

/// The whole method over a stream of frames.
///
/// The first `init_frames` frames are buffered to build the background model; then they are
/// judged against it in order, like every later frame. So [`Pipeline::push`] returns no result
/// for the first `init_frames − 1` frames, then all of them at once, then one per frame;
/// [`Pipeline::finish`] flushes a clip shorter than `init_frames`.
pub struct Pipeline {
    /// The parameters as given (validated), resolved into `params` at the first frame's size
    /// with `scale_to_frame` (`sized`; at no size, `(0, 0)`, before it and without
    /// `scale_to_frame`: the values as given), then adapted to the scene with the model.
    given: Params,
    params: Resolved,
    init: Vec<ColorImage>,
    model: Option<background::BackgroundModel>,
    /// MOG2 or KNN instead of the paper's model (they need no initialisation frames).
    opencv_bg: Option<subtractor::OpenCvSubtractor>,
    /// Keep each frame's raw foreground mask (before morphology) in its result.
    keep_raw: bool,
    tracker: Tracker,
    next_idx: usize,
    scratch: DetectScratch,
    /// Camera-shake compensation (made at the first frame, when the size is known).
    stabilizer: Option<stabilize::Stabilizer>,
    /// Each judged frame's motion, by frame index (to map trajectories back).
    motions: Vec<Motion>,
    /// Where detection happens (`None`: the whole frame).
    roi: Option<Arc<Roi>>,
    /// Shadow suppression (with the paper's model), from the parameters.
    shadow: Option<shadow::ShadowRule>,
    /// Whether the parameters have been resolved at the frame size (at the first frame).
    sized: bool,
    /// Judge frame k + 1 against the background while detecting and tracking frame k
    /// ([`Pipeline::overlap_stages`]).
    overlap: bool,
    /// With `overlap`: the frame whose raw mask is in `scratch.bits`, waiting for detection
    /// and tracking.
    pending: Option<Judged>,
    /// With `overlap`: the raw-mask buffer the next frame's background test writes into.
    spare_bits: BitImage,
    /// With `adapt_to_scene`: what the initialisation frames showed and what it changed.
    scene: Option<scene::Adaptation>,
    /// With `stabilize: auto`: the shake measured and the decision.
    shake: Option<stabilize::ShakeDecision>,
}

/// A frame through the background test (and shadow suppression), its raw mask packed in the
/// pipeline's detection buffer.
struct Judged {
    frame: ColorImage,
    raw: Option<Mask>,
}

impl Pipeline {
    /// A pipeline with validated parameters.
    pub fn new(params: Params) -> Result<Self> {
        params.validate()?;
        let shadow = shadow::ShadowRule::of(&params);
        let at_no_size = params.clone().at_frame_size(0, 0);
        Ok(Self {
            tracker: Tracker::new(&at_no_size),
            opencv_bg: subtractor::OpenCvSubtractor::from_params(&params)?,
            keep_raw: false,
            given: params,
            params: at_no_size,
            init: Vec::new(),
            model: None,
            next_idx: 0,
            scratch: DetectScratch::default(),
            stabilizer: None,
            motions: Vec::new(),
            roi: None,
            shadow,
            sized: false,
            overlap: false,
            pending: None,
            spare_bits: BitImage::default(),
            scene: None,
            shake: None,
        })
    }

    /// Restricts detection to a region of interest (`None`: the whole frame). Its size must be
    /// the frames' (checked at each frame).
    pub fn set_roi(&mut self, roi: Option<Arc<Roi>>) {
        self.roi = roi;
    }

    /// Whether results carry the raw foreground mask ([`FrameResult::raw`]), so that later
    /// stages can be re-run without the background model (the app keeps them).
    pub fn keep_raw_masks(&mut self, keep: bool) {
        self.keep_raw = keep;
    }

    /// Overlaps the two halves of each frame's work on the paper's model without
    /// stabilisation: the background test of frame k + 1 runs beside the detection and
    /// tracking of frame k (two threads of the pool), so the slower half sets the rate, not
    /// their sum. The results are the same, each one a frame later: a frame's result comes
    /// with the next frame's push, the last one with [`Pipeline::finish_with`]. Off by
    /// default (then every push returns its own frame's result); whole runs turn it on.
    pub fn overlap_stages(&mut self, on: bool) {
        self.overlap = on;
    }

    /// The parameters in use, once the first frame is in: resolved at its size
    /// ([`Params::at_frame_size`]), adapted to the scene once the model is built.
    pub fn params(&self) -> Option<&Resolved> {
        self.sized.then_some(&self.params)
    }

    /// Feeds the next frame; returns the results that became available.
    pub fn push(&mut self, frame: ColorImage) -> Result<Vec<FrameResult>> {
        let mut out = Vec::new();
        self.push_with(frame, &mut |r| {
            out.push(r);
            Ok(())
        })?;
        Ok(out)
    }

    /// Feeds the next frame; hands each result that became available to `on_result`, in order.
    /// Unlike [`Pipeline::push`] this never holds the results of the initialisation frames all
    /// at once, and frees each buffered frame as soon as it has been judged (that is the peak
    /// of a run's memory: `init_frames` frames).
    pub fn push_with(
        &mut self,
        frame: ColorImage,
        on_result: &mut dyn FnMut(FrameResult) -> Result<()>,
    ) -> Result<()> {
        if let Some(first) = self.init.first() {
            if first.width != frame.width || first.height != frame.height {
                return Err(crate::Error::Invalid(format!(
                    "frame {} is {}x{}, earlier frames are {}x{}",
                    self.next_idx + self.init.len() + 1,
                    frame.width,
                    frame.height,
                    first.width,
                    first.height
                )));
            }
        }
        if !self.sized {
            self.sized = true;
            if self.given.scale_to_frame {
                self.params = self.given.clone().at_frame_size(frame.width, frame.height);
                self.tracker = Tracker::new(&self.params);
            }
        }
        if !matches!(
            self.params.stabilize,
            StabilizeKind::Off | StabilizeKind::Auto
        ) && self.stabilizer.is_none()
        {
            self.stabilizer =
                stabilize::Stabilizer::new(self.params.stabilize, frame.width, frame.height)?;
        }
        if self.opencv_bg.is_some() {
            return on_result(self.process(&frame)?);
        }
        match self.model {
            Some(_) => self.process_owned(frame, on_result),
            None => {
                self.init.push(frame);
                if self.init.len() >= self.params.init_frames as usize {
                    self.flush_init(on_result)
                } else {
                    Ok(())
                }
            }
        }
    }

    /// Ends the stream: results for frames still buffered (a clip shorter than `init_frames`).
    pub fn finish(&mut self) -> Result<Vec<FrameResult>> {
        let mut out = Vec::new();
        self.finish_with(&mut |r| {
            out.push(r);
            Ok(())
        })?;
        Ok(out)
    }

    /// [`Pipeline::finish`], handing the results to `on_result`.
    pub fn finish_with(
        &mut self,
        on_result: &mut dyn FnMut(FrameResult) -> Result<()>,
    ) -> Result<()> {
        if self.model.is_none() && !self.init.is_empty() {
            self.flush_init(on_result)?;
        }
        if let Some(p) = self.pending.take() {
            on_result(self.detect_and_track(p)?)?;
        }
        Ok(())
    }

    fn flush_init(&mut self, on_result: &mut dyn FnMut(FrameResult) -> Result<()>) -> Result<()> {
        if self.params.stabilize == StabilizeKind::Auto {
            self.decide_stabilization()?;
        }
        if self.stabilizer.is_some() {
            return self.flush_init_stabilized(on_result);
        }
        self.model = Some(background::BackgroundModel::from_frames(
            &self.init,
            &self.params,
        )?);
        let frames = std::mem::take(&mut self.init);
        self.adapt_to_scene(&frames)?;
        self.choose_model_scale(&frames)?;
        // Each frame is dropped right after it has been judged.
        for f in frames {
            self.process_owned(f, on_result)?;
        }
        release_freed_memory();
        Ok(())
    }

    /// [`Pipeline::flush_init`] with stabilisation: the buffered frames are registered to each
    /// other and the median taken over the aligned frames ([`stabilize::register_init`]); they
    /// are then judged with the motions found.
    fn flush_init_stabilized(
        &mut self,
        on_result: &mut dyn FnMut(FrameResult) -> Result<()>,
    ) -> Result<()> {
        let Some(stab) = self.stabilizer.as_mut() else {
            return Err(crate::Error::Invalid("no stabiliser".into()));
        };
        let frames = std::mem::take(&mut self.init);
        let reg = stabilize::register_init(stab, frames, &self.params)?;
        self.model = Some(reg.model);
        self.adapt_to_scene(&reg.aligned)?;
        for (f, e) in reg.aligned.into_iter().zip(reg.estimates) {
            let r = self.judge(&f, e.motion, e.fit)?;
            drop(f);
            on_result(r)?;
        }
        release_freed_memory();
        Ok(())
    }

    /// `stabilize: auto`, with the initialisation frames buffered: registered (affine) when
    /// they shake, not at all otherwise ([`stabilize::decide`]).
    fn decide_stabilization(&mut self) -> Result<()> {
        let (mode, decision) = stabilize::decide(&self.init)?;
        self.params = self.params.changed(|p| p.stabilize = mode);
        if let Some(first) = self.init.first() {
            self.stabilizer = stabilize::Stabilizer::new(mode, first.width, first.height)?;
        }
        self.shake = decision;
        Ok(())
    }

    /// With `stabilize: auto`: the shake measured and what was decided (after the init frames).
    pub fn shake(&self) -> Option<&stabilize::ShakeDecision> {
        self.shake.as_ref()
    }

    /// With `adapt_to_scene`, once the background model is built: the scene measured on the
    /// initialisation frames and the parameters adapted to it ([`scene`]), before any frame is
    /// judged.
    fn adapt_to_scene(&mut self, frames: &[ColorImage]) -> Result<()> {
        if !self.params.adapt_to_scene || self.scene.is_some() {
            return Ok(());
        }
        let Some(model) = self.model.as_ref() else {
            return Ok(());
        };
        let measure = scene::probe(frames, model, &self.params, self.roi.as_deref())?;
        let (params, adaptation) = measure.adapt(&self.params);
        if params != self.params {
            self.params = params;
            self.tracker = Tracker::new(&self.params);
            self.shadow = shadow::ShadowRule::of(&self.params);
        }
        self.scene = Some(adaptation);
        Ok(())
    }

    /// `model_scale` 0 decided ([`background::reduced::choose`], the choice listed with the
    /// scene's changes); at 2 the model made again from the frames at half size.
    fn choose_model_scale(&mut self, frames: &[ColorImage]) -> Result<()> {
        if self.params.model_scale == 0 {
            let pixels = frames.first().map_or(0, |f| f.width * f.height);
            let length = self.scene.as_ref().and_then(|a| a.measure.median_length);
            let (scale, change) = background::reduced::choose(pixels, length);
            self.params = self.params.changed(|p| p.model_scale = scale);
            if let (Some(c), Some(a)) = (change, self.scene.as_mut()) {
                a.changes.push(c);
            }
        }
        if self.params.model_scale == 2 && self.opencv_bg.is_none() {
            let halved = background::BackgroundModel::from_frames_halved(frames, &self.params)?;
            self.model = Some(halved);
        }
        Ok(())
    }

    /// With `adapt_to_scene`: what the initialisation frames showed and what it changed.
    pub fn scene(&self) -> Option<&scene::Adaptation> {
        self.scene.as_ref()
    }

    fn process(&mut self, frame: &ColorImage) -> Result<FrameResult> {
        let Some(stab) = self.stabilizer.as_mut() else {
            return self.process_unstabilized(frame);
        };
        let mut fill = None;
        let estimate = if let Some(bg) = self.opencv_bg.as_ref() {
            // MOG2/KNN: the first frame's coordinates are the background's, and it is the
            // reference until the model's background image has formed (`init_frames` frames),
            // which then is.
            let estimate = if stab.has_reference() {
                stab.estimate(frame)?
            } else {
                stab.set_reference(&stabilize::grey_of(frame)?)?;
                stabilize::Estimate {
                    motion: Motion::IDENTITY,
                    fit: MotionFit {
                        reliable: true,
                        residual: 0.0,
                        tracked: 0,
                        inliers: 0,
                    },
                }
            };
            let spans = stabilize::valid_spans(&estimate.motion, frame.width, frame.height);
            let uncovered = spans.iter().any(|&(x0, x1)| x0 > 0 || x1 < frame.width);
            if uncovered || self.next_idx == self.params.init_frames as usize {
                fill = bg.background_image()?;
            }
            if self.next_idx == self.params.init_frames as usize {
                if let Some(img) = &fill {
                    stab.set_reference(&stabilize::grey_of(img)?)?;
                }
            }
            estimate
        } else {
            stab.estimate(frame)?
        };
        // A motion under half a pixel at every corner is a fixed camera's estimation noise:
        // applied as none (warping would only blur the frame).
        let motion = if stabilize::moved_px(&estimate.motion, frame) < stabilize::WARPED_PX {
            Motion::IDENTITY
        } else {
            estimate.motion
        };
        let warped = stabilize::warp_to_background(frame, &motion, fill.as_ref())?;
        self.judge(&warped, motion, estimate.fit)
    }

    /// One frame already warped into the background's coordinates, seen through `motion`: the
    /// foreground test on the pixels with data, detection and tracking there, and the results
    /// mapped to the frame's coordinates. A frame whose motion is unreliable does not update
    /// the background model.
    fn judge(
        &mut self,
        warped: &ColorImage,
        motion: Motion,
        fit: MotionFit,
    ) -> Result<FrameResult> {
        let spans = stabilize::valid_spans(&motion, warped.width, warped.height);
        let s = &mut self.scratch;
        if let Some(bg) = self.opencv_bg.as_mut() {
            let rate = if fit.reliable {
                self.params.learning_rate
            } else {
                0.0
            };
            let mut m = bg.apply(warped, rate)?;
            stabilize::clear_outside(&mut m, &spans);
            s.bits.pack(&m);
        } else {
            let model = self
                .model
                .as_mut()
                .ok_or_else(|| crate::Error::Invalid("no background model".into()))?;
            let params =
                stabilize::warped_params(&self.params, &motion, warped.width, warped.height);
            model.apply_bits_within(warped, &params, &mut s.bits, &spans, fit.reliable)?;
            if let Some(rule) = &self.shadow {
                shadow::suppress(&mut s.bits, warped, &model.mean(), rule)?;
            }
        }
        let raw = if self.keep_raw {
            Some(stabilize::mask_to_frame(&s.bits.to_mask(), &motion)?)
        } else {
            None
        };
        let (mask, detections) = detect_packed(s, &self.params, self.roi.as_deref())?;
        if let Some(stab) = self.stabilizer.as_mut() {
            stab.set_foreground(&mask)?;
        }
        let frame_idx = self.next_idx;
        self.next_idx += 1;
        let appearances = if self.params.reid_frames == 0 {
            Vec::new()
        } else {
            tracking::appearance::of_blobs(warped, &mask, &detections)
        };
        let objects = self.tracker.step_with(frame_idx, &detections, &appearances);
        self.motions.push(motion);
        Ok(FrameResult {
            frame_idx,
            mask: stabilize::mask_to_frame(&mask, &motion)?,
            detections: detections.iter().map(|d| map_blob(d, &motion)).collect(),
            objects: objects
                .into_iter()
                .map(|o| map_observation(o, &motion))
                .collect(),
            raw,
            motion: Some(motion),
            motion_fit: Some(fit),
            appearances,
        })
    }

    /// One frame after the initialisation: [`Pipeline::process`], or with
    /// [`Pipeline::overlap_stages`] on the paper's model without stabilisation, its background
    /// test beside the detection and tracking of the frame before (whose result is handed on).
    fn process_owned(
        &mut self,
        frame: ColorImage,
        on_result: &mut dyn FnMut(FrameResult) -> Result<()>,
    ) -> Result<()> {
        if !self.overlap || self.stabilizer.is_some() || self.opencv_bg.is_some() {
            return on_result(self.process(&frame)?);
        }
        let pending = self.pending.take();
        let mut next = std::mem::take(&mut self.spare_bits);
        let (judged, earlier) = {
            let Self {
                model,
                shadow,
                params,
                keep_raw,
                scratch,
                roi,
                tracker,
                next_idx,
                ..
            } = self;
            let front = || -> Result<Option<Mask>> {
                let model = model
                    .as_mut()
                    .ok_or_else(|| crate::Error::Invalid("no background model".into()))?;
                judge_background(model, shadow.as_ref(), params, &frame, &mut next, *keep_raw)
            };
            let back = || {
                pending
                    .map(|p| {
                        detect_and_track_in(
                            &p.frame,
                            p.raw,
                            params,
                            scratch,
                            roi.as_deref(),
                            tracker,
                            next_idx,
                        )
                    })
                    .transpose()
            };
            rayon::join(front, back)
        };
        // The frame just judged waits in the detection buffer; the one detected frees its own.
        std::mem::swap(&mut self.scratch.bits, &mut next);
        self.spare_bits = next;
        match judged {
            Ok(raw) => self.pending = Some(Judged { frame, raw }),
            Err(e) => {
                drop(earlier);
                return Err(e);
            }
        }
        match earlier? {
            Some(r) => on_result(r),
            None => Ok(()),
        }
    }

    /// One frame on the paper's model without stabilisation: background test, detection,
    /// tracking.
    fn process_unstabilized(&mut self, frame: &ColorImage) -> Result<FrameResult> {
        let raw = {
            let s = &mut self.scratch;
            if let Some(bg) = self.opencv_bg.as_mut() {
                let m = bg.apply(frame, self.params.learning_rate)?;
                s.bits.pack(&m);
                self.keep_raw.then(|| s.bits.to_mask())
            } else {
                let model = self
                    .model
                    .as_mut()
                    .ok_or_else(|| crate::Error::Invalid("no background model".into()))?;
                judge_background(
                    model,
                    self.shadow.as_ref(),
                    &self.params,
                    frame,
                    &mut s.bits,
                    self.keep_raw,
                )?
            }
        };
        detect_and_track_in(
            frame,
            raw,
            &self.params,
            &mut self.scratch,
            self.roi.as_deref(),
            &mut self.tracker,
            &mut self.next_idx,
        )
    }

    /// Detection and tracking of the frame waiting in the detection buffer.
    fn detect_and_track(&mut self, p: Judged) -> Result<FrameResult> {
        detect_and_track_in(
            &p.frame,
            p.raw,
            &self.params,
            &mut self.scratch,
            self.roi.as_deref(),
            &mut self.tracker,
            &mut self.next_idx,
        )
    }

    /// The paper's background model, once built.
    pub fn background_model(&self) -> Option<&background::BackgroundModel> {
        self.model.as_ref()
    }

    /// The tracker (live objects, counts). While stabilising, its boxes and trajectories are
    /// in the background's coordinates ([`Pipeline::into_objects`] maps them to the frames').
    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }

    /// Ends tracking: every object, live or deleted, with its whole trajectory, and the counts.
    /// While stabilising, each trajectory point is mapped to its frame's coordinates.
    pub fn into_objects(self) -> (Vec<ObjectRecord>, Counts) {
        let (mut objects, counts) = self.tracker.finish();
        if self.stabilizer.is_some() {
            let motion = |k: usize| self.motions.get(k).copied().unwrap_or_default();
            for o in &mut objects {
                o.first_bbox = motion(o.first_frame_idx).map_bbox(&o.first_bbox);
                for p in &mut o.trajectory {
                    (p.x, p.y) = motion(p.frame_idx).apply(p.x, p.y);
                }
            }
        }
        (objects, counts)
    }
}

/// The background test of one frame into `bits` (the paper's model, then shadow suppression
/// when on); the raw mask unpacked when `keep_raw`.
fn judge_background(
    model: &mut background::BackgroundModel,
    shadow: Option<&shadow::ShadowRule>,
    params: &Params,
    frame: &ColorImage,
    bits: &mut BitImage,
    keep_raw: bool,
) -> Result<Option<Mask>> {
    model.apply_bits_shadowed(frame, params, bits, shadow)?;
    Ok(keep_raw.then(|| bits.to_mask()))
}

/// Detection (on the raw mask in `scratch.bits`), the detections' colour histograms when
/// re-identification needs them, and tracking; the frame gets the next index.
fn detect_and_track_in(
    frame: &ColorImage,
    raw: Option<Mask>,
    params: &Resolved,
    scratch: &mut DetectScratch,
    roi: Option<&Roi>,
    tracker: &mut Tracker,
    next_idx: &mut usize,
) -> Result<FrameResult> {
    let (mask, detections) = detect_packed(scratch, params, roi)?;
    let frame_idx = *next_idx;
    *next_idx += 1;
    let appearances = if params.reid_frames == 0 {
        Vec::new()
    } else {
        tracking::appearance::of_blobs(frame, &mask, &detections)
    };
    let objects = tracker.step_with(frame_idx, &detections, &appearances);
    Ok(FrameResult {
        frame_idx,
        mask,
        detections,
        objects,
        raw,
        motion: None,
        motion_fit: None,
        appearances,
    })
}

pub use background::reduced::{HALVED_MIN_LENGTH, HALVED_MIN_PIXELS};

/// A detection in the background's coordinates, in the frame's.
fn map_blob(b: &Blob, m: &Motion) -> Blob {
    Blob {
        area: b.area,
        bbox: m.map_bbox(&b.bbox),
        centroid: m.apply(b.centroid.0, b.centroid.1),
    }
}

/// An object's observation in the background's coordinates, in the frame's.
fn map_observation(mut o: TrackObservation, m: &Motion) -> TrackObservation {
    o.bbox = m.map_bbox(&o.bbox);
    o.predicted = m.apply(o.predicted.0, o.predicted.1);
    o.velocity = m.apply_vector(o.velocity.0, o.velocity.1);
    for h in &mut o.hidden {
        h.bbox = m.map_bbox(&h.bbox);
    }
    o
}
