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
    /// Encodes a mask.
    pub fn encode(mask: &Mask) -> Self {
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

    /// Bytes used on the heap.
    pub fn heap_bytes(&self) -> usize {
        self.runs.capacity() * std::mem::size_of::<(u32, u32)>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
