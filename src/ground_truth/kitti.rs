//! KITTI tracking labels and results: one box per line, space-separated,
//! `frame id type truncated occluded alpha left top right bottom h w l x y z rotation_y [score]`,
//! frames 0-based (read as frame + 1). Types `Car`, `Van`, `Truck`, `Tram` → car; `Cyclist` →
//! bike; `Pedestrian`, `Person_sitting`, `Person` → pedestrian; others (`DontCare`, `Misc`) have
//! no class: as predictions they are kept without one, as ground truth they are ignore boxes.
//!
//! As ground truth ([`read_ground_truth`], [`to_string`]): the boxes of one id are one object;
//! an id with boxes of a class and `DontCare` boxes is an object of that class whose `DontCare`
//! boxes are not considered (MOT's `consider = 0`); an id of `DontCare` boxes only is an ignore
//! object, and id −1 (KITTI's own `DontCare` lines) an ignore object per line. `occluded` other
//! than 0 sets the box's occluded flag. Written: `truncated` 0, `alpha` −10, the 3D fields
//! unknown (−1, −1000, −10), as `track --format kitti` writes them, with the box's coordinates
//! in full.

use super::model::{Detection, GroundTruth, GtBox, GtObject, Label, Predictions};
use crate::class::Class;
use crate::geometry::BBox;
use crate::{Error, Result};
use std::path::Path;

/// Whether text looks like KITTI tracking: its first data line has ≥ 17 whitespace-separated
/// fields and a type name in the third.
pub fn looks_like(text: &str) -> bool {
    let Some(first) = text
        .lines()
        .map(|l| l.trim_start_matches('\u{feff}').trim())
        .find(|l| !l.is_empty() && !l.starts_with('#'))
    else {
        return false;
    };
    let f: Vec<&str> = first.split_whitespace().collect();
    f.len() >= 17 && f[2].parse::<f64>().is_err()
}

/// The class of a KITTI type name.
pub fn class_of_type(name: &str) -> Option<Class> {
    match name.to_ascii_lowercase().as_str() {
        "car" | "van" | "truck" | "tram" => Some(Class::Car),
        "cyclist" => Some(Class::Bike),
        "pedestrian" | "person_sitting" | "person" => Some(Class::Pedestrian),
        _ => None,
    }
}

/// One line of a KITTI file.
struct KittiRow {
    line: usize,
    /// 1-based.
    frame: usize,
    id: i64,
    kind: String,
    occluded: bool,
    bbox: BBox,
    conf: f64,
}

/// Parses the lines; `negative_ids` allows id −1 (ground truth's `DontCare`). Errors name the
/// file, the line and the field; a second box of an id (other than −1) in a frame is refused.
fn parse_rows(path: &Path, text: &str, negative_ids: bool) -> Result<Vec<KittiRow>> {
    let mut rows = Vec::new();
    let mut seen = std::collections::HashMap::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let l = raw.trim_start_matches('\u{feff}').trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let err = |message: String| Error::Parse {
            path: path.to_path_buf(),
            line,
            message,
        };
        let f: Vec<&str> = l.split_whitespace().collect();
        if f.len() != 17 && f.len() != 18 {
            return Err(err(format!(
                "expected 17 or 18 fields (KITTI tracking: frame id type … score), found {}",
                f.len()
            )));
        }
        let num = |k: usize, name: &str| -> Result<f64> {
            f[k].parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    err(format!(
                        "field {} ({name}): '{}' is not a number",
                        k + 1,
                        f[k]
                    ))
                })
        };
        let frame = num(0, "frame")?;
        let id = num(1, "id")?;
        if frame < 0.0 || frame.fract() != 0.0 || frame >= f64::from(u32::MAX) {
            return Err(err(format!(
                "field 1 (frame): '{}' is not a whole number ≥ 0",
                f[0]
            )));
        }
        let min_id = if negative_ids { -1.0 } else { 0.0 };
        if id < min_id || id.fract() != 0.0 || id > f64::from(u32::MAX) {
            return Err(err(format!(
                "field 2 (id): '{}' is not a whole number ≥ {min_id}",
                f[1]
            )));
        }
        let occluded = num(4, "occluded")?;
        let (left, top, right, bottom) = (
            num(6, "left")?,
            num(7, "top")?,
            num(8, "right")?,
            num(9, "bottom")?,
        );
        if right <= left || bottom <= top {
            return Err(err(
                "fields 7–10 (left top right bottom): an empty box".into()
            ));
        }
        let conf = if f.len() == 18 {
            num(17, "score")?
        } else {
            1.0
        };
        let (frame, id) = (frame as usize + 1, id as i64);
        if id >= 0 {
            if let Some(first) = seen.insert((frame, id), line) {
                return Err(err(format!(
                    "id {id} already has a box in frame {} (line {first})",
                    frame - 1
                )));
            }
        }
        rows.push(KittiRow {
            line,
            frame,
            id,
            kind: f[2].to_string(),
            occluded: occluded > 0.0,
            bbox: BBox::new(left, top, right - left, bottom - top),
            conf,
        });
    }
    Ok(rows)
}

/// Parses KITTI tracking results; errors name the file, the line and the field.
pub fn parse_predictions(path: &Path, text: &str) -> Result<Predictions> {
    let detections = parse_rows(path, text, false)?
        .into_iter()
        .map(|r| Detection {
            frame: r.frame,
            id: r.id as u32,
            bbox: r.bbox,
            class: class_of_type(&r.kind),
            conf: r.conf,
        })
        .collect();
    let mut p = Predictions {
        detections,
        clip: None,
    };
    p.sort();
    Ok(p)
}

/// The lines of one id: its class and the line that first gave it, its boxes.
type Track = (Option<(Class, usize)>, Vec<GtBox>);

/// Reads KITTI tracking labels as ground truth (see the module's notes).
pub fn read_ground_truth(path: &Path) -> Result<GroundTruth> {
    let text = crate::files::read_text(path)?;
    parse_ground_truth(path, &text)
}

/// [`read_ground_truth`] on text already read; `path` names it in errors.
pub fn parse_ground_truth(path: &Path, text: &str) -> Result<GroundTruth> {
    let rows = parse_rows(path, text, true)?;
    let mut next_id = rows.iter().map(|r| r.id).max().unwrap_or(0).max(0) as u32 + 1;
    let mut by_id: std::collections::BTreeMap<u32, Track> = Default::default();
    for r in &rows {
        let id = if r.id < 0 {
            next_id += 1;
            next_id - 1
        } else {
            r.id as u32
        };
        let class = class_of_type(&r.kind);
        let entry = by_id.entry(id).or_default();
        match (class, entry.0) {
            (Some(c), Some((was, line))) if c != was => {
                return Err(Error::Parse {
                    path: path.to_path_buf(),
                    line: r.line,
                    message: format!(
                        "field 3 (type): id {id} changes class to {} (it was {} on line {line})",
                        c.name(),
                        was.name()
                    ),
                })
            }
            (Some(c), None) => entry.0 = Some((c, r.line)),
            _ => {}
        }
        entry.1.push(GtBox {
            consider: class.is_some(),
            occluded: r.occluded,
            ..GtBox::keyframe(r.frame, r.bbox)
        });
    }
    let objects = by_id
        .into_iter()
        .map(|(id, (class, mut boxes))| {
            let label = match class {
                Some((c, _)) => Label::from(c),
                None => {
                    // An ignore object: its boxes are its own regions.
                    for b in &mut boxes {
                        b.consider = true;
                    }
                    Label::Ignore
                }
            };
            let mut o = GtObject::new(id, label);
            o.boxes = boxes;
            o
        })
        .collect();
    GroundTruth {
        objects,
        ..Default::default()
    }
    .normalized_from(path)
}

/// KITTI's type name of a box of `o`: its class's, `DontCare` for ignore boxes.
fn type_of(o: &GtObject, b: &GtBox) -> &'static str {
    match o.label.class().filter(|_| b.consider) {
        Some(Class::Car) => "Car",
        Some(Class::Bike) => "Cyclist",
        Some(Class::Pedestrian) => "Pedestrian",
        None => "DontCare",
    }
}

/// Ground truth as KITTI tracking labels (17 fields), sorted by frame then id.
pub fn to_string(gt: &GroundTruth) -> String {
    use std::fmt::Write as _;
    let num = super::mot::num;
    let mut s = String::new();
    for (o, b) in super::mot::sorted_boxes(gt) {
        let _ = writeln!(
            s,
            "{} {} {} 0 {} -10 {} {} {} {} -1 -1 -1 -1000 -1000 -1000 -10",
            b.frame.saturating_sub(1),
            o.id,
            type_of(o, b),
            u8::from(b.occluded),
            num(b.bbox.x),
            num(b.bbox.y),
            num(b.bbox.x + b.bbox.w),
            num(b.bbox.y + b.bbox.h)
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ground_truth_reads_dontcare_as_ignore_and_names_bad_lines() {
        let p = Path::new("label_02.txt");
        let text = "0 1 Car 0 0 -10 1 2 11 22 -1 -1 -1 -1000 -1000 -1000 -10\n\
                    1 1 DontCare 0 1 -10 2 2 12 22 -1 -1 -1 -1000 -1000 -1000 -10\n\
                    1 -1 DontCare 0 0 -10 50 50 60 60 -1 -1 -1 -1000 -1000 -1000 -10\n\
                    1 -1 DontCare 0 0 -10 70 50 80 60 -1 -1 -1 -1000 -1000 -1000 -10\n";
        let gt = parse_ground_truth(p, text).unwrap();
        assert_eq!(gt.objects.len(), 3);
        let car = &gt.objects[0];
        assert_eq!((car.id, car.label), (1, Label::Car));
        assert!(car.boxes[0].consider && !car.boxes[1].consider && car.boxes[1].occluded);
        assert_eq!(car.boxes[1].frame, 2);
        assert!(gt.objects[1..].iter().all(|o| o.label == Label::Ignore));
        assert_eq!(parse_ground_truth(p, &to_string(&gt)).unwrap(), gt);
        let bad = text.replace("0 1 Car", "0 1 Pedestrian");
        let bad = format!("{bad}2 1 Car 0 0 -10 1 2 11 22 -1 -1 -1 -1000 -1000 -1000 -10\n");
        let e = parse_ground_truth(p, &bad).unwrap_err();
        assert!(matches!(e, Error::Parse { line: 5, .. }), "{e}");
        assert!(e.to_string().contains("changes class"), "{e}");
    }
}
