//! The initial mean and std images: the per-pixel, per-channel median of the init frames and
//! the mean absolute deviation from it, by a bitwise selection in integers.

/// Channel values per block of the median's bitwise selection (fits in L1 with 100 frames).
const MEDIAN_BLOCK: usize = 64;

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
    if n.is_multiple_of(2) {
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

pub(super) fn median_range(frames: &[&[u8]], base: usize, mean: &mut [f32], std: &mut [f32]) {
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

/// [`median_range`] with the lanes in AVX2 registers, 32 channel values at a time: the same
/// integer selection and sums written out in intrinsics (the compiler's own vectorisation of
/// [`median_block`] takes about seven times the instructions), so the results are the same
/// bits. Up to 255 frames (counts stay bytes); more go to [`median_range`].
///
/// # Safety
///
/// The CPU must have AVX2 (`is_x86_feature_detected!("avx2")`). Nothing else: the lengths are
/// checked here (frames shorter than `base + mean.len()` go to [`median_range`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn median_range_avx2(
    frames: &[&[u8]],
    base: usize,
    mean: &mut [f32],
    std: &mut [f32],
) {
    let n = frames.len();
    if n == 0 || n > 255 {
        return median_range(frames, base, mean, std);
    }
    let len = mean.len().min(std.len());
    if frames.iter().any(|f| f.len() < base + len) {
        return median_range(frames, base, mean, std);
    }
    let mut i = 0;
    while i + 32 <= len {
        // SAFETY: AVX2 is there (this function's contract); there are 1 to 255 frames, each
        // holding `base + len` ≥ `base + i + 32` bytes (checked above).
        let (m, d) = unsafe { avx2_median::block32(frames, base + i) };
        for l in 0..32 {
            mean[i + l] = f32::from(m[l]) * 0.5;
            std[i + l] = d[l] as f32 * 0.5 / n as f32;
        }
        i += 32;
    }
    median_range(frames, base + i, &mut mean[i..len], &mut std[i..len]);
}

#[cfg(target_arch = "x86_64")]
mod avx2_median {
    use std::arch::x86_64::*;

    /// Unsigned byte `a ≤ b` in every lane.
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn le_u8(a: __m256i, b: __m256i) -> __m256i {
        _mm256_cmpeq_epi8(_mm256_max_epu8(a, b), b)
    }

    /// Twice the median (a + b of the two middle values) and Σ|2v − (a + b)| of the 32
    /// channel values at `off` of every frame.
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2, there must be 1 to 255 frames, and every frame must hold at
    /// least `off + 32` bytes (32 bytes are read at `off` of each).
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn block32(frames: &[&[u8]], off: usize) -> ([u16; 32], [u32; 32]) {
        // SAFETY: for the whole body. AVX2 is there, and every load reads the 32 bytes at `off`
        // of a frame, which holds them (the contract above); each store writes 16 lanes into
        // the first or the second half of a local array of 32; `le_u8` needs AVX2 only.
        unsafe {
            let n = frames.len();
            let k = ((n - 1) / 2) as u8;
            let load = |f: &&[u8]| _mm256_loadu_si256(f.as_ptr().add(off).cast());
            let ones = _mm256_set1_epi8(-1);
            let kv = _mm256_set1_epi8(k as i8);
            // The k-th smallest: the largest t with #(v < t) ≤ k, bit by bit from the top.
            let mut cand = _mm256_setzero_si256();
            for bit in (0..8).rev() {
                let trial = _mm256_or_si256(cand, _mm256_set1_epi8((1u8 << bit) as i8));
                let mut cnt = _mm256_setzero_si256();
                for f in frames {
                    // v < trial ⇔ not (trial ≤ v)
                    let ge = le_u8(trial, load(f));
                    cnt = _mm256_sub_epi8(cnt, _mm256_xor_si256(ge, ones));
                }
                cand = _mm256_blendv_epi8(cand, trial, le_u8(cnt, kv));
            }
            let mut second = cand;
            if n.is_multiple_of(2) {
                let mut le = _mm256_setzero_si256();
                let mut min_gt = ones; // 255
                for f in frames {
                    let v = load(f);
                    let not_gt = le_u8(v, cand);
                    le = _mm256_sub_epi8(le, not_gt);
                    min_gt = _mm256_min_epu8(min_gt, _mm256_or_si256(v, not_gt));
                }
                let k1 = _mm256_set1_epi8((k + 1) as i8);
                second = _mm256_blendv_epi8(cand, min_gt, le_u8(le, k1));
            }
            let widen = |v: __m256i| {
                (
                    _mm256_cvtepu8_epi16(_mm256_castsi256_si128(v)),
                    _mm256_cvtepu8_epi16(_mm256_extracti128_si256::<1>(v)),
                )
            };
            let (c0, c1) = widen(cand);
            let (s0, s1) = widen(second);
            let (t0, t1) = (_mm256_add_epi16(c0, s0), _mm256_add_epi16(c1, s1));
            // Σ|2v − t|: each term ≤ 510, so 128 frames fit a u16 lane; summed in u32 after.
            let mut dev = [0u32; 32];
            for chunk in frames.chunks(128) {
                let (mut d0, mut d1) = (_mm256_setzero_si256(), _mm256_setzero_si256());
                for f in chunk {
                    let (v0, v1) = widen(load(f));
                    let (v0, v1) = (_mm256_add_epi16(v0, v0), _mm256_add_epi16(v1, v1));
                    let a0 = _mm256_sub_epi16(_mm256_max_epu16(v0, t0), _mm256_min_epu16(v0, t0));
                    let a1 = _mm256_sub_epi16(_mm256_max_epu16(v1, t1), _mm256_min_epu16(v1, t1));
                    d0 = _mm256_add_epi16(d0, a0);
                    d1 = _mm256_add_epi16(d1, a1);
                }
                let mut part = [0u16; 32];
                _mm256_storeu_si256(part.as_mut_ptr().cast(), d0);
                _mm256_storeu_si256(part.as_mut_ptr().add(16).cast(), d1);
                for (d, p) in dev.iter_mut().zip(part) {
                    *d += u32::from(p);
                }
            }
            let mut twice = [0u16; 32];
            _mm256_storeu_si256(twice.as_mut_ptr().cast(), t0);
            _mm256_storeu_si256(twice.as_mut_ptr().add(16).cast(), t1);
            (twice, dev)
        }
    }
}
