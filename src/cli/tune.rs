//! `trafficscope tune SOURCE --gt FILE --score S --out tuned.json`: a search for the
//! parameters that score best on the labelled frames (see `trafficscope::experiment::tune`).

use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use trafficscope::experiment::tune::{
    self, space, trail_csv, Budget, Holdout, Score, TuneResult, TuneSpec,
};
use trafficscope::ground_truth::{self, cdnet::CdnetTruth, Format, FrameRange, ReadOptions};

/// Sets scored when neither --budget nor --seconds is given.
const DEFAULT_BUDGET: usize = 100;

#[derive(Debug, clap::Args)]
pub struct TuneArgs {
    /// A video file or a folder of numbered images.
    pub source: PathBuf,
    /// Ground truth: boxes (project JSON, MOT, CVAT, COCO) for mota, idf1, hota, f1 and count,
    /// or a CDnet `groundtruth/` folder for f.
    #[arg(long)]
    pub gt: PathBuf,
    /// Class of every object in ground truth that has none (MOT15).
    #[arg(long)]
    pub class: Option<String>,
    /// The labelled frames to use, 1-based (default: the ground truth's annotated frames; for
    /// CDnet the temporal ROI).
    #[arg(long, value_name = "A..B")]
    pub frames: Option<String>,
    /// What to maximise: mota, idf1, hota, f1 (per-frame detection F1 at IoU 0.5; boxes without
    /// identities, COCO, will do), f (CDnet F-measure) or count (counting accuracy).
    #[arg(long)]
    pub score: String,
    /// The start point: a parameter file (over --preset, as for `track`).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// The start point: a named preset (default: `default`).
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// The parameters to search, k1,k2,… (default: those that matter for the score and model).
    #[arg(long, value_name = "K1,K2,…")]
    pub keys: Option<String>,
    /// Parameter sets to score, the start point included (1: the start point only).
    #[arg(long, value_name = "N", conflicts_with = "seconds")]
    pub budget: Option<usize>,
    /// Seconds to search for instead of a number of sets.
    #[arg(long, value_name = "S")]
    pub seconds: Option<f64>,
    /// Seed of the order keys are visited in within a stage.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Frames held out of the search and scored beside it: last-third, blocks:K (every K-th
    /// block of 25 frames) or none.
    #[arg(long, default_value = "last-third")]
    pub holdout: String,
    /// Region of interest (as for `track --roi`).
    #[arg(long, value_name = "FILE")]
    pub roi: Option<PathBuf>,
    /// Where the best parameters go (a file for `--params`).
    #[arg(long)]
    pub out: PathBuf,
    /// Every set tried with its scores (CSV).
    #[arg(long)]
    pub trail: Option<PathBuf>,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}

fn truth_of(a: &TuneArgs, frame_count: usize) -> anyhow::Result<tune::Truth> {
    let class = match &a.class {
        Some(c) => Some(
            trafficscope::class::Class::from_name(c)
                .ok_or_else(|| anyhow::anyhow!("unknown class {c:?}: car, bike or pedestrian"))?,
        ),
        None => None,
    };
    Ok(match ground_truth::detect_format(&a.gt)? {
        Format::CdnetMasks => tune::Truth::Cdnet(CdnetTruth::read(&a.gt, frame_count)?),
        _ => tune::Truth::Boxes(ground_truth::read_ground_truth(
            &a.gt,
            &ReadOptions {
                class,
                ..Default::default()
            },
        )?),
    })
}

fn spec_of(a: &TuneArgs) -> anyhow::Result<TuneSpec> {
    let score = Score::parse(&a.score)?;
    let holdout = Holdout::parse(&a.holdout)?;
    let start = super::options::load_params(a.preset.as_deref(), a.params.as_deref())?;
    let keys = match &a.keys {
        Some(k) => space::parse_keys(k)?,
        None => space::default_keys(&start, score),
    };
    let info = trafficscope::video::open(&a.source)?.info().clone();
    let truth = truth_of(a, info.frame_count)
        .with_context(|| format!("reading the ground truth {}", a.gt.display()))?;
    let window = match &a.frames {
        Some(f) => FrameRange::parse(f)?,
        None => truth.labelled_range().ok_or_else(|| {
            anyhow::anyhow!("the ground truth has no labelled frame: give --frames A..B")
        })?,
    };
    if window.last > info.frame_count {
        bail!(
            "--frames {window} is beyond the clip {}, which has {} frames",
            a.source.display(),
            info.frame_count
        );
    }
    let budget = Budget {
        sets: a.budget.or(a.seconds.is_none().then_some(DEFAULT_BUDGET)),
        seconds: a.seconds,
    };
    let path = a.source.clone();
    Ok(TuneSpec {
        open: Arc::new(move || trafficscope::video::open(&path)),
        start,
        keys,
        score,
        truth,
        window,
        holdout,
        budget,
        seed: a.seed,
        roi: super::options::load_roi(
            a.roi.as_deref(),
            &a.source,
            info.width,
            info.height,
            a.quiet,
        )?,
    })
}

fn progress_bar(budget: Budget, quiet: bool) -> Option<ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let (len, template) = match (budget.sets, budget.seconds) {
        (Some(n), _) => (n as u64, "{bar:30} {pos}/{len} sets  {elapsed}  {msg}"),
        (None, Some(s)) => (s.ceil() as u64, "{bar:30} {pos}/{len} s  {msg}"),
        (None, None) => (0, "{spinner} {pos} sets  {msg}"),
    };
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    Some(b)
}

pub fn run(a: TuneArgs) -> anyhow::Result<ExitCode> {
    let spec = spec_of(&a)?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second Ctrl+C while the search winds down is left to the default (it ends the
        // process): the handler is installed once.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed));
    }
    let (tuned, held, _) = tune::objectives(&spec)?;
    eprintln!(
        "tuning {} key(s) for {} on frames {} (held out: {}) of {}: {}",
        spec.keys.len(),
        spec.score.name(),
        tuned.frames,
        if held.is_some() {
            held.map(|h| h.frames.to_string()).unwrap_or_default()
        } else {
            "none".into()
        },
        a.source.display(),
        spec.keys.join(", ")
    );
    let bar = progress_bar(spec.budget, a.quiet);
    let by_time = spec.budget.sets.is_none();
    let result = tune::run(&spec, &stop, |p| {
        let msg = format!(
            "best {:.4} (start {:.4})  {} {}",
            p.best,
            p.start,
            p.last.key.as_deref().unwrap_or("start"),
            p.last.value.map(|v| v.to_string()).unwrap_or_default()
        );
        match &bar {
            Some(b) => {
                b.set_position(if by_time {
                    p.elapsed as u64
                } else {
                    p.sets as u64
                });
                b.set_message(msg);
            }
            None if !a.quiet => eprintln!("set {}: {msg}", p.sets),
            None => {}
        }
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let result = match result {
        Err(trafficscope::Error::Cancelled) => {
            bail!("interrupted before the start point was scored: nothing written")
        }
        r => r.with_context(|| format!("tuning on {}", a.source.display()))?,
    };
    write_outputs(&a, &result)?;
    print_summary(&spec, &result);
    Ok(ExitCode::SUCCESS)
}

fn write_outputs(a: &TuneArgs, r: &TuneResult) -> anyhow::Result<()> {
    let json = r.best.params.to_json_pretty() + "\n";
    trafficscope::files::write_atomic(&a.out, json.as_bytes())
        .with_context(|| format!("writing {}", a.out.display()))?;
    if let Some(t) = &a.trail {
        trafficscope::files::write_atomic(t, trail_csv(&r.keys, &r.trail).as_bytes())
            .with_context(|| format!("writing {}", t.display()))?;
    }
    Ok(())
}

fn print_summary(spec: &TuneSpec, r: &TuneResult) {
    let h = |v: Option<f64>| v.map(|v| format!("{v:.4}")).unwrap_or_else(|| "–".into());
    println!(
        "| {} | searched frames {} | held-out frames {} |",
        spec.score.name(),
        r.tuned_frames,
        if r.held_frames.is_empty() {
            "none".to_string()
        } else {
            r.held_frames.to_string()
        }
    );
    println!("|---|---|---|");
    println!("| start | {:.4} | {} |", r.start.score, h(r.start.holdout));
    println!("| tuned | {:.4} | {} |", r.best.score, h(r.best.holdout));
    let changed: Vec<String> = r
        .keys
        .iter()
        .filter(|k| r.start.params.get(k) != r.best.params.get(k))
        .map(|k| {
            format!(
                "{k} {} → {}",
                r.start.params.display_value(k),
                r.best.params.display_value(k)
            )
        })
        .collect();
    eprintln!(
        "{} sets in {:.1} s, {}; changed: {}",
        r.trail.len(),
        r.seconds,
        r.stop.describe(),
        if changed.is_empty() {
            "nothing".to_string()
        } else {
            changed.join(", ")
        }
    );
    for w in r.warnings.iter().cloned().chain(r.holdout_warning()) {
        eprintln!("warning: {w}");
    }
}
