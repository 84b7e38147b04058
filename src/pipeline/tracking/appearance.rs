//! What an object looks like, for re-identification after an occlusion (`reid_frames`): a
//! joint colour histogram of its foreground pixels, 4 levels per channel (64 bins), computed in
//! the detection step from the frame's pixels under each blob's box and the final mask.

use crate::image::{ColorImage, Mask};
use crate::pipeline::blobs::Blob;

/// Bins of the histogram: 4 levels of each of B, G, R.
pub const BINS: usize = 64;

/// A normalised colour histogram (the bins sum to 1; all 0 when there were no pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Appearance {
    pub hist: [f32; BINS],
}

impl Default for Appearance {
    fn default() -> Self {
        Self { hist: [0.0; BINS] }
    }
}

impl Appearance {
    /// Whether the histogram has any mass (an object of no pixel has none).
    pub fn is_empty(&self) -> bool {
        self.hist.iter().all(|&v| v == 0.0)
    }

    /// Hellinger distance, 0 (same distribution) to 1 (disjoint); 1 when either is empty.
    pub fn distance(&self, other: &Appearance) -> f64 {
        if self.is_empty() || other.is_empty() {
            return 1.0;
        }
        let bc: f64 = self
            .hist
            .iter()
            .zip(&other.hist)
            .map(|(&a, &b)| (f64::from(a) * f64::from(b)).sqrt())
            .sum();
        (1.0 - bc.min(1.0)).max(0.0).sqrt()
    }

    /// A running mean: `rate` of `new`, the rest of `self` (an empty side takes the other).
    pub fn blend(&self, new: &Appearance, rate: f32) -> Appearance {
        if self.is_empty() {
            return *new;
        }
        if new.is_empty() {
            return *self;
        }
        let mut out = *self;
        for (o, &n) in out.hist.iter_mut().zip(&new.hist) {
            *o = *o * (1.0 - rate) + n * rate;
        }
        out
    }
}

/// The appearance of each blob: the histogram of the frame's pixels under its box that are
/// foreground in `mask` (same size as `frame`). A blob outside the frame has an empty one.
pub fn of_blobs(frame: &ColorImage, mask: &Mask, blobs: &[Blob]) -> Vec<Appearance> {
    blobs.iter().map(|b| of_blob(frame, mask, b)).collect()
}

fn of_blob(frame: &ColorImage, mask: &Mask, blob: &Blob) -> Appearance {
    let mut a = Appearance::default();
    let (w, h) = (frame.width.min(mask.width), frame.height.min(mask.height));
    if frame.data.len() < frame.width * frame.height * 3
        || mask.data.len() < mask.width * mask.height
    {
        return a;
    }
    let b = blob.bbox;
    let x0 = b.x.max(0.0).floor() as usize;
    let y0 = b.y.max(0.0).floor() as usize;
    let x1 = ((b.x + b.w).ceil().max(0.0) as usize).min(w);
    let y1 = ((b.y + b.h).ceil().max(0.0) as usize).min(h);
    let mut n = 0u32;
    let mut counts = [0u32; BINS];
    for y in y0..y1 {
        let mrow = &mask.data[y * mask.width..y * mask.width + mask.width];
        let frow = &frame.data[y * frame.width * 3..(y + 1) * frame.width * 3];
        for x in x0..x1 {
            if mrow[x] == 0 {
                continue;
            }
            let p = &frow[x * 3..x * 3 + 3];
            let bin =
                usize::from(p[0] >> 6) * 16 + usize::from(p[1] >> 6) * 4 + usize::from(p[2] >> 6);
            counts[bin] += 1;
            n += 1;
        }
    }
    if n > 0 {
        for (o, c) in a.hist.iter_mut().zip(counts) {
            *o = c as f32 / n as f32;
        }
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::BBox;

    fn image(w: usize, h: usize, f: impl Fn(usize, usize) -> [u8; 3]) -> ColorImage {
        let mut data = Vec::with_capacity(w * h * 3);
        for y in 0..h {
            for x in 0..w {
                data.extend_from_slice(&f(x, y));
            }
        }
        ColorImage {
            width: w,
            height: h,
            data,
        }
    }

    #[test]
    fn histogram_of_the_foreground_under_the_box() {
        // Left half red, right half blue; the mask keeps the left half only.
        let frame = image(
            20,
            10,
            |x, _| if x < 10 { [0, 0, 255] } else { [255, 0, 0] },
        );
        let mask = Mask {
            width: 20,
            height: 10,
            data: (0..200)
                .map(|i| if i % 20 < 10 { 255 } else { 0 })
                .collect(),
        };
        let blob = Blob {
            area: 100,
            bbox: BBox::new(0.0, 0.0, 20.0, 10.0),
            centroid: (5.0, 5.0),
        };
        let a = of_blobs(&frame, &mask, &[blob])[0];
        assert_eq!(a.hist[3], 1.0, "all red: B 0, G 0, R 3");
        let blue = Blob {
            bbox: BBox::new(10.0, 0.0, 10.0, 10.0),
            ..blob
        };
        let full = Mask {
            data: vec![255; 200],
            ..mask.clone()
        };
        let b = of_blobs(&frame, &full, &[blue])[0];
        assert_eq!(b.hist[48], 1.0);
        assert!((a.distance(&b) - 1.0).abs() < 1e-9, "disjoint colours");
        assert!(a.distance(&a) < 1e-6);
        let half = a.blend(&b, 0.5);
        assert!(half.distance(&a) > 0.1 && half.distance(&a) < 0.9);
        // Outside the frame: empty, and as far as can be.
        let out = Blob {
            bbox: BBox::new(100.0, 100.0, 5.0, 5.0),
            ..blob
        };
        let e = of_blobs(&frame, &mask, &[out])[0];
        assert!(e.is_empty());
        assert_eq!(e.distance(&a), 1.0);
    }
}
