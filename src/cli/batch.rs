//! `trafficscope batch INPUT --out DIR [--shard I/N] [--force] [track's options]`: `track` on
//! every clip of a folder or a manifest, one output folder per clip, skipping the clips whose
//! outputs are complete and up to date; `DIR/summary.csv` and `DIR/summary.md` over all clips.
//!
//! The clips, their names, the shards, the completion markers and the summary are the
//! library's ([`trafficscope::experiment::batch`]); the work on each clip is `track`'s
//! ([`super::track::track_clip`]).
//!
//! Exit status: 0 when every clip of the run is done (run or up to date); 1 on an error before
//! any clip (no clips, a bad manifest, a bad option); 2 when one clip or more failed (the
//! others are done, the summary names the failures).

use super::track::{self, TrackArgs};
use anyhow::Context;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;
use trafficscope::experiment::batch::marker::{self, ClassCounts, Inputs, LineCrossings, Scores};
use trafficscope::experiment::batch::summary::{self, Row, Status};
use trafficscope::experiment::batch::State;
use trafficscope::experiment::batch::{clips, Clip, ClipResult, Done, Failed, Fingerprint};
use trafficscope::experiment::batch::{RunFiles, Shard};
use trafficscope::Params;

#[derive(Debug, clap::Args)]
pub struct BatchArgs {
    /// A folder of clips (video files, image folders, CDnet folders) or a manifest (CSV with a
    /// header: clip, and optionally roi, lines, params, preset, gt; paths relative to its
    /// folder).
    pub input: PathBuf,
    /// The batch's output folder: one folder per clip, summary.csv and summary.md.
    #[arg(long, short)]
    pub out: PathBuf,
    /// Only shard I of N (1-based): the clips at positions I, I+N, I+2N, … of the batch's order
    /// (the output folders' names sorted).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Run every clip again, even those whose outputs are up to date.
    #[arg(long)]
    pub force: bool,
    /// Run nothing: rebuild summary.csv and summary.md from the clips' folders.
    #[arg(long)]
    pub summary_only: bool,
    /// Parameter file for every clip (a manifest's params cell replaces it).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Preset for every clip (a manifest's preset cell replaces it).
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// Region of interest for every clip (a manifest's roi cell replaces it; default: a CDnet
    /// folder's ROI.bmp, else the whole frame).
    #[arg(long, value_name = "FILE")]
    pub roi: Option<PathBuf>,
    /// Counting lines for every clip (a manifest's lines cell replaces it).
    #[arg(long = "lines", value_name = "FILE")]
    pub lines_file: Option<PathBuf>,
    /// Also write each clip's foreground masks (masks/bin000001.png …).
    #[arg(long)]
    pub masks: bool,
    /// Process only the first N frames of each clip.
    #[arg(long, value_name = "N", value_parser = super::options::at_least_one)]
    pub max_frames: Option<usize>,
    /// Also write tracks_kitti.txt (kitti), as for track.
    #[arg(long, value_name = "mot|kitti", default_value = "mot")]
    pub format: String,
    /// Also write one MOT results file per class, as for track.
    #[arg(long)]
    pub per_class: bool,
    /// Also write intervals.csv (N frames, or a duration: 60s, 2min), as for track.
    #[arg(long, value_name = "N|Ns")]
    pub interval: Option<String>,
    /// No progress output (failures are still reported).
    #[arg(long, short)]
    pub quiet: bool,
}

pub fn run(a: BatchArgs) -> anyhow::Result<ExitCode> {
    let shard = match &a.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::ALL,
    };
    let all = clips::discover(&a.input)
        .with_context(|| format!("listing the clips of {}", a.input.display()))?;
    // The batch's own output folder is no clip, when it lies in the folder listed.
    let out_dir = std::fs::canonicalize(&a.out).ok();
    let inside_out = |c: &Clip| match (&out_dir, std::fs::canonicalize(&c.source)) {
        (Some(o), Ok(s)) => s.starts_with(o),
        _ => false,
    };
    let all: Vec<Clip> = all.into_iter().filter(|c| !inside_out(c)).collect();
    if all.is_empty() {
        anyhow::bail!(
            "{} names no clip (video files {}, image folders)",
            a.input.display(),
            clips::VIDEO_EXTENSIONS.join(", ")
        );
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("creating the output folder {}", a.out.display()))?;
    let mine: Vec<&Clip> = all
        .iter()
        .enumerate()
        .filter(|(i, _)| shard.takes(*i))
        .map(|(_, c)| c)
        .collect();
    let mut this_run = HashMap::new();
    let start = Instant::now();
    if !a.summary_only {
        if !a.quiet {
            eprintln!(
                "batch: {} clips in {}{}",
                all.len(),
                a.input.display(),
                if shard == Shard::ALL {
                    String::new()
                } else {
                    format!("; shard {shard}: {} of them", mine.len())
                }
            );
        }
        for (k, clip) in mine.iter().enumerate() {
            let tag = format!("[{}/{}]", k + 1, mine.len());
            this_run.insert(clip.name.clone(), process(clip, &a, &tag));
        }
    }
    let rows = rebuild(&all, &a, &this_run);
    write_summary(&a.out, &rows)?;
    let count = |s: Status| this_run.values().filter(|v| **v == s).count();
    let failed = if a.summary_only {
        rows.iter().filter(|r| r.status == Status::Failed).count()
    } else {
        count(Status::Failed)
    };
    if !a.quiet {
        if !a.summary_only {
            eprintln!(
                "batch: {} clips in {:.1} s: {} ok, {} skipped (up to date), {} failed",
                mine.len(),
                start.elapsed().as_secs_f64(),
                count(Status::Ok),
                count(Status::Skipped),
                failed
            );
        }
        let pending = rows.iter().filter(|r| r.status == Status::Pending).count();
        eprintln!(
            "summary of {} clips ({} pending) in {} and summary.md",
            rows.len(),
            pending,
            a.out.join("summary.csv").display()
        );
    }
    Ok(if failed > 0 {
        ExitCode::from(2)
    } else {
        ExitCode::SUCCESS
    })
}

fn write_summary(out: &Path, rows: &[Row]) -> anyhow::Result<()> {
    trafficscope::analysis::output::write_atomic(
        &out.join("summary.csv"),
        summary::to_csv(rows).as_bytes(),
    )?;
    trafficscope::analysis::output::write_atomic(
        &out.join("summary.md"),
        summary::to_markdown(rows).as_bytes(),
    )?;
    Ok(())
}

/// A clip's parameters and the fingerprint of its inputs.
struct Prepared {
    params: Params,
    roi: Option<PathBuf>,
    lines: Option<PathBuf>,
    fingerprint: Fingerprint,
}

/// The options that change what is written, the same for every clip.
fn options_json(a: &BatchArgs) -> serde_json::Value {
    serde_json::json!({
        "masks": a.masks,
        "max_frames": a.max_frames,
        "format": a.format,
        "per_class": a.per_class,
        "interval": a.interval,
    })
}

fn prepare(clip: &Clip, a: &BatchArgs) -> anyhow::Result<Prepared> {
    let preset = clip.preset.as_deref().or(a.preset.as_deref());
    let params_file = clip.params.as_deref().or(a.params.as_deref());
    let params = super::options::load_params(preset, params_file)?;
    let roi = clip.roi.clone().or_else(|| a.roi.clone());
    let lines = clip.lines.clone().or_else(|| a.lines_file.clone());
    // The ROI.bmp track finds by itself is an input too.
    let roi_read = roi
        .clone()
        .or_else(|| trafficscope::pipeline::roi::cdnet_roi_beside(&clip.source));
    let fingerprint = Fingerprint::of(&Inputs {
        source: &clip.source,
        params_json: &params.to_json_pretty(),
        roi: roi_read.as_deref(),
        lines: lines.as_deref(),
        gt: clip.gt.as_deref(),
        options: options_json(a),
    })?;
    Ok(Prepared {
        params,
        roi,
        lines,
        fingerprint,
    })
}

/// One clip of the run: skipped when up to date, else tracked into its folder; reported.
fn process(clip: &Clip, a: &BatchArgs, tag: &str) -> Status {
    let source = clip.source.display().to_string();
    let files = run_files(clip, a);
    let fail = |error: String, fingerprint: Option<String>, result: Option<ClipResult>| {
        eprintln!("{tag} {}: failed: {error}", clip.name);
        let failed = Failed {
            source: source.clone(),
            fingerprint,
            error,
            result,
            files: Some(files.clone()),
        };
        if let Err(e) = marker::start(&a.out, &clip.name)
            .and_then(|t| marker::finish_failed(&a.out, &clip.name, &t, &failed))
        {
            eprintln!("{tag} {}: could not record the failure: {e}", clip.name);
        }
        Status::Failed
    };
    let p = match prepare(clip, a) {
        Ok(p) => p,
        Err(e) => return fail(format!("{e:#}"), None, None),
    };
    let hash = p.fingerprint.hash.clone();
    if !a.force {
        if let State::Done(d) = marker::read_state(&a.out, &clip.name) {
            if d.fingerprint == hash {
                if !a.quiet {
                    eprintln!("{tag} {}: skipped (outputs up to date)", clip.name);
                }
                return Status::Skipped;
            }
        }
    }
    if !a.quiet {
        eprintln!("{tag} {} ({source})", clip.name);
    }
    let temp = match marker::start(&a.out, &clip.name) {
        Ok(t) => t,
        Err(e) => return fail(e.to_string(), Some(hash), None),
    };
    let (result, warnings) = match run_clip(clip, a, &p, &temp) {
        Ok(r) => r,
        Err(e) => return fail(format!("{e:#}"), Some(hash), None),
    };
    if !warnings.is_empty() {
        let error = format!("decoding stopped early: {}", warnings.join("; "));
        return fail(error, Some(hash), Some(result));
    }
    let done = Done {
        source: source.clone(),
        fingerprint: hash.clone(),
        inputs: p.fingerprint.inputs,
        result: result.clone(),
        files: Some(files.clone()),
    };
    if let Err(e) = marker::finish_done(&a.out, &clip.name, &temp, &done) {
        return fail(e.to_string(), Some(hash), Some(result));
    }
    if !a.quiet {
        eprintln!("{tag} {}: ok, {}", clip.name, describe(&result));
    }
    Status::Ok
}

/// The files the clip is run with, absolute (for the app's review queue).
fn run_files(clip: &Clip, a: &BatchArgs) -> RunFiles {
    let abs = |p: &Path| {
        std::path::absolute(p)
            .unwrap_or_else(|_| p.to_path_buf())
            .display()
            .to_string()
    };
    let lines = clip.lines.as_deref().or(a.lines_file.as_deref());
    let roi = clip.roi.as_deref().or(a.roi.as_deref());
    RunFiles {
        source: abs(&clip.source),
        gt: clip.gt.as_deref().map(abs),
        lines: lines.map(abs),
        roi: roi.map(abs),
    }
}

/// "N frames in S s; C cars, B bikes, P pedestrians; MOTA …".
fn describe(r: &ClipResult) -> String {
    let c = r.counts;
    let mut s = format!(
        "{} frames in {:.2} s; {} cars, {} bikes, {} pedestrians",
        r.frames, r.seconds, c.car, c.bike, c.pedestrian
    );
    for l in &r.lines {
        s.push_str(&format!("; line {}: {} crossings", l.name, l.total));
    }
    if let Some(sc) = r.scores {
        s.push_str(&format!("; frames {}..{}:", sc.first, sc.last));
        if let (Some(m), Some(i)) = (sc.mota, sc.idf1) {
            s.push_str(&format!(" MOTA {m:.3}, IDF1 {i:.3},"));
        }
        s.push_str(&format!(" detection F1 {:.3}", sc.detection_f1));
    }
    s
}

/// `track`'s work on the clip into `temp`, and the scores against its ground truth.
fn run_clip(
    clip: &Clip,
    a: &BatchArgs,
    p: &Prepared,
    temp: &Path,
) -> anyhow::Result<(ClipResult, Vec<String>)> {
    let args = TrackArgs {
        source: Some(clip.source.clone()),
        out: temp.to_path_buf(),
        params: None,
        preset: None,
        roi: p.roi.clone(),
        masks: a.masks,
        max_frames: a.max_frames,
        quiet: a.quiet,
        line: Vec::new(),
        lines_file: p.lines.clone(),
        format: a.format.clone(),
        detections: None,
        min_confidence: None,
        render: None,
        interval: a.interval.clone(),
        per_class: a.per_class,
        fps: None,
        smooth: false,
    };
    let t = track::track_clip(&args, &p.params, &clip.source)?;
    let s = &t.summary;
    let totals = |d: &trafficscope::analysis::output::Totals| d.total;
    let mut result = ClipResult {
        frames: s.frames,
        seconds: s.seconds,
        counts: ClassCounts {
            car: s.counts.car,
            bike: s.counts.bike,
            pedestrian: s.counts.pedestrian,
        },
        lines: t
            .lines_report
            .iter()
            .flat_map(|r| &r.lines)
            .map(|l| LineCrossings {
                name: l.name.clone(),
                total: totals(&l.total),
                positive: totals(&l.positive),
                negative: totals(&l.negative),
            })
            .collect(),
        scores: None,
    };
    if let Some(gt) = &clip.gt {
        result.scores = Some(
            score(gt, &clip.source, &temp.join("tracks.txt"), s.frames)
                .with_context(|| format!("scoring against the ground truth {}", gt.display()))?,
        );
    }
    Ok((result, s.warnings.clone()))
}

/// The library's evaluation of `tracks` against `gt`, over the ground truth's annotated frames
/// that were processed.
fn score(gt: &Path, source: &Path, tracks: &Path, frames: usize) -> anyhow::Result<Scores> {
    use trafficscope::ground_truth::{self, FrameRange, ReadOptions};
    let image_files = trafficscope::video::frame_file_names(source)?;
    let read = ReadOptions {
        image_files,
        ..Default::default()
    };
    let truth = ground_truth::read_ground_truth(gt, &read)?;
    let pred = ground_truth::read_predictions(tracks, &ReadOptions::default())?;
    let window = truth
        .default_window()
        .ok_or_else(|| anyhow::anyhow!("the ground truth has no annotated frame"))?;
    let last = window.last.min(frames);
    if window.first > last {
        anyhow::bail!(
            "the ground truth's frames {window} lie beyond the {frames} frames processed"
        );
    }
    let opts = trafficscope::eval::EvalOptions {
        window: Some(FrameRange {
            first: window.first,
            last,
        }),
        ..Default::default()
    };
    let report = trafficscope::eval::evaluate(&truth, &pred, &opts)?;
    let identities = truth.objects.iter().any(|o| o.boxes.len() > 1);
    Ok(Scores {
        first: window.first,
        last,
        identities,
        mota: identities.then_some(report.clear.mota),
        idf1: identities.then_some(report.clear.idf1),
        detection_f1: report.detection.f1,
    })
}

/// The summary's rows, from the clips' folders: every clip of the batch, whichever shard or run
/// did it.
fn rebuild(all: &[Clip], a: &BatchArgs, this_run: &HashMap<String, Status>) -> Vec<Row> {
    all.iter()
        .map(|clip| {
            let mut row = Row {
                clip: clip.name.clone(),
                source: clip.source.display().to_string(),
                status: Status::Pending,
                error: String::new(),
                result: None,
            };
            let hash = match prepare(clip, a) {
                Ok(p) => p.fingerprint.hash,
                Err(e) => {
                    row.status = Status::Failed;
                    row.error = format!("{e:#}");
                    return row;
                }
            };
            match marker::read_state(&a.out, &clip.name) {
                State::Done(d) if d.fingerprint == hash => {
                    row.status = match this_run.get(&clip.name) {
                        Some(Status::Skipped) => Status::Skipped,
                        _ => Status::Ok,
                    };
                    row.result = Some(d.result);
                }
                State::Failed(f) if f.fingerprint.as_deref() == Some(hash.as_str()) => {
                    row.status = Status::Failed;
                    row.error = f.error;
                    row.result = f.result;
                }
                State::Done(_) => row.error = "outputs of other inputs or parameters".into(),
                State::Failed(f) => row.error = format!("failed on other inputs: {}", f.error),
                State::Damaged(e) => row.error = format!("damaged marker: {e}"),
                State::Missing => row.error = "not run yet".into(),
            }
            row
        })
        .collect()
}
