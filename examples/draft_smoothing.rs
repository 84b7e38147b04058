//! How close drafts come to a labeller's boxes, raw and smoothed: the share of the truth boxes
//! matched by a draft box (per frame, the optimal assignment at IoU ≥ 0.5) whose IoU reaches
//! 0.8, the tolerance of `labelling_effort` — a draft box that needs no correction.
//!
//! The drafts are the pipeline's tracks as `Shift+R` promotes them (detected boxes, groups left
//! out), with the app's default parameters (or PRESET=NAME), raw
//! (`labelling::track_candidates`) and smoothed (`labelling::smoothed_track_candidates`, the
//! default [`SmoothParams`] and, with GRID=1, other settings beside it).
//!
//! ```text
//! cargo run --release --example draft_smoothing -- VIDEO GROUND_TRUTH FIRST LAST
//! cargo run --release --example draft_smoothing -- ../shared/data/pets2009-s2l1/vtest.avi \
//!     ../shared/data/pets2009-s2l1/gt.txt 1 400
//! CLASS=any cargo run --release --example draft_smoothing -- assets/highway.mp4 \
//!     ground_truth/highway.json 1 100000
//! ```

use std::collections::BTreeMap;
use std::path::PathBuf;
use trafficscope::analysis::smooth::{Centre, SmoothParams};
use trafficscope::analysis::{AnalysisHandle, AnalysisStore, Request};
use trafficscope::geometry::BBox;
use trafficscope::ground_truth::{self, FrameRange};
use trafficscope::labelling::{self, Candidate};

/// (matched boxes, share of them at IoU ≥ 0.8, mean IoU of the matched).
fn score(truth: &BTreeMap<usize, Vec<BBox>>, drafts: &[Candidate]) -> (usize, f64, f64) {
    let mut by_frame: BTreeMap<usize, Vec<BBox>> = BTreeMap::new();
    for c in drafts {
        for (f, b) in &c.boxes {
            by_frame.entry(*f).or_default().push(*b);
        }
    }
    let (mut matched, mut good, mut sum) = (0usize, 0usize, 0.0);
    for (f, t) in truth {
        let Some(d) = by_frame.get(f) else { continue };
        let pairs = trafficscope::eval::assign::max_score_assignment(t.len(), d.len(), |i, j| {
            t[i].iou(&d[j])
        });
        for (i, j) in pairs {
            let iou = t[i].iou(&d[j]);
            if iou >= 0.5 {
                matched += 1;
                sum += iou;
                good += usize::from(iou >= 0.8);
            }
        }
    }
    let m = matched.max(1) as f64;
    (matched, good as f64 / m, sum / m)
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: &str| args.get(i).cloned().unwrap_or(default.to_string());
    let video = PathBuf::from(arg(0, "../shared/data/pets2009-s2l1/vtest.avi"));
    let gt_path = PathBuf::from(arg(1, "../shared/data/pets2009-s2l1/gt.txt"));
    let w = FrameRange::new(arg(2, "1").parse()?, arg(3, "400").parse()?)?;
    // CLASS=any: every truth box (the bundled highway's cars), else the pedestrians.
    let any = std::env::var("CLASS").is_ok_and(|c| c == "any");
    let opts = ground_truth::ReadOptions {
        class: (!any).then_some(trafficscope::class::Class::Pedestrian),
        ..Default::default()
    };
    let gt = ground_truth::read_ground_truth(&gt_path, &opts)?;
    let mut truth: BTreeMap<usize, Vec<BBox>> = BTreeMap::new();
    for o in &gt.objects {
        for b in &o.boxes {
            if w.contains(b.frame) && !o.is_ignore(b) {
                truth.entry(b.frame).or_default().push(b.bbox);
            }
        }
    }
    let preset = std::env::var("PRESET").unwrap_or_else(|_| "default".into());
    let params = trafficscope::Params::preset(&preset)?;
    let h = AnalysisHandle::start(Request::clip(video.clone()), params, || {});
    let mut store = AnalysisStore::default();
    h.wait_into(&mut store)
        .map_err(|e| anyhow::anyhow!("analysis failed: {e}"))?;
    let n: usize = truth.values().map(Vec::len).sum();
    println!(
        "frames {w} of {} ({preset} preset): {n} truth boxes",
        video.display()
    );
    println!("| drafts | matched (IoU ≥ 0.5) | of them IoU ≥ 0.8 | mean IoU |");
    println!("|---|---:|---:|---:|");
    let row = |name: &str, d: &[Candidate]| {
        let (m, share, mean) = score(&truth, d);
        println!("| {name} | {m} | {:.1} % | {mean:.3} |", 100.0 * share);
    };
    row("raw", &labelling::track_candidates(&store, w));
    let base = SmoothParams::default();
    row(
        &format!("smoothed ({base:?})"),
        &labelling::smoothed_track_candidates(&store, w, &base),
    );
    if let Ok(path) = std::env::var("DUMP") {
        dump(&store, &truth, &path)?;
    }
    if std::env::var("GRID").is_ok() {
        for size_window in [5, 10, 20] {
            for centre_window in [2, 3, 5, 8] {
                for aspect_quantile in [0.25, 0.35, 0.5] {
                    for centre in [Centre::BoxMiddle, Centre::Centroid, Centre::UpperMedian] {
                        let p = SmoothParams {
                            size_window,
                            centre_window,
                            aspect_quantile,
                            centre,
                        };
                        row(
                            &format!("{p:?}"),
                            &labelling::smoothed_track_candidates(&store, w, &p),
                        );
                    }
                }
            }
        }
    }
    Ok(())
}

/// DUMP=PATH: every track's raw boxes (all frames) with the final mask's pixels in the box
/// widened by half its width on each side and a tenth of its height above and below, and the
/// truth boxes, as lines of text (for prototyping a smoothing outside Rust):
/// `T frame x y w h` (truth), `B id frame x y w h px py pw ph ROWS` (ROWS: the patch's rows of
/// 0/1 joined by `/`).
fn dump(
    store: &AnalysisStore,
    truth: &BTreeMap<usize, Vec<BBox>>,
    path: &str,
) -> anyhow::Result<()> {
    use std::fmt::Write as _;
    let mut out = String::new();
    for (f, bs) in truth {
        for b in bs {
            writeln!(out, "T {f} {} {} {} {}", b.x, b.y, b.w, b.h)?;
        }
    }
    let all = FrameRange {
        first: 1,
        last: usize::MAX,
    };
    let cands = labelling::track_candidates(store, all);
    let mut masks: BTreeMap<usize, trafficscope::image::Mask> = BTreeMap::new();
    for c in &cands {
        for (f, b) in &c.boxes {
            let m = masks
                .entry(*f)
                .or_insert_with(|| store.records[*f - 1].mask.decode());
            let x0 = (b.x - 0.5 * b.w).floor().max(0.0) as usize;
            let x1 = ((b.x + 1.5 * b.w).ceil() as usize).min(m.width);
            let y0 = (b.y - 0.1 * b.h).floor().max(0.0) as usize;
            let y1 = ((b.y + 1.1 * b.h).ceil() as usize).min(m.height);
            write!(
                out,
                "B {} {f} {} {} {} {} {x0} {y0} {} {} ",
                c.source_id,
                b.x,
                b.y,
                b.w,
                b.h,
                x1 - x0,
                y1 - y0
            )?;
            for y in y0..y1 {
                if y > y0 {
                    out.push('/');
                }
                for x in x0..x1 {
                    out.push(if m.data[y * m.width + x] != 0 {
                        '1'
                    } else {
                        '0'
                    });
                }
            }
            out.push('\n');
        }
    }
    std::fs::write(path, out)?;
    Ok(())
}
