//! Detection of one frame (§2 of the paper), in one place: the raw foreground mask through
//! closing and opening ([`super::morphology`]), then connected components, the area filter and
//! the region of interest when there is one (a component mostly outside it is dropped; see
//! [`super::roi`] and [`super::blobs::components_bits_in`]).
//!
//! The pipeline (with or without stabilisation), the re-runs of later stages on stored raw
//! masks ([`crate::analysis`]) and the previews all call [`detect_packed`]; the mask is
//! packed to bits once, closed, opened and labelled packed, and only the final mask is
//! unpacked. Elements the packed path does not handle fall back to OpenCV's morphology, with
//! the same result.

use super::bitmask::BitImage;
use super::blobs::{self, Blob};
use super::morphology;
use super::roi::Roi;
use crate::image::Mask;
use crate::params::Resolved;
use crate::Result;

/// Reusable buffers of detection (a stream of frames then allocates almost nothing).
#[derive(Default)]
pub struct DetectScratch {
    /// The packed raw mask: the input of [`detect_packed`] (it is closed and opened in place).
    pub bits: BitImage,
    morph: morphology::MorphScratch,
    comp: blobs::ComponentScratch,
}

/// Detection of one frame from its raw background-subtraction mask, with parameters resolved
/// at the frame's size (pixel sizes in its pixels). Pure; reused by the pipeline and by
/// re-runs of later stages.
pub fn detect(raw: &Mask, params: &Resolved) -> Result<(Mask, Vec<Blob>)> {
    detect_with(raw, params, &mut DetectScratch::default())
}

/// [`detect`] with reusable buffers.
pub fn detect_with(
    raw: &Mask,
    params: &Resolved,
    scratch: &mut DetectScratch,
) -> Result<(Mask, Vec<Blob>)> {
    detect_in(raw, params, None, scratch)
}

/// [`detect_with`] within a region of interest (`None`: the whole frame).
pub fn detect_in(
    raw: &Mask,
    params: &Resolved,
    roi: Option<&Roi>,
    scratch: &mut DetectScratch,
) -> Result<(Mask, Vec<Blob>)> {
    if raw.data.len() != raw.width * raw.height || raw.width == 0 || raw.height == 0 {
        // Not a well-formed mask: the reference path says what is wrong with it.
        let cleaned = morphology::close_open(raw, params.close_radius, params.open_radius)?;
        return blobs::components(&cleaned, params.min_area);
    }
    scratch.bits.pack(raw);
    detect_packed(scratch, params, roi)
}

/// Detection of the raw mask packed in `scratch.bits` (which it overwrites): closing, opening,
/// components of at least `min_area` pixels with at least half of them in the region of
/// interest. Returns the final mask and the components, in OpenCV's label order.
pub fn detect_packed(
    scratch: &mut DetectScratch,
    params: &Resolved,
    roi: Option<&Roi>,
) -> Result<(Mask, Vec<Blob>)> {
    if let Some(roi) = roi {
        roi.check_size(scratch.bits.width, scratch.bits.height)?;
    }
    let region = roi.map(Roi::bits);
    let (close_y, open_y) = params.radii_y();
    let (close, open) = ((params.close_radius, close_y), (params.open_radius, open_y));
    let s = scratch;
    if !morphology::close_open_bits_xy(&mut s.bits, close, open, &mut s.morph)? {
        // `close_open_bits_xy` left the bits as they were.
        let raw = s.bits.to_mask();
        let cleaned = morphology::close_open_opencv_xy(&raw, close, open)?;
        if region.is_none() {
            return blobs::components_with(&cleaned, params.min_area, &mut s.comp);
        }
        s.bits.pack(&cleaned);
    }
    Ok(blobs::components_bits_in(
        &s.bits,
        params.min_area,
        region,
        &mut s.comp,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    fn noisy_mask(w: usize, h: usize) -> Mask {
        let mut m = Mask::new(w, h);
        let mut s = 12345u32;
        for v in &mut m.data {
            s = s.wrapping_mul(1_103_515_245).wrapping_add(12345);
            *v = if (s >> 16) % 7 < 2 { 255 } else { 0 };
        }
        for y in 10..40 {
            for x in 20..60 {
                m.data[y * w + x] = 255;
            }
        }
        m
    }

    #[test]
    fn packed_and_reference_paths_agree() {
        let m = noisy_mask(101, 67);
        for (close, open) in [(0, 0), (2, 1), (3, 0), (0, 2), (60, 1)] {
            let p = Params {
                close_radius: close,
                open_radius: open,
                min_area: 20,
                ..Params::paper()
            }
            .at_frame_size(m.width, m.height);
            let a = detect(&m, &p).unwrap();
            let cleaned = morphology::close_open_opencv(&m, close, open).unwrap();
            let b = blobs::components_opencv(&cleaned, 20).unwrap();
            assert_eq!(a.0, b.0, "mask, radii {close}/{open}");
            assert_eq!(a.1, b.1, "blobs, radii {close}/{open}");
        }
    }

    #[test]
    fn a_region_keeps_components_mostly_inside_whole_and_drops_the_others() {
        let mut m = Mask::new(100, 40);
        // Two 20x10 blocks: from x 10 (10 of its 20 columns inside) and from x 60 (5 inside).
        for y in 5..15 {
            for x in (10..30).chain(60..80) {
                m.data[y * 100 + x] = 255;
            }
        }
        let file = super::super::roi::RoiFile {
            include: vec![
                super::super::roi::Polygon {
                    name: String::new(),
                    points: vec![(0.0, 0.0), (20.0, 0.0), (20.0, 40.0), (0.0, 40.0)],
                },
                super::super::roi::Polygon {
                    name: String::new(),
                    points: vec![(75.0, 0.0), (100.0, 0.0), (100.0, 40.0), (75.0, 40.0)],
                },
            ],
            ..Default::default()
        };
        let roi = Roi::from_polygons(&file, 100, 40).unwrap();
        let p = Params {
            close_radius: 0,
            open_radius: 0,
            min_area: 10,
            ..Params::paper()
        }
        .at_frame_size(100, 40);
        let (mask, blobs) = detect_in(&m, &p, Some(&roi), &mut DetectScratch::default()).unwrap();
        assert_eq!(blobs.len(), 1);
        assert_eq!(blobs[0].area, 200, "kept whole");
        assert_eq!(
            blobs[0].bbox,
            crate::pipeline::BBox::new(10.0, 5.0, 20.0, 10.0)
        );
        assert_eq!(mask.data.iter().filter(|&&v| v != 0).count(), 200);
        // Without the region both are there; a region of another size is an error.
        assert_eq!(detect(&m, &p).unwrap().1.len(), 2);
        let small = Roi::from_mask(&Mask::new(50, 40), "").unwrap();
        assert!(detect_in(&m, &p, Some(&small), &mut DetectScratch::default()).is_err());
    }

    #[test]
    fn a_malformed_mask_is_an_error_not_a_panic() {
        let m = Mask {
            width: 10,
            height: 10,
            data: vec![0; 7],
        };
        assert!(detect(&m, &Params::paper().at_frame_size(10, 10)).is_err());
    }
}
