//! `trafficscope sweep SOURCE --param NAME --from X --to Y --step Z [--gt FILE] --format csv`

use super::progress::Progress;
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;
use trafficscope::experiment::sweep::{self, CdnetTruth, SweepSpec};
use trafficscope::ground_truth::{self, Format, ReadOptions};

#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// A video file or a folder of numbered images (default: the bundled clip).
    pub source: Option<PathBuf>,
    /// The parameter to vary (a key of `trafficscope params`).
    #[arg(long)]
    pub param: String,
    #[arg(long, allow_hyphen_values = true)]
    pub from: f64,
    #[arg(long, allow_hyphen_values = true)]
    pub to: f64,
    #[arg(long)]
    pub step: f64,
    /// Ground truth: boxes (project JSON, MOT, CVAT) for MOTA, IDF1 and L/K, or a CDnet
    /// `groundtruth/` folder for the F-measure.
    #[arg(long)]
    pub gt: Option<PathBuf>,
    /// Class of every object in ground truth that has none (MOT15).
    #[arg(long)]
    pub class: Option<String>,
    /// The other parameters (JSON, as for `track --params`; over --preset).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// A named preset the other parameters start from.
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// Region of interest (as for `track --roi`).
    #[arg(long, value_name = "FILE")]
    pub roi: Option<PathBuf>,
    /// csv, json or md.
    #[arg(long, default_value = "csv")]
    pub format: String,
    /// Write here instead of standard output.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
}

pub fn run(a: SweepArgs) -> anyhow::Result<ExitCode> {
    if !["csv", "json", "md"].contains(&a.format.as_str()) {
        anyhow::bail!("unknown --format {:?}: use csv, json or md", a.format);
    }
    let base = super::options::load_params(a.preset.as_deref(), a.params.as_deref())?;
    let spec_of = trafficscope::params::spec(&a.param).ok_or_else(|| {
        let keys: Vec<_> = trafficscope::params::SPECS.iter().map(|s| s.key).collect();
        anyhow::anyhow!(
            "unknown parameter `{}`; known parameters: {}",
            a.param,
            keys.join(", ")
        )
    })?;
    let values = sweep::values(a.from, a.to, a.step)?;
    let source = match a.source {
        Some(p) => p,
        None => trafficscope::video::sample::sample_clip_path()?,
    };
    let info = trafficscope::video::open(&source)?.info().clone();
    let (mut gt_boxes, mut cdnet) = (None, None);
    if let Some(gt) = &a.gt {
        let class =
            match &a.class {
                Some(c) => Some(trafficscope::class::Class::from_name(c).ok_or_else(|| {
                    anyhow::anyhow!("unknown class {c:?}: car, bike or pedestrian")
                })?),
                None => None,
            };
        match ground_truth::detect_format(gt)? {
            Format::CdnetMasks => cdnet = Some(CdnetTruth::read(gt, info.frame_count)?),
            _ => {
                gt_boxes = Some(ground_truth::read_ground_truth(
                    gt,
                    &ReadOptions {
                        class,
                        ..Default::default()
                    },
                )?)
            }
        }
    }
    if !a.quiet {
        eprintln!(
            "sweeping {} ({}) over {} values on {}",
            a.param,
            format!("{:?}", spec_of.stage).to_lowercase(),
            values.len(),
            source.display()
        );
    }
    let spec = SweepSpec {
        source: source.clone(),
        base,
        param: a.param.clone(),
        values,
        ground_truth: gt_boxes,
        cdnet,
        roi: super::options::load_roi(a.roi.as_deref(), &source, info.width, info.height, false)?,
    };
    let rows = run_with_progress(&spec, info.frame_count, a.quiet)
        .with_context(|| format!("sweeping {} on {}", a.param, source.display()))?;
    let text = match a.format.as_str() {
        "json" => serde_json::to_string_pretty(&rows)? + "\n",
        "md" => {
            let csv = sweep::to_csv(&a.param, &rows);
            let mut lines = csv.lines();
            let head = lines
                .next()
                .unwrap_or_default()
                .split(',')
                .collect::<Vec<_>>();
            let mut s = format!("| {} |\n|{}\n", head.join(" | "), "---|".repeat(head.len()));
            for l in lines {
                s.push_str(&format!(
                    "| {} |\n",
                    l.split(',').collect::<Vec<_>>().join(" | ")
                ));
            }
            s
        }
        _ => sweep::to_csv(&a.param, &rows),
    };
    match &a.out {
        Some(p) => trafficscope::analysis::output::write_atomic(p, text.as_bytes())?,
        None => print!("{text}"),
    }
    Ok(ExitCode::SUCCESS)
}

/// [`sweep::run`] with progress on standard error: the analysis with the base parameters frame
/// by frame, then each value.
fn run_with_progress(
    spec: &SweepSpec,
    frame_count: usize,
    quiet: bool,
) -> anyhow::Result<Vec<sweep::SweepRow>> {
    use trafficscope::analysis::{AnalysisEvent, AnalysisHandle, AnalysisStore, Request};
    // Refuse bad values before the analysis, not after.
    for &v in &spec.values {
        let mut p = spec.base.clone();
        p.set(&spec.param, v)?;
        p.validate()?;
    }
    let request = Request::clip(spec.source.clone()).within(spec.roi.clone());
    let handle = AnalysisHandle::start(request, spec.base.clone(), || {});
    let mut base = AnalysisStore::default();
    let total = frame_count as u64;
    let mut bar = Progress::new(total, "base analysis: frame", "frames", 100, quiet);
    loop {
        // A worker gone without its last event is an error, not a wait forever.
        let next = handle.next_event(std::time::Duration::from_millis(5));
        let e = match next {
            Ok(Some(e)) => e,
            Ok(None) => {
                bar.set(base.frames_done() as u64, "");
                continue;
            }
            Err(e) => {
                bar.finish();
                return Err(e.into());
            }
        };
        let end = matches!(e, AnalysisEvent::Finished { .. });
        if let AnalysisEvent::Failed(msg) = &e {
            bar.finish();
            anyhow::bail!("{msg}");
        }
        base.apply(e);
        if end {
            break;
        }
        bar.set(base.frames_done() as u64, "");
    }
    bar.set(base.frames_done() as u64, "");
    bar.finish();
    let n = spec.values.len() as u64;
    let mut bar = Progress::new(n, "value", "values", 1, quiet);
    let rows = sweep::run_with_base(spec, &base, |done, _| {
        let v = spec.values.get(done.saturating_sub(1)).copied();
        let detail = v.map_or(String::new(), |v| format!(" ({} = {v}) done", spec.param));
        bar.set(done as u64, &detail);
    });
    bar.finish();
    Ok(rows?)
}
