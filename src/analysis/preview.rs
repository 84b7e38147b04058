//! One frame re-computed at once after a parameter change, while the whole clip re-runs.

use super::{AnalysisStore, RleMask};
use crate::class::Class;
use crate::params::Stage;
use crate::pipeline::Blob;
use crate::Params;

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
    // Nothing analysed yet: nothing stored to compare with but the paper's values.
    let base = store.params.clone().unwrap_or_else(Params::paper);
    preview_from(store, &base, frame_idx, frame, params)
}

/// [`preview`] of a frame whose stored record was made with `base` (during a re-run, the frames
/// it has not reached yet hold the previous run's results, made with other parameters than the
/// run's own).
pub fn preview_from(
    store: &AnalysisStore,
    base: &Params,
    frame_idx: usize,
    frame: Option<&crate::image::ColorImage>,
    params: &Params,
) -> crate::Result<Option<Preview>> {
    let start = std::time::Instant::now();
    let record = store.record(frame_idx);
    let settled = store.settle(params);
    let stage = store.settle(base).rerun_from(&settled);
    // At no size before anything was analysed (the values as given).
    let (w, h) = store.info.as_ref().map_or((0, 0), |i| (i.width, i.height));
    let given = params;
    let params = &settled.resolved(w, h);
    let classify = |d: &Blob| (*d, crate::pipeline::classify::classify(&d.bbox, params));
    let (mask, detections, exact) = match stage {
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
                || store.settle(base).stabilize != crate::params::StabilizeKind::Off
            {
                return Ok(None);
            }
            let (Some(model), Some(frame)) = (store.init_model.as_ref(), frame) else {
                return Ok(None);
            };
            // The initial model in the precision asked for (from a run in the other one, its
            // values rounded or widened).
            let mut model = model.with_precision(params.half_precision);
            let mut scratch = crate::pipeline::DetectScratch::default();
            model.apply_bits_shadowed(
                frame,
                params,
                &mut scratch.bits,
                crate::pipeline::shadow::ShadowRule::of(params).as_ref(),
            )?;
            let (mask, dets) = crate::pipeline::detect_packed(&mut scratch, params, None)?;
            (
                RleMask::encode(&mask),
                dets.iter().map(classify).collect(),
                false,
            )
        }
    };
    Ok(Some(Preview {
        frame_idx,
        params: given.clone(),
        mask,
        detections,
        exact,
        millis: start.elapsed().as_secs_f64() * 1000.0,
    }))
}
