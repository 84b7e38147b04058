//! A frame's global motion: the 2×3 affine map from the background's coordinates to the
//! frame's, with its algebra.

use crate::pipeline::BBox;
use crate::Result;
use opencv::core::Mat;
use serde::{Deserialize, Serialize};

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

    pub(super) fn as_mat_f64(&self) -> Result<Mat> {
        let m = &self.m;
        Ok(Mat::from_slice_2d(&[
            [m[0], m[1], m[2]],
            [m[3], m[4], m[5]],
        ])?)
    }

    /// `self` conjugated by the scaling between full-size pixel coordinates and those of an
    /// image resized by `s` (OpenCV's resize: x_small = (x + 0.5)·s − 0.5): a full-size motion
    /// becomes the same motion seen on the small images.
    pub(super) fn scaled(&self, s: f64) -> Motion {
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

    pub(super) fn is_plausible(&self, width: usize, height: usize) -> bool {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
