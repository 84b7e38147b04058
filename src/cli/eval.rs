//! `trafficscope eval` and `eval-masks`.

use anyhow::{anyhow, bail, Context};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use trafficscope::class::Class;
use trafficscope::eval::{self, masks, Continuity, EvalOptions, ReportFormat};
use trafficscope::ground_truth::{self, ClipInfo, Format, FrameRange, ReadOptions};

#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// Ground truth: the project's JSON, MOTChallenge text (MOT16/17 9 columns; MOT15 10
    /// columns with --class; results such as tracks.txt with their classes.csv), CVAT XML, COCO detection JSON (boxes without identities: frame k
    /// is the k-th image, in the order of --clip's folder or of the image names), KITTI
    /// tracking labels, a MOTChallenge sequence folder (SEQ/gt/gt.txt) or a CDnet groundtruth
    /// folder (recognised by content);
    /// or a MOTChallenge benchmark folder (SEQ/gt/gt.txt, SEQ/seqinfo.ini, seqmaps/): every
    /// sequence is scored, then all combined.
    #[arg(long)]
    pub gt: PathBuf,
    /// Predictions: MOTChallenge results (tracks.txt, with classes.csv), KITTI tracking
    /// results or any ground-truth format; with a benchmark folder, the folder of results
    /// files, one SEQ.txt per sequence.
    #[arg(long)]
    pub pred: PathBuf,
    /// With a benchmark folder: the seqmap naming its sequences (default: the one file of
    /// seqmaps/, else every SEQ/gt/gt.txt).
    #[arg(long, value_name = "FILE")]
    pub seqmap: Option<PathBuf>,
    /// Frames to score, 1-based inclusive (default: the ground truth's annotated frames).
    #[arg(long, value_name = "A..B")]
    pub frames: Option<String>,
    /// IoU a match needs.
    #[arg(long, default_value_t = 0.5)]
    pub iou: f64,
    /// The class of ground-truth files that have none (MOT15, CDnet masks): car, bike, pedestrian.
    #[arg(long)]
    pub class: Option<String>,
    /// md (the paper's table), csv, latex or json.
    #[arg(long, default_value = "md")]
    pub format: String,
    /// Which earlier match the matching prefers: trackeval (the previous frame's) or
    /// motmetrics (the object's last match).
    #[arg(long, default_value = "trackeval")]
    pub continuity: String,
    /// Write the report to FILE instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// The clip the files were made on (a video file or image folder): the ground truth is
    /// refused when it names another clip (file name, frame count or size) or has frames beyond
    /// its end, unless --force.
    #[arg(long, value_name = "VIDEO")]
    pub clip: Option<PathBuf>,
    /// Score even when the ground truth or counts.json beside the predictions names another clip.
    #[arg(long, alias = "force")]
    pub ignore_clip: bool,
    /// CDnet ground truth: smallest component kept, in pixels.
    #[arg(long, default_value_t = ground_truth::cdnet::DEFAULT_MIN_AREA)]
    pub min_area: u32,
    /// CVAT ground truth: other label names read as ours, NAME=LABEL,… (default
    /// truck=car,bus=car,van=car; "" for none).
    #[arg(long, value_name = "NAME=LABEL,…")]
    pub label_map: Option<String>,
}

#[derive(Debug, clap::Args)]
pub struct EvalMasksArgs {
    /// CDnet ground-truth folder (gt000001.png …).
    #[arg(long)]
    pub gt: PathBuf,
    /// Folder of foreground masks (bin000001.png …, as `track --masks` writes).
    #[arg(long)]
    pub pred: PathBuf,
    /// Frames to score (default: temporalROI.txt beside the ground-truth folder).
    #[arg(long, value_name = "A..B")]
    pub frames: Option<String>,
    /// Region of interest (default: ROI.bmp beside the ground-truth folder, if present).
    #[arg(long, value_name = "FILE")]
    pub roi: Option<PathBuf>,
    /// md, csv, latex or json.
    #[arg(long, default_value = "md")]
    pub format: String,
    /// Write the report to FILE instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
}

pub fn parse_class(name: Option<&str>) -> anyhow::Result<Option<Class>> {
    name.map(|n| {
        Class::from_name(n).ok_or_else(|| anyhow!("--class {n}: expected car, bike or pedestrian"))
    })
    .transpose()
}

pub fn label_map(spec: Option<&str>) -> anyhow::Result<ground_truth::label_map::LabelMap> {
    Ok(match spec {
        Some(s) => ground_truth::label_map::LabelMap::parse(s).context("--label-map")?,
        None => Default::default(),
    })
}

pub fn parse_frames(text: Option<&str>) -> anyhow::Result<Option<FrameRange>> {
    text.map(FrameRange::parse).transpose().context("--frames")
}

fn parse_format(name: &str) -> anyhow::Result<ReportFormat> {
    ReportFormat::from_name(name)
        .ok_or_else(|| anyhow!("--format {name}: expected md, csv, latex or json"))
}

fn emit(text: &str, out: Option<&Path>) -> anyhow::Result<()> {
    match out {
        Some(p) => trafficscope::analysis::output::write_atomic(p, text.as_bytes())?,
        None => print!("{text}"),
    }
    Ok(())
}

/// The clip file name in `counts.json` beside a `tracks.txt`, if there is one.
fn clip_of_tracks(pred: &Path) -> Option<String> {
    let counts = pred.parent()?.join("counts.json");
    let text = std::fs::read_to_string(counts).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let source = v.get("source")?.as_str()?;
    Path::new(source)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
}

pub fn run_eval(args: EvalArgs) -> anyhow::Result<ExitCode> {
    let format = parse_format(&args.format)?;
    let continuity = match args.continuity.as_str() {
        "trackeval" | "previous-frame" => Continuity::PreviousFrame,
        "motmetrics" | "last-match" => Continuity::LastMatch,
        other => bail!("--continuity {other}: expected trackeval or motmetrics"),
    };
    if eval::benchmark::is_benchmark_folder(&args.gt) {
        if args.frames.is_some() || args.class.is_some() {
            bail!("--frames and --class do not apply to a benchmark folder (each sequence is scored over 1..seqLength, class-agnostic)");
        }
        let opts = EvalOptions {
            iou_threshold: args.iou,
            continuity,
            window: None,
        };
        let report = eval::benchmark::evaluate_benchmark(
            &args.gt,
            &args.pred,
            args.seqmap.as_deref(),
            &opts,
        )?;
        emit(
            &eval::benchmark::render(&report, format),
            args.out.as_deref(),
        )?;
        return Ok(ExitCode::SUCCESS);
    }
    // An image folder's files, in frame order: COCO ground truth names its frames by them.
    let image_files = match &args.clip {
        Some(p) => trafficscope::video::frame_file_names(p)?,
        None => None,
    };
    let read = ReadOptions {
        class: parse_class(args.class.as_deref())?,
        min_area: args.min_area,
        frames: None,
        label_map: label_map(args.label_map.as_deref())?,
        image_files,
    };
    let gt = ground_truth::read_ground_truth(&args.gt, &read)?;
    let pred = ground_truth::read_predictions(
        &args.pred,
        &ReadOptions {
            class: None,
            ..read.clone()
        },
    )?;
    if let (Some(path), false) = (&args.clip, args.ignore_clip) {
        let here = ClipInfo::of_source(path)?;
        // COCO names no clip, but its images state their size.
        if ground_truth::detect_format(&args.gt).ok() == Some(Format::Coco) {
            if let Some((w, h)) = ground_truth::coco::read_set(&args.gt)?.size {
                if (w, h) != (here.width, here.height) {
                    bail!(
                        "ground truth {} has {w}x{h} images but the clip {} is {}x{}: it belongs to another clip; give --force to score it anyway",
                        args.gt.display(),
                        path.display(),
                        here.width,
                        here.height
                    );
                }
            }
        }
        gt.check_fits(&here).map_err(|e| {
            anyhow!(
                "ground truth {} does not fit the clip {}: {e}; give --force to score it anyway",
                args.gt.display(),
                path.display()
            )
        })?;
    }
    if let (Some(clip), Some(source)) = (&gt.clip, clip_of_tracks(&args.pred)) {
        if !args.ignore_clip && source != clip.file_name {
            bail!(
                "the predictions were made on {source} (counts.json beside them) but the ground truth belongs to {} ({} frames, {}x{}); give --force (--ignore-clip) to score them anyway",
                clip.file_name,
                clip.frame_count,
                clip.width,
                clip.height
            );
        }
    }
    let opts = EvalOptions {
        iou_threshold: args.iou,
        continuity,
        window: parse_frames(args.frames.as_deref())?,
    };
    let report = eval::evaluate(&gt, &pred, &opts)?;
    emit(&eval::report::render(&report, format), args.out.as_deref())?;
    Ok(ExitCode::SUCCESS)
}

pub fn run_eval_masks(args: EvalMasksArgs) -> anyhow::Result<ExitCode> {
    let format = parse_format(&args.format)?;
    let frames = parse_frames(args.frames.as_deref())?;
    // Progress on standard error: a bar on a terminal, else a line every 50 frames.
    let mut bar: Option<super::progress::Progress> = None;
    let report =
        masks::evaluate_masks_with(&args.gt, &args.pred, frames, args.roi.as_deref(), |i, n| {
            let p = bar.get_or_insert_with(|| {
                super::progress::Progress::new(n as u64, "scoring frame", "frames", 50, args.quiet)
            });
            p.set(i as u64 + 1, "");
        });
    if let Some(b) = &bar {
        b.finish();
    }
    let report = report?;
    emit(&masks::render_masks(&report, format), args.out.as_deref())?;
    Ok(ExitCode::SUCCESS)
}
