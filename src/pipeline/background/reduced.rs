//! A model that judges frames at half their width and height (`model_scale` 2): each model
//! pixel is the mean of a 2×2 block of the frame's, and the mask it finds is brought back to
//! the frame's size (each model pixel's verdict for its four pixels) before the detection, so
//! everything after the background test — morphology, blobs, tracking, the masks written —
//! works at the frame's size as before. The model reads and writes a quarter of the memory
//! per frame: at 1920×1080 that pass, not decoding, was what bounded the analysis.
//!
//! A frame of odd width or height: the last column or row is not in any block and takes the
//! verdict of the block beside it.

use crate::image::ColorImage;
use crate::pipeline::bitmask::BitImage;
use rayon::prelude::*;

/// `model_scale` 0 judges at half size frames of at least this many pixels (1920×1080 has 2.07
/// million; 1280×720, 0.92)…
pub const HALVED_MIN_PIXELS: usize = 1_500_000;
/// …whose objects are at least this long (px, the median blob length the scene measured):
/// 56 px at half size, the length under which objects are too thin to be opened
/// (twice [`crate::params::scene::OPEN_PER_LENGTH`]).
pub const HALVED_MIN_LENGTH: f64 = 4.0 * crate::params::scene::OPEN_PER_LENGTH;

/// `model_scale` 0 for frames of `pixels` pixels whose objects the scene measured `length`
/// px long (`None`: not measured): 2 on frames of at least [`HALVED_MIN_PIXELS`] pixels with
/// objects at least [`HALVED_MIN_LENGTH`] long, with the change that says so; else 1.
pub fn choose(pixels: usize, length: Option<f64>) -> (u32, Option<crate::params::scene::Change>) {
    match length {
        Some(l) if pixels >= HALVED_MIN_PIXELS && l >= HALVED_MIN_LENGTH => {
            let change = crate::params::scene::Change {
                key: "model_scale",
                from: 0.0,
                to: 2.0,
                why: format!(
                    "frames of {:.1} Mpx whose objects are {l:.0} px long (at least {HALVED_MIN_LENGTH}): judged at half size",
                    pixels as f64 / 1e6
                ),
            };
            (2, Some(change))
        }
        _ => (1, None),
    }
}

/// The frame's size and the buffers of a model judging at half size (the reduced frame and
/// its mask, kept between frames).
#[derive(Clone, Debug)]
pub(super) struct Reduced {
    pub(super) width: usize,
    pub(super) height: usize,
    pub(super) frame: ColorImage,
    pub(super) bits: BitImage,
}

impl Reduced {
    /// For frames of `width` × `height` (each at least 2).
    pub(super) fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            frame: ColorImage::new(width / 2, height / 2),
            bits: BitImage::default(),
        }
    }
}

/// `frame` at half its width and height into `out` (sized to `frame.width / 2` ×
/// `frame.height / 2`): each pixel and channel the rounded mean of its 2×2 block,
/// `(a + b + c + d + 2) / 4` (OpenCV's area resize at exactly half size, its vector code; the
/// frame's even part when a side is odd).
pub fn halve_into(frame: &ColorImage, out: &mut ColorImage) -> crate::Result<()> {
    use opencv::core::{Mat, Size, CV_8UC3};
    use opencv::prelude::*;
    let (w, h) = (frame.width / 2, frame.height / 2);
    if out.width != w || out.height != h || out.data.len() != w * h * 3 {
        *out = ColorImage::new(w, h);
    }
    if w == 0 || h == 0 {
        return Ok(());
    }
    if frame.data.len() < frame.width * frame.height * 3 {
        return Err(crate::Error::Invalid(format!(
            "a {}x{} frame of {} bytes",
            frame.width,
            frame.height,
            frame.data.len()
        )));
    }
    // SAFETY: the header reads 2h rows of 2w pixels (6w bytes) `frame.width * 3` bytes apart
    // from the start of `frame.data`, all inside it (checked above: 2h ≤ height, 2w ≤ width);
    // it is only read, and dropped before this function returns, while `frame` is borrowed.
    let src = unsafe {
        Mat::new_rows_cols_with_data_unsafe(
            (2 * h) as i32,
            (2 * w) as i32,
            CV_8UC3,
            frame.data.as_ptr().cast_mut().cast(),
            frame.width * 3,
        )?
    };
    // SAFETY: the header covers exactly `out.data` (h rows of w pixels, CV_8UC3, contiguous),
    // whose length was set above; it is dropped before `out` is touched again, and OpenCV
    // writes into it in place or into a buffer of its own (then copied below).
    let mut dst = unsafe {
        Mat::new_rows_cols_with_data_unsafe(
            h as i32,
            w as i32,
            CV_8UC3,
            out.data.as_mut_ptr().cast(),
            opencv::core::Mat_AUTO_STEP,
        )?
    };
    let ptr = dst.data();
    opencv::imgproc::resize(
        &src,
        &mut dst,
        Size::new(w as i32, h as i32),
        0.0,
        0.0,
        opencv::imgproc::INTER_AREA,
    )?;
    if dst.data() != ptr {
        // OpenCV wrote a buffer of its own (it does not, for a header of the right size and
        // type): copy it over.
        let img = ColorImage::from_mat(&dst)?;
        drop(dst);
        *out = img;
    }
    Ok(())
}

/// The 32 bits of `x` each twice, bit `i` of `x` at bits `2i` and `2i + 1`.
#[inline]
fn doubled(x: u32) -> u64 {
    let mut v = u64::from(x);
    v = (v | v << 16) & 0x0000_ffff_0000_ffff;
    v = (v | v << 8) & 0x00ff_00ff_00ff_00ff;
    v = (v | v << 4) & 0x0f0f_0f0f_0f0f_0f0f;
    v = (v | v << 2) & 0x3333_3333_3333_3333;
    v = (v | v << 1) & 0x5555_5555_5555_5555;
    v | v << 1
}

/// `small` brought to `width` × `height` in `out`: pixel (x, y) takes the verdict of
/// `small`'s pixel (min(x / 2, w − 1), min(y / 2, h − 1)).
pub fn double_into(small: &BitImage, width: usize, height: usize, out: &mut BitImage) {
    out.reset(width, height);
    let (sw, sh) = (small.width, small.height);
    if sw == 0 || sh == 0 || width == 0 || height == 0 {
        return;
    }
    let words = out.words;
    let last_valid = match width % 64 {
        0 => u64::MAX,
        r => (1u64 << r) - 1,
    };
    out.data
        .par_chunks_mut(words)
        .enumerate()
        .for_each(|(y, row)| {
            let sy = (y / 2).min(sh - 1);
            let src = &small.data[sy * small.words..(sy + 1) * small.words];
            for (k, word) in row.iter_mut().enumerate() {
                let s = src.get(k / 2).copied().unwrap_or(0);
                let half = if k % 2 == 0 {
                    s as u32
                } else {
                    (s >> 32) as u32
                };
                *word = doubled(half);
            }
            if width > 2 * sw {
                // The odd last column: the verdict of the last block.
                let x = width - 1;
                if src[(sw - 1) / 64] >> ((sw - 1) % 64) & 1 != 0 {
                    row[x / 64] |= 1 << (x % 64);
                }
            }
            if let Some(last) = row.last_mut() {
                *last &= last_valid;
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::Mask;

    #[test]
    fn half_size_is_chosen_for_large_frames_with_large_objects_only() {
        assert_eq!(choose(1920 * 1080, Some(166.0)).0, 2);
        assert!(choose(1920 * 1080, Some(166.0)).1.is_some());
        assert_eq!(choose(1920 * 1080, Some(90.0)), (1, None));
        assert_eq!(choose(768 * 576, Some(166.0)), (1, None));
        assert_eq!(choose(1920 * 1080, None), (1, None));
    }

    #[test]
    fn a_halved_frame_is_the_rounded_mean_of_each_block() {
        // Small and odd sizes, and rows long enough for OpenCV's vector code.
        for (w, h) in [(7, 5), (2, 2), (101, 9), (1920, 6)] {
            let mut f = ColorImage::new(w, h);
            for (i, v) in f.data.iter_mut().enumerate() {
                *v = ((i * 37 + i / 5 + i * i / 7) % 256) as u8;
            }
            let mut out = ColorImage::new(0, 0);
            halve_into(&f, &mut out).unwrap();
            let (sw, sh) = (w / 2, h / 2);
            assert_eq!((out.width, out.height), (sw, sh));
            for y in 0..sh {
                for x in 0..sw {
                    for c in 0..3 {
                        let at = |xx: usize, yy: usize| u32::from(f.data[(yy * w + xx) * 3 + c]);
                        let sum = at(2 * x, 2 * y)
                            + at(2 * x + 1, 2 * y)
                            + at(2 * x, 2 * y + 1)
                            + at(2 * x + 1, 2 * y + 1);
                        let got = u32::from(out.data[(y * sw + x) * 3 + c]);
                        assert_eq!(got, (sum + 2) / 4, "{w}x{h} at ({x}, {y}) channel {c}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_doubled_mask_gives_each_verdict_to_its_block_and_the_odd_edges_to_their_neighbour() {
        for (sw, sh, w, h) in [
            (3, 2, 7, 5),
            (40, 3, 80, 6),
            (64, 2, 129, 4),
            (33, 4, 66, 9),
        ] {
            let mut m = Mask::new(sw, sh);
            for (i, v) in m.data.iter_mut().enumerate() {
                *v = if (i * 7 + i / 3) % 3 == 0 { 255 } else { 0 };
            }
            let small = BitImage::from_mask(&m);
            let mut out = BitImage::default();
            double_into(&small, w, h, &mut out);
            assert_eq!((out.width, out.height), (w, h));
            for y in 0..h {
                for x in 0..w {
                    let expect = small.get((x / 2).min(sw - 1), (y / 2).min(sh - 1));
                    assert_eq!(out.get(x, y), expect, "{sw}x{sh} -> {w}x{h} at ({x}, {y})");
                }
                // Nothing beyond the width.
                let last = out.data[(y + 1) * out.words - 1];
                if w % 64 != 0 {
                    assert_eq!(last >> (w % 64), 0);
                }
            }
        }
    }

    /// A model at half size finds a bright object where the full-size model does: exactly,
    /// for an object on the 2×2 grid; to within a pixel of its border otherwise.
    #[test]
    fn a_halved_model_finds_what_the_full_one_does() {
        use crate::pipeline::background::BackgroundModel;
        let (w, h) = (64, 48);
        let background = |k: usize| {
            let mut f = ColorImage::new(w, h);
            for (i, v) in f.data.iter_mut().enumerate() {
                *v = 100 + ((i * 7 + k * 3) % 5) as u8;
            }
            f
        };
        let init: Vec<ColorImage> = (0..9).map(background).collect();
        let params = crate::params::Params::paper();
        for (x0, y0) in [(20, 10), (21, 13)] {
            let mut frame = background(3);
            for y in y0..y0 + 12 {
                for x in x0..x0 + 16 {
                    frame.data[(y * w + x) * 3..(y * w + x) * 3 + 3]
                        .copy_from_slice(&[230, 40, 40]);
                }
            }
            let mut full = BackgroundModel::from_frames(&init, &params).unwrap();
            let mut half = BackgroundModel::from_frames_halved(&init, &params).unwrap();
            assert!(half.is_halved() && half.frame_size() == (w, h) && half.width == w / 2);
            let (mut a, mut b) = (BitImage::default(), BitImage::default());
            full.apply_bits(&frame, &params, &mut a).unwrap();
            half.apply_bits(&frame, &params, &mut b).unwrap();
            assert_eq!((b.width, b.height), (w, h));
            let inside =
                |x: usize, y: usize| (x0..x0 + 16).contains(&x) && (y0..y0 + 12).contains(&y);
            for y in 0..h {
                for x in 0..w {
                    assert_eq!(a.get(x, y), inside(x, y), "full model at ({x}, {y})");
                    let near_edge = (x0.saturating_sub(1)..=x0 + 16).contains(&x)
                        && (y0.saturating_sub(1)..=y0 + 12).contains(&y)
                        && !((x0 + 1..x0 + 15).contains(&x) && (y0 + 1..y0 + 11).contains(&y));
                    if x0 % 2 == 0 && y0 % 2 == 0 || !near_edge {
                        assert_eq!(
                            b.get(x, y),
                            a.get(x, y),
                            "object at ({x0}, {y0}): ({x}, {y})"
                        );
                    }
                }
            }
        }
        // A frame of another size is refused, not judged.
        let mut half = BackgroundModel::from_frames_halved(&init, &params).unwrap();
        let mut b = BitImage::default();
        assert!(half
            .apply_bits(&ColorImage::new(w / 2, h / 2), &params, &mut b)
            .is_err());
    }
}
