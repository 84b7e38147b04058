//! The method's pipeline, one pure module per step, values in and out.
//!
//! [`Pipeline`] strings the steps together for a stream of frames:
//! background subtraction ([`background`]) → closing and opening ([`morphology`]) → connected
//! components and the area filter ([`blobs`]) → Kalman tracking ([`tracker`], [`kalman`]) →
//! recognition and counting ([`classify`]).

pub mod background;
pub mod blobs;
pub mod classify;
pub mod kalman;
pub mod morphology;
pub mod tracker;

use crate::image::{ColorImage, Mask};
use crate::params::Params;
use crate::Result;
pub use blobs::{BBox, Blob};
pub use tracker::{Counts, ObjectRecord, TrackObservation, Tracker};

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
}

/// Detection of one frame: the raw background-subtraction mask through morphology and
/// connected components. Pure; reused by the pipeline and by re-runs of later stages.
pub fn detect(raw: &Mask, params: &Params) -> Result<(Mask, Vec<Blob>)> {
    let cleaned = morphology::close_open(raw, params.close_radius, params.open_radius)?;
    blobs::components(&cleaned, params.min_area)
}

/// The whole method over a stream of frames.
///
/// The first `init_frames` frames are buffered to build the background model; then they are
/// judged against it in order, like every later frame. So [`Pipeline::push`] returns no result
/// for the first `init_frames − 1` frames, then all of them at once, then one per frame;
/// [`Pipeline::finish`] flushes a clip shorter than `init_frames`.
pub struct Pipeline {
    params: Params,
    init: Vec<ColorImage>,
    model: Option<background::BackgroundModel>,
    tracker: Tracker,
    next_idx: usize,
}

impl Pipeline {
    /// A pipeline with validated parameters.
    pub fn new(params: Params) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            tracker: Tracker::new(&params),
            params,
            init: Vec::new(),
            model: None,
            next_idx: 0,
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Feeds the next frame; returns the results that became available.
    pub fn push(&mut self, frame: ColorImage) -> Result<Vec<FrameResult>> {
        if let Some(first) = self.init.first().or(None) {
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
        match self.model {
            Some(_) => Ok(vec![self.process(&frame)?]),
            None => {
                self.init.push(frame);
                if self.init.len() >= self.params.init_frames as usize {
                    self.flush_init()
                } else {
                    Ok(Vec::new())
                }
            }
        }
    }

    /// Ends the stream: results for frames still buffered (a clip shorter than `init_frames`).
    pub fn finish(&mut self) -> Result<Vec<FrameResult>> {
        if self.model.is_none() && !self.init.is_empty() {
            return self.flush_init();
        }
        Ok(Vec::new())
    }

    fn flush_init(&mut self) -> Result<Vec<FrameResult>> {
        self.model = Some(background::BackgroundModel::from_frames(
            &self.init,
            &self.params,
        )?);
        let frames = std::mem::take(&mut self.init);
        frames.iter().map(|f| self.process(f)).collect()
    }

    fn process(&mut self, frame: &ColorImage) -> Result<FrameResult> {
        let model = self
            .model
            .as_mut()
            .ok_or_else(|| crate::Error::Invalid("no background model".into()))?;
        let raw = model.apply(frame, &self.params)?;
        let (mask, detections) = detect(&raw, &self.params)?;
        let frame_idx = self.next_idx;
        self.next_idx += 1;
        let objects = self.tracker.step(frame_idx, &detections);
        Ok(FrameResult {
            frame_idx,
            mask,
            detections,
            objects,
        })
    }

    /// The tracker (live objects, counts).
    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }

    /// Ends tracking: every object, live or deleted, with its whole trajectory, and the counts.
    pub fn into_objects(self) -> (Vec<ObjectRecord>, Counts) {
        self.tracker.finish()
    }
}
