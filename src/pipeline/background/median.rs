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

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn median_range_avx2(
    frames: &[&[u8]],
    base: usize,
    mean: &mut [f32],
    std: &mut [f32],
) {
    median_range(frames, base, mean, std)
}
