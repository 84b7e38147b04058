//! MOTChallenge text files: ground truth (MOT16/17, MOT15) and tracker results.
//!
//! One box per line, comma-separated (whitespace also accepted), frames and ids 1-based:
//! - MOT16/17 ground truth, 9 columns: `frame,id,left,top,width,height,consider,class,visibility`.
//!   Class ids 1 pedestrian, 3 car, 4 bicycle and 5 motorbike (both → bike) are objects; every
//!   other class (2 person on vehicle, 6 non-MOT vehicle, 7 static person, 8 distractor, …) and
//!   every box with `consider = 0` is an ignore region.
//! - MOT15 ground truth, 10 columns: `frame,id,left,top,width,height,conf,x,y,z`; columns 8–10
//!   are world coordinates, so the class comes from an option; `conf = 0` marks an ignore box.
//! - Results, 10 columns: `frame,id,left,top,width,height,conf,-1,-1,-1` as `track` writes
//!   them (the classes in `classes.csv` beside them); files with a MOT16 class id in column 8
//!   (what `track` wrote before) are read too.

use super::model::{GroundTruth, GtBox, GtObject, Label};
use crate::class::Class;
use crate::geometry::BBox;
use crate::{Error, Result};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

pub use super::model::{Detection, Predictions};

const MOT16_FIELDS: [&str; 9] = [
    "frame",
    "id",
    "left",
    "top",
    "width",
    "height",
    "consider",
    "class",
    "visibility",
];
const TEN_FIELDS_GT: [&str; 10] = [
    "frame", "id", "left", "top", "width", "height", "conf", "x", "y", "z",
];
pub(crate) const TEN_FIELDS_RES: [&str; 10] = [
    "frame", "id", "left", "top", "width", "height", "conf", "class", "-1", "-1",
];

/// One parsed line: its 1-based line number and its numbers.
pub(crate) struct Row {
    pub(crate) line: usize,
    pub(crate) v: Vec<f64>,
}

fn split_fields(line: &str) -> Vec<&str> {
    if line.contains(',') {
        line.split(',').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}

fn data_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_start_matches('\u{feff}').trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
}

/// The layout of a MOT text file from its first line's column count (see [`super::detect_format`]).
pub(crate) fn detect_columns(path: &Path, text: &str) -> Result<super::model::Format> {
    match data_lines(text).next() {
        None => Ok(super::model::Format::MotResults),
        Some((line, l)) => match split_fields(l).len() {
            9 => Ok(super::model::Format::Mot16),
            10 => Ok(super::model::Format::MotResults),
            n => Err(Error::Parse {
                path: path.to_path_buf(),
                line,
                message: format!(
                    "not a ground-truth file: expected JSON, CVAT XML or MOTChallenge text with 9 columns (MOT16/17 ground truth) or 10 (MOT15 ground truth, results); this line has {n}"
                ),
            }),
        },
    }
}

pub(crate) fn parse_rows(path: &Path, text: &str, names: &[&str]) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    for (line, l) in data_lines(text) {
        let err = |message: String| Error::Parse {
            path: path.to_path_buf(),
            line,
            message,
        };
        let fields = split_fields(l);
        if fields.len() != names.len() {
            return Err(err(format!(
                "expected {} columns ({}), found {}",
                names.len(),
                names.join(","),
                fields.len()
            )));
        }
        let mut v = Vec::with_capacity(fields.len());
        for (k, f) in fields.iter().enumerate() {
            let x: f64 = f.parse().map_err(|_| {
                err(format!(
                    "column {} ({}): '{f}' is not a number",
                    k + 1,
                    names[k]
                ))
            })?;
            if !x.is_finite() {
                return Err(err(format!(
                    "column {} ({}): '{f}' is not a finite number",
                    k + 1,
                    names[k]
                )));
            }
            v.push(x);
        }
        let whole = |k: usize, min: f64| -> Result<()> {
            if v[k].fract() != 0.0 || v[k] < min || v[k] > f64::from(u32::MAX) {
                return Err(err(format!(
                    "column {} ({}): '{}' is not a whole number ≥ {min}",
                    k + 1,
                    names[k],
                    fields[k]
                )));
            }
            Ok(())
        };
        whole(0, 1.0)?;
        whole(1, 0.0)?;
        if v[4] < 0.0 || v[5] < 0.0 {
            let k = if v[4] < 0.0 { 4 } else { 5 };
            return Err(err(format!(
                "column {} ({}): '{}' is negative",
                k + 1,
                names[k],
                fields[k]
            )));
        }
        rows.push(Row { line, v });
    }
    Ok(rows)
}

pub(crate) fn bbox_of(r: &Row) -> BBox {
    BBox::new(r.v[2], r.v[3], r.v[4], r.v[5])
}

/// Refuses a box of zero width or height.
pub(crate) fn check_not_empty(path: &Path, rows: &[Row], names: &[&str]) -> Result<()> {
    if let Some(r) = rows.iter().find(|r| r.v[4] == 0.0 || r.v[5] == 0.0) {
        let k = if r.v[4] == 0.0 { 4 } else { 5 };
        return Err(Error::Parse {
            path: path.to_path_buf(),
            line: r.line,
            message: format!(
                "column {} ({}): the box has zero {} (an empty box)",
                k + 1,
                names[k],
                names[k]
            ),
        });
    }
    Ok(())
}

/// Refuses a second box of the same id in the same frame.
pub(crate) fn check_unique(path: &Path, rows: &[Row]) -> Result<()> {
    let mut seen: HashMap<(u64, u64), usize> = HashMap::new();
    for r in rows {
        if let Some(first) = seen.insert((r.v[0] as u64, r.v[1] as u64), r.line) {
            return Err(Error::Parse {
                path: path.to_path_buf(),
                line: r.line,
                message: format!(
                    "id {} already has a box in frame {} (line {first})",
                    r.v[1], r.v[0]
                ),
            });
        }
    }
    Ok(())
}

/// Reads MOTChallenge ground truth: 9 columns (MOT16/17), or 10 columns — MOT15 when `class`
/// is given (every object gets it), else a results file whose column 8 holds MOT class ids.
pub fn read_ground_truth(path: &Path, class: Option<Class>) -> Result<GroundTruth> {
    let text = crate::files::read_text(path)?;
    parse_ground_truth(path, &text, class)
}

/// [`read_ground_truth`] on text already read; `path` names it in errors.
pub fn parse_ground_truth(path: &Path, text: &str, class: Option<Class>) -> Result<GroundTruth> {
    let format = detect_columns(path, text)?;
    let names: &[&str] = if format == super::model::Format::Mot16 {
        &MOT16_FIELDS
    } else if class.is_some() {
        &TEN_FIELDS_GT
    } else {
        &TEN_FIELDS_RES
    };
    let rows = parse_rows(path, text, names)?;
    check_not_empty(path, &rows, names)?;
    check_unique(path, &rows)?;
    // (label, mot_class, consider, visibility) of each row.
    let mut labelled = Vec::with_capacity(rows.len());
    for r in &rows {
        let err = |message: String| Error::Parse {
            path: path.to_path_buf(),
            line: r.line,
            message,
        };
        if format == super::model::Format::Mot16 {
            let c = r.v[7];
            if c.fract() != 0.0 {
                return Err(err(format!(
                    "column 8 (class): '{c}' is not a whole number"
                )));
            }
            let (label, mot_class) = match Class::from_mot_id(c as i64) {
                Some(k) if k.mot_id() as f64 == c => (Label::from(k), None),
                Some(k) => (Label::from(k), Some(c as u32)),
                None if c >= 0.0 => (Label::Ignore, Some(c as u32)),
                None => {
                    return Err(err(format!(
                        "column 8 (class): '{c}' is not a MOT class id"
                    )))
                }
            };
            labelled.push((label, mot_class, r.v[6] != 0.0, Some(r.v[8])));
        } else if let Some(k) = class {
            labelled.push((Label::from(k), None, r.v[6] != 0.0, None));
        } else {
            let c = r.v[7];
            match Class::from_mot_id(c as i64).filter(|_| c.fract() == 0.0) {
                Some(k) => labelled.push((Label::from(k), (k.mot_id() as f64 != c).then_some(c as u32), true, None)),
                None => {
                    return Err(err(format!(
                        "10-column ground truth (MOT15 layout) has no class column and there is no {} beside it (the classes of a results file such as tracks.txt): give the class of its objects with --class car|bike|pedestrian",
                        super::classes::expected_sidecar(path)
                            .file_name()
                            .map(|n| n.to_string_lossy().into_owned())
                            .unwrap_or_default()
                    )))
                }
            }
        }
    }
    let mut objects: Vec<GtObject> = Vec::new();
    let mut index: HashMap<u32, (usize, usize)> = HashMap::new(); // id -> (object, first line)
    for (r, (label, mot_class, consider, visibility)) in rows.iter().zip(labelled) {
        let id = r.v[1] as u32;
        let (oi, first_line) = *index.entry(id).or_insert_with(|| {
            objects.push(GtObject {
                id,
                label,
                mot_class,
                draft: false,
                boxes: Vec::new(),
            });
            (objects.len() - 1, r.line)
        });
        let o = &mut objects[oi];
        if o.label != label || o.mot_class != mot_class {
            return Err(Error::Parse {
                path: path.to_path_buf(),
                line: r.line,
                message: format!(
                    "column 8 (class): object {id} changes class (it was {} on line {first_line})",
                    o.label.name()
                ),
            });
        }
        o.boxes.push(GtBox {
            consider,
            visibility,
            ..GtBox::keyframe(r.v[0] as usize, bbox_of(r))
        });
    }
    GroundTruth {
        objects,
        ..Default::default()
    }
    .normalized_from(path)
}

/// Reads MOTChallenge results (10 columns; column 8 a MOT16 class id as files before the
/// benchmark layout had it, or −1). Lines without a class there take it from the sidecar
/// `classes.csv` ([`super::classes`]) when there is one.
pub fn read_predictions(path: &Path) -> Result<Predictions> {
    let text = crate::files::read_text(path)?;
    let mut p = parse_predictions(path, &text)?;
    if p.detections.iter().any(|d| d.class.is_none()) {
        if let Some(side) = super::classes::sidecar_of(path) {
            super::classes::apply(&mut p, &super::classes::read(&side)?);
        }
    }
    Ok(p)
}

/// [`read_predictions`] on text already read; `path` names it in errors.
pub fn parse_predictions(path: &Path, text: &str) -> Result<Predictions> {
    let rows = parse_rows(path, text, &TEN_FIELDS_RES)?;
    check_unique(path, &rows)?;
    let detections = rows
        .iter()
        .map(|r| Detection {
            frame: r.v[0] as usize,
            id: r.v[1] as u32,
            bbox: bbox_of(r),
            class: if r.v[7].fract() == 0.0 {
                Class::from_mot_id(r.v[7] as i64)
            } else {
                None
            },
            conf: r.v[6],
        })
        .collect();
    let mut p = Predictions {
        detections,
        clip: None,
    };
    p.sort();
    Ok(p)
}

/// A number as MOT files write it: shortest text that reads back to the same value.
pub(crate) fn num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else {
        format!("{v}")
    }
}

/// The MOT16 class id of an object.
fn mot_class_of(o: &GtObject) -> u32 {
    o.mot_class.unwrap_or(match o.label.class() {
        Some(c) => c.mot_id(),
        None => 8, // distractor
    })
}

/// All boxes sorted by frame, then id.
pub(crate) fn sorted_boxes(gt: &GroundTruth) -> Vec<(&GtObject, &GtBox)> {
    let mut all: Vec<(&GtObject, &GtBox)> = gt
        .objects
        .iter()
        .flat_map(|o| o.boxes.iter().map(move |b| (o, b)))
        .collect();
    all.sort_by_key(|(o, b)| (b.frame, o.id));
    all
}

/// MOT16/17 ground truth (9 columns), sorted by frame then id. Ignore objects without a MOT
/// class are written as class 8 (distractor); a missing visibility as 1.
pub fn to_mot16(gt: &GroundTruth) -> String {
    let mut s = String::new();
    for (o, b) in sorted_boxes(gt) {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{}",
            b.frame,
            o.id,
            num(b.bbox.x),
            num(b.bbox.y),
            num(b.bbox.w),
            num(b.bbox.h),
            u8::from(b.consider && o.label != Label::Ignore),
            mot_class_of(o),
            num(b.visibility.unwrap_or(1.0))
        );
    }
    s
}

/// MOT15 ground truth (10 columns, no class; world coordinates -1). Ignore boxes get conf 0.
pub fn to_mot15(gt: &GroundTruth) -> String {
    let mut s = String::new();
    for (o, b) in sorted_boxes(gt) {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},-1,-1,-1",
            b.frame,
            o.id,
            num(b.bbox.x),
            num(b.bbox.y),
            num(b.bbox.w),
            num(b.bbox.h),
            u8::from(!o.is_ignore(b))
        );
    }
    s
}

/// Results layout, as `track` writes `tracks.txt`: every considered box of every non-ignore
/// object, `frame,id,left,top,width,height,1,-1,-1,-1` (the classes go in `classes.csv`:
/// [`super::tracks::class_runs`]).
pub fn to_results(gt: &GroundTruth) -> String {
    let mut s = String::new();
    for (o, b) in sorted_boxes(gt) {
        if o.is_ignore(b) {
            continue;
        }
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},1,-1,-1,-1",
            b.frame,
            o.id,
            num(b.bbox.x),
            num(b.bbox.y),
            num(b.bbox.w),
            num(b.bbox.h),
        );
    }
    s
}
