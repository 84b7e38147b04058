//! The app's analysis over a long clip, as the viewer runs it: an [`AnalysisHandle`] feeding an
//! [`AnalysisStore`], draining every 50 ms. Prints the process's resident memory (VmRSS) and the
//! store's own bytes once a second, then the peak and final RSS. Used by scripts/long_run.sh.
//!
//!     cargo run --example long_analysis -- CLIP

use std::time::{Duration, Instant};
use trafficscope::analysis::{AnalysisHandle, AnalysisStore, Request};

fn rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

fn main() -> anyhow::Result<()> {
    let path = std::env::args()
        .nth(1)
        .ok_or_else(|| anyhow::anyhow!("usage: long_analysis CLIP"))?;
    let start = Instant::now();
    let handle = AnalysisHandle::start(Request::clip(path), trafficscope::Params::paper(), || {});
    let mut store = AnalysisStore::default();
    let mut last_print = Instant::now();
    let mut peak = 0;
    println!("seconds,frames,rss_kib,store_kib");
    loop {
        for e in handle.drain() {
            store.apply(e);
        }
        let rss = rss_kib();
        peak = peak.max(rss);
        if last_print.elapsed() >= Duration::from_secs(1) {
            last_print = Instant::now();
            println!(
                "{:.0},{},{},{}",
                start.elapsed().as_secs_f64(),
                store.frames_done(),
                rss,
                store.heap_bytes() / 1024
            );
        }
        if let Some(e) = &store.error {
            anyhow::bail!("analysis failed: {e}");
        }
        if store.finished {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    handle.join();
    println!(
        "done: {} frames in {:.0} s; peak RSS {} KiB, final RSS {} KiB, store {} KiB; warnings: {:?}",
        store.frames_done(),
        start.elapsed().as_secs_f64(),
        peak,
        rss_kib(),
        store.heap_bytes() / 1024,
        store.warnings
    );
    Ok(())
}
