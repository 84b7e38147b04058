//! How much work labelling a window of frames takes, from scratch versus promote-and-correct and
//! propagate-and-correct, counted in user actions (a drag, a click, a key press) of the app's
//! label mode, with a breakdown per kind of edit.
//!
//! A scripted labeller reproduces known ground truth (PETS 2009 S2L1 `gt.txt`) over a window of
//! `vtest.avi`, with the same editor operations the app's label mode calls
//! ([`trafficscope::labelling::Editor`]), counting the actions a person would make for each:
//!
//! - **from scratch**: per object, draw its box in its first frame of the window (1 drag), select
//!   it and draw its box in its last frame (1 click + 1 Shift+drag), interpolate (1 key), then in
//!   each frame between, correct the box when it is off (IoU < TOLERANCE with the truth: 1 drag;
//!   the correction becomes a keyframe and the interpolation around it follows);
//! - **promote-and-correct**: promote the pipeline's tracks in the window (set the window: 1 drag
//!   on the timeline strip; Shift+R: 1 key). The labeller sees the drafts and the truth: each
//!   draft is given to a truth object (pairs by IoU summed over the frames, greatest first, one
//!   draft per object; then each draft left to the object it overlaps most, as a fragment to
//!   join); a draft overlapping no object is deleted (1 click + Shift+Delete). Per truth object
//!   the labeller then does whichever costs fewest actions (then seconds) of: keeping its k best
//!   drafts (k ≥ 1; the others deleted, 1 click + Shift+Delete each) — select the first (1
//!   click, when it needs any edit), join the others into it (Shift+click each), fix its class
//!   (1 key), correct or draw its first and last boxes (Shift+drag each), either interpolate
//!   the frames with no box (I) or, as a variant, first delete its boxes outside the object's
//!   span (1 click + 1 key each) and straighten it between its ends (Ctrl+I: the keyframes
//!   between dropped), correct each box still off (1 drag), delete its boxes where the object
//!   is not (1 click + 1 key) — or deleting all its drafts and drawing it as from scratch (the
//!   class of new boxes set once: 1 key). Then the drafts left are accepted (Shift+Enter).
//!   Every choice is simulated with the editor's operations and checked like the others.
//!
//! - **propagate-and-correct** (a row per way of following, see
//!   `trafficscope::labelling::follow`): per object, draw its box in its first frame of the
//!   window (1 drag), propagate it to the end of the window with F (1 key: the box follows the
//!   object; the boxes land as estimates of a draft); in its last frame, correct the box when it
//!   is off (1 drag: the estimates before it re-fit, as interpolated boxes do), and where the
//!   following lost it interpolate (I: 1 key); then correct each box still off (1 drag); delete
//!   a box where the object is not (1 click + 1 key); then accept all drafts (Shift+Enter).
//!
//! All then step through the window's frames to check them (1 key per frame). The result is
//! checked against the truth (every box within TOLERANCE, one id per truth object, classes right)
//! and written as the project's JSON, so that `trafficscope eval` can score the pipeline on it.
//!
//! ```text
//! cargo run --release --example labelling_effort -- VIDEO GROUND_TRUTH FIRST COUNT [OUT.json]
//! cargo run --release --example labelling_effort -- ../shared/data/pets2009-s2l1/vtest.avi \
//!     ../shared/data/pets2009-s2l1/gt.txt 101 10 /tmp/labelled.json
//! ```

use std::collections::BTreeMap;
use std::path::PathBuf;
use trafficscope::analysis::{AnalysisEvent, AnalysisHandle, AnalysisStore};
use trafficscope::geometry::BBox;
use trafficscope::ground_truth::{self, FrameRange, GroundTruth, Label};
use trafficscope::labelling::{self, Editor};

/// A box counts as right when its IoU with the truth is at least this.
const TOLERANCE: f64 = 0.8;

#[derive(Default, Debug, Clone)]
struct Actions {
    drags: u32,
    clicks: u32,
    keys: u32,
    /// Actions per kind of edit, for the breakdown.
    kinds: BTreeMap<&'static str, u32>,
}

impl Actions {
    /// Counts one edit of `kind` made of these drags, clicks and keys.
    fn count(&mut self, kind: &'static str, drags: u32, clicks: u32, keys: u32) {
        self.drags += drags;
        self.clicks += clicks;
        self.keys += keys;
        *self.kinds.entry(kind).or_default() += drags + clicks + keys;
    }
    fn total(&self) -> u32 {
        self.drags + self.clicks + self.keys
    }
    /// Seconds at 2.5 s per drag (aim, draw) and 0.6 s per click or key.
    fn seconds(&self) -> f64 {
        2.5 * self.drags as f64 + 0.6 * (self.clicks + self.keys) as f64
    }
}

/// The truth: per object id, its label and its boxes in the window.
type Truth = BTreeMap<u32, (Label, BTreeMap<usize, BBox>)>;

fn truth_of(gt: &GroundTruth, w: FrameRange) -> Truth {
    let mut t = Truth::new();
    for o in &gt.objects {
        for b in &o.boxes {
            if w.contains(b.frame) && !o.is_ignore(b) {
                t.entry(o.id)
                    .or_insert_with(|| (o.label, BTreeMap::new()))
                    .1
                    .insert(b.frame, b.bbox);
            }
        }
    }
    t
}

/// Draws one object's run of boxes with keyframes and interpolation; returns its id.
fn draw_run(
    e: &mut Editor,
    label: Label,
    boxes: &BTreeMap<usize, BBox>,
    into: Option<u32>,
    a: &mut Actions,
) -> u32 {
    let (&f0, &b0) = boxes.iter().next().unwrap();
    let (&f1, &b1) = boxes.iter().next_back().unwrap();
    let id = match into {
        Some(id) => {
            a.count("select, draw a box (Shift+drag)", 1, 1, 0);
            e.set_box(id, f0, b0, None).unwrap();
            id
        }
        None => {
            a.count("draw a new object (drag)", 1, 0, 0);
            let id = e.add_object(label, f0, b0).unwrap();
            if label != Label::Pedestrian {
                // The new object is selected: one key sets its class.
                a.count("class of the new object (key)", 0, 0, 1);
            }
            id
        }
    };
    if f1 != f0 {
        a.count("select, draw the last box (Shift+drag)", 1, 1, 0);
        e.set_box(id, f1, b1, None).unwrap();
        a.count("interpolate (I)", 0, 0, 1);
        e.interpolate(&[id]).unwrap();
    }
    correct(e, id, boxes, a);
    id
}

/// Corrects, frame by frame, the boxes of `id` that are off.
fn correct(e: &mut Editor, id: u32, boxes: &BTreeMap<usize, BBox>, a: &mut Actions) {
    for (&f, &t) in boxes {
        let ok = e
            .object(id)
            .and_then(|o| o.box_at(f))
            .is_some_and(|b| b.bbox.iou(&t) >= TOLERANCE);
        if !ok {
            a.count("correct a box (Shift+drag)", 1, 0, 0);
            e.set_box(id, f, t, None).unwrap();
        }
    }
}

fn scratch(truth: &Truth, clip: ground_truth::ClipInfo, w: FrameRange) -> (Editor, Actions) {
    let mut e = Editor::for_clip(clip);
    let mut a = Actions::default();
    a.count("class of new boxes: pedestrian (key)", 0, 0, 1);
    for (label, boxes) in truth.values() {
        draw_run(&mut e, *label, boxes, None, &mut a);
    }
    a.count("step through the window (keys)", 0, 0, (w.len() - 1) as u32);
    (e, a)
}

fn promote_and_correct(
    truth: &Truth,
    store: &AnalysisStore,
    clip: ground_truth::ClipInfo,
    w: FrameRange,
) -> (Editor, Actions, usize) {
    let mut e = Editor::for_clip(clip);
    let mut a = Actions::default();
    a.count("set the window (drag), promote (Shift+R)", 1, 0, 1);
    let cands = labelling::track_candidates(store, w);
    let promoted = e.promote(&cands).unwrap();
    // Which truth object each draft is of: pairs by overlap (IoU summed over the frames),
    // greatest first, one draft per truth object; then each draft left to the truth object it
    // overlaps most (a fragment, to join). A draft overlapping no truth object is deleted.
    let mut pairs: Vec<(f64, u32, u32)> = Vec::new();
    for &d in &promoted {
        let o = e.object(d).unwrap();
        for (tid, (_, bx)) in truth {
            let s: f64 = o
                .boxes
                .iter()
                .filter_map(|b| bx.get(&b.frame).map(|t| t.iou(&b.bbox)))
                .sum();
            if s > 0.0 {
                pairs.push((s, *tid, d));
            }
        }
    }
    pairs.sort_by(|x, y| y.0.total_cmp(&x.0));
    let mut of_truth: BTreeMap<u32, Vec<(f64, u32)>> = BTreeMap::new();
    let mut placed: Vec<u32> = Vec::new();
    for (_, tid, d) in &pairs {
        if !placed.contains(d) && !of_truth.contains_key(tid) {
            of_truth.entry(*tid).or_default().push((f64::INFINITY, *d));
            placed.push(*d);
        }
    }
    for (s, tid, d) in &pairs {
        if !placed.contains(d) {
            of_truth.entry(*tid).or_default().push((*s, *d));
            placed.push(*d);
        }
    }
    for &d in promoted.iter().filter(|d| !placed.contains(d)) {
        a.count("delete a draft object (click, Shift+Delete)", 0, 1, 1);
        e.delete_object(d).unwrap();
    }
    // New objects are drawn as pedestrians: the class of new boxes is set once (1 key).
    let mut class_set = false;
    // Per truth object, the cheapest of: keeping its best k drafts (joined into one, corrected)
    // and deleting the others, for k = 0 (all deleted, drawn from scratch) to all of them.
    for (tid, (label, boxes)) in truth {
        let mut ds = of_truth.remove(tid).unwrap_or_default();
        ds.sort_by(|x, y| y.0.total_cmp(&x.0));
        let ds: Vec<u32> = ds.into_iter().map(|(_, d)| d).collect();
        let mut options: Vec<(Editor, Actions)> = Vec::new();
        for k in 0..=ds.len() {
            let mut te = e.clone();
            let mut ta = Actions::default();
            for &d in &ds[k..] {
                ta.count("delete a draft object (click, Shift+Delete)", 0, 1, 1);
                te.delete_object(d).unwrap();
            }
            if k == 0 {
                if !class_set {
                    ta.count("class of new boxes: pedestrian (key)", 0, 0, 1);
                }
                draw_run(&mut te, *label, boxes, None, &mut ta);
            } else {
                keep_drafts(&mut te, &ds[..k], *label, boxes, false, &mut ta);
            }
            options.push((te, ta));
            if k > 0 {
                let mut te = e.clone();
                let mut ta = Actions::default();
                for &d in &ds[k..] {
                    ta.count("delete a draft object (click, Shift+Delete)", 0, 1, 1);
                    te.delete_object(d).unwrap();
                }
                keep_drafts(&mut te, &ds[..k], *label, boxes, true, &mut ta);
                options.push((te, ta));
            }
        }
        let mut best: Option<(Editor, Actions)> = None;
        for (te, ta) in options {
            let better = best
                .as_ref()
                .is_none_or(|(_, ba)| (ta.total(), ta.seconds()) < (ba.total(), ba.seconds()));
            if better {
                best = Some((te, ta));
            }
        }
        if let Some((be, ba)) = best {
            class_set |= ba.kinds.contains_key("draw a new object (drag)");
            e = be;
            add(&mut a, &ba);
        }
    }
    let drafts: Vec<u32> = e.objects().filter(|o| o.draft).map(|o| o.id).collect();
    if !drafts.is_empty() {
        a.count("accept all drafts (Shift+Enter)", 0, 0, 1);
        e.accept(&drafts).unwrap();
    }
    a.count("step through the window (keys)", 0, 0, (w.len() - 1) as u32);
    (e, a, promoted.len())
}

/// Makes the drafts `ds` the truth object's `boxes`: the first selected (1 click, when it
/// needs any edit), the others joined into it (Shift+click each), its class set; with
/// `straighten`, its boxes outside the object's span deleted; its first and last boxes drawn
/// or corrected (Shift+drag); with `straighten`, made a straight line between them (Ctrl+I),
/// else the frames between with no box interpolated (I); the boxes still off corrected, and
/// the boxes where the object is not deleted (click, Delete).
fn keep_drafts(
    e: &mut Editor,
    ds: &[u32],
    label: Label,
    boxes: &BTreeMap<usize, BBox>,
    straighten: bool,
    a: &mut Actions,
) {
    let id = ds[0];
    let mut b = Actions::default();
    for &d in &ds[1..] {
        b.count("join a draft into it (Shift+click)", 0, 1, 0);
        e.join(id, d).unwrap();
    }
    if e.object(id).unwrap().label != label {
        b.count("change the class (key)", 0, 0, 1);
        e.set_label(id, label).unwrap();
    }
    let (&f0, &b0) = boxes.iter().next().unwrap();
    let (&f1, &b1) = boxes.iter().next_back().unwrap();
    let extra = |e: &Editor, outside_only: bool| -> Vec<usize> {
        e.object(id).map_or(Vec::new(), |o| {
            o.boxes
                .iter()
                .map(|b| b.frame)
                .filter(|f| !boxes.contains_key(f) && (!outside_only || *f < f0 || *f > f1))
                .collect()
        })
    };
    if straighten {
        for f in extra(e, true) {
            b.count("delete a box (click, Delete)", 0, 1, 1);
            e.delete_box(id, f).unwrap();
        }
    }
    let off = |e: &Editor, f: usize, t: &BBox| {
        e.object(id)
            .and_then(|o| o.box_at(f))
            .is_none_or(|b| b.bbox.iou(t) < TOLERANCE)
    };
    for (f, t) in [(f0, b0), (f1, b1)] {
        if off(e, f, &t) {
            b.count("correct a box (Shift+drag)", 1, 0, 0);
            e.set_box(id, f, t, None).unwrap();
        }
    }
    let between_off = (f0..=f1).any(|f| boxes.get(&f).is_some_and(|t| off(e, f, t)));
    if straighten && between_off {
        b.count("straighten (Ctrl+I)", 0, 0, 1);
        e.straighten(id).unwrap();
    } else if boxes
        .keys()
        .any(|&f| e.object(id).unwrap().box_at(f).is_none())
    {
        b.count("interpolate (I)", 0, 0, 1);
        e.interpolate(&[id]).unwrap();
    }
    correct(e, id, boxes, &mut b);
    for f in extra(e, false) {
        b.count("delete a box (click, Delete)", 0, 1, 1);
        e.delete_box(id, f).unwrap();
    }
    if b.total() > 0 {
        a.count("select a draft (click)", 0, 1, 0);
        add(a, &b);
    }
}

fn add(a: &mut Actions, b: &Actions) {
    a.drags += b.drags;
    a.clicks += b.clicks;
    a.keys += b.keys;
    for (k, n) in &b.kinds {
        *a.kinds.entry(k).or_default() += n;
    }
}

/// How F follows the object.
#[derive(Clone, Copy)]
enum Follow {
    Template,
    Detections,
}

/// Boxes of the object from its box `b` in frame `f` to the window's end.
fn follow_from(
    how: Follow,
    frames: &[trafficscope::image::ColorImage],
    store: &AnalysisStore,
    w: FrameRange,
    f: usize,
    b: BBox,
) -> Vec<(usize, BBox)> {
    // FOLLOW_RMS: the template's stop threshold (grey levels), to measure its effect.
    let mut p = labelling::follow::FollowParams::default();
    if let Some(v) = std::env::var("FOLLOW_RMS")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        p.max_rms = v;
    }
    match how {
        Follow::Template => {
            let refs: Vec<_> = frames[f - w.first..].iter().collect();
            let got = labelling::follow::follow_template(&refs, b, &p).unwrap();
            got.into_iter()
                .enumerate()
                .map(|(i, b)| (f + 1 + i, b))
                .collect()
        }
        Follow::Detections => {
            labelling::follow::follow_detections(store, f, b, w.last - f, false, &p)
        }
    }
}

fn propagate_and_correct(
    how: Follow,
    truth: &Truth,
    frames: &[trafficscope::image::ColorImage],
    store: &AnalysisStore,
    clip: ground_truth::ClipInfo,
    w: FrameRange,
) -> (Editor, Actions) {
    let mut e = Editor::for_clip(clip);
    let mut a = Actions::default();
    a.count("class of new boxes: pedestrian (key)", 0, 0, 1);
    for (label, boxes) in truth.values() {
        let (&f0, &b0) = boxes.iter().next().unwrap();
        let (&f1, &b1) = boxes.iter().next_back().unwrap();
        a.count("draw a new object (drag)", 1, 0, 0);
        let id = e.add_object(*label, f0, b0).unwrap();
        if *label != Label::Pedestrian {
            a.count("class of the new object (key)", 0, 0, 1);
        }
        // F: the box follows the object to the end of the window.
        a.count("follow (F)", 0, 0, 1);
        let followed = follow_from(how, frames, store, w, f0, b0);
        e.place_followed(id, &followed).unwrap();
        // Its last frame: corrected when off (the estimates before it re-fit), then the gaps
        // where it was lost interpolated (I).
        let off = |e: &Editor, f: usize, t: &BBox| {
            e.object(id)
                .and_then(|o| o.box_at(f))
                .is_none_or(|b| b.bbox.iou(t) < TOLERANCE)
        };
        if f1 != f0 && off(&e, f1, &b1) {
            a.count("correct the last box (Shift+drag)", 1, 0, 0);
            e.set_box(id, f1, b1, None).unwrap();
            if (f0..=f1).any(|f| e.object(id).unwrap().box_at(f).is_none()) {
                a.count("interpolate (I)", 0, 0, 1);
                e.interpolate(&[id]).unwrap();
            }
        }
        correct(&mut e, id, boxes, &mut a);
        // Boxes where the object is not (followed past its end): deleted.
        let extra: Vec<usize> = e
            .object(id)
            .unwrap()
            .boxes
            .iter()
            .map(|b| b.frame)
            .filter(|f| !boxes.contains_key(f))
            .collect();
        for f in extra {
            a.count("delete a box (click, Delete)", 0, 1, 1);
            e.delete_box(id, f).unwrap();
        }
    }
    a.count("accept all drafts (Shift+Enter)", 0, 0, 1);
    let drafts: Vec<u32> = e.objects().filter(|o| o.draft).map(|o| o.id).collect();
    e.accept(&drafts).unwrap();
    a.count("step through the window (keys)", 0, 0, (w.len() - 1) as u32);
    (e, a)
}

/// The labels reproduce the truth: every box within TOLERANCE, one id per truth object, the
/// classes right, no extra boxes.
fn check(e: &Editor, truth: &Truth, w: FrameRange) -> Result<(), String> {
    let mut ids = BTreeMap::new();
    let mut n = 0;
    for (tid, (label, boxes)) in truth {
        for (&f, t) in boxes {
            let hit = e
                .boxes_at(f)
                .into_iter()
                .find(|(_, b)| b.bbox.iou(t) >= TOLERANCE)
                .ok_or(format!("truth {tid} frame {f}: no box"))?;
            if hit.0.label != *label {
                return Err(format!("truth {tid}: class {:?}", hit.0.label));
            }
            if *ids.entry(*tid).or_insert(hit.0.id) != hit.0.id {
                return Err(format!("truth {tid}: two ids"));
            }
            n += 1;
        }
    }
    let boxes: usize = w.frames().map(|f| e.boxes_at(f).len()).sum();
    if boxes != n {
        return Err(format!("{boxes} boxes for {n} truth boxes"));
    }
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: &str| args.get(i).cloned().unwrap_or(default.to_string());
    let video = PathBuf::from(arg(0, "../shared/data/pets2009-s2l1/vtest.avi"));
    let gt_path = PathBuf::from(arg(1, "../shared/data/pets2009-s2l1/gt.txt"));
    let first: usize = arg(2, "101").parse()?;
    let len: usize = arg(3, "10").parse()?;
    let out = args.get(4).map(PathBuf::from);
    let w = FrameRange::new(first, first + len - 1)?;
    let opts = ground_truth::ReadOptions {
        class: Some(trafficscope::class::Class::Pedestrian),
        ..Default::default()
    };
    let gt = ground_truth::read_ground_truth(&gt_path, &opts)?;
    let truth = truth_of(&gt, w);
    let clip = ground_truth::ClipInfo::of_source(&video)?;

    // The drafts come from the pipeline with the app's default parameters (the `default`
    // preset), or another preset: PRESET=paper.
    let preset = std::env::var("PRESET").unwrap_or_else(|_| "default".into());
    let params = trafficscope::Params::preset(&preset)?;
    let h = AnalysisHandle::start(video.clone(), params, || {});
    let mut store = AnalysisStore::default();
    let mut done = false;
    while !done {
        for ev in h.drain() {
            if let AnalysisEvent::Failed(e) = &ev {
                anyhow::bail!("analysis failed: {e}");
            }
            done |= matches!(ev, AnalysisEvent::Finished { .. });
            store.apply(ev);
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }

    let boxes: usize = truth.values().map(|(_, b)| b.len()).sum();
    println!(
        "window {w} of {}: {} objects, {boxes} boxes in the truth (IoU tolerance {TOLERANCE})",
        video.display(),
        truth.len()
    );
    let (e1, a1) = scratch(&truth, clip.clone(), w);
    check(&e1, &truth, w).map_err(|m| anyhow::anyhow!("from scratch: {m}"))?;
    let (e2, a2, promoted) = promote_and_correct(&truth, &store, clip.clone(), w);
    check(&e2, &truth, w).map_err(|m| anyhow::anyhow!("promote-and-correct: {m}"))?;
    let mut src = trafficscope::video::open(&video)?;
    let frames = w
        .frames()
        .map(|f| src.read_frame(f - 1))
        .collect::<trafficscope::Result<Vec<_>>>()?;
    let (e3, a3) =
        propagate_and_correct(Follow::Template, &truth, &frames, &store, clip.clone(), w);
    check(&e3, &truth, w).map_err(|m| anyhow::anyhow!("propagate (template): {m}"))?;
    let (e4, a4) = propagate_and_correct(Follow::Detections, &truth, &frames, &store, clip, w);
    check(&e4, &truth, w).map_err(|m| anyhow::anyhow!("propagate (detections): {m}"))?;
    println!("| strategy | drags | clicks | keys | actions | est. time |");
    println!("|---|---:|---:|---:|---:|---:|");
    let rows = [
        ("from scratch", a1),
        ("promote-and-correct", a2),
        ("propagate-and-correct (template)", a3),
        ("propagate-and-correct (detections)", a4),
    ];
    for (name, a) in &rows {
        println!(
            "| {name} | {} | {} | {} | {} | {:.0} s |",
            a.drags,
            a.clicks,
            a.keys,
            a.total(),
            a.seconds()
        );
    }
    println!("({promoted} tracks promoted; time at 2.5 s per drag, 0.6 s per click or key)");
    for (name, a) in &rows {
        let kinds: Vec<String> = a.kinds.iter().map(|(k, n)| format!("{k} {n}")).collect();
        println!("{name}: {}", kinds.join(", "));
    }
    if let Some(p) = out {
        let mut labelled = e2.ground_truth();
        labelled.annotated = Some(w);
        labelled.provenance = Some(format!(
            "PETS 2009 S2L1 frames {w}, labelled by promote-and-correct (examples/labelling_effort.rs)"
        ));
        ground_truth::json::write(&p, &labelled)?;
        println!("wrote {}", p.display());
    }
    Ok(())
}
