//! Criterion benchmarks of each stage of the pipeline on real frames: `vtest.avi` (768x576,
//! PETS 2009) and the CDnet highway frames (320x240) from `../shared/data`, or, where that folder
//! is absent (a user's clone), the synthetic scene of `trafficscope::video::synth` at both sizes.
//!
//!     cargo bench --bench stages                 # everything
//!     cargo bench --bench stages -- background   # one group
//!
//! Groups: `decode` (sequential frames and frame-exact random access of a video file),
//! `background` (`init_median` over the first `init_frames` frames, `apply` per frame, with the
//! portable kernel beside the vector one), `morphology` (closing + opening, ours beside OpenCV's
//! `morphologyEx`), `components` (labelling + area filter, ours beside OpenCV's
//! `connectedComponentsWithStats`), `detect` (morphology + components as the pipeline runs them),
//! `tracking` (one tracker step per frame over the clip's detections) and `recognition`
//! (the aspect-ratio rule on every detection). Under `cargo test` each runs once, on fewer frames.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use trafficscope::image::{ColorImage, Mask};
use trafficscope::params::Resolved;
use trafficscope::pipeline::{
    self, background::BackgroundModel, blobs, classify::classify, morphology, Blob, Tracker,
};
use trafficscope::video::synth::{SceneSpec, SynthObject};
use trafficscope::video::{self, FrameSource};
use trafficscope::Params;

/// A clip's frames, decoded once, and what each stage produces from them.
struct Clip {
    name: String,
    /// The video file, for the decoding benchmarks (None for folders and synthetic scenes).
    video: Option<PathBuf>,
    /// At the clip's frame size, as the pipeline uses them.
    params: Resolved,
    init: Vec<ColorImage>,
    frames: Vec<ColorImage>,
    model: BackgroundModel,
    raw: Vec<Mask>,
    cleaned: Vec<Mask>,
    detections: Vec<Vec<Blob>>,
}

fn shared_data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data")
}

/// Under `cargo test` (no `--bench` argument) every benchmark runs once: keep the data small.
fn quick() -> bool {
    !std::env::args().any(|a| a == "--bench")
}

fn load(name: &str, source: &mut dyn FrameSource, video: Option<PathBuf>) -> Clip {
    let mut params = Params::paper();
    let extra = if quick() {
        params.init_frames = 10;
        5
    } else {
        200
    };
    let n_init = params.init_frames as usize;
    let mut all = Vec::new();
    while all.len() < n_init + extra {
        match source.next_frame().expect("decoding") {
            Some(f) => all.push(f),
            None => break,
        }
    }
    assert!(all.len() > n_init, "{name}: too few frames");
    let frames = all.split_off(n_init);
    let init = all;
    let params = params.at_frame_size(init[0].width, init[0].height);
    let model = BackgroundModel::from_frames(&init, &params).unwrap();
    // Masks and detections from a model that has seen the frames in order, as in a run.
    let mut m = model.clone();
    let raw: Vec<Mask> = frames
        .iter()
        .map(|f| m.apply(f, &params).unwrap())
        .collect();
    let cleaned: Vec<Mask> = raw
        .iter()
        .map(|r| morphology::close_open(r, params.close_radius, params.open_radius).unwrap())
        .collect();
    let detections = cleaned
        .iter()
        .map(|c| blobs::components(c, params.min_area).unwrap().1)
        .collect();
    Clip {
        name: name.into(),
        video,
        params,
        init,
        frames,
        model,
        raw,
        cleaned,
        detections,
    }
}

/// A synthetic stand-in of the given size: textured background, a dozen moving rectangles.
fn synthetic(width: usize, height: usize) -> SceneSpec {
    let objects = (0..12)
        .map(|i| {
            let f = i as f64;
            SynthObject {
                x: (f * 53.0) % (width as f64 - 60.0),
                y: (f * 37.0) % (height as f64 - 60.0),
                w: 16.0 + (i % 4) as f64 * 10.0,
                h: 30.0 - (i % 3) as f64 * 7.0,
                vx: 1.0 + (i % 3) as f64,
                vy: 0.5 - (i % 2) as f64,
                start_frame: (i * 7) % 90,
                end_frame: 100_000,
                color: [
                    (40 + i * 17) as u8,
                    (200 - i * 11) as u8,
                    (90 + i * 13) as u8,
                ],
            }
        })
        .collect();
    SceneSpec {
        width,
        height,
        frames: 100_000,
        objects,
        noise: 3,
        seed: 11,
        jerk: None,
    }
}

fn clips() -> Vec<Clip> {
    let data = shared_data();
    let vtest = data.join("pets2009-s2l1/vtest.avi");
    let highway = data.join("cdnet-highway/input");
    let mut out = Vec::new();
    if vtest.exists() && highway.exists() {
        let mut s = video::open(&vtest).expect("vtest.avi opens");
        out.push(load("vtest_768x576", s.as_mut(), Some(vtest)));
        let mut s = video::open(&highway).expect("highway opens");
        out.push(load("highway_320x240", s.as_mut(), None));
    } else {
        eprintln!(
            "{} is absent: benchmarking synthetic scenes instead",
            data.display()
        );
        out.push(load(
            "synthetic_768x576",
            &mut synthetic(768, 576).source(),
            None,
        ));
        out.push(load(
            "synthetic_320x240",
            &mut synthetic(320, 240).source(),
            None,
        ));
    }
    out
}

fn bench_all(c: &mut Criterion) {
    for clip in clips() {
        bench_clip(c, &clip);
    }
}

fn bench_clip(c: &mut Criterion, clip: &Clip) {
    let p = &clip.params;
    let n = clip.frames.len();
    let name = &clip.name;

    if let Some(path) = &clip.video {
        let mut g = c.benchmark_group(format!("decode/{name}"));
        g.sample_size(10);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function("next_frame", |b| {
            b.iter(|| {
                let mut s = video::VideoFileSource::open(path).unwrap();
                for _ in 0..n {
                    black_box(s.next_frame().unwrap());
                }
            })
        });
        // Frame-exact random access after the clip has been indexed (as the app seeks).
        let mut s = video::VideoFileSource::open(path).unwrap();
        let total = s.info().frame_count;
        while s.next_frame().unwrap().is_some() {}
        let mut k = 12345usize;
        g.throughput(Throughput::Elements(1));
        g.bench_function("read_frame_random", |b| {
            b.iter(|| {
                k = (k * 1_103_515_245 + 12_345) % (1 << 31);
                black_box(s.read_frame(k % total).unwrap())
            })
        });
        g.finish();
    }

    let mut g = c.benchmark_group(format!("background/{name}"));
    g.sample_size(10);
    g.throughput(Throughput::Elements(1));
    g.bench_function("init_median", |b| {
        b.iter(|| BackgroundModel::from_frames(black_box(&clip.init), p).unwrap())
    });
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("apply", |b| {
        b.iter_batched_ref(
            || clip.model.clone(),
            |m| {
                for f in &clip.frames {
                    black_box(m.apply(f, p).unwrap());
                }
            },
            BatchSize::LargeInput,
        )
    });
    g.bench_function("apply_portable_one_thread", |b| {
        b.iter_batched_ref(
            || clip.model.clone(),
            |m| {
                for f in &clip.frames {
                    black_box(m.apply_portable(f, p).unwrap());
                }
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();

    let mut g = c.benchmark_group(format!("morphology/{name}"));
    g.throughput(Throughput::Elements(n as u64));
    let mut scratch = morphology::MorphScratch::default();
    g.bench_function("close_open", |b| {
        b.iter(|| {
            for r in &clip.raw {
                black_box(
                    morphology::close_open_with(r, p.close_radius, p.open_radius, &mut scratch)
                        .unwrap(),
                );
            }
        })
    });
    g.bench_function("close_open_opencv", |b| {
        b.iter(|| {
            for r in &clip.raw {
                black_box(morphology::close_open_opencv(r, p.close_radius, p.open_radius).unwrap());
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group(format!("components/{name}"));
    g.throughput(Throughput::Elements(n as u64));
    let mut scratch = blobs::ComponentScratch::default();
    g.bench_function("components", |b| {
        b.iter(|| {
            for m in &clip.cleaned {
                black_box(blobs::components_with(m, p.min_area, &mut scratch).unwrap());
            }
        })
    });
    g.bench_function("components_opencv", |b| {
        b.iter(|| {
            for m in &clip.cleaned {
                black_box(blobs::components_opencv(m, p.min_area).unwrap());
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group(format!("detect/{name}"));
    g.throughput(Throughput::Elements(n as u64));
    let mut scratch = pipeline::DetectScratch::default();
    g.bench_function("detect", |b| {
        b.iter(|| {
            for r in &clip.raw {
                black_box(pipeline::detect_with(r, p, &mut scratch).unwrap());
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group(format!("tracking/{name}"));
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("step", |b| {
        b.iter_batched_ref(
            || Tracker::new(p),
            |t| {
                for (k, d) in clip.detections.iter().enumerate() {
                    black_box(t.step(k, d));
                }
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();

    let mut g = c.benchmark_group(format!("recognition/{name}"));
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("classify", |b| {
        b.iter(|| {
            for d in clip.detections.iter().flatten() {
                black_box(classify(&d.bbox, p));
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench_all);
criterion_main!(benches);
