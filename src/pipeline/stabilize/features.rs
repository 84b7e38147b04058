//! The feature-based estimate: corners of the reference (Shi–Tomasi, `goodFeaturesToTrack`)
//! tracked into the frame by pyramidal Lucas–Kanade (`calcOpticalFlowPyrLK`, forward and back),
//! and the motion fitted robustly to the tracks (RANSAC, then least squares on the inliers).
//! The pyramid finds shifts of tens of pixels; the fit ignores the corners on moving objects.

use super::Motion;
use crate::params::StabilizeKind;
use crate::Result;
use opencv::core::{self, Mat, Point2f, Size, TermCriteria, Vector};
use opencv::{imgproc, video};

/// Corners taken from the reference at most, their quality relative to the best, and their
/// spacing (px of the estimation image).
const MAX_CORNERS: i32 = 150;
const CORNER_QUALITY: f64 = 0.01;
const CORNER_SPACING: f64 = 7.0;
/// Lucas–Kanade window (px) and pyramid levels above the image: with 3 levels a window of 15
/// px follows shifts of over 30 px.
const WINDOW: i32 = 15;
const LEVELS: i32 = 3;
/// A track is kept when tracking it back lands within this of where it started (px).
const FORWARD_BACKWARD: f32 = 1.0;
/// A track agrees with a motion within this distance (px of the estimation image).
pub const INLIER_DISTANCE: f64 = 1.5;
/// RANSAC rounds (deterministic: a fixed seed): one-point samples (translation) find an
/// inlier among half outliers in 60 rounds but for 1 in 10¹⁸; two-point ones in 120 but for 1
/// in 10¹⁵.
const ROUNDS_TRANSLATION: usize = 60;
const ROUNDS_SIMILARITY: usize = 120;
/// A feature estimate counts when at least this many tracks, and this share of them, agree.
pub const MIN_INLIERS: usize = 12;
pub const MIN_INLIER_SHARE: f64 = 0.3;

/// A point pair: a corner of the reference and where it was found in the frame.
pub type Track = ((f64, f64), (f64, f64));

/// The corners of a grey 8-bit image to track.
pub fn corners(grey: &Mat) -> Result<Vec<(f32, f32)>> {
    let mut pts = Vector::<Point2f>::new();
    imgproc::good_features_to_track(
        grey,
        &mut pts,
        MAX_CORNERS,
        CORNER_QUALITY,
        CORNER_SPACING,
        &core::no_array(),
        3,
        false,
        0.04,
    )?;
    Ok(pts.iter().map(|p| (p.x, p.y)).collect())
}

/// An image's pyramid for tracking (with its derivatives), built once per image.
pub fn pyramid(grey: &Mat) -> Result<Vector<Mat>> {
    let mut pyr = Vector::<Mat>::new();
    video::build_optical_flow_pyramid(
        grey,
        &mut pyr,
        Size::new(WINDOW, WINDOW),
        LEVELS,
        true,
        core::BORDER_REFLECT_101,
        core::BORDER_CONSTANT,
        true,
    )?;
    Ok(pyr)
}

fn lk(
    from: &Vector<Mat>,
    to: &Vector<Mat>,
    pts: &Vector<Point2f>,
) -> Result<(Vector<Point2f>, Vector<u8>)> {
    let mut next = Vector::<Point2f>::new();
    let mut status = Vector::<u8>::new();
    let mut err = Vector::<f32>::new();
    let criteria = TermCriteria::new(
        core::TermCriteria_Type::COUNT as i32 + core::TermCriteria_Type::EPS as i32,
        20,
        0.03,
    )?;
    video::calc_optical_flow_pyr_lk(
        from,
        to,
        pts,
        &mut next,
        &mut status,
        &mut err,
        Size::new(WINDOW, WINDOW),
        LEVELS,
        criteria,
        0,
        1e-4,
    )?;
    Ok((next, status))
}

/// Tracks `corners` of the reference into the frame (their [`pyramid`]s, of one size): the
/// pairs that were found and track back to within [`FORWARD_BACKWARD`] of their start.
pub fn track(
    reference: &Vector<Mat>,
    frame: &Vector<Mat>,
    corners: &[(f32, f32)],
) -> Result<Vec<Track>> {
    if corners.is_empty() || reference.is_empty() || frame.is_empty() {
        return Ok(Vec::new());
    }
    let pts: Vector<Point2f> = corners.iter().map(|&(x, y)| Point2f::new(x, y)).collect();
    let (next, status) = lk(reference, frame, &pts)?;
    let (back, back_status) = lk(frame, reference, &next)?;
    let mut out = Vec::with_capacity(corners.len());
    for i in 0..pts.len() {
        let (p, q, b) = (pts.get(i)?, next.get(i)?, back.get(i)?);
        let ok = status.get(i)? == 1
            && back_status.get(i)? == 1
            && (b.x - p.x).hypot(b.y - p.y) < FORWARD_BACKWARD
            && q.x.is_finite()
            && q.y.is_finite();
        if ok {
            out.push((
                (f64::from(p.x), f64::from(p.y)),
                (f64::from(q.x), f64::from(q.y)),
            ));
        }
    }
    Ok(out)
}

/// A motion fitted to tracks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureFit {
    pub motion: Motion,
    /// Tracks within [`INLIER_DISTANCE`] of the motion.
    pub inliers: usize,
    /// Their root-mean-square distance, px of the estimation image.
    pub rms: f64,
}

impl FeatureFit {
    /// Whether enough of `tracked` tracks agree for the estimate to count.
    pub fn agrees(&self, tracked: usize) -> bool {
        self.inliers >= MIN_INLIERS && self.inliers as f64 >= MIN_INLIER_SHARE * tracked as f64
    }
}

fn distance2(m: &Motion, t: &Track) -> f64 {
    let (x, y) = m.apply(t.0 .0, t.0 .1);
    (x - t.1 .0).powi(2) + (y - t.1 .1).powi(2)
}

/// Translation through one pair; similarity (rotation, scale, shift) through two.
fn minimal(mode: StabilizeKind, a: &Track, b: &Track) -> Option<Motion> {
    if mode != StabilizeKind::Affine {
        return Some(Motion::translation(a.1 .0 - a.0 .0, a.1 .1 - a.0 .1));
    }
    let (px, py) = (b.0 .0 - a.0 .0, b.0 .1 - a.0 .1);
    let (qx, qy) = (b.1 .0 - a.1 .0, b.1 .1 - a.1 .1);
    let n = px * px + py * py;
    if n < 25.0 {
        return None;
    }
    // (c + is) = q / p as complex numbers.
    let c = (qx * px + qy * py) / n;
    let s = (qy * px - qx * py) / n;
    Some(Motion {
        m: [
            c,
            -s,
            a.1 .0 - (c * a.0 .0 - s * a.0 .1),
            s,
            c,
            a.1 .1 - (s * a.0 .0 + c * a.0 .1),
        ],
    })
}

/// Least squares over `tracks`: translation, or (affine mode) a full affine map when the
/// points are spread enough, else a similarity.
fn least_squares(mode: StabilizeKind, tracks: &[&Track]) -> Option<Motion> {
    let n = tracks.len() as f64;
    if tracks.is_empty() {
        return None;
    }
    let mean = |f: &dyn Fn(&Track) -> f64| tracks.iter().map(|t| f(t)).sum::<f64>() / n;
    let (px, py) = (mean(&|t| t.0 .0), mean(&|t| t.0 .1));
    let (qx, qy) = (mean(&|t| t.1 .0), mean(&|t| t.1 .1));
    if mode != StabilizeKind::Affine {
        return Some(Motion::translation(qx - px, qy - py));
    }
    // Centred sums.
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    let (mut ux, mut uy, mut vx, mut vy) = (0.0, 0.0, 0.0, 0.0);
    for t in tracks {
        let (x, y) = (t.0 .0 - px, t.0 .1 - py);
        let (u, v) = (t.1 .0 - qx, t.1 .1 - qy);
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
        ux += u * x;
        uy += u * y;
        vx += v * x;
        vy += v * y;
    }
    let det = sxx * syy - sxy * sxy;
    let (a, b, c, d) = if tracks.len() >= 6 && det > 1e-6 * (sxx + syy).powi(2) && det > 1.0 {
        // [u v] = [[a b] [c d]] [x y].
        (
            (ux * syy - uy * sxy) / det,
            (uy * sxx - ux * sxy) / det,
            (vx * syy - vy * sxy) / det,
            (vy * sxx - vx * sxy) / det,
        )
    } else {
        let r = sxx + syy;
        if r < 1e-9 {
            (1.0, 0.0, 0.0, 1.0)
        } else {
            let c = (ux + vy) / r;
            let s = (vx - uy) / r;
            (c, -s, s, c)
        }
    };
    Some(Motion {
        m: [a, b, qx - (a * px + b * py), c, d, qy - (c * px + d * py)],
    })
}

/// Fits a motion (translation, or in affine mode affine) to `tracks` robustly: the RANSAC
/// consensus of minimal fits (scored by their truncated squared distances), then least squares
/// on its inliers, twice. `None` with fewer than two tracks.
pub fn fit(tracks: &[Track], mode: StabilizeKind) -> Option<FeatureFit> {
    let n = tracks.len();
    if n < 2 {
        return None;
    }
    let t2 = INLIER_DISTANCE * INLIER_DISTANCE;
    let score = |m: &Motion| -> f64 { tracks.iter().map(|t| distance2(m, t).min(t2)).sum::<f64>() };
    let mut rng = 0x2545_f491_4f6c_dd1du64 ^ n as u64;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng % n as u64) as usize
    };
    let mut best: Option<(f64, Motion)> = None;
    let rounds = if mode == StabilizeKind::Affine {
        ROUNDS_SIMILARITY
    } else {
        ROUNDS_TRANSLATION
    };
    for _ in 0..rounds {
        let (i, j) = (next(), next());
        let Some(m) = minimal(mode, &tracks[i], &tracks[j]) else {
            continue;
        };
        if !m.m.iter().all(|v| v.is_finite()) {
            continue;
        }
        let s = score(&m);
        if best.as_ref().is_none_or(|(b, _)| s < *b) {
            best = Some((s, m));
        }
    }
    let (_, mut motion) = best?;
    for _ in 0..2 {
        let inliers: Vec<&Track> = tracks
            .iter()
            .filter(|t| distance2(&motion, t) <= t2)
            .collect();
        match least_squares(mode, &inliers) {
            Some(m) if m.m.iter().all(|v| v.is_finite()) => motion = m,
            _ => break,
        }
    }
    let d: Vec<f64> = tracks
        .iter()
        .map(|t| distance2(&motion, t))
        .filter(|&d| d <= t2)
        .collect();
    let rms = if d.is_empty() {
        f64::INFINITY
    } else {
        (d.iter().sum::<f64>() / d.len() as f64).sqrt()
    };
    Some(FeatureFit {
        motion,
        inliers: d.len(),
        rms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tracks_of(m: &Motion, outliers: usize) -> Vec<Track> {
        let mut out = Vec::new();
        for i in 0..60 {
            let p = ((i % 10) as f64 * 20.0 + 5.0, (i / 10) as f64 * 25.0 + 7.0);
            out.push((p, m.apply(p.0, p.1)));
        }
        for i in 0..outliers {
            let p = (50.0 + i as f64, 60.0);
            out.push((p, (p.0 + 9.0, p.1 - 13.0)));
        }
        out
    }

    #[test]
    fn ransac_finds_the_motion_through_a_third_of_outliers() {
        let t = Motion::translation(7.25, -3.5);
        let f = fit(&tracks_of(&t, 30), StabilizeKind::Translation).unwrap();
        assert!(f.motion.max_corner_distance(&t, 200, 150) < 1e-9);
        assert_eq!(f.inliers, 60);
        assert!(f.agrees(90));
        let ang = 1.5f64.to_radians();
        let r = Motion {
            m: [ang.cos(), -ang.sin(), 5.0, ang.sin(), ang.cos(), -2.0],
        };
        let f = fit(&tracks_of(&r, 30), StabilizeKind::Affine).unwrap();
        assert!(f.motion.max_corner_distance(&r, 200, 150) < 1e-6, "{f:?}");
        assert_eq!(f.inliers, 60);
        // An affine map (shear) is fitted exactly in affine mode.
        let a = Motion {
            m: [1.02, 0.01, 3.0, -0.015, 0.99, 1.0],
        };
        let f = fit(&tracks_of(&a, 10), StabilizeKind::Affine).unwrap();
        assert!(f.motion.max_corner_distance(&a, 200, 150) < 1e-6, "{f:?}");
        // Too few tracks, or no consensus.
        assert!(fit(&[], StabilizeKind::Translation).is_none());
        let few = fit(&tracks_of(&t, 0)[..5], StabilizeKind::Translation).unwrap();
        assert!(!few.agrees(5));
    }
}
