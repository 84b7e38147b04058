//! A realistic shaking camera made from real frames: deterministic (seeded), for tests of
//! camera-shake compensation and for writing out as a clip (`examples/shaken_clip.rs`).
//!
//! Each frame of another source is seen through a camera that vibrates on every frame, the
//! initialisation frames too:
//!
//! - **Continuous vibration**: the shift and the rotation are sums of sinusoids of seeded
//!   frequencies (from a slow sway to a fast buzz of about a third of a cycle per frame) and
//!   phases, so every frame moves, up to [`ShakeSpec::amplitude`] pixels and
//!   [`ShakeSpec::rotation_deg`] degrees about the centre;
//! - **motion blur along the motion**: each frame is the mean of [`BLUR_SAMPLES`] warps at the
//!   poses of an exposure of [`ShakeSpec::exposure`] frame intervals centred on the frame's
//!   time;
//! - a crop of [`ShakeSpec::margin`] pixels on each side, so that no frame shows a border (the
//!   shake is scaled down where it would);
//! - **brightness flicker**: a gain and an offset per frame (auto exposure);
//! - **JPEG re-encoding** after all that ([`ShakeSpec::jpeg_quality`]).
//!
//! Ground truth masks and the ROI are warped identically (nearest neighbour, the pose at the
//! frame's time, no blur) by [`ShakenSource::warp_labels`], so pixel scores can be computed on
//! the shaken clip. [`ShakenSource::truth`] is the true motion of frame k in the pipeline's
//! convention ([`Motion`]: from the centred crop's coordinates to the frame's).

use super::{FrameSource, SourceInfo};
use crate::image::ColorImage;
use crate::pipeline::Motion;
use crate::{Error, Result};
use opencv::core::{self, Mat, Scalar, Size, ToInputArray, Vector, CV_32FC3, CV_8U};
use opencv::prelude::*;
use opencv::{imgcodecs, imgproc};

/// Warps averaged per frame for the motion blur.
pub const BLUR_SAMPLES: usize = 7;

/// How the camera shakes. [`ShakeSpec::realistic`] is the clip of the tests.
#[derive(Debug, Clone, PartialEq)]
pub struct ShakeSpec {
    pub seed: u64,
    /// Largest shift of the scene, px (at the image centre).
    pub amplitude: f64,
    /// Largest rotation, degrees.
    pub rotation_deg: f64,
    /// Exposure, in frame intervals (0 = no motion blur).
    pub exposure: f64,
    /// Relative amplitude of the brightness flicker (0.04: ±4 % gain, with an offset of up to
    /// ±4 grey levels).
    pub flicker: f64,
    /// JPEG quality of the re-encoding (`None`: none).
    pub jpeg_quality: Option<i32>,
    /// Pixels cropped on each side.
    pub margin: usize,
}

impl ShakeSpec {
    /// Shake up to 18 px and 1.5°, blur over half a frame interval, ±4 % flicker, JPEG quality
    /// 75, a 26-px crop.
    pub fn realistic(seed: u64) -> Self {
        Self {
            seed,
            amplitude: 18.0,
            rotation_deg: 1.5,
            exposure: 0.5,
            flicker: 0.04,
            jpeg_quality: Some(75),
            margin: 26,
        }
    }

    /// The same camera held still (no shake, no blur): the crop, flicker and JPEG only — what
    /// the shaken clip is compared with.
    pub fn still(&self) -> Self {
        Self {
            amplitude: 0.0,
            rotation_deg: 0.0,
            exposure: 0.0,
            ..self.clone()
        }
    }
}

fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) from a seed and a key.
fn unit(seed: u64, key: u64) -> f64 {
    (mix(seed ^ mix(key)) >> 11) as f64 / (1u64 << 53) as f64
}

/// Frequencies (cycles per frame) and weights of the vibration: a slow sway, a wobble and a
/// fast buzz; the weights sum to 1, so the sum stays within ±1.
const BANDS: [(f64, f64, f64); 4] = [
    (0.008, 0.02, 0.35),
    (0.03, 0.07, 0.3),
    (0.1, 0.18, 0.2),
    (0.22, 0.33, 0.15),
];

/// A seeded sum of sinusoids in [−1, 1] at time `t` (frames), channel `ch`.
fn vibration(seed: u64, ch: u64, t: f64) -> f64 {
    BANDS
        .iter()
        .enumerate()
        .map(|(i, &(lo, hi, w))| {
            let key = ch * 16 + i as u64;
            let f = lo + (hi - lo) * unit(seed, key);
            let phase = std::f64::consts::TAU * unit(seed, key + 1000);
            w * (std::f64::consts::TAU * f * t + phase).sin()
        })
        .sum()
}

/// A frame source seeing another through a shaking camera (see the module documentation).
pub struct ShakenSource {
    inner: Box<dyn FrameSource>,
    spec: ShakeSpec,
    info: SourceInfo,
    /// The source frame size.
    full: (usize, usize),
    next: usize,
}

impl ShakenSource {
    /// Shakes `inner` as `spec` says. The frames are `2 × margin` smaller than the source's.
    pub fn new(inner: Box<dyn FrameSource>, spec: ShakeSpec) -> Result<Self> {
        let src = inner.info().clone();
        let m = 2 * spec.margin;
        if src.width <= m + 16 || src.height <= m + 16 {
            return Err(Error::Invalid(format!(
                "a {}x{} clip is too small for a {}-px crop",
                src.width, src.height, spec.margin
            )));
        }
        let ok = |v: f64, max: f64| v.is_finite() && (0.0..=max).contains(&v);
        if !ok(spec.amplitude, spec.margin as f64)
            || !ok(spec.rotation_deg, 10.0)
            || !ok(spec.exposure, 1.0)
            || !ok(spec.flicker, 0.5)
            || spec.jpeg_quality.is_some_and(|q| !(1..=100).contains(&q))
        {
            return Err(Error::Invalid(format!("bad shake: {spec:?}")));
        }
        let mut info = src.clone();
        info.width -= m;
        info.height -= m;
        Ok(Self {
            full: (src.width, src.height),
            inner,
            spec,
            info,
            next: 0,
        })
    }

    /// The spec.
    pub fn spec(&self) -> &ShakeSpec {
        &self.spec
    }

    /// The map from the output frame's pixel to the source frame's at time `t` (frames):
    /// rotation about the centre, then the shift, both scaled down where a corner of the crop
    /// would leave the source.
    fn pose(&self, t: f64) -> Motion {
        let s = &self.spec;
        let (w, h) = (self.info.width as f64, self.info.height as f64);
        let (cx, cy) = ((w - 1.0) / 2.0, (h - 1.0) / 2.0);
        let m = s.margin as f64;
        let mut dx = s.amplitude * vibration(s.seed, 0, t);
        let mut dy = s.amplitude * vibration(s.seed, 1, t);
        let mut ang = s.rotation_deg.to_radians() * vibration(s.seed, 2, t);
        let make = |dx: f64, dy: f64, ang: f64| {
            let (c, sn) = (ang.cos(), ang.sin());
            // src = R·(p − c) + c + margin − d: the scene appears shifted by d.
            Motion {
                m: [
                    c,
                    -sn,
                    cx + m - dx - (c * cx - sn * cy),
                    sn,
                    c,
                    cy + m - dy - (sn * cx + c * cy),
                ],
            }
        };
        let inside = |p: &Motion| {
            [
                (0.0, 0.0),
                (w - 1.0, 0.0),
                (0.0, h - 1.0),
                (w - 1.0, h - 1.0),
            ]
            .iter()
            .all(|&(x, y)| {
                let (sx, sy) = p.apply(x, y);
                sx >= 0.0
                    && sy >= 0.0
                    && sx <= self.full.0 as f64 - 1.0
                    && sy <= self.full.1 as f64 - 1.0
            })
        };
        let mut pose = make(dx, dy, ang);
        for _ in 0..100 {
            if inside(&pose) {
                return pose;
            }
            dx *= 0.9;
            dy *= 0.9;
            ang *= 0.9;
            pose = make(dx, dy, ang);
        }
        // (0.9¹⁰⁰ of the shake is under a thousandth of a pixel.)
        make(0.0, 0.0, 0.0)
    }

    /// The true motion of frame `k`: from the still camera's crop to frame k's coordinates.
    pub fn truth(&self, k: usize) -> Motion {
        let m = self.spec.margin as f64;
        let to_source = Motion::translation(m, m);
        match self.pose(k as f64).inverse() {
            Some(inv) => inv.compose(&to_source),
            None => Motion::IDENTITY,
        }
    }

    /// The flicker of frame `k`: gain and offset.
    fn flicker(&self, k: usize) -> (f64, f64) {
        let f = self.spec.flicker;
        let t = k as f64;
        let slow = (std::f64::consts::TAU * t / 41.0 + 6.0 * unit(self.spec.seed, 77)).sin();
        let jump = 2.0 * unit(self.spec.seed, 1_000_000 + k as u64) - 1.0;
        let gain = 1.0 + f * (0.6 * slow + 0.4 * jump);
        let offset = 100.0 * f * (2.0 * unit(self.spec.seed, 2_000_000 + k as u64) - 1.0);
        (gain, offset)
    }

    fn warp(&self, src: &impl ToInputArray, pose: &Motion, interpolation: i32) -> Result<Mat> {
        let p = &pose.m;
        let map = Mat::from_slice_2d(&[[p[0], p[1], p[2]], [p[3], p[4], p[5]]])?;
        let mut out = Mat::default();
        imgproc::warp_affine(
            src,
            &mut out,
            &map,
            Size::new(self.info.width as i32, self.info.height as i32),
            interpolation | imgproc::WARP_INVERSE_MAP,
            core::BORDER_REPLICATE,
            Scalar::all(0.0),
        )?;
        Ok(out)
    }

    /// Source frame `k` as the shaken camera records it, as JPEG bytes when re-encoding (else
    /// `None`) and decoded.
    pub fn shake(&self, k: usize, frame: &ColorImage) -> Result<(ColorImage, Option<Vec<u8>>)> {
        if (frame.width, frame.height) != self.full {
            return Err(Error::Invalid("source frame size changed".into()));
        }
        let src = frame.as_mat()?;
        let s = &self.spec;
        let samples = if s.exposure > 0.0 { BLUR_SAMPLES } else { 1 };
        let mut sum = Mat::default();
        for i in 0..samples {
            let dt = if samples == 1 {
                0.0
            } else {
                s.exposure * (i as f64 / (samples - 1) as f64 - 0.5)
            };
            let w = self.warp(&src, &self.pose(k as f64 + dt), imgproc::INTER_LINEAR)?;
            let mut f = Mat::default();
            w.convert_to(&mut f, CV_32FC3, 1.0, 0.0)?;
            sum = if i == 0 {
                f
            } else {
                let mut acc = Mat::default();
                core::add_def(&sum, &f, &mut acc)?;
                acc
            };
        }
        let (gain, offset) = self.flicker(k);
        let mut out = Mat::default();
        sum.convert_to(&mut out, core::CV_8UC3, gain / samples as f64, offset)?;
        let Some(q) = s.jpeg_quality else {
            return Ok((ColorImage::from_mat(&out)?, None));
        };
        let mut bytes = Vector::<u8>::new();
        let params = Vector::<i32>::from_slice(&[imgcodecs::IMWRITE_JPEG_QUALITY, q]);
        imgcodecs::imencode(".jpg", &out, &mut bytes, &params)?;
        let decoded = imgcodecs::imdecode(&bytes, imgcodecs::IMREAD_COLOR)?;
        Ok((ColorImage::from_mat(&decoded)?, Some(bytes.to_vec())))
    }

    /// An 8-bit one-channel image of the source's size (ground truth, ROI) warped as frame `k`
    /// is (nearest neighbour, no blur): `width × height` bytes of the shaken frame's size.
    pub fn warp_labels(&self, k: usize, labels: &[u8]) -> Result<Vec<u8>> {
        let (w, h) = self.full;
        if labels.len() != w * h {
            return Err(Error::Invalid(format!(
                "labels of {} bytes for a {w}x{h} source",
                labels.len()
            )));
        }
        let src = Mat::new_rows_cols_with_data(h as i32, w as i32, labels)?;
        let out = self.warp(&src, &self.pose(k as f64), imgproc::INTER_NEAREST)?;
        if out.typ() != CV_8U {
            return Err(Error::Invalid("labels must be 8-bit".into()));
        }
        Ok(out.data_bytes()?.to_vec())
    }
}

impl FrameSource for ShakenSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<ColorImage>> {
        let k = self.next;
        let Some(f) = self.inner.next_frame()? else {
            return Ok(None);
        };
        self.next += 1;
        Ok(Some(self.shake(k, &f)?.0))
    }

    fn read_frame(&mut self, frame_idx: usize) -> Result<ColorImage> {
        let f = self.inner.read_frame(frame_idx)?;
        self.next = frame_idx + 1;
        Ok(self.shake(frame_idx, &f)?.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::video::synth::three_objects_scene;

    fn shaken(spec: ShakeSpec) -> ShakenSource {
        ShakenSource::new(Box::new(three_objects_scene(None).source()), spec).unwrap()
    }

    #[test]
    fn every_frame_moves_within_the_amplitude_and_is_deterministic() {
        let s = shaken(ShakeSpec::realistic(7));
        let (w, h) = (s.info.width, s.info.height);
        assert_eq!((w, h), (320 - 52, 240 - 52));
        let mut moved = 0;
        let mut largest = 0f64;
        for k in 1..300 {
            let (a, b) = (s.truth(k - 1), s.truth(k));
            let step = a.max_corner_distance(&b, w, h);
            if step > 0.3 {
                moved += 1;
            }
            largest = largest.max(b.max_corner_distance(&Motion::IDENTITY, w, h));
            // The crop never leaves the source.
            for (x, y) in [(0.0, 0.0), (w as f64 - 1.0, h as f64 - 1.0)] {
                let (sx, sy) = s.pose(k as f64).apply(x, y);
                assert!(sx >= 0.0 && sy >= 0.0 && sx <= 319.0 && sy <= 239.0);
            }
        }
        assert!(moved >= 290, "only {moved} of 299 frames moved");
        assert!(largest > 10.0 && largest < 30.0, "{largest}");
        let again = shaken(ShakeSpec::realistic(7));
        let f = three_objects_scene(None).frame(5);
        assert_eq!(s.shake(5, &f).unwrap().0, again.shake(5, &f).unwrap().0);
        assert_ne!(shaken(ShakeSpec::realistic(8)).truth(5), s.truth(5));
    }

    #[test]
    fn the_truth_maps_the_still_crop_to_the_shaken_frame() {
        // Without blur, flicker and JPEG, a scene point of the still crop is where the truth
        // says in the shaken frame.
        let spec = ShakeSpec {
            exposure: 0.0,
            flicker: 0.0,
            jpeg_quality: None,
            ..ShakeSpec::realistic(3)
        };
        let s = shaken(spec.clone());
        let still = shaken(spec.still());
        let f = three_objects_scene(None).frame(0);
        let (a, _) = still.shake(0, &f).unwrap();
        let (b, _) = s.shake(40, &f).unwrap();
        let m = s.truth(40);
        let mut err = 0.0;
        let mut n = 0.0;
        for y in (30..150).step_by(7) {
            for x in (30..200).step_by(7) {
                let (fx, fy) = m.apply(x as f64, y as f64);
                let (fx, fy) = (fx.round() as usize, fy.round() as usize);
                err += (f64::from(a.pixel(x, y)[0]) - f64::from(b.pixel(fx, fy)[0])).abs();
                n += 1.0;
            }
        }
        // The texture is rough: rounding to the nearest pixel leaves a few grey levels.
        assert!(err / n < 12.0, "mean difference {}", err / n);
        // Labels go the same way.
        let mut lab = vec![0u8; 320 * 240];
        lab[100 * 320 + 150] = 255;
        let warped = s.warp_labels(40, &lab).unwrap();
        let at = warped.iter().position(|&v| v == 255).unwrap();
        let (lx, ly) = ((at % s.info.width) as f64, (at / s.info.width) as f64);
        let (tx, ty) = m.apply(150.0 - 26.0, 100.0 - 26.0);
        assert!((lx - tx).abs() <= 1.0 && (ly - ty).abs() <= 1.0);
    }

    #[test]
    fn bad_specs_are_refused() {
        let src = || Box::new(three_objects_scene(None).source()) as Box<dyn FrameSource>;
        let mut spec = ShakeSpec::realistic(1);
        spec.amplitude = 40.0;
        assert!(ShakenSource::new(src(), spec).is_err());
        let mut spec = ShakeSpec::realistic(1);
        spec.margin = 200;
        assert!(ShakenSource::new(src(), spec).is_err());
        let mut spec = ShakeSpec::realistic(1);
        spec.jpeg_quality = Some(0);
        assert!(ShakenSource::new(src(), spec).is_err());
    }
}
