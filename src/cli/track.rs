//! `trafficscope track SOURCE --out DIR [--params FILE] [--masks] [--line [NAME=]X1,Y1,X2,Y2]… [--lines FILE]`
//!
//! With counting lines, `DIR/lines.json` is written too (see [`trafficscope::analysis::counting`]).
//!
//! With `stabilize` on in the parameters, `DIR/motion.csv` has each frame's estimated motion:
//! `frame,a,b,tx,c,d,ty`, the 2×3 map from the background's coordinates to the frame's
//! (x' = a·x + b·y + tx, y' = c·x + d·y + ty; a translation is `1,0,tx,0,1,ty`), then
//! `reliable` (1, or 0 when the motion could not be estimated and the frame did not update the
//! background), `residual` (mean grey-level difference once aligned), `tracked` and `inliers`
//! (corners tracked, and those agreeing with the motion).
//!
//! Exit status: 0 when every frame was processed; 1 on an error (nothing usable written); 2
//! when decoding stopped early (a truncated video, a corrupt image in a folder): the outputs
//! are written for the frames that decoded and a warning names the frame where it stopped.

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use trafficscope::analysis::counting::{self, CountingLine, LinesReport};
use trafficscope::analysis::output::{self, CountsFile};
use trafficscope::video;

#[derive(Debug, clap::Args)]
pub struct TrackArgs {
    /// A video file or a folder of numbered images (default: the bundled highway clip).
    pub source: Option<PathBuf>,
    /// Output folder (created if missing).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Parameter file (JSON, any subset of the keys `trafficscope params` prints; over
    /// --preset when both are given).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// A named parameter set: paper, default, … (`trafficscope params --list-presets`).
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// Region of interest, where detection and counting happen: a mask image of the frame's
    /// size (PNG, BMP; non-zero inside) or a polygons file (.json: {"include": [{"name": …,
    /// "points": [[x, y], …]}], "exclude": […]}). Default: a CDnet folder's ROI.bmp beside
    /// input/, else the whole frame.
    #[arg(long, value_name = "FILE")]
    pub roi: Option<PathBuf>,
    /// Also write the final foreground masks as DIR/masks/bin000001.png … (CDnet layout).
    #[arg(long)]
    pub masks: bool,
    /// Process only the first N frames.
    #[arg(long, value_name = "N", value_parser = super::options::at_least_one)]
    pub max_frames: Option<usize>,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
    /// A counting line, in pixels of the frame: `[NAME=]X1,Y1,X2,Y2` (repeatable; unnamed lines
    /// are line1, line2, … by position). Crossings per class and direction go to DIR/lines.json.
    #[arg(
        long = "line",
        value_name = "[NAME=]X1,Y1,X2,Y2",
        allow_hyphen_values = true
    )]
    pub line: Vec<String>,
    /// Counting lines from a JSON file: {"lines": [{"name": "north", "a": [x, y], "b": [x, y]}]}
    /// (before any --line).
    #[arg(long = "lines", value_name = "FILE")]
    pub lines_file: Option<PathBuf>,
    /// Also write the tracks in another benchmark's layout: kitti (DIR/tracks_kitti.txt, the
    /// KITTI tracking layout with class names). tracks.txt (MOTChallenge) and classes.csv are
    /// always written.
    #[arg(long, value_name = "mot|kitti", default_value = "mot")]
    pub format: String,
    /// Track another detector's boxes instead of detecting: a MOTChallenge detection file
    /// (frame,id,left,top,width,height,conf[,x,y,z], 1-based frames). The frames of SOURCE are
    /// decoded for their size and pixels (re-identification); the background model is not run.
    #[arg(long, value_name = "DET.txt")]
    pub detections: Option<PathBuf>,
    /// With --detections: only boxes with at least this confidence (default: every box).
    #[arg(
        long,
        value_name = "X",
        requires = "detections",
        allow_hyphen_values = true
    )]
    pub min_confidence: Option<f64>,
    /// Also write the video with the overlays (boxes in their class's colour with ids and
    /// classes, trajectories, the frame number) to FILE (.mp4, .mov, .m4v, .avi or .webm).
    #[arg(long, value_name = "FILE")]
    pub render: Option<PathBuf>,
    /// Also write counts per interval to DIR/intervals.csv: objects counted and each counting
    /// line's crossings per class, per interval of N frames (500) or of a duration (60s, 2min).
    #[arg(long, value_name = "N|Ns")]
    pub interval: Option<String>,
    /// Also write one MOT results file per class: DIR/tracks_car.txt, tracks_bike.txt,
    /// tracks_pedestrian.txt.
    #[arg(long)]
    pub per_class: bool,
    /// The clip's frame rate (frames per second), for intervals in seconds, the rendered video
    /// and counts.json: over what a video file says; an image folder says nothing (a
    /// MOTChallenge seqinfo.ini in or beside it is read).
    #[arg(long, value_name = "F", allow_hyphen_values = true)]
    pub fps: Option<f64>,
    /// Also write DIR/tracks_smooth.txt: tracks.txt with each track's boxes smoothed over time
    /// (a person's box rather than the blob's, as drafts are promoted; the other outputs keep
    /// the raw boxes).
    #[arg(long)]
    pub smooth: bool,
}

/// The counting lines of `--lines FILE` then `--line …`, named and validated.
fn counting_lines(args: &TrackArgs) -> anyhow::Result<Vec<CountingLine>> {
    let mut lines = match &args.lines_file {
        Some(p) => counting::load_lines(p)?,
        None => Vec::new(),
    };
    for spec in &args.line {
        let default = format!("line{}", lines.len() + 1);
        let line = CountingLine::parse(spec, &default).with_context(|| "bad --line value")?;
        lines.push(line);
    }
    counting::validate_lines(&mut lines)?;
    Ok(lines)
}

pub fn run(args: TrackArgs) -> anyhow::Result<ExitCode> {
    let params = super::options::load_params(args.preset.as_deref(), args.params.as_deref())?;
    let source_path = match &args.source {
        Some(p) => p.clone(),
        None => trafficscope::video::sample::sample_clip_path()?,
    };
    let Tracked {
        summary,
        lines_report,
    } = track_clip(&args, &params, &source_path)?;
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    // Outputs of a run that stopped early (a truncated video, a bad image in a folder) are
    // written for the frames that decoded, and the exit status says they are partial.
    let partial = !summary.warnings.is_empty();
    let mut err = std::io::stderr().lock();
    print_summary(&mut err, &summary, lines_report.as_ref(), &args.out)?;
    if partial {
        writeln!(
            err,
            "error: the outputs cover only the frames that decoded (see the warnings above)"
        )?;
        return Ok(ExitCode::from(2));
    }
    Ok(ExitCode::SUCCESS)
}

/// What [`track_clip`] ran: the run's summary (with its warnings: decoding that stopped early)
/// and the counting lines' report.
pub struct Tracked {
    pub summary: trafficscope::analysis::run::RunSummary,
    pub lines_report: Option<LinesReport>,
}

/// The work of `track` on one clip, shared with `batch`: the options of `args` (its `source`
/// and `preset`/`params` are not read: `params` and `source_path` are given), every output
/// file written into `args.out`. Progress and what the run decided go to standard error
/// unless `args.quiet`; the final summary and the warnings are the caller's to print.
pub fn track_clip(
    args: &TrackArgs,
    params: &trafficscope::Params,
    source_path: &std::path::Path,
) -> anyhow::Result<Tracked> {
    let lines = counting_lines(args)?;
    let kitti = wants_kitti(args)?;
    let source = super::options::open_source(source_path, args.fps, args.quiet)?;
    let info = source.info().clone();
    check_lines_in_frame(&lines, &info, source_path)?;
    let roi = super::options::load_roi(
        args.roi.as_deref(),
        source_path,
        info.width,
        info.height,
        args.quiet,
    )?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating the output folder {}", args.out.display()))?;
    let masks_dir = args.out.join("masks");
    if args.masks {
        std::fs::create_dir_all(&masks_dir)
            .with_context(|| format!("creating {}", masks_dir.display()))?;
    }
    let total = args
        .max_frames
        .map_or(info.frame_count, |m| m.min(info.frame_count)) as u64;
    let bar = progress_bar(total, args.quiet);
    if !args.quiet {
        announce(&info);
    }
    let mut tracks = String::new();
    // With `stabilize` on: each frame's motion (background → frame), and the largest shift.
    let mut motions = Motions::default();
    let mut done = 0u64;
    let quiet = args.quiet;
    // PNG encoding on a thread of its own, so that it overlaps the pipeline.
    let mut writer = if args.masks {
        Some(output::MaskWriter::spawn(masks_dir.clone())?)
    } else {
        None
    };
    let external = external_detections(args)?;
    let (interval, mut renderer) = exports(args, source_path, &lines, &info)?;
    let on_result = |r: &trafficscope::pipeline::FrameResult| {
        output::mot_lines(r, &mut tracks);
        motions.add(r);
        if let Some(w) = writer.as_mut() {
            w.write(r.frame_idx, r.mask.clone())?;
        }
        if let Some(v) = renderer.as_mut() {
            v.frame(r)?;
        }
        done += 1;
        match &bar {
            Some(b) => b.set_position(done),
            None if !quiet && done.is_multiple_of(100) => eprintln!("frame {done}/{total}"),
            None => {}
        }
        Ok(())
    };
    let summary = match &external {
        Some((dets, min)) => trafficscope::analysis::external::run_on_detections(
            source,
            params,
            dets,
            *min,
            args.max_frames,
            on_result,
        ),
        None => {
            trafficscope::analysis::run::run_in(source, params, roi, args.max_frames, on_result)
        }
    }
    .with_context(|| format!("tracking {}", source_path.display()));
    let written = writer.map(|w| w.finish()).transpose();
    let summary = summary?;
    written.with_context(|| format!("writing the masks into {}", masks_dir.display()))?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let tracks = output::final_tracks(&tracks, &summary.objects);
    write_results(&args.out, &tracks, kitti, args.per_class)?;
    if args.smooth {
        let smooth = trafficscope::analysis::smooth::SmoothParams::default();
        let smoothed = trafficscope::analysis::smooth::smooth_mot_lines(&tracks, &smooth);
        output::write_atomic(
            &args.out.join("tracks_smooth.txt"),
            trafficscope::analysis::results::mot_results(&smoothed).as_bytes(),
        )?;
    }
    motions.write(&args.out, params, args.quiet)?;
    let lines_report = write_counts(&args.out, &info, &summary, params, &lines)?;
    write_scene(&args.out, &summary, args.quiet)?;
    write_exports(
        args,
        interval,
        renderer,
        &summary,
        lines_report.as_ref(),
        info.fps,
    )?;
    Ok(Tracked {
        summary,
        lines_report,
    })
}

/// `--format`: whether the KITTI layout is asked for too.
fn wants_kitti(args: &TrackArgs) -> anyhow::Result<bool> {
    match args.format.trim().to_ascii_lowercase().as_str() {
        "mot" | "motchallenge" => Ok(false),
        "kitti" => Ok(true),
        other => anyhow::bail!("--format {other}: expected mot or kitti"),
    }
}

fn announce(info: &video::SourceInfo) {
    eprintln!(
        "tracking {} ({}x{}, {} frames{})",
        info.path.display(),
        info.width,
        info.height,
        info.frame_count,
        info.fps
            .map(|f| format!(", {f:.2} fps"))
            .unwrap_or_default()
    );
}

type Exports = (
    Option<trafficscope::analysis::intervals::Interval>,
    Option<trafficscope::analysis::render::Renderer>,
);

/// `--interval` (checked against the clip's frame rate before tracking) and the `--render`
/// writer.
fn exports(
    args: &TrackArgs,
    source_path: &std::path::Path,
    lines: &[CountingLine],
    info: &video::SourceInfo,
) -> anyhow::Result<Exports> {
    let interval = args
        .interval
        .as_deref()
        .map(trafficscope::analysis::intervals::Interval::parse)
        .transpose()?;
    if let Some(iv) = interval {
        iv.frames(info.fps)?;
    }
    if args.render.is_some() && info.fps.is_none() && !args.quiet {
        eprintln!(
            "note: the rendered video plays at 25 fps: {} gives no frame rate (--fps)",
            source_path.display()
        );
    }
    let renderer = match &args.render {
        Some(p) => Some(
            trafficscope::analysis::render::Renderer::create(
                super::options::open_source(source_path, args.fps, true)?,
                p,
            )?
            .with_lines(lines),
        ),
        None => None,
    };
    Ok((interval, renderer))
}

/// `intervals.csv`, and the rendered video closed.
fn write_exports(
    args: &TrackArgs,
    interval: Option<trafficscope::analysis::intervals::Interval>,
    renderer: Option<trafficscope::analysis::render::Renderer>,
    summary: &trafficscope::analysis::run::RunSummary,
    lines_report: Option<&LinesReport>,
    fps: Option<f64>,
) -> anyhow::Result<()> {
    if let Some(iv) = interval {
        let csv = trafficscope::analysis::intervals::intervals_csv(
            &summary.objects,
            lines_report,
            summary.frames,
            iv,
            fps,
        )?;
        output::write_atomic(&args.out.join("intervals.csv"), csv.as_bytes())?;
    }
    if let (Some(v), Some(p)) = (renderer, &args.render) {
        let n = v.finish(&summary.objects)?;
        if !args.quiet {
            eprintln!("rendered {n} frames with the overlays into {}", p.display());
        }
    }
    Ok(())
}

/// `tracks.txt` (MOTChallenge results, columns 8–10 −1) and `classes.csv`; with `kitti`,
/// `tracks_kitti.txt`; with `per_class`, `tracks_<class>.txt`.
fn write_results(
    out: &std::path::Path,
    internal: &str,
    kitti: bool,
    per_class: bool,
) -> anyhow::Result<()> {
    use trafficscope::analysis::results;
    output::write_atomic(
        &out.join("tracks.txt"),
        results::mot_results(internal).as_bytes(),
    )?;
    let runs = results::class_runs(internal);
    output::write_atomic(
        &out.join("classes.csv"),
        results::classes_csv(&runs).as_bytes(),
    )?;
    if kitti {
        output::write_atomic(
            &out.join("tracks_kitti.txt"),
            results::kitti(internal).as_bytes(),
        )?;
    }
    if per_class {
        for c in trafficscope::class::Class::ALL {
            let name = format!("tracks_{}.txt", c.name());
            output::write_atomic(&out.join(name), results::per_class(internal, c).as_bytes())?;
        }
    }
    Ok(())
}

/// `--detections FILE` read, with the `--min-confidence` threshold (default: every box).
fn external_detections(
    args: &TrackArgs,
) -> anyhow::Result<
    Option<(
        trafficscope::ground_truth::detections::DetectionsByFrame,
        f64,
    )>,
> {
    let Some(p) = &args.detections else {
        return Ok(None);
    };
    if args.roi.is_some() {
        anyhow::bail!("--roi does not apply to --detections (the boxes are the other detector's)");
    }
    let min = args.min_confidence.unwrap_or(f64::NEG_INFINITY);
    if min.is_nan() {
        anyhow::bail!("--min-confidence must be a number");
    }
    Ok(Some((
        trafficscope::ground_truth::detections::read(p)?,
        min,
    )))
}

/// Every counting line must cross the frame.
fn check_lines_in_frame(
    lines: &[counting::CountingLine],
    info: &video::SourceInfo,
    source_path: &std::path::Path,
) -> anyhow::Result<()> {
    for l in lines {
        if !l.touches_frame(info.width, info.height) {
            anyhow::bail!(
                "counting line {:?} ({}, {}) → ({}, {}) lies wholly outside the {}x{} frame of {}",
                l.name,
                l.a.0,
                l.a.1,
                l.b.0,
                l.b.1,
                info.width,
                info.height,
                source_path.display()
            );
        }
    }
    Ok(())
}

/// A progress bar on a terminal (not with `-q`).
fn progress_bar(total: u64, quiet: bool) -> Option<ProgressBar> {
    if !std::io::stderr().is_terminal() || quiet {
        return None;
    }
    let b = ProgressBar::new(total);
    b.set_style(
        ProgressStyle::with_template("{spinner} {bar:40} {pos}/{len} frames  {per_sec}  eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    Some(b)
}

/// The summary on standard error: frames, speed, counts, and each counting line's crossings.
fn print_summary(
    err: &mut impl Write,
    summary: &trafficscope::analysis::run::RunSummary,
    lines_report: Option<&LinesReport>,
    out: &std::path::Path,
) -> anyhow::Result<()> {
    let c = summary.counts;
    writeln!(
        err,
        "{} frames in {:.2} s ({:.1} fps); counted {} cars, {} bikes, {} pedestrians ({} objects); wrote {}",
        summary.frames,
        summary.seconds,
        summary.fps(),
        c.car,
        c.bike,
        c.pedestrian,
        c.total(),
        out.display()
    )?;
    for l in lines_report.iter().flat_map(|r| &r.lines) {
        let dir = |c: &output::Totals| {
            format!(
                "{} ({} cars, {} bikes, {} pedestrians)",
                c.total, c.car, c.bike, c.pedestrian
            )
        };
        writeln!(
            err,
            "line {}: {} crossings, positive {}, negative {}",
            l.name,
            l.total.total,
            dir(&l.positive),
            dir(&l.negative)
        )?;
    }
    Ok(())
}

/// With `stabilize: auto` or `adapt_to_scene`: `scene.json`, what the first frames showed and
/// what it decided (`stabilize`: the shake measured and the mode; `adapt`: the scene measured
/// and each value changed), and a line on standard error per decision. Without either, a
/// stale `scene.json` is removed.
fn write_scene(
    out: &std::path::Path,
    summary: &trafficscope::analysis::run::RunSummary,
    quiet: bool,
) -> anyhow::Result<()> {
    let path = out.join("scene.json");
    if summary.scene.is_none() && summary.shake.is_none() {
        if path.exists() {
            std::fs::remove_file(&path)
                .with_context(|| format!("removing the stale {}", path.display()))?;
        }
        return Ok(());
    }
    let file = serde_json::json!({
        "stabilize": summary.shake,
        "adapt": summary.scene,
    });
    output::write_atomic(&path, serde_json::to_string_pretty(&file)?.as_bytes())?;
    if quiet {
        return Ok(());
    }
    if let Some(s) = &summary.shake {
        eprintln!(
            "stabilize auto: the first frames move {:.2} px (threshold {} px): {}",
            s.shake_px, s.threshold_px, s.stabilize
        );
    }
    for c in summary.scene.iter().flat_map(|a| &a.changes) {
        eprintln!("scene: {} {} -> {} ({})", c.key, c.from, c.to, c.why);
    }
    Ok(())
}

/// `counts.json`, and `lines.json` with counting lines (their report is returned).
fn write_counts(
    out: &std::path::Path,
    info: &video::SourceInfo,
    summary: &trafficscope::analysis::run::RunSummary,
    params: &trafficscope::Params,
    lines: &[CountingLine],
) -> anyhow::Result<Option<LinesReport>> {
    let counts = CountsFile::new(
        info.path.display().to_string(),
        summary.frames,
        summary.counts,
        params,
        &summary.objects,
    );
    let counts_path = out.join("counts.json");
    output::write_atomic(
        &counts_path,
        serde_json::to_string_pretty(&counts)?.as_bytes(),
    )?;
    let lines_report = (!lines.is_empty()).then(|| {
        let counter = counting::count_objects(lines, &summary.objects);
        LinesReport::new(info.path.display().to_string(), summary.frames, &counter)
    });
    if let Some(report) = &lines_report {
        output::write_atomic(
            &out.join("lines.json"),
            serde_json::to_string_pretty(report)?.as_bytes(),
        )?;
    }
    Ok(lines_report)
}

/// `motion.csv` as the frames come, with `stabilize` on: each frame's motion and fit.
#[derive(Default)]
struct Motions {
    text: String,
    largest_shift: f64,
    unreliable: usize,
}

impl Motions {
    fn add(&mut self, r: &trafficscope::pipeline::FrameResult) {
        if let Some(m) = r.motion {
            use std::fmt::Write as _;
            let [a, b, tx, c, d, ty] = m.m;
            let _ = write!(
                self.text,
                "{},{a:.6},{b:.6},{tx:.4},{c:.6},{d:.6},{ty:.4}",
                r.frame_idx + 1
            );
            let _ = match r.motion_fit {
                Some(f) => writeln!(
                    self.text,
                    ",{},{:.3},{},{}",
                    u8::from(f.reliable),
                    f.residual,
                    f.tracked,
                    f.inliers
                ),
                None => writeln!(self.text, ",,,,"),
            };
            self.largest_shift = self.largest_shift.max(tx.hypot(ty));
            self.unreliable += usize::from(r.motion_fit.is_some_and(|f| !f.reliable));
        }
    }

    /// Writes `motion.csv` (when stabilising) and says how it went.
    fn write(
        &self,
        out: &std::path::Path,
        params: &trafficscope::Params,
        quiet: bool,
    ) -> anyhow::Result<()> {
        if self.text.is_empty() {
            return Ok(());
        }
        let text = format!(
            "frame,a,b,tx,c,d,ty,reliable,residual,tracked,inliers\n{}",
            self.text
        );
        output::write_atomic(&out.join("motion.csv"), text.as_bytes())?;
        if !quiet {
            eprintln!(
                "stabilised ({}): largest shift {:.1} px, {} frame(s) unreliable; per-frame motion in motion.csv",
                params.display_value("stabilize"),
                self.largest_shift,
                self.unreliable
            );
        }
        Ok(())
    }
}
