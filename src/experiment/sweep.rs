//! Parameter sweeps: the clip analysed once, then again for each value of one parameter,
//! re-running only the stages that parameter invalidates, with a score per value.

use crate::analysis::{rerun, AnalysisHandle, AnalysisStore, Request, StagesRan};
use crate::eval::pixel::PixelCounts;
use crate::eval::Summary;
use crate::ground_truth::GroundTruth;
use crate::params::{Params, Stage};
use crate::pipeline::Counts;
use crate::{Error, Result};
use serde::Serialize;
use std::path::PathBuf;

pub use crate::ground_truth::cdnet::CdnetTruth;

/// CDnet F-measure (and counts) of an analysis's final masks.
pub fn cdnet_score(truth: &CdnetTruth, store: &AnalysisStore) -> PixelCounts {
    let mut c = PixelCounts::default();
    for (k, gt) in &truth.frames {
        if let Some(r) = store.record(*k) {
            c.add_frame(&r.mask.decode().data, gt, truth.roi.as_deref());
        }
    }
    c
}

/// One value of a sweep and its scores.
#[derive(Debug, Clone, Serialize)]
pub struct SweepRow {
    pub value: f64,
    pub car: u32,
    pub bike: u32,
    pub pedestrian: u32,
    pub total: u32,
    /// CDnet F-measure (with CDnet ground truth).
    pub f_measure: Option<f64>,
    /// CLEAR MOT and identity scores, L/K (with box ground truth).
    pub mota: Option<f64>,
    pub idf1: Option<f64>,
    pub hota: Option<f64>,
    pub l_over_k: Option<f64>,
    pub tp: Option<u64>,
    pub fp: Option<u64>,
    #[serde(rename = "fn")]
    pub fn_: Option<u64>,
    /// What this value re-ran, and how long it took.
    pub stage: Option<Stage>,
    pub frames_rerun: usize,
    pub seconds: f64,
}

/// What to sweep.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    pub source: PathBuf,
    pub base: Params,
    pub param: String,
    pub values: Vec<f64>,
    pub ground_truth: Option<GroundTruth>,
    pub cdnet: Option<CdnetTruth>,
    /// Where detection happens (`None`: the whole frame).
    pub roi: Option<std::sync::Arc<crate::pipeline::Roi>>,
}

/// `from`, `from + step`, … up to `to` (inclusive, within rounding).
pub fn values(from: f64, to: f64, step: f64) -> Result<Vec<f64>> {
    if !(from.is_finite() && to.is_finite() && step.is_finite()) || step <= 0.0 || to < from {
        return Err(Error::Invalid(format!(
            "a sweep needs from ≤ to and a step > 0 (got from {from}, to {to}, step {step})"
        )));
    }
    let n = ((to - from) / step + 1e-9).floor() as usize + 1;
    if n > 10_000 {
        return Err(Error::Invalid(format!(
            "{n} values are too many for one sweep (at most 10000)"
        )));
    }
    Ok((0..n)
        .map(|i| ((from + i as f64 * step) * 1e9).round() / 1e9)
        .collect())
}

fn scores(
    spec: &SweepSpec,
    value: f64,
    store: &AnalysisStore,
    stage: Option<Stage>,
    ran: StagesRan,
    seconds: f64,
) -> SweepRow {
    let t: Counts = store.totals;
    let mut row = SweepRow {
        value,
        car: t.car,
        bike: t.bike,
        pedestrian: t.pedestrian,
        total: t.total(),
        f_measure: spec
            .cdnet
            .as_ref()
            .map(|c| cdnet_score(c, store).scores().f_measure),
        mota: None,
        idf1: None,
        hota: None,
        l_over_k: None,
        tp: None,
        fp: None,
        fn_: None,
        stage,
        frames_rerun: ran.background.max(ran.detection).max(ran.tracking),
        seconds,
    };
    if let Some(gt) = &spec.ground_truth {
        if let Ok(r) = Summary::of(gt, &crate::analysis::predictions(store)) {
            row.mota = Some(r.mota);
            row.idf1 = Some(r.idf1);
            row.hota = Some(r.hota);
            row.l_over_k = Some(r.l_over_k);
            row.tp = Some(r.tp);
            row.fp = Some(r.fp);
            row.fn_ = Some(r.fn_);
        }
    }
    row
}

/// Runs a sweep; `progress(done, total)` is called after each value.
pub fn run(spec: &SweepSpec, progress: impl FnMut(usize, usize)) -> Result<Vec<SweepRow>> {
    // Refuse bad values before the analysis, not after.
    for &v in &spec.values {
        let mut p = spec.base.clone();
        p.set(&spec.param, v)?;
        p.validate()?;
    }
    // The base analysis, kept; each value re-runs from the stage its parameter invalidates.
    let mut base = AnalysisStore::default();
    let request = Request::clip(spec.source.clone()).within(spec.roi.clone());
    AnalysisHandle::start(request, spec.base.clone(), || {}).wait_into(&mut base)?;
    run_with_base(spec, &base, progress)
}

/// [`run`] from an existing analysis of the clip with `spec.base` (the app's).
pub fn run_with_base(
    spec: &SweepSpec,
    base: &AnalysisStore,
    mut progress: impl FnMut(usize, usize),
) -> Result<Vec<SweepRow>> {
    let mut sets = Vec::new();
    for &v in &spec.values {
        let mut p = spec.base.clone();
        p.set(&spec.param, v)?;
        p.validate()?;
        sets.push((v, p));
    }
    let info = base
        .info
        .clone()
        .ok_or_else(|| Error::Invalid("the analysis did not start".into()))?;
    let mut rows = Vec::new();
    for (i, (v, p)) in sets.iter().enumerate() {
        let started = std::time::Instant::now();
        let stage = spec.base.rerun_from(p);
        let mut store = base.clone();
        let plan = rerun::plan(base, info.frame_count, &spec.base, p);
        if let Some(plan) = plan {
            let full = |p: Params| {
                AnalysisHandle::start(
                    Request::clip(spec.source.clone()).within(spec.roi.clone()),
                    p,
                    || {},
                )
            };
            if let Some(h) = rerun::start(plan, &mut store, p, spec.roi.clone(), full, || {}) {
                h.wait_into(&mut store)?;
            }
        }
        let ran = store.ran.unwrap_or_default();
        rows.push(scores(
            spec,
            *v,
            &store,
            stage,
            ran,
            started.elapsed().as_secs_f64(),
        ));
        progress(i + 1, sets.len());
    }
    Ok(rows)
}

/// The rows as CSV (empty cells where a score needs ground truth that was not given).
pub fn to_csv(param: &str, rows: &[SweepRow]) -> String {
    let opt = |v: Option<f64>| v.map(|x| format!("{x:.6}")).unwrap_or_default();
    let opti = |v: Option<u64>| v.map(|x| x.to_string()).unwrap_or_default();
    let mut s = format!("{param},car,bike,pedestrian,total,f_measure,mota,idf1,hota,l_over_k,tp,fp,fn,stage,frames_rerun,seconds\n");
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.3}\n",
            r.value,
            r.car,
            r.bike,
            r.pedestrian,
            r.total,
            opt(r.f_measure),
            opt(r.mota),
            opt(r.idf1),
            opt(r.hota),
            opt(r.l_over_k),
            opti(r.tp),
            opti(r.fp),
            opti(r.fn_),
            r.stage
                .map(|s| format!("{s:?}").to_lowercase())
                .unwrap_or_else(|| "none".into()),
            r.frames_rerun,
            r.seconds
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_from_to_step() {
        assert_eq!(values(1.5, 3.0, 0.5).unwrap(), vec![1.5, 2.0, 2.5, 3.0]);
        assert_eq!(values(0.1, 0.3, 0.1).unwrap(), vec![0.1, 0.2, 0.3]);
        assert_eq!(values(2.0, 2.0, 1.0).unwrap(), vec![2.0]);
        assert!(values(3.0, 1.0, 0.5).is_err());
        assert!(values(1.0, 3.0, 0.0).is_err());
        assert!(values(0.0, 1e9, 1.0).is_err());
    }
}
