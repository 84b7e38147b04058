//! How much work labelling a window of frames takes, from scratch versus promote-and-correct,
//! counted in user actions (a drag, a click, a key press) of the app's label mode.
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
//!   on the timeline strip; Shift+R: 1 key), then per frame, match drafts to the truth (IoU ≥ 0.5)
//!   and fix what is wrong: a draft box matching nothing is deleted (1 click + 1 key); a matched box
//!   that is off is corrected (1 drag); a draft object whose boxes belong to a truth object that
//!   already has an id is joined into it (1 click + 1 Shift+click); a draft covering two truth
//!   objects is split first (1 click + 1 key); a wrong class is changed (1 click + 1 key); a truth
//!   box with no draft is drawn (1 click + 1 Shift+drag, or a new object: 1 drag); then all drafts
//!   are accepted (Shift+Enter: 1 key).
//!
//! - **propagate-and-correct** (a row per way of following, see
//!   `trafficscope::labelling::follow`): per object, draw its box in its first frame of the
//!   window (1 drag), propagate it to the end of the window with F (1 key: the box follows the
//!   object; the boxes land as estimates of a draft); in its last frame, correct the box when it
//!   is off (1 drag: the estimates before it re-fit, as interpolated boxes do), and where the
//!   following lost it interpolate (I: 1 key); then correct each box still off (1 drag); delete
//!   a box where the object is not (1 click + 1 key); then accept all drafts (Shift+Enter).
//!
//! Both then step through the window's frames to check them (1 key per frame). The result is
//! checked against the truth (every box within TOLERANCE, one id per truth object, classes right)
//! and written as the project's JSON, so that `trafficscope eval` can score the pipeline on it.
//!
//! ```text
//! cargo run --release --example labelling_effort -- VIDEO GROUND_TRUTH FIRST COUNT [OUT.json]
//! cargo run --release --example labelling_effort -- ../shared/data/pets2009-s2l1/vtest.avi \
//!     ../shared/data/pets2009-s2l1/gt.txt 101 10 /tmp/labelled.json
//! ```

use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use trafficscope::analysis::{AnalysisEvent, AnalysisHandle, AnalysisStore};
use trafficscope::geometry::BBox;
use trafficscope::ground_truth::{self, FrameRange, GroundTruth, Label};
use trafficscope::labelling::{self, Editor};

/// A box counts as right when its IoU with the truth is at least this.
const TOLERANCE: f64 = 0.8;

#[derive(Default, Debug, Clone, Copy)]
struct Actions {
    drags: u32,
    clicks: u32,
    keys: u32,
}

impl Actions {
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
            a.clicks += 1;
            a.drags += 1;
            e.set_box(id, f0, b0, None).unwrap();
            id
        }
        None => {
            a.drags += 1;
            let id = e.add_object(label, f0, b0).unwrap();
            if label != Label::Pedestrian {
                a.keys += 1;
                // The new object is selected: one key sets its class.
            }
            id
        }
    };
    if f1 != f0 {
        a.clicks += 1;
        a.drags += 1;
        e.set_box(id, f1, b1, None).unwrap();
        a.keys += 1;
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
            a.drags += 1;
            e.set_box(id, f, t, None).unwrap();
        }
    }
}

fn scratch(truth: &Truth, clip: ground_truth::ClipInfo, w: FrameRange) -> (Editor, Actions) {
    let mut e = Editor::for_clip(clip);
    // The class of new boxes: pedestrian (1 key).
    let mut a = Actions {
        keys: 1,
        ..Default::default()
    };
    for (label, boxes) in truth.values() {
        draw_run(&mut e, *label, boxes, None, &mut a);
    }
    a.keys += (w.len() - 1) as u32;
    (e, a)
}

fn promote_and_correct(
    truth: &Truth,
    store: &AnalysisStore,
    clip: ground_truth::ClipInfo,
    w: FrameRange,
) -> (Editor, Actions, usize) {
    let mut e = Editor::for_clip(clip);
    let mut a = Actions {
        drags: 1,
        keys: 1,
        ..Default::default()
    };
    let cands = labelling::track_candidates(store, w);
    let promoted = e.promote(&cands).unwrap().len();
    // Which truth object each draft box belongs to (per frame, greedy on IoU ≥ 0.5).
    let mut owner_of_draft: HashMap<u32, BTreeMap<usize, u32>> = HashMap::new();
    let mut matched: HashMap<(u32, usize), u32> = HashMap::new(); // (truth id, frame) -> draft id
    let mut unmatched: Vec<(u32, usize)> = Vec::new();
    for f in w.frames() {
        let drafts: Vec<(u32, BBox)> = e.boxes_at(f).iter().map(|(o, b)| (o.id, b.bbox)).collect();
        let mut pairs: Vec<(f64, u32, u32)> = Vec::new();
        for (tid, (_, boxes)) in truth {
            if let Some(t) = boxes.get(&f) {
                for (did, d) in &drafts {
                    let iou = t.iou(d);
                    if iou >= 0.5 {
                        pairs.push((iou, *tid, *did));
                    }
                }
            }
        }
        pairs.sort_by(|x, y| y.0.total_cmp(&x.0));
        let mut used_t = Vec::new();
        let mut used_d = Vec::new();
        for (_, tid, did) in pairs {
            if used_t.contains(&tid) || used_d.contains(&did) {
                continue;
            }
            used_t.push(tid);
            used_d.push(did);
            matched.insert((tid, f), did);
            owner_of_draft.entry(did).or_default().insert(f, tid);
        }
        unmatched.extend(
            drafts
                .iter()
                .filter(|(d, _)| !used_d.contains(d))
                .map(|(d, _)| (*d, f)),
        );
    }
    // A draft matching nothing anywhere: delete the object (1 click + Shift+Delete); other
    // draft boxes matching nothing: delete each (1 click + Delete).
    for (did, f) in unmatched {
        if e.object(did).and_then(|o| o.box_at(f)).is_none() {
            continue;
        }
        if !owner_of_draft.contains_key(&did) {
            a.clicks += 1;
            a.keys += 1;
            e.delete_object(did).unwrap();
        } else {
            a.clicks += 1;
            a.keys += 1;
            e.delete_box(did, f).unwrap();
        }
    }
    // A draft that covers two truth objects over time: split it where its owner changes.
    let mut pieces: Vec<(u32, u32)> = Vec::new(); // (draft id, truth id) after splits
    for (did, owners) in &owner_of_draft {
        let mut cur = *did;
        let mut prev: Option<u32> = None;
        for (&f, &tid) in owners {
            if prev.is_some_and(|p| p != tid) {
                a.clicks += 1;
                a.keys += 1;
                cur = e.split(cur, f).unwrap();
            }
            if prev != Some(tid) {
                pieces.push((cur, tid));
            }
            prev = Some(tid);
        }
    }
    // One id per truth object: join the other pieces into the first; fix classes and boxes.
    let mut id_of_truth: BTreeMap<u32, u32> = BTreeMap::new();
    for (piece, tid) in pieces {
        match id_of_truth.get(&tid) {
            Some(&keep) => {
                a.clicks += 2;
                e.join(keep, piece).unwrap();
            }
            None => {
                id_of_truth.insert(tid, piece);
            }
        }
    }
    for (tid, (label, boxes)) in truth {
        match id_of_truth.get(tid) {
            Some(&id) => {
                // Correcting the draft, or deleting it and drawing the object from scratch:
                // the labeller does whichever is less work.
                let mut redraw = e.clone();
                let mut ra = Actions {
                    clicks: 1,
                    keys: 1,
                    ..Default::default()
                };
                redraw.delete_object(id).unwrap();
                let new_id = draw_run(&mut redraw, *label, boxes, None, &mut ra);
                let mut fix = e.clone();
                let mut fa = Actions::default();
                fix_draft(&mut fix, id, *label, boxes, &mut fa);
                if ra.total() < fa.total() {
                    e = redraw;
                    id_of_truth.insert(*tid, new_id);
                    add(&mut a, ra);
                } else {
                    e = fix;
                    add(&mut a, fa);
                }
            }
            None => {
                draw_run(&mut e, *label, boxes, None, &mut a);
            }
        }
    }
    a.keys += 1;
    let drafts: Vec<u32> = e.objects().filter(|o| o.draft).map(|o| o.id).collect();
    e.accept(&drafts).unwrap();
    a.keys += (w.len() - 1) as u32;
    (e, a, promoted)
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
    // The class of new boxes: pedestrian (1 key).
    let mut a = Actions {
        keys: 1,
        ..Default::default()
    };
    for (label, boxes) in truth.values() {
        let (&f0, &b0) = boxes.iter().next().unwrap();
        let (&f1, &b1) = boxes.iter().next_back().unwrap();
        a.drags += 1;
        let id = e.add_object(*label, f0, b0).unwrap();
        if *label != Label::Pedestrian {
            a.keys += 1;
        }
        // F: the box follows the object to the end of the window.
        a.keys += 1;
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
            a.drags += 1;
            e.set_box(id, f1, b1, None).unwrap();
            if (f0..=f1).any(|f| e.object(id).unwrap().box_at(f).is_none()) {
                a.keys += 1;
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
            a.clicks += 1;
            a.keys += 1;
            e.delete_box(id, f).unwrap();
        }
    }
    a.keys += 1;
    let drafts: Vec<u32> = e.objects().filter(|o| o.draft).map(|o| o.id).collect();
    e.accept(&drafts).unwrap();
    a.keys += (w.len() - 1) as u32;
    (e, a)
}

fn add(a: &mut Actions, b: Actions) {
    a.drags += b.drags;
    a.clicks += b.clicks;
    a.keys += b.keys;
}

/// Corrects a draft object to the truth: its class, its missing boxes, the boxes that are off.
fn fix_draft(
    e: &mut Editor,
    id: u32,
    label: Label,
    boxes: &BTreeMap<usize, BBox>,
    a: &mut Actions,
) {
    {
        {
            {
                if e.object(id).unwrap().label != label {
                    a.clicks += 1;
                    a.keys += 1;
                    e.set_label(id, label).unwrap();
                }
                // Boxes of this truth object that no draft covered: drawn into it.
                let missing: BTreeMap<usize, BBox> = boxes
                    .iter()
                    .filter(|(f, _)| e.object(id).unwrap().box_at(**f).is_none())
                    .map(|(f, b)| (*f, *b))
                    .collect();
                for (&f, &b) in &missing {
                    a.clicks += 1;
                    a.drags += 1;
                    e.set_box(id, f, b, None).unwrap();
                }
                correct(e, id, boxes, a);
            }
        }
    }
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
    for (name, a) in [
        ("from scratch", a1),
        ("promote-and-correct", a2),
        ("propagate-and-correct (template)", a3),
        ("propagate-and-correct (detections)", a4),
    ] {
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
