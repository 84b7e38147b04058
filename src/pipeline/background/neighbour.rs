//! Matching in a neighbourhood (`match_radius`, beyond the paper).
//!
//! A pixel is foreground only when it differs from the model at its own place **and** at every
//! model pixel within `match_radius` (a square): it is background as soon as one of them
//! matches it on all three channels, |I − mean(q)| ≤ c · max(std(p), min_std) — with the
//! pixel's own threshold (a noisy neighbour, such as foliage, with its wide std, would
//! otherwise swallow whatever passes next to it: CDnet highway F 0.809 instead of 0.852). This is the
//! spatial tolerance of ViBe and SuBSENSE: after stabilisation a frame is still off by a pixel
//! or so here and there, and on a strong edge that alone exceeds the threshold. A moving object
//! differs from the whole neighbourhood and stays foreground (it loses at most its outline
//! where it looks like the scene next to it).
//!
//! Absorption and the update are the paper's, on the pixel's own mean and std. Two passes: the
//! test, reading the model only, then the update, so the result does not depend on the order
//! of the pixels or the number of threads. Portable code (it runs only when asked for).

use super::kernel::Consts;
use crate::image::ColorImage;
use rayon::prelude::*;

/// Rows per parallel work item of the update.
const ROWS_PER_TASK: usize = 16;

/// The model's per-pixel state (see `BackgroundModel`).
pub(super) struct ModelState<'a> {
    pub width: usize,
    pub height: usize,
    pub mean: &'a mut [f32],
    pub std: &'a mut [f32],
    pub counter: &'a mut [u16],
}

/// Whether the frame's pixel `img` matches the model mean `mean` (all channels within the
/// threshold of the std `std`).
#[inline(always)]
fn matches(k: &Consts, img: &[u8], mean: &[f32], std: &[f32]) -> bool {
    (0..3).all(|ch| (f32::from(img[ch]) - mean[ch]).abs() <= k.c * std[ch].max(k.min_std))
}

/// Judges `frame` and updates the model; `out` gets 255 where foreground (after absorption),
/// else 0, one byte per pixel.
pub(super) fn apply(
    model: ModelState<'_>,
    frame: &ColorImage,
    k: &Consts,
    radius: usize,
    out: &mut [u8],
) {
    let (w, h) = (model.width, model.height);
    if w == 0 || h == 0 {
        return;
    }
    // 1. The test, against the model as it is.
    {
        let (mean, std) = (&*model.mean, &*model.std);
        out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            let (y0, y1) = (y.saturating_sub(radius), (y + radius).min(h - 1));
            for (x, o) in row.iter_mut().enumerate() {
                let p = y * w + x;
                let img = &frame.data[p * 3..p * 3 + 3];
                let own = matches(k, img, &mean[p * 3..p * 3 + 3], &std[p * 3..p * 3 + 3]);
                let fg = !own && {
                    let (x0, x1) = (x.saturating_sub(radius), (x + radius).min(w - 1));
                    !(y0..=y1).any(|qy| {
                        (x0..=x1).any(|qx| {
                            let q = (qy * w + qx) * 3;
                            matches(k, img, &mean[q..q + 3], &std[p * 3..p * 3 + 3])
                        })
                    })
                };
                *o = if fg { 255 } else { 0 };
            }
        });
    }
    // 2. Absorption and the update, per pixel.
    let px = w * ROWS_PER_TASK;
    out.par_chunks_mut(px)
        .zip(model.counter.par_chunks_mut(px))
        .zip(model.mean.par_chunks_mut(px * 3))
        .zip(model.std.par_chunks_mut(px * 3))
        .zip(frame.data.par_chunks(px * 3))
        .for_each(|((((out, counter), mean), std), img)| {
            for ((((o, c), m), s), i) in out
                .iter_mut()
                .zip(counter.iter_mut())
                .zip(mean.chunks_exact_mut(3))
                .zip(std.chunks_exact_mut(3))
                .zip(img.chunks_exact(3))
            {
                let mut fg = *o != 0;
                *c = if fg { c.saturating_add(1) } else { 0 };
                if fg && *c > k.absorb {
                    fg = false;
                }
                if !fg && k.alpha > 0.0 {
                    for ch in 0..3 {
                        let v = f32::from(i[ch]);
                        let d = (v - m[ch]).abs();
                        m[ch] += k.alpha * (v - m[ch]);
                        s[ch] += k.alpha * (d - s[ch]);
                    }
                }
                *o = if fg { 255 } else { 0 };
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::pipeline::background::BackgroundModel;

    /// A vertical edge (dark | bright) in the model; the frame shows it one pixel to the left.
    fn edge(shift: usize) -> (BackgroundModel, ColorImage) {
        let (w, h) = (12usize, 4usize);
        let v = |x: usize| if x < 6 { 40u8 } else { 200u8 };
        let mut mean = vec![0f32; w * h * 3];
        for y in 0..h {
            for x in 0..w {
                mean[(y * w + x) * 3..(y * w + x) * 3 + 3].fill(f32::from(v(x)));
            }
        }
        let model = BackgroundModel::from_parts(w, h, mean, vec![2.0; w * h * 3], false);
        let mut f = ColorImage::new(w, h);
        for y in 0..h {
            for x in 0..w {
                let g = v(x + shift);
                f.set_pixel(x, y, [g, g, g]);
            }
        }
        (model, f)
    }

    #[test]
    fn a_one_pixel_misalignment_is_not_foreground_within_the_radius() {
        let mut p = Params {
            c: 2.0,
            min_std: 5.0,
            alpha: 0.0,
            ..Params::paper()
        };
        let (mut m, f) = edge(1);
        // Radius 0: the column that moved (x = 5) is foreground.
        let mask = m.apply(&f, &p).unwrap();
        assert_eq!(mask.count(), 4);
        assert!(mask.get(5, 0));
        p.match_radius = 1;
        let (mut m, f) = edge(1);
        assert_eq!(m.apply(&f, &p).unwrap().count(), 0);
        // A real object (a value the neighbourhood does not have) stays foreground.
        let (mut m, mut f) = edge(0);
        f.set_pixel(3, 1, [120, 120, 120]);
        f.set_pixel(8, 2, [120, 120, 120]);
        let mask = m.apply(&f, &p).unwrap();
        assert_eq!(mask.count(), 2);
        assert!(mask.get(3, 1) && mask.get(8, 2));
    }

    #[test]
    fn absorption_and_update_as_the_paper_and_bits_as_bytes() {
        let p = Params {
            c: 2.0,
            min_std: 1.0,
            alpha: 0.5,
            absorb_frames: 2,
            match_radius: 1,
            ..Params::paper()
        };
        let (m, mut f) = edge(0);
        f.set_pixel(2, 2, [100, 100, 100]);
        let (mut a, mut b) = (m.clone(), m);
        let mut bits = crate::pipeline::bitmask::BitImage::default();
        for t in 0..4 {
            let mask = a.apply(&f, &p).unwrap();
            b.apply_bits(&f, &p, &mut bits).unwrap();
            assert_eq!(bits.to_mask(), mask);
            // Foreground for absorb_frames frames, then absorbed (and learnt).
            assert_eq!(mask.get(2, 2), t < 2, "frame {t}");
        }
        assert!(a.mean()[(2 * 12 + 2) * 3] > 40.0);
        assert_eq!(a.mean(), b.mean());
        // A half-precision model: the same test in f32, each value it changed rounded.
        let (m, mut f) = edge(0);
        f.set_pixel(2, 2, [100, 100, 100]);
        let (mut full, mut half) = (m.clone(), m.with_precision(true));
        for t in 0..4 {
            let want = full.apply(&f, &p).unwrap();
            assert_eq!(half.apply(&f, &p).unwrap(), want, "frame {t}");
            let rounded: Vec<f32> = full
                .mean()
                .iter()
                .map(|&v| ::half::f16::from_f32(v).to_f32())
                .collect();
            // The first frame's values round the same way; later ones start from rounded.
            if t == 0 {
                assert_eq!(*half.mean(), rounded[..]);
            }
            assert!(half.is_half());
        }
    }
}
