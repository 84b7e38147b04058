//! What tracking produces: each object's observation in a frame, its record over its whole
//! life, the links of merges and splits, and the counts.

use crate::class::Class;
use crate::pipeline::blobs::BBox;
use crate::pipeline::tracking::appearance::Appearance;
use serde::{Deserialize, Serialize};

/// One object as seen in one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackObservation {
    /// 1-based object id.
    pub id: u32,
    pub class: Class,
    /// The detected box, or, when not detected, the last box centred on the prediction.
    pub bbox: BBox,
    /// Whether a detection was associated with the object in this frame.
    pub detected: bool,
    /// The Kalman prediction for this frame (before the update).
    pub predicted: (f64, f64),
    /// Estimated velocity after this frame, px/frame.
    pub velocity: (f64, f64),
    /// Consecutive frames without detection, this one included.
    pub missed: u32,
    /// Area of the last associated detection, px.
    pub area: u32,
    /// For a group (merged objects): the ids of the children hidden in it in this frame (a
    /// child may itself be a group).
    pub children: Vec<u32>,
    pub is_group: bool,
    /// For a group: every object (not group) hidden in it, at any depth, with its estimated box
    /// in this frame (its own prediction kept inside the group's box). Empty otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub hidden: Vec<HiddenObject>,
    /// Whether the object is confirmed (`confirm_hits` detections): a tentative object is
    /// not counted and not written to tracks.txt unless confirmed later (then from its first
    /// frame). Always true with the paper's `confirm_hits` 1.
    #[serde(default = "yes")]
    pub confirmed: bool,
}

fn yes() -> bool {
    true
}

impl TrackObservation {
    /// The boxes this observation puts in tracks.txt: its own when detected; for a group, its
    /// hidden children's estimated boxes instead (a group is no object of its own, and its
    /// box matches none of the objects in it). `(id, box, class)`.
    pub fn written_boxes(&self) -> Vec<(u32, BBox, Class)> {
        if self.is_group && !self.hidden.is_empty() {
            return self
                .hidden
                .iter()
                .map(|h| (h.id, h.bbox, h.class))
                .collect();
        }
        if self.detected {
            vec![(self.id, self.bbox, self.class)]
        } else {
            Vec::new()
        }
    }
}

/// An object hidden in a group, as estimated in one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HiddenObject {
    pub id: u32,
    pub class: Class,
    /// Its last detected box, centred on its estimated centre.
    pub bbox: BBox,
}

/// One point of an object's trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// 0-based frame index.
    pub frame_idx: usize,
    /// The centre of the object's box (measured, or the prediction when not detected; for a
    /// child hidden in a group, its prediction kept inside the group's box).
    pub x: f64,
    pub y: f64,
    pub detected: bool,
}

/// One stay of a child in a group: who, and from which frame to which.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct GroupLink {
    /// The group's id.
    pub parent: u32,
    /// The child's id.
    pub child: u32,
    /// 0-based index of the frame of the merge (the first frame the child is hidden in the group).
    pub merged_frame_idx: usize,
    /// 0-based index of the frame the child left the group (it was detected on its own again,
    /// or moved to another group in a partial split); `None` while it is in it, and when the
    /// group ended (deleted, or the end of the clip) with the child inside.
    pub split_frame_idx: Option<usize>,
}

impl GroupLink {
    /// Whether the child is in the group in frame `frame_idx` (0-based).
    pub fn active_at(&self, frame_idx: usize) -> bool {
        self.merged_frame_idx <= frame_idx && self.split_frame_idx.is_none_or(|s| frame_idx < s)
    }
}

/// An object over its whole life.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectRecord {
    pub id: u32,
    pub class: Class,
    /// 0-based index of the frame of its first and of its last detection.
    pub first_frame_idx: usize,
    pub last_frame_idx: usize,
    /// Box of the first detection (the one its class was decided from).
    pub first_bbox: BBox,
    /// Every frame from the first to the last detection.
    pub trajectory: Vec<TrajectoryPoint>,
    pub is_group: bool,
    /// A group's children: the ids of every object that was merged into it, in order.
    pub children: Vec<u32>,
    /// The groups this object was merged into, in order.
    pub parents: Vec<u32>,
    /// The merges and splits it took part in: for a group, one link per stay of a child in it;
    /// for a child, one per stay in a group. Empty without `merge_split`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub links: Vec<GroupLink>,
    /// Whether it was ever confirmed (see [`TrackObservation::confirmed`]); an object dropped
    /// while tentative was never counted.
    #[serde(default = "yes")]
    pub confirmed: bool,
    /// Ids this object had while tentative before it was re-identified as this one (its
    /// lines in tracks.txt are written with this id).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub aliases: Vec<u32>,
    /// The later fragments of this object linked to it once the clip was over (with
    /// `reid_frames`; see [`crate::pipeline::tracking::fragments`]), in order: their ids are
    /// among its aliases.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub linked: Vec<FragmentLink>,
    /// The object this one is counted as, when the two were only ever slices of one blob
    /// (cut by `split_wide_after`: born in one frame from one blob, and in every frame after
    /// either both slices of one blob or both undetected, to the end): one thing judged wide
    /// enough for two, never seen apart — a person with the open boot of a car, not two people.
    /// Not counted itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub same_blob_as: Option<u32>,
    /// While tracking: the objects born with it from slices of its blob and never seen apart.
    #[serde(skip)]
    pub(crate) blob_mates: Vec<u32>,
}

/// A later fragment linked to an earlier object once the clip was over, and why: the gap,
/// and how far apart they are in place, colour and size (each within its limit, see
/// [`crate::pipeline::tracking::fragments`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FragmentLink {
    /// The fragment's id (an alias of the object now).
    pub id: u32,
    /// 0-based frames: the earlier part's last detection, the fragment's first.
    pub after: usize,
    pub from: usize,
    /// Hellinger distance of their colour histograms.
    pub colour: f64,
    /// Pixels from the earlier part's last detected centre to the fragment's first, and the
    /// most it could have moved in the gap.
    pub distance: f64,
    pub reach: f64,
    /// Ratio of their median detected areas (≥ 1).
    pub area_ratio: f64,
    /// How much cheaper the link was than the next best either side could make (`None`:
    /// there was no other).
    pub margin: Option<f64>,
    /// When the fragment started while the earlier part was still detected (a person's blob
    /// split in two, by a post or a limb, and the earlier part's half ended a frame or two
    /// later; `from` ≤ `after`): the id the earlier part was written with, whose boxes in
    /// frames `from..=after` are not written — the fragment's are.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub supersedes: Option<u32>,
}

/// The boxes not written because a linked fragment's take their place (see
/// [`FragmentLink::supersedes`]): (0-based frame, id the box was observed with), in the frames
/// of the overlap the fragment was detected in (where it was not, the earlier part's box stays).
pub fn superseded_boxes(objects: &[ObjectRecord]) -> std::collections::HashSet<(usize, u32)> {
    let mut out = std::collections::HashSet::new();
    for r in objects {
        for l in &r.linked {
            let Some(id) = l.supersedes else { continue };
            out.extend(
                r.trajectory
                    .iter()
                    .filter(|p| p.detected && (l.from..=l.after).contains(&p.frame_idx))
                    .map(|p| (p.frame_idx, id)),
            );
        }
    }
    out
}

impl ObjectRecord {
    /// Whether the object is counted: confirmed, not a group, and not counted as another
    /// ([`ObjectRecord::same_blob_as`]).
    pub fn counted(&self) -> bool {
        self.confirmed && !self.is_group && self.same_blob_as.is_none()
    }

    /// A group's children in frame `frame_idx` (0-based), from its links.
    pub fn children_at(&self, frame_idx: usize) -> Vec<u32> {
        self.links
            .iter()
            .filter(|l| l.parent == self.id && l.active_at(frame_idx))
            .map(|l| l.child)
            .collect()
    }

    /// The group this object is hidden in in frame `frame_idx` (0-based), if any.
    pub fn parent_at(&self, frame_idx: usize) -> Option<u32> {
        self.links
            .iter()
            .find(|l| l.child == self.id && l.active_at(frame_idx))
            .map(|l| l.parent)
    }
}

/// Every group-to-child link active in frame `frame_idx` (0-based), over a run's objects:
/// what to draw between a group and its hidden children.
pub fn links_at(objects: &[ObjectRecord], frame_idx: usize) -> Vec<GroupLink> {
    objects
        .iter()
        .filter(|r| r.is_group)
        .flat_map(|r| {
            r.links
                .iter()
                .filter(move |l| l.parent == r.id && l.active_at(frame_idx))
                .copied()
        })
        .collect()
}

/// Number of objects counted per class.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counts {
    pub car: u32,
    pub bike: u32,
    pub pedestrian: u32,
}

impl Counts {
    pub fn get(&self, class: Class) -> u32 {
        match class {
            Class::Car => self.car,
            Class::Bike => self.bike,
            Class::Pedestrian => self.pedestrian,
        }
    }

    pub(crate) fn add(&mut self, class: Class) {
        match class {
            Class::Car => self.car += 1,
            Class::Bike => self.bike += 1,
            Class::Pedestrian => self.pedestrian += 1,
        }
    }

    pub(crate) fn remove(&mut self, class: Class) {
        match class {
            Class::Car => self.car = self.car.saturating_sub(1),
            Class::Bike => self.bike = self.bike.saturating_sub(1),
            Class::Pedestrian => self.pedestrian = self.pedestrian.saturating_sub(1),
        }
    }

    pub fn total(&self) -> u32 {
        self.car + self.bike + self.pedestrian
    }
}

/// What a fragment looked like when it ended, kept for linking fragments once the clip is over
/// ([`super::fragments`]).
#[derive(Debug, Clone)]
pub(super) struct Ending {
    pub(super) appearance: Appearance,
    /// Median detected area.
    pub(super) area: f64,
    /// Whether it left through the frame's edge.
    pub(super) left: bool,
    /// The last frame it has a box in `tracks.txt`: its last detection, or later when it
    /// ended hidden in a group (a group's hidden objects are written with their estimated
    /// boxes until the group ends).
    pub(super) written_until: usize,
}
