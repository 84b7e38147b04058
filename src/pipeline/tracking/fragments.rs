//! Fragments of one object linked over the whole clip (with `reid_frames`, when tracking ends).
//!
//! Re-identification while tracking takes an object back only when it is sure; what it leaves
//! are *fragments*: objects that end (lost, or unsure whom they follow) and objects that start
//! a little later. Once the clip is over the tracker knows the future, and links a fragment to
//! the one that continues it when everything agrees:
//!
//! - **timing**: the later one starts after the earlier one's last detection, within
//!   `max_missed + reid_frames` frames, and after the last frame the earlier one is written in
//!   `tracks.txt` (an object that ended hidden in a group has boxes until the group ends);
//! - **place**: the later one's first detection is within reach of where the earlier one was
//!   last detected (its search window plus [`LINK_REACH`] times its walking speed per frame since,
//!   the speed measured over its last detections and kept between [`LINK_LEAST_SPEED_FRAMES`]
//!   and [`LINK_MOST_SPEED_FRAMES`] frames per search window), and the earlier one did not leave through
//!   the frame's edge ([`Tracker::left_the_frame`]);
//! - **appearance**: colours known on both sides, at most [`LINK_MAX_COLOUR`] apart (Hellinger
//!   distance of their running histograms);
//! - **size**: median detected areas within a factor [`LINK_MAX_AREA_RATIO`]; the same class.
//!
//! Among the pairs that agree, the optimal one-to-one assignment (each fragment has at most one
//! successor and one predecessor) on a cost adding up the three distances, each over its limit.
//! A pair is linked only with a confidence: its cost at least [`LINK_MARGIN`] below that of any
//! other pair either fragment could make (two people who could each be the one continuing a
//! lost track: neither is linked). The later fragment is merged into the earlier one as a
//! re-identified object is (its id becomes an alias, its lines in tracks.txt are written with
//! the earlier id), the counts lose it, and the link with its reasons is kept in
//! [`ObjectRecord::linked`].

use super::assignment::{assign, dist};
use super::records::{Ending, FragmentLink, ObjectRecord, TrajectoryPoint};
use super::tracker::{Track, Tracker};
use std::collections::HashMap;

/// The largest colour distance of two linked fragments.
pub const LINK_MAX_COLOUR: f64 = 0.35;
/// The largest ratio of the median detected areas of two linked fragments.
pub const LINK_MAX_AREA_RATIO: f64 = 1.8;
/// How much cheaper a link must be than any other either fragment could make.
pub const LINK_MARGIN: f64 = 0.3;

impl Tracker {
    /// Keeps what the linking needs of an object that ends (not a group).
    pub(super) fn note_ending(&mut self, t: &Track) {
        if t.record.is_group || !t.confirmed {
            return;
        }
        let mut areas: Vec<u32> = t.shapes.iter().map(|s| s.area).collect();
        areas.sort_unstable();
        let area = areas
            .get(areas.len() / 2)
            .map_or(f64::from(t.area), |&a| f64::from(a));
        // Hidden in a group when it ended: written until its last (estimated) point.
        let hidden_at_end = t
            .record
            .links
            .iter()
            .any(|l| l.child == t.record.id && l.split_frame_idx.is_none());
        let last_point = t.record.trajectory.last().map_or(0, |p| p.frame_idx);
        let ending = Ending {
            appearance: t.appearance,
            area,
            left: self.left_the_frame(t),
            written_until: if hidden_at_end {
                last_point.max(t.record.last_frame_idx)
            } else {
                t.record.last_frame_idx
            },
        };
        self.endings.insert(t.record.id, ending);
    }

    /// Links the fragments among the finished objects (see the module documentation).
    pub(super) fn link_fragments(&mut self) {
        let max_gap = (self.max_missed + self.params.reid_frames) as usize;
        let objs: Vec<usize> = (0..self.finished.len())
            .filter(|&k| {
                let r = &self.finished[k];
                !r.is_group && r.confirmed && self.endings.contains_key(&r.id)
            })
            .collect();
        let n = objs.len();
        let mut costs: Vec<Vec<Option<(f64, FragmentLink)>>> = vec![vec![None; n]; n];
        for (ia, &ka) in objs.iter().enumerate() {
            for (ib, &kb) in objs.iter().enumerate() {
                if ia != ib {
                    costs[ia][ib] = self.link_cost(&self.finished[ka], &self.finished[kb], max_gap);
                }
            }
        }
        let pairs = assign(n, n, |a, b| costs[a][b].as_ref().map(|c| c.0));
        let mut next: HashMap<usize, (usize, FragmentLink)> = HashMap::new();
        let mut has_prev = vec![false; n];
        for (a, b) in pairs {
            let Some((c, link)) = costs[a][b].clone() else {
                continue;
            };
            // The best other pair either fragment could make.
            let rival = (0..n)
                .filter(|&o| o != b)
                .filter_map(|o| costs[a][o].as_ref().map(|x| x.0))
                .chain(
                    (0..n)
                        .filter(|&o| o != a)
                        .filter_map(|o| costs[o][b].as_ref().map(|x| x.0)),
                )
                .fold(f64::INFINITY, f64::min);
            if rival - c < LINK_MARGIN {
                continue;
            }
            let mut link = link;
            link.margin = if rival.is_finite() {
                Some(round3(rival - c))
            } else {
                None
            };
            next.insert(a, (b, link));
            has_prev[b] = true;
        }
        // Each chain's head takes in its successors, in order.
        let mut gone = Vec::new();
        for head in (0..n).filter(|&a| !has_prev[a] && next.contains_key(&a)) {
            let mut cur = head;
            let mut seen = 0;
            while let Some((b, link)) = next.get(&cur).cloned() {
                seen += 1;
                if seen > n {
                    break;
                }
                let later = self.finished[objs[b]].clone();
                let counted = later.counted();
                merge_record(&mut self.finished[objs[head]], later, link);
                if counted {
                    self.counts.remove(self.finished[objs[b]].class);
                }
                gone.push(objs[b]);
                cur = b;
            }
        }
        gone.sort_unstable();
        for k in gone.into_iter().rev() {
            self.finished.remove(k);
        }
    }

    /// The cost of linking `a` to the later `b`, and the link with its reasons, or `None`
    /// when they do not agree.
    fn link_cost(
        &self,
        a: &ObjectRecord,
        b: &ObjectRecord,
        max_gap: usize,
    ) -> Option<(f64, FragmentLink)> {
        if a.class != b.class || b.first_frame_idx <= a.first_frame_idx {
            return None;
        }
        // Frames both were detected in (the later one born on a split half of the earlier
        // one's blob, the earlier one ending a frame or two later).
        let overlap = (a.last_frame_idx + 1).saturating_sub(b.first_frame_idx);
        if overlap > LINK_MAX_OVERLAP {
            return None;
        }
        let gap = b.first_frame_idx.saturating_sub(a.last_frame_idx);
        if gap > max_gap {
            return None;
        }
        let (ea, eb) = (self.endings.get(&a.id)?, self.endings.get(&b.id)?);
        // Still written (hidden in a group) when the later one starts: not the same object.
        if overlap == 0 && b.first_frame_idx <= ea.written_until {
            return None;
        }
        if overlap > 0 && ea.written_until != a.last_frame_idx {
            return None;
        }
        let start = b.trajectory.iter().find(|p| p.detected)?;
        // Where the earlier one was last seen before the later one's start (in an overlap,
        // in the same frame).
        let seen = a
            .trajectory
            .iter()
            .rev()
            .find(|p| p.detected && p.frame_idx <= start.frame_idx)?;
        if overlap > 0 && seen.frame_idx != start.frame_idx {
            return None;
        }
        let moved = dist((seen.x, seen.y), (start.x, start.y));
        // Gone through the frame's edge: whoever enters afterwards is someone else.
        if ea.left {
            return None;
        }
        if ea.appearance.is_empty() || eb.appearance.is_empty() {
            return None;
        }
        let colour = ea.appearance.distance(&eb.appearance);
        if colour > LINK_MAX_COLOUR {
            return None;
        }
        let ratio = ea.area.max(eb.area) / ea.area.min(eb.area).max(1.0);
        if ratio > LINK_MAX_AREA_RATIO {
            return None;
        }
        let w = self.search_window;
        // Its walking speed over its last (and the other's first) detections, not the
        // filter's velocity of the moment (thrown by the last blobs of a fragment).
        let speed = pace(a.trajectory.iter().rev())
            .clamp(w / LINK_LEAST_SPEED_FRAMES, w / LINK_MOST_SPEED_FRAMES);
        // Halves of one blob: within one body of each other (the square root of its area).
        let reach = if overlap > 0 {
            ea.area.max(eb.area).sqrt()
        } else {
            w + LINK_REACH * speed * gap as f64
        };
        if moved > reach {
            return None;
        }
        let cost = colour / LINK_MAX_COLOUR + moved / reach + ratio.ln() / LINK_MAX_AREA_RATIO.ln();
        Some((
            cost,
            FragmentLink {
                id: b.id,
                after: a.last_frame_idx,
                from: b.first_frame_idx,
                colour: round3(colour),
                distance: round3(moved),
                reach: round3(reach),
                area_ratio: round3(ratio),
                margin: None,
                // Set when merged (the id the earlier part's last boxes have then).
                supersedes: (overlap > 0).then_some(a.id),
            },
        ))
    }
}

/// Speed over the first [`PACE_FRAMES`] frames of detected points `points` (net distance over
/// frames), 0 with fewer than two.
fn pace<'a>(points: impl Iterator<Item = &'a TrajectoryPoint>) -> f64 {
    let mut it = points.filter(|p| p.detected);
    let Some(first) = it.next() else { return 0.0 };
    let mut last = None;
    for p in it {
        if p.frame_idx.abs_diff(first.frame_idx) > PACE_FRAMES {
            break;
        }
        last = Some(*p);
    }
    last.map_or(0.0, |p| {
        dist((p.x, p.y), (first.x, first.y)) / p.frame_idx.abs_diff(first.frame_idx).max(1) as f64
    })
}

/// Frames over which a fragment's speed is measured ([`pace`]).
const PACE_FRAMES: usize = 25;
/// The least speed assumed of a fragment: its search window over this many frames.
pub const LINK_LEAST_SPEED_FRAMES: f64 = 30.0;
/// The greatest: its search window over this many frames.
pub const LINK_MOST_SPEED_FRAMES: f64 = 15.0;
/// How many times its speed a fragment can have moved per frame of the gap.
pub const LINK_REACH: f64 = 1.5;
/// The most frames a later fragment can have been detected in while the earlier one still
/// was (a blob split in two, one half ending soon after: on PETS a person passing the lamp
/// post, 2 frames).
pub const LINK_MAX_OVERLAP: usize = 3;

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// The earlier fragment `a` takes in the later `b`: `b`'s id (and aliases) become aliases, its
/// trajectory follows `a`'s (the gap as undetected points on the straight line between).
fn merge_record(a: &mut ObjectRecord, b: ObjectRecord, mut link: FragmentLink) {
    if link.supersedes.is_some() {
        // Overlapping: the earlier part's last boxes give way to the fragment's; they were
        // written with the id of its last part (the head's, or its last linked fragment's).
        link.supersedes = Some(a.linked.last().map_or(a.id, |l| l.id));
        a.trajectory.retain(|p| p.frame_idx < b.first_frame_idx);
        if let Some(p) = a.trajectory.iter().rev().find(|p| p.detected) {
            a.last_frame_idx = p.frame_idx;
        }
    }
    let (from, to) = (
        a.trajectory.iter().rev().find(|p| p.detected).copied(),
        b.trajectory.first().copied(),
    );
    a.trajectory.retain(|p| p.frame_idx <= a.last_frame_idx);
    if let (Some(p), Some(q)) = (from, to) {
        let span = (q.frame_idx - p.frame_idx) as f64;
        for f in a.last_frame_idx + 1..b.first_frame_idx {
            let s = (f - p.frame_idx) as f64 / span;
            a.trajectory.push(TrajectoryPoint {
                frame_idx: f,
                x: p.x + (q.x - p.x) * s,
                y: p.y + (q.y - p.y) * s,
                detected: false,
            });
        }
    }
    a.trajectory.extend(b.trajectory);
    a.last_frame_idx = b.last_frame_idx;
    a.aliases.push(b.id);
    a.aliases.extend(b.aliases);
    a.children.extend(b.children);
    a.parents.extend(b.parents);
    a.links.extend(b.links);
    a.linked.push(link);
    a.linked.extend(b.linked);
}
