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

use super::bitmask::BitImage;
use crate::image::{ColorImage, Mask};
use crate::params::Params;
use crate::{Error, Result};
use rayon::prelude::*;

/// Rows per parallel work item.
const ROWS_PER_TASK: usize = 16;

/// Channel values per block of the median's bitwise selection (fits in L1 with 100 frames).
const MEDIAN_BLOCK: usize = 64;

/// The per-pixel state of the model.
#[derive(Clone)]
pub struct BackgroundModel {
    pub width: usize,
    pub height: usize,
    /// Mean image, `height * width * 3`, BGR.
    pub mean: Vec<f32>,
    /// Std-dev image (mean absolute deviation), same layout.
    pub std: Vec<f32>,
    /// Consecutive foreground frames per pixel.
    pub counter: Vec<u16>,
}

impl std::fmt::Debug for BackgroundModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "BackgroundModel({}x{})", self.width, self.height)
    }
}

/// Median (NumPy's convention for an even count) and mean absolute deviation of the values
/// at `off..off + L` of every frame, for `L` ≤ [`MEDIAN_BLOCK`] lanes at once.
///
/// The median is found by a bitwise selection: the k-th smallest value v of a lane is the
/// largest t with #(values < t) ≤ k, found bit by bit from the top; eight counting passes over
/// the frames, every lane independent (the compiler vectorises the lanes). For an even count
/// the next value is min{v > vₖ} unless #(values ≤ vₖ) > k + 1. All of it is integer
/// arithmetic, and so is the deviation: Σ|2v − (a + b)| is exact, and so is the f32 the
/// reference computes (multiples of ½ below 2²³ are exact in f32, whatever the order of the
/// sum), so the results are bit-identical to sorting.
#[inline(always)]
fn median_block<const L: usize>(frames: &[&[u8]], off: usize, mean: &mut [f32], std: &mut [f32]) {
    let n = frames.len();
    let k = ((n - 1) / 2) as u32;
    let rows = |f: &&[u8]| -> [u8; L] {
        let mut a = [0u8; L];
        a.copy_from_slice(&f[off..off + L]);
        a
    };
    // Counts per lane in u8 over up to 255 frames at a time (so the lanes stay bytes), summed.
    let mut cand = [0u8; L];
    for bit in (0..8).rev() {
        let mut trial = [0u8; L];
        for l in 0..L {
            trial[l] = cand[l] | (1 << bit);
        }
        let mut cnt = [0u32; L];
        for chunk in frames.chunks(255) {
            let mut c8 = [0u8; L];
            for f in chunk {
                let v = rows(f);
                for l in 0..L {
                    c8[l] += u8::from(v[l] < trial[l]);
                }
            }
            for l in 0..L {
                cnt[l] += u32::from(c8[l]);
            }
        }
        for l in 0..L {
            if cnt[l] <= k {
                cand[l] = trial[l];
            }
        }
    }
    // The second middle value (equal to the first for an odd count).
    let mut second = cand;
    if n % 2 == 0 {
        let mut le = [0u32; L];
        let mut min_gt = [255u8; L];
        for chunk in frames.chunks(255) {
            let mut c8 = [0u8; L];
            for f in chunk {
                let v = rows(f);
                for l in 0..L {
                    c8[l] += u8::from(v[l] <= cand[l]);
                    min_gt[l] = min_gt[l].min(if v[l] > cand[l] { v[l] } else { 255 });
                }
            }
            for l in 0..L {
                le[l] += u32::from(c8[l]);
            }
        }
        for l in 0..L {
            if le[l] <= k + 1 {
                second[l] = min_gt[l];
            }
        }
    }
    let mut twice = [0u16; L];
    for l in 0..L {
        twice[l] = u16::from(cand[l]) + u16::from(second[l]);
    }
    // Σ|2v − (a + b)|: each term ≤ 510, so 128 frames fit a u16 lane.
    let mut dev = [0u32; L];
    for chunk in frames.chunks(128) {
        let mut d16 = [0u16; L];
        for f in chunk {
            let v = rows(f);
            for l in 0..L {
                d16[l] += (2 * u16::from(v[l])).abs_diff(twice[l]);
            }
        }
        for l in 0..L {
            dev[l] += u32::from(d16[l]);
        }
    }
    for l in 0..L {
        mean[l] = f32::from(twice[l]) * 0.5;
        std[l] = dev[l] as f32 * 0.5 / n as f32;
    }
}

/// Median and deviation of one channel value, for the tail of a row block.
fn median_one(frames: &[&[u8]], i: usize, mean: &mut f32, std: &mut f32) {
    median_block::<1>(
        frames,
        i,
        std::slice::from_mut(mean),
        std::slice::from_mut(std),
    );
}

fn median_range(frames: &[&[u8]], base: usize, mean: &mut [f32], std: &mut [f32]) {
    let len = mean.len();
    let mut i = 0;
    while i + MEDIAN_BLOCK <= len {
        median_block::<MEDIAN_BLOCK>(
            frames,
            base + i,
            &mut mean[i..i + MEDIAN_BLOCK],
            &mut std[i..i + MEDIAN_BLOCK],
        );
        i += MEDIAN_BLOCK;
    }
    while i < len {
        median_one(frames, base + i, &mut mean[i], &mut std[i]);
        i += 1;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn median_range_avx2(frames: &[&[u8]], base: usize, mean: &mut [f32], std: &mut [f32]) {
    median_range(frames, base, mean, std)
}

/// Whether this CPU runs the AVX2 versions of the per-pixel loops. They compute exactly the
/// same values as the portable ones (integer and IEEE f32 operations only, no fused
/// multiply-add), only faster.
#[inline]
pub fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The constants of the per-pixel test and update, as the f32 values the loops use.
#[derive(Clone, Copy)]
struct Consts {
    c: f32,
    min_std: f32,
    alpha: f32,
    absorb: u16,
}

/// One pixel: the paper's test, absorption and selective update (the reference formulation;
/// the vector kernel computes the same operations in the same order). Returns whether the
/// pixel is foreground (after absorption).
#[inline(always)]
fn pixel(k: &Consts, img: &[u8], mean: &mut [f32], std: &mut [f32], counter: &mut u16) -> bool {
    let mut diff = [0f32; 3];
    let mut fg = false;
    for ch in 0..3 {
        let d = (f32::from(img[ch]) - mean[ch]).abs();
        diff[ch] = d;
        fg |= d > k.c * std[ch].max(k.min_std);
    }
    *counter = if fg { counter.saturating_add(1) } else { 0 };
    if fg && *counter > k.absorb {
        fg = false;
    }
    if !fg && k.alpha > 0.0 {
        for ch in 0..3 {
            let i = f32::from(img[ch]);
            mean[ch] += k.alpha * (i - mean[ch]);
            std[ch] += k.alpha * (diff[ch] - std[ch]);
        }
    }
    fg
}

/// Where a kernel writes the mask: one byte per pixel (0 or 255), or one bit per pixel into
/// the words of one row of a [`BitImage`] (bit `x % 64` of word `x / 64`).
enum Out<'a> {
    Bytes(&'a mut [u8]),
    Bits(&'a mut [u64]),
}

/// A run of pixels, one at a time (portable, and the tail of the vector kernel). `first` is the
/// index, in `out`, of the first pixel.
fn pixels_scalar(
    k: &Consts,
    img: &[u8],
    mean: &mut [f32],
    std: &mut [f32],
    counter: &mut [u16],
    out: &mut Out,
    first: usize,
) {
    for (p, (((img, mean), std), counter)) in img
        .chunks_exact(3)
        .zip(mean.chunks_exact_mut(3))
        .zip(std.chunks_exact_mut(3))
        .zip(counter.iter_mut())
        .enumerate()
    {
        let fg = pixel(k, img, mean, std, counter);
        let x = first + p;
        match out {
            Out::Bytes(m) => m[x] = if fg { 255 } else { 0 },
            Out::Bits(w) => {
                let bit = 1u64 << (x % 64);
                if fg {
                    w[x / 64] |= bit;
                } else {
                    w[x / 64] &= !bit;
                }
            }
        }
    }
}

/// For 12 comparison bits (4 pixels × 3 channels): bit p set when any of bits 3p..3p+3 is.
#[cfg(target_arch = "x86_64")]
static ANY4: [u8; 4096] = {
    let mut t = [0u8; 4096];
    let mut m = 0;
    while m < 4096 {
        let mut p = 0;
        while p < 4 {
            if (m >> (3 * p)) & 7 != 0 {
                t[m] |= 1 << p;
            }
            p += 1;
        }
        m += 1;
    }
    t
};

/// For 8 pixel bits: the 24 channel bits, each pixel's bit copied to its three channels.
#[cfg(target_arch = "x86_64")]
static SPREAD3: [u32; 256] = {
    let mut t = [0u32; 256];
    let mut m = 0;
    while m < 256 {
        let mut p = 0;
        while p < 8 {
            if (m >> p) & 1 != 0 {
                t[m] |= 7 << (3 * p);
            }
            p += 1;
        }
        m += 1;
    }
    t
};

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! The per-pixel loop, 8 pixels (24 channel values) per step, in AVX2.
    use super::{Consts, Out, ANY4, SPREAD3};
    use std::arch::x86_64::*;

    /// Processes `counter.len()` pixels; the same operations as [`super::pixel`]. With
    /// `Out::Bits` the run must start at bit 0 of the row's first word.
    #[target_feature(enable = "avx2")]
    pub unsafe fn pixels(
        k: &Consts,
        img: &[u8],
        mean: &mut [f32],
        std: &mut [f32],
        counter: &mut [u16],
        out: &mut Out,
    ) {
        let n = counter.len();
        assert!(img.len() == 3 * n && mean.len() == 3 * n && std.len() == 3 * n);
        let (kp, bits) = match out {
            Out::Bytes(m) => {
                assert!(m.len() >= n);
                (m.as_mut_ptr(), false)
            }
            Out::Bits(w) => {
                assert!(w.len() * 64 >= n);
                // Little-endian: byte j of the words holds pixels 8j..8j + 8.
                (w.as_mut_ptr().cast::<u8>(), true)
            }
        };
        let c = _mm256_set1_ps(k.c);
        let min_std = _mm256_set1_ps(k.min_std);
        let alpha = _mm256_set1_ps(k.alpha);
        let update = k.alpha > 0.0;
        let abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fff_ffff));
        let absorb = _mm256_set1_epi32(i32::from(k.absorb));
        let sat = _mm256_set1_epi32(i32::from(u16::MAX));
        let one = _mm256_set1_epi32(1);
        // Element e of the 24 (pixel e / 3, channel e % 3) sits in register e / 8, lane e % 8.
        // The any-channel test goes through bits: the 24 comparison bits, three per pixel, are
        // reduced to 8 pixel bits by table, and expanded back to lane masks by testing bits.
        let pixel_bits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
        let element_bits = |r: i32| {
            let b = |l: i32| 1i32 << (8 * r + l);
            _mm256_setr_epi32(b(0), b(1), b(2), b(3), b(4), b(5), b(6), b(7))
        };
        let (eb0, eb1, eb2) = (element_bits(0), element_bits(1), element_bits(2));
        let steps = n / 8;
        let ip = img.as_ptr();
        let mp = mean.as_mut_ptr();
        let sp = std.as_mut_ptr();
        let cp = counter.as_mut_ptr();
        for s in 0..steps {
            let e = s * 24;
            let lo = _mm_loadu_si128(ip.add(e).cast());
            let hi = _mm_loadl_epi64(ip.add(e + 16).cast());
            let v0 = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(lo));
            let v1 = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_srli_si128(lo, 8)));
            let v2 = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(hi));
            let m0 = _mm256_loadu_ps(mp.add(e));
            let m1 = _mm256_loadu_ps(mp.add(e + 8));
            let m2 = _mm256_loadu_ps(mp.add(e + 16));
            let t0 = _mm256_loadu_ps(sp.add(e));
            let t1 = _mm256_loadu_ps(sp.add(e + 8));
            let t2 = _mm256_loadu_ps(sp.add(e + 16));
            let d0 = _mm256_and_ps(_mm256_sub_ps(v0, m0), abs_mask);
            let d1 = _mm256_and_ps(_mm256_sub_ps(v1, m1), abs_mask);
            let d2 = _mm256_and_ps(_mm256_sub_ps(v2, m2), abs_mask);
            // max(std, min_std): std is never NaN, so the operand order does not matter.
            let f0 = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(
                d0,
                _mm256_mul_ps(c, _mm256_max_ps(t0, min_std)),
            ));
            let f1 = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(
                d1,
                _mm256_mul_ps(c, _mm256_max_ps(t1, min_std)),
            ));
            let f2 = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(
                d2,
                _mm256_mul_ps(c, _mm256_max_ps(t2, min_std)),
            ));
            let any = {
                let m = (_mm256_movemask_ps(_mm256_castsi256_ps(f0)) as u32)
                    | (_mm256_movemask_ps(_mm256_castsi256_ps(f1)) as u32) << 8
                    | (_mm256_movemask_ps(_mm256_castsi256_ps(f2)) as u32) << 16;
                u32::from(ANY4[(m & 0xfff) as usize]) | u32::from(ANY4[(m >> 12) as usize]) << 4
            };
            let fg = _mm256_cmpeq_epi32(
                _mm256_and_si256(_mm256_set1_epi32(any as i32), pixel_bits),
                pixel_bits,
            );
            // Counter: +1 (saturating) where foreground, else 0.
            let cnt = _mm256_cvtepu16_epi32(_mm_loadu_si128(cp.add(s * 8).cast()));
            let cnt = _mm256_and_si256(fg, _mm256_min_epi32(_mm256_add_epi32(cnt, one), sat));
            let packed = _mm256_packus_epi32(cnt, cnt); // lanes 0-3 | 0-3, 4-7 | 4-7
            let packed = _mm256_permute4x64_epi64::<0b1000>(packed);
            _mm_storeu_si128(cp.add(s * 8).cast(), _mm256_castsi256_si128(packed));
            // Still foreground after absorption: counter ≤ absorb.
            let fg = _mm256_andnot_si256(_mm256_cmpgt_epi32(cnt, absorb), fg);
            if bits {
                *kp.add(s) = _mm256_movemask_ps(_mm256_castsi256_ps(fg)) as u8;
            } else {
                let m16 = _mm256_packs_epi32(fg, fg);
                let m16 = _mm256_permute4x64_epi64::<0b1000>(m16);
                let m8 = _mm_packs_epi16(_mm256_castsi256_si128(m16), _mm256_castsi256_si128(m16));
                _mm_storel_epi64(kp.add(s * 8).cast(), m8);
            }
            if update {
                let keep = _mm256_set1_epi32(
                    SPREAD3[_mm256_movemask_ps(_mm256_castsi256_ps(fg)) as usize] as i32,
                );
                let e0 = _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(keep, eb0), eb0));
                let e1 = _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(keep, eb1), eb1));
                let e2 = _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(keep, eb2), eb2));
                // mean + α(I − mean), std + α(|I − mean| − std) on background (fg lanes keep).
                let nm0 = _mm256_add_ps(m0, _mm256_mul_ps(alpha, _mm256_sub_ps(v0, m0)));
                let nm1 = _mm256_add_ps(m1, _mm256_mul_ps(alpha, _mm256_sub_ps(v1, m1)));
                let nm2 = _mm256_add_ps(m2, _mm256_mul_ps(alpha, _mm256_sub_ps(v2, m2)));
                let ns0 = _mm256_add_ps(t0, _mm256_mul_ps(alpha, _mm256_sub_ps(d0, t0)));
                let ns1 = _mm256_add_ps(t1, _mm256_mul_ps(alpha, _mm256_sub_ps(d1, t1)));
                let ns2 = _mm256_add_ps(t2, _mm256_mul_ps(alpha, _mm256_sub_ps(d2, t2)));
                _mm256_storeu_ps(mp.add(e), _mm256_blendv_ps(nm0, m0, e0));
                _mm256_storeu_ps(mp.add(e + 8), _mm256_blendv_ps(nm1, m1, e1));
                _mm256_storeu_ps(mp.add(e + 16), _mm256_blendv_ps(nm2, m2, e2));
                _mm256_storeu_ps(sp.add(e), _mm256_blendv_ps(ns0, t0, e0));
                _mm256_storeu_ps(sp.add(e + 8), _mm256_blendv_ps(ns1, t1, e1));
                _mm256_storeu_ps(sp.add(e + 16), _mm256_blendv_ps(ns2, t2, e2));
            }
        }
        let done = steps * 8;
        super::pixels_scalar(
            k,
            &img[done * 3..],
            &mut mean[done * 3..],
            &mut std[done * 3..],
            &mut counter[done..],
            out,
            done,
        );
    }
}

/// A run of pixels with the fastest kernel this CPU has.
fn pixels(
    k: &Consts,
    img: &[u8],
    mean: &mut [f32],
    std: &mut [f32],
    counter: &mut [u16],
    mut out: Out,
) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU has AVX2 (checked just above); the kernel checks the slice lengths.
        unsafe { avx2::pixels(k, img, mean, std, counter, &mut out) };
        return;
    }
    pixels_scalar(k, img, mean, std, counter, &mut out, 0)
}

impl BackgroundModel {
    /// Builds the model from the initialisation frames (all of the same size, at least one).
    pub fn from_frames(frames: &[ColorImage], _params: &Params) -> Result<Self> {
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
        Ok(Self {
            width,
            height,
            mean,
            std,
            counter: vec![0; width * height],
        })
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

    fn consts(params: &Params) -> Consts {
        Consts {
            c: params.c as f32,
            min_std: params.min_std as f32,
            alpha: params.alpha as f32,
            absorb: params.absorb_frames.min(u32::from(u16::MAX - 1)) as u16,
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
        let px = self.width * ROWS_PER_TASK;
        mask.data
            .par_chunks_mut(px)
            .zip(self.counter.par_chunks_mut(px))
            .zip(self.mean.par_chunks_mut(px * 3))
            .zip(self.std.par_chunks_mut(px * 3))
            .zip(frame.data.par_chunks(px * 3))
            .for_each(|((((mask, counter), mean), std), img)| {
                pixels(&k, img, mean, std, counter, Out::Bytes(mask))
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
        self.check_frame(frame)?;
        let (w, h) = (self.width, self.height);
        bits.reset(w, h);
        if w == 0 || h == 0 {
            return Ok(());
        }
        let k = Self::consts(params);
        let words = bits.words;
        bits.data
            .par_chunks_mut(words * ROWS_PER_TASK)
            .zip(self.counter.par_chunks_mut(w * ROWS_PER_TASK))
            .zip(self.mean.par_chunks_mut(w * 3 * ROWS_PER_TASK))
            .zip(self.std.par_chunks_mut(w * 3 * ROWS_PER_TASK))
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
            });
        Ok(())
    }

    /// [`BackgroundModel::apply_bits`] on a frame of which only the pixels in `spans` have data
    /// (per row, the pixels `[x0, x1)`; a stabilised frame's border has none): the others are
    /// never foreground and leave the model (mean, std, counter) as it was.
    pub fn apply_bits_within(
        &mut self,
        frame: &ColorImage,
        params: &Params,
        bits: &mut BitImage,
        spans: &[(usize, usize)],
    ) -> Result<()> {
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
        let mut saved: Vec<(usize, [f32; 6], u16)> = Vec::new();
        for y in 0..h {
            for x in outside(y) {
                let p = y * w + x;
                let (m, s) = (&self.mean[p * 3..p * 3 + 3], &self.std[p * 3..p * 3 + 3]);
                saved.push((p, [m[0], m[1], m[2], s[0], s[1], s[2]], self.counter[p]));
            }
        }
        self.apply_bits(frame, params, bits)?;
        for (p, v, c) in saved {
            self.mean[p * 3..p * 3 + 3].copy_from_slice(&v[..3]);
            self.std[p * 3..p * 3 + 3].copy_from_slice(&v[3..]);
            self.counter[p] = c;
            let (x, y) = (p % w, p / w);
            bits.data[y * bits.words + x / 64] &= !(1u64 << (x % 64));
        }
        Ok(())
    }

    /// The same as [`BackgroundModel::apply`] with the portable per-pixel loop only, on one
    /// thread (for tests and benchmarks of the vector kernel).
    pub fn apply_portable(&mut self, frame: &ColorImage, params: &Params) -> Result<Mask> {
        self.check_frame(frame)?;
        let mut mask = Mask::new(self.width, self.height);
        let k = Self::consts(params);
        pixels_scalar(
            &k,
            &frame.data,
            &mut self.mean,
            &mut self.std,
            &mut self.counter,
            &mut Out::Bytes(&mut mask.data),
            0,
        );
        Ok(mask)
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
        ] {
            let frames = random_frames(&mut rng, n, w, h);
            let (mean, std) = reference_model(&frames);
            let m = BackgroundModel::from_frames(&frames, &Params::default()).unwrap();
            assert_eq!(
                m.mean.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                mean.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "n {n}"
            );
            assert_eq!(
                m.std.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                std.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "n {n}"
            );
        }
    }

    /// The per-pixel loop as it was written before the vector kernel (the reference).
    fn reference_apply(m: &mut BackgroundModel, frame: &ColorImage, params: &Params) -> Vec<u8> {
        let c = params.c as f32;
        let min_std = params.min_std as f32;
        let alpha = params.alpha as f32;
        let absorb = params.absorb_frames.min(u32::from(u16::MAX - 1)) as u16;
        let mut mask = vec![0u8; m.width * m.height];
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
                    m.mean[j + ch] += alpha * (i - m.mean[j + ch]);
                    m.std[j + ch] += alpha * (diff[ch] - m.std[j + ch]);
                }
            }
        }
        mask
    }

    #[test]
    fn every_kernel_matches_the_reference_loop_bit_for_bit() {
        let mut rng = Rng(12345);
        for &(w, h, alpha, absorb) in &[
            (37usize, 5usize, 0.05, 3u32),
            (768, 20, 0.05, 15),
            (64, 3, 0.0, 2),
            (9, 2, 0.3, 1),
        ] {
            let params = Params {
                alpha,
                absorb_frames: absorb,
                min_std: 4.0,
                ..Params::default()
            };
            let init = random_frames(&mut rng, 10, w, h);
            let model = BackgroundModel::from_frames(&init, &params).unwrap();
            let (mut a, mut b, mut c, mut d) = (model.clone(), model.clone(), model.clone(), model);
            let mut bits = BitImage::default();
            // Frames with moving blobs of strong change, so that counters run up and absorb.
            for t in 0..25 {
                let mut f = random_frames(&mut rng, 1, w, h).remove(0);
                for (i, v) in f.data.iter_mut().enumerate() {
                    if (i / 3 + t) % 11 < 4 || (i / 3) % 5 == 0 {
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
                        m.mean
                            .iter()
                            .zip(&a.mean)
                            .all(|(x, y)| x.to_bits() == y.to_bits()),
                        "mean, frame {t}"
                    );
                    assert!(
                        m.std
                            .iter()
                            .zip(&a.std)
                            .all(|(x, y)| x.to_bits() == y.to_bits()),
                        "std, frame {t}"
                    );
                    assert_eq!(m.counter, a.counter, "counter, frame {t}");
                }
            }
        }
    }

    #[test]
    fn pixels_without_data_are_never_foreground_nor_updated() {
        let p = Params {
            c: 2.0,
            min_std: 1.0,
            alpha: 0.5,
            ..Params::default()
        };
        let mut m = BackgroundModel {
            width: 4,
            height: 2,
            mean: vec![0.0; 24],
            std: vec![1.0; 24],
            counter: vec![0; 8],
        };
        let before = m.clone();
        let img = grey(4, 2, &[50, 50, 50, 50, 1, 1, 1, 1]);
        let mut bits = BitImage::default();
        // Row 0: only x = 1..3 has data; row 1: none.
        m.apply_bits_within(&img, &p, &mut bits, &[(1, 3), (0, 0)])
            .unwrap();
        let mask = bits.to_mask();
        assert_eq!(mask.data, vec![0, 255, 255, 0, 0, 0, 0, 0]);
        for px in [0usize, 3, 4, 5, 6, 7] {
            assert_eq!(m.mean[px * 3..px * 3 + 3], before.mean[px * 3..px * 3 + 3]);
            assert_eq!(m.std[px * 3..px * 3 + 3], before.std[px * 3..px * 3 + 3]);
            assert_eq!(m.counter[px], 0);
        }
        assert_eq!(m.counter[1], 1);
        assert!(m.apply_bits_within(&img, &p, &mut bits, &[(0, 4)]).is_err());
    }

    #[test]
    fn median_and_mean_absolute_deviation() {
        // One pixel over 4 frames: 10, 20, 30, 100 → median 25, MAD (15+5+5+75)/4 = 25.
        let frames: Vec<_> = [10u8, 20, 30, 100]
            .iter()
            .map(|&v| grey(1, 1, &[v]))
            .collect();
        let m = BackgroundModel::from_frames(&frames, &Params::default()).unwrap();
        assert_eq!(m.mean, vec![25.0; 3]);
        assert_eq!(m.std, vec![25.0; 3]);
        // Odd count: 1, 2, 9 → median 2, MAD (1+0+7)/3.
        let frames: Vec<_> = [9u8, 1, 2].iter().map(|&v| grey(1, 1, &[v])).collect();
        let m = BackgroundModel::from_frames(&frames, &Params::default()).unwrap();
        assert_eq!(m.mean[0], 2.0);
        assert!((m.std[0] - 8.0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn any_channel_test_with_c() {
        let p = Params {
            c: 2.0,
            min_std: 0.0,
            alpha: 0.0,
            ..Params::default()
        };
        let mut m = BackgroundModel {
            width: 3,
            height: 1,
            mean: vec![100.0; 9],
            std: vec![5.0; 9],
            counter: vec![0; 3],
        };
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
            ..Params::default()
        };
        let mut m = BackgroundModel {
            width: 2,
            height: 1,
            mean: vec![0.0; 6],
            std: vec![1.0; 6],
            counter: vec![0; 2],
        };
        let img = grey(2, 1, &[50, 1]);
        // Pixel 0 is foreground for frames 1..=3 and the model does not move there.
        for _ in 0..3 {
            let mask = m.apply(&img, &p).unwrap();
            assert_eq!(mask.data[0], 255);
            assert_eq!(m.mean[0], 0.0);
        }
        // Pixel 1: |1 − mean| = 1 is not > 2, background: updated every frame.
        // 3 updates of mean towards 1 with α = 0.5: 0.5, 0.75, 0.875.
        assert!((m.mean[3] - 0.875).abs() < 1e-6, "{}", m.mean[3]);
        // Frame 4: foreground for more than 3 frames → absorbed, and now updated.
        let mask = m.apply(&img, &p).unwrap();
        assert_eq!(mask.data[0], 0);
        assert_eq!(m.mean[0], 25.0);
        // std ← 0.5·1 + 0.5·|50 − 0| = 25.5
        assert_eq!(m.std[0], 25.5);
    }

    #[test]
    fn std_floor_keeps_static_pixels_quiet() {
        let frames: Vec<_> = (0..5).map(|_| grey(1, 1, &[80])).collect();
        let mut p = Params {
            min_std: 2.0,
            ..Params::default()
        };
        let mut m = BackgroundModel::from_frames(&frames, &p).unwrap();
        assert_eq!(m.std[0], 0.0);
        assert_eq!(m.apply(&grey(1, 1, &[83]), &p).unwrap().data[0], 0); // 3 < 2.1·2
        p.min_std = 0.0;
        assert_eq!(m.apply(&grey(1, 1, &[81]), &p).unwrap().data[0], 255);
    }
}
