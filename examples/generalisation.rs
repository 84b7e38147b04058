//! The generalisation suite: every scene variant ([`trafficscope::video::variant`]) of every
//! real clip of `../shared/data`, tracked with presets, scored against the variant's exact
//! ground truth:
//!
//!     cargo run --release --example generalisation -- [--data DIR] [--presets default,paper]
//!         [--variants NAME,…] [--clips pets,highway,ngsim] [--json OUT.json] [--write-variants DIR]
//!         [--set KEY=VALUE,…] [--extra STEP:SCALE:GAIN:OFFSET:JPEG,…]
//!
//! Clips and scores: PETS S2L1 (`vtest.avi`, `gt.txt` frames 1–400: MOTA, IDF1, detection F1),
//! the CDnet highway (`input/`, boxes of the `groundtruth/` masks over `temporalROI.txt`:
//! MOTA, F1), NGSIM US-101 (`images/test`, COCO boxes without identities, frames 21–177:
//! F1). A variant at a lower frame rate keeps every n-th frame, the windows follow.
//!
//! `--write-variants DIR` also writes each variant as `DIR/CLIP-VARIANT/%06d.png` with its
//! ground truth (`gt.json`, the project's JSON) for the Python peers
//! (`scripts/generalisation_peers.sh`).

use anyhow::{bail, Context, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use trafficscope::class::Class;
use trafficscope::eval::{self, EvalOptions};
use trafficscope::ground_truth::{self, FrameRange, GroundTruth, ReadOptions};
use trafficscope::video::variant::{Variant, VariantSource};
use trafficscope::video::{self, FrameSource};
use trafficscope::Params;

struct Clip {
    name: &'static str,
    source: PathBuf,
    gt: GroundTruth,
    window: FrameRange,
}

fn clips(data: &Path, wanted: &[String]) -> Result<Vec<Clip>> {
    let mut out = Vec::new();
    let want = |n: &str| wanted.is_empty() || wanted.iter().any(|w| w == n);
    if want("pets") {
        let d = data.join("pets2009-s2l1");
        out.push(Clip {
            name: "pets",
            source: d.join("vtest.avi"),
            gt: ground_truth::read_ground_truth(
                &d.join("gt.txt"),
                &ReadOptions {
                    class: Some(Class::Pedestrian),
                    ..Default::default()
                },
            )?,
            window: FrameRange::new(1, 400)?,
        });
    }
    if want("highway") {
        let d = data.join("cdnet-highway");
        let gt = ground_truth::read_ground_truth(
            &d.join("groundtruth"),
            &ReadOptions {
                class: Some(Class::Car),
                ..Default::default()
            },
        )?;
        out.push(Clip {
            name: "highway",
            source: d.join("input"),
            window: gt
                .default_window()
                .context("highway ground truth has no frames")?,
            gt,
        });
    }
    if want("ngsim") {
        let d = data.join("ngsim-us101-seq1");
        out.push(Clip {
            name: "ngsim",
            source: d.join("images/test"),
            gt: ground_truth::read_ground_truth(
                &d.join("annotations/GT.json"),
                &ReadOptions::default(),
            )?,
            window: FrameRange::new(21, 177)?,
        });
    }
    Ok(out)
}

/// The variant's window: the frames kept of the clip's window.
fn window_of(v: &Variant, w: FrameRange) -> Result<FrameRange> {
    v.window(w).with_context(|| {
        format!(
            "variant {} keeps no frame of {}..{}",
            v.name, w.first, w.last
        )
    })
}

/// Tracks `source` with `params`; the final tracks as predictions, and the run's notes.
fn track(
    source: Box<dyn FrameSource>,
    params: &Params,
) -> Result<(ground_truth::Predictions, String)> {
    let (preds, summary) = trafficscope::analysis::run::run_to_predictions(source, params)?;
    let mut notes = Vec::new();
    if let Some(s) = &summary.shake {
        notes.push(format!("shake {:.2} px → {}", s.shake_px, s.stabilize));
    }
    for c in summary.scene.iter().flat_map(|a| &a.changes) {
        notes.push(format!("{} {}→{}", c.key, c.from, c.to));
    }
    Ok((preds, notes.join("; ")))
}

fn write_variant(dir: &Path, clip: &Clip, v: &Variant) -> Result<()> {
    use opencv::core::Vector;
    use opencv::imgcodecs;
    let out = dir.join(format!("{}-{}", clip.name, v.name));
    std::fs::create_dir_all(&out)?;
    let mut src = VariantSource::new(video::open(&clip.source)?, v.clone())?;
    let mut k = 0;
    while let Some(f) = src.next_frame()? {
        k += 1;
        let p = out.join(format!("{k:06}.png"));
        let ok = imgcodecs::imwrite(
            p.to_str().context("path is not UTF-8")?,
            &f.as_mat()?,
            &Vector::new(),
        )?;
        if !ok {
            bail!("cannot write {}", p.display());
        }
    }
    let mut gt = v.ground_truth(&clip.gt, &format!("{}-{}", clip.name, v.name));
    // The folder's own identity (file name, frame count, size) so `eval --clip` accepts it.
    gt.clip = Some(ground_truth::ClipInfo::of_source(&out)?);
    ground_truth::json::write(&out.with_extension("json"), &gt)?;
    let w = window_of(v, clip.window)?;
    std::fs::write(
        out.with_extension("window"),
        format!("{}..{}\n", w.first, w.last),
    )?;
    Ok(())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let opt = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1).cloned())
    };
    let list = |name: &str| -> Vec<String> {
        opt(name)
            .map(|s| s.split(',').map(str::to_string).collect())
            .unwrap_or_default()
    };
    let data = PathBuf::from(
        opt("--data")
            .unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data").to_string()),
    );
    let mut presets = list("--presets");
    if presets.is_empty() {
        presets = vec!["default".into(), "paper".into()];
    }
    let wanted_variants = list("--variants");
    let mut variants: Vec<Variant> = Variant::suite()
        .into_iter()
        .filter(|v| wanted_variants.is_empty() || wanted_variants.contains(&v.name))
        .collect();
    // `--extra STEP:SCALE:GAIN:OFFSET:JPEG,…` (JPEG 0 = none): variants beyond the suite's.
    for spec in list("--extra") {
        let f: Vec<&str> = spec.split(':').collect();
        anyhow::ensure!(
            f.len() == 5,
            "--extra takes STEP:SCALE:GAIN:OFFSET:JPEG, not {spec}"
        );
        let q: i32 = f[4].parse()?;
        let v = Variant {
            name: spec.clone(),
            step: f[0].parse()?,
            scale: f[1].parse()?,
            gain: f[2].parse()?,
            offset: f[3].parse()?,
            jpeg_quality: (q > 0).then_some(q),
        };
        v.check()?;
        variants.push(v);
    }
    let clips = clips(&data, &list("--clips"))?;
    // `--set key=value,…`: numeric parameters over every preset (trying a change).
    let mut sets: Vec<(String, f64)> = Vec::new();
    for kv in list("--set") {
        let (k, v) = kv.split_once('=').context("--set takes key=value")?;
        sets.push((k.to_string(), v.parse().context("--set: a number")?));
    }
    let write_dir = opt("--write-variants").map(PathBuf::from);
    let mut table: BTreeMap<String, serde_json::Value> = BTreeMap::new();
    println!("| clip | variant | preset | MOTA | IDF1 | F1 | precision | recall | notes |");
    println!("|---|---|---|---:|---:|---:|---:|---:|---|");
    for clip in &clips {
        for v in &variants {
            if let Some(dir) = &write_dir {
                write_variant(dir, clip, v)?;
            }
            let gt = v.ground_truth(&clip.gt, clip.name);
            let window = window_of(v, clip.window)?;
            for preset in &presets {
                let mut params = Params::preset(preset)?;
                for (k, v) in &sets {
                    params.set(k, *v)?;
                }
                let source = VariantSource::new(video::open(&clip.source)?, v.clone())?;
                let (preds, notes) = track(Box::new(source), &params)
                    .with_context(|| format!("{} {} {preset}", clip.name, v.name))?;
                let r = eval::evaluate(
                    &gt,
                    &preds,
                    &EvalOptions {
                        window: Some(window),
                        ..Default::default()
                    },
                )?;
                let d = r.detection;
                println!(
                    "| {} | {} | {preset} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {notes} |",
                    clip.name, v.name, r.clear.mota, r.clear.idf1, d.f1, d.precision, d.recall
                );
                table.insert(
                    format!("{}/{}/{preset}", clip.name, v.name),
                    serde_json::json!({
                        "mota": r.clear.mota,
                        "idf1": r.clear.idf1,
                        "f1": d.f1,
                        "precision": d.precision,
                        "recall": d.recall,
                        "notes": notes,
                    }),
                );
            }
        }
    }
    if let Some(p) = opt("--json") {
        std::fs::write(&p, serde_json::to_string_pretty(&table)?)
            .with_context(|| format!("writing {p}"))?;
    }
    Ok(())
}
