//! COCO detection JSON (what CVAT, Datumaro, FiftyOne and most detectors export): boxes per
//! image, **without identities** — unless every annotation has CVAT's `attributes.track_id`,
//! as CVAT exports a video's tracks and as [`to_string`] writes them.
//!
//! `images[]` name the frames by `file_name`; `annotations[]` give `image_id`, `category_id`,
//! `bbox = [x, y, w, h]` (float pixels), `iscrowd` and, for a detector's output, `score`;
//! `categories[]` name the classes. Frame k is the k-th image of the clip: the images are put
//! in the order the clip's image folder is read in (the number in the file name, then the
//! name; [`crate::video::natural_key`]), or in the order of the clip's own file list when it is
//! given ([`read_for_files`]). Every box becomes an object of its own (COCO has no tracks), so
//! scores that need identities (MOTA's switches, IDF1, HOTA's association) are not meaningful
//! for it: `eval` reports detection precision, recall and F1 per frame ([`crate::eval`]'s
//! `detection`).
//!
//! Category names are read as classes (`car`, `truck`, `bus`, `van` → car; `bicycle`,
//! `motorcycle` → bike; `person`, `pedestrian` → pedestrian); `iscrowd = 1` boxes are ignore
//! regions; a category of no known class is an error that names it. With `track_id`s the
//! boxes of one track are one object (`attributes.occluded` and `attributes.keyframe` are kept
//! too); its `iscrowd` boxes are boxes not considered, and a track of category `ignore` is an
//! ignore object.
//!
//! Written ([`to_string`]): one image per frame of the clip (`file_name` given, or the frame
//! number `000001.jpg …`, which reads back in the same order), categories 1 `person`,
//! 2 `bicycle`, 3 `car` (COCO's ids) and 4 `ignore`, one annotation per box with `iscrowd` 1
//! for ignore boxes, `segmentation` [] and `attributes` {`track_id`, `occluded`, `keyframe`}.

use super::model::{ClipInfo, FrameRange, GroundTruth, GtBox, GtObject, Label};
use crate::files::read_text;
use crate::geometry::BBox;
use crate::{Error, Result};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::Path;

#[derive(Debug, Deserialize)]
struct CocoFile {
    images: Vec<CocoImage>,
    #[serde(default)]
    annotations: Vec<CocoAnnotation>,
    #[serde(default)]
    categories: Vec<CocoCategory>,
}

#[derive(Debug, Deserialize)]
struct CocoImage {
    id: u64,
    file_name: String,
    #[serde(default)]
    width: Option<u32>,
    #[serde(default)]
    height: Option<u32>,
}

#[derive(Debug, Deserialize)]
struct CocoAnnotation {
    #[serde(default)]
    id: Option<u64>,
    image_id: u64,
    category_id: u64,
    bbox: [f64; 4],
    #[serde(default)]
    iscrowd: u8,
    #[serde(default)]
    score: Option<f64>,
    #[serde(default)]
    attributes: Option<serde_json::Value>,
}

/// CVAT's attributes of an annotation: `track_id`, `occluded`, `keyframe`.
fn attribute<'a>(a: &'a CocoAnnotation, key: &str) -> Option<&'a serde_json::Value> {
    a.attributes.as_ref()?.get(key)
}

#[derive(Debug, Deserialize)]
struct CocoCategory {
    id: u64,
    name: String,
}

/// Whether a JSON text looks like a COCO file (an object with `images` and `annotations`).
pub fn looks_like(text: &str) -> bool {
    let head: String = text.chars().take(4096).collect();
    text.trim_start_matches('\u{feff}')
        .trim_start()
        .starts_with('{')
        && !head.contains("\"trafficscope-ground-truth\"")
        && text.contains("\"images\"")
        && text.contains("\"annotations\"")
}

/// The label of a COCO category name.
fn label_of(name: &str) -> Option<Label> {
    match name.trim().to_ascii_lowercase().as_str() {
        "truck" | "bus" | "van" | "automobile" => Some(Label::Car),
        other => Label::from_name(other),
    }
}

/// One box of a COCO file, with the detector's score when there is one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CocoBox {
    /// 1-based frame.
    pub frame: usize,
    pub label: Label,
    pub bbox: BBox,
    pub score: Option<f64>,
    /// CVAT's `attributes.track_id`, when the annotation has one.
    pub track: Option<u32>,
    /// The category's label (`label` is ignore for an `iscrowd` box of a class).
    pub category: Label,
    /// `attributes.occluded`.
    pub occluded: bool,
    /// `attributes.keyframe` false: a box interpolated between keyframes.
    pub interpolated: bool,
}

/// What a COCO file holds: its boxes and the frames it covers.
#[derive(Debug, Clone, PartialEq)]
pub struct CocoSet {
    pub boxes: Vec<CocoBox>,
    /// The frames of its images (1..=images).
    pub frames: usize,
    /// The image size, when every image states the same one.
    pub size: Option<(u32, u32)>,
}

/// Reads a COCO file, the frames in the natural order of the image names.
pub fn read_set(path: &Path) -> Result<CocoSet> {
    read_set_for(path, None)
}

/// Reads a COCO file; `files`, when given, is the clip's own list of image file names in frame
/// order (an image of the COCO file not in it is an error).
pub fn read_set_for(path: &Path, files: Option<&[String]>) -> Result<CocoSet> {
    let text = read_text(path)?;
    let parse_err = |message: String| Error::Parse {
        path: path.to_path_buf(),
        line: 1,
        message,
    };
    let coco: CocoFile =
        serde_json::from_str(text.trim_start_matches('\u{feff}')).map_err(|e| Error::Parse {
            path: path.to_path_buf(),
            line: e.line(),
            message: format!("not a COCO detection file: {e}"),
        })?;
    if coco.images.is_empty() {
        return Err(parse_err("the COCO file lists no images".into()));
    }
    // Frame of each image.
    let mut frame_of: HashMap<u64, usize> = HashMap::new();
    match files {
        Some(files) => {
            let index: HashMap<&str, usize> = files
                .iter()
                .enumerate()
                .map(|(i, f)| (f.as_str(), i + 1))
                .collect();
            for im in &coco.images {
                let name = base_name(&im.file_name);
                let f = index.get(name).copied().ok_or_else(|| {
                    parse_err(format!(
                        "image {:?} (id {}) is not a frame of the clip ({} images)",
                        im.file_name,
                        im.id,
                        files.len()
                    ))
                })?;
                frame_of.insert(im.id, f);
            }
        }
        None => {
            let mut order: Vec<&CocoImage> = coco.images.iter().collect();
            order.sort_by(|a, b| {
                let ka = crate::video::natural_key(base_name(&a.file_name));
                let kb = crate::video::natural_key(base_name(&b.file_name));
                ka.cmp(&kb)
            });
            for (i, im) in order.iter().enumerate() {
                if frame_of.insert(im.id, i + 1).is_some() {
                    return Err(parse_err(format!("image id {} is listed twice", im.id)));
                }
            }
        }
    }
    let categories: HashMap<u64, &str> = coco
        .categories
        .iter()
        .map(|c| (c.id, c.name.as_str()))
        .collect();
    let mut boxes = Vec::with_capacity(coco.annotations.len());
    for (n, a) in coco.annotations.iter().enumerate() {
        let what = || match a.id {
            Some(id) => format!("annotation id {id}"),
            None => format!("annotation {}", n + 1),
        };
        let frame = *frame_of.get(&a.image_id).ok_or_else(|| {
            parse_err(format!(
                "{}: image_id {} is not in images",
                what(),
                a.image_id
            ))
        })?;
        let name = categories.get(&a.category_id).copied().unwrap_or("");
        let (label, category) =
            labels_of(a, name).map_err(|m| parse_err(format!("{}: {m}", what())))?;
        let track = track_of(a).map_err(|m| parse_err(format!("{}: {m}", what())))?;
        let [x, y, w, h] = a.bbox;
        if ![x, y, w, h].iter().all(|v| v.is_finite()) || w <= 0.0 || h <= 0.0 {
            return Err(parse_err(format!(
                "{}: bbox {:?} is not a box (x, y, w, h with w, h > 0)",
                what(),
                a.bbox
            )));
        }
        boxes.push(CocoBox {
            frame,
            label,
            bbox: BBox::new(x, y, w, h),
            score: a.score,
            track,
            category,
            occluded: attribute(a, "occluded").and_then(|v| v.as_bool()) == Some(true),
            interpolated: attribute(a, "keyframe").and_then(|v| v.as_bool()) == Some(false),
        });
    }
    boxes.sort_by_key(|b| b.frame);
    let first = coco.images.first().and_then(|i| i.width.zip(i.height));
    let size = first.filter(|s| {
        coco.images
            .iter()
            .all(|i| i.width.zip(i.height) == Some(*s))
    });
    let frames = match files {
        Some(f) => f.len(),
        None => coco.images.len(),
    };
    Ok(CocoSet {
        boxes,
        frames,
        size,
    })
}

/// The label of an annotation (ignore when `iscrowd`) and that of its category (`name`).
fn labels_of(a: &CocoAnnotation, name: &str) -> std::result::Result<(Label, Label), String> {
    let category = match label_of(name) {
        Some(l) => l,
        None if a.iscrowd != 0 => Label::Ignore,
        None => {
            return Err(format!(
                "category {} {name:?} is not a class of the tool (car, bike, pedestrian; truck, bus, van read as car)",
                a.category_id
            ))
        }
    };
    let label = if a.iscrowd != 0 {
        Label::Ignore
    } else {
        category
    };
    Ok((label, category))
}

/// CVAT's `attributes.track_id` of an annotation, when it has one.
fn track_of(a: &CocoAnnotation) -> std::result::Result<Option<u32>, String> {
    match attribute(a, "track_id") {
        None => Ok(None),
        Some(v) => v
            .as_u64()
            .filter(|&t| t <= u64::from(u32::MAX))
            .map(|t| Some(t as u32))
            .ok_or_else(|| format!("attributes.track_id {v} is not a whole number ≥ 0")),
    }
}

fn base_name(name: &str) -> &str {
    name.rsplit(['/', '\\']).next().unwrap_or(name)
}

impl CocoSet {
    /// The objects of the boxes: one per `track_id` when every box has one, else one per box
    /// (ids 1, 2, … in frame order).
    pub fn objects(&self) -> Result<Vec<GtObject>> {
        if self.boxes.is_empty() || self.boxes.iter().any(|b| b.track.is_none()) {
            return Ok(self
                .boxes
                .iter()
                .enumerate()
                .map(|(i, b)| {
                    let mut o = GtObject::new(i as u32 + 1, b.label);
                    o.boxes.push(GtBox::keyframe(b.frame, b.bbox));
                    o
                })
                .collect());
        }
        let mut tracks: std::collections::BTreeMap<u32, GtObject> = Default::default();
        for b in &self.boxes {
            let id = b.track.unwrap_or(0);
            let o = tracks
                .entry(id)
                .or_insert_with(|| GtObject::new(id, b.category));
            if o.label != b.category {
                return Err(Error::Invalid(format!(
                    "COCO track_id {id} has boxes of two categories, {} and {} (frame {})",
                    o.label.name(),
                    b.category.name(),
                    b.frame
                )));
            }
            o.boxes.push(GtBox {
                consider: b.label != Label::Ignore || b.category == Label::Ignore,
                occluded: b.occluded,
                kind: if b.interpolated {
                    super::model::BoxKind::Interpolated
                } else {
                    super::model::BoxKind::Keyframe
                },
                ..GtBox::keyframe(b.frame, b.bbox)
            });
        }
        Ok(tracks.into_values().collect())
    }

    /// As ground truth: the [`CocoSet::objects`], every frame of the images annotated (a frame
    /// with no box has no object).
    pub fn to_ground_truth(&self, clip_name: Option<String>) -> Result<GroundTruth> {
        let objects = self.objects()?;
        let mut gt = GroundTruth {
            clip: match (clip_name, self.size) {
                (Some(file_name), Some((width, height))) => Some(ClipInfo {
                    file_name,
                    frame_count: self.frames,
                    width,
                    height,
                }),
                _ => None,
            },
            annotated: FrameRange::new(1, self.frames.max(1)).ok(),
            provenance: Some(if self.boxes.iter().all(|b| b.track.is_some()) {
                "COCO detection JSON (tracks by track_id)".into()
            } else {
                "COCO detection JSON (boxes without identities)".into()
            }),
            objects,
        };
        gt.normalize()?;
        Ok(gt)
    }
}

/// Reads a COCO file as ground truth (see [`CocoSet::to_ground_truth`]).
pub fn read(path: &Path) -> Result<GroundTruth> {
    in_file(path, read_set(path)?.to_ground_truth(None))
}

/// Reads a COCO file as ground truth for a clip whose image files are `files` (in frame order).
pub fn read_for_files(path: &Path, files: &[String]) -> Result<GroundTruth> {
    in_file(path, read_set_for(path, Some(files))?.to_ground_truth(None))
}

/// An error of the file's content, named by the file.
fn in_file<T>(path: &Path, r: Result<T>) -> Result<T> {
    r.map_err(|e| match e {
        Error::Invalid(message) => Error::Parse {
            path: path.to_path_buf(),
            line: 1,
            message,
        },
        e => e,
    })
}

/// The image file names of a COCO file in frame order (see [`read_set`]).
pub fn image_names(path: &Path) -> Result<Vec<String>> {
    let text = read_text(path)?;
    let coco: CocoFile =
        serde_json::from_str(text.trim_start_matches('\u{feff}')).map_err(|e| Error::Parse {
            path: path.to_path_buf(),
            line: e.line(),
            message: format!("not a COCO detection file: {e}"),
        })?;
    let mut names: Vec<String> = coco.images.into_iter().map(|i| i.file_name).collect();
    names.sort_by(|a, b| {
        crate::video::natural_key(base_name(a)).cmp(&crate::video::natural_key(base_name(b)))
    });
    Ok(names)
}

/// The COCO category (id, name) of each label.
const CATEGORIES: [(Label, u32, &str); 4] = [
    (Label::Pedestrian, 1, "person"),
    (Label::Bike, 2, "bicycle"),
    (Label::Car, 3, "car"),
    (Label::Ignore, 4, "ignore"),
];

/// Ground truth as COCO detection JSON (see the module's notes). `names` are the image file
/// names of frames 1, 2, … (a box beyond them is an error); without them there is one image per
/// frame of the clip (else of the annotated frames, else up to the last box), named by frame.
pub fn to_string(gt: &GroundTruth, names: Option<&[String]>) -> Result<String> {
    use serde_json::json;
    let last_box = gt.box_range().map_or(0, |r| r.last);
    let frames = match (names, &gt.clip, gt.annotated) {
        (Some(n), _, _) => n.len(),
        (None, Some(c), _) => c.frame_count,
        (None, None, Some(a)) => a.last.max(last_box),
        (None, None, None) => last_box,
    };
    if last_box > frames {
        return Err(Error::Invalid(format!(
            "a box in frame {last_box} is beyond the {frames} images"
        )));
    }
    let size = gt.clip.as_ref().map(|c| (c.width, c.height));
    let images: Vec<serde_json::Value> = (1..=frames)
        .map(|f| {
            let name = match names {
                Some(n) => n[f - 1].clone(),
                None => format!("{f:06}.jpg"),
            };
            match size {
                Some((w, h)) => json!({"id": f, "file_name": name, "width": w, "height": h}),
                None => json!({"id": f, "file_name": name}),
            }
        })
        .collect();
    let mut annotations = Vec::new();
    for (o, b) in super::mot::sorted_boxes(gt) {
        let category = CATEGORIES
            .iter()
            .find(|c| c.0 == o.label)
            .map_or(4, |c| c.1);
        annotations.push(json!({
            "id": annotations.len() + 1,
            "image_id": b.frame,
            "category_id": category,
            "bbox": [b.bbox.x, b.bbox.y, b.bbox.w, b.bbox.h],
            "area": b.bbox.w * b.bbox.h,
            "iscrowd": u8::from(o.is_ignore(b)),
            "segmentation": [],
            "attributes": {
                "track_id": o.id,
                "occluded": b.occluded,
                "keyframe": b.kind == super::model::BoxKind::Keyframe,
            },
        }));
    }
    let categories: Vec<serde_json::Value> = CATEGORIES
        .iter()
        .map(|(_, id, name)| json!({"id": id, "name": name, "supercategory": ""}))
        .collect();
    let file = json!({
        "info": {"description": gt.provenance.clone().unwrap_or_default()},
        "licenses": [],
        "categories": categories,
        "images": images,
        "annotations": annotations,
    });
    serde_json::to_string(&file)
        .map(|mut s| {
            s.push('\n');
            s
        })
        .map_err(|e| Error::Invalid(format!("COCO: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("gt.json");
        std::fs::write(&p, text).unwrap();
        (dir, p)
    }

    const SAMPLE: &str = r#"{"images": [
        {"id": 7, "file_name": "10.jpg", "width": 64, "height": 48},
        {"id": 8, "file_name": "9.jpg", "width": 64, "height": 48},
        {"id": 9, "file_name": "1.jpg", "width": 64, "height": 48}],
      "categories": [{"id": 3, "name": "car"}, {"id": 4, "name": "person"}],
      "annotations": [
        {"id": 1, "image_id": 7, "category_id": 3, "bbox": [1, 2, 10, 5], "iscrowd": 0},
        {"id": 2, "image_id": 9, "category_id": 4, "bbox": [5, 5, 4, 9]},
        {"id": 3, "image_id": 9, "category_id": 3, "bbox": [0, 0, 3, 3], "iscrowd": 1}]}"#;

    #[test]
    fn frames_follow_the_natural_order_of_image_names() {
        let (_d, p) = write(SAMPLE);
        assert!(looks_like(SAMPLE));
        let set = read_set(&p).unwrap();
        assert_eq!(set.frames, 3);
        assert_eq!(set.size, Some((64, 48)));
        // 1.jpg is frame 1, 9.jpg frame 2, 10.jpg frame 3.
        let got: Vec<(usize, Label)> = set.boxes.iter().map(|b| (b.frame, b.label)).collect();
        assert_eq!(
            got,
            vec![(1, Label::Pedestrian), (1, Label::Ignore), (3, Label::Car)]
        );
        let gt = set.to_ground_truth(None).unwrap();
        assert_eq!(gt.objects.len(), 3);
        assert_eq!(gt.annotated, Some(FrameRange { first: 1, last: 3 }));
        assert_eq!(gt.objects[2].boxes[0].bbox, BBox::new(1.0, 2.0, 10.0, 5.0));
    }

    #[test]
    fn a_clip_file_list_sets_the_frames() {
        let (_d, p) = write(SAMPLE);
        let files: Vec<String> = ["0.jpg", "1.jpg", "9.jpg", "10.jpg"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let set = read_set_for(&p, Some(&files)).unwrap();
        assert_eq!(set.frames, 4);
        assert_eq!(set.boxes.last().unwrap().frame, 4);
        let e = read_set_for(&p, Some(&files[..2])).unwrap_err().to_string();
        assert!(e.contains("\"10.jpg\"") && e.contains("not a frame"), "{e}");
    }

    #[test]
    fn bad_files_say_what_and_where() {
        let bad_cat = SAMPLE.replace("\"person\"", "\"traffic light\"");
        let (_d, p) = write(&bad_cat);
        let e = read_set(&p).unwrap_err().to_string();
        assert!(
            e.contains("annotation id 2") && e.contains("traffic light"),
            "{e}"
        );
        let bad_img = SAMPLE.replace(
            "\"image_id\": 9, \"category_id\": 4",
            "\"image_id\": 99, \"category_id\": 4",
        );
        let (_d2, p2) = write(&bad_img);
        let e = read_set(&p2).unwrap_err().to_string();
        assert!(e.contains("image_id 99"), "{e}");
        let bad_box = SAMPLE.replace("[5, 5, 4, 9]", "[5, 5, 0, 9]");
        let (_d3, p3) = write(&bad_box);
        assert!(read_set(&p3).unwrap_err().to_string().contains("not a box"));
        let (_d4, p4) = write(r#"{"images": 3, "annotations": []}"#);
        assert!(read_set(&p4).unwrap_err().to_string().contains("COCO"));
    }
}
