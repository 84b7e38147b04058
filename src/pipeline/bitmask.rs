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

/// Each row of `src` dilated horizontally by `−hw..=hw` (pixels outside the row are clear),
/// into `dst`. The image is processed as one flat run of words (which vectorises), each word
/// taking its neighbours' bits; the first and last word of every row, whose neighbours belong
/// to other rows, are then redone on their own.
fn dilate_rows_horizontally(src: &BitImage, hw: usize, dst: &mut Vec<u64>) {
    debug_assert!((1..64).contains(&hw));
    let n = src.words;
    let len = src.data.len();
    dst.clear();
    dst.resize(len, 0);
    if n == 0 || len == 0 {
        return;
    }
    let d = &src.data;
    // Interior words: prev = d[i − 1], next = d[i + 1].
    if len >= 3 {
        let prev = &d[..len - 2];
        let cur = &d[1..len - 1];
        let next = &d[2..];
        let out = &mut dst[1..len - 1];
        out.copy_from_slice(cur);
        for k in 1..=hw as u32 {
            for (((o, &v), &p), &nx) in out.iter_mut().zip(cur).zip(prev).zip(next) {
                *o |= (v >> k) | (nx << (64 - k)) | (v << k) | (p >> (64 - k));
            }
        }
    }
    // The ends of each row, with clear neighbours outside it.
    let last = src.last_word_mask();
    let word = |row: &[u64], j: usize| {
        let v = row[j];
        let next = if j + 1 < n { row[j + 1] } else { 0 };
        let prev = if j > 0 { row[j - 1] } else { 0 };
        let mut acc = v;
        for k in 1..=hw as u32 {
            acc |= (v >> k) | (next << (64 - k)) | (v << k) | (prev >> (64 - k));
        }
        acc
    };
    for (s, o) in d.chunks_exact(n).zip(dst.chunks_exact_mut(n)) {
        o[0] = word(s, 0);
        o[n - 1] = word(s, n - 1) & last;
    }
}

/// Dilation by an element given as rows `(dy, hw)` (row `dy` covers `dx` in `−hw..=hw`);
/// pixels outside the image are clear. Every half-width must be below 64.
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
    scratch.resize_with(widths.len(), Vec::new);
    for (buf, &hw) in scratch.iter_mut().zip(&widths) {
        if hw == 0 {
            buf.clear();
            buf.extend_from_slice(&src.data);
        } else {
            dilate_rows_horizontally(src, hw, buf);
        }
    }
    let h = src.height as isize;
    for (y, out) in dst.data.chunks_exact_mut(n).enumerate() {
        for &(dy, hw) in rows {
            let yy = y as isize + dy;
            if yy < 0 || yy >= h {
                continue;
            }
            let buf = &scratch[widths.binary_search(&hw).unwrap_or(0)];
            let line = &buf[yy as usize * n..(yy as usize + 1) * n];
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
