//! The [`Editor`]: ground truth under edit, every operation one undoable step.

use super::keyframes::{
    fill_segment, put_keyframe, reinterpolate_around, spread_correction, straighten_object,
    SPREAD_FRAMES,
};
use super::promote::Promoted;
use super::Candidate;
use crate::geometry::BBox;
use crate::ground_truth::{BoxKind, ClipInfo, FrameRange, GroundTruth, GtBox, GtObject, Label};
use crate::{Error, Result};
use std::collections::BTreeMap;

/// One object before and after an edit (`None`: it did not exist).
#[derive(Debug, Clone, PartialEq)]
struct Change {
    id: u32,
    before: Option<GtObject>,
    after: Option<GtObject>,
}

/// One undoable step.
#[derive(Debug, Clone, PartialEq)]
struct Edit {
    name: String,
    changes: Vec<Change>,
    annotated: Option<(Option<FrameRange>, Option<FrameRange>)>,
    /// Steps with the same key in a row are one step (a drag of a box over many pointer moves).
    coalesce: Option<u64>,
}

/// Ground truth being edited, with its undo and redo history.
#[derive(Debug, Clone, Default)]
pub struct Editor {
    objects: BTreeMap<u32, GtObject>,
    clip: Option<ClipInfo>,
    annotated: Option<FrameRange>,
    provenance: Option<String>,
    undo: Vec<Edit>,
    redo: Vec<Edit>,
    revision: u64,
    /// How far corrections spread (frames; see [`Editor::set_spread`]).
    spread: Spread,
}

/// How far in time a correction of a draft spreads ([`Editor::set_spread`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Spread(f64);

impl Default for Spread {
    fn default() -> Self {
        Spread(SPREAD_FRAMES)
    }
}

fn invalid<T>(msg: impl Into<String>) -> Result<T> {
    Err(Error::Invalid(msg.into()))
}

fn check_bbox(b: &BBox) -> Result<()> {
    if ![b.x, b.y, b.w, b.h].iter().all(|v| v.is_finite()) {
        return invalid("the box has a coordinate that is not a finite number");
    }
    if b.w <= 0.0 || b.h <= 0.0 {
        return invalid("the box is empty (zero width or height)");
    }
    Ok(())
}

impl Editor {
    /// Starts editing `gt` (its history is empty).
    pub fn new(gt: GroundTruth) -> Self {
        let mut e = Self {
            clip: gt.clip,
            annotated: gt.annotated,
            provenance: gt.provenance,
            ..Default::default()
        };
        for o in gt.objects {
            e.objects.insert(o.id, o);
        }
        e
    }

    /// Empty ground truth for a clip.
    pub fn for_clip(clip: ClipInfo) -> Self {
        Self::new(GroundTruth {
            clip: Some(clip),
            provenance: Some("labelled in Trafficscope".into()),
            ..Default::default()
        })
    }

    /// The ground truth as it is now (objects sorted by id, boxes by frame).
    pub fn ground_truth(&self) -> GroundTruth {
        GroundTruth {
            clip: self.clip.clone(),
            annotated: self.annotated,
            provenance: self.provenance.clone(),
            objects: self.objects.values().cloned().collect(),
        }
    }

    /// Increases with every change, undo and redo (for autosave and caches).
    pub fn revision(&self) -> u64 {
        self.revision
    }

    pub fn clip(&self) -> Option<&ClipInfo> {
        self.clip.as_ref()
    }

    pub fn object(&self, id: u32) -> Option<&GtObject> {
        self.objects.get(&id)
    }

    pub fn objects(&self) -> impl Iterator<Item = &GtObject> {
        self.objects.values()
    }

    /// The objects with a box in `frame` (1-based), with that box.
    pub fn boxes_at(&self, frame: usize) -> Vec<(&GtObject, &GtBox)> {
        self.objects
            .values()
            .filter_map(|o| o.box_at(frame).map(|b| (o, b)))
            .collect()
    }

    /// The id a new object gets: one more than the largest in use.
    pub fn next_id(&self) -> u32 {
        self.objects.keys().next_back().map_or(1, |&k| k + 1)
    }

    /// The name of the step [`Editor::undo`] would undo.
    pub fn undo_name(&self) -> Option<&str> {
        self.undo.last().map(|e| e.name.as_str())
    }

    pub fn redo_name(&self) -> Option<&str> {
        self.redo.last().map(|e| e.name.as_str())
    }

    pub fn undo_len(&self) -> usize {
        self.undo.len()
    }

    /// How far a correction of a draft spreads to its estimates: its weight at `d` frames is
    /// `exp(-d / frames)` (times the linear fall to the nearest checked box); infinite: no
    /// fading but at checked boxes; 0 (or less, or not a number): no spreading.
    pub fn set_spread(&mut self, frames: f64) {
        self.spread = Spread(if frames.is_nan() {
            0.0
        } else {
            frames.max(0.0)
        });
    }

    fn check_frame(&self, frame: usize) -> Result<()> {
        if frame == 0 {
            return invalid("frame 0: frames are 1-based");
        }
        if let Some(c) = &self.clip {
            if frame > c.frame_count {
                return invalid(format!(
                    "frame {frame} is beyond the clip ({} frames)",
                    c.frame_count
                ));
            }
        }
        Ok(())
    }

    fn get(&self, id: u32) -> Result<&GtObject> {
        match self.objects.get(&id) {
            Some(o) => Ok(o),
            None => invalid(format!("there is no object {id}")),
        }
    }

    /// Applies new versions of objects (`None` removes) as one step named `name`.
    fn commit(&mut self, name: &str, after: Vec<(u32, Option<GtObject>)>, coalesce: Option<u64>) {
        let mut changes = Vec::with_capacity(after.len());
        for (id, new) in after {
            let before = self.objects.get(&id).cloned();
            if before == new {
                continue;
            }
            match &new {
                Some(o) => self.objects.insert(id, o.clone()),
                None => self.objects.remove(&id),
            };
            changes.push(Change {
                id,
                before,
                after: new,
            });
        }
        if changes.is_empty() {
            return;
        }
        self.revision += 1;
        self.redo.clear();
        if let (Some(k), Some(last)) = (coalesce, self.undo.last_mut()) {
            if last.coalesce == Some(k) && last.annotated.is_none() {
                for c in changes {
                    match last.changes.iter_mut().find(|x| x.id == c.id) {
                        Some(x) => x.after = c.after,
                        None => last.changes.push(c),
                    }
                }
                return;
            }
        }
        self.undo.push(Edit {
            name: name.to_string(),
            changes,
            annotated: None,
            coalesce,
        });
    }

    /// Undoes the last step; returns its name.
    pub fn undo(&mut self) -> Option<String> {
        let e = self.undo.pop()?;
        for c in e.changes.iter().rev() {
            match &c.before {
                Some(o) => self.objects.insert(c.id, o.clone()),
                None => self.objects.remove(&c.id),
            };
        }
        if let Some((before, _)) = e.annotated {
            self.annotated = before;
        }
        self.revision += 1;
        let name = e.name.clone();
        self.redo.push(e);
        Some(name)
    }

    /// Redoes the last undone step; returns its name.
    pub fn redo(&mut self) -> Option<String> {
        let e = self.redo.pop()?;
        for c in &e.changes {
            match &c.after {
                Some(o) => self.objects.insert(c.id, o.clone()),
                None => self.objects.remove(&c.id),
            };
        }
        if let Some((_, after)) = e.annotated {
            self.annotated = after;
        }
        self.revision += 1;
        let name = e.name.clone();
        self.undo.push(e);
        Some(name)
    }

    /// A new object with one keyframe box; returns its id.
    pub fn add_object(&mut self, label: Label, frame: usize, bbox: BBox) -> Result<u32> {
        self.check_frame(frame)?;
        check_bbox(&bbox)?;
        let id = self.next_id();
        let mut o = GtObject::new(id, label);
        o.boxes.push(GtBox::keyframe(frame, bbox));
        self.commit("draw a box", vec![(id, Some(o))], None);
        Ok(id)
    }

    /// Places (moves, resizes) the box of object `id` in `frame` as a keyframe, checked, and
    /// recomputes the interpolated boxes next to it. When the object has estimates (the boxes
    /// of a promoted draft, [`GtBox::estimate`]) and a box in `frame` to correct, the correction
    /// spreads to them ([`spread_correction`]): it falls linearly to nothing at the nearest
    /// checked box on either side and fades with time ([`Editor::set_spread`], by default
    /// [`SPREAD_FRAMES`]); so correcting a draft at a few frames corrects the frames around
    /// them. Steps with the same `coalesce` key in a row are one undo step (the spread
    /// included).
    pub fn set_box(
        &mut self,
        id: u32,
        frame: usize,
        bbox: BBox,
        coalesce: Option<u64>,
    ) -> Result<()> {
        self.check_frame(frame)?;
        check_bbox(&bbox)?;
        let mut o = self.get(id)?.clone();
        let before = o.box_at(frame).map(|b| b.bbox);
        put_keyframe(&mut o, frame, bbox);
        if let Some(before) = before {
            spread_correction(&mut o, frame, (&before, &bbox), self.spread.0);
        }
        reinterpolate_around(&mut o, frame);
        o.draft = false;
        self.commit("move or resize a box", vec![(id, Some(o))], coalesce);
        Ok(())
    }

    /// Deletes the box of object `id` in `frame` (the object too when it was its last box).
    pub fn delete_box(&mut self, id: u32, frame: usize) -> Result<()> {
        let mut o = self.get(id)?.clone();
        let Ok(i) = o.boxes.binary_search_by_key(&frame, |b| b.frame) else {
            return invalid(format!("object {id} has no box in frame {frame}"));
        };
        let was_key = o.boxes[i].kind == BoxKind::Keyframe;
        o.boxes.remove(i);
        if was_key {
            // A keyframe between two interpolated runs: one run between its neighbours now.
            let prev = o.boxes[..i]
                .iter()
                .rev()
                .find(|b| b.kind == BoxKind::Keyframe)
                .map(|b| b.frame);
            let next = o.boxes[i..]
                .iter()
                .find(|b| b.kind == BoxKind::Keyframe)
                .map(|b| b.frame);
            if let (Some(a), Some(b)) = (prev, next) {
                let interp_between = o
                    .boxes
                    .iter()
                    .any(|x| x.frame > a && x.frame < b && x.kind == BoxKind::Interpolated);
                if interp_between {
                    fill_segment(&mut o, a, b);
                }
            } else {
                // The first or last keyframe: the interpolated box next to it becomes the new
                // end keyframe (where it is), so no other box is lost.
                let next_box = if prev.is_none() {
                    o.boxes.get_mut(i)
                } else {
                    i.checked_sub(1).and_then(|j| o.boxes.get_mut(j))
                };
                if let Some(b) = next_box {
                    b.kind = BoxKind::Keyframe;
                }
            }
        }
        let new = if o.boxes.is_empty() { None } else { Some(o) };
        self.commit("delete a box", vec![(id, new)], None);
        Ok(())
    }

    /// Deletes an object with all its boxes.
    pub fn delete_object(&mut self, id: u32) -> Result<()> {
        self.get(id)?;
        self.commit("delete an object", vec![(id, None)], None);
        Ok(())
    }

    /// Sets an object's class (or `ignore`).
    pub fn set_label(&mut self, id: u32, label: Label) -> Result<()> {
        let mut o = self.get(id)?.clone();
        o.label = label;
        o.mot_class = None;
        o.draft = false;
        self.commit("change the class", vec![(id, Some(o))], None);
        Ok(())
    }

    /// Marks objects as checked (no longer drafts).
    pub fn accept(&mut self, ids: &[u32]) -> Result<()> {
        let mut after = Vec::new();
        for &id in ids {
            let mut o = self.get(id)?.clone();
            o.draft = false;
            // Checked: a later correction no longer moves its other boxes.
            for b in &mut o.boxes {
                b.estimate = false;
            }
            after.push((id, Some(o)));
        }
        self.commit("accept", after, None);
        Ok(())
    }

    /// Gives object `id` the id `new_id`. When `new_id` is taken, the two are joined
    /// ([`Editor::join`]).
    pub fn set_id(&mut self, id: u32, new_id: u32) -> Result<()> {
        if new_id == 0 {
            return invalid("object ids start at 1");
        }
        if id == new_id {
            return Ok(());
        }
        if self.objects.contains_key(&new_id) {
            return self.join(new_id, id);
        }
        let mut o = self.get(id)?.clone();
        o.id = new_id;
        self.commit("change the id", vec![(id, None), (new_id, Some(o))], None);
        Ok(())
    }

    /// Joins object `other` into `keep`: its boxes become `keep`'s; in a frame where both have
    /// one, a box a person checked wins over an estimate ([`GtBox::estimate`]), then a
    /// keyframe over an interpolated box, and `keep`'s wins otherwise. So a draft's boxes can be
    /// taken for an object already labelled (`keep`): they fill its frames without a box and
    /// replace its estimates, never what was checked, and stay estimates (a correction spreads
    /// to them).
    pub fn join(&mut self, keep: u32, other: u32) -> Result<()> {
        if keep == other {
            return invalid("cannot join an object with itself");
        }
        let mut k = self.get(keep)?.clone();
        let o = self.get(other)?.clone();
        for b in o.boxes {
            match k.boxes.binary_search_by_key(&b.frame, |x| x.frame) {
                Ok(i) => {
                    let rank = |x: &GtBox| (!x.estimate, x.kind == BoxKind::Keyframe);
                    if rank(&b) > rank(&k.boxes[i]) {
                        k.boxes[i] = b;
                    }
                }
                Err(i) => k.boxes.insert(i, b),
            }
        }
        k.draft &= o.draft;
        self.commit(
            "join two objects",
            vec![(other, None), (keep, Some(k))],
            None,
        );
        Ok(())
    }

    /// Splits object `id` at `frame`: its boxes from `frame` on become a new object (same
    /// class); returns the new id.
    pub fn split(&mut self, id: u32, frame: usize) -> Result<u32> {
        let mut o = self.get(id)?.clone();
        let at = o.boxes.partition_point(|b| b.frame < frame);
        if at == 0 || at == o.boxes.len() {
            return invalid(format!(
                "object {id} has no boxes on both sides of frame {frame}: nothing to split"
            ));
        }
        let new_id = self.next_id();
        let mut n = GtObject::new(new_id, o.label);
        n.mot_class = o.mot_class;
        n.draft = o.draft;
        n.boxes = o.boxes.split_off(at);
        // Each part starts and ends on a keyframe.
        for part in [&mut o, &mut n] {
            if let Some(b) = part.boxes.first_mut() {
                b.kind = BoxKind::Keyframe;
            }
            if let Some(b) = part.boxes.last_mut() {
                b.kind = BoxKind::Keyframe;
            }
        }
        self.commit(
            "split an object",
            vec![(id, Some(o)), (new_id, Some(n))],
            None,
        );
        Ok(new_id)
    }

    /// Copies the boxes of `ids` in `frame` to `frame + delta` (as keyframes). With `ids` empty,
    /// every object with a box in `frame` and no keyframe in the target frame. Returns the number
    /// of boxes copied.
    pub fn copy_boxes(&mut self, ids: &[u32], frame: usize, delta: i64) -> Result<usize> {
        let target = frame as i64 + delta;
        if target < 1 {
            return invalid("there is no frame before the first");
        }
        let target = target as usize;
        self.check_frame(target)?;
        let all = ids.is_empty();
        let chosen: Vec<u32> = if all {
            self.objects
                .values()
                .filter(|o| o.box_at(frame).is_some())
                .filter(|o| o.box_at(target).is_none_or(|b| b.kind != BoxKind::Keyframe))
                .map(|o| o.id)
                .collect()
        } else {
            ids.to_vec()
        };
        let mut after = Vec::new();
        for id in chosen {
            let mut o = self.get(id)?.clone();
            let Some(b) = o.box_at(frame).copied() else {
                return invalid(format!("object {id} has no box in frame {frame}"));
            };
            put_keyframe(&mut o, target, b.bbox);
            reinterpolate_around(&mut o, target);
            o.draft = false;
            after.push((id, Some(o)));
        }
        let n = after.len();
        self.commit(
            if delta == 1 {
                "copy to the next frame"
            } else {
                "copy boxes"
            },
            after,
            None,
        );
        Ok(n)
    }

    /// Copies the box of `id` in `frame` to the next `n` frames (or the previous `-n`), as
    /// keyframes, stopping at the clip's ends. Returns the number of frames filled.
    pub fn propagate(&mut self, id: u32, frame: usize, n: i64) -> Result<usize> {
        let mut o = self.get(id)?.clone();
        let Some(b) = o.box_at(frame).copied() else {
            return invalid(format!("object {id} has no box in frame {frame}"));
        };
        let last = self.clip.as_ref().map_or(usize::MAX, |c| c.frame_count);
        let mut filled = 0;
        let step: i64 = if n >= 0 { 1 } else { -1 };
        let mut f = frame as i64;
        for _ in 0..n.unsigned_abs() {
            f += step;
            if f < 1 || f as usize > last {
                break;
            }
            put_keyframe(&mut o, f as usize, b.bbox);
            filled += 1;
        }
        o.draft = false;
        self.commit("propagate a box", vec![(id, Some(o))], None);
        Ok(filled)
    }

    /// Puts the boxes that following object `id` found (see [`super::follow`]) into it, one
    /// undoable step, and marks it a draft (to check and accept). They are estimates, like
    /// interpolated boxes: kind [`BoxKind::Interpolated`], never replacing a keyframe, so that
    /// correcting one (it becomes a keyframe) re-fits the estimates between it and the keyframe
    /// before it. Frames outside the clip are refused. Returns the number of boxes placed.
    pub fn place_followed(&mut self, id: u32, boxes: &[(usize, BBox)]) -> Result<usize> {
        let mut o = self.get(id)?.clone();
        let last = self.clip.as_ref().map_or(usize::MAX, |c| c.frame_count);
        for &(f, b) in boxes {
            if f == 0 || f > last || !(b.w > 0.0 && b.h > 0.0) {
                return invalid(format!("object {id}: no box can go in frame {f}"));
            }
            match o.boxes.binary_search_by_key(&f, |x| x.frame) {
                Ok(i) if o.boxes[i].kind == BoxKind::Keyframe => {}
                Ok(i) => o.boxes[i].bbox = b,
                Err(i) => {
                    // (not marked as estimates: a correction of a followed box re-fits the
                    // boxes since the keyframe before it, which `labelling_effort` measured
                    // better than spreading it)
                    let mut g = GtBox::keyframe(f, b);
                    g.kind = BoxKind::Interpolated;
                    o.boxes.insert(i, g);
                }
            }
        }
        if !boxes.is_empty() {
            o.draft = true;
            self.commit("follow the object", vec![(id, Some(o))], None);
        }
        Ok(boxes.len())
    }

    /// Fills the frames between consecutive keyframes of `ids` (all objects when empty) with
    /// interpolated boxes. Returns the number of boxes the objects have gained.
    pub fn interpolate(&mut self, ids: &[u32]) -> Result<usize> {
        let chosen: Vec<u32> = if ids.is_empty() {
            self.objects.keys().copied().collect()
        } else {
            ids.to_vec()
        };
        let mut after = Vec::new();
        let mut gained = 0;
        for id in chosen {
            let mut o = self.get(id)?.clone();
            let before = o.boxes.len();
            o.fill_interpolated();
            gained += o.boxes.len().saturating_sub(before);
            after.push((id, Some(o)));
        }
        self.commit("interpolate", after, None);
        Ok(gained)
    }

    /// Straightens object `id` between its first and last box: those two stay, as keyframes,
    /// and every frame between gets an interpolated box, the keyframes between and the gaps
    /// included. A draft from a noisy track (or one that lost the object for a few frames)
    /// becomes a straight line, to correct at its ends. Returns the number of boxes between.
    pub fn straighten(&mut self, id: u32) -> Result<usize> {
        let mut o = self.get(id)?.clone();
        let n = straighten_object(&mut o);
        if n > 0 {
            o.draft = false;
            self.commit("straighten", vec![(id, Some(o))], None);
        }
        Ok(n)
    }

    /// Straightens every draft (as [`Editor::straighten`] does one object), as one undoable
    /// step; they stay drafts, to check and accept. Right after promoting a window's tracks
    /// this turns each noisy draft into the line between its ends, so that correcting its ends
    /// corrects it all. Returns the number of drafts changed.
    pub fn straighten_drafts(&mut self) -> usize {
        let mut after = Vec::new();
        for o in self.objects.values().filter(|o| o.draft) {
            let mut o = o.clone();
            let before = o.boxes.clone();
            straighten_object(&mut o);
            if o.boxes != before {
                after.push((o.id, Some(o)));
            }
        }
        let n = after.len();
        if n > 0 {
            self.commit("straighten every draft", after, None);
        }
        n
    }

    /// Adds the pipeline's boxes as draft objects (one per source id), leaving out boxes that
    /// overlap a ground-truth box of the same frame (IoU ≥ [`PROMOTE_SKIP_IOU`]). Returns the
    /// new ids.
    pub fn promote(&mut self, candidates: &[Candidate]) -> Result<Vec<u32>> {
        let linked = self.promote_into(candidates, &BTreeMap::new())?;
        Ok(linked
            .into_iter()
            .filter(|l| !l.extended)
            .map(|l| l.id)
            .collect())
    }

    /// [`Editor::promote`], except that a candidate whose source id `into` maps to an existing
    /// object (a draft promoted from it before, or the object selected) extends that object (its frames that have no box yet) instead of becoming a new
    /// object: promoting a track frame by frame, or window by window, makes one object. One
    /// undoable step; returns what each candidate that added a box became.
    pub fn promote_into(
        &mut self,
        candidates: &[Candidate],
        into: &BTreeMap<u32, u32>,
    ) -> Result<Vec<Promoted>> {
        let frames = self.clip.as_ref().map(|c| c.frame_count);
        let (after, out) = super::promote::promote_objects(
            &self.objects,
            frames,
            self.next_id(),
            candidates,
            into,
        )?;
        self.commit("promote the pipeline's results", after, None);
        Ok(out)
    }

    /// Replaces all objects by those of `gt` (an import), as one undoable step; the clip stays.
    pub fn replace_objects(&mut self, gt: &GroundTruth) {
        let mut after: Vec<(u32, Option<GtObject>)> =
            self.objects.keys().map(|&id| (id, None)).collect();
        for o in &gt.objects {
            after.retain(|(id, _)| *id != o.id);
            after.push((o.id, Some(o.clone())));
        }
        self.commit("import labels", after, None);
    }

    /// Sets the range of labelled frames (undoable).
    pub fn set_annotated(&mut self, range: Option<FrameRange>) {
        if range == self.annotated {
            return;
        }
        let before = self.annotated;
        self.annotated = range;
        self.revision += 1;
        self.redo.clear();
        self.undo.push(Edit {
            name: "set the labelled frames".into(),
            changes: Vec::new(),
            annotated: Some((before, range)),
            coalesce: None,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::labelling::*;

    fn clip() -> ClipInfo {
        ClipInfo {
            file_name: "a.mp4".into(),
            frame_count: 100,
            width: 320,
            height: 240,
        }
    }

    fn b(x: f64) -> BBox {
        BBox::new(x, 10.0, 20.0, 30.0)
    }

    #[test]
    fn draw_change_class_undo_redo() {
        let mut e = Editor::for_clip(clip());
        let id = e.add_object(Label::Car, 5, b(1.0)).unwrap();
        assert_eq!(id, 1);
        e.set_label(id, Label::Pedestrian).unwrap();
        assert_eq!(e.object(id).unwrap().label, Label::Pedestrian);
        assert_eq!(e.undo().as_deref(), Some("change the class"));
        assert_eq!(e.object(id).unwrap().label, Label::Car);
        assert_eq!(e.undo().as_deref(), Some("draw a box"));
        assert!(e.object(id).is_none());
        assert!(e.undo().is_none());
        e.redo();
        e.redo();
        assert_eq!(e.object(id).unwrap().label, Label::Pedestrian);
        assert!(e.redo().is_none());
        // A new edit after an undo drops the redo history.
        e.undo();
        e.add_object(Label::Bike, 6, b(2.0)).unwrap();
        assert!(e.redo_name().is_none());
    }

    #[test]
    fn bad_edits_are_refused_and_change_nothing() {
        let mut e = Editor::for_clip(clip());
        assert!(e.add_object(Label::Car, 0, b(1.0)).is_err());
        assert!(e.add_object(Label::Car, 101, b(1.0)).is_err());
        assert!(e
            .add_object(Label::Car, 1, BBox::new(1.0, 1.0, 0.0, 3.0))
            .is_err());
        assert!(e
            .add_object(Label::Car, 1, BBox::new(f64::NAN, 1.0, 2.0, 3.0))
            .is_err());
        assert!(e.set_label(7, Label::Car).is_err());
        assert!(e.delete_box(7, 1).is_err());
        assert_eq!(e.revision(), 0);
        assert_eq!(e.undo_len(), 0);
    }

    #[test]
    fn interpolation_between_keyframes_and_editing_it() {
        let mut e = Editor::for_clip(clip());
        let id = e.add_object(Label::Car, 10, b(0.0)).unwrap();
        e.set_box(id, 20, b(100.0), None).unwrap();
        assert_eq!(e.interpolate(&[id]).unwrap(), 9);
        let o = e.object(id).unwrap();
        let mid = o.box_at(15).unwrap();
        assert_eq!(mid.kind, BoxKind::Interpolated);
        assert!((mid.bbox.x - 50.0).abs() < 1e-9);
        // Moving the last keyframe recomputes the run.
        e.set_box(id, 20, b(200.0), None).unwrap();
        assert!((e.object(id).unwrap().box_at(15).unwrap().bbox.x - 100.0).abs() < 1e-9);
        // Editing an interpolated box makes it a keyframe; both sides follow it.
        e.set_box(id, 15, b(0.0), None).unwrap();
        let o = e.object(id).unwrap();
        assert_eq!(o.box_at(15).unwrap().kind, BoxKind::Keyframe);
        assert!((o.box_at(12).unwrap().bbox.x).abs() < 1e-9);
        assert!((o.box_at(18).unwrap().bbox.x - 120.0).abs() < 1e-9);
        // Deleting that keyframe gives one run between its neighbours again.
        e.delete_box(id, 15).unwrap();
        let o = e.object(id).unwrap();
        assert_eq!(o.box_at(15).unwrap().kind, BoxKind::Interpolated);
        assert!((o.box_at(15).unwrap().bbox.x - 100.0).abs() < 1e-9);
        assert_eq!(o.boxes.len(), 11);
    }

    #[test]
    fn deleting_an_end_keyframe_keeps_the_interpolated_boxes() {
        let mut e = Editor::for_clip(clip());
        let id = e.add_object(Label::Car, 10, b(0.0)).unwrap();
        e.set_box(id, 20, b(100.0), None).unwrap();
        e.interpolate(&[id]).unwrap();
        e.delete_box(id, 10).unwrap();
        let o = e.object(id).unwrap();
        assert_eq!(o.boxes.len(), 10);
        assert_eq!(o.boxes[0].frame, 11);
        assert_eq!(o.boxes[0].kind, BoxKind::Keyframe);
        assert!((o.boxes[0].bbox.x - 10.0).abs() < 1e-9);
        e.delete_box(id, 20).unwrap();
        let o = e.object(id).unwrap();
        assert_eq!(o.boxes.len(), 9);
        assert_eq!(o.boxes.last().unwrap().kind, BoxKind::Keyframe);
        assert!((o.boxes.last().unwrap().bbox.x - 90.0).abs() < 1e-9);
    }

    #[test]
    fn a_gap_without_interpolation_stays_a_gap() {
        let mut e = Editor::for_clip(clip());
        let id = e.add_object(Label::Car, 10, b(0.0)).unwrap();
        e.set_box(id, 20, b(100.0), None).unwrap();
        e.set_box(id, 20, b(50.0), None).unwrap();
        assert_eq!(e.object(id).unwrap().boxes.len(), 2);
    }

    #[test]
    fn straightening_drops_the_keyframes_between_and_fills_the_gaps() {
        let mut e = Editor::for_clip(clip());
        let id = e.add_object(Label::Car, 10, b(0.0)).unwrap();
        // A noisy keyframe off the line, and a gap (frames 16 to 19) with no box.
        e.set_box(id, 12, b(60.0), None).unwrap();
        e.set_box(id, 15, b(50.0), None).unwrap();
        e.set_box(id, 20, b(100.0), None).unwrap();
        assert_eq!(e.straighten(id).unwrap(), 9);
        let o = e.object(id).unwrap();
        assert_eq!(o.boxes.len(), 11);
        let keys: Vec<usize> = o.keyframe_frames().collect();
        assert_eq!(keys, vec![10, 20]);
        assert!((o.box_at(12).unwrap().bbox.x - 20.0).abs() < 1e-9);
        assert!((o.box_at(17).unwrap().bbox.x - 70.0).abs() < 1e-9);
        // Correcting an end re-fits the whole line; undo gives the keyframes back.
        e.set_box(id, 20, b(200.0), None).unwrap();
        assert!((e.object(id).unwrap().box_at(15).unwrap().bbox.x - 100.0).abs() < 1e-9);
        e.undo();
        assert_eq!(e.undo().as_deref(), Some("straighten"));
        assert_eq!(e.object(id).unwrap().box_at(12).unwrap().bbox.x, 60.0);
        assert!(e.object(id).unwrap().box_at(17).is_none());
        // One box, or two next to each other: nothing between to straighten.
        let one = e.add_object(Label::Car, 1, b(0.0)).unwrap();
        assert_eq!(e.straighten(one).unwrap(), 0);
        assert!(e.straighten(99).is_err());
    }

    #[test]
    fn straightening_every_draft_keeps_them_drafts_and_leaves_the_rest() {
        let mut e = Editor::for_clip(clip());
        let c = |frames: &[(usize, f64)]| crate::labelling::Candidate {
            source_id: 1,
            label: Label::Car,
            boxes: frames.iter().map(|&(f, x)| (f, b(x))).collect(),
        };
        // A noisy draft (its middle box far off the line), and a labelled object.
        let ids = e
            .promote(&[c(&[(10, 0.0), (11, 60.0), (12, 20.0), (14, 40.0)])])
            .unwrap();
        let mine = e.add_object(Label::Car, 30, b(0.0)).unwrap();
        e.set_box(mine, 31, b(90.0), None).unwrap();
        e.set_box(mine, 32, b(20.0), None).unwrap();
        let before = e.object(mine).unwrap().clone();
        assert_eq!(e.straighten_drafts(), 1);
        let o = e.object(ids[0]).unwrap();
        assert!(o.draft);
        assert_eq!(o.boxes.len(), 5);
        let keys: Vec<usize> = o.keyframe_frames().collect();
        assert_eq!(keys, vec![10, 14]);
        assert!((o.box_at(11).unwrap().bbox.x - 10.0).abs() < 1e-9);
        assert!((o.box_at(13).unwrap().bbox.x - 30.0).abs() < 1e-9);
        assert_eq!(e.object(mine), Some(&before));
        // Nothing left to straighten: no step; one undo gives the draft's boxes back.
        assert_eq!(e.straighten_drafts(), 0);
        assert_eq!(e.undo().as_deref(), Some("straighten every draft"));
        assert_eq!(e.object(ids[0]).unwrap().box_at(11).unwrap().bbox.x, 60.0);
    }

    #[test]
    fn a_drag_is_one_undo_step() {
        let mut e = Editor::for_clip(clip());
        let id = e.add_object(Label::Car, 1, b(0.0)).unwrap();
        for x in 1..20 {
            e.set_box(id, 1, b(x as f64), Some(42)).unwrap();
        }
        e.set_box(id, 1, b(99.0), Some(43)).unwrap();
        assert_eq!(e.undo_len(), 3);
        e.undo();
        assert_eq!(e.object(id).unwrap().box_at(1).unwrap().bbox.x, 19.0);
        e.undo();
        assert_eq!(e.object(id).unwrap().box_at(1).unwrap().bbox.x, 0.0);
    }

    #[test]
    fn join_split_and_change_id() {
        let mut e = Editor::for_clip(clip());
        let a = e.add_object(Label::Car, 1, b(0.0)).unwrap();
        e.propagate(a, 1, 4).unwrap();
        let c = e.add_object(Label::Car, 8, b(50.0)).unwrap();
        e.join(a, c).unwrap();
        assert!(e.object(c).is_none());
        let frames: Vec<usize> = e.object(a).unwrap().boxes.iter().map(|x| x.frame).collect();
        assert_eq!(frames, vec![1, 2, 3, 4, 5, 8]);
        let n = e.split(a, 4).unwrap();
        assert_eq!(n, 2);
        assert_eq!(e.object(a).unwrap().boxes.len(), 3);
        assert_eq!(e.object(n).unwrap().boxes.first().unwrap().frame, 4);
        assert!(e.split(a, 1).is_err(), "nothing before frame 1");
        e.set_id(n, 9).unwrap();
        assert!(e.object(n).is_none());
        assert_eq!(e.object(9).unwrap().boxes.len(), 3);
        // Changing to a taken id joins.
        e.set_id(9, a).unwrap();
        assert_eq!(e.object(a).unwrap().boxes.len(), 6);
        for _ in 0..3 {
            e.undo();
        }
        // Back to just after the join.
        assert_eq!(e.object(a).unwrap().boxes.len(), 6);
        assert!(e.object(c).is_none());
        e.undo();
        assert_eq!(e.object(c).unwrap().boxes.len(), 1);
    }

    #[test]
    fn copy_to_next_frame_and_propagate_backwards() {
        let mut e = Editor::for_clip(clip());
        let a = e.add_object(Label::Car, 99, b(0.0)).unwrap();
        let c = e.add_object(Label::Bike, 99, b(60.0)).unwrap();
        assert_eq!(e.copy_boxes(&[], 99, 1).unwrap(), 2);
        assert!(e.object(c).unwrap().box_at(100).is_some());
        assert!(e.copy_boxes(&[a], 100, 1).is_err(), "no frame 101");
        assert_eq!(e.propagate(a, 99, -200).unwrap(), 98);
        assert_eq!(e.object(a).unwrap().boxes.len(), 100);
    }

    #[test]
    fn promote_skips_what_is_labelled_and_marks_drafts() {
        let mut e = Editor::for_clip(clip());
        e.add_object(Label::Car, 1, b(0.0)).unwrap();
        let cands = vec![
            Candidate {
                source_id: 7,
                label: Label::Pedestrian,
                boxes: vec![(1, b(1.0)), (2, b(2.0))],
            },
            Candidate {
                source_id: 8,
                label: Label::Car,
                boxes: vec![(1, b(150.0))],
            },
        ];
        let ids = e.promote(&cands).unwrap();
        assert_eq!(ids, vec![2, 3]);
        let p = e.object(2).unwrap();
        assert!(p.draft);
        assert_eq!(p.boxes.len(), 1, "frame 1 is labelled already");
        e.set_label(3, Label::Bike).unwrap();
        assert!(!e.object(3).unwrap().draft, "an edit accepts a draft");
        e.accept(&[2]).unwrap();
        assert!(!e.object(2).unwrap().draft);
        e.undo();
        e.undo();
        e.undo();
        assert_eq!(e.objects().count(), 1);
    }

    #[test]
    fn a_track_over_an_object_labelled_by_hand_extends_it() {
        let mut e = Editor::for_clip(clip());
        // A car boxed by hand in frame 1; its track over frames 1–3, and another car's.
        e.add_object(Label::Car, 1, b(0.0)).unwrap();
        let cands = vec![
            Candidate {
                source_id: 7,
                label: Label::Car,
                boxes: vec![(1, b(1.0)), (2, b(2.0)), (3, b(3.0))],
            },
            Candidate {
                source_id: 8,
                label: Label::Car,
                boxes: vec![(1, b(150.0)), (2, b(151.0))],
            },
        ];
        let got = e.promote_into(&cands, &BTreeMap::new()).unwrap();
        assert_eq!(got.len(), 2);
        assert_eq!((got[0].id, got[0].extended), (1, true), "{got:?}");
        assert_eq!((got[1].id, got[1].extended), (2, false), "{got:?}");
        let o = e.object(1).unwrap();
        assert!(!o.draft, "the object stays the labeller's");
        assert_eq!(o.boxes.len(), 3);
        let hand = o.box_at(1).unwrap();
        assert!(
            !hand.estimate && hand.bbox == b(0.0),
            "the hand-drawn box stays"
        );
        assert!(o.box_at(2).unwrap().estimate && o.box_at(3).unwrap().estimate);
        // One undo takes the whole promotion back.
        e.undo();
        assert_eq!(e.objects().count(), 1);
        assert_eq!(e.object(1).unwrap().boxes.len(), 1);
    }

    #[test]
    fn promoted_tracks_keep_keyframes_only_where_interpolation_is_off() {
        let mut o = GtObject::new(1, Label::Car);
        // Straight for frames 1..=10, a turn at 10, straight again to 20; a gap, then 30..=32.
        for f in 1..=20usize {
            let x = if f <= 10 { f as f64 * 5.0 } else { 50.0 };
            let y = if f <= 10 {
                10.0
            } else {
                10.0 + (f - 10) as f64 * 5.0
            };
            o.boxes
                .push(GtBox::keyframe(f, BBox::new(x, y, 20.0, 20.0)));
        }
        for f in 30..=32usize {
            o.boxes
                .push(GtBox::keyframe(f, BBox::new(100.0, 100.0, 20.0, 20.0)));
        }
        let before = o.clone();
        simplify_keyframes(&mut o, 0.9);
        let keys: Vec<usize> = o.keyframe_frames().collect();
        // The ends of each run, and the turn (frame 10 or a neighbour), nothing else.
        assert!(keys.len() <= 6, "{keys:?}");
        for k in [1, 20, 30, 32] {
            assert!(keys.contains(&k), "{keys:?}");
        }
        assert!(keys.iter().any(|k| (9..=11).contains(k)), "{keys:?}");
        assert_eq!(o.boxes.len(), before.boxes.len(), "no box added or lost");
        for (a, b) in o.boxes.iter().zip(&before.boxes) {
            assert!(a.bbox.iou(&b.bbox) >= 0.9, "{a:?} {b:?}");
        }
        // Through the editor: promoted drafts are simplified, and correcting a box spreads the
        // correction to the estimates, fading with time when nothing on that side is checked.
        let mut e = Editor::for_clip(clip());
        let cand = Candidate {
            source_id: 3,
            label: Label::Car,
            boxes: before.boxes.iter().map(|b| (b.frame, b.bbox)).collect(),
        };
        let id = e.promote(&[cand]).unwrap()[0];
        let o = e.object(id).unwrap().clone();
        assert_eq!(o.box_at(5).unwrap().kind, BoxKind::Interpolated);
        assert!(o.boxes.iter().all(|b| b.estimate));
        e.set_box(id, 1, BBox::new(0.0, 10.0, 20.0, 20.0), None)
            .unwrap();
        let o = e.object(id).unwrap();
        let want = 25.0 - 5.0 * (-4.0 / SPREAD_FRAMES).exp();
        let x5 = o.box_at(5).unwrap().bbox.x;
        assert!((x5 - want).abs() < 1e-9, "{x5} {want}");
        assert!(!o.box_at(1).unwrap().estimate);
        assert!(o.box_at(5).unwrap().estimate);
    }

    #[test]
    fn a_correction_spreads_to_the_estimates_and_undoes_in_one_step() {
        let mut e = Editor::for_clip(clip());
        // Not fading with time: the draft re-fitted between the boxes corrected.
        e.set_spread(f64::INFINITY);
        // A draft 30 px too far right and 20 % too wide all along (a blob with its shadow),
        // jittering by a pixel from frame to frame.
        let truth = |f: usize| BBox::new(2.0 * f as f64, 50.0, 20.0, 40.0);
        let blob = |f: usize| {
            let t = truth(f);
            let jitter = if f.is_multiple_of(2) { 1.0 } else { -1.0 };
            BBox::new(t.x + 28.0 + jitter, t.y, t.w * 1.2, t.h)
        };
        let cand = Candidate {
            source_id: 1,
            label: Label::Pedestrian,
            boxes: (10..=30).map(|f| (f, blob(f))).collect(),
        };
        let id = e.promote(std::slice::from_ref(&cand)).unwrap()[0];
        let steps = e.undo_len();
        let original = e.object(id).unwrap().clone();
        // Correct the first box: the next ones move nearly as much (nothing checked after).
        assert!(original.box_at(12).unwrap().bbox.iou(&truth(12)) < 0.2);
        e.set_box(id, 10, truth(10), None).unwrap();
        let o = e.object(id).unwrap();
        assert!(o.box_at(12).unwrap().bbox.iou(&truth(12)) > 0.7);
        // Correct the last: between the two checked boxes every estimate is right.
        e.set_box(id, 30, truth(30), None).unwrap();
        let o = e.object(id).unwrap();
        for f in 10..=30 {
            let iou = o.box_at(f).unwrap().bbox.iou(&truth(f));
            assert!(iou > 0.8, "frame {f}: IoU {iou}");
        }
        for f in [10, 30] {
            assert!(!o.box_at(f).unwrap().estimate);
            assert_eq!(o.box_at(f).unwrap().bbox, truth(f));
        }
        // A checked box stays where it was put when another is corrected.
        e.set_box(id, 20, truth(20), None).unwrap();
        assert_eq!(e.object(id).unwrap().box_at(10).unwrap().bbox, truth(10));
        // Each correction is one step, its spread with it.
        assert_eq!(e.undo_len(), steps + 3);
        e.undo();
        e.undo();
        e.undo();
        assert_eq!(e.object(id), Some(&original));
        // A drag is one step too, and spreads as its end would at once.
        for k in 1..=10 {
            let t = truth(10);
            let b = blob(10);
            let at = k as f64 / 10.0;
            let mid = BBox::new(b.x + (t.x - b.x) * at, b.y, b.w + (t.w - b.w) * at, b.h);
            e.set_box(id, 10, mid, Some(7)).unwrap();
        }
        assert_eq!(e.undo_len(), steps + 1);
        let dragged = e.object(id).unwrap().box_at(20).unwrap().bbox;
        e.undo();
        e.set_box(id, 10, truth(10), None).unwrap();
        let once = e.object(id).unwrap().box_at(20).unwrap().bbox;
        assert!(dragged.iou(&once) > 0.999, "{dragged:?} {once:?}");
        // By default the correction fades with time: exp(-d / SPREAD_FRAMES) at d frames.
        let mut e = Editor::for_clip(clip());
        let id = e.promote(&[cand]).unwrap()[0];
        let x = |e: &Editor, f: usize| e.object(id).unwrap().box_at(f).unwrap().bbox.center().0;
        let (x11, x30) = (x(&e, 11), x(&e, 30));
        let shift = truth(10).center().0 - blob(10).center().0;
        e.set_box(id, 10, truth(10), None).unwrap();
        for (f, before) in [(11, x11), (30, x30)] {
            let want = shift * (-((f - 10) as f64) / SPREAD_FRAMES).exp();
            assert!((x(&e, f) - before - want).abs() < 1e-6, "frame {f}");
        }
        e.set_spread(0.0);
        let x12 = x(&e, 12);
        e.set_box(id, 11, truth(11), None).unwrap();
        assert_eq!(x(&e, 12), x12, "no spreading");
    }

    #[test]
    fn accepted_drafts_and_boxes_drawn_by_hand_do_not_spread() {
        let mut e = Editor::for_clip(clip());
        let cand = Candidate {
            source_id: 1,
            label: Label::Car,
            boxes: (1..=5)
                .map(|f| (f, b(f as f64 * 7.0 + (f % 2) as f64 * 3.0)))
                .collect(),
        };
        let id = e.promote(&[cand]).unwrap()[0];
        e.accept(&[id]).unwrap();
        let before = e.object(id).unwrap().clone();
        e.set_box(id, 3, b(100.0), None).unwrap();
        let o = e.object(id).unwrap();
        for f in [1, 5] {
            assert_eq!(o.box_at(f), before.box_at(f));
        }
        // Drawn by hand: keyframes and interpolation as before.
        let mine = e.add_object(Label::Car, 10, b(0.0)).unwrap();
        e.set_box(mine, 20, b(100.0), None).unwrap();
        e.interpolate(&[mine]).unwrap();
        e.set_box(mine, 10, b(50.0), None).unwrap();
        let o = e.object(mine).unwrap();
        assert_eq!(o.box_at(20).unwrap().bbox, b(100.0));
        assert!((o.box_at(15).unwrap().bbox.x - 75.0).abs() < 1e-9);
    }

    #[test]
    fn ground_truth_round_trips_through_the_project_file() {
        let mut e = Editor::for_clip(clip());
        let a = e.add_object(Label::Car, 3, b(0.0)).unwrap();
        e.set_box(a, 6, b(30.0), None).unwrap();
        e.interpolate(&[]).unwrap();
        e.promote(&[Candidate {
            source_id: 1,
            label: Label::Bike,
            boxes: vec![(4, b(200.0))],
        }])
        .unwrap();
        let gt = e.ground_truth();
        let text = crate::ground_truth::json::to_string(&gt).unwrap();
        let back = crate::ground_truth::json::parse(std::path::Path::new("x.json"), &text).unwrap();
        assert_eq!(back, gt);
        assert!(back.objects[1].draft);
    }
}
