//! The files `track` writes: `tracks.txt` (MOTChallenge results), `counts.json`, and the
//! CDnet-layout masks `masks/bin000001.png …`.

use crate::class::Class;
use crate::image::Mask;
use crate::pipeline::{Counts, FrameResult, ObjectRecord};
use crate::{Error, Result};
use serde::Serialize;
use std::path::Path;

/// The MOTChallenge results lines of one frame: one per object detected in it,
/// `frame,id,left,top,width,height,conf,class,-1,-1`, 1-based frame and id, MOT16 class ids.
/// A group is written as the estimated boxes of the objects hidden in it
/// ([`TrackObservation::written_boxes`]). Tentative objects are written too: the lines of
/// those never confirmed are removed at the end of the run by [`final_tracks`].
///
/// [`TrackObservation::written_boxes`]: crate::pipeline::TrackObservation::written_boxes
pub fn mot_lines(result: &FrameResult, out: &mut String) {
    use std::fmt::Write as _;
    for o in &result.objects {
        for (id, b, class) in o.written_boxes() {
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},1,{},-1,-1",
                result.frame_idx + 1,
                id,
                round2(b.x),
                round2(b.y),
                round2(b.w),
                round2(b.h),
                class.mot_id()
            );
        }
    }
}

/// Each object's fate once the run is over, as [`final_tracks`] writes its lines and
/// `track --render` draws its boxes: id → (confirmed, final class, the id written: an alias
/// takes its object's).
pub fn fates(objects: &[ObjectRecord]) -> std::collections::HashMap<u32, (bool, Class, u32)> {
    let mut fate = std::collections::HashMap::new();
    for r in objects {
        fate.insert(r.id, (r.confirmed, r.class, r.id));
        for &a in &r.aliases {
            fate.insert(a, (r.confirmed, r.class, r.id));
        }
    }
    fate
}

/// The lines of [`mot_lines`] over a whole run, once every object's fate is known: the lines
/// of objects never confirmed are dropped, each line takes its object's final class (its
/// class at the end of the run, after recognition over time), and the lines of an object
/// re-identified as an earlier one take that one's id; the boxes a linked fragment's take
/// the place of ([`crate::pipeline::tracker::superseded_boxes`]) are dropped. With the paper's parameters
/// every object is confirmed and keeps its class, and the text is returned unchanged.
pub fn final_tracks(lines: &str, objects: &[ObjectRecord]) -> String {
    // id → (confirmed, final class, the id written: an alias takes its object's).
    let fate = fates(objects);
    let superseded = crate::pipeline::tracker::superseded_boxes(objects);
    let mut out = String::with_capacity(lines.len());
    for line in lines.lines() {
        let fields: Vec<&str> = line.split(',').collect();
        if !superseded.is_empty() {
            let frame = fields.first().and_then(|f| f.parse::<usize>().ok());
            let id = fields.get(1).and_then(|id| id.parse::<u32>().ok());
            if let (Some(frame), Some(id)) = (frame, id) {
                if superseded.contains(&(frame.saturating_sub(1), id)) {
                    continue;
                }
            }
        }
        let Some((confirmed, class, written_id)) = fields
            .get(1)
            .and_then(|id| id.parse::<u32>().ok())
            .and_then(|id| fate.get(&id).copied())
        else {
            out.push_str(line);
            out.push('\n');
            continue;
        };
        if !confirmed {
            continue;
        }
        let class_id = class.mot_id().to_string();
        let id = written_id.to_string();
        if fields.len() == 10 && (fields[7] != class_id || fields[1] != id) {
            let mut f = fields.clone();
            f[1] = &id;
            f[7] = &class_id;
            out.push_str(&f.join(","));
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

/// Totals per class in `counts.json`.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct Totals {
    pub car: u32,
    pub bike: u32,
    pub pedestrian: u32,
    pub total: u32,
}

impl From<Counts> for Totals {
    fn from(c: Counts) -> Self {
        Totals {
            car: c.car,
            bike: c.bike,
            pedestrian: c.pedestrian,
            total: c.total(),
        }
    }
}

/// One trajectory point in `counts.json` (1-based frame).
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct PointOut {
    pub frame: usize,
    pub x: f64,
    pub y: f64,
    pub detected: bool,
}

/// One object in `counts.json`.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct ObjectOut {
    pub id: u32,
    pub class: Class,
    /// 1-based frames of the first and last detection.
    pub first_frame: usize,
    pub last_frame: usize,
    pub is_group: bool,
    pub children: Vec<u32>,
    pub parents: Vec<u32>,
    pub trajectory: Vec<PointOut>,
    /// Merge/split links (only with `merge_split`; left out when empty).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub links: Vec<LinkOut>,
    /// Whether the object is counted in the totals: confirmed and not a group. Written
    /// whenever the run used tentative objects, overlap association or re-identification
    /// (left out with the paper's tracking, where it is `!is_group` for every object, so that
    /// the file stays as the paper's method always wrote it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub counted: Option<bool>,
    /// The later fragments linked to this object once the clip was over, and why (with
    /// re-identification; left out when none was): each is counted once, as this object,
    /// and its lines in tracks.txt carry this id.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub linked: Vec<LinkedOut>,
    /// The object this one is counted as (then `counted` is false): the two were only ever
    /// slices of one blob cut as wide enough for two people, born together and never detected
    /// apart (left out otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub same_blob_as: Option<u32>,
}

/// A fragment linked to an object in `counts.json` (1-based frames): the object was last
/// detected in frame `after`, the fragment first in frame `from`; its first detection was
/// `distance` px from the object's last (at most `reach` in that gap), their colours
/// `colour` apart (Hellinger, 0–1), their median areas a factor `area_ratio` apart, and the
/// link was `margin` cheaper than the next best either could make (absent: there was none).
/// `supersedes`, when the fragment started before the object's last detection (`from` ≤
/// `after`: one person's blob split in two, one half ending soon after): the id whose boxes of
/// frames `from`–`after` were dropped for the fragment's.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct LinkedOut {
    pub id: u32,
    pub after: usize,
    pub from: usize,
    pub distance: f64,
    pub reach: f64,
    pub colour: f64,
    pub area_ratio: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub supersedes: Option<u32>,
}

/// One stay of a child in a group in `counts.json` (1-based frames): merged in frame
/// `merged_frame`, out again in frame `split_frame` (absent when the group ended with the
/// child inside).
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct LinkOut {
    pub parent: u32,
    pub child: u32,
    pub merged_frame: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub split_frame: Option<usize>,
}

/// The whole of `counts.json`.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct CountsFile {
    pub source: String,
    pub frames: usize,
    pub totals: Totals,
    pub params: crate::Params,
    pub objects: Vec<ObjectOut>,
}

impl CountsFile {
    pub fn new(
        source: String,
        frames: usize,
        counts: Counts,
        params: &crate::Params,
        objects: &[ObjectRecord],
    ) -> Self {
        let objects = objects
            .iter()
            .map(|r| ObjectOut {
                id: r.id,
                class: r.class,
                first_frame: r.first_frame_idx + 1,
                last_frame: r.last_frame_idx + 1,
                is_group: r.is_group,
                children: r.children.clone(),
                parents: r.parents.clone(),
                trajectory: r
                    .trajectory
                    .iter()
                    .map(|p| PointOut {
                        frame: p.frame_idx + 1,
                        x: round2(p.x),
                        y: round2(p.y),
                        detected: p.detected,
                    })
                    .collect(),
                links: r
                    .links
                    .iter()
                    .map(|l| LinkOut {
                        parent: l.parent,
                        child: l.child,
                        merged_frame: l.merged_frame_idx + 1,
                        split_frame: l.split_frame_idx.map(|f| f + 1),
                    })
                    .collect(),
                counted: (!params.paper_tracking()).then(|| r.counted()),
                same_blob_as: r.same_blob_as,
                linked: r
                    .linked
                    .iter()
                    .map(|l| LinkedOut {
                        id: l.id,
                        after: l.after + 1,
                        from: l.from + 1,
                        distance: round2(l.distance),
                        reach: round2(l.reach),
                        colour: l.colour,
                        area_ratio: l.area_ratio,
                        margin: l.margin,
                        supersedes: l.supersedes,
                    })
                    .collect(),
            })
            .collect();
        Self {
            source,
            frames,
            totals: counts.into(),
            params: params.clone(),
            objects,
        }
    }
}

pub use crate::files::write_atomic;

/// Writes a mask as an 8-bit PNG (0 and 255).
pub fn write_mask_png(path: &Path, mask: &Mask) -> Result<()> {
    let m = mask.as_mat()?;
    let ok = opencv::imgcodecs::imwrite(path, &m, &opencv::core::Vector::new())?;
    if !ok {
        return Err(Error::io(
            "writing",
            path,
            std::io::Error::other("OpenCV could not write the PNG"),
        ));
    }
    Ok(())
}

/// Writes masks as PNGs (as [`write_mask_png`], into a folder, CDnet names) on a thread of its
/// own, in order; at most a few masks wait in the queue. The first error stops the writing and
/// comes back from the next [`MaskWriter::write`] or from [`MaskWriter::finish`].
pub struct MaskWriter {
    tx: Option<std::sync::mpsc::SyncSender<(usize, Mask)>>,
    thread: Option<std::thread::JoinHandle<Result<()>>>,
}

impl MaskWriter {
    /// Starts the writer thread for the folder `dir` (which must exist).
    pub fn spawn(dir: std::path::PathBuf) -> Result<Self> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<(usize, Mask)>(16);
        let thread = std::thread::Builder::new()
            .name("mask-writer".into())
            .spawn(move || -> Result<()> {
                for (frame_idx, mask) in rx {
                    write_mask_png(&dir.join(mask_file_name(frame_idx)), &mask)?;
                }
                Ok(())
            })
            .map_err(|e| Error::Invalid(format!("cannot start the mask writer thread: {e}")))?;
        Ok(Self {
            tx: Some(tx),
            thread: Some(thread),
        })
    }

    /// Queues the mask of a 0-based frame.
    pub fn write(&mut self, frame_idx: usize, mask: Mask) -> Result<()> {
        let Some(tx) = &self.tx else {
            return Err(Error::Invalid("the mask writer has stopped".into()));
        };
        if tx.send((frame_idx, mask)).is_err() {
            // The writer stopped on an error: report it.
            self.tx = None;
            self.join()?;
            return Err(Error::Invalid("the mask writer has stopped".into()));
        }
        Ok(())
    }

    fn join(&mut self) -> Result<()> {
        match self.thread.take() {
            Some(t) => t
                .join()
                .unwrap_or_else(|_| Err(Error::Invalid("the mask writer thread panicked".into()))),
            None => Ok(()),
        }
    }

    /// Waits until every queued mask is written.
    pub fn finish(mut self) -> Result<()> {
        self.tx = None;
        self.join()
    }
}

/// The CDnet file name of a 0-based frame's mask: `bin000001.png` for frame index 0.
pub fn mask_file_name(frame_idx: usize) -> String {
    format!("bin{:06}.png", frame_idx + 1)
}
