//! Track lanes: every object's life over the clip as one lane of stretches and marks, for a
//! timeline that shows all tracks at once (the app draws them; this module computes them).
//!
//! A lane is a pipeline track or a ground-truth object. Its stretches cover its span from the
//! first to the last frame it appears in: a track is *detected*, *predicted* (the Kalman
//! prediction stood in), *grouped* (hidden inside a merged group) or *missing* (no record of it);
//! a ground-truth object is *labelled* (a keyframe or a box read from a file), *interpolated*, or
//! *missing* (no box). Marks are the object's keyframes and the evaluation's errors on it: a
//! false positive on a track, a miss on an object, a wrong class or an ID switch on both the
//! object and the track it was matched to. Frames are 1-based throughout.

use crate::analysis::AnalysisStore;
use crate::eval::FrameIssues;
use crate::ground_truth::{BoxKind, GroundTruth, Label};
use std::collections::{BTreeMap, BTreeSet, HashMap};

/// Where a lane comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LaneSource {
    /// A pipeline track.
    Track,
    /// A ground-truth object.
    Truth,
}

/// What an object is doing over a stretch of frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StretchKind {
    Detected,
    /// Only the tracker's prediction (no detection associated).
    Predicted,
    /// Hidden inside a group (merged objects).
    Grouped,
    /// A box placed by hand or read from a file (ground truth).
    Labelled,
    /// A box interpolated between keyframes (ground truth).
    Interpolated,
    /// Nothing known of the object in these frames, inside its span.
    Missing,
}

/// Consecutive frames `first..=last` of one kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stretch {
    pub first: usize,
    pub last: usize,
    pub kind: StretchKind,
}

/// The evaluation's errors, as marks on the lanes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ErrorKind {
    FalsePositive,
    Miss,
    WrongClass,
    IdSwitch,
}

impl ErrorKind {
    pub const ALL: [ErrorKind; 4] = [
        ErrorKind::FalsePositive,
        ErrorKind::Miss,
        ErrorKind::WrongClass,
        ErrorKind::IdSwitch,
    ];

    pub fn name(self) -> &'static str {
        match self {
            ErrorKind::FalsePositive => "false positive",
            ErrorKind::Miss => "miss",
            ErrorKind::WrongClass => "wrong class",
            ErrorKind::IdSwitch => "ID switch",
        }
    }
}

/// One object's lane.
#[derive(Debug, Clone, PartialEq)]
pub struct Lane {
    pub source: LaneSource,
    pub id: u32,
    /// The class (a track's final class), or `Ignore` for an ignore region.
    pub label: Label,
    /// A group of merged objects (tracks only).
    pub is_group: bool,
    /// A draft promoted from the pipeline and not yet checked (ground truth only).
    pub draft: bool,
    /// First and last frame it appears in.
    pub first: usize,
    pub last: usize,
    /// Covering `first..=last` in order, without gaps.
    pub stretches: Vec<Stretch>,
    /// Keyframes (ground truth only), in order.
    pub keyframes: Vec<usize>,
    /// The evaluation's errors on it: (frame, kind), in order of frame.
    pub errors: Vec<(usize, ErrorKind)>,
    /// The groups it was hidden in (tracks), or, for a group, the objects it held.
    pub linked: Vec<u32>,
}

impl Lane {
    /// Frames from its first to its last, both included.
    pub fn len(&self) -> usize {
        self.last + 1 - self.first
    }

    pub fn is_empty(&self) -> bool {
        false
    }

    /// Its stretch at `frame`, if the frame is inside its span.
    pub fn stretch_at(&self, frame: usize) -> Option<&Stretch> {
        let i = self.stretches.partition_point(|s| s.last < frame);
        self.stretches.get(i).filter(|s| s.first <= frame)
    }

    /// Whether it has an error of this kind.
    pub fn has_error(&self, kind: ErrorKind) -> bool {
        self.errors.iter().any(|e| e.1 == kind)
    }
}

/// Runs of equal kinds over `first..=last`, from the kind of each frame.
fn runs(first: usize, last: usize, kind_of: impl Fn(usize) -> StretchKind) -> Vec<Stretch> {
    let mut out: Vec<Stretch> = Vec::new();
    for f in first..=last {
        let kind = kind_of(f);
        match out.last_mut() {
            Some(s) if s.kind == kind && s.last + 1 == f => s.last = f,
            _ => out.push(Stretch {
                first: f,
                last: f,
                kind,
            }),
        }
    }
    out
}

/// The pipeline's tracks as lanes (confirmed objects, a re-identified tentative id under the
/// earlier object's id, as the evaluation scores them), ordered by first frame then id.
pub fn track_lanes(store: &AnalysisStore) -> Vec<Lane> {
    let id_of = |id: u32| store.aliases.get(&id).copied().unwrap_or(id);
    // (frame → kind) per object, and group links.
    let mut frames: BTreeMap<u32, BTreeMap<usize, StretchKind>> = BTreeMap::new();
    let mut linked: HashMap<u32, BTreeSet<u32>> = HashMap::new();
    let done = store.frames_done().min(store.records.len());
    for r in &store.records[..done] {
        let f = r.frame_idx + 1;
        for o in r.objects.iter().filter(|o| o.confirmed) {
            let kind = if o.detected {
                StretchKind::Detected
            } else {
                StretchKind::Predicted
            };
            let id = id_of(o.id);
            let slot = frames.entry(id).or_default().entry(f).or_insert(kind);
            if kind == StretchKind::Detected {
                *slot = kind;
            }
            for h in &o.hidden {
                let child = id_of(h.id);
                let e = frames.entry(child).or_default();
                e.entry(f).or_insert(StretchKind::Grouped);
                linked.entry(child).or_default().insert(id);
                linked.entry(id).or_default().insert(child);
            }
        }
    }
    let mut out = Vec::new();
    for (id, by_frame) in frames {
        let Some(summary) = store.objects.get(&id) else {
            continue;
        };
        let (Some((&first, _)), Some((&last, _))) =
            (by_frame.first_key_value(), by_frame.last_key_value())
        else {
            continue;
        };
        let stretches = runs(first, last, |f| {
            by_frame.get(&f).copied().unwrap_or(StretchKind::Missing)
        });
        out.push(Lane {
            source: LaneSource::Track,
            id,
            label: Label::from(summary.class),
            is_group: summary.is_group,
            draft: false,
            first,
            last,
            stretches,
            keyframes: Vec::new(),
            errors: Vec::new(),
            linked: linked
                .remove(&id)
                .map(|s| s.into_iter().collect())
                .unwrap_or_default(),
        });
    }
    out.sort_by_key(|l| (l.first, l.id));
    out
}

/// The ground-truth objects as lanes, ordered by first frame then id.
pub fn truth_lanes(gt: &GroundTruth) -> Vec<Lane> {
    let mut out = Vec::new();
    for o in &gt.objects {
        let (Some(a), Some(b)) = (o.boxes.first(), o.boxes.last()) else {
            continue;
        };
        let stretches = runs(a.frame, b.frame, |f| match o.box_at(f) {
            Some(b) if b.kind == BoxKind::Interpolated => StretchKind::Interpolated,
            Some(_) => StretchKind::Labelled,
            None => StretchKind::Missing,
        });
        out.push(Lane {
            source: LaneSource::Truth,
            id: o.id,
            label: o.label,
            is_group: false,
            draft: o.draft,
            first: a.frame,
            last: b.frame,
            stretches,
            keyframes: o.keyframe_frames().collect(),
            errors: Vec::new(),
            linked: Vec::new(),
        });
    }
    out.sort_by_key(|l| (l.first, l.id));
    out
}

/// Puts the evaluation's errors on the lanes they concern (see the module's documentation).
pub fn mark_errors(lanes: &mut [Lane], issues: &[FrameIssues]) {
    let mut index: HashMap<(LaneSource, u32), usize> = HashMap::new();
    for (i, l) in lanes.iter().enumerate() {
        index.insert((l.source, l.id), i);
    }
    let mut put = |source: LaneSource, id: u32, frame: usize, kind: ErrorKind| {
        if let Some(&i) = index.get(&(source, id)) {
            lanes[i].errors.push((frame, kind));
        }
    };
    use LaneSource::{Track, Truth};
    for fi in issues {
        let f = fi.frame;
        for (id, _) in &fi.false_positives {
            put(Track, *id, f, ErrorKind::FalsePositive);
        }
        for (id, _) in &fi.misses {
            put(Truth, *id, f, ErrorKind::Miss);
        }
        for (g, p, _) in &fi.wrong_class {
            put(Truth, *g, f, ErrorKind::WrongClass);
            put(Track, *p, f, ErrorKind::WrongClass);
        }
        for (g, p, _) in &fi.id_switches {
            put(Truth, *g, f, ErrorKind::IdSwitch);
            put(Track, *p, f, ErrorKind::IdSwitch);
        }
    }
    for l in lanes.iter_mut() {
        l.errors.sort();
    }
}

/// Every lane: the tracks, then the ground truth, with the errors marked.
pub fn build(store: &AnalysisStore, gt: Option<&GroundTruth>, issues: &[FrameIssues]) -> Vec<Lane> {
    let mut lanes = track_lanes(store);
    if let Some(gt) = gt {
        lanes.extend(truth_lanes(gt));
    }
    mark_errors(&mut lanes, issues);
    lanes
}

/// Which lanes to show.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneFilter {
    pub tracks: bool,
    pub truth: bool,
    /// Labels shown (car, bike, pedestrian, ignore); groups are shown with their class.
    pub labels: [bool; 4],
    /// Lanes shorter than this many frames are hidden (1: none).
    pub min_length: usize,
    /// When set, only lanes with an error of this kind.
    pub error: Option<ErrorKind>,
}

impl Default for LaneFilter {
    fn default() -> Self {
        Self {
            tracks: true,
            truth: true,
            labels: [true; 4],
            min_length: 1,
            error: None,
        }
    }
}

fn label_index(l: Label) -> usize {
    match l {
        Label::Car => 0,
        Label::Bike => 1,
        Label::Pedestrian => 2,
        Label::Ignore => 3,
    }
}

impl LaneFilter {
    pub fn shows(&self, lane: &Lane) -> bool {
        let source = match lane.source {
            LaneSource::Track => self.tracks,
            LaneSource::Truth => self.truth,
        };
        source
            && self.labels[label_index(lane.label)]
            && lane.len() >= self.min_length
            && self.error.is_none_or(|k| lane.has_error(k))
    }

    /// Whether a track of this span passes the minimum length (the filter that hides short
    /// tracks everywhere: overlay, object list).
    pub fn long_enough(&self, first: usize, last: usize) -> bool {
        last + 1 >= first + self.min_length
    }
}

/// The horizontal axis of the lanes: which frames are visible, zoomed and panned. Frame `f`
/// (1-based) spans `f..f + 1` on the axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneAxis {
    /// The axis position at the left edge (1 = the start of the first frame).
    pub start: f64,
    /// Frames across the width.
    pub span: f64,
    /// Frames in the clip.
    pub frames: usize,
}

impl LaneAxis {
    /// The whole clip.
    pub fn whole(frames: usize) -> Self {
        Self {
            start: 1.0,
            span: frames.max(1) as f64,
            frames: frames.max(1),
        }
    }

    /// Position (0 = left edge, 1 = right edge) of axis position `u` (`f` is the start of
    /// frame `f`, `f + 0.5` its middle).
    pub fn pos(&self, u: f64) -> f64 {
        (u - self.start) / self.span
    }

    /// The frame under position `x` (0..1), clamped to the clip.
    pub fn frame_at(&self, x: f64) -> usize {
        let f = (self.start + x * self.span).floor() as i64;
        f.clamp(1, self.frames as i64) as usize
    }

    /// Zooms by `factor` (> 1 zooms in) keeping the frame under `x` (0..1) where it is; at most
    /// the whole clip, at least 10 frames across.
    pub fn zoom(&mut self, factor: f64, x: f64) {
        if !(factor.is_finite() && factor > 0.0 && x.is_finite()) {
            return;
        }
        let at = self.start + x * self.span;
        let span = (self.span / factor).clamp(10.0_f64.min(self.frames as f64), self.frames as f64);
        self.span = span;
        self.start = at - x * span;
        self.clamp();
    }

    /// Pans by a fraction of the width (positive: later frames).
    pub fn pan(&mut self, dx: f64) {
        if dx.is_finite() {
            self.start += dx * self.span;
            self.clamp();
        }
    }

    /// Brings `frame` into view (keeping the zoom).
    pub fn follow(&mut self, frame: usize) {
        let f = frame as f64;
        if f < self.start || f + 1.0 > self.start + self.span {
            self.start = f - self.span * 0.5;
            self.clamp();
        }
    }

    fn clamp(&mut self) {
        let max = self.frames as f64 + 1.0 - self.span;
        self.start = self.start.clamp(1.0, max.max(1.0));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::FrameIssues;
    use crate::geometry::BBox;
    use crate::ground_truth::{GtBox, GtObject};

    fn gt() -> GroundTruth {
        let mut o = GtObject::new(3, Label::Pedestrian);
        for f in [5, 9] {
            o.boxes
                .push(GtBox::keyframe(f, BBox::new(0.0, 0.0, 4.0, 4.0)));
        }
        o.fill_interpolated();
        o.boxes
            .push(GtBox::keyframe(12, BBox::new(0.0, 0.0, 4.0, 4.0)));
        GroundTruth {
            objects: vec![o],
            ..Default::default()
        }
    }

    #[test]
    fn truth_lanes_have_labelled_interpolated_and_missing_stretches() {
        let lanes = truth_lanes(&gt());
        assert_eq!(lanes.len(), 1);
        let l = &lanes[0];
        assert_eq!((l.first, l.last, l.len()), (5, 12, 8));
        let kinds: Vec<_> = l
            .stretches
            .iter()
            .map(|s| (s.first, s.last, s.kind))
            .collect();
        use StretchKind::*;
        assert_eq!(
            kinds,
            vec![
                (5, 5, Labelled),
                (6, 8, Interpolated),
                (9, 9, Labelled),
                (10, 11, Missing),
                (12, 12, Labelled)
            ]
        );
        assert_eq!(l.keyframes, vec![5, 9, 12]);
        assert_eq!(l.stretch_at(7).map(|s| s.kind), Some(Interpolated));
        assert_eq!(l.stretch_at(13), None);
        assert_eq!(l.stretch_at(4), None);
    }

    #[test]
    fn errors_land_on_the_lanes_they_concern() {
        let b = BBox::new(0.0, 0.0, 1.0, 1.0);
        let mut lanes = truth_lanes(&gt());
        lanes.push(Lane {
            source: LaneSource::Track,
            id: 3,
            ..lanes[0].clone()
        });
        lanes[1].errors.clear();
        let issues = vec![
            FrameIssues {
                frame: 6,
                false_positives: vec![(3, b)],
                misses: vec![(3, b)],
                ..Default::default()
            },
            FrameIssues {
                frame: 9,
                id_switches: vec![(3, 3, b)],
                wrong_class: vec![(3, 7, b)],
                ..Default::default()
            },
        ];
        mark_errors(&mut lanes, &issues);
        use ErrorKind::*;
        assert_eq!(
            lanes[0].errors,
            vec![(6, Miss), (9, WrongClass), (9, IdSwitch)]
        );
        // The track with id 7 does not exist: nothing on track 3 for it.
        assert_eq!(lanes[1].errors, vec![(6, FalsePositive), (9, IdSwitch)]);
        let mut f = LaneFilter {
            error: Some(FalsePositive),
            ..Default::default()
        };
        assert!(!f.shows(&lanes[0]) && f.shows(&lanes[1]));
        f.error = None;
        f.tracks = false;
        assert!(f.shows(&lanes[0]) && !f.shows(&lanes[1]));
        f.min_length = 9;
        assert!(!f.shows(&lanes[0]));
        assert!(f.long_enough(5, 13) && !f.long_enough(5, 12));
        f.min_length = 1;
        f.labels[2] = false;
        assert!(!f.shows(&lanes[0]));
    }

    #[test]
    fn track_lanes_follow_detections_predictions_and_groups() {
        use crate::analysis::{AnalysisEvent, AnalysisHandle};
        let spec = crate::video::synth::three_objects_scene(None);
        let request = crate::analysis::Request::source(Box::new(spec.source()));
        let h = AnalysisHandle::start(request, crate::Params::paper(), || {});
        let mut store = AnalysisStore::default();
        let mut done = false;
        // Well under a second; a hung analysis fails here instead of blocking the run.
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
        while !done {
            assert!(
                std::time::Instant::now() < deadline,
                "the analysis of the synthetic clip did not finish within 120 s"
            );
            for e in h.drain() {
                done |= matches!(e, AnalysisEvent::Finished { .. } | AnalysisEvent::Failed(_));
                store.apply(e);
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        let lanes = track_lanes(&store);
        assert!(!lanes.is_empty());
        for l in &lanes {
            // Stretches cover the span without gaps or overlaps.
            assert_eq!(l.stretches.first().map(|s| s.first), Some(l.first));
            assert_eq!(l.stretches.last().map(|s| s.last), Some(l.last));
            for w in l.stretches.windows(2) {
                assert_eq!(w[0].last + 1, w[1].first);
                assert_ne!(w[0].kind, w[1].kind);
            }
            let s = &store.objects[&l.id];
            assert_eq!(l.first, s.first_frame_idx + 1, "lane {}", l.id);
            assert!(l.last > s.last_frame_idx);
        }
        let detected = |l: &Lane| {
            l.stretches
                .iter()
                .filter(|s| s.kind == StretchKind::Detected)
                .map(|s| s.last + 1 - s.first)
                .sum::<usize>()
        };
        let total: usize = lanes.iter().map(detected).sum();
        assert!(total >= 150, "{total} detected frames");
        if let Some(g) = lanes.iter().find(|l| l.is_group) {
            assert!(!g.linked.is_empty(), "a group lists what it held");
            for c in &g.linked {
                let child = lanes.iter().find(|l| l.id == *c && !l.is_group);
                if let Some(child) = child {
                    assert!(child.linked.contains(&g.id));
                    assert!(child
                        .stretches
                        .iter()
                        .any(|s| s.kind == StretchKind::Grouped));
                }
            }
        }
    }

    #[test]
    fn the_axis_zooms_around_the_pointer_and_stays_inside_the_clip() {
        let mut a = LaneAxis::whole(800);
        assert_eq!(a.frame_at(0.0), 1);
        assert_eq!(a.frame_at(0.9999), 800);
        assert!((a.pos(1.0)).abs() < 1e-9);
        let under = a.frame_at(0.25);
        a.zoom(4.0, 0.25);
        assert!((a.span - 200.0).abs() < 1e-9);
        assert_eq!(a.frame_at(0.25), under);
        a.pan(-10.0);
        assert_eq!(a.frame_at(0.0), 1);
        a.pan(10.0);
        assert_eq!(a.frame_at(0.9999), 800);
        a.zoom(1000.0, 0.5);
        assert!((a.span - 10.0).abs() < 1e-9);
        a.zoom(0.0001, 0.5);
        assert_eq!(a, LaneAxis::whole(800));
        a.zoom(8.0, 0.5);
        a.follow(3);
        assert_eq!(a.frame_at(0.0), 1);
        a.zoom(f64::NAN, 0.5);
        assert!(a.span.is_finite());
    }
}
