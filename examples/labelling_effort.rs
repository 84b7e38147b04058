//! How much work labelling a window of frames takes, from scratch versus promote-and-correct and
//! propagate-and-correct, counted in user actions (a drag, a click, a key press) of the app's
//! label mode, with a breakdown per kind of edit.
//!
//! A scripted labeller reproduces known ground truth (PETS 2009 S2L1 `gt.txt`) over a window of
//! `vtest.avi`, with the editor operations the app's label mode calls for each gesture or key
//! ([`trafficscope::labelling::Editor`]), counting what the app makes each cost ([`Session`]):
//! a drag on empty ground draws a new object (selected; the class of new boxes is set once,
//! with nothing selected: Esc first when something is); a drag on a box moves it (and selects
//! it; the labeller moves a box when its size is right and moving it onto the truth is
//! enough); Shift+drag draws the *selected* object's box in this frame; a key acts on the
//! selected object. Selecting costs a click: on the object's box, or, when it has none in this
//! frame, on its row in the objects list — which shows its first frame when none of its boxes
//! is within the panel's Propagate N frames (10), so the labeller has to come back. Going to
//! another frame costs the fewest keys of Left/Right (one frame), Shift+Left/Right (ten), Home
//! (frame 1) and Ctrl+G with the frame's number and Enter.
//! Every strategy ends with a check pass: every frame changed since the labeller last saw it
//! is looked at (sweeping from whichever end costs less), its boxes corrected, boxes where the object is
//! not deleted; then any frame a correction changed that is still wrong is gone back to.
//!
//! - **from scratch**: per object (each time the one with an end nearest the frame showing),
//!   draw its box at that end (1 drag), go to its other end and Shift+drag its box there (it is
//!   still selected); then Shift+I interpolates every object, and the check pass corrects.
//! - **promote-and-correct**: promote the window's tracks — Ctrl+R in its first frame (the next
//!   N frames: N is the panel's *Propagate N frames*, 10 as the app starts, typed first for
//!   another length), or the evaluation panel (E), the window dragged on its strip and Shift+R,
//!   whichever costs less. Then each draft that follows one truth object and then another
//!   (three boxes or more on each) is cut where it changes (S). Each draft is given to a truth object (pairs by IoU summed
//!   over the frames, greatest first, one draft per object; then each draft left to the object
//!   it overlaps most, as a fragment); a draft overlapping no object is deleted (Shift+Delete).
//!   Per truth object the labeller takes whichever costs fewest actions (then seconds), the
//!   check pass's corrections included: keep its k best drafts (the others deleted), join them
//!   (Shift+click), fix its class, correct its first and last boxes (only when off, or redrawn
//!   unless within IoU 0.9), either straightened (Ctrl+I, its boxes outside the object's span
//!   deleted first) or not, its gaps interpolated (I); or delete its drafts and draw it from
//!   scratch. The drafts kept are done in their first frames, then in their last frames; the
//!   objects drawn after. Shift+Enter accepts the drafts no edit accepted.
//! - **promote, straighten all**: the same, with Ctrl+Shift+I right after promoting (every
//!   draft straightened, still a draft).
//! - **propagate-and-correct** (a row per way of following, see
//!   `trafficscope::labelling::follow`): per object in its first frame, draw its box (1 drag)
//!   and follow it to the end of the window (F: the boxes land as estimates of a draft); then
//!   in each object's last frame correct its box (the estimates before it re-fit), interpolate
//!   where the following lost it (I); the check pass; Shift+Enter. A row per way of
//!   following: the template alone, the detections alone (`follow_detections`), and the app's
//!   F (`follow_object`: the detections, then the template where they lose the object). The
//!   following is cut at the window's end (the app's F goes N frames, 10 by default; boxes
//!   beyond the window are outside the labelled frames and not counted).
//!
//! Promoted drafts are the tracks smoothed over time (`labelling::smoothed_track_candidates`)
//! and a correction spreads to a draft's estimates (`Editor::set_box`); DRAFTS=raw measures the
//! raw drafts with no spreading (as the app was before), SPREAD=N sets how far corrections
//! spread (frames; 0: not at all). WINDOWS=FIRST:COUNT,… labels several windows on one analysis.
//!
//! The result is checked against the truth (every box within TOLERANCE, one id per truth
//! object, classes right, no extra boxes; a way that fails is marked FAILED in its row and the
//! others are still measured) and written as the project's JSON, so that
//! `trafficscope eval` can score the pipeline on it. TRACE=1 prints every action.
//!
//! ```text
//! cargo run --release --example labelling_effort -- VIDEO GROUND_TRUTH FIRST COUNT [OUT.json]
//! cargo run --release --example labelling_effort -- ../shared/data/pets2009-s2l1/vtest.avi \
//!     ../shared/data/pets2009-s2l1/gt.txt 101 10 /tmp/labelled.json
//! ```

use std::collections::BTreeMap;
use std::path::PathBuf;
use trafficscope::analysis::smooth::SmoothParams;
use trafficscope::analysis::{AnalysisHandle, AnalysisStore, Request};
use trafficscope::geometry::BBox;
use trafficscope::ground_truth::{self, FrameRange, GroundTruth, Label};
use trafficscope::labelling::{self, Editor};

/// The app's *Propagate N frames* as it starts (what F and Ctrl+R go by).
const PROPAGATE_N: usize = 10;

/// A box counts as right when its IoU with the truth is at least this.
const TOLERANCE: f64 = 0.8;

#[derive(Default, Debug, Clone)]
struct Actions {
    drags: u32,
    clicks: u32,
    keys: u32,
    /// Actions per kind of edit, for the breakdown.
    kinds: BTreeMap<&'static str, u32>,
    /// Prints each action (TRACE=1), not for the ways only tried.
    trace: bool,
}

impl Actions {
    /// Counts one edit of `kind` made of these drags, clicks and keys.
    fn count(&mut self, kind: &'static str, drags: u32, clicks: u32, keys: u32) {
        self.drags += drags;
        self.clicks += clicks;
        self.keys += keys;
        *self.kinds.entry(kind).or_default() += drags + clicks + keys;
        if self.trace {
            eprintln!("  {kind} {}", drags + clicks + keys);
        }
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

/// Going to another frame.
const NAV: &str = "go to a frame (Left/Right, Shift+Left/Right, Home, Ctrl+G)";

/// Keys from frame `a` to frame `b`, the fewest of: Left/Right step one frame,
/// Shift+Left/Right ten; Home (frame 1); Ctrl+G, the frame's number, Enter.
fn hop(a: usize, b: usize) -> u32 {
    if a == b {
        return 0;
    }
    let d = a.abs_diff(b) as u32;
    let steps = (d / 10 + d % 10).min(d / 10 + 1 + (10 - d % 10));
    let typed = 2 + b.to_string().len() as u32;
    let home = if b == 1 { 1 } else { u32::MAX };
    steps.min(typed).min(home)
}

/// The labeller at work in the app's label mode: the labels, the actions so far, the object
/// selected and the frame showing. Every edit goes through the editor operation the app calls
/// for that gesture or key, and costs what the app makes it cost: acting on an object that is
/// not selected takes a click first (on its box, or on its row in the objects list, which
/// shows the object's first frame when it has no box in this one: the labeller then comes
/// back), going to another frame takes keys ([`hop`]).
#[derive(Clone)]
struct Session {
    e: Editor,
    a: Actions,
    sel: Option<u32>,
    at: usize,
    /// The class of new boxes (the app starts with car when no labels are loaded).
    new_label: Label,
    /// Per frame, its boxes as the labeller last saw them (when leaving it).
    seen: BTreeMap<usize, Vec<(u32, BBox)>>,
}

impl Session {
    fn new(clip: ground_truth::ClipInfo, at: usize) -> Self {
        let mut e = Editor::for_clip(clip);
        // SPREAD=N: how far corrections of a draft spread (frames; 0: not at all).
        if let Some(v) = std::env::var("SPREAD").ok().and_then(|v| v.parse().ok()) {
            e.set_spread(v);
        }
        Session {
            e,
            a: Actions {
                trace: std::env::var("TRACE").is_ok(),
                ..Default::default()
            },
            sel: None,
            at,
            new_label: Label::Car,
            seen: BTreeMap::new(),
        }
    }
    fn shown(&self, f: usize) -> Vec<(u32, BBox)> {
        self.e
            .boxes_at(f)
            .iter()
            .map(|(o, b)| (o.id, b.bbox))
            .collect()
    }
    fn goto(&mut self, f: usize) {
        self.seen.insert(self.at, self.shown(self.at));
        let k = hop(self.at, f);
        if k > 0 && self.a.trace {
            eprintln!(" -> {f}");
        }
        if k > 0 {
            self.a.count(NAV, 0, 0, k);
        }
        self.at = f;
    }
    fn box_of(&self, id: u32, f: usize) -> Option<BBox> {
        self.e.object(id).and_then(|o| o.box_at(f)).map(|b| b.bbox)
    }
    fn first_frame(&self, id: u32) -> Option<usize> {
        self.e
            .object(id)
            .and_then(|o| o.boxes.first())
            .map(|b| b.frame)
    }
    /// Selects `id` (1 click unless it is selected). With `stay`, the labeller comes back to
    /// this frame when the click was on the list and showed another.
    fn select(&mut self, id: u32, stay: bool) {
        if self.sel == Some(id) {
            return;
        }
        self.a.count("select (click)", 0, 1, 0);
        self.sel = Some(id);
        // The list shows the object's first frame unless one of its boxes is within the
        // panel's Propagate N frames of this one.
        let near = self.e.object(id).is_some_and(|o| {
            o.boxes
                .iter()
                .any(|b| b.frame.abs_diff(self.at) <= PROPAGATE_N)
        });
        if !near {
            let here = self.at;
            if let Some(f0) = self.first_frame(id) {
                self.at = f0;
            }
            if stay {
                self.goto(here);
            }
        }
    }
    /// A key acting on the selected object.
    fn key_on(&mut self, id: u32, kind: &'static str) {
        self.select(id, true);
        self.a.count(kind, 0, 0, 1);
    }
    fn set_new_label(&mut self, label: Label) {
        if self.new_label == label {
            return;
        }
        if self.sel.take().is_some() {
            self.a.count("clear the selection (Esc)", 0, 0, 1);
        }
        self.a.count("class of new boxes (key)", 0, 0, 1);
        self.new_label = label;
    }
    /// A drag on empty ground: a new object, selected.
    fn draw_new(&mut self, label: Label, f: usize, b: BBox) -> u32 {
        self.goto(f);
        self.set_new_label(label);
        self.a.count("draw a new object (drag)", 1, 0, 0);
        let id = self.e.add_object(label, f, b).unwrap();
        self.sel = Some(id);
        id
    }
    /// Shift+drag: the selected object's box in this frame.
    fn redraw(&mut self, id: u32, f: usize, b: BBox) {
        self.goto(f);
        self.select(id, true);
        self.a
            .count("draw the selected object's box (Shift+drag)", 1, 0, 0);
        self.e.set_box(id, f, b, None).unwrap();
    }
    fn off(&self, id: u32, f: usize, t: &BBox) -> bool {
        self.box_of(id, f).is_none_or(|b| b.iou(t) < TOLERANCE)
    }
    /// Makes the box of `id` in frame `f` right: nothing when it is; moved (a drag on the box,
    /// which selects it) when its size is right and moving it onto the truth is enough; else
    /// redrawn.
    fn fix(&mut self, id: u32, f: usize, t: BBox) {
        self.goto(f);
        let Some(b) = self.box_of(id, f) else {
            return self.redraw(id, f, t);
        };
        if b.iou(&t) >= TOLERANCE {
            return;
        }
        let (cw, ch) = self
            .e
            .clip()
            .map_or((f64::MAX, f64::MAX), |c| (c.width as f64, c.height as f64));
        let x = (t.x + (t.w - b.w) / 2.0).clamp(0.0, (cw - b.w).max(0.0));
        let y = (t.y + (t.h - b.h) / 2.0).clamp(0.0, (ch - b.h).max(0.0));
        let moved = BBox::new(x, y, b.w, b.h);
        if moved.iou(&t) >= TOLERANCE {
            self.a.count("move a box (drag)", 1, 0, 0);
            self.e.set_box(id, f, moved, None).unwrap();
            self.sel = Some(id);
        } else {
            self.redraw(id, f, t);
        }
    }
    /// Delete: the box of `id` in frame `f`.
    fn delete_box(&mut self, id: u32, f: usize) {
        self.goto(f);
        self.select(id, true);
        self.a.count("delete a box (Delete)", 0, 0, 1);
        self.e.delete_box(id, f).unwrap();
        if self.e.object(id).is_none() {
            self.sel = None;
        }
    }
    /// Shift+Delete: the whole object.
    fn delete_object(&mut self, id: u32) {
        self.select(id, false);
        self.a.count("delete an object (Shift+Delete)", 0, 0, 1);
        self.e.delete_object(id).unwrap();
        self.sel = None;
    }
    /// Shift+click on `other`'s box with `keep` selected, in the frame nearest this one where
    /// `other` has a box.
    fn join(&mut self, keep: u32, other: u32) {
        let here = self.at;
        let f = self.e.object(other).and_then(|o| {
            o.boxes
                .iter()
                .map(|b| b.frame)
                .min_by_key(|f| (hop(here, *f), *f))
        });
        if let Some(f) = f {
            self.goto(f);
        }
        self.select(keep, true);
        self.a
            .count("join into the selected object (Shift+click)", 0, 1, 0);
        self.e.join(keep, other).unwrap();
    }
    /// The boxes not right in frame `f`: (truth id, object id, truth box) to fix, and boxes
    /// of objects where their truth object is not (object id) to delete.
    fn wrong_at(&self, f: usize, truth: &Truth, ids: &BTreeMap<u32, u32>) -> Wrong {
        let mut fixes = Vec::new();
        for (tid, (_, bx)) in truth {
            if let (Some(t), Some(&id)) = (bx.get(&f), ids.get(tid)) {
                if self.off(id, f, t) {
                    fixes.push((id, *t));
                }
            }
        }
        let mine: BTreeMap<u32, u32> = ids.iter().map(|(t, i)| (*i, *t)).collect();
        let extra = self
            .e
            .boxes_at(f)
            .iter()
            .map(|(o, _)| o.id)
            .filter(|id| {
                mine.get(id)
                    .is_none_or(|tid| truth.get(tid).is_none_or(|(_, bx)| !bx.contains_key(&f)))
            })
            .collect();
        // The selected object first: its edits need no click.
        fixes.sort_by_key(|(id, _)| Some(*id) != self.sel);
        (fixes, extra)
    }
    fn right_frame(&mut self, f: usize, truth: &Truth, ids: &BTreeMap<u32, u32>) {
        let (fixes, extra) = self.wrong_at(f, truth, ids);
        for (id, t) in fixes {
            self.fix(id, f, t);
        }
        for id in extra {
            if self.e.object(id).is_none() || self.box_of(id, f).is_none() {
                continue; // gone with an earlier split
            }
            if self.only_extra_from(id, f, truth, ids) >= 3 {
                // The rest of the object is not in the truth: S here (the part from this
                // frame on becomes a new object, selected), then Shift+Delete it.
                self.key_on(id, "split here (S)");
                let Ok(rest) = self.e.split(id, f) else {
                    self.delete_box(id, f);
                    continue;
                };
                self.sel = Some(rest);
                self.delete_object(rest);
            } else {
                self.delete_box(id, f);
            }
        }
    }
    /// How many boxes object `id` has from frame `f` on when it has boxes before `f` and its
    /// truth object none from `f` on (0 otherwise): a tail to cut off at once.
    fn only_extra_from(&self, id: u32, f: usize, truth: &Truth, ids: &BTreeMap<u32, u32>) -> usize {
        let Some(o) = self.e.object(id) else {
            return 0;
        };
        let tid = ids.iter().find(|(_, &i)| i == id).map(|(t, _)| *t);
        let truth_after = tid
            .and_then(|t| truth.get(&t))
            .is_some_and(|(_, bx)| bx.keys().any(|&g| g >= f));
        if truth_after || !o.boxes.iter().any(|b| b.frame < f) {
            return 0;
        }
        o.boxes.iter().filter(|b| b.frame >= f).count()
    }
    /// Looks at every frame of the window that changed since the labeller last saw it (or
    /// was never seen), sweeping from whichever end costs less in all (a correction re-fits
    /// the frames after it in the sweep), making its boxes right; then goes back to any frame a
    /// fix changed that is still wrong.
    fn check_pass(&mut self, truth: &Truth, ids: &BTreeMap<u32, u32>, w: FrameRange) {
        let cost = |backward: bool| {
            let mut t = self.clone();
            t.a.trace = false;
            t.sweep(truth, ids, w, backward);
            t.a.seconds()
        };
        let backward = cost(true) < cost(false);
        self.sweep(truth, ids, w, backward);
    }
    fn sweep(&mut self, truth: &Truth, ids: &BTreeMap<u32, u32>, w: FrameRange, backward: bool) {
        self.seen.insert(self.at, self.shown(self.at));
        let mut order: Vec<usize> = w
            .frames()
            .filter(|f| self.seen.get(f) != Some(&self.shown(*f)))
            .collect();
        if backward {
            order.reverse();
        }
        for f in order {
            self.goto(f);
            self.right_frame(f, truth, ids);
        }
        for _ in 0..w.frames().count() {
            let left: Vec<usize> = w
                .frames()
                .filter(|&f| {
                    let (a, b) = self.wrong_at(f, truth, ids);
                    !a.is_empty() || !b.is_empty()
                })
                .collect();
            let here = self.at;
            let Some(&f) = left.iter().min_by_key(|f| hop(here, **f)) else {
                break;
            };

            self.goto(f);
            self.right_frame(f, truth, ids);
        }
    }
    /// What making object `id` right costs, frame by frame, not counting going to the frames
    /// (the check pass goes to every frame anyway): to compare ways of labelling an object.
    fn fix_cost(&self, id: u32, tid: u32, truth: &Truth) -> Actions {
        let mut s = self.clone();
        s.a = Actions::default();
        let ids = BTreeMap::from([(tid, id)]);
        let one: Truth = truth
            .get(&tid)
            .map(|t| BTreeMap::from([(tid, t.clone())]))
            .unwrap_or_default();
        let frames: Vec<usize> = s.e.object(id).map_or(Vec::new(), |o| {
            let mut fs: Vec<usize> = o.boxes.iter().map(|b| b.frame).collect();
            fs.extend(one.values().flat_map(|(_, bx)| bx.keys().copied()));
            fs.sort();
            fs.dedup();
            fs
        });
        for f in frames {
            s.at = f;
            let (fixes, _) = s.wrong_at(f, &one, &ids);
            for (id, t) in fixes {
                s.fix(id, f, t);
            }
            if s.box_of(id, f).is_some() && !one[&tid].1.contains_key(&f) {
                s.delete_box(id, f);
            }
        }
        s.a
    }
}

type Wrong = (Vec<(u32, BBox)>, Vec<u32>);

/// An object's first and last boxes in the window, the end nearer to frame `at` first.
fn ends(boxes: &BTreeMap<usize, BBox>, at: usize) -> [(usize, BBox); 2] {
    let (&f0, &b0) = boxes.iter().next().unwrap();
    let (&f1, &b1) = boxes.iter().next_back().unwrap();
    if hop(at, f1) < hop(at, f0) {
        [(f1, b1), (f0, b0)]
    } else {
        [(f0, b0), (f1, b1)]
    }
}

/// The truth objects in the order the labeller takes them: each time the one with an end
/// nearest the frame it will be at (it ends at the other end of the one before).
fn zigzag(truth: &Truth, mut at: usize) -> Vec<u32> {
    let mut left: Vec<u32> = truth.keys().copied().collect();
    let mut order = Vec::new();
    while !left.is_empty() {
        let (i, _) = left
            .iter()
            .enumerate()
            .min_by_key(|(_, t)| hop(at, ends(&truth[t].1, at)[0].0))
            .unwrap();
        let t = left.remove(i);
        at = ends(&truth[&t].1, at)[1].0;
        order.push(t);
    }
    order
}

/// Draws a truth object: its box at the end nearer the frame showing (a new object), its box
/// at the other end (Shift+drag: it is selected). Returns its id.
fn draw_object(s: &mut Session, label: Label, boxes: &BTreeMap<usize, BBox>) -> u32 {
    let [(fa, ba), (fb, bb)] = ends(boxes, s.at);
    let id = s.draw_new(label, fa, ba);
    if fb != fa {
        s.redraw(id, fb, bb);
    }
    id
}

fn scratch(truth: &Truth, clip: ground_truth::ClipInfo, w: FrameRange) -> (Editor, Actions) {
    let mut s = Session::new(clip, w.first);
    let mut ids = BTreeMap::new();
    for tid in zigzag(truth, s.at) {
        let (label, boxes) = &truth[&tid];
        ids.insert(tid, draw_object(&mut s, *label, boxes));
    }
    if s.e.objects().any(|o| o.boxes.len() > 1) {
        s.a.count("interpolate every object (Shift+I)", 0, 0, 1);
        s.e.interpolate(&[]).unwrap();
    }
    s.check_pass(truth, &ids, w);
    (s.e, s.a)
}

/// Least run of frames on one truth object, on each side, for the labeller to cut a draft
/// where its identity changes.
const CUT_LEAST_RUN: usize = 3;

/// Where each draft follows one truth object and then another (each for at least
/// [`CUT_LEAST_RUN`] of its boxes, IoU ≥ 0.5): (draft, the first frame on the next object).
fn mixed_at(e: &Editor, promoted: &[u32], truth: &Truth) -> Vec<(u32, usize)> {
    let mut cuts = Vec::new();
    for &d in promoted {
        let Some(o) = e.object(d) else { continue };
        // Runs of one truth object (boxes on none do not break a run): (truth, first frame,
        // boxes).
        let mut runs: Vec<(u32, usize, usize)> = Vec::new();
        for b in &o.boxes {
            let on = truth
                .iter()
                .filter_map(|(tid, (_, bx))| bx.get(&b.frame).map(|t| (t.iou(&b.bbox), *tid)))
                .filter(|(iou, _)| *iou >= 0.5)
                .max_by(|x, y| x.0.total_cmp(&y.0));
            let Some((_, t)) = on else { continue };
            match runs.last_mut() {
                Some(r) if r.0 == t => r.2 += 1,
                _ => runs.push((t, b.frame, 1)),
            }
        }
        // Runs too short to cut at are left in the one before.
        let mut long: Vec<(u32, usize, usize)> = Vec::new();
        for r in runs {
            match long.last_mut() {
                Some(l) if l.0 == r.0 || r.2 < CUT_LEAST_RUN => l.2 += r.2,
                _ => long.push(r),
            }
        }
        cuts.extend(
            long.windows(2)
                .filter(|w| w[0].2 >= CUT_LEAST_RUN)
                .map(|w| (d, w[1].1)),
        );
    }
    cuts
}

/// Makes the cuts `cuts` (S on the draft at the frame), the later ones of a draft first (the
/// draft keeps its first part); returns the drafts, the pieces included.
fn cut_drafts(s: &mut Session, mut promoted: Vec<u32>, cuts: &[(u32, usize)]) -> Vec<u32> {
    let mut cuts = cuts.to_vec();
    cuts.sort_by_key(|&(d, f)| (d, std::cmp::Reverse(f)));
    for (d, f) in cuts {
        s.goto(f);
        s.key_on(d, "cut a draft where its person changes (S)");
        if let Ok(rest) = s.e.split(d, f) {
            s.sel = Some(rest);
            promoted.push(rest);
        }
    }
    promoted.sort_unstable();
    promoted
}

/// Which truth object each draft is of: pairs by overlap (IoU summed over the frames),
/// greatest first, one draft per truth object; then each draft left to the truth object it
/// overlaps most (a fragment, to join). Returns the drafts per truth object, best first, and
/// the drafts that overlap no truth object.
fn assign(e: &Editor, promoted: &[u32], truth: &Truth) -> (BTreeMap<u32, Vec<u32>>, Vec<u32>) {
    let mut pairs: Vec<(f64, u32, u32)> = Vec::new();
    for &d in promoted {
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
    let by_truth = of_truth
        .into_iter()
        .map(|(t, mut ds)| {
            ds.sort_by(|x, y| y.0.total_cmp(&x.0));
            (t, ds.into_iter().map(|(_, d)| d).collect())
        })
        .collect();
    let none = promoted
        .iter()
        .copied()
        .filter(|d| !placed.contains(d))
        .collect();
    (by_truth, none)
}

/// How the labeller makes a truth object out of its drafts.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Way {
    /// Deletes them all and draws the object.
    Draw,
    /// Keeps the best k (joined), corrects its ends, interpolates its gaps (I).
    Keep(usize, Ends),
    /// The same, straightened between its ends (Ctrl+I).
    Straighten(usize, Ends),
}

/// How a kept draft's ends are corrected.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Ends {
    /// Only when off, and moved when that is enough ([`Session::fix`]).
    Fixed,
    /// Redrawn unless within IoU 0.9 of the truth: better ends make a better line between.
    Redrawn,
}

fn fix_end(s: &mut Session, id: u32, f: usize, t: BBox, way: Way) {
    let redraw = matches!(
        way,
        Way::Keep(_, Ends::Redrawn) | Way::Straighten(_, Ends::Redrawn)
    );
    if redraw && s.box_of(id, f).is_none_or(|b| b.iou(&t) < 0.9) {
        s.redraw(id, f, t);
    } else {
        s.fix(id, f, t);
    }
}

/// Makes truth object `tid` out of its drafts `ds` the given way, in two halves: `first`, in
/// the object's first frame (drafts deleted or joined, its class, its boxes outside its span
/// deleted, its first box corrected, straightened), then in its last frame (its last box
/// corrected, its gaps interpolated); the boxes between are left to the check pass. With
/// [`Way::Draw`], `first` does it all (drawn end to end). Returns its id.
fn make_object(
    s: &mut Session,
    ds: &[u32],
    way: Way,
    label: Label,
    bx: &BTreeMap<usize, BBox>,
    first: bool,
) -> u32 {
    let k = match way {
        Way::Draw => 0,
        Way::Keep(k, _) | Way::Straighten(k, _) => k,
    };
    let (&f0, &b0) = bx.iter().next().unwrap();
    let (&f1, &b1) = bx.iter().next_back().unwrap();
    if k == 0 {
        for &d in ds {
            s.delete_object(d);
        }
        let id = draw_object(s, label, bx);
        if bx.len() > 2 {
            s.key_on(id, "interpolate (I)");
            s.e.interpolate(&[id]).unwrap();
        }
        return id;
    }
    let id = ds[0];
    let straighten = matches!(way, Way::Straighten(..));
    // A draft that ends before the object does is straightened once its last box is drawn.
    let short =
        s.e.object(id)
            .and_then(|o| o.boxes.last())
            .is_some_and(|b| b.frame < f1);
    if !first {
        if f1 != f0 {
            fix_end(s, id, f1, b1, way);
        }
        if straighten && short {
            s.key_on(id, "straighten (Ctrl+I)");
            s.e.straighten(id).unwrap();
        }
        if bx.keys().any(|&f| s.box_of(id, f).is_none()) {
            s.key_on(id, "interpolate (I)");
            s.e.interpolate(&[id]).unwrap();
        }
        return id;
    }
    s.goto(f0);
    for &d in &ds[k..] {
        s.delete_object(d);
    }
    for &d in &ds[1..k] {
        s.join(id, d);
    }
    if s.e.object(id).unwrap().label != label {
        s.key_on(id, "change the class (key)");
        s.e.set_label(id, label).unwrap();
    }
    if straighten {
        // Its boxes outside the object's span would be the line's ends.
        let outside: Vec<usize> =
            s.e.object(id)
                .unwrap()
                .boxes
                .iter()
                .map(|b| b.frame)
                .filter(|f| *f < f0 || *f > f1)
                .collect();
        for f in outside {
            s.delete_box(id, f);
        }
    }
    fix_end(s, id, f0, b0, way);
    let short =
        s.e.object(id)
            .and_then(|o| o.boxes.last())
            .is_some_and(|b| b.frame < f1);
    if straighten && !short {
        s.key_on(id, "straighten (Ctrl+I)");
        s.e.straighten(id).unwrap();
    }
    id
}

/// DRAFTS=raw: the drafts as they were before smoothing and spreading: raw boxes, not marked
/// as estimates (so that a correction moves no other box, and promoted or followed boxes are
/// corrected one by one).
fn no_estimates(e: &mut Editor) {
    let mut gt = e.ground_truth();
    for o in &mut gt.objects {
        for b in &mut o.boxes {
            b.estimate = false;
        }
    }
    *e = Editor::new(gt);
    e.set_spread(0.0);
}

fn promote_and_correct(
    truth: &Truth,
    store: &AnalysisStore,
    clip: ground_truth::ClipInfo,
    w: FrameRange,
    straighten_all: bool,
) -> (Editor, Actions, usize) {
    let mut s = Session::new(clip, w.first);
    // From the window's first frame: Ctrl+R promotes the next N frames (N the panel's
    // Propagate N, 10 unless typed: a click on it, the digits, Enter), or the evaluation panel's
    // window dragged on its strip and Shift+R; whichever costs less.
    let len = w.last - w.first + 1;
    let typed = 1 + len.to_string().len() as u32 + 1; // digits, Enter, Ctrl+R
    if len == PROPAGATE_N {
        s.a.count("promote the next N frames (Ctrl+R)", 0, 0, 1);
    } else if 0.6 * f64::from(1 + typed) < 2.5 + 0.6 * 2.0 {
        s.a.count(
            "type N in Propagate N frames, promote the next N frames (Ctrl+R)",
            0,
            1,
            typed,
        );
    } else {
        s.a.count(
            "evaluation panel (E), drag the window on its strip, promote (Shift+R)",
            1,
            0,
            2,
        );
    }
    let raw = std::env::var("DRAFTS").is_ok_and(|v| v == "raw");
    let cands = if raw {
        labelling::track_candidates(store, w)
    } else {
        labelling::smoothed_track_candidates(store, w, &SmoothParams::default())
    };
    let promoted = s.e.promote(&cands).unwrap();
    if raw {
        no_estimates(&mut s.e);
    }
    let n_promoted = promoted.len();
    let cuts = mixed_at(&s.e, &promoted, truth);
    let promoted = cut_drafts(&mut s, promoted, &cuts);
    let (mut of_truth, stray) = assign(&s.e, &promoted, truth);
    for d in stray {
        s.delete_object(d);
    }
    if straighten_all {
        s.a.count("straighten every draft (Ctrl+Shift+I)", 0, 0, 1);
        s.e.straighten_drafts();
    }
    // Per truth object, the way that costs fewest actions (then seconds), the corrections it
    // leaves for the check pass included, going between its ends not (the labeller does the
    // first frames of all, then the last frames) unless it is drawn.
    let mut plan: Vec<(u32, Vec<u32>, Way)> = Vec::new();
    for (&tid, (label, bx)) in truth {
        let ds = of_truth.remove(&tid).unwrap_or_default();
        let mut ways = vec![Way::Draw];
        for k in 1..=ds.len() {
            for ends in [Ends::Fixed, Ends::Redrawn] {
                ways.extend([Way::Keep(k, ends), Way::Straighten(k, ends)]);
            }
        }
        let mut best: Option<((u32, f64), Way)> = None;
        for way in ways {
            let mut t = s.clone();
            t.a = Actions::default();
            t.at = *bx.keys().next().unwrap();
            let id = make_object(&mut t, &ds, way, *label, bx, true);
            if way != Way::Draw {
                make_object(&mut t, &ds, way, *label, bx, false);
            }
            let mut cost = t.a.clone();
            add(&mut cost, &t.fix_cost(id, tid, truth));
            // The one hop from the first frames to the last ones is shared by the drafts kept;
            // any other going to and fro (a list click showing another frame) is this way's.
            let (f0, f1) = (*bx.keys().next().unwrap(), *bx.keys().next_back().unwrap());
            let nav = if way == Way::Draw {
                0
            } else {
                cost.kinds.get(NAV).copied().unwrap_or(0).min(hop(f0, f1))
            };
            let key = (cost.total() - nav, cost.seconds() - 0.6 * nav as f64);
            if best.is_none_or(|b| key < b.0) {
                best = Some((key, way));
            }
        }
        if s.a.trace {
            eprintln!(
                "plan truth {tid}: drafts {ds:?} way {:?} cost {:?}",
                best.unwrap().1,
                best.unwrap().0
            );
        }
        plan.push((tid, ds, best.unwrap().1));
    }
    let mut ids = BTreeMap::new();
    // The drafts kept: first frames in order, then last frames; then the objects drawn.
    let mut kept: Vec<&(u32, Vec<u32>, Way)> = plan.iter().filter(|p| p.2 != Way::Draw).collect();
    // A draft with no box in the object's last frame is taken last, so that it is still
    // selected there (selecting it from the list would show its first frame).
    let no_end = |p: &(u32, Vec<u32>, Way)| {
        let f1 = *truth[&p.0].1.keys().next_back().unwrap();
        p.1.first().is_some_and(|&d| s.box_of(d, f1).is_none())
    };
    kept.sort_by_key(|p| (*truth[&p.0].1.keys().next().unwrap(), no_end(p), p.0));
    for (tid, ds, way) in &kept {
        let (label, bx) = &truth[tid];
        ids.insert(*tid, make_object(&mut s, ds, *way, *label, bx, true));
    }
    let sel = s.sel;
    kept.sort_by_key(|p| {
        let f1 = *truth[&p.0].1.keys().next_back().unwrap();
        (f1, ids.get(&p.0) != sel.as_ref(), p.0)
    });
    for (tid, ds, way) in &kept {
        let (label, bx) = &truth[tid];
        make_object(&mut s, ds, *way, *label, bx, false);
    }
    let drawn: Truth = plan
        .iter()
        .filter(|p| p.2 == Way::Draw)
        .map(|p| (p.0, truth[&p.0].clone()))
        .collect();
    for tid in zigzag(&drawn, s.at) {
        let ds = plan
            .iter()
            .find(|p| p.0 == tid)
            .map(|p| p.1.clone())
            .unwrap_or_default();
        let (label, bx) = &truth[&tid];
        ids.insert(tid, make_object(&mut s, &ds, Way::Draw, *label, bx, true));
    }
    s.check_pass(truth, &ids, w);
    if s.e.objects().any(|o| o.draft) {
        s.a.count("accept every draft (Shift+Enter)", 0, 0, 1);
        let drafts: Vec<u32> = s.e.objects().filter(|o| o.draft).map(|o| o.id).collect();
        s.e.accept(&drafts).unwrap();
    }
    (s.e, s.a, n_promoted)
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
    /// The app's F: the detections, then the template where they lose the object.
    App,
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
    // FOLLOW_RMS: the template's stop threshold (grey levels); FOLLOW_INNER=W,H: the fractions
    // of the box's width and height the template is (1,1 the whole box); to measure them.
    let mut p = labelling::follow::FollowParams::default();
    if let Some(v) = std::env::var("FOLLOW_RMS")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        p.max_rms = v;
    }
    if let Some(v) = std::env::var("FOLLOW_INNER").ok().and_then(|v| {
        v.split(',')
            .map(|x| x.parse().ok())
            .collect::<Option<Vec<f64>>>()
    }) {
        p.inner = (v[0], v[1]);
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
        Follow::App => labelling::follow::follow_object(store, f, b, w.last - f, false, &p, |g| {
            g.checked_sub(w.first)
                .and_then(|i| frames.get(i))
                .map(|img| std::sync::Arc::new(img.clone()))
        })
        .unwrap(),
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
    let mut s = Session::new(clip, w.first);
    let mut ids = BTreeMap::new();
    // Forward through the window: each object drawn in its first frame and followed (F: to
    // the end of the window; the boxes land as estimates of a draft) ...
    let mut by_start: Vec<u32> = truth.keys().copied().collect();
    by_start.sort_by_key(|t| (*truth[t].1.keys().next().unwrap(), *t));
    for &tid in &by_start {
        let (label, bx) = &truth[&tid];
        let (&f0, &b0) = bx.iter().next().unwrap();
        let id = s.draw_new(*label, f0, b0);
        if f0 < w.last {
            s.key_on(id, "follow (F)");
            let followed = follow_from(how, frames, store, w, f0, b0);
            s.e.place_followed(id, &followed).unwrap();
            if std::env::var("DRAFTS").is_ok_and(|v| v == "raw") {
                no_estimates(&mut s.e);
            }
        }
        ids.insert(tid, id);
    }
    // ... then each made right in its last frame (the estimates before it re-fit), and the
    // frames where the following lost it interpolated (I).
    let mut by_end = by_start.clone();
    let sel = s.sel;
    by_end.sort_by_key(|t| {
        let f1 = *truth[t].1.keys().next_back().unwrap();
        (f1, ids.get(t) != sel.as_ref(), *t)
    });
    for tid in by_end {
        let (_, bx) = &truth[&tid];
        let id = ids[&tid];
        let (&f0, _) = bx.iter().next().unwrap();
        let (&f1, &b1) = bx.iter().next_back().unwrap();
        if f1 != f0 {
            s.fix(id, f1, b1);
        }
        if bx.keys().any(|&f| s.box_of(id, f).is_none()) {
            s.key_on(id, "interpolate (I)");
            s.e.interpolate(&[id]).unwrap();
        }
    }
    s.check_pass(truth, &ids, w);
    if s.e.objects().any(|o| o.draft) {
        s.a.count("accept every draft (Shift+Enter)", 0, 0, 1);
        let drafts: Vec<u32> = s.e.objects().filter(|o| o.draft).map(|o| o.id).collect();
        s.e.accept(&drafts).unwrap();
    }
    (s.e, s.a)
}

/// The labels reproduce the truth: every box within TOLERANCE, one id per truth object, the
/// classes right, no extra boxes. Per frame the truth boxes and the labels are paired by the
/// optimal assignment on IoU (two people side by side may both overlap one box by 0.8).
fn check(e: &Editor, truth: &Truth, w: FrameRange) -> Result<(), String> {
    let mut ids = BTreeMap::new();
    let mut n = 0;
    for f in w.frames() {
        let here: Vec<(u32, &Label, &BBox)> = truth
            .iter()
            .filter_map(|(tid, (label, bx))| bx.get(&f).map(|b| (*tid, label, b)))
            .collect();
        let mine = e.boxes_at(f);
        let pairs =
            trafficscope::eval::assign::max_score_assignment(here.len(), mine.len(), |i, j| {
                here[i].2.iou(&mine[j].1.bbox)
            });
        for (i, &(tid, label, t)) in here.iter().enumerate() {
            let hit = pairs
                .iter()
                .find(|(a, _)| *a == i)
                .map(|(_, j)| &mine[*j])
                .filter(|(_, b)| b.bbox.iou(t) >= TOLERANCE)
                .ok_or(format!("truth {tid} frame {f}: no box"))?;
            if hit.0.label != *label {
                return Err(format!("truth {tid}: class {:?}", hit.0.label));
            }
            if *ids.entry(tid).or_insert(hit.0.id) != hit.0.id {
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
    // WINDOWS=FIRST:COUNT,FIRST:COUNT,…: several windows on one analysis of the clip.
    let windows: Vec<FrameRange> = match std::env::var("WINDOWS") {
        Ok(list) => list
            .split(',')
            .map(|w| {
                let (a, n) = w
                    .split_once(':')
                    .ok_or_else(|| anyhow::anyhow!("WINDOWS: {w} is not FIRST:COUNT"))?;
                let (a, n): (usize, usize) = (a.trim().parse()?, n.trim().parse()?);
                Ok(FrameRange::new(a, a + n.max(1) - 1)?)
            })
            .collect::<anyhow::Result<_>>()?,
        Err(_) => vec![FrameRange::new(first, first + len.max(1) - 1)?],
    };
    let opts = ground_truth::ReadOptions {
        class: Some(trafficscope::class::Class::Pedestrian),
        ..Default::default()
    };
    let gt = ground_truth::read_ground_truth(&gt_path, &opts)?;
    let clip = ground_truth::ClipInfo::of_source(&video)?;

    // The drafts come from the pipeline with the app's default parameters (the `default`
    // preset), or another preset: PRESET=paper.
    let preset = std::env::var("PRESET").unwrap_or_else(|_| "default".into());
    let params = trafficscope::Params::preset(&preset)?;
    let h = AnalysisHandle::start(Request::clip(video.clone()), params, || {});
    let mut store = AnalysisStore::default();
    h.wait_into(&mut store)
        .map_err(|e| anyhow::anyhow!("analysis failed: {e}"))?;
    let mut failed = Vec::new();
    for w in windows {
        failed.extend(one_window(&video, &gt, &store, &clip, w, out.as_deref())?);
    }
    if !failed.is_empty() {
        anyhow::bail!(
            "some strategies did not reproduce the truth: {}",
            failed.join("; ")
        );
    }
    Ok(())
}

/// Labels window `w` every way, prints the table; returns the ways that did not reproduce the
/// truth (the others are still measured and printed).
fn one_window(
    video: &std::path::Path,
    gt: &GroundTruth,
    store: &AnalysisStore,
    clip: &ground_truth::ClipInfo,
    w: FrameRange,
    out: Option<&std::path::Path>,
) -> anyhow::Result<Vec<String>> {
    let truth = truth_of(gt, w);
    let boxes: usize = truth.values().map(|(_, b)| b.len()).sum();
    println!(
        "window {w} of {}: {} objects, {boxes} boxes in the truth (IoU tolerance {TOLERANCE})",
        video.display(),
        truth.len()
    );
    let mut src = trafficscope::video::open(video)?;
    let frames = w
        .frames()
        .map(|f| src.read_frame(f - 1))
        .collect::<trafficscope::Result<Vec<_>>>()?;
    let (e1, a1) = scratch(&truth, clip.clone(), w);
    let (e2, a2, promoted) = promote_and_correct(&truth, store, clip.clone(), w, false);
    let (e5, a5, _) = promote_and_correct(&truth, store, clip.clone(), w, true);
    let (e3, a3) = propagate_and_correct(Follow::Template, &truth, &frames, store, clip.clone(), w);
    let (e4, a4) =
        propagate_and_correct(Follow::Detections, &truth, &frames, store, clip.clone(), w);
    let (e6, a6) = propagate_and_correct(Follow::App, &truth, &frames, store, clip.clone(), w);
    let rows = [
        ("from scratch", a1, e1),
        ("promote-and-correct", a2, e2),
        ("promote, straighten all (Ctrl+Shift+I), correct", a5, e5),
        ("propagate-and-correct (template only)", a3, e3),
        ("propagate-and-correct (detections only)", a4, e4),
        (
            "propagate-and-correct (the app's F: detections, then template)",
            a6,
            e6,
        ),
    ];
    let mut failed = Vec::new();
    let scratch_s = rows[0].1.seconds();
    println!("| strategy | drags | clicks | keys | actions | est. time | × from scratch |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    for (name, a, e) in &rows {
        let ok = check(e, &truth, w);
        if let Err(m) = &ok {
            failed.push(format!("{w} {name}: {m}"));
        }
        println!(
            "| {name}{} | {} | {} | {} | {} | {:.0} s | {:.2} |",
            ok.as_ref()
                .err()
                .map_or(String::new(), |m| format!(" (FAILED: {m})")),
            a.drags,
            a.clicks,
            a.keys,
            a.total(),
            a.seconds(),
            a.seconds() / scratch_s.max(1e-9)
        );
    }
    println!("({promoted} tracks promoted; time at 2.5 s per drag, 0.6 s per click or key)");
    for (name, a, _) in &rows {
        let kinds: Vec<String> = a.kinds.iter().map(|(k, n)| format!("{k} {n}")).collect();
        println!("{name}: {}", kinds.join(", "));
    }
    if let Some(p) = out {
        let mut labelled = rows[1].2.ground_truth();
        labelled.annotated = Some(w);
        labelled.provenance = Some(format!(
            "PETS 2009 S2L1 frames {w}, labelled by promote-and-correct (examples/labelling_effort.rs)"
        ));
        ground_truth::json::write(p, &labelled)?;
        println!("wrote {}", p.display());
    }
    Ok(failed)
}
