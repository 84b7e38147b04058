//! Camera-shake compensation (`stabilize`) on real and synthetic frames with known motion.
//!
//! Real: the CDnet highway frames, each cropped (280x200, a 20-px margin) at a seeded random
//! offset, as a camera shaking by up to ±20 px would see them, with a few one-frame jerks; the
//! ground truth and the ROI are cropped identically. The F-measure over frames 470–700 (as
//! tests/all/cdnet.rs computes it) is compared between the centred crop (no shake), the shaken
//! crop without compensation, and with translation and affine compensation.

use std::path::{Path, PathBuf};
use trafficscope::eval::pixel::PixelCounts;
use trafficscope::image::ColorImage;
use trafficscope::params::StabilizeKind;
use trafficscope::pipeline::{FrameResult, Motion};
use trafficscope::video::{FrameSource, SourceInfo};
use trafficscope::{video, Params};

/// The crop margin: the largest shake, in pixels.
const MARGIN: i32 = 20;

/// The shake of each frame: where the scene appears shifted to, in whole pixels, within
/// ±MARGIN. A slow drift, jitter of ±4 px, and a one-frame jerk every 97 frames.
fn shakes(n: usize, seed: u64) -> Vec<(i32, i32)> {
    let mut s = seed;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    (0..n)
        .map(|k| {
            let t = k as f64;
            let mut dx = (9.0 * (t / 37.0).sin()).round() as i32 + (next() % 9) as i32 - 4;
            let mut dy = (7.0 * (t / 53.0).cos()).round() as i32 + (next() % 9) as i32 - 4;
            if k % 97 == 50 {
                // A jerk: 15..=20 px on each axis, either way.
                let sx = if next() % 2 == 0 { 1 } else { -1 };
                let sy = if next() % 2 == 0 { 1 } else { -1 };
                dx = sx * (15 + (next() % 6) as i32);
                dy = sy * (15 + (next() % 6) as i32);
            }
            (dx.clamp(-MARGIN, MARGIN), dy.clamp(-MARGIN, MARGIN))
        })
        .collect()
}

/// The window of a `w`x`h` image a camera shaken by (dx, dy) sees: its top-left corner. The
/// scene point at (X, Y) of the original is at (X − x0, Y − y0) in the crop, i.e. shifted by
/// (dx, dy) from where the centred crop shows it.
fn window(d: (i32, i32)) -> (usize, usize) {
    ((MARGIN - d.0) as usize, (MARGIN - d.1) as usize)
}

fn crop_bytes(
    data: &[u8],
    w: usize,
    channels: usize,
    at: (usize, usize),
    cw: usize,
    ch: usize,
) -> Vec<u8> {
    let mut out = Vec::with_capacity(cw * ch * channels);
    for y in at.1..at.1 + ch {
        let row = (y * w + at.0) * channels;
        out.extend_from_slice(&data[row..row + cw * channels]);
    }
    out
}

/// A frame source cropping another at each frame's shake.
struct Shaken {
    inner: Box<dyn FrameSource>,
    info: SourceInfo,
    shakes: Vec<(i32, i32)>,
    next: usize,
}

impl Shaken {
    fn new(inner: Box<dyn FrameSource>, shakes: Vec<(i32, i32)>) -> Self {
        let mut info = inner.info().clone();
        info.width -= 2 * MARGIN as usize;
        info.height -= 2 * MARGIN as usize;
        Self {
            inner,
            info,
            shakes,
            next: 0,
        }
    }

    fn crop(&self, k: usize, f: ColorImage) -> ColorImage {
        let (cw, ch) = (self.info.width, self.info.height);
        ColorImage {
            width: cw,
            height: ch,
            data: crop_bytes(&f.data, f.width, 3, window(self.shakes[k]), cw, ch),
        }
    }
}

impl FrameSource for Shaken {
    fn info(&self) -> &SourceInfo {
        &self.info
    }
    fn next_frame(&mut self) -> trafficscope::Result<Option<ColorImage>> {
        let k = self.next;
        self.next += 1;
        Ok(self.inner.next_frame()?.map(|f| self.crop(k, f)))
    }
    fn read_frame(&mut self, k: usize) -> trafficscope::Result<ColorImage> {
        self.next = k + 1;
        let f = self.inner.read_frame(k)?;
        Ok(self.crop(k, f))
    }
}

fn data_dir() -> Option<PathBuf> {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/cdnet-highway");
    if !data.exists() {
        assert!(
            std::env::var_os("CI").is_none(),
            "{} is missing on CI",
            data.display()
        );
        eprintln!("skipped: {} is not here", data.display());
        return None;
    }
    Some(data)
}

fn grey(path: &Path) -> (Vec<u8>, usize) {
    use opencv::prelude::*;
    let m = opencv::imgcodecs::imread(path.to_str().unwrap(), opencv::imgcodecs::IMREAD_GRAYSCALE)
        .unwrap();
    assert!(!m.empty(), "cannot read {}", path.display());
    (m.data_bytes().unwrap().to_vec(), m.cols() as usize)
}

struct Outcome {
    f_measure: f64,
    /// Per frame: the estimated motion, and the true shift relative to frame 1.
    motions: Vec<(Option<Motion>, (f64, f64))>,
}

/// The highway frames scored (1-based), those of the CDnet temporal ROI used here.
const SCORED: std::ops::RangeInclusive<usize> = 470..=700;

/// Runs the pipeline on the highway frames shaken by `shakes`, scoring frames 470–700.
fn run_highway(data: &Path, shakes: Vec<(i32, i32)>, stabilize: StabilizeKind) -> Outcome {
    let (roi, w) = grey(&data.join("ROI.bmp"));
    let source = Shaken::new(video::open(&data.join("input")).unwrap(), shakes.clone());
    let (cw, ch) = (source.info.width, source.info.height);
    let params = Params {
        stabilize,
        ..Params::paper()
    };
    let mut counts = PixelCounts::default();
    let mut motions = Vec::new();
    let d0 = shakes[0];
    trafficscope::analysis::run::run(Box::new(source), &params, None, |r: &FrameResult| {
        let k = r.frame_idx;
        let d = shakes[k];
        motions.push((r.motion, (f64::from(d.0 - d0.0), f64::from(d.1 - d0.1))));
        if SCORED.contains(&(k + 1)) {
            let (gt, _) = grey(&data.join(format!("groundtruth/gt{:06}.png", k + 1)));
            let at = window(d);
            counts.add_frame(
                &r.mask.data,
                &crop_bytes(&gt, w, 1, at, cw, ch),
                Some(&crop_bytes(&roi, w, 1, at, cw, ch)),
            );
        }
        Ok(())
    })
    .unwrap();
    assert_eq!(motions.len(), 700);
    Outcome {
        f_measure: counts.scores().f_measure,
        motions,
    }
}

/// The largest and the mean distance, over the four corners of the crop and every frame,
/// between the estimated motion and the true translation, once the constant offset between
/// the background's coordinates (centred on the init frames' mean pose) and frame 1's is taken
/// out (the mean difference of the shifts).
fn shift_errors(o: &Outcome) -> (f64, f64, usize) {
    let (w, h) = (280, 200);
    let n = o.motions.len() as f64;
    let (mut ox, mut oy) = (0.0, 0.0);
    for (m, (dx, dy)) in &o.motions {
        let (ex, ey) = m.expect("every frame has a motion").shift();
        ox += (ex - dx) / n;
        oy += (ey - dy) / n;
    }
    let mut worst = (0.0f64, 0usize);
    let mut sum = 0.0;
    for (k, (m, (dx, dy))) in o.motions.iter().enumerate() {
        let m = m.expect("every frame has a motion");
        let e = m.max_corner_distance(&Motion::translation(dx + ox, dy + oy), w, h);
        sum += e;
        if e > worst.0 {
            worst = (e, k);
        }
    }
    (worst.0, sum / n, worst.1)
}

/// Measured (see README): F 0.8946 on the unshaken (centred) crops, 0.1015 shaken without
/// compensation, 0.8853 with translation and 0.8885 with affine compensation; the largest
/// shift error 0.66 px (translation) and 0.82 px (affine, at the corners).
const F_STABILIZED_FLOOR: f64 = 0.86;
/// Compensated F within this of the unshaken crops' F.
const F_STABILIZED_LOSS: f64 = 0.03;
const F_SHAKEN_CEILING: f64 = 0.5;

#[test]
fn highway_shaken_is_recovered_by_translation_and_affine_compensation() {
    let Some(data) = data_dir() else { return };
    let shake = shakes(700, 0x5eed_cafe);
    assert!(shake.iter().any(|d| d.0.abs() >= 15 && d.1.abs() >= 15));
    let still = run_highway(&data, vec![(0, 0); 700], StabilizeKind::Off);
    let off = run_highway(&data, shake.clone(), StabilizeKind::Off);
    let translation = run_highway(&data, shake.clone(), StabilizeKind::Translation);
    let affine = run_highway(&data, shake, StabilizeKind::Affine);
    let (t_max, t_mean, t_at) = shift_errors(&translation);
    let (a_max, a_mean, a_at) = shift_errors(&affine);
    eprintln!(
        "highway 470–700, 280x200 crops: F unshaken {:.4}, shaken without compensation {:.4}, \
         translation {:.4}, affine {:.4}; shift error translation max {t_max:.3} px (frame {}) \
         mean {t_mean:.3}, affine max {a_max:.3} px (frame {}) mean {a_mean:.3}",
        still.f_measure,
        off.f_measure,
        translation.f_measure,
        affine.f_measure,
        t_at + 1,
        a_at + 1,
    );
    assert!(off.motions.iter().all(|(m, _)| m.is_none()));
    assert!(
        t_max <= 1.0,
        "translation: shift error {t_max:.3} px at frame {}",
        t_at + 1
    );
    assert!(
        a_max <= 1.0,
        "affine: corner error {a_max:.3} px at frame {}",
        a_at + 1
    );
    assert!(
        off.f_measure < F_SHAKEN_CEILING,
        "without compensation the shake should ruin the masks: F {:.4}",
        off.f_measure
    );
    for (name, o) in [("translation", &translation), ("affine", &affine)] {
        assert!(
            o.f_measure >= F_STABILIZED_FLOOR && o.f_measure >= still.f_measure - F_STABILIZED_LOSS,
            "{name}: F {:.4} below {F_STABILIZED_FLOOR} (unshaken {:.4})",
            o.f_measure,
            still.f_measure
        );
    }
}

/// The synthetic scene with a one-frame jerk: with compensation, the jerk frame has no false
/// foreground, every object is found in it at its shifted place, and keeps its id.
#[test]
fn synthetic_jerk_is_compensated_and_ids_are_kept() {
    use trafficscope::video::synth::three_objects_scene;
    let jerk = (150usize, 14, -9);
    let spec = three_objects_scene(Some(jerk));
    for mode in [StabilizeKind::Translation, StabilizeKind::Affine] {
        let params = Params {
            stabilize: mode,
            ..Params::paper()
        };
        let mut results = Vec::new();
        let summary =
            trafficscope::analysis::run::run(Box::new(spec.source()), &params, None, |r| {
                results.push(r.clone());
                Ok(())
            })
            .unwrap();
        assert_eq!(results.len(), spec.frames);
        for r in &results {
            let m = r.motion.unwrap();
            let truth = if r.frame_idx == jerk.0 {
                Motion::translation(f64::from(jerk.1), f64::from(jerk.2))
            } else {
                Motion::IDENTITY
            };
            let e = m.max_corner_distance(&truth, spec.width, spec.height);
            assert!(
                e < 0.5,
                "{mode:?} frame {}: {m:?} vs {truth:?}",
                r.frame_idx
            );
        }
        let r = &results[jerk.0];
        let true_area: f64 = spec.truth(jerk.0).iter().map(|(_, b)| b.area()).sum();
        assert!(
            (r.mask.count() as f64) < 1.5 * true_area,
            "{mode:?}: the jerk frame has false foreground: {} px for {true_area}",
            r.mask.count()
        );
        // Each true object (after the initialisation), in every frame it is wholly inside,
        // is detected with one id; in the jerk frame at its shifted place.
        for (i, o) in spec.objects.iter().enumerate() {
            let mut ids = std::collections::BTreeSet::new();
            for r in &results[100..] {
                let k = r.frame_idx;
                let Some(b) = o.bbox_at(k) else { continue };
                if b.x < 0.0 || b.y < 0.0 || b.x + b.w > 320.0 || b.y + b.h > 240.0 {
                    continue;
                }
                let b = if k == jerk.0 {
                    Motion::translation(f64::from(jerk.1), f64::from(jerk.2)).map_bbox(&b)
                } else {
                    b
                };
                let hit = r
                    .objects
                    .iter()
                    .filter(|t| t.detected)
                    .find(|t| t.bbox.iou(&b) >= 0.6);
                let Some(hit) = hit else {
                    panic!("{mode:?}: object {i} missed in frame {k}");
                };
                ids.insert(hit.id);
            }
            assert!(ids.len() <= 1, "{mode:?}: object {i} ids {ids:?}");
        }
        // Trajectories are in the frames' coordinates: the jerk frame's point is shifted.
        let car = summary
            .objects
            .iter()
            .find(|o| o.trajectory.iter().any(|p| p.frame_idx == jerk.0))
            .unwrap();
        let at = |k: usize| car.trajectory.iter().find(|p| p.frame_idx == k).unwrap();
        let (before, during) = (at(jerk.0 - 1), at(jerk.0));
        assert!(
            (during.x - before.x - f64::from(jerk.1)).abs() < 6.0,
            "{before:?} {during:?}"
        );
        assert!(
            (during.y - before.y - f64::from(jerk.2)).abs() < 6.0,
            "{before:?} {during:?}"
        );
    }
}

/// Without compensation the same jerk fills the frame with false foreground (so the test above
/// can fail), and results carry no motion.
#[test]
fn synthetic_jerk_without_compensation_floods_the_frame() {
    use trafficscope::video::synth::three_objects_scene;
    let spec = three_objects_scene(Some((150, 14, -9)));
    let mut jerk_count = 0;
    trafficscope::analysis::run::run(Box::new(spec.source()), &Params::paper(), None, |r| {
        assert!(r.motion.is_none());
        if r.frame_idx == 150 {
            jerk_count = r.mask.count();
        }
        Ok(())
    })
    .unwrap();
    let true_area: f64 = spec.truth(150).iter().map(|(_, b)| b.area()).sum();
    assert!(jerk_count as f64 > 3.0 * true_area);
}

/// MOG2 with translation compensation: the first frame is the reference, then MOG2's
/// background image; the jerk is found and the jerk frame stays clean.
#[test]
fn mog2_with_translation_compensation_finds_the_jerk() {
    use trafficscope::params::BackgroundModelKind;
    use trafficscope::video::synth::three_objects_scene;
    let spec = three_objects_scene(Some((150, -11, 7)));
    let params = Params {
        stabilize: StabilizeKind::Translation,
        background_model: BackgroundModelKind::Mog2,
        ..Params::paper()
    };
    let mut jerk = None;
    let mut worst = 0.0f64;
    trafficscope::analysis::run::run(Box::new(spec.source()), &params, None, |r| {
        let m = r.motion.unwrap();
        let truth = if r.frame_idx == 150 {
            Motion::translation(-11.0, 7.0)
        } else {
            Motion::IDENTITY
        };
        worst = worst.max(m.max_corner_distance(&truth, spec.width, spec.height));
        if r.frame_idx == 150 {
            jerk = Some(r.mask.count());
        }
        Ok(())
    })
    .unwrap();
    assert!(worst < 0.5, "largest error {worst:.3} px");
    let true_area: f64 = spec.truth(150).iter().map(|(_, b)| b.area()).sum();
    let jerk = jerk.unwrap() as f64;
    assert!(jerk < 1.5 * true_area, "{jerk} px for {true_area}");
}

/// A fixed camera over a plain, noisy scene (PETS 2009 S2L1, people walking): the estimated
/// motion stays the identity. (Phase correlation alone is weak there: it gave shifts of tens of
/// pixels before the estimate was made to start from the better of it and the last frame's.)
#[test]
fn a_fixed_camera_stays_fixed() {
    let clip = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/pets2009-s2l1/vtest.avi");
    if !clip.exists() {
        assert!(
            std::env::var_os("CI").is_none(),
            "{} is missing on CI",
            clip.display()
        );
        eprintln!("skipped: {} is not here", clip.display());
        return;
    }
    for stabilize in [StabilizeKind::Translation, StabilizeKind::Affine] {
        let params = Params {
            stabilize,
            ..Params::paper()
        };
        let (w, h) = (768, 576);
        let mut worst = (0.0f64, 0usize);
        trafficscope::analysis::run::run(video::open(&clip).unwrap(), &params, Some(300), |r| {
            let e = r
                .motion
                .unwrap()
                .max_corner_distance(&Motion::IDENTITY, w, h);
            if e > worst.0 {
                worst = (e, r.frame_idx);
            }
            Ok(())
        })
        .unwrap();
        eprintln!(
            "{stabilize:?}: largest motion {:.3} px (frame {})",
            worst.0,
            worst.1 + 1
        );
        assert!(
            worst.0 < 0.5,
            "{stabilize:?}: {:.3} px at frame {}",
            worst.0,
            worst.1 + 1
        );
    }
}

/// Frames with nothing to lock on (black, flat, noise, a sudden scene change) and KNN: every
/// frame still gets a result with a finite motion, and nothing panics.
#[test]
fn hard_frames_never_break_the_stabiliser() {
    use trafficscope::params::BackgroundModelKind;
    use trafficscope::pipeline::Pipeline;
    let (w, h) = (64, 48);
    let mut seed = 0x1234_5678_9abc_def0u64;
    let mut noise = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 32) as u8
    };
    let frames: Vec<ColorImage> = (0..40)
        .map(|k| match k % 4 {
            0 => ColorImage::new(w, h),
            1 => ColorImage::filled(w, h, [200, 10, 90]),
            _ => {
                let mut f = ColorImage::new(w, h);
                f.data.iter_mut().for_each(|v| *v = noise());
                f
            }
        })
        .collect();
    for (stabilize, model) in [
        (StabilizeKind::Translation, BackgroundModelKind::Paper),
        (StabilizeKind::Affine, BackgroundModelKind::Paper),
        (StabilizeKind::Affine, BackgroundModelKind::Knn),
    ] {
        let params = Params {
            stabilize,
            background_model: model,
            init_frames: 10,
            ..Params::paper()
        };
        let mut p = Pipeline::new(params).unwrap();
        let mut n = 0;
        for f in &frames {
            for r in p.push(f.clone()).unwrap() {
                assert!(r.motion.unwrap().m.iter().all(|v| v.is_finite()));
                assert_eq!(r.mask.data.len(), w * h);
                n += 1;
            }
        }
        n += p.finish().unwrap().len();
        assert_eq!(n, frames.len(), "{stabilize:?} {model:?}");
    }
    // Too small to stabilise: refused with a message, not a panic.
    let mut p = Pipeline::new(Params {
        stabilize: StabilizeKind::Translation,
        ..Params::paper()
    })
    .unwrap();
    let e = p.push(ColorImage::new(8, 8)).unwrap_err().to_string();
    assert!(e.contains("stabilize"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// The realistic shaken clip (`trafficscope::video::shaken`): the highway frames through a camera
// that vibrates on every frame (the 20 init frames too), up to 18 px and 1.5°, with motion blur
// along the motion, brightness flicker and JPEG re-encoding; ground truth and ROI warped alike.

use trafficscope::pipeline::MotionFit;
use trafficscope::video::shaken::{ShakeSpec, ShakenSource};

/// The seed of the clip the README's figures are measured on.
const SHAKE_SEED: u64 = 15;

struct ShakenOutcome {
    f_measure: f64,
    precision: f64,
    recall: f64,
    /// Per frame: the estimate and its fit, and the true motion (still crop → frame).
    motions: Vec<(Option<Motion>, Option<MotionFit>, Motion)>,
}

fn run_shaken(data: &Path, spec: &ShakeSpec, params: &Params) -> ShakenOutcome {
    let (roi, _) = grey(&data.join("ROI.bmp"));
    let open = || video::open(&data.join("input")).unwrap();
    let source = ShakenSource::new(open(), spec.clone()).unwrap();
    let labels = ShakenSource::new(open(), spec.clone()).unwrap();
    let mut counts = PixelCounts::default();
    let mut motions = Vec::new();
    trafficscope::analysis::run::run(Box::new(source), params, None, |r: &FrameResult| {
        let k = r.frame_idx;
        motions.push((r.motion, r.motion_fit, labels.truth(k)));
        if SCORED.contains(&(k + 1)) {
            let (gt, _) = grey(&data.join(format!("groundtruth/gt{:06}.png", k + 1)));
            counts.add_frame(
                &r.mask.data,
                &labels.warp_labels(k, &gt).unwrap(),
                Some(&labels.warp_labels(k, &roi).unwrap()),
            );
        }
        Ok(())
    })
    .unwrap();
    assert_eq!(motions.len(), 700);
    let s = counts.scores();
    ShakenOutcome {
        f_measure: s.f_measure,
        precision: s.precision,
        recall: s.recall,
        motions,
    }
}

/// The largest and mean corner error of the estimates against the truth, once the constant
/// offset between the background's coordinates (centred on the init frames' mean pose) and the
/// still crop's is taken out (the mean over the frames of truth⁻¹ ∘ estimate).
fn shaken_errors(o: &ShakenOutcome, w: usize, h: usize) -> (f64, f64, usize) {
    let offsets: Vec<Motion> = o
        .motions
        .iter()
        .map(|(m, _, t)| t.inverse().unwrap().compose(&m.unwrap()))
        .collect();
    let mut mean = [0.0; 6];
    for m in &offsets {
        for (a, b) in mean.iter_mut().zip(m.m) {
            *a += b / offsets.len() as f64;
        }
    }
    let offset = Motion { m: mean };
    let mut worst = (0.0f64, 0usize);
    let mut sum = 0.0;
    for (k, (m, _, t)) in o.motions.iter().enumerate() {
        let e = m.unwrap().max_corner_distance(&t.compose(&offset), w, h);
        sum += e;
        if e > worst.0 {
            worst = (e, k);
        }
    }
    (worst.0, sum / o.motions.len() as f64, worst.1)
}

fn with(stabilize: StabilizeKind, match_radius: u32) -> Params {
    Params {
        stabilize,
        match_radius,
        init_frames: 20,
        ..Params::paper()
    }
}

/// [`with`] and the match radius of moved frames (`stabilized_match_radius`, default 1).
fn with_moved(stabilize: StabilizeKind, stabilized_match_radius: u32) -> Params {
    Params {
        stabilized_match_radius,
        ..with(stabilize, 0)
    }
}

/// F with `stabilize` within 0.05 of the camera held still, and at least 0.3 above `off`; every
/// frame estimated on its own (no estimate repeated), within a pixel or two of the truth.
#[test]
fn realistic_shaken_highway_is_recovered() {
    let Some(data) = data_dir() else { return };
    let spec = ShakeSpec::realistic(SHAKE_SEED);
    let still = run_shaken(&data, &spec.still(), &with(StabilizeKind::Off, 0));
    let off = run_shaken(&data, &spec, &with(StabilizeKind::Off, 0));
    let runs: Vec<(&str, ShakenOutcome)> = [
        ("translation", StabilizeKind::Translation, 1),
        ("affine, no neighbourhood test", StabilizeKind::Affine, 0),
        (
            "affine (moved frames judged within 1 px, the default)",
            StabilizeKind::Affine,
            1,
        ),
    ]
    .into_iter()
    .map(|(n, s, r)| (n, run_shaken(&data, &spec, &with_moved(s, r))))
    .collect();
    let (w, h) = (320 - 2 * spec.margin, 240 - 2 * spec.margin);
    eprintln!(
        "shaken highway 470–700 (seed {SHAKE_SEED}, init 20): still F {:.4} (P {:.3} R {:.3}); \
         off F {:.4} (P {:.3} R {:.3})",
        still.f_measure, still.precision, still.recall, off.f_measure, off.precision, off.recall
    );
    for (name, o) in &runs {
        let (max, mean, at) = shaken_errors(o, w, h);
        let unreliable = o.motions.iter().filter(|m| !m.1.unwrap().reliable).count();
        eprintln!(
            "  {name}: F {:.4} (P {:.3} R {:.3}); error max {max:.2} px (frame {}) mean \
             {mean:.3} px; {unreliable} unreliable frames",
            o.f_measure,
            o.precision,
            o.recall,
            at + 1
        );
    }
    // The clip shakes on every frame, the init frames too.
    let moved = off
        .motions
        .windows(2)
        .filter(|p| p[0].2.max_corner_distance(&p[1].2, w, h) > 0.5)
        .count();
    assert!(
        moved >= 650,
        "only {moved} of 699 frame steps move by more than 0.5 px"
    );
    // Affine with the neighbourhood test on the frames it moved (the default); the
    // neighbourhood test is what removes the edges left by the residual misalignment.
    let (_, plain) = &runs[1];
    let (_, affine) = &runs[2];
    assert!(
        affine.f_measure >= plain.f_measure + 0.05,
        "stabilized_match_radius 1: F {:.4}, without {:.4}",
        affine.f_measure,
        plain.f_measure
    );
    assert!(
        affine.f_measure >= still.f_measure - 0.05,
        "affine F {:.4}, still {:.4}",
        affine.f_measure,
        still.f_measure
    );
    assert!(
        affine.f_measure >= off.f_measure + 0.3,
        "affine F {:.4}, off {:.4}",
        affine.f_measure,
        off.f_measure
    );
    let (max, mean, at) = shaken_errors(affine, w, h);
    assert!(
        max < 2.0 && mean < 0.5,
        "affine error max {max:.2} px at frame {}, mean {mean:.3}",
        at + 1
    );
    // Never a stale estimate: no two consecutive frames share their motion.
    for (name, o) in &runs {
        for (k, p) in o.motions.windows(2).enumerate() {
            assert_ne!(
                p[0].0,
                p[1].0,
                "{name}: frames {} and {} share",
                k + 1,
                k + 2
            );
        }
    }
}

/// The `shaky` preset (the default with affine compensation always on) on the same clip: F
/// within 0.09 of the same preset on the camera held still, and at least 0.3 above it without
/// compensation. Measured (docs/figures.md, *Camera shake*): still 0.8787, shaken 0.8038, off
/// 0.2491. (The earlier `shaky`, std floor 10, closing 4 and match radius 1, chosen on this
/// clip, scored 0.842 here but 0.660 on a real shaking camera, where the default with
/// compensation scored 0.826.)
#[test]
fn realistic_shaken_highway_is_recovered_by_the_shaky_preset() {
    let Some(data) = data_dir() else { return };
    let spec = ShakeSpec::realistic(SHAKE_SEED);
    let shaky = Params {
        init_frames: 20,
        ..Params::preset("shaky").unwrap()
    };
    let still = run_shaken(&data, &spec.still(), &shaky);
    let shaken = run_shaken(&data, &spec, &shaky);
    let off = run_shaken(
        &data,
        &spec,
        &Params {
            stabilize: StabilizeKind::Off,
            ..shaky.clone()
        },
    );
    eprintln!(
        "shaky preset: still F {:.4}, shaken F {:.4} (P {:.3} R {:.3}), off F {:.4}",
        still.f_measure, shaken.f_measure, shaken.precision, shaken.recall, off.f_measure
    );
    assert!(
        shaken.f_measure >= still.f_measure - 0.09,
        "shaken F {:.4}, still {:.4}",
        shaken.f_measure,
        still.f_measure
    );
    assert!(
        shaken.f_measure >= off.f_measure + 0.3,
        "shaken F {:.4}, off {:.4}",
        shaken.f_measure,
        off.f_measure
    );
}

/// A fixed camera (the highway frames as they are): stabilising changes F by less than 0.01.
#[test]
fn fixed_camera_highway_f_is_unchanged() {
    let Some(data) = data_dir() else { return };
    let (roi, _) = grey(&data.join("ROI.bmp"));
    // The truth of the scored frames, read once for the six runs.
    let truth: Vec<Vec<u8>> = SCORED
        .map(|k| grey(&data.join(format!("groundtruth/gt{k:06}.png"))).0)
        .collect();
    let f = |base: &Params, stabilize| {
        let params = Params {
            stabilize,
            ..base.clone()
        };
        let mut counts = PixelCounts::default();
        let mut unreliable = 0;
        trafficscope::analysis::run::run(
            video::open(&data.join("input")).unwrap(),
            &params,
            Some(*SCORED.end()),
            |r| {
                unreliable += usize::from(r.motion_fit.is_some_and(|f| !f.reliable));
                if let Some(gt) = (r.frame_idx + 1)
                    .checked_sub(*SCORED.start())
                    .and_then(|i| truth.get(i))
                {
                    counts.add_frame(&r.mask.data, gt, Some(&roi));
                }
                Ok(())
            },
        )
        .unwrap();
        (counts.scores().f_measure, unreliable)
    };
    // The `shaky` preset is the default with the stabilisation set: with it set here, its runs
    // would be the default's again.
    let shaky = Params::preset("shaky").unwrap();
    assert_eq!(
        Params {
            stabilize: StabilizeKind::Off,
            ..shaky
        },
        Params {
            stabilize: StabilizeKind::Off,
            ..Params::recommended()
        }
    );
    // The paper's method and the default preset.
    for (name, base) in [
        ("paper", Params::paper()),
        ("default", Params::recommended()),
    ] {
        let (off, _) = f(&base, StabilizeKind::Off);
        for mode in [StabilizeKind::Translation, StabilizeKind::Affine] {
            let (s, unreliable) = f(&base, mode);
            eprintln!("highway 470–700, fixed camera, {name}: off F {off:.4}, {mode:?} {s:.4}, {unreliable} unreliable frames");
            assert!(
                (s - off).abs() < 0.01,
                "{name}, {mode:?}: F {s:.4} vs off {off:.4}"
            );
        }
    }
}

/// Frames whose motion cannot be estimated (blank frames in a shaking clip) are flagged
/// unreliable and do not update the background model; the frames after them get their own
/// estimates again.
#[test]
fn unreliable_frames_are_flagged_and_not_learnt() {
    use trafficscope::pipeline::Pipeline;
    use trafficscope::video::synth::three_objects_scene;
    let spec = three_objects_scene(None);
    let params = Params {
        stabilize: StabilizeKind::Translation,
        init_frames: 20,
        ..Params::paper()
    };
    let blank = [60usize, 61, 62];
    let mut p = Pipeline::new(params.clone()).unwrap();
    let mut results = Vec::new();
    let mut means = Vec::new();
    for k in 0..90 {
        // A shaking camera: each frame shifted by its own whole-pixel amount.
        let (dx, dy) = ((k % 7) as i32 - 3, (k % 5) as i32 - 2);
        let frame = if blank.contains(&k) {
            ColorImage::filled(spec.width, spec.height, [128, 128, 128])
        } else {
            shift(&spec.frame(k), dx, dy)
        };
        for r in p.push(frame).unwrap() {
            let j = r.frame_idx as i32;
            results.push((r, ((j % 7) - 3, (j % 5) - 2)));
        }
        if k >= 20 {
            means.push(p.background_model().unwrap().mean().into_owned());
        }
    }
    assert_eq!(results.len(), 90);
    // The background's coordinates are the init frames' mean pose: frame k's motion is its
    // shift relative to frame 1's, after frame 1's motion.
    let (first, d0) = (results[0].0.motion.unwrap(), results[0].1);
    for (r, (dx, dy)) in &results {
        let fit = r.motion_fit.unwrap();
        let k = r.frame_idx;
        if blank.contains(&k) {
            assert!(
                !fit.reliable,
                "blank frame {} marked reliable: {fit:?}",
                k + 1
            );
            // Not learnt: the model is what it was after the frame before.
            let i = k - 20;
            assert_eq!(means[i], means[i - 1], "frame {} updated the model", k + 1);
        } else {
            assert!(fit.reliable, "frame {}: {fit:?}", k + 1);
            let m = r.motion.unwrap();
            let truth = Motion::translation(f64::from(dx - d0.0), f64::from(dy - d0.1));
            let e = m.max_corner_distance(&truth.compose(&first), spec.width, spec.height);
            assert!(e < 0.5, "frame {}: {m:?} vs ({dx}, {dy})", k + 1);
        }
    }
    // Learnt on reliable frames.
    assert_ne!(means[30], means[31]);
}

/// `img` with the scene shifted by (dx, dy) (edge pixels replicated).
fn shift(img: &ColorImage, dx: i32, dy: i32) -> ColorImage {
    let mut out = ColorImage::new(img.width, img.height);
    for y in 0..img.height {
        for x in 0..img.width {
            let sx = (x as i32 - dx).clamp(0, img.width as i32 - 1) as usize;
            let sy = (y as i32 - dy).clamp(0, img.height as i32 - 1) as usize;
            out.set_pixel(x, y, img.pixel(sx, sy));
        }
    }
    out
}
