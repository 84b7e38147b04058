//! Re-identification (`reid_frames`): a confirmed object lost (deleted after `max_missed`
//! misses) waits hidden, predicted, for `reid_frames` more frames; an object that appears near
//! its prediction, or near where it was last detected, with similar colours is taken for it
//! coming back.
//!
//! With `confirm_hits` 1 a detection left over by the association is matched to the lost
//! objects at once. With tentative objects the match waits until the new object is confirmed
//! (a blip near a lost object then never takes it over), and is made at the end of the frame
//! against the lost objects and the confirmed ones still coasting (missed, not yet deleted):
//! the earlier object takes the new one in — its id, its trajectory before and its counting
//! stay, the new one's detections become its own, and the new id is kept as an alias (its
//! lines in tracks.txt are written with the earlier id).

use super::assignment::{assign, dist};
use super::records::TrackObservation;
use super::tracker::{Track, Tracker};
use crate::pipeline::blobs::{BBox, Blob};

impl Tracker {
    /// Re-identification (with `confirm_hits` 1): detections left over against the lost
    /// objects ([`Tracker::reid_cost`]); the object comes back with its id.
    pub(super) fn reidentify(
        &mut self,
        frame_idx: usize,
        detections: &[Blob],
        det_used: &mut [bool],
        observations: &mut Vec<TrackObservation>,
    ) {
        // With tentative objects, re-identification waits for their confirmation.
        if self.lost.is_empty() || self.confirm_hits > 1 {
            return;
        }
        let cols: Vec<usize> = (0..detections.len()).filter(|&j| !det_used[j]).collect();
        let known = !self.appearances.is_empty();
        let pairs = assign(self.lost.len(), cols.len(), |r, c| {
            let det = &detections[cols[c]];
            let colour = if known {
                self.lost[r].appearance.distance(&self.appearances[cols[c]])
            } else {
                0.0
            };
            self.reid_cost(&self.lost[r], &det.bbox, colour, frame_idx)
        });
        let mut back: Vec<(usize, usize)> = pairs.into_iter().map(|(r, c)| (r, cols[c])).collect();
        back.sort_unstable_by_key(|p| std::cmp::Reverse(p.0));
        for (r, j) in back {
            let mut t = self.lost.remove(r);
            t.missed = 0;
            t.hidden_in = None;
            self.live.push(t);
            let i = self.live.len() - 1;
            det_used[j] = true;
            self.apply_detection(i, frame_idx, &detections[j]);
            self.observe_appearance(i, j);
            observations.push(self.live[i].observation(true));
        }
    }

    /// The objects confirmed in this frame that are earlier objects back: each matched to
    /// the best candidate (a lost object, or a confirmed one coasting whose last detection is
    /// before the new one's first) is merged into it; the others are counted.
    pub(super) fn reidentify_confirmed(&mut self, observations: &mut Vec<TrackObservation>) {
        for id in std::mem::take(&mut self.pending_reid) {
            let Some(i) = self.index_of(id) else { continue };
            let t = &self.live[i];
            let first = t.record.first_frame_idx;
            let candidate = |l: &Track| {
                let colour = if t.appearance.is_empty() {
                    0.0
                } else {
                    l.appearance.distance(&t.appearance)
                };
                // Near where it is now; within reach of where it first appeared.
                let appeared = t
                    .record
                    .trajectory
                    .first()
                    .map_or(t.bbox, |p| t.bbox.centered_at(p.x, p.y));
                (l.record.last_frame_idx < first)
                    .then(|| self.reid_cost(l, &t.bbox, colour, t.record.last_frame_idx))
                    .flatten()
                    .filter(|_| {
                        let seen = l.record.trajectory.iter().rev().find(|p| p.detected);
                        seen.is_none_or(|p| self.within_reach(l, p, &appeared, first))
                    })
            };
            let lost = (0..self.lost.len())
                .filter_map(|r| candidate(&self.lost[r]).map(|c| (c, Some(r), None)));
            let coasting = (0..self.live.len())
                .filter(|&k| {
                    let l = &self.live[k];
                    k != i
                        && l.confirmed
                        && !l.record.is_group
                        && l.hidden_in.is_none()
                        && l.missed > 0
                })
                .filter_map(|k| candidate(&self.live[k]).map(|c| (c, None, Some(k))));
            let best = lost.chain(coasting).min_by(|a, b| a.0.total_cmp(&b.0));
            let earlier = match best {
                Some((_, Some(r), _)) => self.lost.remove(r),
                Some((_, None, Some(k))) => self.live.remove(k),
                _ => {
                    let class = self.live[i].record.class;
                    self.counts.add(class);
                    continue;
                }
            };
            let Some(i) = self.index_of(id) else { continue };
            let old_id = earlier.record.id;
            let tent = std::mem::replace(&mut self.live[i], earlier);
            merge_into(&mut self.live[i], tent);
            // This frame's observations: the new one under the earlier id, the earlier one's
            // own (coasting) observation gone.
            observations.retain(|o| o.id != old_id);
            for o in observations.iter_mut() {
                if o.id == id {
                    *o = self.live[i].observation(o.detected);
                }
            }
        }
    }

    /// The cost of taking an earlier object `l` back in a box at `bbox` in frame `frame_idx`
    /// whose colours are `colour` away from its own, or `None` when they do not match: near its
    /// prediction or its last detected centre (its search window widened by three standard
    /// deviations of the predicted position), alike in colour (`reid_max_distance`), and
    /// within reach of where it was last detected ([`Tracker::within_reach`]). (A gate on the
    /// area was tried: on PETS it kept objects that had come back from being re-identified,
    /// fragmenting the counts.)
    pub(super) fn reid_cost(
        &self,
        l: &Track,
        bbox: &BBox,
        colour: f64,
        frame_idx: usize,
    ) -> Option<f64> {
        if self.left_the_frame(l) {
            return None;
        }
        let sd = l.est.covariance[(0, 0)]
            .max(l.est.covariance[(1, 1)])
            .max(0.0)
            .sqrt();
        let radius = self.search_window + 3.0 * sd;
        let from_prediction = dist(l.predicted, bbox.center()) / radius;
        // Or within the search window of where it was last detected (an object that stopped,
        // or whose last detections threw its velocity: its prediction runs away).
        let seen = l.record.trajectory.iter().rev().find(|p| p.detected);
        let from_seen = seen.map_or(f64::INFINITY, |p| {
            dist((p.x, p.y), bbox.center()) / self.search_window
        });
        let near = from_prediction.min(from_seen);
        let reach = seen.is_none_or(|p| self.within_reach(l, p, bbox, frame_idx));
        (near <= 1.0 && reach && colour <= self.params.reid_max_distance).then_some(colour + near)
    }

    /// Whether an object last detected at `seen` can be at `bbox` in frame `frame_idx`: no
    /// farther than its search window plus [`REID_REACH`] times its speed (at least the
    /// search window over [`REID_LEAST_SPEED_FRAMES`]: a standing person may start walking)
    /// for every frame since. A person does not cross the scene in a few frames; the widening
    /// prediction alone (three standard deviations after 13 frames unseen) let one take over
    /// another 240 px away on PETS.
    fn within_reach(
        &self,
        l: &Track,
        seen: &super::records::TrajectoryPoint,
        bbox: &BBox,
        frame_idx: usize,
    ) -> bool {
        let (vx, vy) = l.est.velocity();
        let speed = vx
            .hypot(vy)
            .max(self.search_window / REID_LEAST_SPEED_FRAMES);
        let frames = frame_idx.saturating_sub(seen.frame_idx).max(1) as f64;
        dist((seen.x, seen.y), bbox.center()) <= self.search_window + REID_REACH * speed * frames
    }
}

impl Tracker {
    /// Whether the lost object `l` left through the frame's edge: its last detected box
    /// within [`EDGE_MARGIN`] of an edge of the frame, moving out through it (its prediction
    /// alone says nothing: one occluded for long drifts out). It is gone: a detection entering afterwards, there or
    /// elsewhere, is someone else. (No frame size, `(0, 0)` in
    /// [`crate::params::Resolved::frame`]: never.)
    pub(super) fn left_the_frame(&self, l: &Track) -> bool {
        let (w, h) = self.params.frame();
        if w == 0 || h == 0 {
            return false;
        }
        let Some(seen) = l.record.trajectory.iter().rev().find(|p| p.detected) else {
            return false;
        };
        let b = super::axes::frame_box(self.params.frame_axes, &l.bbox.centered_at(seen.x, seen.y));
        let (w, h) = (w as f64, h as f64);
        let m = EDGE_MARGIN * w.max(h);
        let (vx, vy) = l.est.velocity();
        (b.x <= m && vx < 0.0)
            || (b.y <= m && vy < 0.0)
            || (b.x + b.w >= w - m && vx > 0.0)
            || (b.y + b.h >= h - m && vy > 0.0)
    }
}

/// How near an edge of the frame (a share of its longer side) a box touches it, for
/// [`Tracker::left_the_frame`].
pub const EDGE_MARGIN: f64 = 0.015;

/// How many times its own speed an object unseen can have moved per frame (see
/// [`Tracker::within_reach`]).
pub const REID_REACH: f64 = 2.0;
/// The least speed assumed for an object unseen: its search window over this many frames.
pub const REID_LEAST_SPEED_FRAMES: f64 = 12.0;

/// The earlier object `l` takes in the new one `t` (see the module documentation).
fn merge_into(l: &mut Track, t: Track) {
    let from = t.record.first_frame_idx;
    l.record.trajectory.retain(|p| p.frame_idx < from);
    l.record.trajectory.extend(t.record.trajectory);
    l.record.last_frame_idx = t.record.last_frame_idx;
    l.record.aliases.push(t.record.id);
    l.record.aliases.extend(t.record.aliases);
    l.est = t.est;
    l.predicted = t.predicted;
    l.bbox = t.bbox;
    l.area = t.area;
    l.missed = t.missed;
    l.hidden_in = None;
    l.shapes.extend(t.shapes);
    l.appearance = l.appearance.blend(&t.appearance, 0.5);
}
