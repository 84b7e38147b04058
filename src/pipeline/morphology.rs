//! Morphological closing and opening (§2) with elliptical structuring elements.
//!
//! The paper applies a **closing** (fills holes in a cluster) and then an **opening** (removes
//! noise pixels that join two clusters); it gives no element size, so the radii are parameters
//! (`close_radius`, `open_radius`; an element of radius r is a (2r+1)×(2r+1) ellipse, r = 0 skips
//! the operation). Pixels outside the image count as neutral (they neither grow nor erode).

use crate::image::Mask;
use crate::Result;
use opencv::core::{Mat, Point, Size, BORDER_CONSTANT};
use opencv::imgproc;
use opencv::prelude::*;

fn element(radius: u32) -> Result<Mat> {
    let d = 2 * radius as i32 + 1;
    Ok(imgproc::get_structuring_element(
        imgproc::MORPH_ELLIPSE,
        Size::new(d, d),
        Point::new(-1, -1),
    )?)
}

fn morph(src: &Mat, op: i32, radius: u32) -> Result<Mat> {
    let mut dst = Mat::default();
    imgproc::morphology_ex(
        src,
        &mut dst,
        op,
        &element(radius)?,
        Point::new(-1, -1),
        1,
        BORDER_CONSTANT,
        imgproc::morphology_default_border_value()?,
    )?;
    Ok(dst)
}

/// Closing with radius `close_radius`, then opening with radius `open_radius`.
pub fn close_open(mask: &Mask, close_radius: u32, open_radius: u32) -> Result<Mask> {
    let mut cur: Mat = mask.as_mat()?.try_clone()?;
    if close_radius > 0 {
        cur = morph(&cur, imgproc::MORPH_CLOSE, close_radius)?;
    }
    if open_radius > 0 {
        cur = morph(&cur, imgproc::MORPH_OPEN, open_radius)?;
    }
    Mask::from_mat(&cur)
}

/// Closing alone.
pub fn close(mask: &Mask, radius: u32) -> Result<Mask> {
    close_open(mask, radius, 0)
}

/// Opening alone.
pub fn open(mask: &Mask, radius: u32) -> Result<Mask> {
    close_open(mask, 0, radius)
}

#[cfg(test)]
mod tests {
    use super::*;

    // A radius-1 element is OpenCV's 3×3 ellipse, the cross [[0,1,0],[1,1,1],[0,1,0]].

    #[test]
    fn closing_fills_a_hole() {
        let m = Mask::from_ascii(&[
            ".........",
            ".........",
            "..#####..",
            "..##.##..",
            "..#####..",
            ".........",
            ".........",
        ]);
        let c = close(&m, 1).unwrap();
        // Dilation by the cross, then erosion, gives back the rectangle with its hole filled.
        let expected = Mask::from_ascii(&[
            ".........",
            ".........",
            "..#####..",
            "..#####..",
            "..#####..",
            ".........",
            ".........",
        ]);
        assert_eq!(c, expected, "{c:?}");
    }

    #[test]
    fn opening_removes_noise_and_thin_bridges() {
        let m = Mask::from_ascii(&[
            "#................",
            ".................",
            ".................",
            "..#####...#####..",
            "..#####...#####..",
            "..#############..",
            "..#####...#####..",
            "..#####...#####..",
            ".................",
        ]);
        let o = open(&m, 1).unwrap();
        assert!(!o.get(0, 0), "isolated pixel survives: {o:?}");
        assert!(!o.get(8, 5), "the bridge survives: {o:?}");
        // Each square loses its corners (5×5 − 4) and keeps the bridge pixel next to it,
        // whose four neighbours were all set.
        assert!(o.get(7, 5) && !o.get(2, 3));
        assert_eq!(o.count(), 2 * 22, "{o:?}");
        let (_, blobs) = crate::pipeline::blobs::components(&o, 0).unwrap();
        assert_eq!(blobs.len(), 2);
        assert!(!close_open(&m, 1, 1).unwrap().get(0, 0));
    }

    #[test]
    fn radius_zero_is_identity() {
        let m = Mask::from_ascii(&["#.#", ".#.", "#.#"]);
        assert_eq!(close_open(&m, 0, 0).unwrap(), m);
    }
}
