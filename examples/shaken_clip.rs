//! Writes the realistic shaken clip of the tests (`trafficscope::video::shaken`) as a CDnet-style
//! folder, for the app and the command line:
//!
//!     cargo run --release --example shaken_clip -- ../shared/data/cdnet-highway OUT [SEED] [--still] [--no-blur]
//!
//! OUT gets `input/in000001.jpg …` (the JPEG bytes of the shaken frames themselves, not
//! re-encoded), `groundtruth/gt000001.png …` and `ROI.bmp` (the part inside the ROI in every frame),
//! `temporalROI.txt` copied, and `motion_truth.csv` (frame, the true 2×3 motion from the still
//! camera's crop to the frame). `--still` writes the same camera held still (crop, flicker and
//! JPEG only). Then, for example:
//!
//!     trafficscope track OUT/input --out o --masks --params P   (P: {"init_frames": 20, "stabilize": "affine"})
//!     trafficscope eval-masks --gt OUT/groundtruth --pred o/masks

use anyhow::{bail, Context, Result};
use opencv::core::Vector;
use opencv::imgcodecs;
use opencv::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use trafficscope::video::shaken::{ShakeSpec, ShakenSource};
use trafficscope::video::{self, FrameSource};

fn grey(path: &Path) -> Result<(Vec<u8>, usize)> {
    let p = path.to_str().context("path is not UTF-8")?;
    let m = imgcodecs::imread(p, imgcodecs::IMREAD_GRAYSCALE)?;
    if m.empty() {
        bail!("cannot read {}", path.display());
    }
    Ok((m.data_bytes()?.to_vec(), m.cols() as usize))
}

fn write_grey(path: &Path, data: &[u8], w: usize, h: usize) -> Result<()> {
    let m = opencv::core::Mat::new_rows_cols_with_data(h as i32, w as i32, data)?;
    let p = path.to_str().context("path is not UTF-8")?;
    if !imgcodecs::imwrite(p, &m, &Vector::new())? {
        bail!("cannot write {}", path.display());
    }
    Ok(())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let still = args.iter().any(|a| a == "--still");
    let pos: Vec<&String> = args.iter().filter(|a| !a.starts_with("--")).collect();
    if pos.len() < 2 {
        bail!("usage: shaken_clip CDNET_DIR OUT [SEED] [--still]");
    }
    let data = PathBuf::from(pos[0]);
    let out = PathBuf::from(pos[1]);
    let seed: u64 = match pos.get(2) {
        Some(s) => s.parse().context("SEED must be a whole number")?,
        None => 15,
    };
    let mut spec = ShakeSpec::realistic(seed);
    if still {
        spec = spec.still();
    }
    if args.iter().any(|a| a == "--no-blur") {
        spec.exposure = 0.0;
    }
    let source = ShakenSource::new(video::open(&data.join("input"))?, spec)?;
    let (w, h) = (source.info().width, source.info().height);
    for d in ["input", "groundtruth"] {
        std::fs::create_dir_all(out.join(d))?;
    }
    // One ROI for the clip: the part of the road inside the ROI in every frame.
    let (roi, _) = grey(&data.join("ROI.bmp"))?;
    let mut roi_all = vec![255u8; w * h];
    if let Ok(t) = std::fs::read_to_string(data.join("temporalROI.txt")) {
        std::fs::write(out.join("temporalROI.txt"), t)?;
    }
    let mut truth = String::from("frame,a,b,tx,c,d,ty\n");
    let n = source.info().frame_count;
    let mut inner = video::open(&data.join("input"))?;
    for k in 0..n {
        let Some(frame) = inner.next_frame()? else {
            break;
        };
        let (img, jpeg) = source.shake(k, &frame)?;
        let name = out.join(format!("input/in{:06}.jpg", k + 1));
        match jpeg {
            Some(bytes) => std::fs::write(&name, bytes)?,
            None => {
                let m = img.as_mat()?;
                imgcodecs::imwrite(name.to_str().context("UTF-8")?, &m, &Vector::new())?;
            }
        }
        let gt_path = data.join(format!("groundtruth/gt{:06}.png", k + 1));
        if gt_path.exists() {
            let (gt, _) = grey(&gt_path)?;
            let warped = source.warp_labels(k, &gt)?;
            write_grey(
                &out.join(format!("groundtruth/gt{:06}.png", k + 1)),
                &warped,
                w,
                h,
            )?;
        }
        for (r, v) in roi_all.iter_mut().zip(source.warp_labels(k, &roi)?) {
            *r = (*r).min(v);
        }
        let [a, b, tx, c, d, ty] = source.truth(k).m;
        writeln!(
            truth,
            "{},{a:.6},{b:.6},{tx:.4},{c:.6},{d:.6},{ty:.4}",
            k + 1
        )?;
    }
    std::fs::write(out.join("motion_truth.csv"), truth)?;
    write_grey(&out.join("ROI.bmp"), &roi_all, w, h)?;
    eprintln!("wrote {n} frames of {w}x{h} into {}", out.display());
    Ok(())
}
