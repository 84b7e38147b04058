//! The stabiliser: each frame's motion against a fixed reference, estimated on its own (the
//! previous frame's estimate is never reused), with a measure of how well it fits and whether
//! it could be estimated at all.

use super::dense::{as_f32, blurred, floats, Dense, Template};
use super::features;
use super::warp::{check_grey, grey_of};
use super::{Motion, ESTIMATE_SIDE, FOREGROUND_MARGIN};
use crate::image::{ColorImage, Mask};
use crate::params::StabilizeKind;
use crate::{Error, Result};
use opencv::core::{Mat, Size, CV_32F};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// A frame is reliable only when its photometric residual is at most this times the median
/// residual of recent reliable frames plus [`COST_SLACK`] grey levels.
const COST_FACTOR: f64 = 2.0;
const COST_SLACK: f64 = 2.0;
/// Reliable residuals remembered for that median.
const COST_HISTORY: usize = 50;
/// How far (px of the estimation image) the dense refinement may move the feature estimate.
const REFINE_REACH: f64 = 2.0;
/// A dense pass that moved the estimate less than this (px) is not repeated.
const SETTLED: f64 = 0.05;

/// How a frame's motion was found and how well it fits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MotionFit {
    /// Whether the motion could be estimated: enough tracked corners agree on it (or, where
    /// they do not, the dense fit converged from phase correlation), and the aligned frame
    /// differs from the reference about as little as frames usually do. An unreliable frame
    /// does not update the background model.
    pub reliable: bool,
    /// Mean absolute grey-level difference between the aligned frame and the reference after
    /// matching gain and offset (each pixel's capped at 20; last frame's foreground left out).
    pub residual: f64,
    /// Corners of the reference tracked into the frame (forward and back).
    pub tracked: u32,
    /// Of those, how many agree with the motion (within 1.5 px of the estimation image).
    pub inliers: u32,
}

/// A frame's motion and its fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub motion: Motion,
    pub fit: MotionFit,
}

/// Estimates each frame's motion against a fixed reference image. Holds the estimation sizes,
/// the Hann window, the prepared reference and the last frame's foreground.
pub struct Stabilizer {
    mode: StabilizeKind,
    width: usize,
    height: usize,
    /// Estimation images are the full ones resized by this (≤ 1).
    scale: f64,
    small: Size,
    window: Mat,
    /// Last frame's foreground in the background's coordinates, at the estimation size,
    /// grown by [`FOREGROUND_MARGIN`]: true where foreground.
    last_foreground: Option<Vec<bool>>,
    kernel: Mat,
    template: Option<Template>,
    /// Residuals of recent reliable frames.
    costs: VecDeque<f64>,
}

impl std::fmt::Debug for Stabilizer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Stabilizer({:?}, {}x{})",
            self.mode, self.width, self.height
        )
    }
}

impl Stabilizer {
    /// A stabiliser for frames of `width`×`height`, or `None` when `mode` is off.
    pub fn new(mode: StabilizeKind, width: usize, height: usize) -> Result<Option<Self>> {
        if mode == StabilizeKind::Off {
            return Ok(None);
        }
        if width < 16 || height < 16 {
            return Err(Error::Invalid(format!(
                "stabilize needs frames of at least 16x16 pixels, these are {width}x{height}"
            )));
        }
        let side = width.max(height);
        let scale = if side > ESTIMATE_SIDE {
            ESTIMATE_SIDE as f64 / side as f64
        } else {
            1.0
        };
        let small = Size::new(
            ((width as f64 * scale).round() as i32).max(16),
            ((height as f64 * scale).round() as i32).max(16),
        );
        // The exact scale of the resized images (resize uses dsize / size per axis; the two
        // differ by less than a pixel in a hundred, taken as one).
        let scale = f64::from(small.width) / width as f64;
        let mut window = Mat::default();
        imgproc::create_hanning_window(&mut window, small, CV_32F)?;
        let r = FOREGROUND_MARGIN;
        let kernel = imgproc::get_structuring_element_def(
            imgproc::MORPH_RECT,
            Size::new(2 * r + 1, 2 * r + 1),
        )?;
        Ok(Some(Self {
            mode,
            width,
            height,
            scale,
            small,
            window,
            last_foreground: None,
            kernel,
            template: None,
            costs: VecDeque::new(),
        }))
    }

    /// The mode.
    pub fn mode(&self) -> StabilizeKind {
        self.mode
    }

    /// The frame size.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// A grey full-size image shrunk to the estimation size (unchanged when no shrinking).
    pub fn shrink(&self, grey: &Mat) -> Result<Mat> {
        if grey.cols() == self.small.width && grey.rows() == self.small.height {
            return Ok(grey.try_clone()?);
        }
        let mut out = Mat::default();
        imgproc::resize(grey, &mut out, self.small, 0.0, 0.0, imgproc::INTER_AREA)?;
        Ok(out)
    }

    /// Sets what frames are registered to: a full-size grey image in the background's
    /// coordinates. The pipeline sets it once (the paper's background as initialised; for
    /// MOG2/KNN, the first frame, then their background image once it has formed) and keeps
    /// it: a reference that followed the registered frames would drift with their errors.
    pub fn set_reference(&mut self, grey: &Mat) -> Result<()> {
        check_grey(grey)?;
        if grey.cols() as usize != self.width || grey.rows() as usize != self.height {
            return Err(Error::Invalid("reference size mismatch".into()));
        }
        let small = self.shrink(grey)?;
        self.set_reference_small(small)
    }

    /// [`Stabilizer::set_reference`] with a grey image already at the estimation size.
    pub fn set_reference_small(&mut self, small: Mat) -> Result<()> {
        check_grey(&small)?;
        if small.cols() != self.small.width || small.rows() != self.small.height {
            return Err(Error::Invalid("reference size mismatch".into()));
        }
        let t = floats(&blurred(&small)?)?;
        let (w, h) = (self.small.width as usize, self.small.height as usize);
        let (mut tx, mut ty) = (vec![0f32; w * h], vec![0f32; w * h]);
        for y in 1..h.saturating_sub(1) {
            for x in 1..w.saturating_sub(1) {
                let i = y * w + x;
                tx[i] = 0.5 * (t[i + 1] - t[i - 1]);
                ty[i] = 0.5 * (t[i + w] - t[i - w]);
            }
        }
        self.costs.clear();
        self.template = Some(Template {
            t,
            tx,
            ty,
            plain: as_f32(&small)?,
            corners: features::corners(&small)?,
            pyramid: features::pyramid(&small)?,
        });
        Ok(())
    }

    /// Whether a reference is set.
    pub fn has_reference(&self) -> bool {
        self.template.is_some()
    }

    /// Corners of the reference that are tracked (estimation image coordinates).
    pub fn reference_corners(&self) -> usize {
        self.template.as_ref().map_or(0, |t| t.corners.len())
    }

    /// Remembers the foreground of the frame just judged (background coordinates, full size),
    /// to keep it out of the next frame's dense fit.
    pub fn set_foreground(&mut self, mask: &Mask) -> Result<()> {
        if mask.width != self.width || mask.height != self.height {
            return Err(Error::Invalid("foreground mask size mismatch".into()));
        }
        let src = mask.as_mat()?;
        let mut small = Mat::default();
        // Area averaging then any non-zero: a pixel touched by the foreground is foreground.
        imgproc::resize(&src, &mut small, self.small, 0.0, 0.0, imgproc::INTER_AREA)?;
        let mut grown = Mat::default();
        imgproc::dilate_def(&small, &mut grown, &self.kernel)?;
        self.last_foreground = Some(grown.data_bytes()?.iter().map(|&v| v != 0).collect());
        Ok(())
    }

    /// Forgets the last frame's foreground (the next fit uses every pixel).
    pub fn clear_foreground(&mut self) {
        self.last_foreground = None;
    }

    /// Estimates the motion of `frame` (full size, BGR) against the reference, from this frame
    /// alone. Never fails on a hard image: a frame whose motion cannot be found gets the best
    /// guess there is (the identity when nothing fits better), marked unreliable.
    pub fn estimate(&mut self, frame: &ColorImage) -> Result<Estimate> {
        let grey = self.small_grey(frame)?;
        self.estimate_grey_small(&grey)
    }

    /// `frame` (full size, BGR) in grey at the estimation size.
    fn small_grey(&self, frame: &ColorImage) -> Result<Mat> {
        if frame.width != self.width || frame.height != self.height {
            return Err(Error::Invalid(format!(
                "frame is {}x{}, the stabiliser's {}x{}",
                frame.width, frame.height, self.width, self.height
            )));
        }
        self.shrink(&grey_of(frame)?)
    }

    /// The estimation size, and the scale from full-size images to it.
    pub fn small_size(&self) -> (Size, f64) {
        (self.small, self.scale)
    }

    /// [`Stabilizer::estimate`] of a grey image already at the estimation size (the motion is
    /// still that of the full-size frame).
    pub fn estimate_grey_small(&mut self, grey: &Mat) -> Result<Estimate> {
        let (small, mut fit, determined) = self.fit_grey_small(grey)?;
        let typical = self.typical_cost();
        let cost_ok = typical.is_none_or(|t| fit.residual <= COST_FACTOR * t + COST_SLACK);
        fit.reliable = determined && cost_ok && fit.residual.is_finite();
        if fit.reliable {
            self.costs.push_back(fit.residual);
            if self.costs.len() > COST_HISTORY {
                self.costs.pop_front();
            }
        }
        Ok(Estimate {
            motion: self.full_size(&small),
            fit,
        })
    }

    /// The motion of `frame` against the reference, as [`Stabilizer::estimate`] finds it, but
    /// without recording its fit (the history that judges the reliability of later fits is left
    /// as it was), so that several frames can be measured at once.
    pub fn motion_of(&self, frame: &ColorImage) -> Result<Motion> {
        let (small, _, _) = self.fit_grey_small(&self.small_grey(frame)?)?;
        Ok(self.full_size(&small))
    }

    /// [`Stabilizer::estimate_small`] of a grey image at the estimation size, checked, against
    /// the reference.
    fn fit_grey_small(&self, grey: &Mat) -> Result<(Motion, MotionFit, bool)> {
        check_grey(grey)?;
        if grey.cols() != self.small.width || grey.rows() != self.small.height {
            return Err(Error::Invalid("grey image size mismatch".into()));
        }
        let Some(tpl) = self.template.as_ref() else {
            return Err(Error::Invalid("no reference to stabilise against".into()));
        };
        self.estimate_small(tpl, grey)
    }

    /// A motion found on the estimation images, for the full-size frames (translation only
    /// in that mode).
    fn full_size(&self, small: &Motion) -> Motion {
        let mut motion = small.scaled(1.0 / self.scale);
        if self.mode == StabilizeKind::Translation {
            motion.m[0] = 1.0;
            motion.m[1] = 0.0;
            motion.m[3] = 0.0;
            motion.m[4] = 1.0;
        }
        motion
    }

    /// The dense fit's view of the stabiliser.
    fn dense(&self) -> Dense<'_> {
        Dense {
            small: self.small,
            affine: self.mode == StabilizeKind::Affine,
            kernel: &self.kernel,
            last_foreground: self.last_foreground.as_deref(),
        }
    }

    /// The median residual of recent reliable frames.
    fn typical_cost(&self) -> Option<f64> {
        if self.costs.len() < 3 {
            return None;
        }
        let mut c: Vec<f64> = self.costs.iter().copied().collect();
        c.sort_by(f64::total_cmp);
        Some(c[c.len() / 2])
    }

    /// The motion on the estimation images, its fit (`reliable` left to the caller), and
    /// whether it was determined (by agreeing corners, or a converged dense fit).
    fn estimate_small(&self, tpl: &Template, grey: &Mat) -> Result<(Motion, MotionFit, bool)> {
        let (sw, sh) = (self.small.width as usize, self.small.height as usize);
        let image = blurred(grey)?;
        // 1. Corners of the reference tracked into the frame, and the motion they agree on.
        let tracks = if tpl.corners.is_empty() {
            Vec::new()
        } else {
            features::track(&tpl.pyramid, &features::pyramid(grey)?, &tpl.corners)?
        };
        let feature = features::fit(&tracks, self.mode)
            .filter(|f| f.agrees(tracks.len()) && f.motion.is_plausible(sw, sh));
        // 2. Without agreeing corners: phase correlation or no motion, whichever fits better.
        let start = match &feature {
            Some(f) => f.motion,
            None => self.fallback_start(tpl, &image, grey)?,
        };
        let start_cost = self.dense().cost(tpl, &image, &start)?;
        // 3. Dense Lucas–Kanade from there, twice, each time without the pixels that do not
        //    fit (moving objects: last frame's foreground, and whatever differs much from the
        //    reference once aligned); a result that wanders off or fits worse is not taken.
        let reach = match self.mode {
            StabilizeKind::Affine => REFINE_REACH.max(0.02 * sw.max(sh) as f64),
            _ => REFINE_REACH,
        };
        let mut current = start;
        let mut converged = false;
        for _ in 0..2 {
            let keep = self.dense().fitting_pixels(tpl, &image, &current)?;
            let refined = self
                .dense()
                .lucas_kanade(tpl, &image, current, &keep)?
                .filter(|m| m.is_plausible(sw, sh))
                .filter(|m| m.max_corner_distance(&start, sw, sh) < reach);
            match refined {
                Some(m) => {
                    // Settled: the pixels that fit would not change.
                    let settled = m.max_corner_distance(&current, sw, sh) < SETTLED;
                    current = m;
                    converged = true;
                    if settled {
                        break;
                    }
                }
                None => break,
            }
        }
        let mut cost = start_cost;
        if current != start {
            cost = self.dense().cost(tpl, &image, &current)?;
            if cost > start_cost {
                (current, cost) = (start, start_cost);
            }
        }
        let inliers = feature.map_or_else(|| count_inliers(&tracks, &current), |f| f.inliers);
        let fit = MotionFit {
            reliable: false,
            residual: cost,
            tracked: tracks.len() as u32,
            inliers: inliers as u32,
        };
        Ok((current, fit, feature.is_some() || converged))
    }

    /// The start of the dense fit when the corners do not agree: phase correlation's shift
    /// (a global search) or no motion, whichever fits better.
    fn fallback_start(&self, tpl: &Template, image: &Mat, grey: &Mat) -> Result<Motion> {
        let (sw, sh) = (self.small.width as usize, self.small.height as usize);
        let mut response = 0.0;
        let d = imgproc::phase_correlate(
            &tpl.plain,
            &as_f32(grey)?,
            &self.window,
            Some(&mut response),
        )?;
        let pc = Motion::translation(d.x, d.y);
        if pc.is_plausible(sw, sh) && response.is_finite() {
            let c = self.dense().cost(tpl, image, &pc)?;
            if c < self.dense().cost(tpl, image, &Motion::IDENTITY)? {
                return Ok(pc);
            }
        }
        Ok(Motion::IDENTITY)
    }
}

/// Tracks within the inlier distance of `motion`.
fn count_inliers(tracks: &[features::Track], motion: &Motion) -> usize {
    tracks
        .iter()
        .filter(|t| {
            let (x, y) = motion.apply(t.0 .0, t.0 .1);
            (x - t.1 .0).hypot(y - t.1 .1) <= features::INLIER_DISTANCE
        })
        .count()
}
