//! KITTI tracking results as predictions: one box per line, space-separated,
//! `frame id type truncated occluded alpha left top right bottom h w l x y z rotation_y [score]`,
//! frames 0-based (read as frame + 1). Types `Car`, `Van`, `Truck`, `Tram` → car; `Cyclist` →
//! bike; `Pedestrian`, `Person_sitting`, `Person` → pedestrian; others (`DontCare`, `Misc`) are
//! kept without a class.

use super::model::{Detection, Predictions};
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

/// Parses KITTI tracking results; errors name the file, the line and the field.
pub fn parse_predictions(path: &Path, text: &str) -> Result<Predictions> {
    let mut detections = Vec::new();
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
        if id < 0.0 || id.fract() != 0.0 || id > f64::from(u32::MAX) {
            return Err(err(format!(
                "field 2 (id): '{}' is not a whole number ≥ 0",
                f[1]
            )));
        }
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
        let (frame, id) = (frame as usize + 1, id as u32);
        if let Some(first) = seen.insert((frame, id), line) {
            return Err(err(format!(
                "id {id} already has a box in frame {} (line {first})",
                frame - 1
            )));
        }
        detections.push(Detection {
            frame,
            id,
            bbox: BBox::new(left, top, right - left, bottom - top),
            class: class_of_type(f[2]),
            conf,
        });
    }
    let mut p = Predictions {
        detections,
        clip: None,
    };
    p.sort();
    Ok(p)
}
