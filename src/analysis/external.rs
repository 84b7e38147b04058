//! Our tracking and recognition on another detector's boxes (`track --detections det.txt`):
//! each frame's detections with a confidence of at least the threshold become the tracker's
//! blobs (the box, its area, its centre), in the file's order; the frames are decoded only for
//! their pixels inside the boxes (the colour histograms of re-identification) and their size.
//! Everything after detection — Kalman tracking, tentative objects, re-identification, people
//! side by side, recognition over time, counting — is the pipeline's, with the same parameters.
//! The background model is not run: its parameters have no effect.

use super::run::RunSummary;
use crate::ground_truth::detections::DetectionsByFrame;
use crate::image::Mask;
use crate::pipeline::{Blob, FrameResult, Tracker};
use crate::video::FrameSource;
use crate::{Params, Result};
use std::time::Instant;

/// The boxes of one frame with `conf ≥ min_confidence`, as blobs, and their filled mask.
fn frame_blobs(
    dets: &DetectionsByFrame,
    frame: usize,
    min_confidence: f64,
    width: usize,
    height: usize,
) -> (Vec<Blob>, Mask) {
    let mut mask = Mask::new(width, height);
    let mut blobs = Vec::new();
    for d in dets.get(&frame).into_iter().flatten() {
        if d.conf < min_confidence {
            continue;
        }
        let b = d.bbox;
        let x0 = b.x.max(0.0).floor() as usize;
        let y0 = b.y.max(0.0).floor() as usize;
        let x1 = ((b.x + b.w).ceil().max(0.0) as usize).min(width);
        let y1 = ((b.y + b.h).ceil().max(0.0) as usize).min(height);
        for y in y0..y1 {
            mask.data[y * width + x0.min(x1)..y * width + x1].fill(255);
        }
        blobs.push(Blob {
            area: (b.w * b.h).round().clamp(1.0, f64::from(u32::MAX)) as u32,
            bbox: b,
            centroid: (b.x + b.w / 2.0, b.y + b.h / 2.0),
        });
    }
    (blobs, mask)
}

/// Tracks the detections of `dets` over up to `max_frames` frames of `source`; `on_result`
/// sees every frame's result in order (its mask: the kept boxes, filled).
pub fn run_on_detections(
    mut source: Box<dyn FrameSource>,
    params: &Params,
    dets: &DetectionsByFrame,
    min_confidence: f64,
    max_frames: Option<usize>,
    mut on_result: impl FnMut(&FrameResult) -> Result<()>,
) -> Result<RunSummary> {
    params.validate()?;
    let start = Instant::now();
    let info = source.info().clone();
    let (w, h) = if params.scale_to_frame {
        (info.width, info.height)
    } else {
        (0, 0)
    };
    let params = params.clone().at_frame_size(w, h);
    let mut tracker = Tracker::new(&params);
    let limit = max_frames.unwrap_or(usize::MAX);
    let mut warnings = Vec::new();
    let mut frames = 0usize;
    while frames < limit {
        let frame = match source.next_frame() {
            Ok(Some(f)) => f,
            Ok(None) => break,
            Err(e) if frames > 0 => {
                warnings.push(format!("decoding stopped at frame {}: {e}", frames + 1));
                break;
            }
            Err(e) => return Err(e),
        };
        let (blobs, mask) =
            frame_blobs(dets, frames + 1, min_confidence, frame.width, frame.height);
        let appearances = if params.reid_frames > 0 {
            crate::pipeline::tracking::appearance::of_blobs(&frame, &mask, &blobs)
        } else {
            Vec::new()
        };
        let objects = tracker.step_with(frames, &blobs, &appearances);
        let result = FrameResult {
            frame_idx: frames,
            mask,
            detections: blobs,
            objects,
            raw: None,
            motion: None,
            motion_fit: None,
            appearances,
        };
        on_result(&result)?;
        frames += 1;
    }
    let last = dets.keys().next_back().copied().filter(|&f| f > frames);
    if let (Some(last), None) = (last, max_frames) {
        warnings.push(format!(
            "the detections reach frame {last}, beyond the {frames} frames tracked: those boxes were not used"
        ));
    }
    let (objects, counts) = tracker.finish();
    Ok(RunSummary {
        frames,
        seconds: start.elapsed().as_secs_f64(),
        objects,
        counts,
        warnings,
        scene: None,
        shake: None,
    })
}
