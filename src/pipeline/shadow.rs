//! Cast-shadow suppression (beyond the paper): foreground pixels that are a darker copy of the
//! background are background.
//!
//! A cast shadow darkens the road under it by a factor while keeping its colour. Following the
//! brightness / chromaticity distortion of Horprasert, Harwood & Davis ("A statistical approach
//! for real-time robust background subtraction and shadow detection", ICCV FRAME-RATE 1999), with
//! the background mean `E` and the frame's pixel `I` (BGR vectors):
//!
//! - brightness distortion `a = (I·E) / (E·E)`: the factor by which `I` is a scaled copy of `E`;
//! - chromaticity distortion: the distance of `I` from the line through `E`, `|I − a·E|`, as a
//!   fraction of the scaled background's length `a·|E|` (the tangent of the angle between `I`
//!   and `E`, so that it does not depend on how bright the pixel is).
//!
//! A foreground pixel is shadow when `shadow_min_brightness ≤ a ≤ shadow_max_brightness` and
//! the chromaticity distortion is at most `shadow_max_chroma`, over a background that is not
//! clipped (below [`CLIPPED`] in every channel); it is then cleared from the
//! raw mask (the background model itself is not changed: it saw the pixel as foreground).
//! Shadow-like pixels that a closing of what remains covers are then given back
//! ([`fill_enclosed`]): a cast shadow lies beside its object, never inside it.
//! With `shadows` off (the paper) nothing is done.
//!
//! The mean of a foreground pixel is the one it was judged against (the model updates only
//! background pixels), so this runs after the foreground test on the model's mean as it stands.

use super::bitmask::BitImage;
use crate::image::ColorImage;
use crate::params::Params;
use crate::{Error, Result};
use rayon::prelude::*;

/// A background brighter than this in any channel (grey levels) is clipped, or nearly: how
/// much a pixel over it is darkened cannot be told (the true value is above 255, so the
/// ratio is overstated), and a grey object over a road burnt white has the ratio and the
/// colour of a shadow. No pixel over it is judged shadow (on the CDnet highway at 1.6 times
/// the light, a quarter of the background is clipped and two thirds of the pixels the rule
/// cleared were over it: parts of cars).
pub const CLIPPED: f32 = 250.0;

/// The rule's thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadowRule {
    pub min_brightness: f32,
    pub max_brightness: f32,
    pub max_chroma: f32,
}

impl ShadowRule {
    /// The rule of `params`, or `None` when `shadows` is off.
    pub fn of(params: &Params) -> Option<Self> {
        params.shadows.then_some(Self {
            min_brightness: params.shadow_min_brightness as f32,
            max_brightness: params.shadow_max_brightness as f32,
            max_chroma: params.shadow_max_chroma as f32,
        })
    }

    /// Whether a pixel `i` over background mean `e` (BGR) is shadow.
    #[inline]
    pub fn is_shadow(&self, i: [u8; 3], e: &[f32]) -> bool {
        let (i0, i1, i2) = (f32::from(i[0]), f32::from(i[1]), f32::from(i[2]));
        let ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
        if ee < 1.0 {
            return false; // a black background has no shadow
        }
        if e[0].max(e[1]).max(e[2]) >= CLIPPED {
            return false; // nor can a clipped one be told to have one
        }
        let a = (i0 * e[0] + i1 * e[1] + i2 * e[2]) / ee;
        if !(self.min_brightness..=self.max_brightness).contains(&a) || a <= 0.0 {
            return false;
        }
        let (d0, d1, d2) = (i0 - a * e[0], i1 - a * e[1], i2 - a * e[2]);
        let dist2 = d0 * d0 + d1 * d1 + d2 * d2;
        dist2 <= self.max_chroma * self.max_chroma * a * a * ee
    }
}

/// The radius (pixels, at any frame size) of the closing within which shadow-like pixels are
/// given back to the object around them ([`fill_enclosed`]). Chosen on the scene variants of
/// the generalisation suite (2, 4, 5 and 6 tried). At 4: the CDnet highway at ¾ of the size,
/// 0.7 of the light and JPEG quality 30 went from MOTA 0.491 to 0.770 at a floor of 14.6 (a
/// truck's grey side was erased and the truck cut in two), at half the size from 0.706 to
/// 0.763, at half the light, half the size and JPEG 20 from 0.211 to 0.294; PETS stayed at
/// 0.660. 5 and 6 gained more on the highway but cost PETS (MOTA 0.648 and 0.650, IDF1 0.445
/// at 6): a person's shadow at their feet is taken in with them. A size in pixels, not scaled
/// with the frame.
pub const FILL_RADIUS: u32 = 4;

/// Rows per parallel work item.
const ROWS_PER_TASK: usize = 16;

/// Clears the shadow pixels of the raw mask `bits`, judged on `frame` against the background
/// `mean` (`height * width * 3`, BGR, as [`super::background::BackgroundModel::mean`]).
/// Returns how many pixels were cleared.
pub fn suppress(
    bits: &mut BitImage,
    frame: &ColorImage,
    mean: &[f32],
    rule: &ShadowRule,
) -> Result<u64> {
    let (w, h) = (bits.width, bits.height);
    if frame.width != w
        || frame.height != h
        || frame.data.len() != w * h * 3
        || mean.len() != w * h * 3
    {
        return Err(Error::Invalid(format!(
            "shadow suppression: a {}x{} frame against a {w}x{h} mask",
            frame.width, frame.height
        )));
    }
    if w == 0 || h == 0 {
        return Ok(0);
    }
    let words = bits.words;
    let cleared = bits
        .data
        .par_chunks_mut(words * ROWS_PER_TASK)
        .zip(frame.data.par_chunks(w * 3 * ROWS_PER_TASK))
        .zip(mean.par_chunks(w * 3 * ROWS_PER_TASK))
        .map(|((rows, img), mean)| {
            let mut n = 0u64;
            for ((row, img), mean) in rows
                .chunks_exact_mut(words)
                .zip(img.chunks_exact(w * 3))
                .zip(mean.chunks_exact(w * 3))
            {
                for (k, word) in row.iter_mut().enumerate() {
                    let mut set = *word;
                    while set != 0 {
                        let b = set.trailing_zeros() as usize;
                        set &= set - 1;
                        let x = k * 64 + b;
                        let p = [img[3 * x], img[3 * x + 1], img[3 * x + 2]];
                        if rule.is_shadow(p, &mean[3 * x..3 * x + 3]) {
                            *word &= !(1u64 << b);
                            n += 1;
                        }
                    }
                }
            }
            n
        })
        .sum();
    Ok(cleared)
}

/// Gives back to the mask `bits` (shadow-suppressed) the pixels the shadow rule cleared that a
/// closing of radius `radius` of what remains covers: dark parts inside an object (a grey
/// truck's side, a windscreen, a dark car's roof between its lit edges) are the object's, as a
/// cast shadow lies on the ground beside the object that casts it, never within it. A pixel
/// was foreground before the rule when its consecutive-foreground `counter` (the model's, after
/// the frame) is between 1 and `absorb` (a pixel absorbed into the background is not
/// foreground). Returns how many pixels were given back.
pub fn fill_enclosed(
    bits: &mut BitImage,
    counter: &[u16],
    absorb: u16,
    radius: u32,
    scratch: &mut crate::pipeline::morphology::MorphScratch,
    closed: &mut BitImage,
) -> Result<u64> {
    let (w, h) = (bits.width, bits.height);
    if counter.len() != w * h {
        return Err(Error::Invalid(format!(
            "shadow filling: {} counters for a {w}x{h} mask",
            counter.len()
        )));
    }
    if radius == 0 || w == 0 || h == 0 {
        return Ok(0);
    }
    closed.clone_from(bits);
    if !crate::pipeline::morphology::close_open_bits_xy(closed, (radius, radius), (0, 0), scratch)?
    {
        return Ok(0);
    }
    let words = bits.words;
    let mut n = 0u64;
    for (y, (row, crow)) in bits
        .data
        .chunks_exact_mut(words)
        .zip(closed.data.chunks_exact(words))
        .enumerate()
    {
        let counter = &counter[y * w..(y + 1) * w];
        for (k, (word, &c)) in row.iter_mut().zip(crow).enumerate() {
            let mut set = c & !*word;
            while set != 0 {
                let b = set.trailing_zeros() as usize;
                set &= set - 1;
                let x = k * 64 + b;
                if x < w && (1..=absorb).contains(&counter[x]) {
                    *word |= 1u64 << b;
                    n += 1;
                }
            }
        }
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::Mask;

    fn rule() -> ShadowRule {
        ShadowRule {
            min_brightness: 0.4,
            max_brightness: 0.9,
            max_chroma: 0.05,
        }
    }

    #[test]
    fn a_darker_copy_is_shadow_another_colour_is_not() {
        let e = [100.0, 120.0, 140.0];
        let r = rule();
        assert!(r.is_shadow([60, 72, 84], &e)); // 0.6 × the background
        assert!(!r.is_shadow([95, 114, 133], &e)); // 0.95: too bright to be shadow
        assert!(!r.is_shadow([30, 36, 42], &e)); // 0.3: too dark (a dark object)
        assert!(!r.is_shadow([84, 72, 60], &e)); // as dark, but another hue
        assert!(!r.is_shadow([60, 72, 84], &[0.0, 0.0, 0.5]));
        // Over a background burnt white the ratio cannot be told: never shadow, though 0.6
        // of 249 is.
        assert!(r.is_shadow([149, 149, 149], &[249.0, 249.0, 249.0]));
        assert!(!r.is_shadow([150, 150, 150], &[250.0, 250.0, 250.0]));
        assert!(!r.is_shadow([60, 72, 150], &[100.0, 120.0, 251.0]));
    }

    #[test]
    fn shadow_enclosed_by_the_object_is_given_back_shadow_beside_it_is_not() {
        // A 30×12 object at x 10..40, y 4..16 whose rows 9..12 were cleared as shadow (a dark
        // band across it), and its cast shadow beside it at x 40..52 (cleared too).
        let (w, h) = (70, 20);
        let mut m = Mask::new(w, h);
        let mut counter = vec![0u16; w * h];
        for y in 4..16 {
            for x in 10..52 {
                counter[y * w + x] = 3; // foreground before the rule
                if x < 40 && !(9..12).contains(&y) {
                    m.data[y * w + x] = 255;
                }
            }
        }
        // Inside the band: a pixel that was background, and one absorbed long ago.
        counter[10 * w + 20] = 0;
        counter[10 * w + 30] = 500;
        let mut bits = BitImage::from_mask(&m);
        let before = bits.clone();
        let n = fill_enclosed(
            &mut bits,
            &counter,
            100,
            FILL_RADIUS,
            &mut Default::default(),
            &mut BitImage::default(),
        )
        .unwrap();
        for y in 0..h {
            for x in 0..w {
                let band = (9..12).contains(&y) && (10..40).contains(&x);
                if before.get(x, y) {
                    assert!(bits.get(x, y), "({x}, {y}) was cleared");
                } else if !band || (y == 10 && (x == 20 || x == 30)) {
                    // Beside the object, background, absorbed: not given back.
                    assert!(!bits.get(x, y), "({x}, {y}) was given back");
                } else if (10 + FILL_RADIUS as usize..40 - FILL_RADIUS as usize).contains(&x) {
                    // The band, but for its ends (a closing rounds the ends of a gap).
                    assert!(bits.get(x, y), "({x}, {y}) in the band stayed cleared");
                }
            }
        }
        assert!(
            (3 * (30 - 2 * FILL_RADIUS as u64) - 2..=3 * 30 - 2).contains(&n),
            "{n}"
        );
        // Radius 0 gives nothing back; counters of another size are refused.
        let mut same = before.clone();
        let none = fill_enclosed(
            &mut same,
            &counter,
            100,
            0,
            &mut Default::default(),
            &mut BitImage::default(),
        );
        assert_eq!(none.unwrap(), 0);
        assert!(same == before);
        assert!(fill_enclosed(
            &mut same,
            &counter[1..],
            100,
            4,
            &mut Default::default(),
            &mut BitImage::default()
        )
        .is_err());
    }

    #[test]
    fn suppress_clears_only_shadow_pixels() {
        let (w, h) = (70, 3);
        let mut frame = ColorImage::filled(w, h, [100, 120, 140]);
        let mean = [100.0f32, 120.0, 140.0].repeat(w * h);
        let mut m = Mask::new(w, h);
        for x in 0..w {
            m.data[w + x] = 255;
            // Shadow on even pixels, a red object on odd ones.
            let bgr = if x % 2 == 0 {
                [60, 72, 84]
            } else {
                [20, 20, 200]
            };
            frame.set_pixel(x, 1, bgr);
        }
        let mut bits = BitImage::from_mask(&m);
        let n = suppress(&mut bits, &frame, &mean, &rule()).unwrap();
        assert_eq!(n, 35);
        for x in 0..w {
            assert_eq!(bits.get(x, 1), x % 2 == 1, "x {x}");
        }
        let small = ColorImage::new(5, 5);
        assert!(suppress(&mut bits, &small, &mean, &rule()).is_err());
    }
}
