//! Connected components with area, bounding box and centroid, and the area filter (§2).

use crate::image::Mask;
use crate::Result;
use opencv::core::{Mat, CV_32S};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

/// An axis-aligned box in pixels: `x, y` the top-left corner, `w, h` the size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct BBox {
    pub x: f64,
    pub y: f64,
    pub w: f64,
    pub h: f64,
}

impl BBox {
    pub fn new(x: f64, y: f64, w: f64, h: f64) -> Self {
        Self { x, y, w, h }
    }

    /// The centre of the box.
    pub fn center(&self) -> (f64, f64) {
        (self.x + self.w / 2.0, self.y + self.h / 2.0)
    }

    /// The box of the same size centred on (cx, cy).
    pub fn centered_at(&self, cx: f64, cy: f64) -> BBox {
        BBox {
            x: cx - self.w / 2.0,
            y: cy - self.h / 2.0,
            w: self.w,
            h: self.h,
        }
    }

    pub fn area(&self) -> f64 {
        self.w.max(0.0) * self.h.max(0.0)
    }

    /// Intersection over union (0 when either box is empty).
    pub fn iou(&self, other: &BBox) -> f64 {
        let ix = (self.x + self.w).min(other.x + other.w) - self.x.max(other.x);
        let iy = (self.y + self.h).min(other.y + other.h) - self.y.max(other.y);
        if ix <= 0.0 || iy <= 0.0 {
            return 0.0;
        }
        let inter = ix * iy;
        let union = self.area() + other.area() - inter;
        if union <= 0.0 {
            0.0
        } else {
            inter / union
        }
    }
}

/// One connected component of the foreground: a candidate object.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Blob {
    /// Number of pixels.
    pub area: u32,
    /// Bounding box (pixel-aligned, `w`, `h` in whole pixels).
    pub bbox: BBox,
    /// Centroid of the pixels.
    pub centroid: (f64, f64),
}

/// Labels the 8-connected components of `mask`, keeps those of at least `min_area` pixels and
/// returns the mask of the kept components with the components themselves, in label order
/// (top-to-bottom, left-to-right by first pixel).
pub fn components(mask: &Mask, min_area: u32) -> Result<(Mask, Vec<Blob>)> {
    let src = mask.as_mat()?;
    let mut labels = Mat::default();
    let mut stats = Mat::default();
    let mut centroids = Mat::default();
    let n = imgproc::connected_components_with_stats(
        &src,
        &mut labels,
        &mut stats,
        &mut centroids,
        8,
        CV_32S,
    )?;
    let mut keep = vec![false; n.max(0) as usize];
    let mut blobs = Vec::new();
    for label in 1..n {
        let area = *stats.at_2d::<i32>(label, imgproc::CC_STAT_AREA)?;
        if area < 0 || (area as u32) < min_area {
            continue;
        }
        keep[label as usize] = true;
        let x = *stats.at_2d::<i32>(label, imgproc::CC_STAT_LEFT)?;
        let y = *stats.at_2d::<i32>(label, imgproc::CC_STAT_TOP)?;
        let w = *stats.at_2d::<i32>(label, imgproc::CC_STAT_WIDTH)?;
        let h = *stats.at_2d::<i32>(label, imgproc::CC_STAT_HEIGHT)?;
        let cx = *centroids.at_2d::<f64>(label, 0)?;
        let cy = *centroids.at_2d::<f64>(label, 1)?;
        blobs.push(Blob {
            area: area as u32,
            bbox: BBox::new(f64::from(x), f64::from(y), f64::from(w), f64::from(h)),
            centroid: (cx, cy),
        });
    }
    let mut out = Mask::new(mask.width, mask.height);
    let label_data = labels.data_typed::<i32>()?;
    for (o, &l) in out.data.iter_mut().zip(label_data) {
        if l > 0 && keep[l as usize] {
            *o = 255;
        }
    }
    Ok((out, blobs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn components_with_area_box_centroid_and_filter() {
        let m = Mask::from_ascii(&["##.....", "##...#.", ".....##", "#......"]);
        let (kept, blobs) = components(&m, 3).unwrap();
        assert_eq!(blobs.len(), 2, "{blobs:?}");
        assert_eq!(blobs[0].area, 4);
        assert_eq!(blobs[0].bbox, BBox::new(0.0, 0.0, 2.0, 2.0));
        assert_eq!(blobs[0].centroid, (0.5, 0.5));
        // Diagonal neighbours join (8-connectivity): (5,1), (5,2), (6,2).
        assert_eq!(blobs[1].area, 3);
        assert_eq!(blobs[1].bbox, BBox::new(5.0, 1.0, 2.0, 2.0));
        assert!(!kept.get(0, 3), "single pixel below min_area is removed");
        assert_eq!(kept.count(), 7);
    }

    #[test]
    fn empty_mask_has_no_components() {
        let (kept, blobs) = components(&Mask::new(5, 4), 0).unwrap();
        assert!(blobs.is_empty());
        assert_eq!(kept.count(), 0);
    }

    #[test]
    fn iou_of_boxes() {
        let a = BBox::new(0.0, 0.0, 10.0, 10.0);
        let b = BBox::new(5.0, 0.0, 10.0, 10.0);
        assert!((a.iou(&b) - 50.0 / 150.0).abs() < 1e-12);
        assert_eq!(a.iou(&BBox::new(20.0, 0.0, 1.0, 1.0)), 0.0);
    }
}
