//! Propagation that follows the object: from a box in one frame, the object's box in the next
//! frames (or the previous ones), until it is lost.
//!
//! Two ways, measured against each other by `examples/labelling_effort.rs`:
//! - [`follow_template`] tracks the box's content: the pixels inside the box (its central part,
//!   [`FollowParams::inner`]) are looked for in
//!   the next frame around where the object was heading (OpenCV's template matching by the sum
//!   of squared differences over the three colour channels, `TM_SQDIFF`), the template renewed
//!   from each frame's match. It stops when the best match differs from the template by more
//!   than [`FollowParams::max_rms`] grey levels (root mean square), or the box leaves the frame.
//! - [`follow_detections`] snaps to the pipeline's detections: the blob that best overlaps the
//!   box is followed from frame to frame (the blob overlapping its predicted place most), and
//!   the box moves with the blob's centre, keeping its size. It stops when no blob overlaps.

use crate::analysis::AnalysisStore;
use crate::geometry::BBox;
use crate::image::ColorImage;
use crate::{Error, Result};
use opencv::core::{Mat, Point, Rect};
use opencv::prelude::*;

/// How far and how surely to follow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FollowParams {
    /// The best match may differ from the template by at most this much (root mean square over
    /// its pixels and channels, grey levels 0..255).
    pub max_rms: f64,
    /// The search reaches this fraction of the box's larger side around the expected place
    /// (at least 8 px).
    pub search: f64,
    /// A blob must overlap the expected box at least this much (IoU) to be followed.
    pub min_iou: f64,
    /// The template is this fraction of the box's width and height around its centre (1: the
    /// whole box): less of the background around the object, whose pixels match best where
    /// the box was and so hold it back (on PETS 2009 S2L1 the whole box lagged behind walkers).
    pub inner: (f64, f64),
}

impl Default for FollowParams {
    fn default() -> Self {
        Self {
            max_rms: 50.0,
            search: 0.5,
            min_iou: 0.2,
            inner: (0.7, 0.9),
        }
    }
}

/// `img` as an 8-bit three-channel `Mat`.
fn colour(img: &ColorImage) -> Result<Mat> {
    if img.data.len() != img.width * img.height * 3 || img.data.is_empty() {
        return Err(Error::Invalid("follow: an empty or malformed frame".into()));
    }
    let flat = Mat::new_rows_cols_with_data(img.height as i32, (img.width * 3) as i32, &img.data)?;
    Ok(flat.reshape(3, img.height as i32)?.try_clone()?)
}

/// `b` rounded to whole pixels and clipped to a `w`×`h` image; `None` when too little is left.
fn pixel_rect(b: &BBox, w: usize, h: usize) -> Option<Rect> {
    let x0 = b.x.round().max(0.0) as i32;
    let y0 = b.y.round().max(0.0) as i32;
    let x1 = ((b.x + b.w).round() as i32).min(w as i32);
    let y1 = ((b.y + b.h).round() as i32).min(h as i32);
    (x1 - x0 >= 4 && y1 - y0 >= 4).then(|| Rect::new(x0, y0, x1 - x0, y1 - y0))
}

/// The boxes of the object in `frames[1..]` (each frame following the one before it), from its
/// box `start` in `frames[0]`, until it is lost: at most `frames.len() - 1` boxes.
pub fn follow_template(frames: &[&ColorImage], start: BBox, p: &FollowParams) -> Result<Vec<BBox>> {
    Ok(follow_template_scored(frames, start, p)?
        .into_iter()
        .map(|(b, _)| b)
        .collect())
}

/// Sum of squared differences of `template` over `search` (`TM_SQDIFF`).
fn ssd(search: &impl opencv::core::ToInputArray, template: &Mat) -> Result<Mat> {
    let mut scores = Mat::default();
    opencv::imgproc::match_template(
        search,
        template,
        &mut scores,
        opencv::imgproc::TM_SQDIFF,
        &opencv::core::no_array(),
    )?;
    Ok(scores)
}

/// A frame as the matching sees it: colour, slightly blurred (a walking person's legs and the
/// noise matter less).
fn prepared(img: &ColorImage) -> Result<Mat> {
    let m = colour(img)?;
    let mut out = Mat::default();
    opencv::imgproc::gaussian_blur_def(&m, &mut out, opencv::core::Size::new(5, 5), 1.5)?;
    Ok(out)
}

/// [`follow_template`], with the root-mean-square difference of each match. The match is
/// scored against both the template of the frame before (it follows changes of appearance)
/// and the first frame's (it keeps the box from drifting off the object).
pub fn follow_template_scored(
    frames: &[&ColorImage],
    start: BBox,
    p: &FollowParams,
) -> Result<Vec<(BBox, f64)>> {
    let mut out = Vec::new();
    let Some(first) = frames.first() else {
        return Ok(out);
    };
    let (w, h) = (first.width, first.height);
    let mut prev = prepared(first)?;
    let core = |b: &BBox| {
        let (fw, fh) = (p.inner.0.clamp(0.1, 1.0), p.inner.1.clamp(0.1, 1.0));
        BBox::new(
            b.x + b.w * (1.0 - fw) / 2.0,
            b.y + b.h * (1.0 - fh) / 2.0,
            b.w * fw,
            b.h * fh,
        )
    };
    let initial = match pixel_rect(&core(&start), w, h) {
        Some(t) => Some((t, Mat::roi(&prev, t)?.try_clone()?)),
        None => None,
    };
    let mut b = start;
    let mut v = (0.0, 0.0);
    for img in &frames[1..] {
        if img.width != w || img.height != h {
            return Err(Error::Invalid("follow: frames of different sizes".into()));
        }
        // Visible part less than half of the box: it is leaving the frame.
        let visible = pixel_rect(&b, w, h).map_or(0, |r| r.width * r.height);
        if f64::from(visible) < 0.5 * b.w * b.h {
            break;
        }
        let Some(t) = pixel_rect(&core(&b), w, h) else {
            break;
        };
        let template = Mat::roi(&prev, t)?.try_clone()?;
        let margin = (p.search * b.w.max(b.h)).max(8.0);
        let (ox, oy) = (f64::from(t.x) - b.x, f64::from(t.y) - b.y);
        let area = BBox::new(
            b.x + v.0 + ox - margin,
            b.y + v.1 + oy - margin,
            f64::from(t.width) + 2.0 * margin,
            f64::from(t.height) + 2.0 * margin,
        );
        let Some(s) = pixel_rect(&area, w, h) else {
            break;
        };
        if s.width < t.width || s.height < t.height {
            break;
        }
        let cur = prepared(img)?;
        let search = Mat::roi(&cur, s)?;
        let mut scores = ssd(&search, &template)?;
        let mut n = 1.0;
        if let Some((r0, t0)) = initial.as_ref().filter(|(r0, _)| r0.size() == t.size()) {
            let _ = r0;
            let more = ssd(&search, t0)?;
            let mut sum = Mat::default();
            opencv::core::add_def(&scores, &more, &mut sum)?;
            scores = sum;
            n = 2.0;
        }
        let (mut best, mut at) = (0.0f64, Point::default());
        opencv::core::min_max_loc(
            &scores,
            Some(&mut best),
            None,
            Some(&mut at),
            None,
            &opencv::core::no_array(),
        )?;
        let rms = (best.max(0.0) / (n * f64::from(t.width * t.height * 3))).sqrt();
        if !(rms.is_finite() && rms <= p.max_rms) {
            break;
        }
        let nb = BBox::new(
            f64::from(s.x + at.x) - ox,
            f64::from(s.y + at.y) - oy,
            b.w,
            b.h,
        );
        v = (nb.x - b.x, nb.y - b.y);
        b = nb;
        out.push((b, rms));
        prev = cur;
    }
    Ok(out)
}

/// The boxes of the object in the `n` frames after `frame` (before it when `back`), 1-based,
/// following the pipeline's detections in `store` from its box `start` in `frame`; stops where
/// no blob overlaps. Returns (frame, box) pairs in the order followed.
pub fn follow_detections(
    store: &AnalysisStore,
    frame: usize,
    start: BBox,
    n: usize,
    back: bool,
    p: &FollowParams,
) -> Vec<(usize, BBox)> {
    let blobs = |f: usize| -> Vec<BBox> {
        f.checked_sub(1)
            .and_then(|k| store.record(k))
            .map(|r| r.detections.iter().map(|d| d.bbox).collect())
            .unwrap_or_default()
    };
    let best = |cands: &[BBox], of: &BBox| {
        cands
            .iter()
            .map(|c| (c.iou(of), *c))
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .filter(|(iou, _)| *iou >= p.min_iou)
            .map(|(_, c)| c)
    };
    let mut out = Vec::new();
    let Some(mut blob) = best(&blobs(frame), &start) else {
        return out;
    };
    let mut b = start;
    let mut v = (0.0, 0.0);
    let mut f = frame;
    for _ in 0..n {
        f = match (back, f) {
            (true, 1) => break,
            (true, _) => f - 1,
            (false, _) => f + 1,
        };
        if store.record(f - 1).is_none() {
            break;
        }
        let expected = BBox::new(blob.x + v.0, blob.y + v.1, blob.w, blob.h);
        let Some(next) = best(&blobs(f), &expected) else {
            break;
        };
        let (c0, c1) = (blob.center(), next.center());
        let d = (c1.0 - c0.0, c1.1 - c0.1);
        b = BBox::new(b.x + d.0, b.y + d.1, b.w, b.h);
        v = d;
        blob = next;
        out.push((f, b));
    }
    out
}

/// How the app's F follows: the pipeline's detections as far as they hold the object
/// ([`follow_detections`], measured the better of the two by `examples/labelling_effort.rs`),
/// then, from the last box found that way (or from `start` when the analysis has nothing
/// there yet), the template ([`follow_template`]) on the frames `frame_at` gives (1-based;
/// `None` ends the following). Returns (frame, box) pairs for up to `n` frames after `frame`
/// (before it when `back`), in the order followed.
pub fn follow_object(
    store: &AnalysisStore,
    frame: usize,
    start: BBox,
    n: usize,
    back: bool,
    p: &FollowParams,
    mut frame_at: impl FnMut(usize) -> Option<std::sync::Arc<ColorImage>>,
) -> Result<Vec<(usize, BBox)>> {
    let mut out = follow_detections(store, frame, start, n, back, p);
    if out.len() >= n {
        return Ok(out);
    }
    let (f0, b0) = out.last().copied().unwrap_or((frame, start));
    let step = |f: usize, i: usize| if back { f.checked_sub(i) } else { Some(f + i) };
    let mut images = Vec::new();
    for i in 0..=(n - out.len()) {
        let Some(img) = step(f0, i).filter(|f| *f >= 1).and_then(&mut frame_at) else {
            break;
        };
        images.push(img);
    }
    let refs: Vec<&ColorImage> = images.iter().map(|a| a.as_ref()).collect();
    let more = follow_template(&refs, b0, p)?;
    for (i, b) in more.into_iter().enumerate() {
        if let Some(f) = step(f0, i + 1) {
            out.push((f, b));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::video::synth::three_objects_scene;

    #[test]
    fn the_template_follows_a_moving_synthetic_object_within_iou_0_8() {
        let spec = three_objects_scene(None);
        // The bike: 20×27, moving (−1.5, 0.2) px/frame, from frame 30; followed from frame 40
        // for 60 frames, forward and back.
        let bike = &spec.objects[1];
        let frames: Vec<ColorImage> = (40..=100).map(|k| spec.frame(k)).collect();
        let refs: Vec<&ColorImage> = frames.iter().collect();
        let start = bike.bbox_at(40).unwrap();
        let got = follow_template(&refs, start, &FollowParams::default()).unwrap();
        assert_eq!(got.len(), 60, "followed to the end");
        for (i, b) in got.iter().enumerate() {
            let truth = bike.bbox_at(41 + i).unwrap();
            assert!(b.iou(&truth) >= 0.8, "frame {}: {b:?} vs {truth:?}", 41 + i);
        }
        // Copying the box (the old F) would be off by then.
        assert!(start.iou(&bike.bbox_at(100).unwrap()) < 0.5);
        let back: Vec<&ColorImage> = refs.iter().rev().copied().collect();
        let got =
            follow_template(&back, bike.bbox_at(100).unwrap(), &FollowParams::default()).unwrap();
        assert_eq!(got.len(), 60);
        assert!(got[59].iou(&start) >= 0.8);
    }

    #[test]
    fn the_template_stops_when_the_object_is_gone() {
        let mut spec = three_objects_scene(None);
        // The car leaves the scene after frame 59 (vanishes where it is).
        spec.objects[0].end_frame = 60;
        let car = spec.objects[0].clone();
        let frames: Vec<ColorImage> = (50..=80).map(|k| spec.frame(k)).collect();
        let refs: Vec<&ColorImage> = frames.iter().collect();
        let got =
            follow_template(&refs, car.bbox_at(50).unwrap(), &FollowParams::default()).unwrap();
        let xs: Vec<f64> = got.iter().map(|b| b.x).collect();
        assert_eq!(got.len(), 9, "frames 51-59, then lost: {xs:?}");
        for (i, b) in got.iter().enumerate() {
            let t = car.bbox_at(51 + i).unwrap();
            assert!(b.iou(&t) >= 0.8, "frame {}: {b:?} vs {t:?}", 51 + i);
        }
        // A box mostly out of the frame stops at once; no frames, no boxes.
        let out = BBox::new(-15.0, 10.0, 20.0, 20.0);
        assert!(follow_template(&refs, out, &FollowParams::default())
            .unwrap()
            .is_empty());
        assert!(follow_template(&[], out, &FollowParams::default())
            .unwrap()
            .is_empty());
    }

    /// A textured still background and a walker-like object (a 10×30 patch of its own texture)
    /// moving 2 px a frame, in a box twice as wide as it (background on both sides).
    fn walker(k: usize) -> (ColorImage, BBox) {
        let (w, h) = (120, 80);
        let ox = 30 + 2 * k;
        let mut data = vec![0u8; w * h * 3];
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) * 3;
                let on = x >= ox && x < ox + 10 && (25..55).contains(&y);
                // A hash of the pixel's place: the background's texture, or the object's own
                // (in its own coordinates, so it moves with it), whose lower part (the legs)
                // changes from frame to frame.
                let (u, v, salt) = if on {
                    (x - ox, y, 7 + k * usize::from(y >= 35))
                } else {
                    (x, y, 1)
                };
                let hsh = (u * 73 + v * 151 + salt * 997) * 2654435761 % 4294967296;
                let g = (hsh >> 24) as u8;
                let base: [i32; 3] = if on { [110, 120, 130] } else { [120, 120, 120] };
                for c in 0..3 {
                    data[i + c] = (base[c] + (g as i32 - 128) / 2).clamp(0, 255) as u8;
                }
            }
        }
        let img = ColorImage {
            width: w,
            height: h,
            data,
        };
        (img, BBox::new(ox as f64 - 5.0, 22.0, 20.0, 36.0))
    }

    #[test]
    fn the_central_template_keeps_up_where_the_whole_box_is_held_back_by_the_background() {
        let scene: Vec<(ColorImage, BBox)> = (0..=30).map(walker).collect();
        let refs: Vec<&ColorImage> = scene.iter().map(|(f, _)| f).collect();
        let p = FollowParams {
            max_rms: f64::INFINITY,
            ..FollowParams::default()
        };
        let got = follow_template(&refs, scene[0].1, &p).unwrap();
        assert_eq!(got.len(), 30);
        for (i, b) in got.iter().enumerate() {
            let t = scene[i + 1].1;
            assert!(b.iou(&t) >= 0.8, "frame {}: {b:?} vs {t:?}", i + 1);
        }
        let whole = FollowParams {
            inner: (1.0, 1.0),
            ..p
        };
        let got = follow_template(&refs, scene[0].1, &whole).unwrap();
        let worst = got
            .iter()
            .enumerate()
            .map(|(i, b)| b.iou(&scene[i + 1].1))
            .fold(1.0, f64::min);
        assert!(
            worst < 0.8,
            "the whole box kept up too: worst IoU {worst:.2}"
        );
    }
}
