//! Masks kept run-length encoded, so that a long clip's per-frame masks fit in memory.

use crate::image::Mask;

/// A binary mask as runs of foreground pixels over the row-major pixel order.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RleMask {
    pub width: u32,
    pub height: u32,
    /// (start, length) of each run of foreground pixels, in increasing order.
    pub runs: Vec<(u32, u32)>,
}

impl RleMask {
    /// Encodes a mask: the runs of non-zero bytes. The scan looks at 8 bytes at a time,
    /// so the long stretches of background (and of foreground) cost one test per 8 pixels.
    pub fn encode(mask: &Mask) -> Self {
        let d = &mask.data;
        let mut runs = Vec::new();
        let mut i = 0;
        while let Some(s) = next_byte(d, i, false) {
            let e = next_byte(d, s, true).unwrap_or(d.len());
            runs.push((s as u32, (e - s) as u32));
            i = e;
        }
        Self {
            width: mask.width as u32,
            height: mask.height as u32,
            runs,
        }
    }

    /// Decodes back to a mask.
    pub fn decode(&self) -> Mask {
        let mut m = Mask::new(self.width as usize, self.height as usize);
        for &(s, l) in &self.runs {
            m.data[s as usize..(s + l) as usize].fill(255);
        }
        m
    }

    /// Number of foreground pixels.
    pub fn count(&self) -> u64 {
        self.runs.iter().map(|&(_, l)| u64::from(l)).sum()
    }

    /// The foreground pixels of each column `x0..x1` within the rows `y0..y1` (clamped to the
    /// mask), straight from the runs.
    pub fn column_counts(&self, x0: usize, x1: usize, y0: usize, y1: usize) -> Vec<u32> {
        let (w, h) = (self.width as usize, self.height as usize);
        let (x1, y1) = (x1.min(w), y1.min(h));
        let mut counts = vec![0u32; x1.saturating_sub(x0)];
        if x0 >= x1 || y0 >= y1 {
            return counts;
        }
        let (first, last) = (y0 * w + x0, (y1 - 1) * w + x1);
        // The first run that ends after `first` (runs are in increasing order).
        let from = self
            .runs
            .partition_point(|&(s, l)| (s + l) as usize <= first);
        for &(s, l) in &self.runs[from..] {
            let (s, e) = (s as usize, (s + l) as usize);
            if s >= last {
                break;
            }
            // A run may go on over the end of its row.
            let mut i = s.max(first);
            while i < e.min(last) {
                let (y, x) = (i / w, i % w);
                let row_end = (y * w + w).min(e);
                if y >= y0 && y < y1 {
                    let (a, b) = (x.max(x0), (row_end - y * w).min(x1));
                    if a < b {
                        for c in &mut counts[a - x0..b - x0] {
                            *c += 1;
                        }
                    }
                }
                i = row_end;
            }
        }
        counts
    }

    /// Bytes used on the heap.
    pub fn heap_bytes(&self) -> usize {
        self.runs.capacity() * std::mem::size_of::<(u32, u32)>()
    }
}

/// The index of the first byte at or after `from` that is zero (`zero`) or non-zero (not
/// `zero`), 8 bytes at a time (little-endian words: the lowest byte is the first).
fn next_byte(d: &[u8], from: usize, zero: bool) -> Option<usize> {
    const ONES: u64 = 0x0101_0101_0101_0101;
    const HIGH: u64 = 0x8080_8080_8080_8080;
    let mut i = from;
    while i + 8 <= d.len() {
        let mut b = [0u8; 8];
        b.copy_from_slice(&d[i..i + 8]);
        let w = u64::from_le_bytes(b);
        // A zero byte: the lowest flagged byte of (w − 1…1) & !w & 80…80 is the first one.
        let hit = if zero {
            w.wrapping_sub(ONES) & !w & HIGH
        } else {
            w
        };
        if hit != 0 {
            return Some(i + (hit.trailing_zeros() / 8) as usize);
        }
        i += 8;
    }
    (i..d.len()).find(|&k| (d[k] == 0) == zero)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The byte-at-a-time encoding the word scan replaced.
    fn encode_bytewise(mask: &Mask) -> Vec<(u32, u32)> {
        let mut runs = Vec::new();
        let mut start = None;
        for (i, &v) in mask.data.iter().enumerate() {
            match (v != 0, start) {
                (true, None) => start = Some(i as u32),
                (false, Some(s)) => {
                    runs.push((s, i as u32 - s));
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start {
            runs.push((s, mask.data.len() as u32 - s));
        }
        runs
    }

    #[test]
    fn column_counts_are_those_of_the_decoded_mask() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut m = Mask::new(13, 9);
        for v in &mut m.data {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            if x % 100 < 60 {
                *v = 255;
            }
        }
        let r = RleMask::encode(&m);
        for &(x0, x1, y0, y1) in &[
            (0, 13, 0, 9),
            (3, 8, 2, 6),
            (12, 13, 8, 9),
            (5, 20, 4, 30),
            (4, 4, 0, 9),
            (0, 13, 5, 5),
        ] {
            let want: Vec<u32> = (x0..x1.min(13))
                .map(|c| (y0..y1.min(9)).filter(|&y| m.data[y * 13 + c] != 0).count() as u32)
                .collect();
            assert_eq!(
                r.column_counts(x0, x1, y0, y1),
                want,
                "{x0}..{x1} x {y0}..{y1}"
            );
        }
    }

    #[test]
    fn the_word_scan_finds_the_runs_byte_by_byte_would() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        for &(w, h) in &[(1usize, 1usize), (7, 3), (8, 2), (13, 9), (64, 5), (333, 7)] {
            for density in [0u64, 1, 5, 50, 95, 100] {
                let mut m = Mask::new(w, h);
                for v in &mut m.data {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    // Any non-zero value is foreground (1, 128, 255 …), runs of every length.
                    if x % 100 < density {
                        *v = (x >> 40) as u8 | 1;
                    }
                }
                let r = RleMask::encode(&m);
                assert_eq!(r.runs, encode_bytewise(&m), "{w}x{h}, {density} %");
                assert_eq!(
                    r.decode().data.iter().filter(|&&v| v != 0).count() as u64,
                    r.count()
                );
            }
        }
    }

    #[test]
    fn rle_round_trip() {
        let m = Mask::from_ascii(&["##..#", ".....", "....#", "#...."]);
        let r = RleMask::encode(&m);
        assert_eq!(r.runs, vec![(0, 2), (4, 1), (14, 2)]);
        assert_eq!(r.decode(), m);
        assert_eq!(r.count(), 5);
        let full = Mask::from_ascii(&["###", "###"]);
        assert_eq!(RleMask::encode(&full).runs, vec![(0, 6)]);
        assert_eq!(RleMask::encode(&Mask::new(3, 2)).runs, vec![]);
    }
}
