//! The values adapted to a scene from what its first frames showed (`adapt_to_scene`): the
//! policy of [`crate::pipeline::scene`], which measures. Pure: a [`SceneMeasure`] and resolved
//! parameters in, adapted parameters and the list of changes out, so that the app's re-runs of
//! later stages apply the very changes the run made ([`Params::resolved`]).

use super::{Params, Resolved};
use serde::Serialize;

/// The smallest area kept is at most this share of the median blob area.
pub const AREA_SHARE: f64 = 0.3;
/// The search window reaches at least this many times the median speed.
pub const SPEED_REACH: f64 = 2.5;
/// Frames an object takes to move its own length at or above which the time constants are
/// kept as given.
pub const REFERENCE_FRAMES_PER_LENGTH: f64 = 6.0;
/// `absorb_frames` is raised to the frames an object takes to move its own length (a pixel
/// inside a moving object stays foreground about that long; absorbed sooner, slow objects are
/// eaten from the inside and break up), at most this many times the value given (a ghost, an
/// object gone from where the background was learnt, still clears). On the CDnet highway
/// (cars 29 px long moving 0.8 px per frame in the initialisation frames: 36–37 frames
/// per length) it took MOTA over frames 470–1700 from 0.825 to 0.925 and the mask's F-measure
/// over 470–700 from 0.913 to 0.974; PETS (14 frames per length) and the NGSIM freeway (1) keep
/// the paper's 15.
pub const ABSORB_MOST: f64 = 4.0;
/// The closing radius is at most the median blob length over this (a larger element joins
/// objects side by side), the opening radius at most the length over [`OPEN_PER_LENGTH`],
/// rounded down: objects under twice that long are not opened (their masks are thin and
/// broken, and a 3×3 opening cut far cars down to their lower part).
pub const CLOSE_PER_LENGTH: f64 = 14.0;
pub const OPEN_PER_LENGTH: f64 = 28.0;
/// Share of blobs erased whole by shadow suppression above which it is turned off.
pub const DARK_SHARE: f64 = 0.25;
/// The std floor (`min_std`, grey levels) holds when the scene's exposure — the geometric
/// mean of its noise and of its objects' contrast ([`SceneMeasure::exposure`]) — is at least
/// this (PETS, where the floor of 20 was tuned, measures 15.6); below it the floor is scaled
/// down in proportion (the bundled highway and NGSIM 13.9, CDnet's highway 14.3: 18.6–19.1,
/// each better than 20 there). Both the noise and the contrast scale with the light a camera
/// gets: half the light halves them and the exposure, whatever the scene's colours (the
/// background's brightness alone depends on the road's colour as much as on the light: it
/// kept the floor at ¾ on the NGSIM freeway at half the light; it is now a second measure,
/// the lower of the two deciding, [`BRIGHTNESS_REFERENCE`]).
pub const EXPOSURE_REFERENCE: f64 = 15.0;
/// The std floor is never lowered below this share of `min_std`: below it, what the exposure
/// measures is compression flattening the noise, not the light (the highway at half the light,
/// half the size and JPEG quality 20 measured an exposure of 3.2: a floor of 4.8 found blocks).
pub const LEAST_FLOOR_SHARE: f64 = 0.5;
/// The background's median grey level at or above which the light is taken as full: PETS's
/// (110), where the floor of 20 was tuned. Below it the floor is scaled down in proportion
/// when the exposure does not lower it more ([`SceneMeasure::light`]): the CDnet highway at
/// half the light every 4th frame (grey 67) measures an exposure of 13.2 — its noise, the
/// model's std over 400 frames of traffic, is 3.7 times what it is at every frame — and scored
/// MOTA 0.777 with the floor at 17.6, 0.929 at 12.2. Mid grey (128) as the reference lowered
/// PETS's own floor to 17.2 and cost its variants up to 0.016 MOTA, and counted 22 people
/// instead of 20 on vtest.avi at 1920×1080.
pub const BRIGHTNESS_REFERENCE: f64 = 110.0;
/// Shadow suppression is also turned off when the typical blob (the area-weighted median) has
/// more than this share of shadow-like pixels: a cast shadow beside an object is a small part
/// of its blob (5–8 % on the highway and at PETS), the body of a dark car on a grey road is not
/// (21 % on the NGSIM freeway, whose cars the rule cuts into pieces).
pub const SHADOW_LIKE_SHARE: f64 = 0.15;
/// Shadow suppression is also turned off when it would lose more than this share of the
/// objects' area in the probed frames ([`SceneMeasure::shadow_lost_share`]): what the rule
/// erases whole or breaks is not a shadow. The NGSIM freeway and its variants lose 12–17 %
/// (their dark cars), PETS and its variants up to 6 %, the highways up to 4 % (every variant
/// of the suite, and the freeway at 3/4 size, 0.7 of the light and JPEG 30, whose typical blob
/// is only 12 % shadow-like, under [`SHADOW_LIKE_SHARE`]: F1 0.654 with suppression, 0.792
/// without).
pub const LOST_SHARE: f64 = 0.10;
/// Shadow suppression is also turned off when more than this share of the background is
/// clipped ([`crate::pipeline::shadow::CLIPPED`] or brighter in a channel): an over-exposed
/// scene, whose shadows cannot be told from grey objects (PETS has 1.5 % clipped, the highways
/// and NGSIM under 0.1 %; at 1.6 times the light PETS has 33 %, the CDnet highway 24 %, and
/// with suppression off their MOTA / IDF1 went from 0.638 / 0.482 to 0.641 / 0.651 and from
/// 0.327 / 0.612 to 0.454 / 0.648).
pub const CLIPPED_SHARE: f64 = 0.10;

/// What the probe measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SceneMeasure {
    /// Frames judged by the probe.
    pub frames: usize,
    /// Blobs found in them.
    pub blobs: usize,
    /// Median blob area (px²), weighted by area (half of the foreground's pixels are in blobs
    /// at least this large), `null` with too few blobs.
    pub median_area: Option<f64>,
    /// Median blob length, the longer side of its box (px), weighted by area.
    pub median_length: Option<f64>,
    /// Blob displacements matched between consecutive frames.
    pub speed_matches: usize,
    /// Median speed of the matched blobs (px per frame).
    pub median_speed: Option<f64>,
    /// Share of blobs whose pixels are almost all shadow-like (`null` without shadow
    /// suppression).
    pub dark_share: Option<f64>,
    /// Median grey level of the background (the model's mean, 0–255).
    pub median_brightness: Option<f64>,
    /// Median over blobs, weighted by area, of the share of their pixels that are shadow-like
    /// (`null` without shadow suppression).
    pub median_shadow_share: Option<f64>,
    /// Median over the blobs' pixels of their largest channel difference from the
    /// background's mean (grey levels): how far the objects stand out.
    pub median_contrast: Option<f64>,
    /// Median of the background model's standard deviation (grey levels): the noise.
    pub median_noise: Option<f64>,
    /// Share of the background's pixels that are clipped (a channel of the model's mean at
    /// [`crate::pipeline::shadow::CLIPPED`] or more).
    pub clipped_share: Option<f64>,
    /// Share of the objects' area (blobs of at least a quarter of the median area) that the
    /// shadow rule would lose: blobs found without it that no blob found with it (and the
    /// shadow inside objects given back) matches at IoU 0.5 (`null` without shadow
    /// suppression, or with too few blobs).
    #[serde(default)]
    pub shadow_lost_share: Option<f64>,
}

/// One value the scene changed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Change {
    pub key: &'static str,
    pub from: f64,
    pub to: f64,
    pub why: String,
}

/// The measure and the changes made from it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Adaptation {
    pub measure: SceneMeasure,
    pub changes: Vec<Change>,
}

/// A value as the scene's changes show it: at most two decimals, without trailing zeros
/// (`18.53`, `2`).
pub fn short_number(v: f64) -> String {
    let s = format!("{v:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

impl Adaptation {
    /// What was measured and what it changed, one line each, as `params --describe` prints
    /// them and the app's parameters panel shows them.
    pub fn describe(&self) -> Vec<String> {
        let m = &self.measure;
        let f = |v: Option<f64>, unit: &str| {
            v.map(|v| format!("{v:.1} {unit}").trim_end().to_string())
                .unwrap_or_else(|| "not measured (too few blobs)".into())
        };
        let mut out = vec![format!(
            "scene: {} blobs in {} frames; median area {}, length {}, speed {} ({} matches){}",
            m.blobs,
            m.frames,
            f(m.median_area, "px²"),
            f(m.median_length, "px"),
            f(m.median_speed, "px/frame"),
            m.speed_matches,
            m.dark_share
                .zip(m.median_shadow_share)
                .map(|(d, s)| format!(
                    "; {:.0} % of the blobs all shadow-like, median shadow-like share {:.0} %",
                    100.0 * d,
                    100.0 * s
                ))
                .unwrap_or_default()
        )];
        out.push(format!(
            "scene: background median grey {}, noise (median std) {}, objects' median contrast {}: exposure {}; {} of the background clipped",
            f(m.median_brightness, ""),
            f(m.median_noise, ""),
            f(m.median_contrast, ""),
            m.exposure().map_or("not measured".into(), |e| format!("{e:.2}")),
            m.clipped_share
                .map_or("none measured".into(), |c| format!("{:.1} %", 100.0 * c))
        ));
        if let Some(l) = m.light() {
            out.push(format!(
                "scene: {:.0} % of the light the floor was tuned for (the lower of exposure / {EXPOSURE_REFERENCE} and grey / {BRIGHTNESS_REFERENCE})",
                100.0 * l.min(1.0)
            ));
        }
        if let Some(l) = m.shadow_lost_share {
            out.push(format!(
                "scene: the shadow rule would lose {:.1} % of the objects' area",
                100.0 * l
            ));
        }
        if self.changes.is_empty() {
            out.push("adapt_to_scene: every value kept".into());
        }
        for c in &self.changes {
            out.push(format!(
                "adapt_to_scene: {} {} -> {} ({})",
                c.key,
                short_number(c.from),
                short_number(c.to),
                c.why
            ));
        }
        out
    }
}

impl SceneMeasure {
    /// The geometric mean of the noise and the objects' contrast (grey levels), when both were
    /// measured.
    pub fn exposure(&self) -> Option<f64> {
        Some((self.median_noise? * self.median_contrast?).max(0.0).sqrt())
    }

    /// The share of the light a camera exposed as the scenes the floor was tuned on gets, as
    /// two measures tell it: the exposure over [`EXPOSURE_REFERENCE`] and the background's
    /// brightness over [`BRIGHTNESS_REFERENCE`], the lower of the two (each can be fooled: the
    /// noise of the exposure is inflated where traffic passes over the pixels while the model
    /// is built, a road's brightness is as much its colour as the light).
    pub fn light(&self) -> Option<f64> {
        let exposure = self.exposure().map(|e| e / EXPOSURE_REFERENCE);
        let brightness = self.median_brightness.map(|b| b / BRIGHTNESS_REFERENCE);
        match (exposure, brightness) {
            (Some(e), Some(b)) => Some(e.min(b)),
            (e, b) => e.or(b),
        }
    }

    /// The std floor for this scene's light ([`Self::light`]), and the light, when it lowers
    /// `min_std`.
    pub fn std_floor(&self, min_std: f64) -> Option<(f64, f64)> {
        let light = self.light()?;
        (light < 1.0 && min_std > 0.0)
            .then(|| ((min_std * light.max(LEAST_FLOOR_SHARE)).max(1.0), light))
    }

    /// The closing and opening radii capped by the blob length (see [`CLOSE_PER_LENGTH`]).
    fn cap_radii(&self, q: &mut Params, change: &mut impl FnMut(&'static str, f64, f64, String)) {
        let Some(length) = self.median_length else {
            return;
        };
        // Elements that would join neighbouring objects into one blob.
        for (key, per) in [
            ("close_radius", CLOSE_PER_LENGTH),
            ("open_radius", OPEN_PER_LENGTH),
        ] {
            // An opening erases what is thinner than its element: objects under twice
            // OPEN_PER_LENGTH long are not opened at all (their masks are thin and broken).
            let cap = if key == "open_radius" {
                (length / per).floor() as u32
            } else {
                ((length / per).round() as u32).max(1)
            };
            let (x, y) = match key {
                "close_radius" => (q.close_radius, q.radii_y().0),
                _ => (q.open_radius, q.radii_y().1),
            };
            if x.max(y) > cap {
                change(
                    key,
                    f64::from(x.max(y)),
                    f64::from(cap),
                    format!("1/{per} of the median blob length {length:.0} px"),
                );
                let clamp = |v: u32| v.min(cap);
                match (key, q.frame_axes.as_mut()) {
                    ("close_radius", Some(a)) => a.close_radius_y = clamp(a.close_radius_y),
                    ("open_radius", Some(a)) => a.open_radius_y = clamp(a.open_radius_y),
                    _ => {}
                }
                if key == "close_radius" {
                    q.close_radius = clamp(q.close_radius);
                } else {
                    q.open_radius = clamp(q.open_radius);
                }
            }
        }
    }

    /// Why shadow suppression should be off for this scene (see [`Self::adapt`]), or `None`.
    fn shadows_off(&self) -> Option<String> {
        let whole = self.dark_share.filter(|&d| d > DARK_SHARE);
        let typical = self.median_shadow_share.filter(|&d| d > SHADOW_LIKE_SHARE);
        let clipped = self.clipped_share.filter(|&c| c > CLIPPED_SHARE);
        let lost = self.shadow_lost_share.filter(|&l| l > LOST_SHARE);
        match (whole, typical, clipped, lost) {
            (Some(d), _, _, _) => Some(format!(
                "{:.0} % of the blobs are all shadow-like: dark objects, not shadows",
                100.0 * d
            )),
            (_, Some(t), _, _) => Some(format!(
                "a typical blob is {:.0} % shadow-like (more than {:.0} %): the objects are as dark as shadows",
                100.0 * t,
                100.0 * SHADOW_LIKE_SHARE
            )),
            (_, _, Some(c), _) => Some(format!(
                "{:.0} % of the background is clipped (more than {:.0} %): over-exposed, its shadows cannot be told from grey objects",
                100.0 * c,
                100.0 * CLIPPED_SHARE
            )),
            (_, _, _, Some(l)) => Some(format!(
                "the shadow rule would lose {:.0} % of the objects' area (more than {:.0} %): what it erases or breaks are objects as dark as shadows",
                100.0 * l,
                100.0 * LOST_SHARE
            )),
            _ => None,
        }
    }

    /// The parameters for this scene, from parameters `p` resolved at the clip's frame size
    /// (see the module docs), at the same size, with the list of what changed.
    pub fn adapt(&self, p: &Resolved) -> (Resolved, Adaptation) {
        let mut q = p.params.clone();
        let mut changes = Vec::new();
        let mut change = |key: &'static str, from: f64, to: f64, why: String| {
            if from != to {
                changes.push(Change { key, from, to, why });
            }
        };
        if let Some(area) = self.median_area {
            let cap = (AREA_SHARE * area).round().max(1.0) as u32;
            if cap < q.min_area {
                change(
                    "min_area",
                    f64::from(q.min_area),
                    f64::from(cap),
                    format!("{AREA_SHARE} of the median blob area {area:.0} px²"),
                );
                q.min_area = cap;
            }
        }
        self.cap_radii(&mut q, &mut change);
        if let Some((floor, light)) = self.std_floor(q.min_std) {
            let exposure = self.exposure().unwrap_or(f64::NAN);
            let grey = self.median_brightness.unwrap_or(f64::NAN);
            change(
                "min_std",
                q.min_std,
                floor,
                format!(
                    "the scene gets {:.0} % of the light (its exposure {exposure:.1} = √(noise × contrast) against {EXPOSURE_REFERENCE}, its background's grey {grey:.0} against {BRIGHTNESS_REFERENCE}, the lower): contrasts are smaller",
                    100.0 * light
                ),
            );
            q.min_std = floor;
        }
        if let Some(speed) = self.median_speed {
            let reach = SPEED_REACH * speed;
            if reach > q.search_window {
                change(
                    "search_window",
                    q.search_window,
                    reach,
                    format!("{SPEED_REACH} times the median speed {speed:.1} px/frame"),
                );
                q.search_window = reach;
            }
        }
        if let (Some(length), Some(speed)) = (self.median_length, self.median_speed) {
            let per_length = length / speed.max(0.25);
            let f = per_length / REFERENCE_FRAMES_PER_LENGTH;
            if f < 1.0 {
                let why = format!(
                    "objects move their length ({length:.0} px) in {per_length:.1} frames (< {REFERENCE_FRAMES_PER_LENGTH})"
                );
                let scaled =
                    |v: u32, floor: u32| ((f64::from(v) * f).round() as u32).max(floor).min(v);
                let hits = scaled(q.confirm_hits, 2);
                let window = scaled(q.confirm_window, hits + 1).max(hits);
                let missed = scaled(q.max_missed, 2);
                let reid = if q.reid_frames == 0 {
                    0
                } else {
                    scaled(q.reid_frames, missed + 1)
                };
                let split = if q.split_wide_after == 0 {
                    0
                } else {
                    scaled(q.split_wide_after, 2)
                };
                for (key, old, new) in [
                    ("confirm_hits", q.confirm_hits, hits),
                    ("confirm_window", q.confirm_window, window),
                    ("max_missed", q.max_missed, missed),
                    ("reid_frames", q.reid_frames, reid),
                    ("split_wide_after", q.split_wide_after, split),
                ] {
                    change(key, f64::from(old), f64::from(new), why.clone());
                }
                q.confirm_hits = hits;
                q.confirm_window = window;
                q.max_missed = missed;
                q.reid_frames = reid;
                q.split_wide_after = split;
            }
            let most = (ABSORB_MOST * f64::from(q.absorb_frames)).round();
            let absorb = per_length.ceil().min(most) as u32;
            if absorb > q.absorb_frames {
                change(
                    "absorb_frames",
                    f64::from(q.absorb_frames),
                    f64::from(absorb),
                    format!(
                        "objects move their length ({length:.0} px) in {per_length:.1} frames: a pixel they cover stays foreground that long"
                    ),
                );
                q.absorb_frames = absorb;
            }
        }
        if q.shadows {
            if let Some(why) = self.shadows_off() {
                change("shadows", 1.0, 0.0, why);
                q.shadows = false;
            }
        }
        let q = Resolved {
            params: q,
            frame: p.frame,
        };
        (
            q,
            Adaptation {
                measure: *self,
                changes,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn measure(area: f64, length: f64, speed: f64, dark: f64) -> SceneMeasure {
        SceneMeasure {
            frames: 20,
            blobs: 100,
            median_area: Some(area),
            median_length: Some(length),
            speed_matches: 50,
            median_speed: Some(speed),
            dark_share: Some(dark),
            median_shadow_share: Some(dark),
            median_brightness: Some(140.0),
            median_contrast: None,
            median_noise: None,
            clipped_share: Some(0.0),
            shadow_lost_share: Some(0.0),
        }
    }

    #[test]
    fn a_scene_like_the_tuned_ones_keeps_the_values() {
        let p = Params::recommended().at_frame_size(640, 480);
        // People of 2000 px², 80 px tall, walking 6 px a frame (PETS measures 89 px and 6.3);
        // few dark blobs.
        let (q, a) = measure(2000.0, 80.0, 6.0, 0.05).adapt(&p);
        assert_eq!(q, p);
        assert!(a.changes.is_empty(), "{:?}", a.changes);
    }

    #[test]
    fn slow_objects_are_not_absorbed_while_they_cover_a_pixel() {
        let p = Params::recommended().at_frame_size(320, 240);
        assert_eq!(p.absorb_frames, 15);
        // The CDnet highway's cars: 29 px long, 0.8 px a frame: 36.25 frames per length.
        let (q, a) = measure(510.0, 29.0, 0.8, 0.0).adapt(&p);
        assert_eq!(q.absorb_frames, 37);
        assert!(a
            .changes
            .iter()
            .any(|c| c.key == "absorb_frames" && c.to == 37.0));
        // Objects that move their length in fewer frames than given: kept.
        let (q, _) = measure(510.0, 29.0, 2.5, 0.0).adapt(&p);
        assert_eq!(q.absorb_frames, 15);
        // Hardly moving: at most four times the value given.
        let (q, _) = measure(510.0, 29.0, 0.1, 0.0).adapt(&p);
        assert_eq!(q.absorb_frames, 60);
    }

    #[test]
    fn objects_shorter_than_twice_the_open_share_are_not_opened() {
        let p = Params::recommended().at_frame_size(160, 120);
        assert_eq!(p.open_radius, 1);
        // Cars of 112 px², 15 px long (the CDnet highway at half the size): no opening.
        let (q, a) = measure(112.0, 15.0, 0.5, 0.0).adapt(&p);
        assert_eq!(q.open_radius, 0);
        assert!(a
            .changes
            .iter()
            .any(|c| c.key == "open_radius" && c.to == 0.0));
        assert!(q.close_radius >= 1, "closing stays");
        // 30 px long at 640×480 (NGSIM): opened with radius 1, not 0.
        let p = Params::recommended().at_frame_size(640, 480);
        let (q, _) = measure(450.0, 30.0, 3.0, 0.0).adapt(&p);
        assert_eq!(q.open_radius, 1);
    }

    #[test]
    fn small_fast_dark_objects_relax_the_values() {
        let p = Params::recommended().at_frame_size(640, 480);
        // Cars of 450 px², 30 px long, moving 28 px a frame, half of them all shadow-like.
        let (q, a) = measure(450.0, 30.0, 28.0, 0.5).adapt(&p);
        assert_eq!(q.min_area, 135);
        assert!((q.search_window - 70.0).abs() < 1e-9);
        assert_eq!(q.confirm_hits, 2);
        assert!(q.confirm_window > q.confirm_hits);
        assert!(q.max_missed >= 2 && q.max_missed < p.max_missed);
        assert!(!q.shadows);
        let keys: Vec<&str> = a.changes.iter().map(|c| c.key).collect();
        assert!(
            keys.contains(&"min_area") && keys.contains(&"shadows"),
            "{keys:?}"
        );
    }

    #[test]
    fn an_over_exposed_background_turns_shadow_suppression_off() {
        let p = Params::recommended().at_frame_size(640, 480);
        assert!(p.shadows);
        let at = |clipped: f64| SceneMeasure {
            clipped_share: Some(clipped),
            ..measure(2000.0, 80.0, 6.0, 0.05)
        };
        // PETS: 1.5 % of its background clipped, suppression kept.
        let (q, a) = at(0.015).adapt(&p);
        assert!(q.shadows, "{:?}", a.changes);
        // PETS at 1.6 times the light: a third clipped.
        let (q, a) = at(0.33).adapt(&p);
        assert!(!q.shadows);
        let why = &a.changes.iter().find(|c| c.key == "shadows").unwrap().why;
        assert!(why.contains("33 % of the background is clipped"), "{why}");
    }

    #[test]
    fn less_light_lowers_the_std_floor_in_proportion_down_to_half() {
        let p = Params::recommended().at_frame_size(640, 480);
        let lit = |noise: f64, contrast: f64| SceneMeasure {
            median_noise: Some(noise),
            median_contrast: Some(contrast),
            ..measure(2000.0, 80.0, 6.0, 0.05)
        };
        // PETS's exposure: √(1.6 × 153) = 15.6, kept.
        let (q, a) = lit(1.6, 153.0).adapt(&p);
        assert_eq!(q, p);
        assert!(a.changes.is_empty());
        // The highway's, √(1.7 × 115.5) = 14.0: the floor 20 × 14.0 / 15.
        let (q, a) = lit(1.7, 115.5).adapt(&p);
        let e = (1.7f64 * 115.5).sqrt();
        assert!((q.min_std - p.min_std * e / EXPOSURE_REFERENCE).abs() < 1e-9);
        assert_eq!(a.changes.len(), 1);
        assert_eq!(a.changes[0].key, "min_std");
        // Three quarters of the light: noise and contrast ¾, the floor ¾ with them.
        let (dim, _) = lit(1.7 * 0.75, 115.5 * 0.75).adapt(&p);
        assert!((dim.min_std - q.min_std * 0.75).abs() < 1e-9);
        // Compression that flattens the noise does not take the floor below half.
        let (q, _) = lit(0.1, 40.0).adapt(&p);
        assert!((q.min_std - LEAST_FLOOR_SHARE * p.min_std).abs() < 1e-9);
        // Not measured: kept.
        assert_eq!(measure(2000.0, 80.0, 6.0, 0.05).adapt(&p).0, p);
    }

    #[test]
    fn shadow_suppression_that_would_lose_objects_is_turned_off() {
        let p = Params::recommended().at_frame_size(640, 480);
        let at = |lost: f64| SceneMeasure {
            shadow_lost_share: Some(lost),
            ..measure(450.0, 30.0, 3.0, 0.12)
        };
        // PETS with JPEG 20: 6 % of the people's area would be lost; kept.
        let (q, a) = at(0.06).adapt(&p);
        assert!(q.shadows, "{:?}", a.changes);
        // The freeway at 3/4 size, 0.7 of the light, JPEG 30: 12 %, though the typical blob
        // is only 12 % shadow-like.
        let (q, a) = at(0.117).adapt(&p);
        assert!(!q.shadows);
        let why = &a.changes.iter().find(|c| c.key == "shadows").unwrap().why;
        assert!(why.contains("lose 12 % of the objects' area"), "{why}");
    }

    #[test]
    fn a_dark_background_lowers_the_std_floor_where_the_exposure_does_not() {
        let p = Params::recommended().at_frame_size(640, 480);
        let at = |noise: f64, contrast: f64, grey: f64| SceneMeasure {
            median_noise: Some(noise),
            median_contrast: Some(contrast),
            median_brightness: Some(grey),
            ..measure(2000.0, 80.0, 6.0, 0.05)
        };
        // A well lit scene: kept.
        assert_eq!(at(1.6, 153.0, BRIGHTNESS_REFERENCE).adapt(&p).0, p);
        // The highway at half the light, every 4th frame: the noise of 400 frames of traffic
        // (3.3) keeps the exposure at 13.2, the background's grey 67 says half the light.
        let (q, a) = at(3.3, 53.0, 67.4).adapt(&p);
        assert!((q.min_std - p.min_std * 67.4 / BRIGHTNESS_REFERENCE).abs() < 1e-9);
        let why = &a.changes.iter().find(|c| c.key == "min_std").unwrap().why;
        let share = format!("{:.0} % of the light", 100.0 * 67.4 / BRIGHTNESS_REFERENCE);
        assert!(why.contains(&share), "{why}");
        // Where the exposure is the lower, it decides.
        let (q, _) = at(1.2, 58.0, 120.0).adapt(&p);
        let e = (1.2f64 * 58.0).sqrt();
        assert!((q.min_std - p.min_std * e / EXPOSURE_REFERENCE).abs() < 1e-9);
        // Never below half, however dark.
        let (q, _) = at(1.6, 153.0, 20.0).adapt(&p);
        assert!((q.min_std - LEAST_FLOOR_SHARE * p.min_std).abs() < 1e-9);
        // The brightness alone (no blobs to measure the contrast on) still tells.
        let only = SceneMeasure {
            median_brightness: Some(0.5 * BRIGHTNESS_REFERENCE),
            ..measure(2000.0, 80.0, 6.0, 0.05)
        };
        assert!((only.adapt(&p).0.min_std - p.min_std * 0.5).abs() < 1e-9);
    }
}
