//! What a clip tells about itself (`adapt_to_scene`; beyond the paper).
//!
//! The defaults were measured on two scenes: people at a crossing filmed at 7 frames per
//! second, cars on a highway at 30. A camera high above a freeway at 3 frames per second has
//! the same 640×480 frame but cars a tenth of the area, each moving its own length between two
//! frames, and dark grey cars that look like shadows on a grey road. Values tied to the scenes
//! they were tuned on (the smallest blob, the search window, the frames a new object needs to
//! be confirmed, the frames an object is kept unseen, shadow suppression) are therefore
//! checked against the clip itself before the first frame is judged:
//!
//! 1. **Probe** ([`probe`]): pairs of consecutive initialisation frames, spread over them, are
//!    judged against a copy of the background model just built (the real model is not
//!    touched), without shadow suppression, and their blobs found with a tenth of the smallest
//!    area. Measured: the blobs' median area and length (the longer side of the box), their
//!    median speed (each blob's displacement to the blob of the next frame that is the mutual
//!    nearest and unambiguous), the share of blobs the shadow rule would erase whole and the
//!    share of shadow-like pixels in a typical blob; the background's median grey and noise
//!    (the model's median std) and the objects' contrast (the median largest channel
//!    difference of their pixels from the background). Medians of sizes are weighted by area
//!    (the objects that make the foreground, not the specks of noise that are most blobs).
//! 2. **Adapt** ([`SceneMeasure::adapt`], in [`crate::params::scene`]), each rule only ever
//!    relaxing a value, so a scene like the two the defaults were tuned on keeps them (but
//!    for `absorb_frames` on the highway, whose slow cars the paper's 15 frames ate):
//!    - `min_area` at most [`AREA_SHARE`] of the median blob area;
//!    - `search_window` at least [`SPEED_REACH`] times the median speed;
//!    - the time constants (`confirm_hits`, `confirm_window`, `max_missed`, `reid_frames`,
//!      `split_wide_after`) in units of the frames an object takes to move its own length
//!      (`length / speed`): below [`REFERENCE_FRAMES_PER_LENGTH`] they shrink in proportion
//!      (an object in view for a dozen frames can not be asked for 8 detections in 12);
//!    - `absorb_frames` at least those frames (a pixel inside a moving object stays
//!      foreground that long; absorbed sooner, a slow object is eaten from the inside), at most
//!      [`ABSORB_MOST`] times the value given;
//!    - `min_std` in proportion to the light the scene gets: the lower of its exposure
//!      (√(noise × the objects' contrast)) over [`EXPOSURE_REFERENCE`] and its background's
//!      median grey over [`BRIGHTNESS_REFERENCE`], never below [`LEAST_FLOOR_SHARE`] of it
//!      (less light makes smaller contrasts; the floor is in grey levels); the blobs are then
//!      measured again at the lowered floor;
//!    - the closing and opening radii at most a fraction of the blob length
//!      ([`CLOSE_PER_LENGTH`], [`OPEN_PER_LENGTH`]): larger elements join neighbours;
//!    - shadow suppression off when more than [`DARK_SHARE`] of the blobs would be erased
//!      whole by it, or the typical blob is more than [`SHADOW_LIKE_SHARE`] shadow-like: a
//!      cast shadow is attached to the object that casts it and is a small part of its blob;
//!      a blob that is largely "shadow" is a dark object; when it would lose more than
//!      [`LOST_SHARE`] of the objects' area (each probed frame is also judged with the rule,
//!      as the run would: a blob found without it that no blob found with it matches at IoU
//!      0.5 is lost); and when more than [`CLIPPED_SHARE`] of the background is clipped
//!      (over-exposed: no shadow can be told).
//!
//! The measure and what it changed are kept ([`SceneMeasure`], [`Adaptation`]): `track`
//! writes them to `scene.json`, `params --describe CLIP` prints them.

use super::background::BackgroundModel;
use super::blobs::Blob;
use super::detect::{detect_packed, DetectScratch};
use super::roi::Roi;
use super::shadow::ShadowRule;
use crate::image::ColorImage;
pub use crate::params::scene::*;
use crate::params::Resolved;
use crate::Result;

/// Pairs of consecutive frames probed (spread over the initialisation frames).
pub const PROBE_PAIRS: usize = 10;
/// A blob is erased whole when at least this share of its pixels is shadow-like.
const DARK_PIXELS: f64 = 0.85;
/// Passes of the probe at most, each at the floor the last one's exposure asked for.
const FLOOR_PASSES: usize = 5;
/// The floor is settled when a pass would move it by less than this (grey levels).
const FLOOR_SETTLED: f64 = 0.25;
/// Fewer blobs than this, or fewer speed matches, tell nothing (the values stay).
const MIN_BLOBS: usize = 8;

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// The median grey level (0.114 B + 0.587 G + 0.299 R) of every 7th pixel of a BGR image.
fn brightness(bgr: &[f32]) -> Option<f64> {
    let mut grey: Vec<f64> = bgr
        .chunks_exact(3)
        .step_by(7)
        .map(|p| 0.114 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.299 * f64::from(p[2]))
        .collect();
    median(&mut grey)
}

/// The value below which half of the total weight lies (`values` paired with weights).
fn weighted_median(v: &mut [(f64, f64)]) -> Option<f64> {
    let total: f64 = v.iter().map(|p| p.1).sum();
    if v.is_empty() || total <= 0.0 {
        return None;
    }
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut acc = 0.0;
    for &(x, w) in v.iter() {
        acc += w;
        if acc >= total / 2.0 {
            return Some(x);
        }
    }
    v.last().map(|p| p.0)
}

/// The share of a blob's pixels (in `mask`) that `rule` calls shadow over `mean`.
fn shadow_share(
    blob: &Blob,
    mask: &crate::image::Mask,
    frame: &ColorImage,
    mean: &[f32],
    rule: &ShadowRule,
) -> f64 {
    let b = blob.bbox;
    let (x0, y0) = (b.x.max(0.0) as usize, b.y.max(0.0) as usize);
    let x1 = ((b.x + b.w) as usize).min(mask.width);
    let y1 = ((b.y + b.h) as usize).min(mask.height);
    let (mut on, mut dark) = (0u64, 0u64);
    for y in y0..y1 {
        for x in x0..x1 {
            let i = y * mask.width + x;
            if mask.data[i] == 0 {
                continue;
            }
            on += 1;
            let p = [
                frame.data[3 * i],
                frame.data[3 * i + 1],
                frame.data[3 * i + 2],
            ];
            if rule.is_shadow(p, &mean[3 * i..3 * i + 3]) {
                dark += 1;
            }
        }
    }
    if on == 0 {
        0.0
    } else {
        dark as f64 / on as f64
    }
}

/// Speeds of blobs matched between two consecutive frames: each blob of `b` to its nearest
/// blob of `a` when that is mutual, closer than twice the blob's length, and the second
/// nearest is at least 1.5 times as far.
/// Appends, for every 3rd foreground pixel of `blobs`, its largest channel difference from the
/// background's `mean`.
fn contrast_of(
    blobs: &[Blob],
    mask: &crate::image::Mask,
    frame: &ColorImage,
    mean: &[f32],
    out: &mut Vec<f64>,
) {
    for blob in blobs {
        let b = blob.bbox;
        let (x0, y0) = (b.x.max(0.0) as usize, b.y.max(0.0) as usize);
        let x1 = ((b.x + b.w) as usize).min(mask.width);
        let y1 = ((b.y + b.h) as usize).min(mask.height);
        for y in y0..y1 {
            for x in (x0..x1).step_by(3) {
                let i = y * mask.width + x;
                if mask.data[i] == 0 {
                    continue;
                }
                let d = (0..3)
                    .map(|c| (f32::from(frame.data[3 * i + c]) - mean[3 * i + c]).abs())
                    .fold(0.0f32, f32::max);
                out.push(f64::from(d));
            }
        }
    }
}

fn speeds(a: &[Blob], b: &[Blob], out: &mut Vec<f64>) {
    let dist = |p: &Blob, q: &Blob| {
        let (dx, dy) = (p.centroid.0 - q.centroid.0, p.centroid.1 - q.centroid.1);
        (dx * dx + dy * dy).sqrt()
    };
    let nearest = |p: &Blob, set: &[Blob]| -> Option<(usize, f64, f64)> {
        let mut best: Option<(usize, f64)> = None;
        let mut second = f64::INFINITY;
        for (i, q) in set.iter().enumerate() {
            let d = dist(p, q);
            match best {
                Some((_, bd)) if d >= bd => second = second.min(d),
                _ => {
                    if let Some((_, bd)) = best {
                        second = second.min(bd);
                    }
                    best = Some((i, d));
                }
            }
        }
        best.map(|(i, d)| (i, d, second))
    };
    for (j, p) in b.iter().enumerate() {
        let Some((i, d, second)) = nearest(p, a) else {
            continue;
        };
        let length = p.bbox.w.max(p.bbox.h);
        if d > 2.0 * length || second < 1.5 * d {
            continue;
        }
        if nearest(&a[i], b).map(|(k, _, _)| k) != Some(j) {
            continue;
        }
        out.push(d);
    }
}

/// Measures the scene on pairs of consecutive frames of `frames` (the initialisation frames),
/// against a copy of `model` (see the module docs). `params` are the resolved parameters.
///
/// The exposure is measured first: when it lowers the std floor
/// ([`SceneMeasure::std_floor`]), the blobs are measured again with the lowered floor, as the
/// run will judge them (at the full floor a dark scene's objects break into pieces, and the
/// sizes and speeds would be those of the pieces). The objects' contrast is measured on the
/// pixels the floor lets through, so a high floor hides the faint ones and overstates it: the
/// floor is lowered again from the contrast measured at the lowered floor, until it moves less
/// than [`FLOOR_SETTLED`] grey levels (at most [`FLOOR_PASSES`] passes; half the light then
/// halves the floor, as the noise says, where one pass lowered it to 0.58).
pub fn probe(
    frames: &[ColorImage],
    model: &BackgroundModel,
    params: &Resolved,
    roi: Option<&Roi>,
) -> Result<SceneMeasure> {
    let still = Still::of(model);
    let mut measure = probe_at(frames, model, &still, params, roi)?;
    let mut at = params.min_std;
    for _ in 1..FLOOR_PASSES {
        let Some((floor, _)) = measure.std_floor(params.min_std) else {
            break;
        };
        if at - floor < FLOOR_SETTLED {
            break;
        }
        at = floor;
        let lowered = params.changed(|p| p.min_std = floor);
        measure = probe_at(frames, model, &still, &lowered, roi)?;
    }
    Ok(measure)
}

/// What the probe measures of the model itself (the same in every pass).
struct Still {
    brightness: Option<f64>,
    noise: Option<f64>,
    clipped: Option<f64>,
}

impl Still {
    fn of(model: &BackgroundModel) -> Self {
        let mean = model.mean();
        Self {
            brightness: brightness(&mean),
            noise: median(
                &mut model
                    .std()
                    .iter()
                    .step_by(7)
                    .map(|&v| f64::from(v))
                    .collect::<Vec<_>>(),
            ),
            clipped: clipped_share(&mean),
        }
    }
}

/// One pass of [`probe`] with the given parameters.
fn probe_at(
    frames: &[ColorImage],
    model: &BackgroundModel,
    still: &Still,
    params: &Resolved,
    roi: Option<&Roi>,
) -> Result<SceneMeasure> {
    let n = frames.len();
    let rule = ShadowRule::of(params);
    let probe_params = params.changed(|p| p.min_area = (p.min_area / 10).max(4));
    let mut scratch = DetectScratch::default();
    let mut shadowed = DetectScratch::default();
    let mut with_and_without: Vec<(Vec<Blob>, Vec<Blob>)> = Vec::new();
    let (mut areas, mut lengths) = (Vec::new(), Vec::new());
    let mut shadow_shares = Vec::new();
    let mut contrasts = Vec::new();
    let mut pairs_found: Vec<(Vec<Blob>, Vec<Blob>)> = Vec::new();
    let (mut judged, mut dark, mut blobs) = (0usize, 0usize, 0usize);
    let pairs = if n < 2 { 0 } else { PROBE_PAIRS.min(n - 1) };
    // One copy of the model and one widened mean, their buffers reused from pair to pair.
    let mut copy = model.clone();
    let mut mean = Vec::new();
    for k in 0..pairs {
        let start = k * (n - 1) / pairs;
        if k > 0 {
            copy.copy_from(model);
        }
        let mut pair = Vec::with_capacity(2);
        for f in &frames[start..start + 2] {
            copy.apply_bits_shadowed(f, params, &mut scratch.bits, None)?;
            // The model's mean after this frame (the shadow rule's and the contrast's).
            copy.mean_into(&mut mean);
            if let Some(rule) = &rule {
                // The same frame as the run would judge it: the shadow rule, then the shadow
                // inside objects given back.
                shadowed.bits.clone_from(&scratch.bits);
                super::shadow::suppress(&mut shadowed.bits, f, &mean, rule)?;
                copy.fill_enclosed_shadow(&mut shadowed.bits, params)?;
            }
            let (mask, found) = detect_packed(&mut scratch, &probe_params, roi)?;
            if rule.is_some() {
                let (_, kept) = detect_packed(&mut shadowed, &probe_params, roi)?;
                with_and_without.push((found.clone(), kept));
            }
            judged += 1;
            contrast_of(&found, &mask, f, &mean, &mut contrasts);
            if let Some(rule) = &rule {
                for b in &found {
                    let share = shadow_share(b, &mask, f, &mean, rule);
                    dark += usize::from(share >= DARK_PIXELS);
                    shadow_shares.push((share, f64::from(b.area)));
                }
            }
            blobs += found.len();
            // Weighted by area: the sizes of the objects that make the foreground, not of
            // the specks of noise that are most blobs.
            areas.extend(found.iter().map(|b| (f64::from(b.area), f64::from(b.area))));
            lengths.extend(
                found
                    .iter()
                    .map(|b| (b.bbox.w.max(b.bbox.h), f64::from(b.area))),
            );
            pair.push(found);
        }
        let mut it = pair.into_iter();
        if let (Some(a), Some(b)) = (it.next(), it.next()) {
            pairs_found.push((a, b));
        }
    }
    let enough = blobs >= MIN_BLOBS;
    let median_area = weighted_median(&mut areas).filter(|_| enough);
    // Speeds of the blobs of at least a quarter of the typical object's area.
    let floor = median_area.map_or(0.0, |a| 0.25 * a);
    // The objects' area the shadow rule would lose (see `SceneMeasure::shadow_lost_share`).
    let (mut objects, mut lost) = (0.0, 0.0);
    for (raw, kept) in &with_and_without {
        for b in raw.iter().filter(|b| f64::from(b.area) >= floor) {
            objects += f64::from(b.area);
            if !kept.iter().any(|k| k.bbox.iou(&b.bbox) >= 0.5) {
                lost += f64::from(b.area);
            }
        }
    }
    let mut moved = Vec::new();
    for (a, b) in &pairs_found {
        let big = |v: &[Blob]| -> Vec<Blob> {
            v.iter()
                .copied()
                .filter(|x| f64::from(x.area) >= floor)
                .collect()
        };
        speeds(&big(a), &big(b), &mut moved);
    }
    Ok(SceneMeasure {
        frames: judged,
        blobs,
        median_area,
        median_length: weighted_median(&mut lengths).filter(|_| enough),
        speed_matches: moved.len(),
        median_speed: median(&mut moved).filter(|_| moved.len() >= MIN_BLOBS),
        dark_share: (rule.is_some() && blobs > 0).then(|| dark as f64 / blobs as f64),
        median_shadow_share: weighted_median(&mut shadow_shares),
        median_brightness: still.brightness,
        median_contrast: median(&mut contrasts).filter(|_| enough),
        median_noise: still.noise,
        clipped_share: still.clipped,
        shadow_lost_share: (enough && objects > 0.0).then(|| lost / objects),
    })
}

/// The share of the pixels of a BGR image (every 7th) with a channel at
/// [`super::shadow::CLIPPED`] or more.
fn clipped_share(bgr: &[f32]) -> Option<f64> {
    let (mut n, mut clipped) = (0usize, 0usize);
    for p in bgr.chunks_exact(3).step_by(7) {
        n += 1;
        clipped += usize::from(p[0].max(p[1]).max(p[2]) >= super::shadow::CLIPPED);
    }
    (n > 0).then(|| clipped as f64 / n as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::BBox;

    fn blob(x: f64, y: f64, w: f64, h: f64) -> Blob {
        Blob {
            area: (w * h) as u32,
            bbox: BBox::new(x, y, w, h),
            centroid: (x + w / 2.0, y + h / 2.0),
        }
    }

    #[test]
    fn speeds_match_mutual_unambiguous_neighbours() {
        let a = vec![blob(0.0, 0.0, 10.0, 10.0), blob(100.0, 0.0, 10.0, 10.0)];
        let b = vec![blob(6.0, 0.0, 10.0, 10.0), blob(103.0, 4.0, 10.0, 10.0)];
        let mut v = Vec::new();
        speeds(&a, &b, &mut v);
        assert_eq!(v, vec![6.0, 5.0]);
        // Two candidates at nearly the same distance: ambiguous, not used.
        let a = vec![blob(0.0, 0.0, 10.0, 10.0), blob(12.0, 0.0, 10.0, 10.0)];
        let b = vec![blob(6.0, 0.0, 10.0, 10.0)];
        v.clear();
        speeds(&a, &b, &mut v);
        assert!(v.is_empty());
    }
}
