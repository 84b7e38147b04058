//! `trafficscope convert`: ground truth and tracks from any format the tool reads into JSON,
//! MOTChallenge (a file, a results file with its `classes.csv`, a sequence folder with its
//! `seqinfo.ini`), CVAT XML, COCO or KITTI.

use super::eval::{label_map, parse_class, parse_frames};
use anyhow::{anyhow, bail};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use trafficscope::ground_truth::{self, mot_seq, ClipInfo, Format, GroundTruth, ReadOptions};

const FORMATS: &str = "json, mot16, mot-seq, mot15, results, cvat, coco, kitti";

#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    /// Input: the project's JSON, MOTChallenge text (ground truth; results such as tracks.txt,
    /// with the classes.csv beside it), a MOTChallenge sequence folder, CVAT XML, COCO JSON,
    /// KITTI tracking or a CDnet groundtruth folder (recognised by content).
    pub input: PathBuf,
    /// Output file, or folder for a MOTChallenge sequence.
    pub output: PathBuf,
    /// Output format: json, mot16, mot-seq, mot15, results, cvat, coco, kitti (default from the
    /// extension: .json, .xml, .txt → mot16). mot-seq, and mot16 to a path that is not a .txt
    /// file, write a sequence folder: gt/gt.txt and seqinfo.ini. results writes tracks.txt as
    /// `track` does, with its classes.csv beside it.
    #[arg(long)]
    pub to: Option<String>,
    /// The class of objects the input gives none for (MOT15, results lines that neither column
    /// 8 nor classes.csv class, CDnet masks): car, bike, pedestrian.
    #[arg(long)]
    pub class: Option<String>,
    /// The clip the ground truth belongs to (a video file or image folder): its file name,
    /// frame count, size (and frame rate) are recorded; an image folder's file names name the
    /// images of a COCO output.
    #[arg(long, value_name = "VIDEO")]
    pub clip: Option<PathBuf>,
    /// The clip's file name, when --clip is not given.
    #[arg(long, requires_all = ["clip_frames", "clip_size"])]
    pub clip_name: Option<String>,
    /// The clip's frame count, with --clip-name.
    #[arg(long, requires = "clip_name")]
    pub clip_frames: Option<usize>,
    /// The clip's frame size WxH, with --clip-name.
    #[arg(long, requires = "clip_name", value_name = "WxH")]
    pub clip_size: Option<String>,
    /// The clip's frames per second, for a sequence folder's seqinfo.ini (default: the clip's).
    #[arg(long, value_name = "FPS")]
    pub frame_rate: Option<f64>,
    /// CDnet input: the frames to read (default: temporalROI.txt beside the folder).
    #[arg(long, value_name = "A..B")]
    pub frames: Option<String>,
    /// CDnet input: smallest component kept, in pixels.
    #[arg(long, default_value_t = ground_truth::cdnet::DEFAULT_MIN_AREA)]
    pub min_area: u32,
    /// Text recorded as the ground truth's provenance (JSON output).
    #[arg(long)]
    pub provenance: Option<String>,
    /// CVAT input: other label names read as ours, NAME=LABEL,… (default
    /// truck=car,bus=car,van=car; "" for none). The names mapped are listed.
    #[arg(long, value_name = "NAME=LABEL,…")]
    pub label_map: Option<String>,
}

/// The clip as the options, the input or the files beside it give it: its identity, its frame
/// rate when known, and an image folder's file names.
#[derive(Default)]
struct Clip {
    info: Option<ClipInfo>,
    frame_rate: Option<f64>,
    image_files: Option<Vec<String>>,
}

fn parse_size(size: &str) -> anyhow::Result<(u32, u32)> {
    size.split_once(['x', 'X'])
        .and_then(|(w, h)| Some((w.trim().parse::<u32>().ok()?, h.trim().parse::<u32>().ok()?)))
        .filter(|&(w, h)| w > 0 && h > 0)
        .ok_or_else(|| anyhow!("--clip-size {size}: expected WxH, e.g. 320x240"))
}

/// A video file or image folder, opened.
fn clip_of_source(path: &Path) -> anyhow::Result<Clip> {
    let source = trafficscope::video::open(path)?;
    let info = source.info();
    let image_files = trafficscope::video::frame_file_names(path)?;
    Ok(Clip {
        info: Some(ClipInfo::of_source(path)?),
        frame_rate: info.fps.filter(|f| f.is_finite() && *f > 0.0),
        image_files,
    })
}

/// The clip `counts.json` beside a results file names, when it can still be opened.
fn clip_beside(input: &Path) -> Option<Clip> {
    let counts = input.parent()?.join("counts.json");
    let text = std::fs::read_to_string(counts).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let source = PathBuf::from(v.get("source")?.as_str()?);
    let source = if source.is_relative() && !source.exists() {
        input.parent()?.join(source)
    } else {
        source
    };
    source.exists().then(|| clip_of_source(&source).ok())?
}

/// The clip of the options (`--clip`, or `--clip-name` with its frames and size).
fn clip_of_options(args: &ConvertArgs) -> anyhow::Result<Option<Clip>> {
    if let Some(path) = &args.clip {
        return clip_of_source(path).map(Some);
    }
    if let (Some(name), Some(frames), Some(size)) =
        (&args.clip_name, args.clip_frames, &args.clip_size)
    {
        let (width, height) = parse_size(size)?;
        return Ok(Some(Clip {
            info: Some(ClipInfo {
                file_name: name.clone(),
                frame_count: frames,
                width,
                height,
            }),
            ..Default::default()
        }));
    }
    Ok(None)
}

/// The output format, and whether it is a sequence folder.
fn output_format(args: &ConvertArgs) -> anyhow::Result<Format> {
    let to = match &args.to {
        Some(name) => {
            Format::from_name(name).ok_or_else(|| anyhow!("--to {name}: expected {FORMATS}"))?
        }
        None => Format::from_extension(&args.output).ok_or_else(|| {
            anyhow!(
                "cannot tell the output format from {}: give --to {}",
                args.output.display(),
                FORMATS.replace(", ", "|")
            )
        })?,
    };
    let is_file = |p: &Path| {
        p.extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| ["txt", "csv"].contains(&e.to_ascii_lowercase().as_str()))
    };
    Ok(match to {
        Format::Mot16 if !is_file(&args.output) || args.output.is_dir() => Format::MotSeq,
        Format::CdnetMasks => bail!("--to cdnet: CDnet masks can be read but not written"),
        f => f,
    })
}

/// Reads the input (a COCO input's frames in the order of `image_files`, an image folder's
/// files, when given), saying on standard error what it took from where.
fn read_input(args: &ConvertArgs, image_files: Option<Vec<String>>) -> anyhow::Result<GroundTruth> {
    let read = ReadOptions {
        class: parse_class(args.class.as_deref())?,
        min_area: args.min_area,
        frames: parse_frames(args.frames.as_deref())?,
        label_map: label_map(args.label_map.as_deref())?,
        image_files,
    };
    let gt = ground_truth::read_ground_truth(&args.input, &read)?;
    match ground_truth::detect_format(&args.input).ok() {
        Some(Format::Cvat) => {
            let (_, mapped) = ground_truth::cvat::read_with(&args.input, &read.label_map)?;
            for (name, label, tracks) in mapped {
                eprintln!(
                    "label map: {tracks} track(s) labelled '{name}' read as {}",
                    label.name()
                );
            }
        }
        Some(Format::MotResults) => {
            if let Some(side) = ground_truth::classes::sidecar_of(&args.input) {
                eprintln!("classes: from {}", side.display());
                let runs = ground_truth::classes::read(&side)?;
                let changing = ground_truth::tracks::changing_ids(&runs);
                if !changing.is_empty() {
                    eprintln!(
                        "classes: {} id(s) change class along their track ({}): each is written with its final class",
                        changing.len(),
                        changing
                            .iter()
                            .map(u32::to_string)
                            .collect::<Vec<_>>()
                            .join(", ")
                    );
                }
            }
        }
        _ => {}
    }
    Ok(gt)
}

/// `seqinfo.ini`'s values for a sequence folder written at `dir`.
fn seq_info(dir: &Path, gt: &GroundTruth, clip: &Clip) -> anyhow::Result<mot_seq::SeqInfo> {
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| anyhow!("{}: the sequence folder needs a name", dir.display()))?;
    let info = gt.clip.as_ref().ok_or_else(|| {
        anyhow!("seqinfo.ini needs the clip's frame count and size: give --clip VIDEO (or --clip-name, --clip-frames, --clip-size and --frame-rate)")
    })?;
    let frame_rate = clip.frame_rate.ok_or_else(|| {
        anyhow!(
            "seqinfo.ini needs the clip's frame rate and {} gives none: give --frame-rate FPS",
            info.file_name
        )
    })?;
    let im_ext = clip
        .image_files
        .as_ref()
        .and_then(|f| f.first())
        .and_then(|f| Path::new(f).extension())
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_else(|| ".jpg".into());
    Ok(mot_seq::SeqInfo {
        name,
        frame_rate,
        length: info.frame_count,
        width: info.width,
        height: info.height,
        im_dir: "img1".into(),
        im_ext,
    })
}

pub fn run_convert(args: ConvertArgs) -> anyhow::Result<ExitCode> {
    let to = output_format(&args)?;
    if let Some(f) = args.frame_rate {
        if !(f.is_finite() && f > 0.0) {
            bail!("--frame-rate {f}: expected a number of frames per second above 0");
        }
    }
    let given = clip_of_options(&args)?;
    let mut gt = read_input(&args, given.as_ref().and_then(|c| c.image_files.clone()))?;
    let from_input = given.is_none() && gt.clip.is_none();
    let mut clip = match given {
        Some(c) => c,
        None if from_input => clip_beside(&args.input).unwrap_or_default(),
        None => Clip::default(),
    };
    if args.frame_rate.is_some() {
        clip.frame_rate = args.frame_rate;
    }
    if let Some(c) = clip.info.clone() {
        if let Some(old) = &gt.clip {
            if (old.width, old.height) != (c.width, c.height) {
                bail!(
                    "the input's frames are {}x{} but the clip {} is {}x{}",
                    old.width,
                    old.height,
                    c.file_name,
                    c.width,
                    c.height
                );
            }
        }
        gt.clip = Some(c);
        gt.normalize()?;
    }
    if let Some(p) = &args.provenance {
        gt.provenance = Some(p.clone());
    }
    let wrote = write_output(&args, &gt, to, &clip)?;
    eprintln!(
        "wrote {} objects, {} boxes to {}",
        gt.objects.len(),
        gt.box_count(),
        wrote
    );
    Ok(ExitCode::SUCCESS)
}

/// Writes the output; returns what was written, for the summary.
fn write_output(
    args: &ConvertArgs,
    gt: &GroundTruth,
    to: Format,
    clip: &Clip,
) -> anyhow::Result<String> {
    let out = &args.output;
    Ok(match to {
        Format::MotSeq => {
            let info = seq_info(out, gt, clip)?;
            mot_seq::write(out, gt, &info)?;
            format!(
                "{} (gt/gt.txt, seqinfo.ini: {} frames, {}x{}, {} fps)",
                out.display(),
                info.length,
                info.width,
                info.height,
                info.frame_rate
            )
        }
        Format::MotResults => {
            let side = ground_truth::tracks::write(out, gt)?;
            format!("{} (classes in {})", out.display(), side.display())
        }
        Format::Coco => {
            // Image names: the clip folder's files, else the COCO input's, else the frames'.
            let names = match &clip.image_files {
                Some(f) => Some(f.clone()),
                None if ground_truth::detect_format(&args.input).ok() == Some(Format::Coco) => {
                    Some(ground_truth::coco::image_names(&args.input)?)
                }
                None => None,
            };
            let text = ground_truth::coco::to_string(gt, names.as_deref())?;
            trafficscope::files::write_atomic(out, text.as_bytes())?;
            out.display().to_string()
        }
        f => {
            ground_truth::write_ground_truth(out, gt, f)?;
            out.display().to_string()
        }
    })
}
