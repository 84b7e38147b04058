//! How long a seek to a random analysed frame takes to be ready for the screen, as in the app:
//! the viewer's frame server (frame-exact decoding, a cache with a memory budget that the
//! analysis fills with the frames it decodes anyway), plus the conversion to an RGB image.
//! Prints JSON.
//!
//!     cargo run --release --example seek_latency -- [SOURCE] [SEEKS] [CACHE_MIB]
use std::time::{Duration, Instant};
use trafficscope::analysis::{AnalysisHandle, AnalysisStore, Request};
use trafficscope::viewer::frames::FrameServer;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = match args.get(1) {
        Some(p) => std::path::PathBuf::from(p),
        None => trafficscope::video::sample::sample_clip_path()?,
    };
    let seeks: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(200);
    let budget_mib: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1024);
    let source = trafficscope::video::open(&path)?;
    let n = source.info().frame_count;
    let mut server = FrameServer::new(source, budget_mib << 20, || {});
    let request = Request::clip(path.clone()).filling(server.cache());
    let analysis = AnalysisHandle::start(request, trafficscope::Params::paper(), || {});
    let mut store = AnalysisStore::default();
    while !store.finished {
        for e in analysis.drain() {
            store.apply(e);
        }
        if let Some(e) = &store.error {
            anyhow::bail!("analysis failed: {e}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let cached_mib = server.cache_bytes() >> 20;
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let mut times = Vec::new();
    for _ in 0..seeks {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        let k = (rng % n as u64) as usize;
        let t = Instant::now();
        let img = server
            .get_blocking(k, Duration::from_secs(30))
            .ok_or_else(|| anyhow::anyhow!("frame {k} did not arrive"))?;
        let mut rgb = Vec::with_capacity(img.data.len());
        for px in img.data.chunks_exact(3) {
            rgb.extend_from_slice(&[px[2], px[1], px[0]]);
        }
        std::hint::black_box(&rgb);
        times.push(t.elapsed().as_secs_f64() * 1000.0);
    }
    times.sort_by(|a, b| a.total_cmp(b));
    let q = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
    println!(
        "{{\"source\": {:?}, \"frames\": {n}, \"budget_mib\": {budget_mib}, \"cached_mib\": {cached_mib}, \"seeks\": {seeks}, \"median_ms\": {:.2}, \"p90_ms\": {:.2}, \"max_ms\": {:.2}}}",
        path.display().to_string(),
        q(0.5),
        q(0.9),
        q(1.0)
    );
    Ok(())
}
