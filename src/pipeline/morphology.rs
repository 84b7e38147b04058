//! Morphological closing and opening (§2) with elliptical structuring elements.
//!
//! The paper applies a **closing** (fills holes in a cluster) and then an **opening** (removes
//! noise pixels that join two clusters); it gives no element size, so the radii are parameters
//! (`close_radius`, `open_radius`; an element of radius r is a (2r+1)×(2r+1) ellipse, r = 0 skips
//! the operation). Pixels outside the image count as neutral (they neither grow nor erode).

use super::bitmask::{self, BitImage};
use crate::image::Mask;
use crate::Result;
use opencv::core::{Mat, Point, Size, BORDER_CONSTANT};
use opencv::imgproc;
use opencv::prelude::*;

/// A structuring element's radii across and down: `(rx, ry)`, a `(2rx+1)×(2ry+1)` ellipse.
pub type Radii = (u32, u32);

fn element((rx, ry): Radii) -> Result<Mat> {
    Ok(imgproc::get_structuring_element(
        imgproc::MORPH_ELLIPSE,
        Size::new(2 * rx as i32 + 1, 2 * ry as i32 + 1),
        Point::new(-1, -1),
    )?)
}

/// OpenCV's elliptical element of radii `(rx, ry)` as rows `(dy, half_width)`: row `dy` of the
/// element covers `dx` in `−half_width..=half_width`. `None` if a row is not one run centred on
/// the anchor (OpenCV's ellipses always are; then the OpenCV path is used).
fn element_rows(radii: Radii) -> Result<Option<Vec<(isize, usize)>>> {
    let el = element(radii)?;
    let (rx, ry) = radii;
    let d = 2 * rx as usize + 1;
    let bytes = el.data_bytes()?;
    let mut rows = Vec::with_capacity(2 * ry as usize + 1);
    for (y, row) in bytes.chunks_exact(d).enumerate() {
        let set: Vec<usize> = (0..d).filter(|&x| row[x] != 0).collect();
        let Some((&lo, &hi)) = set.first().zip(set.last()) else {
            continue;
        };
        if hi - lo + 1 != set.len() || lo + hi != d - 1 {
            return Ok(None);
        }
        rows.push((y as isize - ry as isize, rx as usize - lo));
    }
    Ok(Some(rows))
}

fn morph_opencv(src: &Mat, op: i32, radius: Radii) -> Result<Mat> {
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

/// The reference: OpenCV's `morphologyEx` (closing, then opening). [`close_open`] gives the
/// same masks, faster; tests and benchmarks compare the two.
pub fn close_open_opencv(mask: &Mask, close_radius: u32, open_radius: u32) -> Result<Mask> {
    close_open_opencv_xy(
        mask,
        (close_radius, close_radius),
        (open_radius, open_radius),
    )
}

/// [`close_open_opencv`] with elements of radii `(rx, ry)` (an operation is skipped when both
/// its radii are 0).
pub fn close_open_opencv_xy(mask: &Mask, close: Radii, open: Radii) -> Result<Mask> {
    let mut cur: Mat = mask.as_mat()?.try_clone()?;
    if close != (0, 0) {
        cur = morph_opencv(&cur, imgproc::MORPH_CLOSE, close)?;
    }
    if open != (0, 0) {
        cur = morph_opencv(&cur, imgproc::MORPH_OPEN, open)?;
    }
    Mask::from_mat(&cur)
}

/// A structuring element as (offset, run length) pairs.
type Element = Vec<(isize, usize)>;

/// Reusable buffers for [`close_open_with`], so that a stream of frames allocates nothing.
#[derive(Default)]
pub struct MorphScratch {
    bits: BitImage,
    a: BitImage,
    tmp: BitImage,
    rows: Vec<Vec<u64>>,
    elements: Vec<(Radii, Option<Element>)>,
}

impl MorphScratch {
    fn rows_of(&mut self, radius: Radii) -> Result<Option<Vec<(isize, usize)>>> {
        if let Some((_, r)) = self.elements.iter().find(|(r, _)| *r == radius) {
            return Ok(r.clone());
        }
        // The packed dilation shifts within one word and the next: half-widths below 64.
        let r = element_rows(radius)?.filter(|rows| rows.iter().all(|&(_, hw)| hw < 64));
        self.elements.push((radius, r.clone()));
        Ok(r)
    }
}

/// Closing, then opening, of a packed mask in place. Returns `false` (and leaves `img` as it
/// was) when an element is not one that the packed path handles; see [`close_open_opencv`].
pub fn close_open_bits(
    img: &mut BitImage,
    close_radius: u32,
    open_radius: u32,
    scratch: &mut MorphScratch,
) -> Result<bool> {
    let (c, o) = (close_radius, open_radius);
    close_open_bits_xy(img, (c, c), (o, o), scratch)
}

/// [`close_open_bits`] with elements of radii `(rx, ry)` (an operation is skipped when both
/// its radii are 0).
pub fn close_open_bits_xy(
    img: &mut BitImage,
    close_radius: Radii,
    open_radius: Radii,
    scratch: &mut MorphScratch,
) -> Result<bool> {
    let close = if close_radius != (0, 0) {
        Some(scratch.rows_of(close_radius)?)
    } else {
        None
    };
    let open = if open_radius != (0, 0) {
        Some(scratch.rows_of(open_radius)?)
    } else {
        None
    };
    if matches!(close, Some(None)) || matches!(open, Some(None)) {
        return Ok(false);
    }
    let MorphScratch { a, tmp, rows, .. } = scratch;
    // Closing = dilation then erosion; opening = erosion then dilation. Outside the image is
    // neutral for both, as with OpenCV's default morphology border.
    if let Some(Some(el)) = &close {
        bitmask::dilate(img, el, a, rows);
        bitmask::erode(a, el, img, tmp, rows);
    }
    if let Some(Some(el)) = &open {
        bitmask::erode(img, el, a, tmp, rows);
        bitmask::dilate(a, el, img, rows);
    }
    Ok(true)
}

/// Closing with radius `close_radius`, then opening with radius `open_radius`.
pub fn close_open(mask: &Mask, close_radius: u32, open_radius: u32) -> Result<Mask> {
    close_open_with(
        mask,
        close_radius,
        open_radius,
        &mut MorphScratch::default(),
    )
}

/// [`close_open`] with reusable buffers. The same masks as [`close_open_opencv`].
pub fn close_open_with(
    mask: &Mask,
    close_radius: u32,
    open_radius: u32,
    scratch: &mut MorphScratch,
) -> Result<Mask> {
    if mask.width == 0 || mask.height == 0 || mask.data.len() != mask.width * mask.height {
        return close_open_opencv(mask, close_radius, open_radius);
    }
    let mut bits = std::mem::take(&mut scratch.bits);
    bits.pack(mask);
    let done = close_open_bits(&mut bits, close_radius, open_radius, scratch);
    let out = match done {
        Ok(true) => Ok(bits.to_mask()),
        Ok(false) => close_open_opencv(mask, close_radius, open_radius),
        Err(e) => Err(e),
    };
    scratch.bits = bits;
    out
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

    fn random_mask(seed: u64, w: usize, h: usize, density: u64) -> Mask {
        let mut x = seed | 1;
        let mut m = Mask::new(w, h);
        for v in &mut m.data {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            if x % 100 < density {
                *v = 255;
            }
        }
        m
    }

    #[test]
    fn packed_morphology_equals_opencv() {
        let sizes = [
            (1, 1),
            (1, 9),
            (9, 1),
            (63, 2),
            (64, 5),
            (65, 7),
            (130, 40),
            (200, 33),
        ];
        for (i, &(w, h)) in sizes.iter().enumerate() {
            for density in [3, 20, 50, 80, 97] {
                let m = random_mask(i as u64 * 1000 + density, w, h, density);
                for (c, o) in [
                    (0, 0),
                    (1, 0),
                    (0, 1),
                    (2, 1),
                    (1, 2),
                    (3, 3),
                    (5, 2),
                    (0, 7),
                    (4, 2),
                    (8, 5),
                    (13, 0),
                ] {
                    let want = close_open_opencv(&m, c, o).unwrap();
                    assert_eq!(
                        close_open(&m, c, o).unwrap(),
                        want,
                        "{w}x{h} density {density} close {c} open {o}"
                    );
                }
            }
        }
    }

    #[test]
    fn packed_morphology_equals_opencv_with_elements_wider_than_tall_and_taller_than_wide() {
        let mut scratch = MorphScratch::default();
        for (i, &(w, h)) in [(65usize, 7usize), (130, 40), (200, 33)].iter().enumerate() {
            for density in [20, 50, 80] {
                let m = random_mask(i as u64 * 77 + density, w, h, density);
                for (c, o) in [
                    ((4, 3), (2, 2)),
                    ((2, 3), (1, 2)),
                    ((8, 6), (5, 4)),
                    ((0, 2), (3, 0)),
                    ((3, 4), (0, 0)),
                ] {
                    let want = close_open_opencv_xy(&m, c, o).unwrap();
                    let mut bits = BitImage::default();
                    bits.pack(&m);
                    assert!(close_open_bits_xy(&mut bits, c, o, &mut scratch).unwrap());
                    assert_eq!(
                        bits.to_mask(),
                        want,
                        "{w}x{h} density {density} close {c:?} open {o:?}"
                    );
                }
            }
        }
        // A wide element is not a round one: a bar 3 wide and 9 tall survives an opening 1
        // across and 3 down (a 3×7 ellipse: all but its corners), not one 3 across and 1 down (7×3).
        let mut m = Mask::new(12, 12);
        for y in 1..10 {
            for x in 3..6 {
                m.set(x, y, true);
            }
        }
        let tall = close_open_opencv_xy(&m, (0, 0), (1, 3)).unwrap();
        assert!(tall.data.iter().filter(|&&v| v != 0).count() >= 20);
        let wide = close_open_opencv_xy(&m, (0, 0), (3, 1)).unwrap();
        assert!(wide.data.iter().all(|&v| v == 0));
    }

    #[test]
    fn radius_zero_is_identity() {
        let m = Mask::from_ascii(&["#.#", ".#.", "#.#"]);
        assert_eq!(close_open(&m, 0, 0).unwrap(), m);
    }
}
