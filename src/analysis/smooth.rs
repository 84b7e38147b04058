//! Tracks smoothed over time, shaped like a person's boxes rather than the blob's: for drafts
//! to label from and for `track --smooth`, never for the analysis itself (the tracker, the
//! counts and `tracks.txt` see the raw boxes).
//!
//! A whole-clip analysis knows each track's future, so every box is estimated from the frames
//! on both sides of it. A foreground blob's box swings with a walker's legs and arms and with
//! shadows: its width and its left and right edges change from frame to frame while the
//! person's box does not. The smoothed box of a track:
//! - its **height** is a robust local linear fit of the blob's height over time (a weighted
//!   least-squares line through the frames within [`SmoothParams::size_window`], tricube
//!   weights, refitted with bisquare weights on the residuals so that a frame where the blob
//!   merged with a neighbour or lost its feet does not pull the fit);
//! - its **width** is the height times the track's aspect ratio, one per track: a quantile
//!   ([`SmoothParams::aspect_quantile`]) of the blob's width over height;
//! - its **centre** is a robust local linear fit (within [`SmoothParams::centre_window`]) of
//!   where the object is across ([`Centre`]): by default the median column of the blob's
//!   pixels in the upper half of its box (head and trunk: a leg stretched out, a foot's
//!   shadow, do not move it, and an arm out moves it less than it moves the box's middle),
//!   the box's middle where no mask is known (`track --smooth`) and for anything but
//!   pedestrians (drafts: a car's upper half is its roof); its height is the box's.

use crate::geometry::BBox;

/// How much to smooth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothParams {
    /// The height is fitted over the frames at most this far on either side.
    pub size_window: usize,
    /// The centre is fitted over the frames at most this far on either side.
    pub centre_window: usize,
    /// The track's aspect ratio (width over height) is this quantile of its blobs' (0..1).
    pub aspect_quantile: f64,
    /// Which point of each box is fitted as the object's centre across.
    pub centre: Centre,
}

/// The point of a box whose motion [`smooth_track`] fits as the object's centre.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Centre {
    /// The middle of the box.
    BoxMiddle,
    /// The centroid of the blob's pixels ([`TrackBox::centroid`]), the box put back where it
    /// is, on average over the track, from it.
    Centroid,
    /// The median column of the blob's pixels in the upper half of the box
    /// ([`TrackBox::upper_median_x`], see [`upper_median_x`]): the head and trunk's axis.
    UpperMedian,
}

impl Default for SmoothParams {
    fn default() -> Self {
        Self {
            size_window: 10,
            centre_window: 5,
            aspect_quantile: 0.5,
            centre: Centre::UpperMedian,
        }
    }
}

/// One box of a track to smooth: its 1-based frame, its box and, when known, the centroid of
/// its blob's pixels and the median column of the mask's pixels in its upper half.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackBox {
    pub frame: usize,
    pub bbox: BBox,
    pub centroid: Option<(f64, f64)>,
    pub upper_median_x: Option<f64>,
}

/// The median column (its middle, in the image's coordinates) of `mask`'s pixels in the upper
/// half of `bbox` (rounded to whole pixels), `None` when there are none. Walking legs spread
/// the blob's lower half and an arm swings beside it; the head and trunk, above the hips,
/// stand on the person's axis, and most of the upper half's pixels are theirs.
pub fn upper_median_x(mask: &crate::analysis::RleMask, bbox: &BBox) -> Option<f64> {
    if ![bbox.x, bbox.y, bbox.w, bbox.h]
        .iter()
        .all(|v| v.is_finite())
    {
        return None;
    }
    let x0 = bbox.x.round().max(0.0) as usize;
    let x1 = (bbox.x + bbox.w).round().max(0.0) as usize;
    let y0 = bbox.y.round().max(0.0) as usize;
    let rows = ((bbox.y + bbox.h).round().max(0.0) as usize).saturating_sub(y0);
    let counts = mask.column_counts(x0, x1, y0, y0 + (rows / 2).max(1));
    let total: u64 = counts.iter().map(|&c| u64::from(c)).sum();
    if total == 0 {
        return None;
    }
    // The first column at which half the pixels are reached.
    let mut sum = 0u64;
    let k = counts.iter().position(|&c| {
        sum += u64::from(c);
        2 * sum >= total
    })?;
    Some((x0 + k) as f64 + 0.5)
}

/// The smoothed boxes of one track, in the order of `boxes` (which must be sorted by frame,
/// one per frame). Tracks of fewer than four boxes, and boxes that are not finite, are left as
/// they are.
pub fn smooth_track(boxes: &[TrackBox], p: &SmoothParams) -> Vec<BBox> {
    let ok =
        |b: &BBox| [b.x, b.y, b.w, b.h].iter().all(|v| v.is_finite()) && b.w > 0.0 && b.h > 0.0;
    if boxes.len() < 4 || !boxes.iter().all(|b| ok(&b.bbox)) {
        return boxes.iter().map(|b| b.bbox).collect();
    }
    let t: Vec<f64> = boxes.iter().map(|b| b.frame as f64).collect();
    let h: Vec<f64> = boxes.iter().map(|b| b.bbox.h).collect();
    let centre = |b: &TrackBox| match (p.centre, b.centroid, b.upper_median_x) {
        (Centre::Centroid, Some(c), _) if c.0.is_finite() && c.1.is_finite() => c,
        (Centre::UpperMedian, _, Some(x)) if x.is_finite() => (x, b.bbox.center().1),
        _ => b.bbox.center(),
    };
    // The centroid sits apart from the box's centre by the object's shape: fit the centroid's
    // motion, then put the box's centre back where it is, on average, from the centroid. (The
    // upper half's median column is where the person's axis is: no offset.)
    let (dx, dy) = if p.centre != Centre::Centroid {
        (0.0, 0.0)
    } else {
        let mut ox: Vec<f64> = boxes
            .iter()
            .map(|b| b.bbox.center().0 - centre(b).0)
            .collect();
        let mut oy: Vec<f64> = boxes
            .iter()
            .map(|b| b.bbox.center().1 - centre(b).1)
            .collect();
        (median(&mut ox), median(&mut oy))
    };
    let cx: Vec<f64> = boxes.iter().map(|b| centre(b).0).collect();
    let cy: Vec<f64> = boxes.iter().map(|b| centre(b).1).collect();
    let mut aspects: Vec<f64> = boxes.iter().map(|b| b.bbox.w / b.bbox.h).collect();
    let aspect = quantile(&mut aspects, p.aspect_quantile.clamp(0.0, 1.0));
    let hs = robust_local_linear(&t, &h, p.size_window as f64);
    let xs = robust_local_linear(&t, &cx, p.centre_window as f64);
    let ys = robust_local_linear(&t, &cy, p.centre_window as f64);
    (0..boxes.len())
        .map(|i| {
            let h = if hs[i] > 1.0 { hs[i] } else { boxes[i].bbox.h };
            let w = aspect * h;
            BBox::new(xs[i] + dx - w / 2.0, ys[i] + dy - h / 2.0, w, h)
        })
        .collect()
}

/// MOTChallenge lines (`frame,id,left,top,width,height,…`, as `track` writes them) with each
/// id's boxes smoothed ([`smooth_track`]): the same lines in the same order, only the four box
/// fields changed (two decimals). Lines that do not parse are kept as they are.
pub fn smooth_mot_lines(text: &str, p: &SmoothParams) -> String {
    let parse = |line: &str| -> Option<(usize, u32, BBox)> {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| f.get(i).and_then(|v| v.trim().parse::<f64>().ok());
        let frame = f.first()?.trim().parse().ok()?;
        let id = f.get(1)?.trim().parse().ok()?;
        Some((frame, id, BBox::new(num(2)?, num(3)?, num(4)?, num(5)?)))
    };
    let lines: Vec<&str> = text.lines().collect();
    // Per id: (line index, box), by frame.
    let mut by_id: std::collections::BTreeMap<u32, Vec<(usize, TrackBox)>> = Default::default();
    for (i, line) in lines.iter().enumerate() {
        if let Some((frame, id, bbox)) = parse(line) {
            by_id.entry(id).or_default().push((
                i,
                TrackBox {
                    frame,
                    bbox,
                    centroid: None,
                    upper_median_x: None,
                },
            ));
        }
    }
    let mut new: Vec<Option<BBox>> = vec![None; lines.len()];
    for track in by_id.values_mut() {
        track.sort_by_key(|(_, b)| b.frame);
        // One box per frame (a second box of an id in a frame is left as it is).
        track.dedup_by_key(|(_, b)| b.frame);
        let boxes: Vec<TrackBox> = track.iter().map(|(_, b)| *b).collect();
        for ((i, _), b) in track.iter().zip(smooth_track(&boxes, p)) {
            new[*i] = Some(b);
        }
    }
    let r2 = |v: f64| (v * 100.0).round() / 100.0;
    let mut out = String::with_capacity(text.len());
    for (line, b) in lines.iter().zip(new) {
        match b {
            Some(b) => {
                let f: Vec<&str> = line.split(',').collect();
                out.push_str(&format!(
                    "{},{},{},{},{},{}",
                    f[0],
                    f[1],
                    r2(b.x),
                    r2(b.y),
                    r2(b.w),
                    r2(b.h)
                ));
                for rest in &f[6..] {
                    out.push(',');
                    out.push_str(rest);
                }
            }
            None => out.push_str(line),
        }
        out.push('\n');
    }
    out
}

fn median(v: &mut [f64]) -> f64 {
    quantile(v, 0.5)
}

/// The `q` quantile of `v` (linear between order statistics); 0 when empty.
fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let at = q * (v.len() - 1) as f64;
    let (lo, hi) = (at.floor() as usize, at.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (at - lo as f64)
}

/// At each `t[i]`, the value of a line fitted to the points within `half` of it by weighted
/// least squares (tricube weights in time), refitted twice with bisquare weights on the
/// residuals (LOWESS, Cleveland 1979). Falls back to the point itself where too few points
/// carry weight.
fn robust_local_linear(t: &[f64], y: &[f64], half: f64) -> Vec<f64> {
    let n = t.len();
    let span = half + 1.0;
    let mut robust = vec![1.0; n];
    let mut fit = y.to_vec();
    for iteration in 0..3 {
        for i in 0..n {
            let (mut sw, mut st, mut sy, mut stt, mut sty) = (0.0, 0.0, 0.0, 0.0, 0.0);
            let mut used = 0;
            for j in 0..n {
                let d = (t[j] - t[i]).abs() / span;
                if d >= 1.0 {
                    continue;
                }
                let w = (1.0 - d * d * d).powi(3) * robust[j];
                if w <= 0.0 {
                    continue;
                }
                let dt = t[j] - t[i];
                sw += w;
                st += w * dt;
                sy += w * y[j];
                stt += w * dt * dt;
                sty += w * dt * y[j];
                used += 1;
            }
            let det = sw * stt - st * st;
            fit[i] = if used >= 3 && det.abs() > 1e-9 * sw.max(1e-12) {
                // The line's value at dt = 0.
                (stt * sy - st * sty) / det
            } else if sw > 0.0 {
                sy / sw
            } else {
                y[i]
            };
        }
        if iteration == 2 {
            break;
        }
        let mut res: Vec<f64> = (0..n).map(|i| (y[i] - fit[i]).abs()).collect();
        let s = 6.0 * median(&mut res);
        if s <= 1e-9 {
            break;
        }
        for i in 0..n {
            let u = (y[i] - fit[i]) / s;
            robust[i] = if u.abs() < 1.0 {
                (1.0 - u * u).powi(2)
            } else {
                0.0
            };
        }
    }
    fit
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(f: impl Fn(usize) -> BBox, n: usize) -> Vec<TrackBox> {
        (1..=n)
            .map(|k| TrackBox {
                frame: k,
                bbox: f(k),
                centroid: None,
                upper_median_x: None,
            })
            .collect()
    }

    #[test]
    fn a_straight_walk_is_kept_and_a_swinging_width_is_steadied() {
        // A walker moving right at 3 px/frame, growing in height; the blob is 0, 6 or 12 px
        // wider than the person, to the left or to the right (a leg or an arm out).
        let person = |k: usize| {
            let h = 80.0 + 0.2 * k as f64;
            BBox::new(100.0 + 3.0 * k as f64, 50.0, 0.3 * h, h)
        };
        let blob = |k: usize| {
            let p = person(k);
            let extra = [0.0, 6.0, 12.0][k % 3];
            let x = if k.is_multiple_of(2) {
                p.x - extra
            } else {
                p.x
            };
            BBox::new(x, p.y, p.w + extra, p.h)
        };
        let p = SmoothParams {
            aspect_quantile: 0.0,
            ..Default::default()
        };
        let out = smooth_track(&track(blob, 40), &p);
        let raw: f64 = (1..=40).map(|k| blob(k).iou(&person(k))).sum::<f64>() / 40.0;
        let smoothed: f64 = (1..=40).map(|k| out[k - 1].iou(&person(k))).sum::<f64>() / 40.0;
        assert!(raw < 0.85, "{raw}");
        assert!(smoothed > 0.9, "{smoothed} (raw {raw})");
        // A clean track comes back as it was.
        let clean = smooth_track(&track(person, 40), &SmoothParams::default());
        for (k, b) in clean.iter().enumerate() {
            assert!(b.iou(&person(k + 1)) > 0.99, "{k}: {b:?}");
        }
    }

    #[test]
    fn the_upper_halfs_median_column_centres_a_box_whose_width_jitters() {
        // A person 30x90 px walking right at 2 px/frame; the blob is 0 to 16 px wider than the
        // person on one side or the other (an arm or a leg out), its mask's upper half on the
        // person's axis but for the arm (a few pixels on the wide side).
        let person = |k: usize| BBox::new(100.0 + 2.0 * k as f64, 50.0, 30.0, 90.0);
        let mut t = track(
            |k| {
                let p = person(k);
                let extra = [0.0, 8.0, 16.0, 4.0, 12.0][k % 5];
                let x = if k % 3 == 0 { p.x - extra } else { p.x };
                BBox::new(x, p.y, p.w + extra, p.h)
            },
            40,
        );
        let mut mask = crate::image::Mask::new(400, 200);
        for b in &mut t {
            let k = b.frame;
            let p = person(k);
            mask.data.fill(0);
            // The trunk, and the arm: 3 px wide, half the upper half, at the blob's far edge.
            let (x0, x1) = (b.bbox.x as usize, (b.bbox.x + b.bbox.w) as usize);
            for y in 50..140 {
                for x in p.x as usize..(p.x + p.w) as usize {
                    mask.data[y * 400 + x] = 255;
                }
                if y < 72 && b.bbox.w > p.w {
                    let arm = if b.bbox.x < p.x {
                        x0..x0 + 3
                    } else {
                        x1 - 3..x1
                    };
                    for x in arm {
                        mask.data[y * 400 + x] = 255;
                    }
                }
            }
            let rle = crate::analysis::RleMask::encode(&mask);
            b.upper_median_x = upper_median_x(&rle, &b.bbox);
            let c = b.upper_median_x.unwrap();
            assert!((c - p.center().0).abs() <= 2.0, "{k}: {c} vs {:?}", p);
        }
        let p = SmoothParams {
            aspect_quantile: 0.0,
            ..Default::default()
        };
        let with = smooth_track(&t, &p);
        let without = smooth_track(
            &t,
            &SmoothParams {
                centre: Centre::BoxMiddle,
                ..p
            },
        );
        let mean = |out: &[BBox]| (1..=40).map(|k| out[k - 1].iou(&person(k))).sum::<f64>() / 40.0;
        let worst = |out: &[BBox]| {
            (1..=40)
                .map(|k| out[k - 1].iou(&person(k)))
                .fold(1.0, f64::min)
        };
        assert!(
            worst(&with) > 0.85,
            "{} (box middle: {})",
            worst(&with),
            worst(&without)
        );
        assert!(
            mean(&with) > mean(&without) + 0.02,
            "{} vs {}",
            mean(&with),
            mean(&without)
        );
        // The width is the person's: steady, whatever the blob's.
        for b in &with {
            assert!((b.w - 30.0).abs() < 1.5, "{b:?}");
        }
    }

    #[test]
    fn one_merged_frame_does_not_pull_its_neighbours() {
        let person = |k: usize| BBox::new(100.0 + 2.0 * k as f64, 50.0, 30.0, 90.0);
        let mut t = track(person, 30);
        // Frame 15: merged with a neighbour, twice as wide and taller.
        t[14].bbox = BBox::new(t[14].bbox.x, 40.0, 60.0, 110.0);
        let out = smooth_track(&t, &SmoothParams::default());
        for k in [13, 14, 16, 17] {
            assert!(out[k - 1].iou(&person(k)) > 0.85, "{k}: {:?}", out[k - 1]);
        }
        // The merged box itself becomes the person's (within 2 or 3 px).
        assert!(t[14].bbox.iou(&person(15)) < 0.5);
        assert!(out[14].iou(&person(15)) > 0.85, "{:?}", out[14]);
    }

    #[test]
    fn mot_lines_keep_their_order_and_other_fields() {
        let mut text = String::new();
        for f in 1..=12 {
            let w = if f % 2 == 0 { 30 } else { 20 };
            text.push_str(&format!("{f},7,{},50,{w},80,1,-1,-1,-1\n", 100 + 2 * f));
            if f == 5 {
                text.push_str("5,3,10,10,4,8,1,-1,-1,-1\nnot a line\n");
            }
        }
        let out = smooth_mot_lines(&text, &SmoothParams::default());
        let (a, b): (Vec<&str>, Vec<&str>) = (text.lines().collect(), out.lines().collect());
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            let (fx, fy): (Vec<&str>, Vec<&str>) = (x.split(',').collect(), y.split(',').collect());
            assert_eq!(fx.len(), fy.len());
            if fx.len() == 10 {
                assert_eq!((fx[0], fx[1]), (fy[0], fy[1]));
                assert_eq!(fx[6..], fy[6..]);
            } else {
                assert_eq!(x, y);
            }
        }
        // Id 7's width no longer swings; id 3 (one box) is as it was.
        let widths: Vec<f64> = b
            .iter()
            .filter(|l| l.split(',').nth(1) == Some("7"))
            .map(|l| l.split(',').nth(4).unwrap().parse().unwrap())
            .collect();
        assert!(
            widths.iter().all(|w| (w - widths[0]).abs() < 1.0),
            "{widths:?}"
        );
        assert!(b.contains(&"5,3,10,10,4,8,1,-1,-1,-1"));
    }

    #[test]
    fn short_or_broken_tracks_are_left_alone() {
        let t = track(|k| BBox::new(k as f64, 0.0, 10.0, 20.0), 3);
        assert_eq!(
            smooth_track(&t, &SmoothParams::default()),
            t.iter().map(|b| b.bbox).collect::<Vec<_>>()
        );
        let mut t = track(|k| BBox::new(k as f64, 0.0, 10.0, 20.0), 8);
        t[3].bbox.w = f64::NAN;
        let out = smooth_track(&t, &SmoothParams::default());
        assert!(out[3].w.is_nan() && out[0] == t[0].bbox);
        assert!(smooth_track(&[], &SmoothParams::default()).is_empty());
    }
}
