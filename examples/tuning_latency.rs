//! Live tuning on a clip: how long a parameter preview of one frame takes, and how long the
//! whole-clip re-run of each kind takes (full, detection, tracking, recognition). Prints JSON.
//!
//!     cargo run --release --example tuning_latency -- [SOURCE] [FRAME]
use std::time::Instant;
use trafficscope::analysis::{preview, AnalysisHandle, AnalysisStore, Request};
use trafficscope::Params;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = match args.get(1) {
        Some(p) => std::path::PathBuf::from(p),
        None => trafficscope::video::sample::sample_clip_path()?,
    };
    let frame_no: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(400);
    let base = Params::paper();
    let t = Instant::now();
    let mut store = AnalysisStore::default();
    AnalysisHandle::start(Request::clip(path.clone()), base.clone(), || {})
        .wait_into(&mut store)?;
    let full_s = t.elapsed().as_secs_f64();
    let info = store.info.clone().unwrap();
    let frame = trafficscope::video::open(&path)?.read_frame(frame_no - 1)?;
    let k = frame_no - 1;
    let mut previews = Vec::new();
    for (name, p) in [
        (
            "detection (min_area 400)",
            Params {
                min_area: 400,
                ..base.clone()
            },
        ),
        (
            "detection (close_radius 3)",
            Params {
                close_radius: 3,
                ..base.clone()
            },
        ),
        (
            "background (c 3.0)",
            Params {
                c: 3.0,
                ..base.clone()
            },
        ),
        (
            "background (min_std 14)",
            Params {
                min_std: 14.0,
                ..base.clone()
            },
        ),
        (
            "tracking (search_window 15)",
            Params {
                search_window: 15.0,
                ..base.clone()
            },
        ),
    ] {
        // Median of 9 runs.
        let mut ms: Vec<f64> = (0..9)
            .map(|_| {
                let t = Instant::now();
                let pv = preview(&store, k, Some(&frame), &p).unwrap().unwrap();
                std::hint::black_box(pv);
                t.elapsed().as_secs_f64() * 1000.0
            })
            .collect();
        ms.sort_by(|a, b| a.total_cmp(b));
        previews.push(format!(
            "{{\"change\": {name:?}, \"median_ms\": {:.2}}}",
            ms[4]
        ));
    }
    let time = |f: &mut dyn FnMut() -> anyhow::Result<()>| -> anyhow::Result<f64> {
        let t = Instant::now();
        f()?;
        Ok(t.elapsed().as_secs_f64())
    };
    let det = time(&mut || {
        let mut s = store.clone();
        AnalysisHandle::start(
            Request::masks(info.clone(), store.raw_masks().unwrap()),
            Params {
                min_area: 400,
                ..base.clone()
            },
            || {},
        )
        .wait_into(&mut s)?;
        Ok(())
    })?;
    let trk = time(&mut || {
        let mut s = store.clone();
        AnalysisHandle::start(
            Request::detections(info.clone(), store.detections()),
            Params {
                search_window: 15.0,
                ..base.clone()
            },
            || {},
        )
        .wait_into(&mut s)?;
        Ok(())
    })?;
    let rec = time(&mut || {
        let mut s = store.clone();
        s.reclassify(&Params {
            car_max_ratio: 1.4,
            ..base.clone()
        });
        Ok(())
    })?;
    println!(
        "{{\"source\": {:?}, \"frames\": {}, \"frame\": {frame_no}, \"previews\": [{}], \"rerun_seconds\": {{\"full\": {full_s:.3}, \"detection\": {det:.3}, \"tracking\": {trk:.3}, \"recognition\": {rec:.4}}}, \"store_mib\": {:.1}}}",
        path.display().to_string(),
        store.records.len(),
        previews.join(", "),
        store.heap_bytes() as f64 / (1 << 20) as f64
    );
    Ok(())
}
