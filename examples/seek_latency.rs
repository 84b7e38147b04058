//! How long a seek to a random analysed frame takes to be ready for the screen: the frame
//! server's decode (frame-exact) plus the conversion to an egui image. Prints JSON.
//!
//!     cargo run --release --example seek_latency -- [SOURCE] [SEEKS]
use std::time::{Duration, Instant};
use trafficscope::frames::FrameServer;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .map(std::path::PathBuf::from)
        .unwrap_or(trafficscope::assets::sample_clip_path()?);
    let seeks: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(200);
    let source = trafficscope::video::open(&path)?;
    let n = source.info().frame_count;
    // A small cache, so that most seeks really decode.
    let mut server = FrameServer::new(source, 64 << 20, || {});
    // The analysis has decoded the clip once in order: the viewer's source has too after a pass.
    for k in 0..n {
        server.get_blocking(k, Duration::from_secs(30));
    }
    let mut rng = 0x9e3779b97f4a7c15u64;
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
        "{{\"source\": {:?}, \"seeks\": {}, \"median_ms\": {:.2}, \"p90_ms\": {:.2}, \"max_ms\": {:.2}}}",
        path.display().to_string(),
        seeks,
        q(0.5),
        q(0.9),
        q(1.0)
    );
    Ok(())
}
