//! Dense refinement: inverse-compositional Lucas–Kanade (Baker & Matthews) of the frame to the
//! reference over the pixels that fit, with a gain and an offset matched at each step, and the
//! photometric cost that measures how well a motion fits.

use super::Motion;
use crate::Result;
use opencv::core::{self, Mat, Scalar, Size, CV_32F};
use opencv::imgproc;
use opencv::prelude::*;

/// Lucas–Kanade: iterations at most, and the step (largest corner displacement, px of the
/// estimation image) below which it has converged: OpenCV's warps place pixels to 1/32 px, so
/// smaller steps only cycle.
const LK_ITERATIONS: usize = 20;
const LK_DONE: f64 = 1.0 / 32.0;

/// A pixel fits the reference when it differs by at most this times the mean difference ...
const RESIDUAL_FACTOR: f64 = 3.0;
/// ... or by at most this many grey levels (also the cap of a pixel's share of the cost).
pub(super) const RESIDUAL_FLOOR: f64 = 20.0;

/// The fixed reference, prepared once: the estimation-size image blurred and its gradients
/// (for Lucas–Kanade), as it is, in `f32` (for phase correlation; halving it for speed made
/// the estimate fail on fine textures), and its pyramid and corners (for feature tracking).
pub(super) struct Template {
    pub t: Vec<f32>,
    pub tx: Vec<f32>,
    pub ty: Vec<f32>,
    pub plain: Mat,
    pub pyramid: opencv::core::Vector<Mat>,
    pub corners: Vec<(f32, f32)>,
}

pub(super) fn as_f32(m: &Mat) -> Result<Mat> {
    let mut f = Mat::default();
    m.convert_to(&mut f, CV_32F, 1.0, 0.0)?;
    Ok(f)
}

/// The estimation image blurred (what Lucas–Kanade compares), as `f32`.
pub(super) fn blurred(small: &Mat) -> Result<Mat> {
    let mut f = Mat::default();
    small.convert_to(&mut f, CV_32F, 1.0, 0.0)?;
    let mut b = Mat::default();
    imgproc::gaussian_blur_def(&f, &mut b, Size::new(5, 5), 1.0)?;
    Ok(b)
}

pub(super) fn floats(m: &Mat) -> Result<Vec<f32>> {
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

/// What the dense fit needs of the stabiliser: the estimation size, the model, the element
/// that grows bad pixels, and last frame's foreground (estimation size, true where foreground).
pub(super) struct Dense<'a> {
    pub small: Size,
    pub affine: bool,
    pub kernel: &'a Mat,
    pub last_foreground: Option<&'a [bool]>,
}

impl Dense<'_> {
    /// `image` (estimation size, blurred) seen in the reference's coordinates through `motion`,
    /// as floats.
    pub(super) fn warped(&self, image: &Mat, motion: &Motion) -> Result<Vec<f32>> {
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
    pub(super) fn covered(&self, motion: &Motion) -> Vec<bool> {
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
    pub(super) fn cost(&self, tpl: &Template, image: &Mat, motion: &Motion) -> Result<f64> {
        let mut keep = self.covered(motion);
        if let Some(fg) = self.last_foreground {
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
    /// levels; such pixels grown by `FOREGROUND_MARGIN`). When too few are left (a frame full
    /// of objects), every covered pixel.
    pub(super) fn fitting_pixels(
        &self,
        tpl: &Template,
        image: &Mat,
        motion: &Motion,
    ) -> Result<Vec<bool>> {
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
        imgproc::dilate_def(&bad, &mut grown, self.kernel)?;
        let grown = grown.data_bytes()?;
        let fg = self.last_foreground;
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
    pub(super) fn lucas_kanade(
        &self,
        tpl: &Template,
        image: &Mat,
        start: Motion,
        keep: &[bool],
    ) -> Result<Option<Motion>> {
        let (sw, sh) = (self.small.width as usize, self.small.height as usize);
        let affine = self.affine;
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
