//! Connected components with area, bounding box and centroid, and the area filter (§2).

use super::bitmask::{self, BitImage, Run};
use crate::image::Mask;
use crate::Result;
use opencv::core::{Mat, CV_32S};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

pub use crate::geometry::BBox;

/// One connected component of the foreground: a candidate object.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Blob {
    /// Number of pixels.
    pub area: u32,
    /// Bounding box (pixel-aligned, `w`, `h` in whole pixels).
    pub bbox: BBox,
    /// Centroid of the pixels.
    pub centroid: (f64, f64),
}

/// Labels the 8-connected components of `mask`, keeps those of at least `min_area` pixels and
/// returns the mask of the kept components with the components themselves, in OpenCV's label
/// order (see [`components_opencv`], the reference this reproduces exactly).
///
/// Run-based labelling: the runs of each row are found eight pixels at a time, joined to the
/// 8-connected runs of the row above with union-find, and the statistics are summed per run in
/// integers (so the centroids are the same doubles as OpenCV's, which sums in 64-bit integers).
/// OpenCV's labelling (Spaghetti, and its parallel variant) scans 2×2 blocks in raster order and
/// numbers components by their first block: a component's label order is the smallest
/// (y / 2, x / 2) over its pixels, which is how the components are sorted here.
pub fn components(mask: &Mask, min_area: u32) -> Result<(Mask, Vec<Blob>)> {
    let mut scratch = ComponentScratch::default();
    components_with(mask, min_area, &mut scratch)
}

/// Reusable buffers for [`components_with`].
#[derive(Default)]
pub struct ComponentScratch {
    bits: BitImage,
    runs: Vec<Run>,
    parent: Vec<u32>,
    slot: Vec<u32>,
    keep: Vec<bool>,
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let p = parent[i as usize];
        parent[i as usize] = parent[p as usize];
        i = p;
    }
    i
}

fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra < rb {
        parent[rb as usize] = ra;
    } else if rb < ra {
        parent[ra as usize] = rb;
    }
}

/// [`components`] with reusable buffers.
pub fn components_with(
    mask: &Mask,
    min_area: u32,
    scratch: &mut ComponentScratch,
) -> Result<(Mask, Vec<Blob>)> {
    if mask.data.len() != mask.width * mask.height
        || mask.width >= u32::MAX as usize / 2
        || mask.height >= u32::MAX as usize
    {
        return components_opencv(mask, min_area);
    }
    let mut bits = std::mem::take(&mut scratch.bits);
    bits.pack(mask);
    let out = components_bits(&bits, min_area, scratch);
    scratch.bits = bits;
    Ok(out)
}

/// [`components`] of a packed mask.
pub fn components_bits(
    img: &BitImage,
    min_area: u32,
    scratch: &mut ComponentScratch,
) -> (Mask, Vec<Blob>) {
    components_bits_in(img, min_area, None, scratch)
}

/// Set bits of `row` (a packed row) in `[x0, x1)`.
fn count_range(row: &[u64], x0: usize, x1: usize) -> u64 {
    let mut n = 0u64;
    let mut x = x0;
    while x < x1 {
        let (w, b) = (x / 64, x % 64);
        let take = (64 - b).min(x1 - x);
        let mask = if take == 64 {
            u64::MAX
        } else {
            ((1u64 << take) - 1) << b
        };
        n += u64::from((row[w] & mask).count_ones());
        x += take;
    }
    n
}

/// The runs of `img`, row by row, joined into 8-connected components by union-find
/// (`parent`, one entry per run).
fn label_runs(img: &BitImage, runs: &mut Vec<Run>, parent: &mut Vec<u32>) {
    let (w, h) = (img.width, img.height);
    runs.clear();
    parent.clear();
    let mut prev = 0..0; // the runs of the row above
    for y in 0..if w == 0 { 0 } else { h } {
        let first = runs.len();
        bitmask::row_runs(img, y, runs);
        let cur = first..runs.len();
        parent.extend(cur.clone().map(|i| i as u32));
        // Join each run with the runs above that touch it, diagonally included.
        let mut j = prev.start;
        for i in cur.clone() {
            let r = runs[i];
            while j < prev.end && runs[j].x1 < r.x0 {
                j += 1; // ends left of this run's left diagonal neighbour
            }
            let mut k = j;
            while k < prev.end && runs[k].x0 <= r.x1 {
                union(parent, i as u32, k as u32);
                k += 1;
            }
        }
        prev = cur;
    }
}

/// [`components_bits`] within a region (`region`, the image's size): a component is kept only
/// when at least half of its pixels lie inside the region (whole, pixels outside included).
/// The caller checks the region's size.
pub fn components_bits_in(
    img: &BitImage,
    min_area: u32,
    region: Option<&BitImage>,
    scratch: &mut ComponentScratch,
) -> (Mask, Vec<Blob>) {
    let (w, h) = (img.width, img.height);
    let region = region.filter(|r| r.width == w && r.height == h && r.words == img.words);
    let ComponentScratch {
        runs,
        parent,
        slot,
        keep,
        ..
    } = scratch;
    label_runs(img, runs, parent);
    // Statistics per component, in integers.
    #[derive(Clone, Copy)]
    struct Acc {
        area: u64,
        sx: u64,
        sy: u64,
        left: u32,
        top: u32,
        right: u32,
        bottom: u32,
        key: (u32, u32),
        inside: u64,
    }
    let mut accs: Vec<Acc> = Vec::new();
    slot.clear();
    slot.resize(runs.len(), u32::MAX);
    for i in 0..runs.len() {
        let root = find(parent, i as u32) as usize;
        let r = runs[i];
        let len = u64::from(r.x1 - r.x0);
        let sum_x = (u64::from(r.x0) + u64::from(r.x1) - 1) * len / 2;
        let key = (r.y / 2, r.x0 / 2);
        if slot[root] == u32::MAX {
            slot[root] = accs.len() as u32;
            accs.push(Acc {
                area: 0,
                sx: 0,
                sy: 0,
                left: r.x0,
                top: r.y,
                right: r.x1,
                bottom: r.y,
                key,
                inside: 0,
            });
        }
        let s = slot[root];
        let a = &mut accs[s as usize];
        a.area += len;
        a.sx += sum_x;
        a.sy += u64::from(r.y) * len;
        a.left = a.left.min(r.x0);
        a.right = a.right.max(r.x1);
        a.bottom = a.bottom.max(r.y);
        a.key = a.key.min(key);
        if let Some(reg) = region {
            let y = r.y as usize;
            let row = &reg.data[y * reg.words..(y + 1) * reg.words];
            a.inside += count_range(row, r.x0 as usize, r.x1 as usize);
        }
        slot[i] = s;
    }
    let mut order: Vec<usize> = (0..accs.len())
        .filter(|&c| accs[c].area >= u64::from(min_area))
        .filter(|&c| region.is_none() || 2 * accs[c].inside >= accs[c].area)
        .collect();
    order.sort_unstable_by_key(|&c| accs[c].key);
    keep.clear();
    keep.resize(accs.len(), false);
    let blobs = order
        .iter()
        .map(|&c| {
            keep[c] = true;
            let a = accs[c];
            Blob {
                area: a.area as u32,
                bbox: BBox::new(
                    f64::from(a.left),
                    f64::from(a.top),
                    f64::from(a.right - a.left),
                    f64::from(a.bottom - a.top + 1),
                ),
                centroid: (a.sx as f64 / a.area as f64, a.sy as f64 / a.area as f64),
            }
        })
        .collect();
    let mut out = Mask::new(w, h);
    for (i, r) in runs.iter().enumerate() {
        if keep[slot[i] as usize] {
            let y = r.y as usize * w;
            out.data[y + r.x0 as usize..y + r.x1 as usize].fill(255);
        }
    }
    (out, blobs)
}

/// The reference: OpenCV's `connectedComponentsWithStats` (8-connected) and the area filter.
pub fn components_opencv(mask: &Mask, min_area: u32) -> Result<(Mask, Vec<Blob>)> {
    let src = mask.as_mat()?;
    let mut labels = Mat::default();
    let mut stats = Mat::default();
    let mut centroids = Mat::default();
    let n = imgproc::connected_components_with_stats(
        &src,
        &mut labels,
        &mut stats,
        &mut centroids,
        8,
        CV_32S,
    )?;
    let mut keep = vec![false; n.max(0) as usize];
    let mut blobs = Vec::new();
    for label in 1..n {
        let area = *stats.at_2d::<i32>(label, imgproc::CC_STAT_AREA)?;
        if area < 0 || (area as u32) < min_area {
            continue;
        }
        keep[label as usize] = true;
        let x = *stats.at_2d::<i32>(label, imgproc::CC_STAT_LEFT)?;
        let y = *stats.at_2d::<i32>(label, imgproc::CC_STAT_TOP)?;
        let w = *stats.at_2d::<i32>(label, imgproc::CC_STAT_WIDTH)?;
        let h = *stats.at_2d::<i32>(label, imgproc::CC_STAT_HEIGHT)?;
        let cx = *centroids.at_2d::<f64>(label, 0)?;
        let cy = *centroids.at_2d::<f64>(label, 1)?;
        blobs.push(Blob {
            area: area as u32,
            bbox: BBox::new(f64::from(x), f64::from(y), f64::from(w), f64::from(h)),
            centroid: (cx, cy),
        });
    }
    let mut out = Mask::new(mask.width, mask.height);
    let label_data = labels.data_typed::<i32>()?;
    for (o, &l) in out.data.iter_mut().zip(label_data) {
        if l > 0 && keep[l as usize] {
            *o = 255;
        }
    }
    Ok((out, blobs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn components_with_area_box_centroid_and_filter() {
        let m = Mask::from_ascii(&["##.....", "##...#.", ".....##", "#......"]);
        let (kept, blobs) = components(&m, 3).unwrap();
        assert_eq!(blobs.len(), 2, "{blobs:?}");
        assert_eq!(blobs[0].area, 4);
        assert_eq!(blobs[0].bbox, BBox::new(0.0, 0.0, 2.0, 2.0));
        assert_eq!(blobs[0].centroid, (0.5, 0.5));
        // Diagonal neighbours join (8-connectivity): (5,1), (5,2), (6,2).
        assert_eq!(blobs[1].area, 3);
        assert_eq!(blobs[1].bbox, BBox::new(5.0, 1.0, 2.0, 2.0));
        assert!(!kept.get(0, 3), "single pixel below min_area is removed");
        assert_eq!(kept.count(), 7);
    }

    #[test]
    fn run_labelling_equals_opencv_in_values_and_order() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let sizes = [
            (1, 1),
            (1, 17),
            (17, 1),
            (5, 4),
            (63, 9),
            (64, 64),
            (65, 31),
            (333, 120),
            (768, 96),
        ];
        for &(w, h) in &sizes {
            for density in [2u64, 10, 35, 50, 62, 90] {
                let mut m = Mask::new(w, h);
                // Blobs of random rectangles on noise: many components of varied shapes.
                for v in &mut m.data {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    if x % 100 < density / 4 {
                        *v = 255;
                    }
                }
                for _ in 0..(w * h / 200).max(2) {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    let (x0, y0) = ((x % w as u64) as usize, ((x >> 20) % h as u64) as usize);
                    let (bw, bh) = (1 + ((x >> 40) % 9) as usize, 1 + ((x >> 50) % 7) as usize);
                    if (x >> 60) % 4 < density / 25 + 1 {
                        for y in y0..(y0 + bh).min(h) {
                            for xx in x0..(x0 + bw).min(w) {
                                m.data[y * w + xx] = 255;
                            }
                        }
                    }
                }
                for min_area in [0, 1, 3, 12] {
                    let want = components_opencv(&m, min_area).unwrap();
                    let got = components(&m, min_area).unwrap();
                    assert_eq!(
                        got.1, want.1,
                        "{w}x{h} density {density} min_area {min_area}"
                    );
                    assert_eq!(
                        got.0, want.0,
                        "{w}x{h} density {density} min_area {min_area}"
                    );
                }
            }
        }
    }

    #[test]
    fn empty_mask_has_no_components() {
        let (kept, blobs) = components(&Mask::new(5, 4), 0).unwrap();
        assert!(blobs.is_empty());
        assert_eq!(kept.count(), 0);
    }

    #[test]
    fn iou_of_boxes() {
        let a = BBox::new(0.0, 0.0, 10.0, 10.0);
        let b = BBox::new(5.0, 0.0, 10.0, 10.0);
        assert!((a.iou(&b) - 50.0 / 150.0).abs() < 1e-12);
        assert_eq!(a.iou(&BBox::new(20.0, 0.0, 1.0, 1.0)), 0.0);
    }
}
