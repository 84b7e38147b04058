//! Warps between the frame's and the background's coordinates, the pixels a frame covers, and
//! grey conversions.

use super::Motion;
use crate::image::{ColorImage, Mask};
use crate::params::Params;
use crate::{Error, Result};
use opencv::core::{self, Mat, Scalar, Size, CV_8U};
use opencv::imgproc;
use opencv::prelude::*;
use std::borrow::Cow;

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

/// How far a frame corner must move for the frame to count as moved (px): below it the
/// estimate is applied as no motion, and the frame keeps `match_radius`.
pub const WARPED_PX: f64 = 0.5;

/// The largest displacement of a frame corner under `motion` (px).
pub fn moved_px(motion: &Motion, frame: &ColorImage) -> f64 {
    motion.max_corner_distance(&Motion::IDENTITY, frame.width, frame.height)
}

/// The parameters the background judges a stabilised frame with: a frame that `motion` moved
/// by [`WARPED_PX`] or more at a corner uses a match radius of at least
/// `stabilized_match_radius`.
pub fn warped_params<'a>(
    params: &'a Params,
    motion: &Motion,
    width: usize,
    height: usize,
) -> Cow<'a, Params> {
    let moved = motion.max_corner_distance(&Motion::IDENTITY, width, height);
    if moved >= WARPED_PX && params.stabilized_match_radius > params.match_radius {
        Cow::Owned(Params {
            match_radius: params.stabilized_match_radius,
            ..params.clone()
        })
    } else {
        Cow::Borrowed(params)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::stabilize::test_scene::render;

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
}
