//! Binary masks packed one bit per pixel, 64 pixels per word: what morphology and connected
//! components work on internally (an image row of 768 pixels is 12 words, so a dilation is a
//! few shifts and ORs per word instead of one comparison per pixel).
//!
//! Bit `x % 64` of word `x / 64` of a row is pixel `x`. Bits beyond the width in the last word
//! of each row are always 0.

use crate::image::Mask;

/// A packed binary image.
#[derive(Clone, Default, PartialEq, Eq)]
pub struct BitImage {
    pub width: usize,
    pub height: usize,
    /// Words per row.
    pub words: usize,
    pub data: Vec<u64>,
}

impl std::fmt::Debug for BitImage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "BitImage({}x{})", self.width, self.height)
    }
}

/// Bit `i` of the result is set when byte `i` of `x` (little-endian) is non-zero.
#[inline(always)]
fn nonzero_bits(x: u64) -> u64 {
    const LO7: u64 = 0x7f7f_7f7f_7f7f_7f7f;
    let t = (((x & LO7) + LO7) | x) & !LO7; // the high bit of each non-zero byte
    (t >> 7).wrapping_mul(0x0102_0408_1020_4080) >> 56
}

/// Packs one row of bytes (non-zero = set) into `out` (`row.len().div_ceil(64)` words).
#[inline]
fn pack_row(row: &[u8], out: &mut [u64]) {
    let mut chunks = row.chunks_exact(64);
    for (o, c) in out.iter_mut().zip(chunks.by_ref()) {
        let mut word = 0u64;
        for (i, b) in c.chunks_exact(8).enumerate() {
            let mut bytes = [0u8; 8];
            bytes.copy_from_slice(b); // chunks_exact(8): always 8 bytes
            let x = u64::from_le_bytes(bytes);
            word |= nonzero_bits(x) << (8 * i);
        }
        *o = word;
    }
    let rest = chunks.remainder();
    if !rest.is_empty() {
        let mut word = 0u64;
        for (i, &b) in rest.iter().enumerate() {
            word |= u64::from(b != 0) << i;
        }
        out[row.len() / 64] = word;
    }
}

/// The 8 bytes (0 or 255) of each 8-bit pattern, as little-endian words.
const SPREAD: [u64; 256] = {
    let mut t = [0u64; 256];
    let mut b = 0;
    while b < 256 {
        let mut i = 0;
        while i < 8 {
            if b >> i & 1 != 0 {
                t[b] |= 0xff << (8 * i);
            }
            i += 1;
        }
        b += 1;
    }
    t
};

impl BitImage {
    /// An all-clear image.
    pub fn new(width: usize, height: usize) -> Self {
        let words = width.div_ceil(64);
        Self {
            width,
            height,
            words,
            data: vec![0; words * height],
        }
    }

    /// Resizes (and clears) to `width` × `height`, keeping the allocation.
    pub fn reset(&mut self, width: usize, height: usize) {
        self.width = width;
        self.height = height;
        self.words = width.div_ceil(64);
        self.data.clear();
        self.data.resize(self.words * height, 0);
    }

    /// Packs a mask (any non-zero byte is set).
    pub fn from_mask(mask: &Mask) -> Self {
        let mut b = Self::default();
        b.pack(mask);
        b
    }

    /// Packs a mask into this image (any non-zero byte is set), reusing the allocation.
    pub fn pack(&mut self, mask: &Mask) {
        self.reset(mask.width, mask.height);
        if self.words == 0 {
            return;
        }
        for (row, out) in mask
            .data
            .chunks_exact(mask.width)
            .zip(self.data.chunks_exact_mut(self.words))
        {
            pack_row(row, out);
        }
    }

    /// The mask of this image (255 where set).
    pub fn to_mask(&self) -> Mask {
        let mut m = Mask::new(self.width, self.height);
        if self.words == 0 {
            return m;
        }
        for (row, bits) in m
            .data
            .chunks_exact_mut(self.width)
            .zip(self.data.chunks_exact(self.words))
        {
            let mut chunks = row.chunks_exact_mut(8);
            for (i, c) in chunks.by_ref().enumerate() {
                let b = (bits[i / 8] >> (8 * (i % 8))) & 0xff;
                if b != 0 {
                    c.copy_from_slice(&SPREAD[b as usize].to_le_bytes());
                }
            }
            let base = self.width / 8 * 8;
            for (j, v) in chunks.into_remainder().iter_mut().enumerate() {
                let x = base + j;
                if bits[x / 64] >> (x % 64) & 1 != 0 {
                    *v = 255;
                }
            }
        }
        m
    }

    /// Whether pixel (x, y) is set.
    pub fn get(&self, x: usize, y: usize) -> bool {
        self.data[y * self.words + x / 64] >> (x % 64) & 1 != 0
    }

    /// The mask of the valid bits of a row's last word.
    fn last_word_mask(&self) -> u64 {
        match self.width % 64 {
            0 => u64::MAX,
            r => (1u64 << r) - 1,
        }
    }

    /// Flips every pixel (the bits beyond the width stay clear).
    pub fn complement(&mut self) {
        let last = self.last_word_mask();
        let words = self.words;
        for row in self.data.chunks_exact_mut(words.max(1)) {
            for w in row.iter_mut() {
                *w = !*w;
            }
            if let Some(w) = row.last_mut() {
                *w &= last;
            }
        }
    }
}

/// One horizontal pass: each pixel of every row of `src` (rows of `n` words, the last word's
/// valid bits `last`) ORed with its neighbours `shift` pixels to the left and to the right
/// (pixels outside the row are clear), into `dst`. Passes compose: a pass of `a` after one of
/// `b` dilates by `−(a+b)..=a+b`. The image is processed as one flat run of words (which
/// vectorises), each word taking its neighbours' bits; the first and last word of every row,
/// whose neighbours belong to other rows, are then redone on their own.
fn spread_rows(src: &[u64], n: usize, last: u64, shift: u32, dst: &mut Vec<u64>) {
    debug_assert!((1..64).contains(&shift));
    let len = src.len();
    // Every word is written below (the inner ones by the flat pass, each row's first and last
    // by the row pass), so the buffer is not cleared first.
    dst.resize(len, 0);
    if n == 0 || len == 0 {
        return;
    }
    let k = shift;
    if len >= 3 {
        let prev = &src[..len - 2];
        let cur = &src[1..len - 1];
        let next = &src[2..];
        for (((o, &v), &p), &nx) in dst[1..len - 1].iter_mut().zip(cur).zip(prev).zip(next) {
            *o = v | (v >> k) | (nx << (64 - k)) | (v << k) | (p >> (64 - k));
        }
    }
    let word = |row: &[u64], j: usize| {
        let v = row[j];
        let next = if j + 1 < n { row[j + 1] } else { 0 };
        let prev = if j > 0 { row[j - 1] } else { 0 };
        v | (v >> k) | (next << (64 - k)) | (v << k) | (prev >> (64 - k))
    };
    for (s, o) in src.chunks_exact(n).zip(dst.chunks_exact_mut(n)) {
        o[0] = word(s, 0);
        if n > 1 {
            o[n - 1] = word(s, n - 1);
        }
        o[n - 1] &= last;
    }
}

/// `src`, already dilated horizontally by `−from..=from` (0: not at all), dilated further to
/// `−to..=to` into `dst` (`tmp` a scratch buffer), one pixel per [`spread_rows`] pass. (Larger
/// steps compose into an interval too, `s ≤ 2a + 1`, but not at the row's ends, where the
/// pixels outside the row would have to carry the intermediate dilation; a step of 1 never
/// needs them.) The distinct half-widths of an element are made one from the other, so an
/// element costs as many passes as its largest half-width.
fn widen_rows(
    src: &[u64],
    n: usize,
    last: u64,
    (from, to): (usize, usize),
    dst: &mut Vec<u64>,
    tmp: &mut Vec<u64>,
) {
    debug_assert!(from < to && to < 64);
    spread_rows(src, n, last, 1, dst);
    for _ in from + 1..to {
        std::mem::swap(dst, tmp);
        spread_rows(tmp, n, last, 1, dst);
    }
}

/// Dilation by an element given as rows `(dy, hw)` (row `dy` covers `dx` in `−hw..=hw`);
/// pixels outside the image are clear. Every half-width must be below 64.
///
/// Each distinct half-width's horizontal dilation is made once, from the next smaller one
/// ([`widen_rows`]); each output row is then the OR of the element's rows of those.
pub fn dilate(
    src: &BitImage,
    rows: &[(isize, usize)],
    dst: &mut BitImage,
    scratch: &mut Vec<Vec<u64>>,
) {
    dst.reset(src.width, src.height);
    let n = src.words;
    if n == 0 || src.height == 0 {
        return;
    }
    let mut widths: Vec<usize> = rows.iter().map(|r| r.1).collect();
    widths.sort_unstable();
    widths.dedup();
    // One buffer per width, and one to work in.
    scratch.resize_with(widths.len() + 1, Vec::new);
    let last = src.last_word_mask();
    let (bufs, work) = scratch.split_at_mut(widths.len());
    let work = &mut work[0];
    let mut prev: Option<(usize, usize)> = None; // (index, width) of the last buffer made
    for (i, &hw) in widths.iter().enumerate() {
        let (head, tail) = bufs.split_at_mut(i);
        let buf = &mut tail[0];
        match prev {
            _ if hw == 0 => {
                buf.clear();
                buf.extend_from_slice(&src.data);
            }
            Some((p, pw)) if pw > 0 => widen_rows(&head[p], n, last, (pw, hw), buf, work),
            _ => widen_rows(&src.data, n, last, (0, hw), buf, work),
        }
        prev = Some((i, hw));
    }
    // Which buffer each element row reads.
    let which: Vec<(isize, usize)> = rows
        .iter()
        .map(|&(dy, hw)| (dy, widths.binary_search(&hw).unwrap_or(0)))
        .collect();
    let h = src.height as isize;
    for (y, out) in dst.data.chunks_exact_mut(n).enumerate() {
        for &(dy, b) in &which {
            let yy = y as isize + dy;
            if yy < 0 || yy >= h {
                continue;
            }
            let line = &bufs[b][yy as usize * n..(yy as usize + 1) * n];
            for (o, &l) in out.iter_mut().zip(line) {
                *o |= l;
            }
        }
    }
}

/// Erosion by the same kind of element; pixels outside the image are neutral (as if set):
/// the complement of the dilation of the complement.
pub fn erode(
    src: &BitImage,
    rows: &[(isize, usize)],
    dst: &mut BitImage,
    tmp: &mut BitImage,
    scratch: &mut Vec<Vec<u64>>,
) {
    tmp.clone_from(src);
    tmp.complement();
    dilate(tmp, rows, dst, scratch);
    dst.complement();
}

/// One run of set pixels in a row: `x0..x1` (end exclusive).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Run {
    pub y: u32,
    pub x0: u32,
    pub x1: u32,
}

/// The runs of row `y`, appended to `runs` in order of x.
pub fn row_runs(img: &BitImage, y: usize, runs: &mut Vec<Run>) {
    let n = img.words;
    let bits = &img.data[y * n..(y + 1) * n];
    let y = y as u32;
    let mut start: Option<u32> = None;
    for (wi, &word) in bits.iter().enumerate() {
        let origin = (wi * 64) as u32;
        let mut word = word;
        let mut pos = 0u32; // bits of this word consumed
        loop {
            match start {
                None => {
                    if word == 0 {
                        break;
                    }
                    let tz = word.trailing_zeros();
                    start = Some(origin + pos + tz);
                    pos += tz;
                    word >>= tz; // now starts with a set bit
                }
                Some(s) => {
                    let ones = (!word).trailing_zeros(); // the run's length within this word
                    if pos + ones >= 64 {
                        break; // it goes on in the next word
                    }
                    pos += ones;
                    word >>= ones;
                    runs.push(Run {
                        y,
                        x0: s,
                        x1: origin + pos,
                    });
                    start = None;
                }
            }
        }
    }
    if let Some(s) = start {
        runs.push(Run {
            y,
            x0: s,
            x1: img.width as u32,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The horizontal dilation from any half-width to any larger one equals the set of
    /// pixels within that distance in the row, at widths around word boundaries.
    #[test]
    fn widening_rows_gives_every_pixel_within_the_distance() {
        for width in [1usize, 5, 63, 64, 65, 130, 200] {
            let height = 3;
            let mut img = BitImage::new(width, height);
            let mut seed = width as u64 * 7 + 1;
            let mut mask = crate::image::Mask::new(width, height);
            for v in &mut mask.data {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                *v = if (seed >> 33).is_multiple_of(11) {
                    255
                } else {
                    0
                };
            }
            img.pack(&mask);
            let n = img.words;
            let last = img.last_word_mask();
            let near = |d: usize| {
                let mut m = crate::image::Mask::new(width, height);
                for y in 0..height {
                    for x in 0..width {
                        let lo = x.saturating_sub(d);
                        let hi = (x + d).min(width - 1);
                        if (lo..=hi).any(|xx| mask.data[y * width + xx] != 0) {
                            m.data[y * width + x] = 255;
                        }
                    }
                }
                let mut b = BitImage::new(width, height);
                b.pack(&m);
                b.data
            };
            for from in 0..20 {
                for to in from + 1..40 {
                    let start = if from == 0 {
                        img.data.clone()
                    } else {
                        near(from)
                    };
                    let (mut dst, mut tmp) = (Vec::new(), Vec::new());
                    widen_rows(&start, n, last, (from, to), &mut dst, &mut tmp);
                    assert_eq!(dst, near(to), "width {width}, {from} -> {to}");
                }
            }
        }
    }

    #[test]
    fn pack_and_unpack_round_trip_at_odd_widths() {
        for w in [1usize, 7, 8, 9, 63, 64, 65, 130] {
            let mut m = Mask::new(w, 3);
            for (i, v) in m.data.iter_mut().enumerate() {
                if (i * 7 + i / 3) % 5 < 2 {
                    *v = if i % 2 == 0 { 255 } else { 3 };
                }
            }
            let b = BitImage::from_mask(&m);
            for y in 0..3 {
                for x in 0..w {
                    assert_eq!(b.get(x, y), m.get(x, y), "w {w} ({x},{y})");
                }
            }
            let back = b.to_mask();
            let norm: Vec<u8> = m
                .data
                .iter()
                .map(|&v| if v != 0 { 255 } else { 0 })
                .collect();
            assert_eq!(back.data, norm, "w {w}");
        }
    }

    #[test]
    fn nonzero_bits_of_every_byte_pattern() {
        for pattern in 0u32..256 {
            for fill in [1u8, 0x80, 0x7f, 0xff, 0x55] {
                let bytes: [u8; 8] =
                    std::array::from_fn(|i| if pattern >> i & 1 != 0 { fill } else { 0 });
                assert_eq!(nonzero_bits(u64::from_le_bytes(bytes)), u64::from(pattern));
            }
            assert_eq!(
                SPREAD[pattern as usize].to_le_bytes(),
                std::array::from_fn(|i| if pattern >> i & 1 != 0 { 255 } else { 0 })
            );
        }
    }

    #[test]
    fn runs_of_a_row() {
        let m = Mask::from_ascii(&["##..###.#", &"#".repeat(9)]);
        let b = BitImage::from_mask(&m);
        let mut runs = Vec::new();
        row_runs(&b, 0, &mut runs);
        row_runs(&b, 1, &mut runs);
        let got: Vec<_> = runs.iter().map(|r| (r.y, r.x0, r.x1)).collect();
        assert_eq!(got, vec![(0, 0, 2), (0, 4, 7), (0, 8, 9), (1, 0, 9)]);
        // Runs across word boundaries.
        let mut m = Mask::new(200, 1);
        m.data[60..130].fill(255);
        m.data[191..200].fill(255);
        let mut runs = Vec::new();
        row_runs(&BitImage::from_mask(&m), 0, &mut runs);
        let got: Vec<_> = runs.iter().map(|r| (r.x0, r.x1)).collect();
        assert_eq!(got, vec![(60, 130), (191, 200)]);
    }
}
