//! `trafficscope sweep SOURCE --param NAME --from X --to Y --step Z [--gt FILE] --format csv`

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
    eprintln!(
        "sweeping {} ({}) over {} values on {}",
        a.param,
        format!("{:?}", spec_of.stage).to_lowercase(),
        values.len(),
        source.display()
    );
    let spec = SweepSpec {
        source: source.clone(),
        base,
        param: a.param.clone(),
        values,
        ground_truth: gt_boxes,
        cdnet,
        roi: super::options::load_roi(a.roi.as_deref(), &source, info.width, info.height, false)?,
    };
    let rows = sweep::run(&spec, |done, total| eprintln!("value {done}/{total} done"))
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
