//! How big one pedestrian is at each height of the frame, learnt from the tracked pedestrians
//! themselves, to split a blob of several people walking side by side back into people
//! (`split_wide_after`).
//!
//! Every detected box of a confirmed pedestrian (not a group) shaped like one person (height
//! [`SINGLE_MIN_RATIO`]–[`SINGLE_MAX_RATIO`] times its width) is a sample of (bottom edge y,
//! width, height); least squares fit width and height as linear functions of y (the
//! perspective of a camera looking down at a plane). Once `split_wide_after` samples are in, a
//! blob as tall as one person there (within [`HEIGHT_TOLERANCE`]) and n = 2 or 3 times as wide
//! (rounded, at least [`MIN_WIDTH_FACTOR`] times) is taken for n people side by side: it is
//! cut into n equal slices, each with the blob's height and 1/n of its area.

use crate::pipeline::blobs::{BBox, Blob};

/// Height/width of a box taken as one person (a sample).
pub const SINGLE_MIN_RATIO: f64 = 2.0;
pub const SINGLE_MAX_RATIO: f64 = 4.0;
/// A blob is split when its height is within this fraction of one person's there…
pub const HEIGHT_TOLERANCE: f64 = 0.25;
/// …and it is at least this many times as wide as one person.
pub const MIN_WIDTH_FACTOR: f64 = 1.6;
/// At most this many people in one blob.
pub const MAX_PIECES: usize = 3;

/// Sums of the least-squares fits of width and height against the bottom edge's y.
#[derive(Debug, Clone, Default)]
pub struct SizeModel {
    n: f64,
    sy: f64,
    syy: f64,
    sw: f64,
    syw: f64,
    sh: f64,
    syh: f64,
}

impl SizeModel {
    /// Takes in the box of one tracked pedestrian if it is shaped like one person.
    pub fn add(&mut self, b: &BBox) {
        let ratio = b.h / b.w.max(1e-9);
        if !(SINGLE_MIN_RATIO..=SINGLE_MAX_RATIO).contains(&ratio) {
            return;
        }
        let y = b.y + b.h;
        self.n += 1.0;
        self.sy += y;
        self.syy += y * y;
        self.sw += b.w;
        self.syw += y * b.w;
        self.sh += b.h;
        self.syh += y * b.h;
    }

    /// Samples taken in.
    pub fn samples(&self) -> usize {
        self.n as usize
    }

    /// One person's (width, height) with the bottom edge at `y`.
    pub fn person_at(&self, y: f64) -> Option<(f64, f64)> {
        if self.n < 2.0 {
            return None;
        }
        let var = self.syy - self.sy * self.sy / self.n;
        let fit = |s: f64, sy_: f64| {
            let mean = s / self.n;
            // Too little spread in y for a slope: a constant.
            if var <= 1e-6 * self.n {
                return mean;
            }
            let slope = (sy_ - self.sy * s / self.n) / var;
            mean + slope * (y - self.sy / self.n)
        };
        let (w, h) = (fit(self.sw, self.syw), fit(self.sh, self.syh));
        (w > 1.0 && h > 1.0).then_some((w, h))
    }

    /// How many people side by side `b` looks like (1 when it is not a wide blob of people).
    pub fn people_in(&self, b: &BBox) -> usize {
        let Some((w, h)) = self.person_at(b.y + b.h) else {
            return 1;
        };
        if (b.h - h).abs() > HEIGHT_TOLERANCE * h {
            return 1;
        }
        let factor = b.w / w;
        if factor < MIN_WIDTH_FACTOR {
            return 1;
        }
        (factor.round() as usize).clamp(2, MAX_PIECES)
    }
}

/// `blob` cut into `n` equal vertical slices.
pub fn slices(blob: &Blob, n: usize) -> Vec<Blob> {
    let n = n.max(1);
    let b = blob.bbox;
    let w = b.w / n as f64;
    (0..n)
        .map(|i| {
            let bbox = BBox::new(b.x + w * i as f64, b.y, w, b.h);
            Blob {
                area: (blob.area / n as u32).max(1),
                bbox,
                centroid: bbox.center(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn learns_the_perspective_and_splits_side_by_side_people() {
        let mut m = SizeModel::default();
        // People 10 px wide and 30 tall with their feet at y = 100, 20 x 60 at y = 200.
        for k in 0..=10 {
            let y = 100.0 + 10.0 * f64::from(k);
            let s = y / 100.0;
            m.add(&BBox::new(0.0, y - 30.0 * s, 10.0 * s, 30.0 * s));
        }
        // Not one person's shape: no sample.
        m.add(&BBox::new(0.0, 0.0, 40.0, 20.0));
        assert_eq!(m.samples(), 11);
        let (w, h) = m.person_at(150.0).unwrap();
        assert!(
            (w - 15.0).abs() < 1e-6 && (h - 45.0).abs() < 1e-6,
            "{w} {h}"
        );
        // Two people side by side at y = 150: 30 x 45.
        assert_eq!(m.people_in(&BBox::new(0.0, 105.0, 30.0, 45.0)), 2);
        assert_eq!(m.people_in(&BBox::new(0.0, 105.0, 46.0, 45.0)), 3);
        // One person; a car (too low); a tall wide thing (too high).
        assert_eq!(m.people_in(&BBox::new(0.0, 105.0, 15.0, 45.0)), 1);
        assert_eq!(m.people_in(&BBox::new(0.0, 130.0, 40.0, 20.0)), 1);
        assert_eq!(m.people_in(&BBox::new(0.0, 60.0, 30.0, 90.0)), 1);
        let blob = Blob {
            area: 1000,
            bbox: BBox::new(0.0, 105.0, 30.0, 45.0),
            centroid: (15.0, 127.5),
        };
        let s = slices(&blob, 2);
        assert_eq!(s.len(), 2);
        assert_eq!(s[1].bbox, BBox::new(15.0, 105.0, 15.0, 45.0));
        assert_eq!(s[0].area, 500);
        assert_eq!(
            SizeModel::default().people_in(&blob.bbox),
            1,
            "nothing learnt yet"
        );
    }
}
