//! Camera-shake compensation (`stabilize` = `"translation"` or `"affine"`; beyond the paper).
//!
//! Before the foreground test, each frame's global motion against the background is
//! estimated and the frame is warped into the background's coordinates:
//!
//! 1. Both images are made grey and, when the frame is larger than [`ESTIMATE_SIDE`] pixels
//!    on a side, shrunk (area averaging) for speed.
//! 2. **Phase correlation** (`imgproc::phase_correlate`, Hann window) finds the translation:
//!    a global search, so a one-frame jerk of tens of pixels is found as easily as a small one.
//! 3. **Lucas–Kanade** refines it to sub-pixel precision (and fits the affine part in affine
//!    mode): inverse-compositional Gauss–Newton (Baker & Matthews) on the blurred images, the
//!    reference's gradients computed once, a gain and an offset matched at each step. It was
//!    written here instead of calling OpenCV's ECC (`video::find_transform_ecc`), which gave the
//!    same estimates on the test clips at 1.5–3 ms per iteration on a 320x240 image, against a
//!    fraction of a millisecond. Run twice, each time without the pixels that do not fit: last
//!    frame's foreground (grown by a margin) and any pixel differing from the reference by much
//!    more than the mean difference — so moving objects do not pull the fit. Should it fail or
//!    return something implausible, the phase-correlation estimate stands.
//! 4. The frame is warped (`imgproc::warp_affine`, bilinear) into the background's coordinates.
//!    The pixels of the background that the frame does not cover have no data: the model
//!    neither tests them (they are never foreground) nor updates them.
//!
//! The reference is fixed: the paper model's background as initialised (grey); for MOG2 and
//! KNN, the first frame, then their background image at frame `init_frames`. (A reference that
//! followed the model drifted with the registration errors: 0.4 px over 700 highway frames.)
//! During the paper model's initialisation, each buffered frame is registered to the first one,
//! so the median is built from aligned frames and the background's coordinates are those of the
//! first frame.
//!
//! What the pipeline reports ([`super::FrameResult`]) is in the **frame's** coordinates, so
//! that overlays line up with the pixels shown: the mask is warped back (nearest neighbour) and
//! the boxes, centres and trajectories are mapped by [`Motion`]. Detection and tracking
//! themselves work in the background's coordinates, where the scene stands still and the
//! Kalman filter's constant-velocity model holds through a jerk.

use crate::image::{ColorImage, Mask};
use crate::params::StabilizeKind;
use crate::pipeline::BBox;
use crate::{Error, Result};
use opencv::core::{self, Mat, Scalar, Size, CV_32F, CV_8U};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

/// Motion is estimated on images whose larger side is at most this (larger frames are shrunk).
pub const ESTIMATE_SIDE: usize = 320;

/// Phase correlation runs when the last frame's estimate fits this frame worse than this times
/// the usual fit plus [`SEARCH_SLACK`] grey levels, and at least every [`SEARCH_EVERY`] frames.
const SEARCH_FACTOR: f64 = 1.5;
const SEARCH_SLACK: f64 = 0.5;
const SEARCH_EVERY: usize = 25;

/// Lucas–Kanade: iterations at most, and the step (largest corner displacement, px of the
/// estimation image) below which it has converged: OpenCV's warps place pixels to 1/32 px, so
/// smaller steps only cycle.
const LK_ITERATIONS: usize = 20;
const LK_DONE: f64 = 1.0 / 32.0;

/// Radius, in pixels of the estimation image, by which last frame's foreground is grown before
/// it is masked out of the fit (objects move between frames); a square (separable, fast).
const FOREGROUND_MARGIN: i32 = 2;

/// A pixel fits the reference when it differs by at most this times the mean difference ...
const RESIDUAL_FACTOR: f64 = 3.0;
/// ... or by at most this many grey levels.
const RESIDUAL_FLOOR: f64 = 20.0;

/// A frame's global motion: the 2×3 affine map from the background's coordinates to the
/// frame's. The background point (x, y) is seen in the frame at
/// (m[0]·x + m[1]·y + m[2], m[3]·x + m[4]·y + m[5]) (pixel-index coordinates, as OpenCV's: the
/// centre of pixel (i, j) is (i, j)). A camera that moved so that the scene appears shifted by
/// (dx, dy) in the frame has `m = [1, 0, dx, 0, 1, dy]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Motion {
    pub m: [f64; 6],
}

impl Default for Motion {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Motion {
    /// No motion.
    pub const IDENTITY: Motion = Motion {
        m: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
    };

    /// A pure translation: the scene appears shifted by (dx, dy) in the frame.
    pub fn translation(dx: f64, dy: f64) -> Self {
        Self {
            m: [1.0, 0.0, dx, 0.0, 1.0, dy],
        }
    }

    /// The translation part (m[2], m[5]): for a translation, the shift of the scene in the frame.
    pub fn shift(&self) -> (f64, f64) {
        (self.m[2], self.m[5])
    }

    /// Where the background point (x, y) is in the frame.
    pub fn apply(&self, x: f64, y: f64) -> (f64, f64) {
        let m = &self.m;
        (m[0] * x + m[1] * y + m[2], m[3] * x + m[4] * y + m[5])
    }

    /// A vector (a velocity) of the background in the frame: the linear part only.
    pub fn apply_vector(&self, x: f64, y: f64) -> (f64, f64) {
        let m = &self.m;
        (m[0] * x + m[1] * y, m[3] * x + m[4] * y)
    }

    /// The axis-aligned box around the image of `b` in the frame (for a translation, `b`
    /// shifted).
    pub fn map_bbox(&self, b: &BBox) -> BBox {
        let corners = [
            self.apply(b.x, b.y),
            self.apply(b.x + b.w, b.y),
            self.apply(b.x, b.y + b.h),
            self.apply(b.x + b.w, b.y + b.h),
        ];
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for (x, y) in corners {
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
        }
        BBox::new(x0, y0, x1 - x0, y1 - y0)
    }

    /// `self` after `other`: the map x ↦ self(other(x)).
    pub fn compose(&self, other: &Motion) -> Motion {
        let [a, b, c, d, e, f] = self.m;
        let [g, h, i, j, k, l] = other.m;
        Motion {
            m: [
                a * g + b * j,
                a * h + b * k,
                a * i + b * l + c,
                d * g + e * j,
                d * h + e * k,
                d * i + e * l + f,
            ],
        }
    }

    /// The inverse map (frame → background), or `None` when the linear part is singular.
    pub fn inverse(&self) -> Option<Motion> {
        let [a, b, tx, c, d, ty] = self.m;
        let det = a * d - b * c;
        if !det.is_finite() || det.abs() < 1e-12 {
            return None;
        }
        let (ia, ib, ic, id) = (d / det, -b / det, -c / det, a / det);
        Some(Motion {
            m: [ia, ib, -(ia * tx + ib * ty), ic, id, -(ic * tx + id * ty)],
        })
    }

    /// The largest distance between where `self` and `other` put the four corners of a
    /// `width`×`height` image (how far apart two estimates are, in pixels).
    pub fn max_corner_distance(&self, other: &Motion, width: usize, height: usize) -> f64 {
        let (w, h) = (
            width.saturating_sub(1) as f64,
            height.saturating_sub(1) as f64,
        );
        [(0.0, 0.0), (w, 0.0), (0.0, h), (w, h)]
            .iter()
            .map(|&(x, y)| {
                let (a, b) = self.apply(x, y);
                let (c, d) = other.apply(x, y);
                (a - c).hypot(b - d)
            })
            .fold(0.0, f64::max)
    }

    fn as_mat_f64(&self) -> Result<Mat> {
        let m = &self.m;
        Ok(Mat::from_slice_2d(&[
            [m[0], m[1], m[2]],
            [m[3], m[4], m[5]],
        ])?)
    }

    /// `self` conjugated by the scaling between full-size pixel coordinates and those of an
    /// image resized by `s` (OpenCV's resize: x_small = (x + 0.5)·s − 0.5): a full-size motion
    /// becomes the same motion seen on the small images.
    fn scaled(&self, s: f64) -> Motion {
        if s == 1.0 {
            return *self;
        }
        // x_small = s·x + o, with o = 0.5·s − 0.5; A_small = S·A·S⁻¹.
        let o = 0.5 * s - 0.5;
        let [a, b, tx, c, d, ty] = self.m;
        // A·S⁻¹: x = (x_small − o)/s.
        let tx1 = tx - (a + b) * o / s;
        let ty1 = ty - (c + d) * o / s;
        Motion {
            m: [a, b, s * tx1 + o, c, d, s * ty1 + o],
        }
    }

    fn is_plausible(&self, width: usize, height: usize) -> bool {
        let [a, b, tx, c, d, ty] = self.m;
        self.m.iter().all(|v| v.is_finite())
            && (a - 1.0).abs() < 0.25
            && (d - 1.0).abs() < 0.25
            && b.abs() < 0.25
            && c.abs() < 0.25
            && tx.abs() < width as f64 / 2.0
            && ty.abs() < height as f64 / 2.0
    }
}

/// For each row of a `width`×`height` background image, the pixels `[x0, x1)` the frame covers
/// under `motion` (with a bilinear warp, the frame's point must lie within its pixel centres).
pub fn valid_spans(motion: &Motion, width: usize, height: usize) -> Vec<(usize, usize)> {
    let [a, b, tx, c, d, ty] = motion.m;
    let (wmax, hmax) = (width as f64 - 1.0, height as f64 - 1.0);
    // lo ≤ k·x + q ≤ hi, intersected into [x_lo, x_hi].
    let clamp = |k: f64, q: f64, lo: f64, hi: f64, range: &mut (f64, f64)| {
        const EPS: f64 = 1e-9;
        if k.abs() < 1e-12 {
            if q < lo - EPS || q > hi + EPS {
                *range = (1.0, 0.0);
            }
        } else {
            let (mut u, mut v) = ((lo - q) / k, (hi - q) / k);
            if u > v {
                std::mem::swap(&mut u, &mut v);
            }
            range.0 = range.0.max(u - EPS);
            range.1 = range.1.min(v + EPS);
        }
    };
    (0..height)
        .map(|y| {
            let yf = y as f64;
            let mut r = (0.0, wmax);
            clamp(a, b * yf + tx, 0.0, wmax, &mut r);
            clamp(c, d * yf + ty, 0.0, hmax, &mut r);
            if r.0 > r.1 || r.0.is_nan() || r.1.is_nan() {
                return (0, 0);
            }
            let x0 = r.0.ceil().max(0.0) as usize;
            let x1 = (r.1.floor() + 1.0).clamp(0.0, width as f64) as usize;
            (x0.min(x1), x1)
        })
        .collect()
}

/// Clears the pixels of `mask` outside `spans` (the border with no data).
pub fn clear_outside(mask: &mut Mask, spans: &[(usize, usize)]) {
    let w = mask.width;
    for (row, &(x0, x1)) in mask.data.chunks_exact_mut(w.max(1)).zip(spans) {
        row[..x0.min(w)].fill(0);
        row[x1.min(w)..].fill(0);
    }
}

/// An 8-bit grey `Mat` of a BGR image.
pub fn grey_of(frame: &ColorImage) -> Result<Mat> {
    let mut g = Mat::default();
    imgproc::cvt_color_def(&frame.as_mat()?, &mut g, imgproc::COLOR_BGR2GRAY)?;
    Ok(g)
}

/// An 8-bit grey `Mat` of a BGR image of `f32` values (the paper's mean image), with OpenCV's
/// weights.
pub fn grey_of_f32(bgr: &[f32], width: usize, height: usize) -> Result<Mat> {
    if bgr.len() != width * height * 3 {
        return Err(Error::Invalid("background image size mismatch".into()));
    }
    let grey: Vec<u8> = bgr
        .chunks_exact(3)
        .map(|p| {
            (0.114 * p[0] + 0.587 * p[1] + 0.299 * p[2])
                .round()
                .clamp(0.0, 255.0) as u8
        })
        .collect();
    let m = Mat::new_rows_cols_with_data(height as i32, width as i32, &grey)?;
    Ok(m.try_clone()?)
}

/// Warps `frame` into the background's coordinates (`dst(x) = frame(motion(x))`, bilinear).
/// The pixels the frame does not cover take `fill`'s value there when given, else 0.
pub fn warp_to_background(
    frame: &ColorImage,
    motion: &Motion,
    fill: Option<&ColorImage>,
) -> Result<ColorImage> {
    let src = frame.as_mat()?;
    let size = Size::new(frame.width as i32, frame.height as i32);
    let m = motion.as_mat_f64()?;
    let flags = imgproc::INTER_LINEAR | imgproc::WARP_INVERSE_MAP;
    let mut dst = match fill {
        Some(f) if f.width == frame.width && f.height == frame.height => f.as_mat()?.try_clone()?,
        _ => Mat::default(),
    };
    let border = if dst.empty() {
        core::BORDER_CONSTANT
    } else {
        core::BORDER_TRANSPARENT
    };
    imgproc::warp_affine(&src, &mut dst, &m, size, flags, border, Scalar::all(0.0))?;
    ColorImage::from_mat(&dst)
}

/// Warps a mask in the background's coordinates into the frame's (nearest neighbour; what the
/// frame shows beyond the background is 0).
pub fn mask_to_frame(mask: &Mask, motion: &Motion) -> Result<Mask> {
    if mask.data.is_empty() {
        return Ok(mask.clone());
    }
    let src = mask.as_mat()?;
    let mut dst = Mat::default();
    imgproc::warp_affine(
        &src,
        &mut dst,
        &motion.as_mat_f64()?,
        Size::new(mask.width as i32, mask.height as i32),
        imgproc::INTER_NEAREST,
        core::BORDER_CONSTANT,
        Scalar::all(0.0),
    )?;
    Mask::from_mat(&dst)
}

/// The fixed reference, prepared once: the estimation-size image blurred and its gradients
/// (for Lucas–Kanade), and as it is, in `f32` (for phase correlation; halving it for speed made
/// the estimate fail on fine textures).
struct Template {
    t: Vec<f32>,
    tx: Vec<f32>,
    ty: Vec<f32>,
    plain: Mat,
}

/// Estimates each frame's motion against a fixed reference image. Holds the estimation sizes,
/// the Hann window, the prepared reference, the last estimate (the start of the next) and the
/// last frame's foreground.
pub struct Stabilizer {
    mode: StabilizeKind,
    width: usize,
    height: usize,
    /// Estimation images are the full ones resized by this (≤ 1).
    scale: f64,
    small: Size,
    window: Mat,
    last: Motion,
    /// Last frame's foreground in the background's coordinates, at the estimation size,
    /// grown by [`FOREGROUND_MARGIN`]: true where foreground.
    last_foreground: Option<Vec<bool>>,
    kernel: Mat,
    template: Option<Template>,
    /// How badly estimates usually fit (a running mean of [`Stabilizer::cost`]), and the frames
    /// since phase correlation last ran.
    typical_cost: Option<f64>,
    since_search: usize,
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

fn as_f32(m: &Mat) -> Result<Mat> {
    let mut f = Mat::default();
    m.convert_to(&mut f, CV_32F, 1.0, 0.0)?;
    Ok(f)
}

/// The estimation image blurred (what Lucas–Kanade compares), as `f32`.
fn blurred(small: &Mat) -> Result<Mat> {
    let mut f = Mat::default();
    small.convert_to(&mut f, CV_32F, 1.0, 0.0)?;
    let mut b = Mat::default();
    imgproc::gaussian_blur_def(&f, &mut b, Size::new(5, 5), 1.0)?;
    Ok(b)
}

fn floats(m: &Mat) -> Result<Vec<f32>> {
    let owned;
    let m = if m.is_continuous() {
        m
    } else {
        owned = m.try_clone()?;
        &owned
    };
    Ok(m.data_typed::<f32>()?.to_vec())
}

/// 2×2 or 6×6 symmetric positive definite solve (Cholesky); `None` when singular.
fn solve(h: &[[f64; 6]; 6], b: &[f64; 6], n: usize) -> Option<[f64; 6]> {
    let m = nalgebra::DMatrix::from_fn(n, n, |i, j| h[i.min(j)][i.max(j)]);
    let v = nalgebra::DVector::from_fn(n, |i, _| b[i]);
    let x = m.cholesky()?.solve(&v);
    let mut out = [0f64; 6];
    for (o, x) in out.iter_mut().zip(x.iter()) {
        *o = *x;
    }
    Some(out)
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
            last: Motion::IDENTITY,
            last_foreground: None,
            kernel,
            template: None,
            typical_cost: None,
            since_search: 0,
        }))
    }

    /// The mode.
    pub fn mode(&self) -> StabilizeKind {
        self.mode
    }

    /// The last estimate.
    pub fn last(&self) -> Motion {
        self.last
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
        self.typical_cost = None;
        self.template = Some(Template {
            t,
            tx,
            ty,
            plain: as_f32(&small)?,
        });
        Ok(())
    }

    /// Whether a reference is set.
    pub fn has_reference(&self) -> bool {
        self.template.is_some()
    }

    /// Remembers the foreground of the frame just judged (background coordinates, full size),
    /// to keep it out of the next frame's fit.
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

    /// Estimates the motion of `frame` (full size, BGR) against the reference. Never fails on
    /// a hard image: when neither step gives a plausible estimate, the last one stands.
    pub fn estimate(&mut self, frame: &ColorImage) -> Result<Motion> {
        let Some(template) = self.template.as_ref() else {
            return Err(Error::Invalid("no reference to stabilise against".into()));
        };
        if frame.width != self.width || frame.height != self.height {
            return Err(Error::Invalid(format!(
                "frame is {}x{}, the stabiliser's {}x{}",
                frame.width, frame.height, self.width, self.height
            )));
        }
        let grey = self.shrink(&grey_of(frame)?)?;
        let (motion, cost, searched) = self.estimate_small(template, &grey)?;
        self.last = motion;
        self.since_search = if searched { 0 } else { self.since_search + 1 };
        if cost.is_finite() {
            self.typical_cost = Some(match self.typical_cost {
                Some(t) => 0.9 * t + 0.1 * cost,
                None => cost,
            });
        }
        Ok(motion)
    }

    /// The motion on the estimation images, how badly it fits ([`Stabilizer::cost`]), and
    /// whether phase correlation was run.
    fn estimate_small(&self, tpl: &Template, grey: &Mat) -> Result<(Motion, f64, bool)> {
        let (sw, sh) = (self.small.width as usize, self.small.height as usize);
        let last_small = self.last.scaled(self.scale);
        let image = blurred(grey)?;
        let last_cost = self.cost(tpl, &image, &last_small)?;
        // 1. Phase correlation (a global search for the translation; a third of the cost)
        //    when the last frame's estimate does not fit this frame as well as estimates
        //    usually do — the first frames, a jerk — and every [`SEARCH_EVERY`] frames.
        let search = self.since_search + 1 >= SEARCH_EVERY
            || self
                .typical_cost
                .is_none_or(|t| last_cost > SEARCH_FACTOR * t + SEARCH_SLACK);
        let (mut start, mut start_cost) = (last_small, last_cost);
        if search {
            let mut response = 0.0;
            let d = imgproc::phase_correlate(
                &tpl.plain,
                &as_f32(grey)?,
                &self.window,
                Some(&mut response),
            )?;
            // The frame shows the reference shifted by d.
            let (dx, dy) = (d.x, d.y);
            let pc = match self.mode {
                StabilizeKind::Affine => {
                    // The last linear part, with the translation that maps the centre as found.
                    let [a, b, _, c, e, _] = last_small.m;
                    let (cx, cy) = ((sw as f64 - 1.0) / 2.0, (sh as f64 - 1.0) / 2.0);
                    Motion {
                        m: [
                            a,
                            b,
                            cx + dx - (a * cx + b * cy),
                            c,
                            e,
                            cy + dy - (c * cx + e * cy),
                        ],
                    }
                }
                _ => Motion::translation(dx, dy),
            };
            // Start from whichever fits better: phase correlation is weak on flat, noisy
            // scenes (a fixed camera over a plain square gave it shifts of tens of pixels),
            // the last estimate misses a jerk.
            if pc.is_plausible(sw, sh) && response.is_finite() {
                let c = self.cost(tpl, &image, &pc)?;
                if c < start_cost {
                    (start, start_cost) = (pc, c);
                }
            }
        }
        // 2. Lucas–Kanade from there, twice, each time without the pixels that do not fit
        //    (moving objects: last frame's foreground, and whatever differs much from the
        //    reference once aligned).
        // Far from the phase-correlation estimate, the fit has wandered off.
        let reach = match self.mode {
            StabilizeKind::Affine => 3.0f64.max(0.03 * sw.max(sh) as f64),
            _ => 3.0,
        };
        let mut current = start;
        for _ in 0..2 {
            let keep = self.fitting_pixels(tpl, &image, &current)?;
            let refined = self
                .lucas_kanade(tpl, &image, current, &keep)?
                .filter(|m| m.is_plausible(sw, sh))
                .filter(|m| m.max_corner_distance(&start, sw, sh) < reach);
            match refined {
                Some(m) => current = m,
                None => break,
            }
        }
        // A fit worse than its start (it can happen on a flat image) is not taken.
        let mut cost = start_cost;
        if current != start {
            cost = self.cost(tpl, &image, &current)?;
            if cost > start_cost {
                (current, cost) = (start, start_cost);
            }
        }
        let mut small = current;
        if self.mode == StabilizeKind::Translation {
            small.m[0] = 1.0;
            small.m[1] = 0.0;
            small.m[3] = 0.0;
            small.m[4] = 1.0;
        }
        Ok((small.scaled(1.0 / self.scale), cost, search))
    }

    /// `image` (estimation size, blurred) seen in the reference's coordinates through `motion`,
    /// as floats.
    fn warped(&self, image: &Mat, motion: &Motion) -> Result<Vec<f32>> {
        let mut w = Mat::default();
        imgproc::warp_affine(
            image,
            &mut w,
            &motion.as_mat_f64()?,
            self.small,
            imgproc::INTER_LINEAR | imgproc::WARP_INVERSE_MAP,
            core::BORDER_REPLICATE,
            Scalar::all(0.0),
        )?;
        floats(&w)
    }

    /// Which reference pixels the frame covers under `motion`, its point at least a pixel inside.
    fn covered(&self, motion: &Motion) -> Vec<bool> {
        let (sw, sh) = (self.small.width as usize, self.small.height as usize);
        let mut covered = vec![false; sw * sh];
        for y in 0..sh {
            for x in 0..sw {
                let (fx, fy) = motion.apply(x as f64, y as f64);
                covered[y * sw + x] =
                    fx >= 1.0 && fy >= 1.0 && fx <= sw as f64 - 2.0 && fy <= sh as f64 - 2.0;
            }
        }
        covered
    }

    /// How badly `image` fits the reference under `motion`: the mean difference, each pixel's
    /// capped at [`RESIDUAL_FLOOR`] (so moving objects count little), over the covered pixels
    /// that were not foreground last frame, after matching gain and offset.
    fn cost(&self, tpl: &Template, image: &Mat, motion: &Motion) -> Result<f64> {
        let mut keep = self.covered(motion);
        if let Some(fg) = self.last_foreground.as_deref() {
            for (k, &f) in keep.iter_mut().zip(fg) {
                *k &= !f;
            }
        }
        let warped = self.warped(image, motion)?;
        let (gain, offset) = photometric(&tpl.t, &warped, &keep);
        let (mut sum, mut n) = (0f64, 0usize);
        for ((&i, &t), _) in warped.iter().zip(&tpl.t).zip(&keep).filter(|(_, &k)| k) {
            sum += f64::from((gain * i + offset - t).abs()).min(RESIDUAL_FLOOR);
            n += 1;
        }
        Ok(if n == 0 {
            f64::INFINITY
        } else {
            sum / n as f64
        })
    }

    /// The reference pixels to fit on under `motion`: covered by the frame (one pixel in from
    /// its edge), not last frame's foreground, and not differing from the reference by more
    /// than [`RESIDUAL_FACTOR`] times the mean difference (at least [`RESIDUAL_FLOOR`] grey
    /// levels; such pixels grown by [`FOREGROUND_MARGIN`]). When too few are left (a frame full
    /// of objects), every covered pixel.
    fn fitting_pixels(&self, tpl: &Template, image: &Mat, motion: &Motion) -> Result<Vec<bool>> {
        let (sw, sh) = (self.small.width as usize, self.small.height as usize);
        let covered = self.covered(motion);
        let warped = self.warped(image, motion)?;
        let (gain, offset) = photometric(&tpl.t, &warped, &covered);
        let mut sum = 0.0;
        let mut n = 0usize;
        let diff: Vec<f32> = warped
            .iter()
            .zip(&tpl.t)
            .zip(&covered)
            .map(|((&i, &t), &c)| {
                let d = (gain * i + offset - t).abs();
                if c {
                    sum += f64::from(d);
                    n += 1;
                }
                d
            })
            .collect();
        if n == 0 {
            return Ok(covered);
        }
        let threshold = (RESIDUAL_FACTOR * sum / n as f64).max(RESIDUAL_FLOOR) as f32;
        let bad: Vec<u8> = diff
            .iter()
            .map(|&d| if d > threshold { 255 } else { 0 })
            .collect();
        let bad = Mat::new_rows_cols_with_data(sh as i32, sw as i32, &bad)?;
        let mut grown = Mat::default();
        imgproc::dilate_def(&bad, &mut grown, &self.kernel)?;
        let grown = grown.data_bytes()?;
        let fg = self.last_foreground.as_deref();
        let keep: Vec<bool> = (0..sw * sh)
            .map(|i| covered[i] && grown[i] == 0 && !fg.is_some_and(|f| f[i]))
            .collect();
        if keep.iter().filter(|&&k| k).count() < sw * sh / 4 {
            return Ok(covered);
        }
        Ok(keep)
    }

    /// Inverse-compositional Lucas–Kanade (Baker & Matthews) of `image` to the reference over
    /// the `keep` pixels, from `start`: the reference's gradients are computed once, so each
    /// iteration is one warp and a few sums. A gain and an offset are matched over the pixels
    /// at each iteration (so a change of exposure does not pull the fit). `None` when the
    /// system is singular (a flat image).
    fn lucas_kanade(
        &self,
        tpl: &Template,
        image: &Mat,
        start: Motion,
        keep: &[bool],
    ) -> Result<Option<Motion>> {
        let (sw, sh) = (self.small.width as usize, self.small.height as usize);
        let affine = self.mode == StabilizeKind::Affine;
        let n = if affine { 6 } else { 2 };
        let (cx, cy) = ((sw as f64 - 1.0) / 2.0, (sh as f64 - 1.0) / 2.0);
        // Steepest-descent row of pixel i: translation (tx, ty), then for affine the
        // derivatives of the linear part about the centre.
        let sd = |i: usize| -> [f64; 6] {
            let (gx, gy) = (f64::from(tpl.tx[i]), f64::from(tpl.ty[i]));
            let (x, y) = ((i % sw) as f64 - cx, (i / sw) as f64 - cy);
            [gx, gy, gx * x, gy * x, gx * y, gy * y]
        };
        let mut h = [[0f64; 6]; 6];
        for (i, _) in keep.iter().enumerate().filter(|(_, &k)| k) {
            let s = sd(i);
            for r in 0..n {
                for c in r..n {
                    h[r][c] += s[r] * s[c];
                }
            }
        }
        let mut motion = start;
        for _ in 0..LK_ITERATIONS {
            let warped = self.warped(image, &motion)?;
            let (gain, offset) = photometric(&tpl.t, &warped, keep);
            let mut b = [0f64; 6];
            for (i, _) in keep.iter().enumerate().filter(|(_, &k)| k) {
                let e = f64::from(gain * warped[i] + offset - tpl.t[i]);
                let s = sd(i);
                for r in 0..n {
                    b[r] += s[r] * e;
                }
            }
            let Some(p) = solve(&h, &b, n) else {
                return Ok(None);
            };
            // W(Δp): x ↦ x + (p0, p1) + L·(x − c), L = [[p2, p4], [p3, p5]].
            let (l00, l01, l10, l11) = if affine {
                (p[2], p[4], p[3], p[5])
            } else {
                (0.0, 0.0, 0.0, 0.0)
            };
            let step = Motion {
                m: [
                    1.0 + l00,
                    l01,
                    p[0] - l00 * cx - l01 * cy,
                    l10,
                    1.0 + l11,
                    p[1] - l10 * cx - l11 * cy,
                ],
            };
            let Some(inverse) = step.inverse() else {
                return Ok(None);
            };
            motion = motion.compose(&inverse);
            if !motion.m.iter().all(|v| v.is_finite()) {
                return Ok(None);
            }
            if step.max_corner_distance(&Motion::IDENTITY, sw, sh) < LK_DONE {
                break;
            }
        }
        Ok(Some(motion))
    }
}

/// The gain and offset that best map `image` onto `reference` over the `keep` pixels (least
/// squares), 1 and 0 when undetermined.
fn photometric(reference: &[f32], image: &[f32], keep: &[bool]) -> (f32, f32) {
    let (mut n, mut si, mut st, mut sii, mut sit) = (0f64, 0f64, 0f64, 0f64, 0f64);
    for ((&i, &t), _) in image.iter().zip(reference).zip(keep).filter(|(_, &k)| k) {
        let (i, t) = (f64::from(i), f64::from(t));
        n += 1.0;
        si += i;
        st += t;
        sii += i * i;
        sit += i * t;
    }
    let var = sii - si * si / n.max(1.0);
    if n < 2.0 || var <= 1e-6 * n {
        return (1.0, 0.0);
    }
    let gain = (sit - si * st / n) / var;
    if !(0.5..=2.0).contains(&gain) {
        return (1.0, 0.0);
    }
    let offset = (st - gain * si) / n;
    (gain as f32, offset as f32)
}

/// Checks that an image is 8-bit grey (for the public entry points that take `Mat`s).
pub fn check_grey(m: &Mat) -> Result<()> {
    if m.typ() != CV_8U {
        return Err(Error::Invalid(format!(
            "expected an 8-bit grey image, got OpenCV type {}",
            m.typ()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A textured scene: smooth blobs and fine texture, so that both methods have something
    /// to lock on.
    fn scene(x: f64, y: f64) -> f64 {
        let h = |a: f64, b: f64| {
            ((a * 12.9898 + b * 78.233).sin() * 43758.5453)
                .fract()
                .abs()
        };
        let smooth = 120.0
            + 50.0 * (x / 17.0).sin() * (y / 23.0).cos()
            + 30.0 * ((x + 2.0 * y) / 41.0).sin();
        // Bilinear noise texture on a 4-px grid, so it can be sampled anywhere.
        let (gx, gy) = (x / 4.0, y / 4.0);
        let (ix, iy) = (gx.floor(), gy.floor());
        let (fx, fy) = (gx - ix, gy - iy);
        let n = h(ix, iy) * (1.0 - fx) * (1.0 - fy)
            + h(ix + 1.0, iy) * fx * (1.0 - fy)
            + h(ix, iy + 1.0) * (1.0 - fx) * fy
            + h(ix + 1.0, iy + 1.0) * fx * fy;
        (smooth + 50.0 * (n - 0.5)).clamp(0.0, 255.0)
    }

    /// The image of the scene seen through `motion` (frame(motion(p)) = scene(p)), with a
    /// bright moving square at `square` when given (in frame coordinates).
    fn render(w: usize, h: usize, motion: &Motion, square: Option<(usize, usize)>) -> ColorImage {
        let inv = motion.inverse().unwrap();
        let mut img = ColorImage::new(w, h);
        for y in 0..h {
            for x in 0..w {
                let (sx, sy) = inv.apply(x as f64, y as f64);
                let mut v = scene(sx, sy).round() as u8;
                if let Some((qx, qy)) = square {
                    if (qx..qx + 30).contains(&x) && (qy..qy + 30).contains(&y) {
                        v = 250;
                    }
                }
                img.set_pixel(x, y, [v, v, v]);
            }
        }
        img
    }

    fn estimate(mode: StabilizeKind, truth: &Motion, w: usize, h: usize) -> Motion {
        let reference = render(w, h, &Motion::IDENTITY, None);
        let frame = render(w, h, truth, Some((40, 50)));
        let mut s = Stabilizer::new(mode, w, h).unwrap().unwrap();
        s.set_reference(&grey_of(&reference).unwrap()).unwrap();
        s.estimate(&frame).unwrap()
    }

    #[test]
    fn integer_and_sub_pixel_translations_within_a_tenth_of_a_pixel() {
        for &(dx, dy) in &[
            (0.0, 0.0),
            (7.0, -3.0),
            (-18.0, 15.0),
            (2.5, -1.25),
            (-0.3, 0.7),
        ] {
            let truth = Motion::translation(dx, dy);
            let m = estimate(StabilizeKind::Translation, &truth, 240, 180);
            let (ex, ey) = m.shift();
            assert!(
                (ex - dx).abs() < 0.1 && (ey - dy).abs() < 0.1,
                "truth ({dx}, {dy}), estimated ({ex:.3}, {ey:.3})"
            );
            assert_eq!([m.m[0], m.m[1], m.m[3], m.m[4]], [1.0, 0.0, 0.0, 1.0]);
        }
    }

    #[test]
    fn a_large_frame_is_estimated_shrunk_and_scaled_back() {
        let truth = Motion::translation(-13.0, 9.5);
        let m = estimate(StabilizeKind::Translation, &truth, 640, 360);
        assert!(m.max_corner_distance(&truth, 640, 360) < 0.3, "{m:?}");
    }

    #[test]
    fn an_affine_motion_within_a_pixel() {
        // 1.5° of rotation about the centre, 2 % zoom, and a shift.
        let (w, h) = (240usize, 180usize);
        let (cx, cy) = (119.5, 89.5);
        let (ang, s): (f64, f64) = (1.5f64.to_radians(), 1.02);
        let (a, b) = (s * ang.cos(), -s * ang.sin());
        let (c, d) = (s * ang.sin(), s * ang.cos());
        let (tx, ty) = (6.0, -4.0);
        let truth = Motion {
            m: [
                a,
                b,
                cx + tx - (a * cx + b * cy),
                c,
                d,
                cy + ty - (c * cx + d * cy),
            ],
        };
        let m = estimate(StabilizeKind::Affine, &truth, w, h);
        let err = m.max_corner_distance(&truth, w, h);
        assert!(err < 1.0, "corner error {err:.3}: {m:?}");
        for (e, t) in [(m.m[0], a), (m.m[1], b), (m.m[3], c), (m.m[4], d)] {
            assert!((e - t).abs() < 0.005, "{m:?} vs {truth:?}");
        }
        // Translation mode on the same frames is off at the corners by the rotation.
        let t = estimate(StabilizeKind::Translation, &truth, w, h);
        assert!(t.max_corner_distance(&truth, w, h) > 2.0);
    }

    #[test]
    fn motion_algebra() {
        let m = Motion {
            m: [1.01, -0.02, 5.0, 0.03, 0.99, -2.0],
        };
        let inv = m.inverse().unwrap();
        let (x, y) = m.apply(10.0, 20.0);
        let (bx, by) = inv.apply(x, y);
        assert!((bx - 10.0).abs() < 1e-9 && (by - 20.0).abs() < 1e-9);
        let b = Motion::translation(3.0, -4.0).map_bbox(&BBox::new(1.0, 2.0, 10.0, 5.0));
        assert_eq!(b, BBox::new(4.0, -2.0, 10.0, 5.0));
        // Scaling to the small images and back is the identity.
        let back = m.scaled(0.5).scaled(2.0);
        assert!(back.max_corner_distance(&m, 100, 100) < 1e-9);
        // A motion seen on half-size images: the point (x, y) is ((x + .5)/2 − .5, …).
        let t = Motion::translation(4.0, -2.0).scaled(0.5);
        let (sx, sy) = t.apply(9.5, 9.5);
        assert!((sx - 11.5).abs() < 1e-9 && (sy - 8.5).abs() < 1e-9);
        assert!(Motion {
            m: [0.0, 0.0, 1.0, 0.0, 0.0, 1.0]
        }
        .inverse()
        .is_none());
    }

    #[test]
    fn valid_spans_of_a_shift_and_a_rotation() {
        let s = valid_spans(&Motion::translation(5.0, -3.0), 20, 10);
        // frame(x + 5, y − 3): x + 5 ≤ 19 → x ≤ 14; y − 3 ≥ 0 → y ≥ 3.
        assert_eq!(s[0], (0, 0));
        assert_eq!(s[2], (0, 0));
        assert_eq!(s[3], (0, 15));
        assert_eq!(s[9], (0, 15));
        let s = valid_spans(&Motion::translation(-2.5, 0.0), 20, 10);
        assert_eq!(s[4], (3, 20));
        // Every pixel in a span maps inside the frame, and its neighbours outside do not.
        let m = Motion {
            m: [0.99, -0.05, 3.0, 0.05, 0.99, -1.0],
        };
        let (w, h) = (50, 40);
        for (y, &(x0, x1)) in valid_spans(&m, w, h).iter().enumerate() {
            for x in 0..w {
                let (fx, fy) = m.apply(x as f64, y as f64);
                let inside =
                    (0.0..=(w - 1) as f64).contains(&fx) && (0.0..=(h - 1) as f64).contains(&fy);
                assert_eq!(inside, (x0..x1).contains(&x), "({x}, {y}) → ({fx}, {fy})");
            }
        }
    }

    #[test]
    fn warps_round_trip_an_integer_shift_exactly() {
        let (w, h) = (40, 30);
        let truth = Motion::translation(3.0, -2.0);
        let bg = render(w, h, &Motion::IDENTITY, None);
        let frame = render(w, h, &truth, None);
        let warped = warp_to_background(&frame, &truth, None).unwrap();
        let spans = valid_spans(&truth, w, h);
        for (y, &(x0, x1)) in spans.iter().enumerate() {
            for x in x0..x1 {
                assert_eq!(warped.pixel(x, y), bg.pixel(x, y), "({x}, {y})");
            }
        }
        // With a fill, the uncovered border takes it.
        let filled = warp_to_background(&frame, &truth, Some(&bg)).unwrap();
        assert_eq!(filled.pixel(0, 0), bg.pixel(0, 0));
        assert_eq!(filled.pixel(39, 10), bg.pixel(39, 10));
        // A mask point in the background goes to the frame shifted.
        let mut m = Mask::new(w, h);
        m.set(10, 10, true);
        let f = mask_to_frame(&m, &truth).unwrap();
        assert!(f.get(13, 8) && f.count() == 1);
        let mut c = Mask::from_ascii(&["####", "####"]);
        clear_outside(&mut c, &[(1, 3), (0, 0)]);
        assert_eq!(c, Mask::from_ascii(&[".##.", "...."]));
    }

    #[test]
    fn off_makes_no_stabiliser_and_tiny_frames_are_refused() {
        assert!(Stabilizer::new(StabilizeKind::Off, 100, 100)
            .unwrap()
            .is_none());
        assert!(Stabilizer::new(StabilizeKind::Translation, 4, 100).is_err());
        let mut s = Stabilizer::new(StabilizeKind::Translation, 32, 32)
            .unwrap()
            .unwrap();
        assert!(
            s.estimate(&ColorImage::new(32, 32)).is_err(),
            "no reference yet"
        );
        s.set_reference(&grey_of(&ColorImage::new(32, 32)).unwrap())
            .unwrap();
        assert!(s.has_reference());
        // A flat image has nothing to lock on: no panic, a finite estimate.
        let m = s.estimate(&ColorImage::new(32, 32)).unwrap();
        assert!(m.m.iter().all(|v| v.is_finite()));
        assert!(s.estimate(&ColorImage::new(16, 32)).is_err());
        assert!(s
            .set_reference(&grey_of(&ColorImage::new(16, 32)).unwrap())
            .is_err());
    }
}
