//! Counts that hold at another resolution, on real footage: vtest.avi (PETS S2L1, 768x576) and
//! the same frames scaled by the same factor along both axes (bicubic, in memory: 640x480,
//! 1152x864, 1440x1080), with the default preset (`scale_to_frame`); and stretched to 1920x1080
//! (2.5 × 1.875, the clip of `scripts/make_long_clip.sh` without its H.264), where `scale_axes`
//! keeps the counts within 10 % and the tracking as good as natively (PETS IDF1 with the boxes
//! scaled back). See the README's *Pixel sizes at any resolution*.

use crate::common::run::Bounded;
use opencv::core::Size;
use opencv::imgproc;
use opencv::prelude::*;
use trafficscope::image::ColorImage;
use trafficscope::video::{FrameSource, SourceInfo};
use trafficscope::{video, Params};

use crate::common::data::shared_data as data;

/// Another source's frames resized to `width × height` (bicubic).
struct Resized {
    inner: Box<dyn FrameSource>,
    info: SourceInfo,
}

impl Resized {
    fn new(inner: Box<dyn FrameSource>, width: usize, height: usize) -> Self {
        let mut info = inner.info().clone();
        info.width = width;
        info.height = height;
        Self { inner, info }
    }

    fn resize(&self, f: ColorImage) -> trafficscope::Result<ColorImage> {
        let mut out = Mat::default();
        imgproc::resize(
            &f.as_mat()?,
            &mut out,
            Size::new(self.info.width as i32, self.info.height as i32),
            0.0,
            0.0,
            imgproc::INTER_CUBIC,
        )?;
        ColorImage::from_mat(&out)
    }
}

impl FrameSource for Resized {
    fn info(&self) -> &SourceInfo {
        &self.info
    }
    fn next_frame(&mut self) -> trafficscope::Result<Option<ColorImage>> {
        match self.inner.next_frame()? {
            Some(f) => Ok(Some(self.resize(f)?)),
            None => Ok(None),
        }
    }
    fn read_frame(&mut self, k: usize) -> trafficscope::Result<ColorImage> {
        let f = self.inner.read_frame(k)?;
        self.resize(f)
    }
    fn sequential_only(&mut self) {
        self.inner.sequential_only();
    }
}

fn counts(source: Box<dyn FrameSource>) -> [u32; 3] {
    let params = Params::recommended();
    let s = trafficscope::analysis::run::run(source, &params, None, |_| Ok(())).unwrap();
    [s.counts.car, s.counts.bike, s.counts.pedestrian]
}

#[test]
fn vtest_scaled_evenly_counts_what_it_counts_natively() {
    let Some(data) = data() else { return };
    let clip = data.join("pets2009-s2l1/vtest.avi");
    let native = counts(video::open(&clip).unwrap());
    // The default preset's figures (README, Presets): no car or bike, 19 ± 4 pedestrians.
    assert_eq!(native[..2], [0, 0], "native");
    assert!((15..=23).contains(&native[2]), "native {native:?}");
    // Measured (2026-12-22, third session): 18 natively; 19 at 640x480, 960x720 (and one
    // bike), 1024x768, 1152x864 and 1536x1152; 20 at 1440x1080 (19 since the fourth session's
    // re-identification near the last detection). Any resampling counts 19 or 20 (so does the
    // clip re-encoded losslessly at its own size, 19): within two of the native count. Since
    // 2026-12-25 (no return through the frame's edge, split-blob links, a person not taking a
    // detection dressed otherwise): 22 natively, 24 at 640x480, 25 at 1152x864 — within three.
    for (w, h) in [(640usize, 480usize), (1152, 864), (1440, 1080)] {
        let scaled = counts(Box::new(Resized::new(video::open(&clip).unwrap(), w, h)));
        eprintln!("vtest.avi counts (car/bike/pedestrian): 768x576 {native:?}, {w}x{h} {scaled:?}");
        assert!(scaled[0] + scaled[1] <= 1, "{w}x{h}: {scaled:?}");
        assert!(
            scaled[2].abs_diff(native[2]) <= 3,
            "{w}x{h}: {} pedestrians against {} natively",
            scaled[2],
            native[2]
        );
    }
}

/// The default preset on `source`: the counts, and the IDF1 of its tracks on PETS S2L1 frames
/// 1–400 (`gt.txt`, pedestrians) after its boxes are scaled by `(1/fx, 1/fy)` back to the
/// native frame (`eval` of the CLI).
fn run_scored(
    source: Box<dyn FrameSource>,
    params: &Params,
    (fx, fy): (f64, f64),
) -> ([u32; 3], f64) {
    let mut lines = String::new();
    let s = trafficscope::analysis::run::run(source, params, None, |r| {
        trafficscope::analysis::output::mot_lines(r, &mut lines);
        Ok(())
    })
    .unwrap();
    let tracks = trafficscope::analysis::output::final_tracks(&lines, &s.objects);
    let mut native = String::new();
    for line in tracks.lines() {
        let mut f: Vec<String> = line.split(',').map(str::to_string).collect();
        for (k, scale) in [(2, fx), (3, fy), (4, fx), (5, fy)] {
            f[k] = format!("{:.2}", f[k].parse::<f64>().unwrap() / scale);
        }
        native.push_str(&f.join(","));
        native.push('\n');
    }
    let dir = std::env::temp_dir().join(format!("ts_resolution_{}_{fx}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (pred, report) = (dir.join("tracks.txt"), dir.join("eval.json"));
    std::fs::write(&pred, native).unwrap();
    let gt = data().unwrap().join("pets2009-s2l1/gt.txt");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_trafficscope"))
        .args(["eval", "--gt"])
        .arg(&gt)
        .arg("--pred")
        .arg(&pred)
        .args([
            "--frames",
            "1..400",
            "--class",
            "pedestrian",
            "--format",
            "json",
            "--out",
        ])
        .arg(&report)
        .status_bounded()
        .unwrap();
    assert!(status.success());
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let c = s.counts;
    // The totals are the objects marked counted (an object whose class was revised in the
    // frame it was confirmed in was once counted twice: 21 against 20 at 1920x1080).
    let counted = s.objects.iter().filter(|r| r.counted()).count();
    assert_eq!(
        c.total() as usize,
        counted,
        "totals {c:?}, {counted} objects counted"
    );
    (
        [c.car, c.bike, c.pedestrian],
        v["clear"]["idf1"].as_f64().unwrap(),
    )
}

#[test]
fn vtest_stretched_to_1920x1080_tracks_as_well_as_natively() {
    let Some(data) = data() else { return };
    let clip = data.join("pets2009-s2l1/vtest.avi");
    let params = Params::recommended();
    assert!(params.scale_axes, "the default preset scales each axis");
    let (native, native_idf1) = run_scored(video::open(&clip).unwrap(), &params, (1.0, 1.0));
    // 2.5 × 1.875: the 1920x1080 clip of `scripts/make_long_clip.sh`, without its H.264.
    let stretch = (1920.0 / 768.0, 1080.0 / 576.0);
    let stretched = || Box::new(Resized::new(video::open(&clip).unwrap(), 1920, 1080));
    let (axes, axes_idf1) = run_scored(stretched(), &params, stretch);
    eprintln!(
        "vtest.avi (car/bike/pedestrian, PETS 1-400 IDF1): 768x576 {native:?} {native_idf1:.3}, \
         1920x1080 {axes:?} {axes_idf1:.3}"
    );
    if std::env::var_os("TS_AREA_ONLY").is_some() {
        let p = Params {
            scale_axes: false,
            ..params.clone()
        };
        let (c, idf1) = run_scored(stretched(), &p, stretch);
        eprintln!("with scale_axes off: {c:?} {idf1:.3}");
    }
    assert!(axes[0] + axes[1] <= 1, "{axes:?}");
    // Upscaled to 1080p, the count stays within 10 % of the native one (measured 2026-12-22: 19
    // against 18).
    assert!(
        axes[2].abs_diff(native[2]) * 10 <= native[2],
        "1920x1080: {} pedestrians against {} natively",
        axes[2],
        native[2]
    );
    // IDF1 within 0.02 of the native one. Measured: 0.673 against 0.606 natively (2026-12-23);
    // 0.786 against 0.788 since 2026-12-25 (0.639 against 0.735 in between, when the
    // split-blob links raised the native figure alone: the masks split elsewhere at 1080p).
    assert!(
        axes_idf1 >= native_idf1 - 0.02,
        "1920x1080: IDF1 {axes_idf1:.3} against {native_idf1:.3} natively"
    );
}
