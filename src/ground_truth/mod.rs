//! Ground truth: the label model, its files, and import/export (MOTChallenge, CVAT, CDnet masks).
//!
//! The model is a list of [`GtObject`]s, each with an id, a [`Label`] (car, bike, pedestrian or
//! ignore) and one [`GtBox`] per frame it is visible in. Every box is either a keyframe (placed by
//! a person or an importer) or interpolated between keyframes. A [`GroundTruth`] names the clip it
//! belongs to ([`ClipInfo`]: file name, frame count, frame size) so that it cannot silently be
//! applied to another clip.
//!
//! Frame numbers (`frame`) are **1-based** here and in every file format except CVAT, whose
//! `frame` attribute is 0-based (converted on import and export).
//!
//! Files:
//! - [`json`]: the project's own versioned format (`"format": "trafficscope-ground-truth"`).
//! - [`mot`]: MOTChallenge ground truth (MOT16/17 9 columns, MOT15 10 columns) and results;
//!   [`mot_seq`]: a MOTChallenge sequence folder (`gt/gt.txt`, `seqinfo.ini`).
//! - [`classes`]: `classes.csv`, the classes beside a MOT results file (columns 8–10 = −1).
//! - [`tracks`]: a results file with its `classes.csv` read as ground truth, and written as
//!   `track` writes it.
//! - [`kitti`]: KITTI tracking results (read as predictions).
//! - [`detections`]: another detector's boxes (MOT `det.txt`), for `track --detections`.
//! - [`cvat`]: CVAT for video 1.1 XML (other label names read through a [`label_map`]).
//! - [`cdnet`]: boxes derived from CDnet per-pixel masks (connected components of label 255).
//! - [`store`]: saving and loading a clip's label file so that no label is lost (atomic writes,
//!   a backup, damage and changes on disk detected).

pub mod cdnet;
pub mod classes;
pub mod coco;
pub mod cvat;
pub mod detections;
mod format;
pub mod json;
pub mod kitti;
pub mod label_map;
mod model;
pub mod mot;
pub mod mot_seq;
pub mod store;
pub mod tracks;

pub use format::{
    detect_format, read_ground_truth, read_predictions, write_ground_truth, ReadOptions,
};
pub use model::*;
pub use mot::{Detection, Predictions};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::BBox;

    #[test]
    fn frame_range_parses_and_refuses() {
        assert_eq!(
            FrameRange::parse("1..400").unwrap(),
            FrameRange {
                first: 1,
                last: 400
            }
        );
        assert_eq!(
            FrameRange::parse("470..=700").unwrap(),
            FrameRange {
                first: 470,
                last: 700
            }
        );
        assert_eq!(FrameRange::parse("7").unwrap().len(), 1);
        assert!(FrameRange::parse("0..5").is_err());
        assert!(FrameRange::parse("9..5").is_err());
        assert!(FrameRange::parse("a..5")
            .unwrap_err()
            .to_string()
            .contains("'a'"));
    }

    #[test]
    fn interpolation_between_keyframes() {
        let mut o = GtObject::new(1, Label::Car);
        o.boxes
            .push(GtBox::keyframe(1, BBox::new(0.0, 0.0, 10.0, 10.0)));
        o.boxes
            .push(GtBox::keyframe(5, BBox::new(40.0, 8.0, 10.0, 14.0)));
        o.fill_interpolated();
        assert_eq!(o.boxes.len(), 5);
        let b3 = o.box_at(3).unwrap();
        assert_eq!(b3.kind, BoxKind::Interpolated);
        assert_eq!(b3.bbox, BBox::new(20.0, 4.0, 10.0, 12.0));
        assert_eq!(o.box_at(5).unwrap().kind, BoxKind::Keyframe);
        // Moving a keyframe and filling again recomputes the interpolated boxes.
        o.boxes[4].bbox.x = 80.0;
        o.fill_interpolated();
        assert_eq!(o.box_at(3).unwrap().bbox.x, 40.0);
    }

    #[test]
    fn normalize_refuses_duplicates() {
        let mut gt = GroundTruth::default();
        let mut o = GtObject::new(1, Label::Car);
        o.boxes
            .push(GtBox::keyframe(2, BBox::new(0.0, 0.0, 1.0, 1.0)));
        o.boxes
            .push(GtBox::keyframe(2, BBox::new(0.0, 0.0, 1.0, 1.0)));
        gt.objects.push(o);
        assert!(gt
            .normalize()
            .unwrap_err()
            .to_string()
            .contains("two boxes in frame 2"));
    }
}
