//! Options shared by the subcommands: parameters from a preset and a file, the region of
//! interest; and `trafficscope params`.

use anyhow::Context;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use trafficscope::params::PRESETS;
use trafficscope::pipeline::roi::{self, Roi};
use trafficscope::Params;

/// The parameters of `--preset NAME` (default: the `default` preset, the best measured
/// configuration; `--preset paper` for the paper's method) with the keys of `--params FILE`
/// over them.
pub fn load_params(preset: Option<&str>, file: Option<&Path>) -> anyhow::Result<Params> {
    let base = Params::preset(preset.unwrap_or(trafficscope::params::DEFAULT_PRESET))?;
    Ok(match file {
        Some(f) => Params::from_file_over(base, f)?,
        None => base,
    })
}

/// Opens the clip of a run at its frame rate: `--fps` when given (over what a video file
/// says, with a note when they differ), else the file's own, else for an image folder the
/// `frameRate` of a MOTChallenge `seqinfo.ini` in it or beside it; else none (what needs one,
/// an interval in seconds, says so).
pub fn open_source(
    path: &Path,
    fps: Option<f64>,
    quiet: bool,
) -> anyhow::Result<Box<dyn trafficscope::video::FrameSource>> {
    use trafficscope::video;
    let source = video::open(path)?;
    let own = source.info().fps;
    let rate = match fps {
        Some(f) => {
            if let Some(o) = own.filter(|o| (o - f).abs() > 1e-6 && !quiet) {
                eprintln!(
                    "note: --fps {f} over the {o:.3} fps {} says",
                    path.display()
                );
            }
            Some(f)
        }
        None if own.is_none() => {
            let beside = trafficscope::ground_truth::mot_seq::frame_rate_of_images(path)?;
            if let (Some((f, ini)), false) = (&beside, quiet) {
                eprintln!("note: {f} fps from {}", ini.display());
            }
            beside.map(|(f, _)| f)
        }
        None => None,
    };
    Ok(match rate {
        Some(f) => video::with_frame_rate(source, f).with_context(|| "--fps")?,
        None => source,
    })
}

/// The region of interest of a run: `--roi FILE` (a mask image or a polygons JSON), or else a
/// CDnet folder's `ROI.bmp` beside `input/`; `None` for the whole frame (an all-inside mask
/// changes nothing, and is dropped).
pub fn load_roi(
    file: Option<&Path>,
    source: &Path,
    width: usize,
    height: usize,
    quiet: bool,
) -> anyhow::Result<Option<Arc<Roi>>> {
    let (path, found) = match file {
        Some(f) => (f.to_path_buf(), false),
        None => match roi::cdnet_roi_beside(source) {
            Some(p) => (p, true),
            None => return Ok(None),
        },
    };
    let roi = Roi::load(&path, width, height)
        .with_context(|| format!("reading the region of interest {}", path.display()))?;
    if !quiet {
        let share = 100.0 * roi.area() as f64 / (width * height).max(1) as f64;
        eprintln!(
            "region of interest {}{}: {share:.1}% of the frame",
            path.display(),
            if found { " (the CDnet folder's)" } else { "" }
        );
    }
    Ok((!roi.is_whole_frame()).then(|| Arc::new(roi)))
}

#[derive(Debug, clap::Args)]
pub struct ParamsArgs {
    /// Also describe each parameter (stage, unit, range, the paper's value); with a SOURCE or
    /// --size, the pixel value of each pixel size at that frame size.
    #[arg(long)]
    pub describe: bool,
    /// Print this preset's parameters (see --list-presets).
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// A parameter file over the preset (as for `track --params`).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// List the presets with their measured scores.
    #[arg(long)]
    pub list_presets: bool,
    /// A clip whose frame size the pixel values are shown for (with --describe).
    pub source: Option<PathBuf>,
    /// A frame size WIDTHxHEIGHT the pixel values are shown for (with --describe).
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
}

fn parse_size(s: &str) -> anyhow::Result<(usize, usize)> {
    let bad = || anyhow::anyhow!("--size {s:?}: expected WIDTHxHEIGHT, for example 1920x1080");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h) = (
        w.trim().parse::<usize>().map_err(|_| bad())?,
        h.trim().parse::<usize>().map_err(|_| bad())?,
    );
    if w == 0 || h == 0 {
        return Err(bad());
    }
    Ok((w, h))
}

pub fn run_params(args: ParamsArgs) -> anyhow::Result<ExitCode> {
    if args.list_presets {
        for p in PRESETS {
            println!("{:<10} {}: {}", p.name, p.label, p.doc);
            println!("{:<10} measured: {}", "", p.scores.summary());
        }
        return Ok(ExitCode::SUCCESS);
    }
    let params = load_params(args.preset.as_deref(), args.params.as_deref())?;
    let size = match (&args.size, &args.source) {
        (Some(s), _) => Some((parse_size(s)?, s.clone())),
        (None, Some(src)) => {
            let info = trafficscope::video::open(src)?.info().clone();
            Some(((info.width, info.height), src.display().to_string()))
        }
        (None, None) => None,
    };
    if !args.describe {
        if size.is_some() {
            anyhow::bail!("a SOURCE or --size goes with --describe");
        }
        println!("{}", params.to_json_pretty());
        return Ok(ExitCode::SUCCESS);
    }
    for s in trafficscope::params::SPECS {
        let paper = s.paper.map(|v| format!(", paper {v}")).unwrap_or_default();
        println!(
            "{:<26} {:<12?} {} .. {} {}{}  {}",
            s.key, s.stage, s.min, s.max, s.unit, paper, s.doc
        );
    }
    if let Some(((w, h), what)) = size {
        println!();
        println!(
            "pixel sizes at {w}x{h} ({what}), {}:",
            if params.scale_to_frame {
                format!(
                    "scale_to_frame on, ×{:.3} of {}x{}",
                    params.pixel_scale(w, h),
                    params.scale_reference_width,
                    params.scale_reference_height
                )
            } else {
                "scale_to_frame off".to_string()
            }
        );
        for line in params.describe_pixels(w, h) {
            println!("  {line}");
        }
    }
    if let Some(src) = &args.source {
        describe_scene(src, &params)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// With `stabilize: auto` or `adapt_to_scene`: what the clip's initialisation frames show and
/// what the pipeline decides from them (it runs over those frames only).
fn describe_scene(src: &std::path::Path, params: &trafficscope::Params) -> anyhow::Result<()> {
    use trafficscope::params::StabilizeKind;
    if params.stabilize != StabilizeKind::Auto && !params.adapt_to_scene {
        return Ok(());
    }
    let source = trafficscope::video::open(src)?;
    let frames = (params.init_frames as usize).max(1);
    let summary = trafficscope::analysis::run::run(source, params, Some(frames), |_| Ok(()))?;
    println!();
    println!(
        "measured on the first {} frames of {}:",
        summary.frames,
        src.display()
    );
    if let Some(s) = &summary.shake {
        println!(
            "  stabilize auto: frames move {:.2} px against the first (threshold {} px): {}",
            s.shake_px, s.threshold_px, s.stabilize
        );
    }
    if let Some(a) = &summary.scene {
        for line in a.describe() {
            println!("  {line}");
        }
    }
    Ok(())
}

/// A count of frames that must be at least 1 (`--max-frames 0` would track nothing and write
/// empty results).
pub fn at_least_one(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) => Err("must be at least 1 (0 frames would track nothing)".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("not a whole number: {e}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_bad_ones_are_refused() {
        assert_eq!(parse_size("1920x1080").unwrap(), (1920, 1080));
        assert_eq!(parse_size("320X240").unwrap(), (320, 240));
        for bad in ["1920", "0x10", "ax3", "10x"] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
    }
}
