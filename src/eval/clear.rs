//! CLEAR MOT and identity scores over a sequence of frames.
//!
//! - TP, FP, FN from the per-frame matching ([`super::matching`]); MOTA = 1 − (FN + FP + IDSW)/GT,
//!   MODA = 1 − (FN + FP)/GT, MOTP = mean IoU of the matches (TrackEval's; py-motmetrics reports
//!   1 − this), precision TP/(TP + FP), recall TP/GT.
//! - IDSW: a match of an object to another prediction id than its last match.
//! - Frag: for each object, the number of times its tracking resumes after a miss, counted
//!   over the frames where it is present (py-motmetrics' definition; frames where the object is
//!   absent from the ground truth do not break it).
//! - MT/PT/ML: objects matched in ≥ 80 %, in [20 %, 80 %), and < 20 % of the frames they are
//!   present in (py-motmetrics' boundaries).
//! - IDF1, IDP, IDR from one global optimal assignment of ground-truth ids to prediction ids
//!   maximising the frames where the pair overlaps with IoU ≥ threshold (IDTP).
//!
//! A ratio with a zero denominator is NaN (`null` in JSON).

use super::matching::{self, Continuity, Frame, Pair};
use pathfinding::kuhn_munkres::kuhn_munkres;
use pathfinding::matrix::Matrix;
use serde::Serialize;
use std::collections::{BTreeMap, HashMap};

/// The CLEAR MOT and identity scores of a sequence.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct ClearMetrics {
    pub mota: f64,
    pub motp: f64,
    pub moda: f64,
    pub idf1: f64,
    pub idp: f64,
    pub idr: f64,
    pub precision: f64,
    pub recall: f64,
    pub tp: u64,
    pub fp: u64,
    #[serde(rename = "fn")]
    pub fn_: u64,
    pub idsw: u64,
    pub frag: u64,
    /// Ground-truth boxes (not ignore).
    pub gt: u64,
    /// Kept predictions (not dropped on ignore regions).
    pub detections: u64,
    /// Distinct ground-truth objects.
    pub objects: u64,
    pub mt: u64,
    pub pt: u64,
    pub ml: u64,
    pub idtp: u64,
    pub idfp: u64,
    #[serde(rename = "idfn")]
    pub idfn: u64,
}

/// The matching outcome of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameOutcome {
    pub frame: usize,
    pub pairs: Vec<Pair>,
    /// Per prediction: dropped for matching an ignore region.
    pub ignored: Vec<bool>,
}

/// `a / b`, or NaN (undefined) when `b` is 0.
pub(crate) fn ratio(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        f64::NAN
    } else {
        a / b
    }
}

/// Matches every frame in order and scores the sequence.
pub fn evaluate_frames(
    frames: &[Frame],
    threshold: f64,
    continuity: Continuity,
) -> (Vec<FrameOutcome>, ClearMetrics) {
    let mut outcomes = Vec::with_capacity(frames.len());
    let mut m = ClearMetrics::default();
    let mut iou_sum = 0.0;
    let mut previous_frame: HashMap<u32, u32> = HashMap::new();
    let mut last_match: HashMap<u32, u32> = HashMap::new();
    // Per gt id: frames present, frames matched, tracked runs, tracked in its last present frame.
    let mut present: BTreeMap<u32, (u64, u64, u64, bool)> = BTreeMap::new();
    let mut potential: HashMap<(u32, u32), u64> = HashMap::new();
    for f in frames {
        let ignored = matching::ignored_predictions(f, threshold);
        let pairs = {
            let prefer = |g: u32| match continuity {
                Continuity::PreviousFrame => previous_frame.get(&g).copied(),
                Continuity::LastMatch => last_match.get(&g).copied(),
            };
            let keep: Vec<bool> = ignored.iter().map(|&i| !i).collect();
            matching::match_frame(f, &keep, prefer, threshold)
        };
        let kept = ignored.iter().filter(|&&i| !i).count() as u64;
        m.tp += pairs.len() as u64;
        m.fp += kept - pairs.len() as u64;
        m.fn_ += (f.gt.len() - pairs.len()) as u64;
        m.gt += f.gt.len() as u64;
        m.detections += kept;
        let mut matched_of_gt = vec![None; f.gt.len()];
        previous_frame.clear();
        for p in &pairs {
            let (g, h) = (f.gt[p.gt].id, f.pred[p.pred].id);
            iou_sum += p.iou;
            if last_match.get(&g).is_some_and(|&prev| prev != h) {
                m.idsw += 1;
            }
            last_match.insert(g, h);
            previous_frame.insert(g, h);
            matched_of_gt[p.gt] = Some(h);
        }
        for (i, g) in f.gt.iter().enumerate() {
            let e = present.entry(g.id).or_insert((0, 0, 0, false));
            e.0 += 1;
            let tracked = matched_of_gt[i].is_some();
            if tracked {
                e.1 += 1;
                if !e.3 {
                    e.2 += 1;
                }
            }
            e.3 = tracked;
        }
        for (j, p) in f.pred.iter().enumerate() {
            if ignored[j] {
                continue;
            }
            for g in &f.gt {
                if matching::passes(g.bbox.iou(&p.bbox), threshold) {
                    *potential.entry((g.id, p.id)).or_default() += 1;
                }
            }
        }
        outcomes.push(FrameOutcome {
            frame: f.frame,
            pairs,
            ignored,
        });
    }
    m.objects = present.len() as u64;
    for &(n, matched, runs, _) in present.values() {
        let r = matched as f64 / n as f64;
        if r >= 0.8 {
            m.mt += 1;
        } else if r >= 0.2 {
            m.pt += 1;
        } else {
            m.ml += 1;
        }
        m.frag += runs.saturating_sub(1);
    }
    m.idtp = identity_tp(&potential);
    m.idfn = m.gt.saturating_sub(m.idtp);
    m.idfp = m.detections.saturating_sub(m.idtp);
    let (tp, fp, fn_, gt) = (m.tp as f64, m.fp as f64, m.fn_ as f64, m.gt as f64);
    m.mota = 1.0 - ratio(fn_ + fp + m.idsw as f64, gt);
    m.moda = 1.0 - ratio(fn_ + fp, gt);
    m.motp = ratio(iou_sum, tp);
    m.precision = ratio(tp, tp + fp);
    m.recall = ratio(tp, gt);
    let (idtp, idfp, idfn) = (m.idtp as f64, m.idfp as f64, m.idfn as f64);
    m.idp = ratio(idtp, idtp + idfp);
    m.idr = ratio(idtp, idtp + idfn);
    m.idf1 = ratio(2.0 * idtp, 2.0 * idtp + idfp + idfn);
    (outcomes, m)
}

/// The largest total of frames over a one-to-one assignment of gt ids to prediction ids.
/// The assignment is solved on each connected component of the graph of pairs that share a
/// frame on its own (exact: no pair joins two components), so that ground truth with many
/// short objects (COCO boxes, one object per box) costs the size of its components, not the
/// cube of its object count.
fn identity_tp(potential: &HashMap<(u32, u32), u64>) -> u64 {
    if potential.is_empty() {
        return 0;
    }
    let mut gts: Vec<u32> = potential.keys().map(|k| k.0).collect();
    let mut preds: Vec<u32> = potential.keys().map(|k| k.1).collect();
    gts.sort_unstable();
    gts.dedup();
    preds.sort_unstable();
    preds.dedup();
    let gi: HashMap<u32, usize> = gts.iter().enumerate().map(|(i, &g)| (g, i)).collect();
    let pi: HashMap<u32, usize> = preds.iter().enumerate().map(|(i, &p)| (p, i)).collect();
    // Union-find over gt nodes 0..G and prediction nodes G..G+P.
    let g_n = gts.len();
    let mut parent: Vec<usize> = (0..g_n + preds.len()).collect();
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for &(g, p) in potential.keys() {
        let (a, b) = (root(&mut parent, gi[&g]), root(&mut parent, g_n + pi[&p]));
        if a != b {
            parent[a] = b;
        }
    }
    // Each component's pairs, in a deterministic order.
    let mut pairs: Vec<((u32, u32), u64)> = potential.iter().map(|(&k, &v)| (k, v)).collect();
    pairs.sort_unstable();
    type Pairs = Vec<((u32, u32), u64)>;
    let mut components: HashMap<usize, Pairs> = HashMap::new();
    for (k, v) in pairs {
        let r = root(&mut parent, gi[&k.0]);
        components.entry(r).or_default().push((k, v));
    }
    let mut total = 0i64;
    for pairs in components.values() {
        if let [(_, v)] = pairs.as_slice() {
            total += *v as i64;
            continue;
        }
        let mut cg: Vec<u32> = pairs.iter().map(|p| p.0 .0).collect();
        let mut cp: Vec<u32> = pairs.iter().map(|p| p.0 .1).collect();
        cg.sort_unstable();
        cg.dedup();
        cp.sort_unstable();
        cp.dedup();
        let n = cg.len().max(cp.len());
        let lg: HashMap<u32, usize> = cg.iter().enumerate().map(|(i, &g)| (g, i)).collect();
        let lp: HashMap<u32, usize> = cp.iter().enumerate().map(|(i, &p)| (p, i)).collect();
        let mut w = Matrix::new(n, n, 0i64);
        for &((g, p), c) in pairs {
            w[(lg[&g], lp[&p])] = c as i64;
        }
        let (t, _) = kuhn_munkres(&w);
        total += t.max(0);
    }
    total.max(0) as u64
}
