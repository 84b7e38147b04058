//! CVAT for video 1.1 XML: `<annotations>` with `<meta><task>` (clip size and frame count) and
//! one `<track id label>` per object holding `<box frame outside occluded keyframe xtl ytl xbr
//! ybr>` elements.
//!
//! CVAT frames and track ids are 0-based; here frame = CVAT frame + 1 and id = CVAT id + 1.
//! A box with `outside="1"` ends (or pauses) a track and is not a box of the object. Frames
//! missing between two listed boxes are filled by linear interpolation (kept as
//! [`BoxKind::Interpolated`]), as CVAT does between keyframes. Label names are `car`, `bike`,
//! `pedestrian` (and their synonyms, see [`crate::class::Class::from_name`]) or `ignore`. A box
//! attribute `ignore` = `true` marks a box with `consider = false`; `visibility` is kept too.
//! Other label names are read through a [`LabelMap`] (`truck`, `bus`, `van` → car by default).
//! On export every box is written, then an `outside` box after each run of frames; every label
//! declares the `ignore` and `visibility` attributes in `<meta>` (CVAT drops undeclared ones).

use super::label_map::LabelMap;
use super::model::{BoxKind, ClipInfo, GroundTruth, GtBox, GtObject, Label};
use crate::geometry::BBox;
use crate::{Error, Result};
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Reads a CVAT for video 1.1 XML file (other label names through the default label map).
pub fn read(path: &Path) -> Result<GroundTruth> {
    Ok(read_with(path, &LabelMap::default())?.0)
}

/// Tracks read through the label map: (their label name, our label, tracks).
pub type Mapped = Vec<(String, Label, usize)>;

/// Reads a CVAT XML file with a label map; also says which names the map was used for.
pub fn read_with(path: &Path, map: &LabelMap) -> Result<(GroundTruth, Mapped)> {
    let text = crate::files::read_text(path)?;
    parse_with(path, &text, map)
}

fn line_of(text: &str, pos: usize) -> usize {
    text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// One `<box>` as read.
struct RawBox {
    frame: usize,
    outside: bool,
    gt: GtBox,
    line: usize,
}

struct RawTrack {
    id: u32,
    label: Label,
    line: usize,
    boxes: Vec<RawBox>,
}

/// Parses CVAT XML; `path` names it in errors.
pub fn parse(path: &Path, text: &str) -> Result<GroundTruth> {
    Ok(parse_with(path, text, &LabelMap::default())?.0)
}

/// [`parse`] with a label map (see [`read_with`]).
pub fn parse_with(path: &Path, text: &str, map: &LabelMap) -> Result<(GroundTruth, Mapped)> {
    let mut reader = Reader::from_str(text);
    reader.config_mut().trim_text(true);
    let mut p = Parser {
        map: map.clone(),
        ..Default::default()
    };
    loop {
        let event = reader.read_event().map_err(|e| {
            let at = line_of(text, reader.error_position() as usize);
            Error::Parse {
                path: path.to_path_buf(),
                line: at,
                message: format!("not well-formed XML: {e}"),
            }
        })?;
        // The line where the event starts: the last '<' before the reader's position.
        let end = (reader.buffer_position() as usize).min(text.len());
        let line = line_of(
            text,
            text.get(..end).and_then(|t| t.rfind('<')).unwrap_or(0),
        );
        let at = At { path, line };
        match event {
            Event::Start(ref e) => p.start(e, false, &at)?,
            Event::Empty(ref e) => p.start(e, true, &at)?,
            Event::End(_) => p.end(),
            Event::Text(t) => {
                let value = t
                    .unescape()
                    .map_err(|e| at.err(format!("bad text: {e}")))?
                    .trim()
                    .to_string();
                p.text(value, &at)?;
            }
            Event::Eof => break,
            _ => {}
        }
    }
    let mapped: Mapped = p
        .mapped
        .iter()
        .map(|(k, &(l, n))| (k.clone(), l, n))
        .collect();
    Ok((p.finish(path, line_of(text, text.len()))?, mapped))
}

/// Where an event is, for its errors.
struct At<'a> {
    path: &'a Path,
    line: usize,
}

impl At<'_> {
    fn err(&self, message: String) -> Error {
        Error::Parse {
            path: self.path.to_path_buf(),
            line: self.line,
            message,
        }
    }
}

/// The state of a CVAT XML parse between events.
#[derive(Default)]
struct Parser {
    /// Open elements, outermost first.
    stack: Vec<String>,
    tracks: Vec<RawTrack>,
    in_track: Option<RawTrack>,
    /// The box being read, and the name of the <attribute> being read inside it.
    in_box: Option<RawBox>,
    attribute: Option<String>,
    size: Option<usize>,
    width: Option<u32>,
    height: Option<u32>,
    source: Option<String>,
    name: Option<String>,
    version: Option<String>,
    saw_root: bool,
    map: LabelMap,
    /// Label names read through the map, with our label and their tracks.
    mapped: BTreeMap<String, (Label, usize)>,
}

impl Parser {
    /// An opening (or empty) element.
    fn start(&mut self, e: &BytesStart, is_empty: bool, at: &At) -> Result<()> {
        let (path, line) = (at.path, at.line);
        let tag = String::from_utf8_lossy(e.name().as_ref()).into_owned();
        if self.stack.is_empty() {
            if tag != "annotations" {
                return Err(at.err(format!(
                    "the root element is <{tag}>, not <annotations>: not a CVAT XML file"
                )));
            }
            self.saw_root = true;
        }
        match tag.as_str() {
            "image" if self.stack.len() == 1 => {
                return Err(at.err(
                    "this is CVAT for images (<image> elements); export the task as \"CVAT for video 1.1\"".into(),
                ))
            }
            "track" if self.stack.len() == 1 => {
                let attrs = attributes(e, path, line)?;
                let id = attr_num::<u32>(&attrs, "id", "track", path, line)?;
                let label_name = attrs
                    .get("label")
                    .ok_or_else(|| at.err("<track>: no label attribute".into()))?;
                let label = self.map.label_of(label_name).ok_or_else(|| {
                    at.err(format!("<track id=\"{id}\">: label '{label_name}' is not car, bike, pedestrian or ignore, nor in the label map ({}; --label-map NAME=LABEL adds one)", self.map.describe()))
                })?;
                if self.map.is_mapped(label_name) {
                    self.mapped.entry(label_name.clone()).or_insert((label, 0)).1 += 1;
                }
                let id = id
                    .checked_add(1)
                    .ok_or_else(|| at.err(format!("<track>: id {id} is too large")))?;
                self.in_track = Some(RawTrack { id, label, line, boxes: Vec::new() });
            }
            "box" if self.stack.last().map(String::as_str) == Some("track") => {
                let b = parse_box(&attributes(e, path, line)?, at)?;
                if is_empty {
                    if let Some(t) = self.in_track.as_mut() {
                        t.boxes.push(b);
                    }
                } else {
                    self.in_box = Some(b);
                }
            }
            "attribute" if self.in_box.is_some() => {
                let attrs = attributes(e, path, line)?;
                self.attribute = attrs.get("name").cloned();
            }
            _ => {}
        }
        if !is_empty {
            self.stack.push(tag);
        }
        Ok(())
    }

    /// A closing element.
    fn end(&mut self) {
        let tag = self.stack.pop().unwrap_or_default();
        match tag.as_str() {
            "track" => self.tracks.extend(self.in_track.take()),
            "box" => {
                if let (Some(b), Some(t)) = (self.in_box.take(), self.in_track.as_mut()) {
                    t.boxes.push(b);
                }
            }
            "attribute" => self.attribute = None,
            _ => {}
        }
    }

    /// Text inside the innermost open element.
    fn text(&mut self, value: String, at: &At) -> Result<()> {
        let tail: Vec<&str> = self
            .stack
            .iter()
            .rev()
            .take(2)
            .map(String::as_str)
            .collect();
        match (tail.first().copied(), tail.get(1).copied()) {
            (Some("version"), Some("annotations")) => self.version = Some(value),
            (Some("size"), Some("task" | "job")) => {
                self.size = Some(
                    value
                        .parse::<usize>()
                        .map_err(|_| at.err(format!("<size>: '{value}' is not a frame count")))?,
                )
            }
            (Some("width"), Some("original_size")) => {
                self.width = Some(
                    value
                        .parse::<u32>()
                        .map_err(|_| at.err(format!("<width>: '{value}' is not a width")))?,
                )
            }
            (Some("height"), Some("original_size")) => {
                self.height = Some(
                    value
                        .parse::<u32>()
                        .map_err(|_| at.err(format!("<height>: '{value}' is not a height")))?,
                )
            }
            (Some("source"), Some("task")) => self.source = Some(value),
            (Some("name"), Some("task")) => self.name = Some(value),
            (Some("attribute"), _) => {
                if let (Some(b), Some(a)) = (self.in_box.as_mut(), self.attribute.as_deref()) {
                    match a {
                        "ignore" => {
                            b.gt.consider =
                                !matches!(value.to_ascii_lowercase().as_str(), "true" | "1" | "yes")
                        }
                        "visibility" => {
                            b.gt.visibility = Some(value.parse::<f64>().map_err(|_| {
                                at.err(format!(
                                    "<attribute name=\"visibility\">: '{value}' is not a number"
                                ))
                            })?)
                        }
                        _ => {}
                    }
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// The ground truth, once the whole file is read (`end_line`: its last line).
    fn finish(self, path: &Path, end_line: usize) -> Result<GroundTruth> {
        if !self.saw_root {
            return Err(Error::Parse {
                path: path.to_path_buf(),
                line: end_line,
                message: "no <annotations> element: not a CVAT XML file".into(),
            });
        }
        if let Some(v) = self.version {
            if !v.starts_with("1.") {
                return Err(Error::Parse {
                    path: path.to_path_buf(),
                    line: 0,
                    message: format!(
                        "<version>: CVAT XML version {v} is not supported (this build reads 1.1)"
                    ),
                });
            }
        }
        let clip = match (self.size, self.width, self.height) {
            (Some(frame_count), Some(width), Some(height)) => {
                let file_name = self
                    .source
                    .filter(|s| !s.is_empty())
                    .or(self.name)
                    .unwrap_or_default();
                Some(ClipInfo {
                    file_name,
                    frame_count,
                    width,
                    height,
                })
            }
            _ => None,
        };
        let mut objects = Vec::with_capacity(self.tracks.len());
        let frame_limit = clip.as_ref().map(|c| c.frame_count);
        let mut filled = 0;
        for t in self.tracks {
            objects.push(build_object(path, t, frame_limit, &mut filled)?);
        }
        GroundTruth {
            clip,
            annotated: None,
            provenance: None,
            objects,
        }
        .normalized_from(path)
    }
}

/// One `<box>` element of a track (CVAT's 0-based frame made 1-based).
fn parse_box(attrs: &BTreeMap<String, String>, at: &At) -> Result<RawBox> {
    let (path, line) = (at.path, at.line);
    let frame = attr_num::<usize>(attrs, "frame", "box", path, line)?;
    let flag = |k: &str| -> Result<bool> {
        match attrs.get(k).map(|s| s.trim()) {
            None | Some("0") | Some("false") => Ok(false),
            Some("1") | Some("true") => Ok(true),
            Some(v) => Err(at.err(format!(
                "<box frame=\"{frame}\">: attribute {k}=\"{v}\" is not 0 or 1"
            ))),
        }
    };
    let (outside, occluded, keyframe) = (flag("outside")?, flag("occluded")?, flag("keyframe")?);
    let mut c = [0.0; 4];
    for (k, key) in ["xtl", "ytl", "xbr", "ybr"].iter().enumerate() {
        c[k] = attr_num::<f64>(attrs, key, "box", path, line)?;
        if !c[k].is_finite() {
            return Err(at.err(format!(
                "<box frame=\"{frame}\">: attribute {key} is not a finite number"
            )));
        }
    }
    if c[2] < c[0] || c[3] < c[1] {
        return Err(at.err(format!(
            "<box frame=\"{frame}\">: xbr/ybr are left of or above xtl/ytl"
        )));
    }
    let kind = if keyframe {
        BoxKind::Keyframe
    } else {
        BoxKind::Interpolated
    };
    let frame = frame
        .checked_add(1)
        .ok_or_else(|| at.err(format!("<box frame=\"{frame}\">: frame number too large")))?;
    let gt = GtBox {
        frame,
        bbox: BBox::new(c[0], c[1], c[2] - c[0], c[3] - c[1]),
        kind,
        consider: true,
        occluded,
        visibility: None,
        estimate: false,
    };
    Ok(RawBox {
        frame,
        outside,
        gt,
        line,
    })
}

/// The longest run of frames filled by interpolation between two listed boxes when the file
/// does not give the clip's length: beyond it the file is refused rather than filling memory.
const MAX_FILLED_GAP: usize = 1_000_000;

/// The most interpolated boxes a whole file may ask for (about 1 GB of boxes): a few kB of XML
/// with many long gaps is refused rather than filling memory.
const MAX_FILLED_TOTAL: usize = 10_000_000;

/// A track's boxes: outside boxes dropped, gaps between listed boxes filled. `frame_limit` is
/// the clip's frame count when the file gives it.
fn build_object(
    path: &Path,
    mut t: RawTrack,
    frame_limit: Option<usize>,
    filled_so_far: &mut usize,
) -> Result<GtObject> {
    t.boxes.sort_by_key(|b| b.frame);
    let err = |line: usize, message: String| Error::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    if let (Some(n), Some(b)) = (frame_limit, t.boxes.last()) {
        if b.frame > n {
            return Err(err(
                b.line,
                format!(
                    "<box frame=\"{}\">: beyond the clip, whose <size> is {n} frames",
                    b.frame - 1
                ),
            ));
        }
    }
    if let Some(w) = t
        .boxes
        .windows(2)
        .find(|w| !w[0].outside && w[1].frame - w[0].frame > MAX_FILLED_GAP)
    {
        return Err(err(
            w[1].line,
            format!(
                "<track id=\"{}\">: {} frames between two boxes (CVAT frames {} and {}) is more than the {MAX_FILLED_GAP} this reader fills by interpolation",
                t.id - 1,
                w[1].frame - w[0].frame,
                w[0].frame - 1,
                w[1].frame - 1
            ),
        ));
    }
    if let Some(w) = t.boxes.windows(2).find(|w| w[0].frame == w[1].frame) {
        return Err(Error::Parse {
            path: path.to_path_buf(),
            line: w[1].line,
            message: format!(
                "<track id=\"{}\"> (line {}): two boxes in CVAT frame {}",
                t.id - 1,
                t.line,
                w[1].frame - 1
            ),
        });
    }
    let filled: usize = t
        .boxes
        .windows(2)
        .filter(|w| !w[0].outside)
        .map(|w| w[1].frame - w[0].frame - 1)
        .sum();
    *filled_so_far = filled_so_far.saturating_add(filled);
    if *filled_so_far > MAX_FILLED_TOTAL {
        return Err(err(
            t.line,
            format!(
                "<track id=\"{}\">: the file's tracks ask for more than {MAX_FILLED_TOTAL} interpolated boxes in all",
                t.id - 1
            ),
        ));
    }
    let mut boxes = Vec::with_capacity(t.boxes.len() + filled);
    for (i, b) in t.boxes.iter().enumerate() {
        if b.outside {
            continue;
        }
        boxes.push(b.gt);
        if let Some(next) = t.boxes.get(i + 1) {
            let gap = next.frame - b.frame;
            for f in b.frame + 1..next.frame {
                let s = if next.outside {
                    0.0
                } else {
                    (f - b.frame) as f64 / gap as f64
                };
                let lerp = |a: f64, c: f64| a + (c - a) * s;
                let (p, q) = (b.gt.bbox, next.gt.bbox);
                let bbox = BBox::new(
                    lerp(p.x, q.x),
                    lerp(p.y, q.y),
                    lerp(p.w, q.w),
                    lerp(p.h, q.h),
                );
                boxes.push(GtBox {
                    frame: f,
                    bbox,
                    kind: BoxKind::Interpolated,
                    ..b.gt
                });
            }
        }
    }
    Ok(GtObject {
        id: t.id,
        label: t.label,
        mot_class: None,
        draft: false,
        boxes,
    })
}

fn attributes(e: &BytesStart, path: &Path, line: usize) -> Result<BTreeMap<String, String>> {
    let mut out = BTreeMap::new();
    for a in e.attributes() {
        let a = a.map_err(|err| Error::Parse {
            path: path.to_path_buf(),
            line,
            message: format!("bad attribute: {err}"),
        })?;
        let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
        let value = a
            .unescape_value()
            .map_err(|err| Error::Parse {
                path: path.to_path_buf(),
                line,
                message: format!("attribute {key}: {err}"),
            })?
            .into_owned();
        out.insert(key, value);
    }
    Ok(out)
}

fn attr_num<T: std::str::FromStr>(
    attrs: &BTreeMap<String, String>,
    key: &str,
    tag: &str,
    path: &Path,
    line: usize,
) -> Result<T> {
    let err = |message: String| Error::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let v = attrs
        .get(key)
        .ok_or_else(|| err(format!("<{tag}>: no {key} attribute")))?;
    v.trim().parse::<T>().map_err(|_| {
        err(format!(
            "<{tag}>: attribute {key}=\"{v}\" is not a valid number"
        ))
    })
}

fn esc(s: &str) -> String {
    quick_xml::escape::escape(s).into_owned()
}

/// A coordinate as written: at most 6 decimals, shortest form.
fn coord(v: f64) -> String {
    super::mot::num((v * 1e6).round() / 1e6)
}

/// The box attributes every label declares (CVAT drops attributes a label does not declare):
/// `ignore` (a checkbox, default false: the box is an ignore region in this frame) and
/// `visibility` (a number 0–1 in steps of 0.01, default 1).
const ATTRIBUTES_META: &str = "          <attributes>\n            <attribute>\n              <name>ignore</name>\n              <mutable>True</mutable>\n              <input_type>checkbox</input_type>\n              <default_value>false</default_value>\n              <values>false</values>\n            </attribute>\n            <attribute>\n              <name>visibility</name>\n              <mutable>True</mutable>\n              <input_type>number</input_type>\n              <default_value>1</default_value>\n              <values>0\n1\n0.01</values>\n            </attribute>\n          </attributes>\n";

/// The CVAT for video 1.1 XML of `gt`. Object ids must be at least 1 (CVAT id = id − 1).
pub fn to_string(gt: &GroundTruth) -> Result<String> {
    if let Some(o) = gt.objects.iter().find(|o| o.id == 0) {
        return Err(Error::Invalid(format!(
            "object id {} cannot be written to CVAT (ids start at 1 here, 0 in CVAT)",
            o.id
        )));
    }
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<annotations>\n  <version>1.1</version>\n  <meta>\n    <task>\n");
    if let Some(c) = &gt.clip {
        let _ = writeln!(s, "      <name>{}</name>", esc(&c.file_name));
        let _ = writeln!(s, "      <size>{}</size>", c.frame_count);
        s.push_str("      <mode>interpolation</mode>\n      <overlap>0</overlap>\n      <start_frame>0</start_frame>\n");
        let _ = writeln!(
            s,
            "      <stop_frame>{}</stop_frame>",
            c.frame_count.saturating_sub(1)
        );
    }
    s.push_str("      <labels>\n");
    for l in [Label::Car, Label::Bike, Label::Pedestrian, Label::Ignore] {
        let _ = writeln!(s, "        <label>\n          <name>{}</name>\n          <type>rectangle</type>\n{}        </label>", l.name(), ATTRIBUTES_META);
    }
    s.push_str("      </labels>\n");
    if let Some(c) = &gt.clip {
        let _ = writeln!(s, "      <original_size>\n        <width>{}</width>\n        <height>{}</height>\n      </original_size>", c.width, c.height);
        let _ = writeln!(s, "      <source>{}</source>", esc(&c.file_name));
    }
    s.push_str("    </task>\n  </meta>\n");
    let last_frame = gt.clip.as_ref().map(|c| c.frame_count);
    for o in &gt.objects {
        let _ = writeln!(
            s,
            "  <track id=\"{}\" label=\"{}\" source=\"manual\">",
            o.id - 1,
            o.label.name()
        );
        for (i, b) in o.boxes.iter().enumerate() {
            write_box(&mut s, b, false);
            let continues = o.boxes.get(i + 1).is_some_and(|n| n.frame == b.frame + 1);
            if !continues && last_frame.is_none_or(|l| b.frame < l) {
                let end = GtBox {
                    frame: b.frame + 1,
                    kind: BoxKind::Keyframe,
                    ..*b
                };
                write_box(&mut s, &end, true);
            }
        }
        s.push_str("  </track>\n");
    }
    s.push_str("</annotations>\n");
    Ok(s)
}

fn write_box(s: &mut String, b: &GtBox, outside: bool) {
    let r = b.bbox;
    let _ = write!(
        s,
        "    <box frame=\"{}\" keyframe=\"{}\" outside=\"{}\" occluded=\"{}\" xtl=\"{}\" ytl=\"{}\" xbr=\"{}\" ybr=\"{}\" z_order=\"0\"",
        b.frame.saturating_sub(1),
        u8::from(b.kind == BoxKind::Keyframe),
        u8::from(outside),
        u8::from(b.occluded),
        coord(r.x),
        coord(r.y),
        coord(r.x + r.w),
        coord(r.y + r.h)
    );
    if b.consider && b.visibility.is_none() {
        s.push_str("/>\n");
        return;
    }
    s.push_str(">\n");
    if !b.consider {
        s.push_str("      <attribute name=\"ignore\">true</attribute>\n");
    }
    if let Some(v) = b.visibility {
        let _ = writeln!(
            s,
            "      <attribute name=\"visibility\">{}</attribute>",
            super::mot::num(v)
        );
    }
    s.push_str("    </box>\n");
}

/// Writes `gt` as CVAT XML to `path` atomically.
pub fn write(path: &Path, gt: &GroundTruth) -> Result<()> {
    crate::analysis::output::write_atomic(path, to_string(gt)?.as_bytes())
}
