//! Criterion benchmarks of the app's interactive code paths, on an analysed clip:
//! `seek` — a random frame from the viewer's frame server, frame-exact, with the cache the
//! analysis filled (what a click on the timeline costs before drawing), and `preview` — one
//! frame's results after a parameter change (a detection parameter: exact, from the raw mask; a
//! background parameter: judged against the model after initialisation).
//!
//!     cargo bench --bench app_paths
//!
//! The clip is `vtest.avi` (768x576) from `../shared/data`, or the bundled highway clip when that
//! folder is absent. Under `cargo test` each runs once, on the bundled clip.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;
use trafficscope::analysis::{preview, AnalysisHandle, AnalysisStore, Request};
use trafficscope::viewer::frames::FrameServer;
use trafficscope::Params;

fn quick() -> bool {
    !std::env::args().any(|a| a == "--bench")
}

fn clip_path() -> std::path::PathBuf {
    let vtest =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/pets2009-s2l1/vtest.avi");
    if vtest.exists() && !quick() {
        vtest
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/highway.mp4")
    }
}

fn benches(c: &mut Criterion) {
    let path = clip_path();
    let source = trafficscope::video::open(&path).expect("the clip opens");
    let n = source.info().frame_count;
    let mut server = FrameServer::new(source, 1 << 30, || {});
    let mut store = AnalysisStore::default();
    AnalysisHandle::start(
        Request::clip(path.clone()).filling(server.cache()),
        Params::paper(),
        || {},
    )
    .wait_into(&mut store)
    .expect("the clip is analysed");
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();

    let mut g = c.benchmark_group("seek");
    let mut k = 0usize;
    g.bench_function(format!("random_frame/{name}"), |b| {
        b.iter(|| {
            k = (k * 7919 + 104_729) % n;
            let f = server
                .get_blocking(k, Duration::from_secs(30))
                .expect("frame arrives");
            black_box(f);
        })
    });
    g.finish();

    let k = n / 2;
    let frame = trafficscope::video::open(&path)
        .and_then(|mut s| s.read_frame(k))
        .expect("frame decodes");
    let mut g = c.benchmark_group("preview");
    for (label, p) in [
        (
            "detection_min_area",
            Params {
                min_area: 400,
                ..Params::paper()
            },
        ),
        (
            "background_c",
            Params {
                c: 3.0,
                ..Params::paper()
            },
        ),
    ] {
        g.bench_function(format!("{label}/{name}"), |b| {
            b.iter(|| {
                black_box(
                    preview(&store, k, Some(&frame), &p)
                        .expect("preview")
                        .expect("a preview"),
                )
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = app_paths;
    config = Criterion::default().sample_size(20).measurement_time(Duration::from_secs(3));
    targets = benches
}
criterion_main!(app_paths);
