//! The paper's adaptive background model (§1).
//!
//! - Initialisation: the mean image is the per-pixel, per-channel **median** of the first
//!   `init_frames` frames (for an even count, the average of the two middle values, as NumPy's
//!   median); the std image is the per-pixel, per-channel mean of |frame − median| over them.
//! - Foreground (Eq. 1): |I − mean| > c · max(std, min_std) for **any** channel.
//! - Absorption: a per-pixel counter of consecutive foreground frames; a pixel foreground for
//!   more than `absorb_frames` frames is removed from the mask and treated as background.
//! - Update on background pixels (after absorption): mean ← (1−α)·mean + α·I,
//!   std ← (1−α)·std + α·|I − mean| (with the mean before this frame's update).
//!
//! Rows are processed in parallel; every pixel is independent, so the result does not depend
//! on the number of threads. The per-pixel loop has an AVX2 kernel (chosen at run time) and a
//! portable one; the median is a bitwise selection in integers. Both give bit-identical values
//! to the straightforward formulation (sorting, one pixel at a time), which the tests keep as the
//! reference.
//!
//! Beyond the paper, `half_precision` keeps the mean and std as IEEE 16-bit floats instead of
//! 32-bit ones: the same computations in f32, each stored value rounded (to nearest, ties to
//! even), for half the memory the per-pixel pass reads and writes.
//!
//! Beyond the paper, `match_radius` > 0 ([`neighbour`]) judges each pixel against the model in
//! a small neighbourhood (for the residual misalignment of a stabilised frame; a frame the
//! stabiliser moved judges with at least `stabilized_match_radius`, see `pipeline::judge`); at 0
//! (the paper's) nothing of it runs.

mod kernel;
mod median;
pub mod neighbour;
pub mod reduced;

use super::bitmask::BitImage;
use crate::image::{ColorImage, Mask};
use crate::params::Params;
use crate::pipeline::shadow::{ShadowRule, FILL_RADIUS};
use crate::{Error, Result};
pub use kernel::{has_avx2, F16};
use kernel::{pixels, pixels_scalar, Cell, Consts, Out};
use median::median_range;
#[cfg(target_arch = "x86_64")]
use median::median_range_avx2;
use rayon::prelude::*;
use std::borrow::Cow;

/// Rows per parallel work item.
const ROWS_PER_TASK: usize = 16;

/// The per-pixel state of the model.
#[derive(Clone)]
pub struct BackgroundModel {
    pub width: usize,
    pub height: usize,
    /// Mean and std-dev images.
    state: State,
    /// Consecutive foreground frames per pixel.
    pub counter: Vec<u16>,
    /// With `model_scale` 2: frames are judged at half their size ([`reduced`]); `width` and
    /// `height` are the model's, this the frames'.
    reduced: Option<Box<reduced::Reduced>>,
}

/// The mean image (`height * width * 3`, BGR) and the std-dev image (mean absolute deviation,
/// same layout), as 32-bit or 16-bit floats.
#[derive(Clone)]
enum State {
    F32 { mean: Vec<f32>, std: Vec<f32> },
    F16 { mean: Vec<F16>, std: Vec<F16> },
}

/// Runs `$body` with `$mean` and `$std` bound to the state's slices, whatever their cell type.
macro_rules! with_cells {
    ($state:expr, |$mean:ident, $std:ident| $body:expr) => {
        match $state {
            State::F32 {
                mean: $mean,
                std: $std,
            } => $body,
            State::F16 {
                mean: $mean,
                std: $std,
            } => $body,
        }
    };
}

impl std::fmt::Debug for BackgroundModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "BackgroundModel({}x{})", self.width, self.height)
    }
}

/// The per-value median (NumPy's convention) of one-channel planes of equal length, by the
/// same bitwise selection as the model's initialisation.
pub fn median_plane(planes: &[&[u8]]) -> Result<Vec<f32>> {
    let len = planes.first().map_or(0, |p| p.len());
    if planes.is_empty() || planes.iter().any(|p| p.len() != len) {
        return Err(Error::Invalid(
            "median of no planes, or of planes of different sizes".into(),
        ));
    }
    if planes.len() > usize::from(u16::MAX) {
        return Err(Error::Invalid("too many planes for a median".into()));
    }
    let (mut mean, mut std) = (vec![0f32; len], vec![0f32; len]);
    let chunk = 4096;
    mean.par_chunks_mut(chunk)
        .zip(std.par_chunks_mut(chunk))
        .enumerate()
        .for_each(|(task, (mean, std))| median_range(planes, task * chunk, mean, std));
    Ok(mean)
}

impl BackgroundModel {
    /// Builds the model from the initialisation frames (all of the same size, at least one).
    pub fn from_frames(frames: &[ColorImage], params: &Params) -> Result<Self> {
        let first = frames
            .first()
            .ok_or_else(|| Error::Invalid("no frames to build the background from".into()))?;
        let (width, height) = (first.width, first.height);
        if frames
            .iter()
            .any(|f| f.width != width || f.height != height)
        {
            return Err(Error::Invalid(
                "initialisation frames differ in size".into(),
            ));
        }
        if frames.len() > usize::from(u16::MAX) {
            return Err(Error::Invalid(format!(
                "{} initialisation frames is more than supported",
                frames.len()
            )));
        }
        let len = width * height * 3;
        let data: Vec<&[u8]> = frames.iter().map(|f| &f.data[..len]).collect();
        let mut mean = vec![0f32; len];
        let mut std = vec![0f32; len];
        let chunk = width * 3 * ROWS_PER_TASK;
        let avx2 = has_avx2();
        mean.par_chunks_mut(chunk)
            .zip(std.par_chunks_mut(chunk))
            .enumerate()
            .for_each(|(task, (mean, std))| {
                let base = task * chunk;
                #[cfg(target_arch = "x86_64")]
                if avx2 {
                    // SAFETY: the CPU has AVX2.
                    unsafe { median_range_avx2(&data, base, mean, std) };
                    return;
                }
                let _ = avx2;
                median_range(&data, base, mean, std);
            });
        Ok(Self::from_parts(
            width,
            height,
            mean,
            std,
            params.half_precision,
        ))
    }

    /// A model of the given mean and std images (`width * height * 3` values each, BGR) and
    /// counters at 0; with `half`, kept as 16-bit floats (rounded).
    pub fn from_parts(
        width: usize,
        height: usize,
        mean: Vec<f32>,
        std: Vec<f32>,
        half: bool,
    ) -> Self {
        assert!(mean.len() == width * height * 3 && std.len() == mean.len());
        let state = if half {
            let narrow = |v: Vec<f32>| v.par_iter().map(|&x| F16::put(x)).collect();
            State::F16 {
                mean: narrow(mean),
                std: narrow(std),
            }
        } else {
            State::F32 { mean, std }
        };
        Self {
            width,
            height,
            state,
            counter: vec![0; width * height],
            reduced: None,
        }
    }

    /// [`BackgroundModel::from_frames`] on the frames at half their width and height
    /// ([`reduced`]): a model that judges frames of their size at half of it. Frames under 2
    /// pixels wide or high: a model at their size.
    pub fn from_frames_halved(frames: &[ColorImage], params: &Params) -> Result<Self> {
        let Some(first) = frames.first() else {
            return Self::from_frames(frames, params);
        };
        let (width, height) = (first.width, first.height);
        if width < 2
            || height < 2
            || frames
                .iter()
                .any(|f| (f.width, f.height) != (width, height))
        {
            return Self::from_frames(frames, params);
        }
        let small: Vec<ColorImage> = frames
            .iter()
            .map(|f| {
                let mut s = ColorImage::new(width / 2, height / 2);
                reduced::halve_into(f, &mut s).map(|()| s)
            })
            .collect::<Result<_>>()?;
        let mut m = Self::from_frames(&small, params)?;
        m.reduced = Some(Box::new(reduced::Reduced::new(width, height)));
        Ok(m)
    }

    /// The size of the frames this model judges (its own, or twice it with
    /// [`BackgroundModel::from_frames_halved`]).
    pub fn frame_size(&self) -> (usize, usize) {
        match &self.reduced {
            Some(r) => (r.width, r.height),
            None => (self.width, self.height),
        }
    }

    /// Whether it judges frames at half their size.
    pub fn is_halved(&self) -> bool {
        self.reduced.is_some()
    }

    /// Whether the mean and std are kept as 16-bit floats.
    pub fn is_half(&self) -> bool {
        matches!(self.state, State::F16 { .. })
    }

    /// This model with its mean and std kept as 16-bit floats (`half`) or 32-bit ones
    /// (values rounded when narrowed; the counters kept).
    pub fn with_precision(&self, half: bool) -> Self {
        if half == self.is_half() {
            return self.clone();
        }
        let mut m = Self::from_parts(
            self.width,
            self.height,
            self.mean().into_owned(),
            self.std().into_owned(),
            half,
        );
        m.counter = self.counter.clone();
        m.reduced = self.reduced.clone();
        m
    }

    /// The mean image as f32 (`height * width * 3`, BGR).
    pub fn mean(&self) -> Cow<'_, [f32]> {
        match &self.state {
            State::F32 { mean, .. } => Cow::Borrowed(mean),
            State::F16 { mean, .. } => Cow::Owned(widen(mean)),
        }
    }

    /// [`BackgroundModel::mean`] into `out` (its allocation reused: no new buffer to fault in).
    pub fn mean_into(&self, out: &mut Vec<f32>) {
        match &self.state {
            State::F32 { mean, .. } => out.clone_from(mean),
            State::F16 { mean, .. } => {
                out.resize(mean.len(), 0.0);
                widen_into(mean, out);
            }
        }
    }

    /// This model becomes a copy of `other` (as `clone`, its buffers reused).
    pub fn copy_from(&mut self, other: &Self) {
        self.width = other.width;
        self.height = other.height;
        match (&mut self.state, &other.state) {
            (State::F32 { mean, std }, State::F32 { mean: m, std: s }) => {
                mean.clone_from(m);
                std.clone_from(s);
            }
            (State::F16 { mean, std }, State::F16 { mean: m, std: s }) => {
                mean.clone_from(m);
                std.clone_from(s);
            }
            (state, other) => *state = other.clone(),
        }
        self.counter.clone_from(&other.counter);
        self.reduced.clone_from(&other.reduced);
    }

    /// The std-dev image as f32 (same layout).
    pub fn std(&self) -> Cow<'_, [f32]> {
        match &self.state {
            State::F32 { std, .. } => Cow::Borrowed(std),
            State::F16 { std, .. } => Cow::Owned(widen(std)),
        }
    }

    /// Judges one frame: returns its foreground mask (after absorption) and updates the model.
    pub fn apply(&mut self, frame: &ColorImage, params: &Params) -> Result<Mask> {
        self.check_frame(frame)?;
        let mut mask = Mask::new(self.width, self.height);
        self.apply_into(frame, params, &mut mask)?;
        Ok(mask)
    }

    fn check_frame(&self, frame: &ColorImage) -> Result<()> {
        if frame.width != self.width
            || frame.height != self.height
            || frame.data.len() != self.width * self.height * 3
        {
            return Err(Error::Invalid(format!(
                "frame is {}x{}, the background model is {}x{}",
                frame.width, frame.height, self.width, self.height
            )));
        }
        Ok(())
    }

    /// `f` on the model as f32 (a 16-bit model is widened, then narrowed back: each value
    /// `f` changed is rounded, the others come back as they were).
    fn with_f32_state<R>(&mut self, f: impl FnOnce(neighbour::ModelState<'_>) -> R) -> R {
        let (width, height) = (self.width, self.height);
        match &mut self.state {
            State::F32 { mean, std } => f(neighbour::ModelState {
                width,
                height,
                mean,
                std,
                counter: &mut self.counter,
            }),
            State::F16 { mean, std } => {
                let (mut m, mut s) = (widen(mean), widen(std));
                let r = f(neighbour::ModelState {
                    width,
                    height,
                    mean: &mut m,
                    std: &mut s,
                    counter: &mut self.counter,
                });
                *mean = m.par_iter().map(|&x| F16::put(x)).collect();
                *std = s.par_iter().map(|&x| F16::put(x)).collect();
                r
            }
        }
    }

    fn consts(params: &Params) -> Consts {
        Consts {
            c: params.c as f32,
            min_std: params.min_std as f32,
            alpha: params.alpha as f32,
            absorb: params.absorb_frames.min(u32::from(u16::MAX - 1)) as u16,
            shadow: None,
        }
    }

    /// [`BackgroundModel::apply`] into a mask of the model's size (every byte is written).
    pub fn apply_into(
        &mut self,
        frame: &ColorImage,
        params: &Params,
        mask: &mut Mask,
    ) -> Result<()> {
        self.check_frame(frame)?;
        if mask.width != self.width
            || mask.height != self.height
            || mask.data.len() != self.width * self.height
        {
            return Err(Error::Invalid(
                "mask size differs from the background model's".into(),
            ));
        }
        let k = Self::consts(params);
        let radius = params.match_radius;
        if radius > 0 {
            self.with_f32_state(|state| {
                neighbour::apply(state, frame, &k, radius as usize, &mut mask.data)
            });
            return Ok(());
        }
        let px = self.width * ROWS_PER_TASK;
        let counter = &mut self.counter;
        with_cells!(&mut self.state, |mean, std| {
            mask.data
                .par_chunks_mut(px)
                .zip(counter.par_chunks_mut(px))
                .zip(mean.par_chunks_mut(px * 3))
                .zip(std.par_chunks_mut(px * 3))
                .zip(frame.data.par_chunks(px * 3))
                .for_each(|((((mask, counter), mean), std), img)| {
                    pixels(&k, img, mean, std, counter, Out::Bytes(mask))
                })
        });
        Ok(())
    }

    /// [`BackgroundModel::apply`] with the mask packed one bit per pixel (what detection works
    /// on; this skips writing and re-reading a byte per pixel).
    pub fn apply_bits(
        &mut self,
        frame: &ColorImage,
        params: &Params,
        bits: &mut BitImage,
    ) -> Result<()> {
        self.apply_bits_shadowed(frame, params, bits, None)
    }

    /// [`BackgroundModel::apply_bits`], then cast-shadow suppression by `shadow` on the mask
    /// (the same as [`crate::pipeline::shadow::suppress`] after it, done in the same pass over
    /// the pixels when the per-pixel kernel runs), then the shadow-like pixels enclosed by what
    /// remains given back ([`crate::pipeline::shadow::fill_enclosed`]).
    pub fn apply_bits_shadowed(
        &mut self,
        frame: &ColorImage,
        params: &Params,
        bits: &mut BitImage,
        shadow: Option<&ShadowRule>,
    ) -> Result<()> {
        let Some(mut r) = self.reduced.take() else {
            return self.judge_bits(frame, params, bits, shadow, FILL_RADIUS);
        };
        let out = if (frame.width, frame.height) != (r.width, r.height) {
            Err(Error::Invalid(format!(
                "frame is {}x{}, the background model judges {}x{}",
                frame.width, frame.height, r.width, r.height
            )))
        } else {
            // The filling's element at the frame's scale, as at full size.
            let radius = (FILL_RADIUS / 2).max(1);
            let judged = reduced::halve_into(frame, &mut r.frame)
                .and_then(|()| self.judge_bits(&r.frame, params, &mut r.bits, shadow, radius));
            judged.map(|()| reduced::double_into(&r.bits, r.width, r.height, bits))
        };
        self.reduced = Some(r);
        out
    }

    /// [`BackgroundModel::apply_bits_shadowed`] on a frame of the model's own size, the
    /// enclosed shadow filled with an element of radius `fill_radius`.
    fn judge_bits(
        &mut self,
        frame: &ColorImage,
        params: &Params,
        bits: &mut BitImage,
        shadow: Option<&ShadowRule>,
        fill_radius: u32,
    ) -> Result<()> {
        self.check_frame(frame)?;
        let (w, h) = (self.width, self.height);
        bits.reset(w, h);
        if w == 0 || h == 0 {
            return Ok(());
        }
        let mut k = Self::consts(params);
        let radius = params.match_radius;
        if radius > 0 {
            let mut mask = Mask::new(w, h);
            self.with_f32_state(|state| {
                neighbour::apply(state, frame, &k, radius as usize, &mut mask.data)
            });
            bits.pack(&mask);
            if let Some(rule) = shadow {
                crate::pipeline::shadow::suppress(bits, frame, &self.mean(), rule)?;
                self.fill_enclosed_with(bits, params, fill_radius)?;
            }
            return Ok(());
        }
        k.shadow = shadow.copied();
        let words = bits.words;
        let counter = &mut self.counter;
        with_cells!(&mut self.state, |mean, std| {
            bits.data
                .par_chunks_mut(words * ROWS_PER_TASK)
                .zip(counter.par_chunks_mut(w * ROWS_PER_TASK))
                .zip(mean.par_chunks_mut(w * 3 * ROWS_PER_TASK))
                .zip(std.par_chunks_mut(w * 3 * ROWS_PER_TASK))
                .zip(frame.data.par_chunks(w * 3 * ROWS_PER_TASK))
                .for_each(|((((bits, counter), mean), std), img)| {
                    for ((((b, c), m), s), i) in bits
                        .chunks_exact_mut(words)
                        .zip(counter.chunks_exact_mut(w))
                        .zip(mean.chunks_exact_mut(w * 3))
                        .zip(std.chunks_exact_mut(w * 3))
                        .zip(img.chunks_exact(w * 3))
                    {
                        pixels(&k, i, m, s, c, Out::Bits(b));
                    }
                })
        });
        if shadow.is_some() {
            self.fill_enclosed_with(bits, params, fill_radius)?;
        }
        Ok(())
    }

    /// [`crate::pipeline::shadow::fill_enclosed`] on a mask this model has just written (its
    /// counters tell which pixels were foreground before the shadow rule).
    pub fn fill_enclosed_shadow(&self, bits: &mut BitImage, params: &Params) -> Result<u64> {
        self.fill_enclosed_with(bits, params, FILL_RADIUS)
    }

    fn fill_enclosed_with(&self, bits: &mut BitImage, params: &Params, radius: u32) -> Result<u64> {
        let absorb = params.absorb_frames.min(u32::from(u16::MAX - 1)) as u16;
        crate::pipeline::shadow::fill_enclosed(
            bits,
            &self.counter,
            absorb,
            radius,
            &mut Default::default(),
            &mut BitImage::default(),
        )
    }

    /// [`BackgroundModel::apply_bits`] on a frame of which only the pixels in `spans` have data
    /// (per row, the pixels `[x0, x1)`; a stabilised frame's border has none): the others are
    /// never foreground and leave the model (mean, std, counter) as it was. With `learn` false
    /// (a frame whose motion could not be estimated) the frame is judged but the model is not
    /// updated anywhere (mean, std and counters stay).
    pub fn apply_bits_within(
        &mut self,
        frame: &ColorImage,
        params: &Params,
        bits: &mut BitImage,
        spans: &[(usize, usize)],
        learn: bool,
    ) -> Result<()> {
        if !learn {
            let counter = self.counter.clone();
            let frozen = Params {
                alpha: 0.0,
                ..params.clone()
            };
            let r = self.apply_bits_within(frame, &frozen, bits, spans, true);
            self.counter = counter;
            return r;
        }
        let (w, h) = (self.width, self.height);
        if spans.len() != h {
            return Err(Error::Invalid(format!(
                "{} row spans for a background of {h} rows",
                spans.len()
            )));
        }
        let outside = |y: usize| {
            let (x0, x1) = spans[y];
            let x1 = x1.min(w);
            (0..x0.min(x1)).chain(x1..w)
        };
        // The state of the pixels without data, put back after the update.
        let pixels: Vec<usize> = (0..h)
            .flat_map(|y| outside(y).map(move |x| y * w + x))
            .collect();
        let saved = self.save_pixels(&pixels);
        self.apply_bits(frame, params, bits)?;
        self.restore_pixels(&pixels, &saved);
        for &p in &pixels {
            let (x, y) = (p % w, p / w);
            bits.data[y * bits.words + x / 64] &= !(1u64 << (x % 64));
        }
        Ok(())
    }

    /// The mean, std and counter of `pixels`, as stored.
    fn save_pixels(&self, pixels: &[usize]) -> Saved {
        let counter = pixels.iter().map(|&p| self.counter[p]).collect();
        let cells = match &self.state {
            State::F32 { mean, std } => SavedCells::F32(save_cells(mean, std, pixels)),
            State::F16 { mean, std } => SavedCells::F16(save_cells(mean, std, pixels)),
        };
        Saved { cells, counter }
    }

    /// Puts back what [`Self::save_pixels`] took from the same `pixels`.
    fn restore_pixels(&mut self, pixels: &[usize], saved: &Saved) {
        match (&mut self.state, &saved.cells) {
            (State::F32 { mean, std }, SavedCells::F32(v)) => restore_cells(mean, std, pixels, v),
            (State::F16 { mean, std }, SavedCells::F16(v)) => restore_cells(mean, std, pixels, v),
            _ => unreachable!("the precision of a model does not change"),
        }
        for (&p, &c) in pixels.iter().zip(&saved.counter) {
            self.counter[p] = c;
        }
    }

    /// The same as [`BackgroundModel::apply`] with the portable per-pixel loop only, on one
    /// thread (for tests and benchmarks of the vector kernel).
    pub fn apply_portable(&mut self, frame: &ColorImage, params: &Params) -> Result<Mask> {
        self.check_frame(frame)?;
        let mut mask = Mask::new(self.width, self.height);
        let k = Self::consts(params);
        let counter = &mut self.counter;
        with_cells!(&mut self.state, |mean, std| pixels_scalar(
            &k,
            &frame.data,
            mean,
            std,
            counter,
            &mut Out::Bytes(&mut mask.data),
            0,
        ));
        Ok(mask)
    }
}

#[cfg(test)]
impl BackgroundModel {
    /// The portable loop alone, with the constants `k`, into bytes.
    fn portable_with(&mut self, k: &Consts, frame: &ColorImage, out: &mut [u8]) {
        let counter = &mut self.counter;
        with_cells!(&mut self.state, |mean, std| pixels_scalar(
            k,
            &frame.data,
            mean,
            std,
            counter,
            &mut Out::Bytes(out),
            0,
        ));
    }
}

/// 16-bit cells as f32.
fn widen(v: &[F16]) -> Vec<f32> {
    let mut out = vec![0.0; v.len()];
    widen_into(v, &mut out);
    out
}

/// `src` as f32 into `out` (the same length), in parallel blocks, each converted by `half`'s
/// slice conversion (F16C's vector instructions where the processor has them). Exact: every
/// binary16 value is an f32.
fn widen_into(src: &[F16], out: &mut [f32]) {
    const BLOCK: usize = 1 << 14;
    out.par_chunks_mut(BLOCK)
        .zip(src.par_chunks(BLOCK))
        .for_each(|(o, s)| {
            // SAFETY: `F16` is `repr(transparent)` over `u16`, as `half::f16` is: the two
            // slices have the same layout; `s` is only read while borrowed here.
            let halves: &[half::f16] =
                unsafe { std::slice::from_raw_parts(s.as_ptr().cast::<half::f16>(), s.len()) };
            half::slice::HalfFloatSliceExt::convert_to_f32_slice(halves, o);
        });
}

/// Saved pixel state of [`BackgroundModel::save_pixels`].
struct Saved {
    cells: SavedCells,
    counter: Vec<u16>,
}

enum SavedCells {
    F32(Vec<[f32; 6]>),
    F16(Vec<[F16; 6]>),
}

fn save_cells<C: Cell>(mean: &[C], std: &[C], pixels: &[usize]) -> Vec<[C; 6]> {
    pixels
        .iter()
        .map(|&p| {
            let (m, s) = (&mean[p * 3..p * 3 + 3], &std[p * 3..p * 3 + 3]);
            [m[0], m[1], m[2], s[0], s[1], s[2]]
        })
        .collect()
}

fn restore_cells<C: Cell>(mean: &mut [C], std: &mut [C], pixels: &[usize], saved: &[[C; 6]]) {
    for (&p, v) in pixels.iter().zip(saved) {
        mean[p * 3..p * 3 + 3].copy_from_slice(&v[..3]);
        std[p * 3..p * 3 + 3].copy_from_slice(&v[3..]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grey(w: usize, h: usize, values: &[u8]) -> ColorImage {
        let mut img = ColorImage::new(w, h);
        for (i, &v) in values.iter().enumerate() {
            img.data[i * 3..i * 3 + 3].copy_from_slice(&[v, v, v]);
        }
        img
    }

    /// A small deterministic generator for test data.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        fn byte(&mut self) -> u8 {
            (self.next() >> 24) as u8
        }
    }

    /// The reference initialisation: sort each pixel-channel's values (as before the bitwise
    /// selection).
    fn reference_model(frames: &[ColorImage]) -> (Vec<f32>, Vec<f32>) {
        let len = frames[0].data.len();
        let n = frames.len();
        let (mut mean, mut std) = (vec![0f32; len], vec![0f32; len]);
        for i in 0..len {
            let mut v: Vec<u8> = frames.iter().map(|f| f.data[i]).collect();
            v.sort_unstable();
            let m = if n % 2 == 1 {
                f32::from(v[n / 2])
            } else {
                (f32::from(v[n / 2 - 1]) + f32::from(v[n / 2])) / 2.0
            };
            mean[i] = m;
            std[i] = v.iter().map(|&x| (f32::from(x) - m).abs()).sum::<f32>() / n as f32;
        }
        (mean, std)
    }

    /// Frames whose values cluster (as in video) with outliers, ties and the extremes.
    fn random_frames(rng: &mut Rng, n: usize, w: usize, h: usize) -> Vec<ColorImage> {
        let base: Vec<u8> = (0..w * h * 3).map(|_| rng.byte()).collect();
        (0..n)
            .map(|_| {
                let mut f = ColorImage::new(w, h);
                for (v, &b) in f.data.iter_mut().zip(&base) {
                    *v = match rng.next() % 10 {
                        0 => rng.byte(),
                        1 => 0,
                        2 => 255,
                        _ => b.saturating_add((rng.next() % 7) as u8).saturating_sub(3),
                    };
                }
                f
            })
            .collect()
    }

    #[test]
    fn bitwise_median_is_the_sorted_median_bit_for_bit() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        for &(n, w, h) in &[
            (1, 5, 3),
            (2, 7, 2),
            (3, 30, 3),
            (4, 11, 1),
            (99, 37, 5),
            (100, 40, 6),
            (101, 9, 9),
            (300, 13, 3),
            (256, 22, 3),
            (255, 40, 2),
            (254, 35, 2),
            (128, 33, 2),
            (129, 33, 2),
        ] {
            let frames = random_frames(&mut rng, n, w, h);
            let (mean, std) = reference_model(&frames);
            let m = BackgroundModel::from_frames(&frames, &Params::paper()).unwrap();
            assert_eq!(
                m.mean().iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                mean.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "n {n}"
            );
            assert_eq!(
                m.std().iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                std.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "n {n}"
            );
        }
    }

    /// The model state of the reference loop, in f32.
    #[derive(Clone)]
    struct RefModel {
        mean: Vec<f32>,
        std: Vec<f32>,
        counter: Vec<u16>,
        /// Stored values rounded to binary16.
        half: bool,
    }

    impl RefModel {
        fn of(m: &BackgroundModel) -> Self {
            Self {
                mean: m.mean().into_owned(),
                std: m.std().into_owned(),
                counter: m.counter.clone(),
                half: m.is_half(),
            }
        }
        fn keep(&self, v: f32) -> f32 {
            if self.half {
                half::f16::from_f32(v).to_f32()
            } else {
                v
            }
        }
    }

    /// The per-pixel loop as it was written before the vector kernel (the reference), with
    /// each stored value rounded to binary16 for a half-precision model.
    #[allow(clippy::needless_range_loop)]
    fn reference_apply(m: &mut RefModel, frame: &ColorImage, params: &Params) -> Vec<u8> {
        let c = params.c as f32;
        let min_std = params.min_std as f32;
        let alpha = params.alpha as f32;
        let absorb = params.absorb_frames.min(u32::from(u16::MAX - 1)) as u16;
        let mut mask = vec![0u8; m.counter.len()];
        for p in 0..mask.len() {
            let j = p * 3;
            let mut diff = [0f32; 3];
            let mut fg = false;
            for ch in 0..3 {
                let d = (f32::from(frame.data[j + ch]) - m.mean[j + ch]).abs();
                diff[ch] = d;
                fg |= d > c * m.std[j + ch].max(min_std);
            }
            m.counter[p] = if fg {
                m.counter[p].saturating_add(1)
            } else {
                0
            };
            if fg && m.counter[p] > absorb {
                fg = false;
            }
            if fg {
                mask[p] = 255;
            } else if alpha > 0.0 {
                for ch in 0..3 {
                    let i = f32::from(frame.data[j + ch]);
                    m.mean[j + ch] = m.keep(m.mean[j + ch] + alpha * (i - m.mean[j + ch]));
                    m.std[j + ch] = m.keep(m.std[j + ch] + alpha * (diff[ch] - m.std[j + ch]));
                }
            }
        }
        mask
    }

    fn same_bits(a: &[f32], b: &[f32]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    }

    #[test]
    fn every_kernel_matches_the_reference_loop_bit_for_bit() {
        let mut rng = Rng(12345);
        for &(w, h, alpha, absorb, half) in &[
            (37usize, 5usize, 0.05, 3u32, false),
            (768, 20, 0.05, 15, false),
            (64, 3, 0.0, 2, false),
            (9, 2, 0.3, 1, false),
            (37, 5, 0.05, 3, true),
            (768, 20, 0.05, 15, true),
            (9, 2, 0.3, 1, true),
        ] {
            let params = Params {
                alpha,
                absorb_frames: absorb,
                min_std: 4.0,
                half_precision: half,
                ..Params::paper()
            };
            let init = random_frames(&mut rng, 10, w, h);
            let model = BackgroundModel::from_frames(&init, &params).unwrap();
            assert_eq!(model.is_half(), half);
            let mut a = RefModel::of(&model);
            let (mut b, mut c, mut d) = (model.clone(), model.clone(), model);
            let mut bits = BitImage::default();
            // Frames with moving blobs of strong change, so that counters run up and absorb.
            for t in 0..25 {
                let mut f = random_frames(&mut rng, 1, w, h).remove(0);
                for (i, v) in f.data.iter_mut().enumerate() {
                    // Quiet pixels sit at their mean: whole 8-pixel steps of background (the
                    // kernel's fast path), some right after foreground (counters reset).
                    let quiet = t % 4 == 3 || (t % 4 == 1 && (i / 3) % w < w / 2);
                    if quiet {
                        *v = a.mean[i].round() as u8;
                    } else if (i / 3 + t) % 11 < 4 || (i / 3) % 5 == 0 {
                        *v = v.wrapping_add(120);
                    }
                }
                let want = reference_apply(&mut a, &f, &params);
                assert_eq!(
                    b.apply(&f, &params).unwrap().data,
                    want,
                    "apply, {w}x{h}, frame {t}"
                );
                assert_eq!(
                    c.apply_portable(&f, &params).unwrap().data,
                    want,
                    "portable, {w}x{h}, frame {t}"
                );
                d.apply_bits(&f, &params, &mut bits).unwrap();
                assert_eq!(bits.to_mask().data, want, "bits, {w}x{h}, frame {t}");
                for m in [&b, &c, &d] {
                    assert!(
                        same_bits(&m.mean(), &a.mean),
                        "mean, frame {t}, half {half}"
                    );
                    assert!(same_bits(&m.std(), &a.std), "std, frame {t}, half {half}");
                    assert_eq!(m.counter, a.counter, "counter, frame {t}");
                }
            }
        }
    }

    /// The shadow rule inside the kernel (vector lanes and the scalar tail) clears exactly the
    /// pixels `shadow::suppress` clears after the plain test (then gives back those
    /// `shadow::fill_enclosed` gives back), and leaves the model as it is.
    #[test]
    fn shadow_in_the_kernel_is_suppression_after_it_bit_for_bit() {
        use crate::pipeline::shadow::{fill_enclosed, suppress, ShadowRule, FILL_RADIUS};
        let mut rng = Rng(777);
        let rule = ShadowRule {
            min_brightness: 0.5,
            max_brightness: 0.9,
            max_chroma: 0.06,
        };
        for &(w, h) in &[(37usize, 6usize), (768, 9), (8, 3), (5, 2)] {
            let params = Params {
                min_std: 2.0,
                absorb_frames: 4,
                ..Params::paper()
            };
            let init = random_frames(&mut rng, 9, w, h);
            let model = BackgroundModel::from_frames(&init, &params).unwrap();
            let (mut a, mut b, mut c) = (model.clone(), model.clone(), model);
            let (mut want, mut got) = (BitImage::default(), BitImage::default());
            let (mut cleared, mut kept) = (0u64, 0usize);
            for t in 0..12 {
                // Darker copies of the background (some within the rule, some too dark or
                // too bright or tinted), other colours, and the background itself.
                let mut f = ColorImage::new(w, h);
                for p in 0..w * h {
                    let factor = match (p + t) % 6 {
                        0 | 1 => 0.5 + (rng.next() % 45) as f32 / 100.0,
                        2 => 0.2,
                        _ => 1.0,
                    };
                    let tint = (p + 2 * t) % 9 == 0;
                    for ch in 0..3 {
                        let m = a.mean()[p * 3 + ch];
                        let v = if (p + t) % 6 == 3 {
                            f32::from(rng.byte())
                        } else {
                            m * factor + if tint && ch == 0 { 40.0 } else { 0.0 }
                        };
                        f.data[p * 3 + ch] = v.round().clamp(0.0, 255.0) as u8;
                    }
                }
                a.apply_bits(&f, &params, &mut want).unwrap();
                cleared += suppress(&mut want, &f, &a.mean(), &rule).unwrap();
                // What the rule cleared inside what remains is given back afterwards.
                let mut filled = want.clone();
                fill_enclosed(
                    &mut filled,
                    &a.counter,
                    4,
                    FILL_RADIUS,
                    &mut Default::default(),
                    &mut BitImage::default(),
                )
                .unwrap();
                b.apply_bits_shadowed(&f, &params, &mut got, Some(&rule))
                    .unwrap();
                assert_eq!(
                    got.to_mask().data,
                    filled.to_mask().data,
                    "{w}x{h}, frame {t}"
                );
                kept += want.to_mask().data.iter().filter(|&&v| v != 0).count();
                // The portable loop alone (as on a CPU without AVX2).
                let mut k = BackgroundModel::consts(&params);
                k.shadow = Some(rule);
                let mut bytes = Mask::new(w, h);
                c.portable_with(&k, &f, &mut bytes.data);
                assert_eq!(
                    bytes.data,
                    want.to_mask().data,
                    "portable, {w}x{h}, frame {t}"
                );
                for m in [&b, &c] {
                    assert!(same_bits(&m.mean(), &a.mean()));
                    assert!(same_bits(&m.std(), &a.std()));
                    assert_eq!(m.counter, a.counter, "counter, {w}x{h}, frame {t}");
                }
            }
            assert!(cleared > 0, "{w}x{h}: no pixel was shadow");
            assert!(kept > 0, "{w}x{h}: every foreground pixel was shadow");
        }
    }

    #[test]
    fn pixels_without_data_are_never_foreground_nor_updated() {
        let p = Params {
            c: 2.0,
            min_std: 1.0,
            alpha: 0.5,
            ..Params::paper()
        };
        let mut m = BackgroundModel::from_parts(4, 2, vec![0.0; 24], vec![1.0; 24], false);
        let before = m.clone();
        let img = grey(4, 2, &[50, 50, 50, 50, 1, 1, 1, 1]);
        let mut bits = BitImage::default();
        // Row 0: only x = 1..3 has data; row 1: none.
        m.apply_bits_within(&img, &p, &mut bits, &[(1, 3), (0, 0)], true)
            .unwrap();
        let mask = bits.to_mask();
        assert_eq!(mask.data, vec![0, 255, 255, 0, 0, 0, 0, 0]);
        for px in [0usize, 3, 4, 5, 6, 7] {
            assert_eq!(
                m.mean()[px * 3..px * 3 + 3],
                before.mean()[px * 3..px * 3 + 3]
            );
            assert_eq!(
                m.std()[px * 3..px * 3 + 3],
                before.std()[px * 3..px * 3 + 3]
            );
            assert_eq!(m.counter[px], 0);
        }
        assert_eq!(m.counter[1], 1);
        assert!(m
            .apply_bits_within(&img, &p, &mut bits, &[(0, 4)], true)
            .is_err());
    }

    #[test]
    fn median_and_mean_absolute_deviation() {
        // One pixel over 4 frames: 10, 20, 30, 100 → median 25, MAD (15+5+5+75)/4 = 25.
        let frames: Vec<_> = [10u8, 20, 30, 100]
            .iter()
            .map(|&v| grey(1, 1, &[v]))
            .collect();
        let m = BackgroundModel::from_frames(&frames, &Params::paper()).unwrap();
        assert_eq!(m.mean().to_vec(), vec![25.0; 3]);
        assert_eq!(m.std().to_vec(), vec![25.0; 3]);
        // Odd count: 1, 2, 9 → median 2, MAD (1+0+7)/3.
        let frames: Vec<_> = [9u8, 1, 2].iter().map(|&v| grey(1, 1, &[v])).collect();
        let m = BackgroundModel::from_frames(&frames, &Params::paper()).unwrap();
        assert_eq!(m.mean()[0], 2.0);
        assert!((m.std()[0] - 8.0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn any_channel_test_with_c() {
        let p = Params {
            c: 2.0,
            min_std: 0.0,
            alpha: 0.0,
            ..Params::paper()
        };
        let mut m = BackgroundModel::from_parts(3, 1, vec![100.0; 9], vec![5.0; 9], false);
        let mut img = ColorImage::filled(3, 1, [100, 100, 100]);
        img.set_pixel(0, 0, [100, 111, 100]); // one channel off by 11 > 2·5
        img.set_pixel(1, 0, [110, 110, 110]); // 10 is not > 10
        let mask = m.apply(&img, &p).unwrap();
        assert_eq!(mask.data, vec![255, 0, 0]);
    }

    #[test]
    fn absorption_after_absorb_frames_and_selective_update() {
        let p = Params {
            c: 2.0,
            min_std: 1.0,
            alpha: 0.5,
            absorb_frames: 3,
            ..Params::paper()
        };
        let mut m = BackgroundModel::from_parts(2, 1, vec![0.0; 6], vec![1.0; 6], false);
        let img = grey(2, 1, &[50, 1]);
        // Pixel 0 is foreground for frames 1..=3 and the model does not move there.
        for _ in 0..3 {
            let mask = m.apply(&img, &p).unwrap();
            assert_eq!(mask.data[0], 255);
            assert_eq!(m.mean()[0], 0.0);
        }
        // Pixel 1: |1 − mean| = 1 is not > 2, background: updated every frame.
        // 3 updates of mean towards 1 with α = 0.5: 0.5, 0.75, 0.875.
        assert!((m.mean()[3] - 0.875).abs() < 1e-6, "{}", m.mean()[3]);
        // Frame 4: foreground for more than 3 frames → absorbed, and now updated.
        let mask = m.apply(&img, &p).unwrap();
        assert_eq!(mask.data[0], 0);
        assert_eq!(m.mean()[0], 25.0);
        // std ← 0.5·1 + 0.5·|50 − 0| = 25.5
        assert_eq!(m.std()[0], 25.5);
    }

    #[test]
    fn std_floor_keeps_static_pixels_quiet() {
        let frames: Vec<_> = (0..5).map(|_| grey(1, 1, &[80])).collect();
        let mut p = Params {
            min_std: 2.0,
            ..Params::paper()
        };
        let mut m = BackgroundModel::from_frames(&frames, &p).unwrap();
        assert_eq!(m.std()[0], 0.0);
        assert_eq!(m.apply(&grey(1, 1, &[83]), &p).unwrap().data[0], 0); // 3 < 2.1·2
        p.min_std = 0.0;
        assert_eq!(m.apply(&grey(1, 1, &[81]), &p).unwrap().data[0], 255);
    }

    #[test]
    fn widened_mean_and_reused_copies_are_the_model_exactly() {
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        // Wider than one conversion block (16384 cells), with a partial last block.
        let (w, h) = (181, 37);
        let frames = random_frames(&mut rng, 9, w, h);
        let p = Params::paper();
        for half in [false, true] {
            let model = BackgroundModel::from_frames(&frames, &p)
                .unwrap()
                .with_precision(half);
            // The mean widened into a buffer of another length: bit for bit the cells'.
            let mut into = vec![7.0; 5];
            model.mean_into(&mut into);
            let want: Vec<u32> = model.mean().iter().map(|v| v.to_bits()).collect();
            let got: Vec<u32> = into.iter().map(|v| v.to_bits()).collect();
            assert_eq!(got, want, "half {half}");
            if let State::F16 { mean, .. } = &model.state {
                let each: Vec<u32> = mean.iter().map(|c| c.get().to_bits()).collect();
                assert_eq!(got, each);
            }
            // A copy made over a model that has judged other frames judges as a clone does.
            let mut reused = model.clone();
            for f in &frames[..3] {
                reused.apply(f, &p).unwrap();
            }
            reused.copy_from(&model);
            let mut fresh = model.clone();
            for f in &frames[3..] {
                assert_eq!(reused.apply(f, &p).unwrap(), fresh.apply(f, &p).unwrap());
            }
            assert_eq!(reused.counter, fresh.counter);
            let bits = |m: &BackgroundModel| -> Vec<u32> {
                m.mean()
                    .iter()
                    .chain(m.std().iter())
                    .map(|v| v.to_bits())
                    .collect()
            };
            assert_eq!(bits(&reused), bits(&fresh));
            // Across precisions, copying takes the other's precision.
            let mut other = model.with_precision(!half);
            other.copy_from(&model);
            assert_eq!(other.is_half(), half);
            assert_eq!(bits(&other), bits(&model));
        }
    }
}
