//! `trafficscope bench [SOURCE] [--frames N] [--preset NAME] [--params FILE]`: ms per frame of each stage and
//! end-to-end fps, as JSON (see `trafficscope::experiment::bench`).

use std::path::PathBuf;
use std::process::ExitCode;
use trafficscope::video;

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// A video file or a folder of numbered images (default: the bundled highway clip).
    pub source: Option<PathBuf>,
    /// Time only the first N frames (default: all).
    #[arg(long, value_name = "N")]
    pub frames: Option<usize>,
    /// Parameter file (JSON, any subset of the keys `trafficscope params` prints; over
    /// --preset when both are given).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// A named parameter set: paper, default, … (`trafficscope params --list-presets`).
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
}

pub fn run(args: BenchArgs) -> anyhow::Result<ExitCode> {
    let params = super::options::load_params(args.preset.as_deref(), args.params.as_deref())?;
    let path = match &args.source {
        Some(p) => p.clone(),
        None => trafficscope::video::sample::sample_clip_path()?,
    };
    let report =
        trafficscope::experiment::bench::bench(|| video::open(&path), &params, args.frames)?;
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(ExitCode::SUCCESS)
}
