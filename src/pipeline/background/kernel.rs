//! The per-pixel test, absorption and update: the reference formulation ([`pixel`]), the
//! portable loop and the AVX2 kernel, which compute exactly the same values, for a model kept
//! as 32-bit floats or as 16-bit ones ([`Cell`]).

use crate::pipeline::shadow::ShadowRule;

/// Whether this CPU runs the AVX2 versions of the per-pixel loops (AVX2 and F16C, which
/// every AVX2 processor has). They compute exactly the same values as the portable ones
/// (integer and IEEE f32 operations only, no fused multiply-add; f16 rounding to nearest,
/// ties to even), only faster.
#[inline]
pub fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("f16c")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// How the model keeps one mean or std value: every computation is in f32; a 16-bit cell
/// rounds the result it stores (to nearest, ties to even, as F16C's `vcvtps2ph`).
pub(crate) trait Cell: Copy + Send + Sync + 'static {
    /// Whether the cell is an IEEE binary16 value (its bits).
    const HALF: bool;
    fn get(self) -> f32;
    fn put(v: f32) -> Self;
}

impl Cell for f32 {
    const HALF: bool = false;
    #[inline(always)]
    fn get(self) -> f32 {
        self
    }
    #[inline(always)]
    fn put(v: f32) -> Self {
        v
    }
}

/// An IEEE binary16 value, by its bits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(transparent)]
pub struct F16(pub u16);

impl Cell for F16 {
    const HALF: bool = true;
    #[inline(always)]
    fn get(self) -> f32 {
        half::f16::from_bits(self.0).to_f32()
    }
    #[inline(always)]
    fn put(v: f32) -> Self {
        F16(half::f16::from_f32(v).to_bits())
    }
}

/// The constants of the per-pixel test and update, as the f32 values the loops use.
#[derive(Clone, Copy)]
pub(super) struct Consts {
    pub c: f32,
    pub min_std: f32,
    pub alpha: f32,
    pub absorb: u16,
    /// Cast-shadow suppression on the mask written ([`crate::pipeline::shadow`]): a
    /// foreground pixel that is a darker copy of its mean is written as background. The model
    /// (counter, update) still sees it as foreground, as when the rule runs after the test.
    pub shadow: Option<ShadowRule>,
}

/// One pixel: the paper's test, absorption and selective update (the reference formulation;
/// the vector kernel computes the same operations in the same order). Returns whether the
/// pixel is foreground (after absorption).
#[inline(always)]
pub(super) fn pixel<C: Cell>(
    k: &Consts,
    img: &[u8],
    mean: &mut [C],
    std: &mut [C],
    counter: &mut u16,
) -> bool {
    let mut diff = [0f32; 3];
    let mut fg = false;
    for ch in 0..3 {
        let d = (f32::from(img[ch]) - mean[ch].get()).abs();
        diff[ch] = d;
        fg |= d > k.c * std[ch].get().max(k.min_std);
    }
    *counter = if fg { counter.saturating_add(1) } else { 0 };
    if fg && *counter > k.absorb {
        fg = false;
    }
    if !fg && k.alpha > 0.0 {
        for ch in 0..3 {
            let i = f32::from(img[ch]);
            let (m, s) = (mean[ch].get(), std[ch].get());
            mean[ch] = C::put(m + k.alpha * (i - m));
            std[ch] = C::put(s + k.alpha * (diff[ch] - s));
        }
    }
    fg
}

/// Where a kernel writes the mask: one byte per pixel (0 or 255), or one bit per pixel into
/// the words of one row of a [`BitImage`] (bit `x % 64` of word `x / 64`).
pub(super) enum Out<'a> {
    Bytes(&'a mut [u8]),
    Bits(&'a mut [u64]),
}

/// A run of pixels, one at a time (portable, and the tail of the vector kernel). `first` is the
/// index, in `out`, of the first pixel.
pub(super) fn pixels_scalar<C: Cell>(
    k: &Consts,
    img: &[u8],
    mean: &mut [C],
    std: &mut [C],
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
        let mut fg = pixel(k, img, mean, std, counter);
        if fg {
            if let Some(rule) = &k.shadow {
                // A foreground pixel's mean was not updated: the one it was judged against.
                let m = [mean[0].get(), mean[1].get(), mean[2].get()];
                fg = !rule.is_shadow([img[0], img[1], img[2]], &m);
            }
        }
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

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! The per-pixel loop, 8 pixels (24 channel values) per step, in AVX2.
    use crate::pipeline::background::kernel::{pixels_scalar, Cell, Consts, Out, ANY4};
    use crate::pipeline::shadow::ShadowRule;
    use std::arch::x86_64::*;

    /// The 24 channel values of 8 pixels: frame, mean, std, |frame − mean|.
    pub(super) struct Lanes {
        v: [__m256; 3],
        m: [__m256; 3],
        t: [__m256; 3],
        d: [__m256; 3],
    }

    /// The selective update of 8 pixels at `mp` and `sp`: mean + α(I − mean),
    /// std + α(|I − mean| − std) where the pixel is background (`fg` lanes keep their values).
    /// `fg` has one lane per pixel; `spread[r]` picks, for each lane of register `r`, the
    /// pixel its channel value belongs to.
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and F16C ([`super::has_avx2`]), and `mp` and `sp` must each be
    /// valid for writes of 24 cells.
    #[target_feature(enable = "avx2,f16c")]
    #[inline]
    unsafe fn learn<C: Cell>(
        alpha: __m256,
        fg: __m256i,
        spread: [__m256i; 3],
        l: &Lanes,
        mp: *mut C,
        sp: *mut C,
    ) {
        for (r, &idx) in spread.iter().enumerate() {
            let e = _mm256_castsi256_ps(_mm256_permutevar8x32_epi32(fg, idx));
            let nm = _mm256_add_ps(l.m[r], _mm256_mul_ps(alpha, _mm256_sub_ps(l.v[r], l.m[r])));
            let ns = _mm256_add_ps(l.t[r], _mm256_mul_ps(alpha, _mm256_sub_ps(l.d[r], l.t[r])));
            // A 16-bit cell rounds the new value; the old one, stored back, is exact in it.
            // SAFETY: cells 8r..8r + 8 of the 24 at `mp` and at `sp` (r < 3; the contract).
            unsafe {
                store::<C>(mp.add(8 * r), _mm256_blendv_ps(nm, l.m[r], e));
                store::<C>(sp.add(8 * r), _mm256_blendv_ps(ns, l.t[r], e));
            }
        }
    }

    /// 8 cells from `p`, as f32.
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and F16C ([`super::has_avx2`]), and `p` must be valid for reads of
    /// 8 cells (16 bytes of half floats or 32 of floats; unaligned is fine).
    #[target_feature(enable = "avx2,f16c")]
    #[inline]
    unsafe fn load<C: Cell>(p: *const C) -> __m256 {
        // SAFETY: the 8 cells at `p` are readable (the contract); the loads are unaligned.
        unsafe {
            if C::HALF {
                _mm256_cvtph_ps(_mm_loadu_si128(p.cast()))
            } else {
                _mm256_loadu_ps(p.cast())
            }
        }
    }

    /// 8 values into the cells at `p` (rounded to the cell's precision).
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and F16C ([`super::has_avx2`]), and `p` must be valid for writes
    /// of 8 cells (unaligned is fine).
    #[target_feature(enable = "avx2,f16c")]
    #[inline]
    unsafe fn store<C: Cell>(p: *mut C, v: __m256) {
        // SAFETY: the 8 cells at `p` are writable (the contract); the stores are unaligned.
        unsafe {
            if C::HALF {
                _mm_storeu_si128(p.cast(), _mm256_cvtps_ph::<_MM_FROUND_TO_NEAREST_INT>(v));
            } else {
                _mm256_storeu_ps(p.cast(), v);
            }
        }
    }

    /// [`learn`] with every pixel background: mean + α(I − mean), std + α(|I − mean| − std)
    /// stored for all 24 values.
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and F16C ([`super::has_avx2`]), and `mp` and `sp` must each be
    /// valid for writes of 24 cells.
    #[target_feature(enable = "avx2,f16c")]
    #[inline]
    unsafe fn learn_all<C: Cell>(alpha: __m256, l: &Lanes, mp: *mut C, sp: *mut C) {
        for r in 0..3 {
            let nm = _mm256_add_ps(l.m[r], _mm256_mul_ps(alpha, _mm256_sub_ps(l.v[r], l.m[r])));
            let ns = _mm256_add_ps(l.t[r], _mm256_mul_ps(alpha, _mm256_sub_ps(l.d[r], l.t[r])));
            // SAFETY: cells 8r..8r + 8 of the 24 at `mp` and at `sp` (r < 3; the contract).
            unsafe {
                store::<C>(mp.add(8 * r), nm);
                store::<C>(sp.add(8 * r), ns);
            }
        }
    }

    /// The shadow rule's thresholds in registers.
    pub(super) struct ShadowLanes {
        min_b: __m256,
        max_b: __m256,
        chroma2: __m256,
    }

    impl ShadowLanes {
        /// The thresholds of `r`, each in every lane.
        ///
        /// # Safety
        ///
        /// The CPU must have AVX2 and F16C ([`super::super::has_avx2`]).
        #[target_feature(enable = "avx2,f16c")]
        pub(super) unsafe fn new(r: ShadowRule) -> Self {
            Self {
                min_b: _mm256_set1_ps(r.min_brightness),
                max_b: _mm256_set1_ps(r.max_brightness),
                chroma2: _mm256_set1_ps(r.max_chroma * r.max_chroma),
            }
        }
    }

    /// Channel `C` of the 8 pixels whose 24 interleaved values are in `r` (pixel p's value
    /// is element 3p + C: register (3p + C) / 8, lane (3p + C) % 8).
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and F16C ([`super::has_avx2`]).
    #[target_feature(enable = "avx2,f16c")]
    #[inline]
    unsafe fn channel<const C: usize>(r: [__m256; 3]) -> __m256 {
        let (idx, from1, from2) = match C {
            0 => (
                _mm256_setr_epi32(0, 3, 6, 1, 4, 7, 2, 5),
                0b0011_1000,
                0b1100_0000,
            ),
            1 => (
                _mm256_setr_epi32(1, 4, 7, 2, 5, 0, 3, 6),
                0b0001_1000,
                0b1110_0000,
            ),
            _ => (
                _mm256_setr_epi32(2, 5, 0, 3, 6, 1, 4, 7),
                0b0001_1100,
                0b1110_0000,
            ),
        };
        let t0 = _mm256_permutevar8x32_ps(r[0], idx);
        let t1 = _mm256_permutevar8x32_ps(r[1], idx);
        let t2 = _mm256_permutevar8x32_ps(r[2], idx);
        let sel = |bits: i32| {
            let b = |l: i32| if bits >> l & 1 != 0 { -1 } else { 0 };
            _mm256_castsi256_ps(_mm256_setr_epi32(
                b(0),
                b(1),
                b(2),
                b(3),
                b(4),
                b(5),
                b(6),
                b(7),
            ))
        };
        let p = _mm256_blendv_ps(t0, t1, sel(from1));
        _mm256_blendv_ps(p, t2, sel(from2))
    }

    /// Per pixel lane: whether the pixel (frame values `v`, mean `m`, interleaved) is shadow
    /// by [`ShadowRule::is_shadow`], the same operations in the same order.
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and F16C ([`super::has_avx2`]).
    #[target_feature(enable = "avx2,f16c")]
    #[inline]
    unsafe fn shadow_lanes(r: &ShadowLanes, v: [__m256; 3], m: [__m256; 3]) -> __m256i {
        // SAFETY: AVX2 and F16C are there (the contract), all `channel` needs.
        let (i0, i1, i2, e0, e1, e2) = unsafe {
            (
                channel::<0>(v),
                channel::<1>(v),
                channel::<2>(v),
                channel::<0>(m),
                channel::<1>(m),
                channel::<2>(m),
            )
        };
        let mul = |a, b| _mm256_mul_ps(a, b);
        let add = |a, b| _mm256_add_ps(a, b);
        let ee = add(add(mul(e0, e0), mul(e1, e1)), mul(e2, e2));
        let a = _mm256_div_ps(add(add(mul(i0, e0), mul(i1, e1)), mul(i2, e2)), ee);
        let (d0, d1, d2) = (
            _mm256_sub_ps(i0, mul(a, e0)),
            _mm256_sub_ps(i1, mul(a, e1)),
            _mm256_sub_ps(i2, mul(a, e2)),
        );
        let dist2 = add(add(mul(d0, d0), mul(d1, d1)), mul(d2, d2));
        let rhs = mul(mul(mul(r.chroma2, a), a), ee);
        let unclipped = _mm256_cmp_ps::<_CMP_LT_OQ>(
            _mm256_max_ps(_mm256_max_ps(e0, e1), e2),
            _mm256_set1_ps(crate::pipeline::shadow::CLIPPED),
        );
        let ok = _mm256_and_ps(
            _mm256_and_ps(
                _mm256_and_ps(
                    _mm256_cmp_ps::<_CMP_GE_OQ>(ee, _mm256_set1_ps(1.0)),
                    _mm256_cmp_ps::<_CMP_GT_OQ>(a, _mm256_setzero_ps()),
                ),
                unclipped,
            ),
            _mm256_and_ps(
                _mm256_and_ps(
                    _mm256_cmp_ps::<_CMP_GE_OQ>(a, r.min_b),
                    _mm256_cmp_ps::<_CMP_LE_OQ>(a, r.max_b),
                ),
                _mm256_cmp_ps::<_CMP_LE_OQ>(dist2, rhs),
            ),
        );
        _mm256_castps_si256(ok)
    }

    /// `fg` with the shadow pixels cleared (when any pixel is foreground at all).
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and F16C ([`super::has_avx2`]).
    #[target_feature(enable = "avx2,f16c")]
    #[inline]
    unsafe fn without_shadow(
        rule: &ShadowLanes,
        fg: __m256i,
        v: [__m256; 3],
        m: [__m256; 3],
    ) -> __m256i {
        if _mm256_movemask_ps(_mm256_castsi256_ps(fg)) == 0 {
            return fg;
        }
        // SAFETY: AVX2 and F16C are there (the contract), all `shadow_lanes` needs.
        _mm256_andnot_si256(unsafe { shadow_lanes(rule, v, m) }, fg)
    }

    /// Step `s`'s 8 mask values from the pixel lanes `fg`: one byte of bits, or 8 bytes.
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and F16C ([`super::has_avx2`]); with `bits`, `kp` must be valid
    /// for a write of byte `s`, otherwise of the 8 bytes from `8·s`.
    #[target_feature(enable = "avx2,f16c")]
    #[inline]
    unsafe fn write_mask(kp: *mut u8, s: usize, bits: bool, fg: __m256i) {
        if bits {
            // SAFETY: byte `s` at `kp` is writable (the contract).
            unsafe { *kp.add(s) = _mm256_movemask_ps(_mm256_castsi256_ps(fg)) as u8 };
        } else {
            let m16 = _mm256_packs_epi32(fg, fg);
            let m16 = _mm256_permute4x64_epi64::<0b1000>(m16);
            let m8 = _mm_packs_epi16(_mm256_castsi256_si128(m16), _mm256_castsi256_si128(m16));
            // SAFETY: bytes 8·s..8·s + 8 at `kp` are writable (the contract); unaligned store.
            unsafe { _mm_storel_epi64(kp.add(s * 8).cast(), m8) };
        }
    }

    /// The 24 values of the 8 pixels from `ip` (frame), `mp` (mean) and `sp` (std), with
    /// |frame − mean|.
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and F16C ([`super::has_avx2`]), `ip` must be valid for reads of
    /// 24 bytes and `mp` and `sp` for reads of 24 cells each.
    #[target_feature(enable = "avx2,f16c")]
    #[inline]
    unsafe fn load_lanes<C: Cell>(
        ip: *const u8,
        mp: *const C,
        sp: *const C,
        abs_mask: __m256,
    ) -> Lanes {
        // SAFETY: bytes 0..16 and 16..24 at `ip`, cells 0..24 at `mp` and at `sp`, all
        // readable (the contract); unaligned loads.
        let (lo, hi, m, t) = unsafe {
            (
                _mm_loadu_si128(ip.cast()),
                _mm_loadl_epi64(ip.add(16).cast()),
                [load(mp), load(mp.add(8)), load(mp.add(16))],
                [load(sp), load(sp.add(8)), load(sp.add(16))],
            )
        };
        let v = [
            _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(lo)),
            _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_srli_si128(lo, 8))),
            _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(hi)),
        ];
        let d = [
            _mm256_and_ps(_mm256_sub_ps(v[0], m[0]), abs_mask),
            _mm256_and_ps(_mm256_sub_ps(v[1], m[1]), abs_mask),
            _mm256_and_ps(_mm256_sub_ps(v[2], m[2]), abs_mask),
        ];
        Lanes { v, m, t, d }
    }

    /// Processes `counter.len()` pixels; the same operations as `kernel::pixel`. With
    /// `Out::Bits` the run must start at bit 0 of the row's first word.
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and F16C ([`super::has_avx2`]). Nothing else: the slices'
    /// lengths are checked here (a mismatch panics), and every pointer below stays inside them.
    #[target_feature(enable = "avx2,f16c")]
    pub unsafe fn pixels<C: Cell>(
        k: &Consts,
        img: &[u8],
        mean: &mut [C],
        std: &mut [C],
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
        // SAFETY: AVX2 and F16C are there (the contract).
        let shadow = k.shadow.map(|r| unsafe { ShadowLanes::new(r) });
        let abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fff_ffff));
        let absorb = _mm256_set1_epi32(i32::from(k.absorb));
        let sat = _mm256_set1_epi32(i32::from(u16::MAX));
        let one = _mm256_set1_epi32(1);
        // Element e of the 24 (pixel e / 3, channel e % 3) sits in register e / 8, lane e % 8.
        // The any-channel test goes through bits: the 24 comparison bits, three per pixel, are
        // reduced to 8 pixel bits by table; each pixel's lane is permuted back to its channels.
        let pixel_bits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
        // Element e's pixel, for the lanes of register r: (8r + lane) / 3.
        let spread = [
            _mm256_setr_epi32(0, 0, 0, 1, 1, 1, 2, 2),
            _mm256_setr_epi32(2, 3, 3, 3, 4, 4, 4, 5),
            _mm256_setr_epi32(5, 5, 6, 6, 6, 7, 7, 7),
        ];
        let steps = n / 8;
        let ip = img.as_ptr();
        let mp = mean.as_mut_ptr();
        let sp = std.as_mut_ptr();
        let cp = counter.as_mut_ptr();
        // SAFETY: for the whole loop. AVX2 and F16C are there (the contract). Step s < n / 8
        // reads and writes elements 24s..24s + 24 ≤ 3n of the frame, the mean and the std
        // (each 3n long, asserted above), counters 8s..8s + 8 ≤ n (n long), and mask byte
        // s < n / 8 of the words (at least n / 8 bytes) or mask bytes 8s..8s + 8 ≤ n (at least
        // n long); the pointers come from those slices, borrowed for the whole call, and every
        // load and store is unaligned.
        unsafe {
            for s in 0..steps {
                let e = s * 24;
                let lanes = load_lanes(ip.add(e), mp.add(e), sp.add(e), abs_mask);
                // The 24 comparison bits (bit e: element e is foreground).
                let mut m = 0u32;
                for r in 0..3 {
                    // max(std, min_std): std is never NaN, so the operand order does not matter.
                    let f = _mm256_cmp_ps::<_CMP_GT_OQ>(
                        lanes.d[r],
                        _mm256_mul_ps(c, _mm256_max_ps(lanes.t[r], min_std)),
                    );
                    m |= (_mm256_movemask_ps(f) as u32) << (8 * r);
                }
                if m == 0 {
                    // All 8 pixels background (most steps): the same values as the general path
                    // below with `fg` all zero — counters 0, mask 0, every lane updated — without
                    // its per-pixel selection.
                    let cnt = _mm_loadu_si128(cp.add(s * 8).cast());
                    if _mm_testz_si128(cnt, cnt) == 0 {
                        _mm_storeu_si128(cp.add(s * 8).cast(), _mm_setzero_si128());
                    }
                    write_mask(kp, s, bits, _mm256_setzero_si256());
                    if update {
                        learn_all(alpha, &lanes, mp.add(e), sp.add(e));
                    }
                    continue;
                }
                let any = u32::from(ANY4[(m & 0xfff) as usize])
                    | u32::from(ANY4[(m >> 12) as usize]) << 4;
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
                let shown = match &shadow {
                    Some(rule) => without_shadow(rule, fg, lanes.v, lanes.m),
                    None => fg,
                };
                write_mask(kp, s, bits, shown);
                if update {
                    learn(alpha, fg, spread, &lanes, mp.add(e), sp.add(e));
                }
            }
        }
        let done = steps * 8;
        pixels_scalar(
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
pub(super) fn pixels<C: Cell>(
    k: &Consts,
    img: &[u8],
    mean: &mut [C],
    std: &mut [C],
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
