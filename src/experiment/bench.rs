//! Timing of the pipeline, stage by stage and end to end (`trafficscope bench`, and the numbers
//! in the README's speed table).
//!
//! Two passes over the same frames of a source:
//! 1. **Stages**: one thread decodes a frame, then runs each step on it in turn, each timed on
//!    its own — decode (including the copy out of OpenCV and the frame hash), background (the
//!    per-pixel test and update, with shadow suppression when it is on; the median that
//!    initialises the model is reported apart, once),
//!    morphology, components (with the area filter and the
//!    final mask), tracking (predict, associate, update, delete,
//!    create) and recognition/counting (the aspect-ratio rule on every detection and the class
//!    counter; the tracker applies it to new objects only, so this is an upper bound). The
//!    per-pixel steps use all threads of the rayon pool, as in a real run.
//!    Beside our morphology and components, OpenCV's (`morphologyEx` with the same elliptical
//!    elements, `connectedComponentsWithStats` and the same area filter) run on the same mask,
//!    timed apart and checked to give the same blobs: the figures that justify keeping ours.
//! 2. **End to end**: [`crate::analysis::run::run`], exactly what `track` does (decoding on its own
//!    thread, each frame's background test beside the detection and tracking of the frame
//!    before), with the wall-clock time from opening the source to the last result.

use crate::image::{ColorImage, Mask};
use crate::pipeline::{
    background::BackgroundModel, bitmask, blobs, classify::classify, morphology, Tracker,
};
use crate::video::FrameSource;
use crate::{Params, Result};
use serde::Serialize;
use std::time::{Duration, Instant};

/// Milliseconds per frame of each stage.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct StageMs {
    pub decode: f64,
    pub background: f64,
    pub morphology: f64,
    pub components: f64,
    pub tracking: f64,
    pub recognition: f64,
}

impl StageMs {
    /// The sum of all stages.
    pub fn total(&self) -> f64 {
        self.decode
            + self.background
            + self.morphology
            + self.components
            + self.tracking
            + self.recognition
    }
}

/// Milliseconds per frame of OpenCV's morphology and components on the same masks.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct OpencvMs {
    /// `morphologyEx` close then open, on the unpacked mask.
    pub morphology: f64,
    /// `connectedComponentsWithStats` (8-connected), the area filter and the final mask.
    pub components: f64,
    /// Whether every frame's blobs (areas, boxes, centroids) and final mask were ours.
    pub same_result: bool,
}

/// The end-to-end figure.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct EndToEnd {
    pub frames: usize,
    pub seconds: f64,
    pub fps: f64,
}

/// Everything `trafficscope bench` prints.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BenchReport {
    pub source: String,
    pub width: usize,
    pub height: usize,
    pub frames: usize,
    /// Threads of the rayon pool that runs the per-pixel work.
    pub threads: usize,
    /// Whether the AVX2 per-pixel kernels ran (else the portable ones; the results are the same).
    pub avx2: bool,
    /// Milliseconds per frame of each stage, timed one at a time on one thread of control.
    pub ms_per_frame: StageMs,
    /// OpenCV's morphology and components on the same masks (not in the sum).
    pub opencv_ms_per_frame: OpencvMs,
    /// The sum of the stages, ms per frame.
    pub sum_ms_per_frame: f64,
    /// The sum of the stages as frames per second.
    pub sum_fps: f64,
    /// Frames that built the background model, and the time of that median, once, in ms.
    pub init_frames: usize,
    pub init_median_ms: f64,
    /// The whole run as `track` does it (decoding on its own thread).
    pub end_to_end: EndToEnd,
}

fn ms(d: Duration, n: usize) -> f64 {
    if n == 0 {
        0.0
    } else {
        d.as_secs_f64() * 1000.0 / n as f64
    }
}

/// Times the stages over up to `max_frames` frames of a source and the end-to-end run over the
/// same frames. `open` opens the source afresh (it is read three times: the stages, OpenCV's
/// morphology and components beside ours, the end-to-end run).
pub fn bench(
    open: impl Fn() -> Result<Box<dyn FrameSource>>,
    params: &Params,
    max_frames: Option<usize>,
) -> Result<BenchReport> {
    params.validate()?;
    let ours = stage_pass(open()?, params, max_frames, false)?;
    // OpenCV's steps in a pass of their own: between two frames they touch enough memory to
    // slow the next frame's background test, which the first pass times.
    let theirs = stage_pass(open()?, params, max_frames, true)?;
    let summary = crate::analysis::run::run(open()?, params, Some(ours.frames), |r| {
        std::hint::black_box(r);
        Ok(())
    })?;
    let frames = ours.frames;
    let mut r = report(
        &ours.info,
        frames,
        &ours.t,
        (ours.init_frames, ours.init_median),
        summary,
    );
    r.opencv_ms_per_frame = OpencvMs {
        morphology: ms(theirs.cv[0], theirs.frames),
        components: ms(theirs.cv[1], theirs.frames),
        same_result: theirs.cv_same,
    };
    Ok(r)
}

/// What one pass of [`stage_pass`] measured.
struct StagePass {
    info: crate::video::SourceInfo,
    frames: usize,
    /// Decode, background, morphology, components, tracking, recognition.
    t: [Duration; 6],
    init_frames: usize,
    init_median: Duration,
    /// OpenCV's morphology and components (with `opencv`), and whether they gave our blobs.
    cv: [Duration; 2],
    cv_same: bool,
}

/// One pass over up to `max_frames` frames of `source`, each stage timed on its own; with
/// `opencv`, OpenCV's morphology and components also run on each frame's raw mask, timed apart
/// and compared with ours.
fn stage_pass(
    mut source: Box<dyn FrameSource>,
    params: &Params,
    max_frames: Option<usize>,
    opencv: bool,
) -> Result<StagePass> {
    let limit = max_frames.unwrap_or(usize::MAX);
    let info = source.info().clone();
    // The pixel sizes at this frame size, as the pipeline uses them.
    let scaled = params.clone().at_frame_size(info.width, info.height);
    let params = &scaled;
    let mut cv = [Duration::ZERO; 2];
    let mut cv_same = true;
    let mut t = [Duration::ZERO; 6];
    let mut frames = 0usize;
    let mut init: Vec<ColorImage> = Vec::new();
    let mut model: Option<BackgroundModel> = None;
    let mut tracker = Tracker::new(params);
    let mut morph = morphology::MorphScratch::default();
    let mut comp = blobs::ComponentScratch::default();
    let mut bits = bitmask::BitImage::default();
    let mut init_median = Duration::ZERO;
    let mut init_frames = 0;
    let mut counts = [0u32; 3];
    let mut frame_idx = 0usize;
    let shadow = crate::pipeline::shadow::ShadowRule::of(params);
    let mut process =
        |frame: &ColorImage, model: &mut BackgroundModel, t: &mut [Duration; 6]| -> Result<()> {
            let s = Instant::now();
            // As the pipeline does it: the mask comes out of the model packed, is closed, opened
            // and labelled packed; only the final mask is unpacked.
            // With shadow suppression when the parameters turn it on (in the same pass).
            model.apply_bits_shadowed(frame, params, &mut bits, shadow.as_ref())?;
            let s1 = Instant::now();
            // The raw mask for OpenCV's morphology (not timed).
            let raw = opencv.then(|| bits.to_mask());
            let m0 = Instant::now();
            let (close_y, open_y) = params.radii_y();
            let radii = ((params.close_radius, close_y), (params.open_radius, open_y));
            if !morphology::close_open_bits_xy(&mut bits, radii.0, radii.1, &mut morph)? {
                let cleaned = morphology::close_open_opencv_xy(&bits.to_mask(), radii.0, radii.1)?;
                bits.pack(&cleaned);
            }
            let s2 = Instant::now();
            let (mask, detections) = blobs::components_bits(&bits, params.min_area, &mut comp);
            let s3 = Instant::now();
            if let Some(raw) = &raw {
                cv_same &= opencv_step(raw, params, (&mask, &detections), &mut cv)?;
            }
            let s3b = Instant::now();
            let objects = tracker.step(frame_idx, &detections);
            let s4 = Instant::now();
            for d in &detections {
                counts[classify(&d.bbox, params) as usize % 3] += 1;
            }
            let s5 = Instant::now();
            std::hint::black_box(&objects);
            frame_idx += 1;
            t[1] += s1 - s;
            t[2] += s2 - m0;
            t[3] += s3 - s2;
            t[4] += s4 - s3b;
            t[5] += s5 - s4;
            Ok(())
        };
    loop {
        if frames >= limit {
            break;
        }
        let s = Instant::now();
        let Some(frame) = source.next_frame()? else {
            break;
        };
        t[0] += s.elapsed();
        frames += 1;
        match model.as_mut() {
            Some(m) => process(&frame, m, &mut t)?,
            None => {
                init.push(frame);
                if init.len() >= params.init_frames as usize {
                    let s = Instant::now();
                    let mut m = bench_model(&init, params)?;
                    init_median = s.elapsed();
                    init_frames = init.len();
                    for f in std::mem::take(&mut init) {
                        process(&f, &mut m, &mut t)?;
                    }
                    model = Some(m);
                }
            }
        }
    }
    if model.is_none() && !init.is_empty() {
        let s = Instant::now();
        let mut m = bench_model(&init, params)?;
        init_median = s.elapsed();
        init_frames = init.len();
        for f in std::mem::take(&mut init) {
            process(&f, &mut m, &mut t)?;
        }
    }
    std::hint::black_box(counts);
    Ok(StagePass {
        info,
        frames,
        t,
        init_frames,
        init_median,
        cv,
        cv_same,
    })
}

/// OpenCV's morphology and components on the raw mask `raw`, each timed into `cv`; whether
/// they give `ours` (the final mask and blobs).
fn opencv_step(
    raw: &Mask,
    params: &Params,
    ours: (&Mask, &[blobs::Blob]),
    cv: &mut [Duration; 2],
) -> Result<bool> {
    let c0 = Instant::now();
    let (close_y, open_y) = params.radii_y();
    let cleaned = morphology::close_open_opencv_xy(
        raw,
        (params.close_radius, close_y),
        (params.open_radius, open_y),
    )?;
    let c1 = Instant::now();
    let (mask, found) = blobs::components_opencv(&cleaned, params.min_area)?;
    let c2 = Instant::now();
    cv[0] += c1 - c0;
    cv[1] += c2 - c1;
    Ok(&mask == ours.0 && found == ours.1)
}

/// The report from the stage times `t` (decode, background, morphology, components,
/// tracking, recognition) over `frames` frames, the initial median's frames and time, and the
/// end-to-end run.
fn report(
    info: &crate::video::SourceInfo,
    frames: usize,
    t: &[Duration; 6],
    (init_frames, init_median): (usize, Duration),
    summary: crate::analysis::run::RunSummary,
) -> BenchReport {
    let stages = StageMs {
        decode: ms(t[0], frames),
        background: ms(t[1], frames),
        morphology: ms(t[2], frames),
        components: ms(t[3], frames),
        tracking: ms(t[4], frames),
        recognition: ms(t[5], frames),
    };
    let sum = stages.total();
    BenchReport {
        source: info.path.display().to_string(),
        width: info.width,
        height: info.height,
        frames,
        threads: rayon::current_num_threads(),
        avx2: crate::pipeline::background::has_avx2(),
        ms_per_frame: stages,
        opencv_ms_per_frame: OpencvMs::default(),
        sum_ms_per_frame: sum,
        sum_fps: if sum > 0.0 { 1000.0 / sum } else { 0.0 },
        init_frames,
        init_median_ms: init_median.as_secs_f64() * 1000.0,
        end_to_end: EndToEnd {
            frames: summary.frames,
            seconds: summary.seconds,
            fps: summary.fps(),
        },
    }
}

/// The model the bench times: at half size with `model_scale` 2, as the pipeline makes it
/// (0, chosen from the scene in a run, is timed at full size).
fn bench_model(init: &[ColorImage], params: &Params) -> Result<BackgroundModel> {
    if params.model_scale == 2 {
        BackgroundModel::from_frames_halved(init, params)
    } else {
        BackgroundModel::from_frames(init, params)
    }
}
