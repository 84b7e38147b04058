//! Camera-shake compensation (`stabilize` = `"translation"` or `"affine"`; beyond the paper).
//!
//! Before the foreground test, each frame's global motion against the background is
//! estimated and the frame is warped into the background's coordinates:
//!
//! 1. Both images are made grey and, when the frame is larger than [`ESTIMATE_SIDE`] pixels
//!    on a side, shrunk (area averaging) for speed.
//! 2. **Features** ([`features`]): the reference's corners (Shi–Tomasi) are tracked into the
//!    frame by pyramidal Lucas–Kanade, forward and back (a pyramid of 3 levels follows shifts
//!    of tens of pixels), and the motion is fitted to the tracks by RANSAC (translation, or a
//!    similarity then an affine least-squares fit on the inliers), so corners on moving objects
//!    do not pull it. Where too few corners agree, phase correlation (a global search for the
//!    translation) or no motion, whichever fits better, is the start instead.
//! 3. **Dense refinement** ([`dense`]): inverse-compositional Lucas–Kanade (Baker & Matthews)
//!    on the blurred images, gain and offset matched, without the pixels that do not fit (last
//!    frame's foreground, grown by a margin, and any pixel differing from the reference by much
//!    more than the mean difference), within a couple of pixels of the start.
//! 4. **Fit** ([`MotionFit`]): every frame is estimated from itself and the reference alone —
//!    the previous frame's motion is never reused. Its residual (mean grey-level difference
//!    once aligned), the corners tracked and how many agree are kept; a frame is *reliable*
//!    when enough corners agree (or the dense fit converged) and its residual is not far above
//!    that of recent reliable frames. An unreliable frame is still warped with its best
//!    estimate, but does not update the background model.
//! 5. The frame is warped (`imgproc::warp_affine`, bilinear) into the background's coordinates
//!    ([`warp`]). The pixels of the background that the frame does not cover have no data: the
//!    model neither tests them (they are never foreground) nor updates them.
//!
//! The reference is fixed ([`reference`]): the paper model's background as initialised, from
//! init frames registered to each other — first to the first frame, then the background's
//! coordinates centred on their mean pose, then each frame again against the median of the
//! aligned frames, and the median taken again over the reliable ones. For MOG2 and KNN, the
//! first frame, then their background image at frame `init_frames`. (A reference that followed
//! the model drifted with the registration errors: 0.4 px over 700 highway frames.)
//!
//! What the pipeline reports ([`super::FrameResult`]) is in the **frame's** coordinates, so
//! that overlays line up with the pixels shown: the mask is warped back (nearest neighbour) and
//! the boxes, centres and trajectories are mapped by [`Motion`]. Detection and tracking
//! themselves work in the background's coordinates, where the scene stands still and the
//! Kalman filter's constant-velocity model holds through a jerk.

pub mod dense;
pub mod estimate;
pub mod features;
pub mod motion;
pub mod reference;
pub mod warp;

pub use estimate::{Estimate, MotionFit, Stabilizer};
pub use motion::Motion;
pub use reference::{register_init, Registered};
pub use warp::{
    check_grey, clear_outside, grey_of, grey_of_f32, mask_to_frame, moved_px, valid_spans,
    warp_to_background, warped_params, WARPED_PX,
};

/// `stabilize: auto` registers a clip whose initialisation frames move this much or more
/// (median over sampled frames of the largest corner displacement against the first frame,
/// px): a fixed camera's estimates stay within a few tenths of a pixel.
pub const SHAKE_PX: f64 = 1.0;

/// Frames of the initialisation sampled by [`measure_shake`].
const SHAKE_SAMPLES: usize = 8;

/// What `stabilize: auto` measured and decided.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ShakeDecision {
    /// The median largest corner displacement of sampled frames against the first (px).
    pub shake_px: f64,
    pub threshold_px: f64,
    /// The mode decided: `off` or `affine`.
    pub stabilize: String,
}

/// How much a clip's frames move against its first: up to [`SHAKE_SAMPLES`] frames spread
/// over `frames` are registered to the first (translation), and the median of their largest
/// corner displacement is returned (px; 0 for fewer than two frames).
pub fn measure_shake(frames: &[crate::image::ColorImage]) -> crate::Result<f64> {
    let Some(first) = frames.first() else {
        return Ok(0.0);
    };
    let n = frames.len();
    if n < 2 {
        return Ok(0.0);
    }
    let Some(mut stab) = Stabilizer::new(
        crate::params::StabilizeKind::Translation,
        first.width,
        first.height,
    )?
    else {
        return Ok(0.0);
    };
    stab.set_reference(&grey_of(first)?)?;
    let samples = SHAKE_SAMPLES.min(n - 1);
    // Each sample against the first frame alone: measured in parallel.
    use rayon::prelude::*;
    let mut moved = (1..=samples)
        .into_par_iter()
        .map(|k| {
            let m = stab.motion_of(&frames[k * (n - 1) / samples])?;
            Ok(m.max_corner_distance(&Motion::IDENTITY, first.width, first.height))
        })
        .collect::<crate::Result<Vec<f64>>>()?;
    moved.sort_by(f64::total_cmp);
    Ok(moved[moved.len() / 2])
}

/// `stabilize: auto` on the initialisation frames: the shake measured ([`measure_shake`]) and
/// the mode decided, affine at [`SHAKE_PX`] or more, else off (and no decision without frames).
pub fn decide(
    frames: &[crate::image::ColorImage],
) -> crate::Result<(crate::params::StabilizeKind, Option<ShakeDecision>)> {
    use crate::params::StabilizeKind;
    if frames.is_empty() {
        return Ok((StabilizeKind::Off, None));
    }
    let shake_px = measure_shake(frames)?;
    let (mode, name) = if shake_px >= SHAKE_PX {
        (StabilizeKind::Affine, "affine")
    } else {
        (StabilizeKind::Off, "off")
    };
    Ok((
        mode,
        Some(ShakeDecision {
            shake_px,
            threshold_px: SHAKE_PX,
            stabilize: name.to_string(),
        }),
    ))
}

/// Motion is estimated on images whose larger side is at most this (larger frames are shrunk).
pub const ESTIMATE_SIDE: usize = 320;

/// Radius, in pixels of the estimation image, by which last frame's foreground is grown before
/// it is masked out of the fit (objects move between frames); a square (separable, fast).
const FOREGROUND_MARGIN: i32 = 2;

#[cfg(test)]
pub(crate) mod test_scene {
    use super::Motion;
    use crate::image::ColorImage;

    /// A textured scene: smooth blobs and fine texture, so that both methods have something
    /// to lock on.
    pub fn scene(x: f64, y: f64) -> f64 {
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
    pub fn render(
        w: usize,
        h: usize,
        motion: &Motion,
        square: Option<(usize, usize)>,
    ) -> ColorImage {
        let inv = motion.inverse().unwrap_or_default();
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
}

#[cfg(test)]
mod tests {
    use super::test_scene::render;
    use super::*;
    use crate::image::ColorImage;
    use crate::params::StabilizeKind;

    fn estimate_full(mode: StabilizeKind, truth: &Motion, w: usize, h: usize) -> Estimate {
        let reference = render(w, h, &Motion::IDENTITY, None);
        let frame = render(w, h, truth, Some((40, 50)));
        let mut s = Stabilizer::new(mode, w, h).unwrap().unwrap();
        s.set_reference(&grey_of(&reference).unwrap()).unwrap();
        s.estimate(&frame).unwrap()
    }

    fn estimate(mode: StabilizeKind, truth: &Motion, w: usize, h: usize) -> Motion {
        estimate_full(mode, truth, w, h).motion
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
            let e = estimate_full(StabilizeKind::Translation, &truth, 240, 180);
            let (ex, ey) = e.motion.shift();
            assert!(
                (ex - dx).abs() < 0.1 && (ey - dy).abs() < 0.1,
                "truth ({dx}, {dy}), estimated ({ex:.3}, {ey:.3})"
            );
            assert_eq!(
                [e.motion.m[0], e.motion.m[1], e.motion.m[3], e.motion.m[4]],
                [1.0, 0.0, 0.0, 1.0]
            );
            assert!(e.fit.reliable && e.fit.inliers >= 12, "{:?}", e.fit);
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
        // A flat image has nothing to lock on: no panic, a finite estimate, unreliable.
        let e = s.estimate(&ColorImage::new(32, 32)).unwrap();
        assert!(e.motion.m.iter().all(|v| v.is_finite()));
        assert!(!e.fit.reliable, "{:?}", e.fit);
        assert_eq!(e.fit.tracked, 0);
        assert!(s.estimate(&ColorImage::new(16, 32)).is_err());
        assert!(s
            .set_reference(&grey_of(&ColorImage::new(16, 32)).unwrap())
            .is_err());
    }

    #[test]
    fn motion_of_finds_what_estimate_finds_and_the_shake_is_the_median_sample() {
        let (w, h) = (320usize, 200usize);
        let shifts = [
            (0.0, 0.0),
            (3.0, -2.0),
            (-1.5, 0.5),
            (6.0, 4.0),
            (-4.0, -3.0),
            (0.75, 0.25),
            (2.0, 2.0),
            (-2.5, 1.0),
            (5.0, -5.0),
        ];
        let frames: Vec<ColorImage> = shifts
            .iter()
            .map(|&(dx, dy)| render(w, h, &Motion::translation(dx, dy), Some((60, 70))))
            .collect();
        for mode in [StabilizeKind::Translation, StabilizeKind::Affine] {
            let mut s = Stabilizer::new(mode, w, h).unwrap().unwrap();
            s.set_reference(&grey_of(&frames[0]).unwrap()).unwrap();
            let mut distances = Vec::new();
            for f in &frames[1..] {
                let m = s.motion_of(f).unwrap();
                // `estimate` records the fit; the motion it finds is the same, bit for bit.
                assert_eq!(s.estimate(f).unwrap().motion.m, m.m, "{mode:?}");
                distances.push(m.max_corner_distance(&Motion::IDENTITY, w, h));
            }
            distances.sort_by(f64::total_cmp);
            if mode == StabilizeKind::Translation {
                let shake = measure_shake(&frames).unwrap();
                assert_eq!(shake, distances[distances.len() / 2]);
                assert!(shake > 2.0, "{shake}");
            }
        }
    }
}
