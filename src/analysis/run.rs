//! Runs a frame source through the whole pipeline: decoding on its own thread, results handed
//! to a callback frame by frame. The CLI's `track` and `bench` and the GUI's analysis use it.

use crate::pipeline::background::BackgroundModel;
use crate::pipeline::{Counts, FrameResult, ObjectRecord, Pipeline, Roi};
use crate::video::FrameSource;
use crate::{Params, Result};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::Instant;

/// What a whole run produced.
#[derive(Debug, Clone)]
pub struct RunSummary {
    pub frames: usize,
    pub seconds: f64,
    pub objects: Vec<ObjectRecord>,
    pub counts: Counts,
    /// Problems that did not stop the run (for example a video that ended early).
    pub warnings: Vec<String>,
    /// With `adapt_to_scene`: what the first frames showed and what it changed.
    pub scene: Option<crate::pipeline::scene::Adaptation>,
    /// With `stabilize: auto`: the shake measured and the decision.
    pub shake: Option<crate::pipeline::stabilize::ShakeDecision>,
}

impl RunSummary {
    pub fn fps(&self) -> f64 {
        if self.seconds > 0.0 {
            self.frames as f64 / self.seconds
        } else {
            0.0
        }
    }
}

/// Runs the pipeline over up to `max_frames` frames of `source`. `on_result` sees every frame's
/// result in order; it may fail (for example on a write error), which stops the run.
pub fn run(
    source: Box<dyn FrameSource>,
    params: &Params,
    max_frames: Option<usize>,
    on_result: impl FnMut(&FrameResult) -> Result<()>,
) -> Result<RunSummary> {
    run_observed(source, params, None, max_frames, false, |_| {}, on_result)
}

/// [`run`] with detection restricted to a region of interest.
pub fn run_in(
    source: Box<dyn FrameSource>,
    params: &Params,
    roi: Option<Arc<Roi>>,
    max_frames: Option<usize>,
    on_result: impl FnMut(&FrameResult) -> Result<()>,
) -> Result<RunSummary> {
    run_observed(source, params, roi, max_frames, false, |_| {}, on_result)
}

/// [`run_in`], with the raw masks kept in the results when `keep_raw`, and `on_model` called
/// once with the paper's background model as it stands after the initialisation frames.
pub fn run_observed(
    mut source: Box<dyn FrameSource>,
    params: &Params,
    roi: Option<Arc<Roi>>,
    max_frames: Option<usize>,
    keep_raw: bool,
    mut on_model: impl FnMut(&BackgroundModel),
    mut on_result: impl FnMut(&FrameResult) -> Result<()>,
) -> Result<RunSummary> {
    let start = Instant::now();
    source.sequential_only();
    let info = source.info().clone();
    let limit = max_frames.unwrap_or(usize::MAX);
    let mut pipeline = Pipeline::new(params.clone())?;
    pipeline.keep_raw_masks(keep_raw);
    pipeline.overlap_stages(true);
    pipeline.set_roi(roi);
    let mut model_seen = false;
    // Decoded frames waiting for the pipeline: enough to keep the decoder busy while the
    // pipeline judges the initialisation frames, within about 64 MB (8 frames at least).
    let frame_bytes = (info.width * info.height * 3).max(1);
    let (tx, rx) = mpsc::sync_channel(((64 << 20) / frame_bytes).clamp(8, 64));
    let decoder = std::thread::Builder::new()
        .name("decode".into())
        .spawn(move || {
            let mut n = 0;
            while n < limit {
                match source.next_frame() {
                    Ok(Some(f)) => {
                        n += 1;
                        if tx.send(Ok(f)).is_err() {
                            return;
                        }
                    }
                    Ok(None) => return,
                    Err(e) => {
                        let _ = tx.send(Err(e));
                        return;
                    }
                }
            }
        })
        .map_err(|e| crate::Error::Invalid(format!("cannot start the decoding thread: {e}")))?;
    let mut frames = 0;
    let mut warnings = Vec::new();
    let mut outcome: Result<()> = Ok(());
    for item in rx.iter() {
        let frame = match item {
            Ok(f) => f,
            Err(e) => {
                if frames == 0 {
                    outcome = Err(e);
                } else {
                    warnings.push(format!("decoding stopped at frame {}: {e}", frames + 1));
                }
                break;
            }
        };
        frames += 1;
        let step = pipeline.push_with(frame, &mut |r| on_result(&r));
        if let Err(e) = step {
            outcome = Err(e);
            break;
        }
        if !model_seen {
            if let Some(m) = pipeline.background_model() {
                on_model(m);
                model_seen = true;
            }
        }
    }
    drop(rx);
    let _ = decoder.join();
    outcome?;
    pipeline.finish_with(&mut |r| on_result(&r))?;
    if max_frames.is_none()
        && info.kind == crate::video::SourceKind::VideoFile
        && frames < info.frame_count
    {
        warnings.push(format!(
            "the video says it has {} frames but decoding stopped after frame {frames}",
            info.frame_count
        ));
    }
    let scene = pipeline.scene().cloned();
    let shake = pipeline.shake().cloned();
    let (objects, counts) = pipeline.into_objects();
    Ok(RunSummary {
        frames,
        seconds: start.elapsed().as_secs_f64(),
        objects,
        counts,
        warnings,
        scene,
        shake,
    })
}

/// Runs the pipeline over the whole of `source` and returns its final tracks as predictions
/// (what `track` writes to `tracks.txt`: objects never confirmed dropped, re-identified ones
/// under their first id, each with its final class), with the run's summary. For measuring
/// a configuration on a clip in memory (the generalisation suite, tests).
pub fn run_to_predictions(
    source: Box<dyn FrameSource>,
    params: &Params,
) -> Result<(crate::ground_truth::Predictions, RunSummary)> {
    let mut lines = String::new();
    let summary = run(source, params, None, |r| {
        super::output::mot_lines(r, &mut lines);
        Ok(())
    })?;
    let text = super::output::final_tracks(&lines, &summary.objects);
    let preds =
        crate::ground_truth::mot::parse_predictions(std::path::Path::new("tracks.txt"), &text)?;
    Ok((preds, summary))
}
