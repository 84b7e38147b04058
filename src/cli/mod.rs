//! Command-line parsing and the subcommands.

pub(crate) mod batch;
mod bench;
mod convert;
mod eval;
mod options;
mod progress;
mod sweep;
mod track;
mod tune;

use anyhow::Context;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Review vehicle and pedestrian tracking in traffic video.
#[derive(Debug, Parser)]
#[command(name = "trafficscope", version, about, long_about = None)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// `trafficscope CLIP [OPTIONS]` is `trafficscope open CLIP [OPTIONS]` (a video file, an
    /// image folder, or a batch's output folder: its review queue).
    #[command(flatten)]
    pub open: OpenArgs,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Open the desktop app on a clip (the default, with the bundled clip, when no command is given).
    Open(OpenArgs),
    /// Run the method on a clip: tracks.txt, counts.json and optionally the masks.
    Track(track::TrackArgs),
    /// Run `track` on every clip of a folder or a manifest, skipping the clips already done;
    /// a summary of all clips (--shard I/N for many machines).
    Batch(batch::BatchArgs),
    /// Print the default parameters (or a preset's) as JSON (a file for --params may give any subset).
    Params(options::ParamsArgs),
    /// Score tracks against ground truth: the A–L table, CLEAR MOT and identity scores.
    Eval(eval::EvalArgs),
    /// CDnet pixel scores of foreground masks against CDnet ground truth.
    EvalMasks(eval::EvalMasksArgs),
    /// Convert ground truth and tracks between JSON, MOTChallenge (files, results with
    /// classes.csv, sequence folders), CVAT XML, COCO and KITTI (and from CDnet masks).
    Convert(convert::ConvertArgs),
    /// Time each stage (ms per frame, decode included) and the whole run (fps); prints JSON.
    Bench(bench::BenchArgs),
    /// Run the clip for each value of one parameter (re-running only the stages it changes) and score each.
    Sweep(sweep::SweepArgs),
    /// Search the parameters for the set that scores best on labelled frames (part held out).
    Tune(tune::TuneArgs),
}

#[derive(Debug, clap::Args)]
pub struct OpenArgs {
    /// A video file or a folder of numbered images (default: the bundled highway clip); a
    /// batch's output folder opens its review queue (as --batch).
    pub source: Option<std::path::PathBuf>,
    /// A batch's output folder (what `trafficscope batch --out DIR` wrote: summary.csv and a
    /// folder per clip): its clips as a review queue, each opened with its results, ground
    /// truth and lines.
    #[arg(long, value_name = "DIR", conflicts_with = "source")]
    pub batch: Option<std::path::PathBuf>,
    /// Ground truth to show (project JSON, MOTChallenge text or CVAT XML).
    #[arg(long)]
    pub gt: Option<std::path::PathBuf>,
    /// The class of every object in ground truth that has none (MOT15): car, bike or pedestrian
    /// (without it the app asks).
    #[arg(long, value_name = "CLASS")]
    pub class: Option<String>,
    /// Parameter file (JSON, as for `track --params`; over --preset when both are given).
    #[arg(long)]
    pub params: Option<std::path::PathBuf>,
    /// Start from a named preset (`trafficscope params --list-presets`).
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// The 1-based frame to show first.
    #[arg(long, value_name = "N")]
    pub frame: Option<usize>,
    /// Start with the parameters panel open.
    #[arg(long)]
    pub tune: bool,
    /// The label file edits are saved to (loaded first when it exists; the project's JSON).
    /// Default: the ground truth loaded, else `ground_truth/<clip>.json` beside the clip.
    #[arg(long, value_name = "FILE")]
    pub labels: Option<std::path::PathBuf>,
    /// Start in label mode.
    #[arg(long)]
    pub label: bool,
    /// Counting lines to load (a lines file, as for `track --lines`).
    #[arg(long, value_name = "FILE")]
    pub lines: Option<std::path::PathBuf>,
    /// Another tracker's results to review over the clip (MOT results, KITTI; as File > Open
    /// results…): drawn over the frames and scored in the evaluation window.
    #[arg(long, value_name = "FILE")]
    pub results: Option<std::path::PathBuf>,
}

pub fn run() -> anyhow::Result<ExitCode> {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Open(args)) => open(args),
        Some(Command::Track(args)) => track::run(args),
        Some(Command::Batch(args)) => batch::run(args),
        Some(Command::Eval(args)) => eval::run_eval(args),
        Some(Command::EvalMasks(args)) => eval::run_eval_masks(args),
        Some(Command::Convert(args)) => convert::run_convert(args),
        Some(Command::Bench(args)) => bench::run(args),
        Some(Command::Sweep(args)) => sweep::run(args),
        Some(Command::Tune(args)) => tune::run(args),
        Some(Command::Params(args)) => options::run_params(args),
        None => open(cli.open),
    }
}

fn open(mut args: OpenArgs) -> anyhow::Result<ExitCode> {
    use trafficscope::experiment::batch::review;
    // A batch's output folder given as the clip is its review queue.
    if let Some(s) = args.source.take() {
        match review::is_batch_output(&s) {
            true => args.batch = Some(s),
            false => args.source = Some(s),
        }
    }
    // Checked here, so that a folder that is no batch is an error before any window opens.
    if let Some(b) = &args.batch {
        review::read(b).with_context(|| format!("opening the batch {}", b.display()))?;
    }
    let params = if args.params.is_some() || args.preset.is_some() {
        Some(options::load_params(
            args.preset.as_deref(),
            args.params.as_deref(),
        )?)
    } else {
        None
    };
    if let Some(0) = args.frame {
        anyhow::bail!("--frame is 1-based: the first frame is 1");
    }
    // Checked here, so that a bad name is an error before any window opens.
    eval::parse_class(args.class.as_deref())?;
    run_app(args, params)
}

#[cfg(feature = "gui")]
fn run_app(args: OpenArgs, params: Option<trafficscope::Params>) -> anyhow::Result<ExitCode> {
    crate::app::run(crate::app::StartOptions {
        source: args.source,
        batch: args.batch,
        ground_truth: args.gt,
        params,
        frame_no: args.frame,
        fresh_settings: false,
        show_params_panel: args.tune,
        label_file: args.labels,
        label_mode: args.label,
        lines_file: args.lines,
        project_dir: None,
        builtin_file_dialog: false,
        gt_class: eval::parse_class(args.class.as_deref())?,
        results_file: args.results,
    })?;
    Ok(ExitCode::SUCCESS)
}

#[cfg(not(feature = "gui"))]
fn run_app(_args: OpenArgs, _params: Option<trafficscope::Params>) -> anyhow::Result<ExitCode> {
    anyhow::bail!(
        "this trafficscope was built without the desktop app (cargo feature `gui`); \
         the command-line tools (track, eval, sweep, …) work"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clip_alone_opens_the_app_on_it_and_open_takes_a_class() {
        let cli = Cli::try_parse_from(["trafficscope", "clip.mp4"]).unwrap();
        assert!(cli.command.is_none());
        assert_eq!(cli.open.source, Some(std::path::PathBuf::from("clip.mp4")));
        // The app's options without `open` (a user types `trafficscope CLIP --gt FILE`).
        let cli =
            Cli::try_parse_from(["trafficscope", "v.avi", "--gt", "gt.txt", "--label"]).unwrap();
        assert!(cli.command.is_none());
        assert_eq!(cli.open.gt, Some(std::path::PathBuf::from("gt.txt")));
        assert!(cli.open.label);
        let cli = Cli::try_parse_from([
            "trafficscope",
            "open",
            "v.avi",
            "--gt",
            "gt.txt",
            "--class",
            "pedestrian",
        ])
        .unwrap();
        match cli.command {
            Some(Command::Open(a)) => assert_eq!(a.class.as_deref(), Some("pedestrian")),
            other => panic!("{other:?}"),
        }
        // A batch's results: --batch DIR, not with a clip.
        match Cli::try_parse_from(["trafficscope", "open", "--batch", "out"]).map(|c| c.command) {
            Ok(Some(Command::Open(a))) => assert_eq!(a.batch, Some("out".into())),
            other => panic!("{other:?}"),
        }
        assert!(Cli::try_parse_from(["trafficscope", "open", "v.avi", "--batch", "out"]).is_err());
        // Subcommands still work.
        assert!(matches!(
            Cli::try_parse_from(["trafficscope", "params"])
                .unwrap()
                .command,
            Some(Command::Params(_))
        ));
    }
}
