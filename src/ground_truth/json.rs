//! The project's ground-truth file: versioned JSON, one file per clip.
//!
//! ```json
//! {
//!   "format": "trafficscope-ground-truth",
//!   "version": 1,
//!   "clip": { "file_name": "highway.mp4", "frame_count": 700, "width": 320, "height": 240 },
//!   "annotated": { "first": 470, "last": 700 },
//!   "provenance": "free text: where the labels come from",
//!   "objects": [
//!     { "id": 1, "class": "car",
//!       "boxes": [ { "frame": 470, "x": 10, "y": 20, "w": 30, "h": 25, "kind": "keyframe" },
//!                  { "frame": 471, "x": 11, "y": 21, "w": 30, "h": 25, "kind": "interpolated" } ] }
//!   ]
//! }
//! ```
//!
//! `class` is `car`, `bike`, `pedestrian` or `ignore`. Optional per box: `consider` (default
//! true; false makes the box an ignore region), `occluded` (default false), `visibility`,
//! `estimate` (default false; true: placed by the pipeline or by following and not checked by a
//! person since, so that a correction of the object moves it too).
//! Optional per object: `mot_class` (the MOTChallenge class id it was imported with) and
//! `draft` (true: promoted from the pipeline's results and not yet checked by a person).
//! `annotated` (optional) is the range of labelled frames. Frames are 1-based. A file of
//! another format, or of a newer or unknown version, is refused.

use super::model::{BoxKind, ClipInfo, FrameRange, GroundTruth, GtBox, GtObject, Label};
use crate::geometry::BBox;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The `"format"` value of the project's ground-truth files.
pub const FORMAT: &str = "trafficscope-ground-truth";
/// The newest version this build reads and the one it writes.
pub const VERSION: u64 = 1;

fn yes() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

fn is_false(b: &bool) -> bool {
    !*b
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BoxRepr {
    frame: usize,
    x: f64,
    y: f64,
    w: f64,
    h: f64,
    #[serde(default)]
    kind: BoxKind,
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    consider: bool,
    #[serde(default, skip_serializing_if = "is_false")]
    occluded: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    visibility: Option<f64>,
    #[serde(default, skip_serializing_if = "is_false")]
    estimate: bool,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectRepr {
    id: u32,
    class: Label,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mot_class: Option<u32>,
    #[serde(default, skip_serializing_if = "is_false")]
    draft: bool,
    boxes: Vec<BoxRepr>,
}

/// An object checked while it is parsed, so that an error carries the object's line.
#[derive(Deserialize)]
#[serde(try_from = "ObjectRepr")]
struct CheckedObject(GtObject);

impl TryFrom<ObjectRepr> for CheckedObject {
    type Error = String;

    fn try_from(r: ObjectRepr) -> std::result::Result<Self, String> {
        let mut boxes: Vec<GtBox> = r
            .boxes
            .into_iter()
            .map(|b| GtBox {
                frame: b.frame,
                bbox: BBox::new(b.x, b.y, b.w, b.h),
                kind: b.kind,
                consider: b.consider,
                occluded: b.occluded,
                visibility: b.visibility,
                estimate: b.estimate,
            })
            .collect();
        for b in &boxes {
            super::model::check_box(r.id, b, None)?;
        }
        boxes.sort_by_key(|b| b.frame);
        if let Some(w) = boxes.windows(2).find(|w| w[0].frame == w[1].frame) {
            return Err(format!(
                "object {} has two boxes in frame {}",
                r.id, w[0].frame
            ));
        }
        Ok(CheckedObject(GtObject {
            id: r.id,
            label: r.class,
            mot_class: r.mot_class,
            draft: r.draft,
            boxes,
        }))
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileIn {
    #[allow(dead_code)]
    format: String,
    #[allow(dead_code)]
    version: u64,
    clip: ClipInfo,
    #[serde(default)]
    annotated: Option<FrameRange>,
    #[serde(default)]
    provenance: Option<String>,
    objects: Vec<CheckedObject>,
}

/// serde_json's message without its " at line L column C" tail, and that position, with the
/// field the position is in (the last `"key":` before it) when the message does not name one.
fn json_error(path: &Path, text: &str, e: &serde_json::Error) -> Error {
    let full = e.to_string();
    let msg = match full.rfind(" at line ") {
        Some(i) => &full[..i],
        None => &full,
    };
    // serde names fields in backquotes; our own checks name the object and frame.
    let field = if msg.contains('`') || msg.starts_with("object ") {
        None
    } else {
        field_at(text, e.line(), e.column())
    };
    Error::Parse {
        path: path.to_path_buf(),
        line: e.line(),
        message: match field {
            Some(f) => format!("column {}: field \"{f}\": {msg}", e.column()),
            None => format!("column {}: {msg}", e.column()),
        },
    }
}

/// The key of the last `"key":` that starts before 1-based `line`, `column`.
fn field_at(text: &str, line: usize, column: usize) -> Option<String> {
    let start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    let mut end = (start + column).min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let mut rest = before;
    while let Some(colon) = rest.rfind(':') {
        let head = rest[..colon].trim_end();
        if let Some(h) = head.strip_suffix('"') {
            if let Some(q) = h.rfind('"') {
                let key = &h[q + 1..];
                if !key.is_empty() && key.len() < 64 && !key.contains(['{', '}', ',', ':']) {
                    return Some(key.to_string());
                }
            }
        }
        rest = &rest[..colon];
    }
    None
}

/// Reads a ground-truth JSON file.
pub fn read(path: &Path) -> Result<GroundTruth> {
    let text = crate::files::read_text(path)?;
    parse(path, &text)
}

/// Parses ground-truth JSON; `path` names it in errors.
pub fn parse(path: &Path, text: &str) -> Result<GroundTruth> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| json_error(path, text, &e))?;
    let err = |message: String| Error::Parse {
        path: path.to_path_buf(),
        line: 0,
        message,
    };
    let Some(obj) = value.as_object() else {
        return Err(err(
            "not a Trafficscope ground-truth file: the top level is not a JSON object".into(),
        ));
    };
    match obj.get("format") {
        Some(serde_json::Value::String(f)) if f == FORMAT => {}
        Some(f) => return Err(err(format!("field \"format\": {f} is not \"{FORMAT}\"; not a Trafficscope ground-truth file"))),
        None => return Err(err(format!("no \"format\" field: not a Trafficscope ground-truth file (expected \"format\": \"{FORMAT}\")"))),
    }
    match obj.get("version") {
        Some(v) => match v.as_u64() {
            Some(n) if n == VERSION => {}
            Some(n) if n > VERSION => {
                return Err(err(format!(
                    "field \"version\": version {n} is newer than this build of Trafficscope reads (up to {VERSION}); update Trafficscope to open it"
                )))
            }
            _ => return Err(err(format!("field \"version\": unknown version {v} (this build reads version {VERSION})"))),
        },
        None => return Err(err("no \"version\" field".into())),
    }
    let file: FileIn = serde_json::from_str(text).map_err(|e| json_error(path, text, &e))?;
    let mut gt = GroundTruth {
        clip: Some(file.clip),
        annotated: file.annotated,
        provenance: file.provenance,
        objects: file.objects.into_iter().map(|o| o.0).collect(),
    };
    gt.normalize().map_err(|e| err(e.to_string()))?;
    if let (Some(a), Some(c)) = (gt.annotated, gt.clip.as_ref()) {
        if a.first == 0 || a.first > a.last || a.last > c.frame_count {
            return Err(err(format!(
                "field \"annotated\": {}..{} is not a range of frames of the clip (1..{})",
                a.first, a.last, c.frame_count
            )));
        }
    }
    Ok(gt)
}

/// The JSON text of `gt` (pretty, one box per line). The clip must be known.
pub fn to_string(gt: &GroundTruth) -> Result<String> {
    let clip = gt.clip.as_ref().ok_or_else(|| {
        Error::Invalid(
            "the project's JSON names its clip, but this ground truth has none: give the clip (--clip VIDEO, or --clip-name, --clip-frames and --clip-size)".into(),
        )
    })?;
    let objects = gt
        .objects
        .iter()
        .map(|o| ObjectRepr {
            id: o.id,
            class: o.label,
            mot_class: o.mot_class,
            draft: o.draft,
            boxes: o
                .boxes
                .iter()
                .map(|b| BoxRepr {
                    frame: b.frame,
                    x: b.bbox.x,
                    y: b.bbox.y,
                    w: b.bbox.w,
                    h: b.bbox.h,
                    kind: b.kind,
                    consider: b.consider,
                    occluded: b.occluded,
                    visibility: b.visibility,
                    estimate: b.estimate,
                })
                .collect(),
        })
        .collect();
    // Pretty at the top, one object header and one box per line: easy to read and to diff.
    fn js<T: Serialize + ?Sized>(v: &T) -> String {
        // Plain data: serialising cannot fail.
        serde_json::to_string(v).unwrap_or_else(|_| "null".into())
    }
    let mut s = String::new();
    s.push_str("{\n");
    s.push_str(&format!("  \"format\": {},\n", js(&FORMAT)));
    s.push_str(&format!("  \"version\": {VERSION},\n"));
    s.push_str(&format!("  \"clip\": {},\n", js(clip)));
    if let Some(a) = &gt.annotated {
        s.push_str(&format!("  \"annotated\": {},\n", js(a)));
    }
    if let Some(p) = &gt.provenance {
        s.push_str(&format!("  \"provenance\": {},\n", js(p)));
    }
    s.push_str("  \"objects\": [");
    let objects: Vec<ObjectRepr> = objects;
    for (i, o) in objects.iter().enumerate() {
        s.push_str(if i == 0 { "\n" } else { ",\n" });
        s.push_str(&format!(
            "    {{\"id\": {}, \"class\": {}",
            o.id,
            js(&o.class)
        ));
        if let Some(m) = o.mot_class {
            s.push_str(&format!(", \"mot_class\": {m}"));
        }
        if o.draft {
            s.push_str(", \"draft\": true");
        }
        s.push_str(", \"boxes\": [");
        for (k, b) in o.boxes.iter().enumerate() {
            s.push_str(if k == 0 { "\n" } else { ",\n" });
            s.push_str("      ");
            s.push_str(&js(b));
        }
        s.push_str(if o.boxes.is_empty() { "]}" } else { "\n    ]}" });
    }
    s.push_str(if objects.is_empty() {
        "]\n}\n"
    } else {
        "\n  ]\n}\n"
    });
    Ok(s)
}

/// Writes `gt` to `path` atomically.
pub fn write(path: &Path, gt: &GroundTruth) -> Result<()> {
    crate::analysis::output::write_atomic(path, to_string(gt)?.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> GroundTruth {
        let mut o = GtObject::new(3, Label::Pedestrian);
        o.boxes
            .push(GtBox::keyframe(2, BBox::new(1.5, 2.0, 10.0, 20.0)));
        o.boxes.push(GtBox {
            kind: BoxKind::Interpolated,
            consider: false,
            ..GtBox::keyframe(3, BBox::new(2.5, 2.0, 10.0, 20.0))
        });
        GroundTruth {
            clip: Some(ClipInfo {
                file_name: "a.mp4".into(),
                frame_count: 10,
                width: 64,
                height: 48,
            }),
            annotated: Some(FrameRange { first: 1, last: 10 }),
            provenance: Some("hand".into()),
            objects: vec![o],
        }
    }

    #[test]
    fn round_trip() {
        let gt = sample();
        let text = to_string(&gt).unwrap();
        assert!(
            text.contains("\"format\": \"trafficscope-ground-truth\""),
            "{text}"
        );
        let back = parse(Path::new("t.json"), &text).unwrap();
        assert_eq!(back, gt);
    }

    #[test]
    fn newer_and_unknown_versions_are_refused() {
        let text = to_string(&sample()).unwrap();
        let newer = text.replace("\"version\": 1", "\"version\": 2");
        let e = parse(Path::new("t.json"), &newer).unwrap_err().to_string();
        assert!(e.contains("version 2 is newer"), "{e}");
        let odd = text.replace("\"version\": 1", "\"version\": \"one\"");
        let e = parse(Path::new("t.json"), &odd).unwrap_err().to_string();
        assert!(e.contains("unknown version"), "{e}");
        let other = text.replace("trafficscope-ground-truth", "something-else");
        let e = parse(Path::new("t.json"), &other).unwrap_err().to_string();
        assert!(e.contains("not a Trafficscope ground-truth file"), "{e}");
    }

    #[test]
    fn bad_field_names_line_and_field() {
        let text = to_string(&sample())
            .unwrap()
            .replace("\"w\":10.0", "\"w\":-10.0");
        let e = parse(Path::new("t.json"), &text).unwrap_err();
        let Error::Parse { line, message, .. } = &e else {
            panic!("{e}")
        };
        assert!(*line > 5, "{e}");
        assert!(
            message.contains("negative width") && message.contains("object 3"),
            "{e}"
        );
        let text = to_string(&sample())
            .unwrap()
            .replace("\"class\": \"pedestrian\"", "\"class\": \"truck\"");
        let e = parse(Path::new("t.json"), &text).unwrap_err().to_string();
        assert!(e.contains("truck") && e.contains("t.json:"), "{e}");
        let text = to_string(&sample())
            .unwrap()
            .replace("\"frame_count\":10", "\"frame_count\":2");
        let e = parse(Path::new("t.json"), &text).unwrap_err().to_string();
        assert!(e.contains("beyond the clip"), "{e}");
        let text = to_string(&sample())
            .unwrap()
            .replace("\"h\":20.0", "\"h\":\"tall\"");
        let e = parse(Path::new("t.json"), &text).unwrap_err().to_string();
        assert!(
            e.contains("t.json:") && e.contains("field \"h\"") && e.contains("tall"),
            "{e}"
        );
    }
}
