//! Tuning: a search over the parameter table for the set that scores best against the frames a
//! user labelled, holding part of them out to tell a real gain from tuning to noise.
//!
//! The search is coordinate descent with successive refinement, ordered by what a change
//! costs. The start point is analysed once; every set tried differs from the best so far in one
//! key, so it re-runs from the stored results only the stages that key invalidates
//! ([`crate::analysis::rerun`], as a sweep does): a recognition value re-classifies, a tracking
//! value re-runs tracking on the stored detections, a detection value morphology and tracking
//! on the stored raw masks, and only a background value the whole clip. Each round visits the
//! keys cheapest first (recognition, tracking, detection, background; within a stage in an
//! order drawn from the seed), tries the two values next to each key's current one at the
//! key's level of refinement, keeps the better if it improves the score, and goes on in that
//! direction while it improves (a line search). A key that did not improve is refined (its
//! step halves, or its factor's square root is taken) down to [`space::FINEST`]; the search
//! has converged when a whole round at the finest level changes nothing. Everything but the
//! timing is a function of the inputs and the seed.
//!
//! The clip is analysed only up to [`MARGIN_FRAMES`] frames past the window (the pipeline is
//! causal: later frames change nothing in the window).

pub mod objective;
pub mod space;
mod trail;

pub use objective::{FrameSet, Holdout, Objective, Score, Truth};
pub use trail::{trail_csv, TrailRow};

use crate::analysis::rerun::{self, Rerun};
use crate::analysis::{AnalysisHandle, AnalysisStore, Request};
use crate::ground_truth::FrameRange;
use crate::params::{spec, Stage};
use crate::pipeline::Roi;
use crate::video::{FirstFrames, FrameSource};
use crate::{Error, Params, Result};
use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Frames analysed past the window's end, so that objects confirmed just after it are scored as
/// a whole run would score them.
pub const MARGIN_FRAMES: usize = 50;

/// The holdout warning's threshold: the tuned set's score on the searched frames and on the
/// held-out frames differ by this much more than the start point's did, or the held-out score
/// fell below the start point's.
pub const OVERFIT_GAP: f64 = 0.10;

/// A score must rise by more than this to count as better (ties keep the incumbent).
const EPSILON: f64 = 1e-9;

/// Opens the clip (the whole of it; the search cuts it).
pub type Opener = Arc<dyn Fn() -> Result<Box<dyn FrameSource>> + Send + Sync>;

/// When a search stops (whichever comes first; the start point is always scored).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// Sets of parameters scored, the start point included.
    pub sets: Option<usize>,
    /// Seconds of searching (a set under way is finished).
    pub seconds: Option<f64>,
}

/// What to tune.
#[derive(Clone)]
pub struct TuneSpec {
    pub open: Opener,
    pub start: Params,
    /// The keys the search moves (see [`space::default_keys`]).
    pub keys: Vec<String>,
    pub score: Score,
    pub truth: Truth,
    /// The labelled frames to use, 1-based.
    pub window: FrameRange,
    pub holdout: Holdout,
    pub budget: Budget,
    pub seed: u64,
    pub roi: Option<Arc<Roi>>,
}

/// A parameter set with its scores.
#[derive(Debug, Clone, PartialEq)]
pub struct Scored {
    pub params: Params,
    /// On the frames searched on.
    pub score: f64,
    /// On the held-out frames (`None`: no holdout).
    pub holdout: Option<f64>,
}

/// Why a search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// The budget of sets was spent.
    Budget,
    /// The time was up.
    Time,
    /// A round at the finest level changed nothing.
    Converged,
    /// Interrupted (Ctrl+C, the app's Stop): the best set so far is the result.
    Interrupted,
}

impl Stop {
    pub fn describe(self) -> &'static str {
        match self {
            Stop::Budget => "the budget of sets was spent",
            Stop::Time => "the time was up",
            Stop::Converged => "converged (no step of any key improves the score)",
            Stop::Interrupted => "interrupted: the best set so far",
        }
    }
}

/// What a search found.
#[derive(Debug, Clone)]
pub struct TuneResult {
    pub start: Scored,
    pub best: Scored,
    pub trail: Vec<TrailRow>,
    pub stop: Stop,
    pub seconds: f64,
    pub keys: Vec<String>,
    pub tuned_frames: FrameSet,
    pub held_frames: FrameSet,
    /// Problems that did not stop the search (held-out frames without labels, …).
    pub warnings: Vec<String>,
}

impl TuneResult {
    /// The holdout warning, when the tuned set's held-out score does not follow its score on
    /// the searched frames (see [`OVERFIT_GAP`]).
    pub fn holdout_warning(&self) -> Option<String> {
        let (Some(h0), Some(h1)) = (self.start.holdout, self.best.holdout) else {
            return None;
        };
        let (gap0, gap1) = ((self.start.score - h0).abs(), (self.best.score - h1).abs());
        if h1 < h0 - EPSILON {
            Some(format!(
                "the tuned set scores {h1:.3} on the held-out frames, below the start point's {h0:.3}: the gain on the searched frames (from {:.3} to {:.3}) does not carry over; label more frames or tune fewer keys",
                self.start.score, self.best.score
            ))
        } else if gap1 > gap0 + OVERFIT_GAP {
            Some(format!(
                "the tuned set scores {:.3} on the searched frames and {h1:.3} on the held-out ones, {gap1:.3} apart (the start point: {gap0:.3}; warned above {OVERFIT_GAP} more): it may fit the searched frames' noise",
                self.best.score
            ))
        } else {
            None
        }
    }
}

/// How far a search has got (given to the progress callback after every set).
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    pub sets: usize,
    pub budget: Budget,
    pub elapsed: f64,
    pub start: f64,
    pub best: f64,
    pub last: &'a TrailRow,
}

/// The two frame sets a spec searches on and holds out, checked against its ground truth.
pub fn objectives(spec: &TuneSpec) -> Result<(Objective, Option<Objective>, Vec<String>)> {
    let (tuned, held) = spec.holdout.split(spec.window);
    let tuned = Objective::new(spec.score, &spec.truth, tuned, "searched")?;
    let mut warnings = Vec::new();
    let held = if held.is_empty() {
        None
    } else {
        match Objective::new(spec.score, &spec.truth, held.clone(), "held-out") {
            Ok(o) => Some(o),
            Err(e) => {
                warnings.push(format!("no holdout score: {e}"));
                None
            }
        }
    };
    Ok((tuned, held, warnings))
}

/// Runs a search. `stop` ends it early (the best set so far is the result); `progress` is
/// called after every set scored.
pub fn run(
    spec: &TuneSpec,
    stop: &AtomicBool,
    progress: impl FnMut(&Progress<'_>),
) -> Result<TuneResult> {
    check(spec)?;
    let original = &spec.start;
    let (inner, mut warnings) = mask_only(spec)?;
    let spec = &inner;
    let (tuned, held, more) = objectives(spec)?;
    warnings.extend(more);
    let clip_frames = (spec.open)()?.info().frame_count;
    if spec.window.last > clip_frames {
        return Err(Error::Invalid(format!(
            "frames {} are beyond the clip, which has {clip_frames} frames",
            spec.window
        )));
    }
    let limit = (spec.window.last + MARGIN_FRAMES).min(clip_frames);
    let open = spec.open.clone();
    let prefix: Opener =
        Arc::new(move || Ok(Box::new(FirstFrames::new(open()?, limit)) as Box<dyn FrameSource>));
    let mut search = Search {
        spec,
        tuned,
        held,
        stop,
        started: Instant::now(),
        progress,
        prefix,
        best: None,
        tried: HashSet::new(),
        trail: Vec::new(),
        stopped: None,
        rng: spec.seed ^ 0x9e37_79b9_7f4a_7c15,
    };
    let Some(start) = search.score_start()? else {
        return Err(Error::Cancelled);
    };
    let start_scored = start.scored();
    search.best = Some(start);
    search.descend()?;
    let best = search
        .best
        .as_ref()
        .map_or(start_scored.clone(), Point::scored);
    let (start, best) = (start_scored, best);
    Ok(TuneResult {
        start: Scored {
            params: original.clone(),
            ..start
        },
        best: Scored {
            params: if spec.score.needs_masks() {
                restore(&best.params, original)?
            } else {
                best.params
            },
            ..best
        },
        stop: search.stopped.unwrap_or(Stop::Converged),
        seconds: search.started.elapsed().as_secs_f64(),
        keys: spec.keys.clone(),
        tuned_frames: search.tuned.frames.clone(),
        held_frames: search
            .held
            .as_ref()
            .map(|h| h.frames.clone())
            .unwrap_or_default(),
        trail: search.trail,
        warnings,
    })
}

/// A pixel score reads the final masks only, which tracking and recognition do not touch. Such
/// a search runs without re-identification (whose colour histograms make every detection
/// change re-run the background) and moves no tracking or recognition key; [`restore`] gives
/// the result the start point's values of those.
fn mask_only(tune: &TuneSpec) -> Result<(TuneSpec, Vec<String>)> {
    let mut inner = tune.clone();
    let mut warnings = Vec::new();
    if !tune.score.needs_masks() {
        return Ok((inner, warnings));
    }
    inner.start.reid_frames = 0;
    let later = |k: &String| spec(k).is_some_and(|s| s.stage >= Stage::Tracking);
    let dropped: Vec<String> = inner.keys.iter().filter(|k| later(k)).cloned().collect();
    inner.keys.retain(|k| !later(k));
    if !dropped.is_empty() {
        warnings.push(format!(
            "tracking and recognition change nothing in the masks the {} score reads: not tuned ({})",
            tune.score.name(),
            dropped.join(", ")
        ));
    }
    if inner.keys.is_empty() {
        return Err(Error::Invalid(format!(
            "none of the keys changes the masks the {} score reads: name background or detection keys",
            tune.score.name()
        )));
    }
    Ok((inner, warnings))
}

/// `found` with the tracking and recognition values of `start` (see [`mask_only`]).
fn restore(found: &Params, start: &Params) -> Result<Params> {
    let mut out = found.clone();
    for s in crate::params::SPECS
        .iter()
        .filter(|s| s.stage >= Stage::Tracking)
    {
        if let Some(v) = start.get(s.key) {
            out.set(s.key, v)?;
        }
    }
    Ok(out)
}

fn check(tune: &TuneSpec) -> Result<()> {
    tune.start.validate()?;
    if tune.keys.is_empty() {
        return Err(Error::Invalid("no parameter to tune".into()));
    }
    for k in &tune.keys {
        if spec(k).is_none() {
            return Err(Error::Invalid(format!("unknown parameter `{k}`")));
        }
    }
    if tune.budget.sets == Some(0) {
        return Err(Error::Invalid(
            "a budget of 0 sets scores nothing: give at least 1 (1 scores the start point only)"
                .into(),
        ));
    }
    if let Some(s) = tune.budget.seconds {
        if !(s.is_finite() && s > 0.0) {
            return Err(Error::Invalid(format!(
                "--seconds must be a positive number, got {s}"
            )));
        }
    }
    Ok(())
}

/// A scored set with its analysis (what the next sets re-run from).
struct Point {
    /// Its row in the trail (0-based).
    row: usize,
    params: Params,
    store: AnalysisStore,
    score: f64,
    holdout: Option<f64>,
}

impl Point {
    fn scored(&self) -> Scored {
        Scored {
            params: self.params.clone(),
            score: self.score,
            holdout: self.holdout,
        }
    }
}

struct Search<'a, P> {
    spec: &'a TuneSpec,
    tuned: Objective,
    held: Option<Objective>,
    stop: &'a AtomicBool,
    started: Instant,
    progress: P,
    prefix: Opener,
    best: Option<Point>,
    /// Every set scored (its JSON): none is scored twice.
    tried: HashSet<String>,
    trail: Vec<TrailRow>,
    stopped: Option<Stop>,
    rng: u64,
}

impl<P: FnMut(&Progress<'_>)> Search<'_, P> {
    /// Whether the search must stop before the next set (and why, into `stopped`).
    fn out_of_budget(&mut self) -> bool {
        if self.stopped.is_some() {
            return true;
        }
        let b = self.spec.budget;
        self.stopped = if self.stop.load(Ordering::Relaxed) {
            Some(Stop::Interrupted)
        } else if b.sets.is_some_and(|n| self.trail.len() >= n) {
            Some(Stop::Budget)
        } else if b
            .seconds
            .is_some_and(|s| self.started.elapsed().as_secs_f64() >= s)
        {
            Some(Stop::Time)
        } else {
            None
        };
        self.stopped.is_some()
    }

    /// The start point: a whole analysis (of the clip's first frames).
    fn score_start(&mut self) -> Result<Option<Point>> {
        let t = Instant::now();
        let params = self.spec.start.clone();
        let open = self.prefix.clone();
        let request = Request::open(move || open()).within(self.spec.roi.clone());
        let h = AnalysisHandle::start(request, params.clone(), || {});
        let mut store = AnalysisStore::default();
        if !h.wait_into_unless(&mut store, self.stop)? {
            self.stopped = Some(Stop::Interrupted);
            return Ok(None);
        }
        self.tried.insert(params.to_json_pretty());
        let point = self.finish_point(params, store, None, None, Some(Stage::Background), t)?;
        Ok(Some(point))
    }

    /// Scores `params` (one key of the best set's changed to `value`), re-running from the
    /// best set's analysis; `None` when it was scored before or the search must stop.
    fn score(&mut self, params: Params, key: &str, value: f64) -> Result<Option<Point>> {
        let json = params.to_json_pretty();
        if self.tried.contains(&json) || self.out_of_budget() {
            return Ok(None);
        }
        let Some(best) = &self.best else {
            return Ok(None);
        };
        let t = Instant::now();
        let frames = best.store.info.as_ref().map_or(0, |i| i.frame_count);
        let mut store = best.store.clone();
        let stage = best.params.rerun_from(&params);
        if let Some(plan) = rerun::plan(&best.store, frames, &best.params, &params) {
            let open = self.prefix.clone();
            let roi = self.spec.roi.clone();
            let full = move |p: Params| {
                AnalysisHandle::start(Request::open(move || open()).within(roi), p, || {})
            };
            let h = rerun::start(
                plan,
                &mut store,
                &params,
                self.spec.roi.clone(),
                full,
                || {},
            );
            if let Some(h) = h {
                if !h.wait_into_unless(&mut store, self.stop)? {
                    self.stopped = Some(Stop::Interrupted);
                    return Ok(None);
                }
            }
            debug_assert!(plan != Rerun::Reclassify || store.finished);
        }
        self.tried.insert(json);
        let point = self.finish_point(params, store, Some(key), Some(value), stage, t)?;
        Ok(Some(point))
    }

    /// Scores an analysed set, adds it to the trail and reports progress.
    fn finish_point(
        &mut self,
        params: Params,
        store: AnalysisStore,
        key: Option<&str>,
        value: Option<f64>,
        stage: Option<Stage>,
        t: Instant,
    ) -> Result<Point> {
        let score = self.tuned.of(&store)?;
        let holdout = self.held.as_ref().map(|h| h.of(&store)).transpose()?;
        let best_so_far = self
            .trail
            .last()
            .map_or(score, |r: &TrailRow| r.best.max(score));
        let row = TrailRow {
            set: self.trail.len() + 1,
            key: key.map(String::from),
            value,
            rerun: stage,
            score,
            holdout,
            best: best_so_far,
            accepted: key.is_none(),
            seconds: t.elapsed().as_secs_f64(),
            values: self
                .spec
                .keys
                .iter()
                .map(|k| params.get(k).unwrap_or(f64::NAN))
                .collect(),
        };
        self.trail.push(row);
        let start = self.trail.first().map_or(score, |r| r.score);
        if let Some(last) = self.trail.last() {
            (self.progress)(&Progress {
                sets: self.trail.len(),
                budget: self.spec.budget,
                elapsed: self.started.elapsed().as_secs_f64(),
                start,
                best: best_so_far,
                last,
            });
        }
        Ok(Point {
            row: self.trail.len().saturating_sub(1),
            params,
            store,
            score,
            holdout,
        })
    }

    fn best_score(&self) -> f64 {
        self.best.as_ref().map_or(f64::NEG_INFINITY, |b| b.score)
    }

    /// Makes `point` the best so far.
    fn accept(&mut self, point: Point) {
        if let Some(r) = self.trail.get_mut(point.row) {
            r.accepted = true;
        }
        self.best = Some(point);
    }

    /// The set of the best so far with `key` at `value`, if valid.
    fn with(&self, key: &str, value: f64) -> Option<Params> {
        let mut p = self.best.as_ref()?.params.clone();
        p.set(key, value).ok()?;
        p.validate().ok()?;
        Some(p)
    }

    /// Tries the values next to `key`'s at `level`; keeps the better one if it improves the
    /// score and goes on in its direction while that improves. Whether the key moved.
    fn try_key(&mut self, key: &str, level: u32) -> Result<bool> {
        let (Some(s), Some(current)) = (
            spec(key),
            self.best.as_ref().and_then(|b| b.params.get(key)),
        ) else {
            return Ok(false);
        };
        let mut winner: Option<(f64, Point)> = None;
        for v in space::neighbours(s, current, level) {
            let Some(p) = self.with(key, v) else { continue };
            if let Some(pt) = self.score(p, key, v)? {
                let bar = winner.as_ref().map_or(self.best_score(), |w| w.1.score);
                if pt.score > bar + EPSILON {
                    winner = Some((v, pt));
                }
            }
        }
        let Some((v, pt)) = winner else {
            return Ok(false);
        };
        self.accept(pt);
        let (mut prev, mut cur) = (current, v);
        while let Some(next) = space::further(s, prev, cur) {
            let Some(p) = self.with(key, next) else { break };
            match self.score(p, key, next)? {
                Some(pt) if pt.score > self.best_score() + EPSILON => {
                    self.accept(pt);
                    (prev, cur) = (cur, next);
                }
                _ => break,
            }
        }
        Ok(true)
    }

    /// The keys grouped by what a change of each re-runs from the start point, cheapest first.
    fn keys_by_cost(&self) -> Vec<Vec<String>> {
        let start = &self.spec.start;
        let mut groups: Vec<Vec<String>> = vec![Vec::new(); space::CHEAP_FIRST.len()];
        for k in &self.spec.keys {
            let stage = spec(k)
                .and_then(|s| {
                    let v = start.get(k)?;
                    let n = space::neighbours(s, v, 0).into_iter().next()?;
                    let mut p = start.clone();
                    p.set(k, n).ok()?;
                    start.rerun_from(&p)
                })
                .or_else(|| spec(k).map(|s| s.stage))
                .unwrap_or(Stage::Background);
            let i = space::CHEAP_FIRST
                .iter()
                .position(|&s| s == stage)
                .unwrap_or(space::CHEAP_FIRST.len() - 1);
            groups[i].push(k.clone());
        }
        groups
    }

    fn next_random(&mut self) -> u64 {
        self.rng = self.rng.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.rng;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Rounds of coordinate descent until the budget is spent or nothing improves.
    fn descend(&mut self) -> Result<()> {
        let groups = self.keys_by_cost();
        let mut level: HashMap<String, u32> =
            self.spec.keys.iter().map(|k| (k.clone(), 0)).collect();
        loop {
            let mut moved = false;
            for group in &groups {
                let mut keys = group.clone();
                for i in (1..keys.len()).rev() {
                    let j = (self.next_random() % (i as u64 + 1)) as usize;
                    keys.swap(i, j);
                }
                for k in keys {
                    if self.out_of_budget() {
                        return Ok(());
                    }
                    let l = level.get(&k).copied().unwrap_or(0);
                    if self.try_key(&k, l)? {
                        moved = true;
                    } else if l < space::FINEST {
                        level.insert(k, l + 1);
                    }
                }
            }
            if self.out_of_budget() {
                return Ok(());
            }
            if !moved && level.values().all(|&l| l >= space::FINEST) {
                self.stopped = Some(Stop::Converged);
                return Ok(());
            }
        }
    }
}
