//! The tracker's coordinates with `scale_axes` on a frame whose aspect ratio is not the
//! reference's ([`crate::params::FrameAxes`]): x multiplied by `nx`, y by `ny` (`nx·ny = 1`,
//! so areas are the frame's). The same footage stretched to another aspect is there as it was
//! at the reference's, so the search window, the Kalman noises and the merge distance, one
//! length each, hold along both axes. Detections go in, observations and records come out in
//! the frame's pixels.

use super::records::{ObjectRecord, TrackObservation};
use crate::params::FrameAxes;
use crate::pipeline::blobs::{BBox, Blob};

/// The map into the tracker's coordinates.
#[derive(Debug, Clone, Copy)]
pub(super) struct Axes {
    nx: f64,
    ny: f64,
}

impl Axes {
    pub(super) fn of(a: &FrameAxes) -> Self {
        Self { nx: a.nx, ny: a.ny }
    }

    fn scale(b: &BBox, fx: f64, fy: f64) -> BBox {
        BBox::new(b.x * fx, b.y * fy, b.w * fx, b.h * fy)
    }

    /// A detection in the tracker's coordinates.
    pub(super) fn blob_in(&self, d: &Blob) -> Blob {
        Blob {
            area: d.area,
            bbox: Self::scale(&d.bbox, self.nx, self.ny),
            centroid: (d.centroid.0 * self.nx, d.centroid.1 * self.ny),
        }
    }

    /// An observation back in the frame's pixels.
    pub(super) fn observation_out(&self, o: &mut TrackObservation) {
        let (fx, fy) = (1.0 / self.nx, 1.0 / self.ny);
        o.bbox = Self::scale(&o.bbox, fx, fy);
        o.predicted = (o.predicted.0 * fx, o.predicted.1 * fy);
        o.velocity = (o.velocity.0 * fx, o.velocity.1 * fy);
        for h in &mut o.hidden {
            h.bbox = Self::scale(&h.bbox, fx, fy);
        }
    }

    /// A finished object's boxes and trajectory back in the frame's pixels.
    pub(super) fn record_out(&self, r: &mut ObjectRecord) {
        let (fx, fy) = (1.0 / self.nx, 1.0 / self.ny);
        r.first_bbox = Self::scale(&r.first_bbox, fx, fy);
        for p in &mut r.trajectory {
            (p.x, p.y) = (p.x * fx, p.y * fy);
        }
    }
}

/// A box of the tracker's coordinates in the frame's pixels (the box itself without
/// [`FrameAxes`]): objects are recognised by their shape in the frame, as without
/// `scale_axes`.
pub(super) fn frame_box(axes: Option<FrameAxes>, b: &BBox) -> BBox {
    match axes {
        Some(a) => Axes::scale(b, 1.0 / a.nx, 1.0 / a.ny),
        None => *b,
    }
}

#[cfg(test)]
mod tests {
    use crate::params::Params;
    use crate::pipeline::blobs::{BBox, Blob};
    use crate::pipeline::tracking::tracker::Tracker;

    /// A 10×30 box moving 20 px per frame to the right in a 320×240 frame, stretched by `sx`
    /// across: its blobs.
    fn mover(sx: f64) -> Vec<Blob> {
        (0..12)
            .map(|k| {
                let b = BBox::new((20.0 + 20.0 * k as f64) * sx, 100.0, 10.0 * sx, 30.0);
                Blob {
                    area: (300.0 * sx) as u32,
                    bbox: b,
                    centroid: (b.x + b.w / 2.0, b.y + b.h / 2.0),
                }
            })
            .collect()
    }

    fn params(axes: bool) -> Params {
        Params {
            scale_to_frame: true,
            scale_axes: axes,
            scale_reference_width: 320,
            scale_reference_height: 240,
            search_window: 30.0,
            ..Params::paper()
        }
    }

    /// Per frame: the ids seen and the boxes.
    fn track(p: &crate::params::Resolved, blobs: &[Blob]) -> Vec<(Vec<u32>, Vec<BBox>)> {
        let mut t = Tracker::new(p);
        blobs
            .iter()
            .enumerate()
            .map(|(k, b)| {
                let obs = t.step(k, std::slice::from_ref(b));
                (
                    obs.iter().map(|o| o.id).collect(),
                    obs.iter().map(|o| o.bbox).collect(),
                )
            })
            .collect()
    }

    #[test]
    fn a_stretched_scene_is_tracked_as_the_scene_itself() {
        // 800x240 is 320x240 stretched 2.5 times across.
        let reference = track(&params(true).at_frame_size(320, 240), &mover(1.0));
        let stretched_params = params(true).at_frame_size(800, 240);
        let a = stretched_params.frame_axes.expect("another aspect");
        assert!((a.nx * a.ny - 1.0).abs() < 1e-12);
        let stretched = track(&stretched_params, &mover(2.5));
        assert!(
            reference.iter().all(|(ids, _)| ids == &[1]),
            "{reference:?}"
        );
        for (k, ((ids, boxes), (rids, rboxes))) in stretched.iter().zip(&reference).enumerate() {
            assert_eq!(ids, rids, "frame {k}");
            for (b, r) in boxes.iter().zip(rboxes) {
                assert!((b.x - 2.5 * r.x).abs() < 1e-6 && (b.w - 2.5 * r.w).abs() < 1e-6);
                assert!(
                    (b.y - r.y).abs() < 1e-6 && (b.h - r.h).abs() < 1e-6,
                    "frame {k}"
                );
            }
        }
        let (records, _) = {
            let mut t = Tracker::new(&stretched_params);
            for (k, b) in mover(2.5).iter().enumerate() {
                t.step(k, std::slice::from_ref(b));
            }
            t.finish()
        };
        // The trajectory comes out in the frame's pixels: the stretched centres.
        let last = records[0].trajectory.last().copied().unwrap();
        assert!(
            (last.x - 2.5 * (20.0 + 20.0 * 11.0 + 5.0)).abs() < 1e-6,
            "{last:?}"
        );
        assert!((last.y - 115.0).abs() < 1e-6, "{last:?}");
        // Lengths by √area alone: 50 px per frame across against a window of 30·√2.5 ≈ 47 px,
        // and the box is taken for a new object in every frame.
        let area_only = track(&params(false).at_frame_size(800, 240), &mover(2.5));
        let mut ids: Vec<u32> = area_only.iter().flat_map(|(i, _)| i.clone()).collect();
        ids.dedup();
        assert!(ids.len() > 1, "{area_only:?}");
    }
}
