//! Pixel sizes that hold at any resolution (`scale_to_frame`).
//!
//! `min_area`, the morphology radii, `search_window`, `merge_distance` and `car_min_area` are
//! pixels of the frame. The same scene filmed at twice the resolution has objects of four
//! times the area, moving twice as many pixels per frame, so those values must follow the
//! frame's size. With `scale_to_frame` on they are the values at a reference frame of
//! `scale_reference_width × scale_reference_height` (`W × H`, default 320×240), and at a
//! `w × h` frame a length is multiplied by `s = √(w·h / (W·H))` and an area by `s²` (the
//! frames' area ratio, exact for a stretch that is not the same along x and y); whole-pixel
//! values are rounded (half away from zero). At the reference size every value is as given.
//! Off (the paper's method): pixels at whatever size the frame has.
//!
//! The paper does not state its frame size; its footage is "poor resolution" traffic video,
//! and 320×240 is the size of the project's bundled clip and of the CDnet clip, so the paper's
//! 200 px² is taken as the value at 320×240 (the default reference). A larger reference gives
//! the whole-pixel radii finer steps at common sizes.

use super::{spec, FrameAxes, Key, Params, Resolved};

/// The parameters that are pixel sizes, with the power of the scale they follow (1 for a
/// length, 2 for an area).
pub const PIXEL_KEYS: &[(Key, i32)] = &[
    (Key::new("close_radius"), 1),
    (Key::new("open_radius"), 1),
    (Key::new("min_area"), 2),
    (Key::new("search_window"), 1),
    (Key::new("merge_distance"), 1),
    (Key::new("car_min_area"), 2),
    (Key::new("process_noise"), 2),
    (Key::new("measurement_noise"), 2),
    (Key::new("initial_velocity_variance"), 2),
];

/// The power of the scale a pixel-size parameter follows ([`PIXEL_KEYS`]), `None` for any
/// other parameter.
pub fn pixel_power(key: &str) -> Option<i32> {
    PIXEL_KEYS
        .iter()
        .find(|(k, _)| k.name() == key)
        .map(|&(_, power)| power)
}

impl Params {
    /// Whether the pixel sizes are values at the reference size, to be scaled at a frame:
    /// `scale_to_frame` on. (The queries below are of the parameters as given; a
    /// [`Resolved`]'s values are already its frame's.)
    fn scales(&self) -> bool {
        self.scale_to_frame
    }

    /// The length scale at a `width × height` frame: 1 with `scale_to_frame` off, otherwise
    /// `√(w·h / (W·H))` for the reference size `W × H`.
    pub fn pixel_scale(&self, width: usize, height: usize) -> f64 {
        if !self.scales() || width == 0 || height == 0 {
            return 1.0;
        }
        let reference =
            f64::from(self.scale_reference_width) * f64::from(self.scale_reference_height);
        ((width * height) as f64 / reference.max(1.0)).sqrt()
    }

    /// The value a pixel-size parameter takes at a `width × height` frame (the value itself
    /// for any other parameter, or with `scale_to_frame` off).
    pub fn pixel_value(&self, key: &str, width: usize, height: usize) -> Option<f64> {
        let v = self.get(key)?;
        let Some(power) = pixel_power(key) else {
            return Some(v);
        };
        if !self.scales() {
            return Some(v);
        }
        let s = spec(key)?;
        let scale = match self.axis_scales(width, height) {
            // The morphology radii across ([`Params::radii_y`] has them down).
            Some((sx, _)) if matches!(key, "close_radius" | "open_radius") => sx,
            _ => self.pixel_scale(width, height),
        };
        let mut x = v * scale.powi(power);
        if s.kind != super::Kind::Float {
            x = x.round();
        }
        Some(x.clamp(s.min, s.max))
    }

    /// The scales along x and y at a `width × height` frame, with `scale_axes`: `w / W` and
    /// `h / H`; `None` without it, or when they are equal (then [`Params::pixel_scale`] is
    /// both).
    pub fn axis_scales(&self, width: usize, height: usize) -> Option<(f64, f64)> {
        if !self.scales() || !self.scale_axes || width == 0 || height == 0 {
            return None;
        }
        let sx = width as f64 / f64::from(self.scale_reference_width.max(1));
        let sy = height as f64 / f64::from(self.scale_reference_height.max(1));
        ((sx - sy).abs() > 1e-9 * sx.max(sy)).then_some((sx, sy))
    }

    /// The parameters the pipeline uses at a `width × height` frame: with `scale_to_frame` on,
    /// each pixel size in [`PIXEL_KEYS`] scaled ([`Params::pixel_value`]); otherwise the
    /// values as they are. With `scale_axes` on a frame of another aspect than the reference's,
    /// the morphology radii are `r·w/W` across and `r·h/H` down ([`FrameAxes`]), areas scale by
    /// the area ratio, and the tracker's lengths by its square root in coordinates where x is
    /// divided by `(w/W)/s` and y by `(h/H)/s`: there the stretched scene is the same along both
    /// axes.
    ///
    /// The result records the frame size ([`Resolved::frame`]) and cannot be resolved again
    /// (this takes the parameters as given, by value; see [`super::resolved`]).
    pub fn at_frame_size(self, width: usize, height: usize) -> Resolved {
        let frame = (width, height);
        if !self.scale_to_frame {
            return Resolved {
                params: self,
                frame,
            };
        }
        let mut p = self.clone();
        for &(key, _) in PIXEL_KEYS {
            if let Some(v) = self.pixel_value(key.name(), width, height) {
                // Already clamped to the key's range and rounded (`pixel_value`).
                p.put(key, v);
            }
        }
        p.frame_axes = None;
        if let Some((sx, sy)) = self.axis_scales(width, height) {
            let radius = |key: &str, scale: f64| {
                let v = self.get(key).unwrap_or(0.0);
                let max = spec(key).map_or(f64::MAX, |s| s.max);
                (v * scale).round().clamp(0.0, max) as u32
            };
            let s = (sx * sy).sqrt();
            p.close_radius = radius("close_radius", sx);
            p.open_radius = radius("open_radius", sx);
            p.frame_axes = Some(FrameAxes {
                close_radius_y: radius("close_radius", sy),
                open_radius_y: radius("open_radius", sy),
                nx: s / sx,
                ny: s / sy,
            });
        }
        Resolved { params: p, frame }
    }

    /// The parameters a re-run of later stages uses at a `width × height` frame:
    /// [`Params::at_frame_size`], then, with `adapt_to_scene` and the run's [`Params::scene`],
    /// the changes the run made from it ([`super::scene::SceneMeasure::adapt`]).
    pub fn resolved(self, width: usize, height: usize) -> Resolved {
        let p = self.at_frame_size(width, height);
        match (p.adapt_to_scene, &p.scene) {
            (true, Some(m)) => m.adapt(&p).0,
            _ => p,
        }
    }

    /// The vertical radii of the closing and opening elements (the horizontal ones with
    /// elements that are circles).
    pub fn radii_y(&self) -> (u32, u32) {
        match self.frame_axes {
            Some(a) => (a.close_radius_y, a.open_radius_y),
            None => (self.close_radius, self.open_radius),
        }
    }

    /// With `scale_axes` on a frame of another aspect than the reference's, a pixel size's value
    /// in the frame's pixels across and down (`None` for an area, which has one value, and for
    /// any other parameter): a morphology radius as the element has it, a length or a noise of
    /// the tracker as it is in the frame.
    pub fn across_down(&self, key: &str, width: usize, height: usize) -> Option<(f64, f64)> {
        let (sx, sy) = self.axis_scales(width, height)?;
        let power = pixel_power(key)?;
        let at = self.clone().at_frame_size(width, height);
        let (cy, oy) = at.radii_y();
        match key {
            "min_area" | "car_min_area" => None,
            "close_radius" => Some((f64::from(at.close_radius), f64::from(cy))),
            "open_radius" => Some((f64::from(at.open_radius), f64::from(oy))),
            _ => {
                let v = self.get(key)?;
                Some((v * sx.powi(power), v * sy.powi(power)))
            }
        }
    }

    /// Lines describing the pixel value of each pixel-size parameter at a frame size (for
    /// `params --describe` and the app).
    pub fn describe_pixels(&self, width: usize, height: usize) -> Vec<String> {
        let at = self.clone().at_frame_size(width, height);
        PIXEL_KEYS
            .iter()
            .filter_map(|&(key, _)| {
                let key = key.name();
                let v = self.pixel_value(key, width, height)?;
                let unit = spec(key).map_or("", |s| s.unit);
                // With `scale_axes` on another aspect: what the value is in the frame's pixels
                // across and down (a length of the tracker's coordinates is s/sx, s/sy of one).
                let down = match (at.frame_axes, self.across_down(key, width, height)) {
                    (Some(a), _) if key == "close_radius" => {
                        format!(" across, {} {unit} down", a.close_radius_y)
                    }
                    (Some(a), _) if key == "open_radius" => {
                        format!(" across, {} {unit} down", a.open_radius_y)
                    }
                    (_, Some((x, y))) => {
                        format!(" ({} across, {} down in the frame)", trim(x), trim(y))
                    }
                    _ => String::new(),
                };
                Some(if self.scale_to_frame {
                    format!(
                        "{key} = {} {unit}{down} at {width}x{height} ({} at {}x{})",
                        trim(v),
                        self.display_value(key),
                        self.scale_reference_width,
                        self.scale_reference_height
                    )
                } else {
                    format!("{key} = {} {unit} at any size", trim(v))
                })
            })
            .collect()
    }
}

fn trim(v: f64) -> String {
    if v.fract() == 0.0 {
        format!("{v}")
    } else {
        format!("{v:.2}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn off_changes_nothing_and_the_reference_size_is_identity() {
        // The same values, recorded as resolved for the frame.
        let same = |a: &Params, (w, h): (usize, usize)| {
            let r = a.clone().at_frame_size(w, h);
            assert_eq!(r.frame(), (w, h));
            assert_eq!(*r, *a);
        };
        let p = Params::paper();
        same(&p, (1920, 1080));
        let q = Params {
            scale_to_frame: true,
            ..Params::paper()
        };
        same(&q, (320, 240));
        assert_eq!(q.pixel_scale(320, 240), 1.0);
    }

    #[test]
    fn resolving_gives_the_values_at_the_frame_and_the_scene_changes_once() {
        for p in [Params::paper(), Params::recommended()] {
            for (w, h) in [(320, 240), (768, 576), (1920, 1080), (800, 240)] {
                let once = p.clone().at_frame_size(w, h);
                assert_eq!(once.frame(), (w, h));
                for &(key, _) in PIXEL_KEYS {
                    let key = key.name();
                    let scaled = p.pixel_value(key, w, h);
                    if p.axis_scales(w, h).is_none() {
                        assert_eq!(once.get(key), scaled, "{key} at {w}x{h}");
                    }
                }
                assert_eq!(p.clone().resolved(w, h), once, "no scene measure: {w}x{h}");
            }
        }
        // With the scene's changes: applied once, on the values at the frame size.
        let measure = crate::params::SceneMeasure {
            frames: 50,
            blobs: 40,
            median_area: Some(300.0),
            median_length: Some(20.0),
            speed_matches: 30,
            median_speed: Some(8.0),
            dark_share: None,
            median_brightness: Some(120.0),
            median_shadow_share: None,
            median_contrast: Some(40.0),
            median_noise: Some(2.0),
            clipped_share: Some(0.0),
            shadow_lost_share: None,
        };
        let p = Params {
            scene: Some(Box::new(measure)),
            ..Params::recommended()
        };
        let once = p.clone().resolved(768, 576);
        assert!(once.min_std < p.min_std, "the measure lowers the std floor");
        assert_eq!(once.frame(), (768, 576));
        assert_eq!(p.clone().resolved(768, 576), once);
        assert_eq!(measure.adapt(&p.clone().at_frame_size(768, 576)).0, once);
    }

    #[test]
    fn lengths_follow_the_scale_and_areas_its_square() {
        let q = Params {
            scale_to_frame: true,
            min_area: 200,
            close_radius: 2,
            open_radius: 1,
            search_window: 30.0,
            merge_distance: 15.0,
            ..Params::paper()
        };
        // 640x480: twice the length, four times the area.
        let r = q.clone().at_frame_size(640, 480);
        assert_eq!(r.min_area, 800);
        assert_eq!((r.close_radius, r.open_radius), (4, 2));
        assert_eq!((r.search_window, r.merge_distance), (60.0, 30.0));
        // 768x576 → 1920x1080: the area grows by the frames' area ratio.
        let a = q.clone().at_frame_size(768, 576);
        let b = q.clone().at_frame_size(1920, 1080);
        let ratio = f64::from(b.min_area) / f64::from(a.min_area);
        assert!(
            (ratio - (1920.0 * 1080.0) / (768.0 * 576.0)).abs() < 0.01,
            "{ratio}"
        );
        assert!(q.pixel_value("c", 640, 480) == Some(q.c));
        // Another reference: the values hold there.
        let v = Params {
            scale_reference_width: 640,
            scale_reference_height: 480,
            ..q.clone()
        };
        assert_eq!(
            v.clone().at_frame_size(640, 480).first_changed_stage(&v),
            None
        );
        assert_eq!(v.clone().at_frame_size(320, 240).min_area, 50);
        assert_eq!(v.clone().at_frame_size(320, 240).close_radius, 1);
        let lines = q.describe_pixels(640, 480);
        assert!(
            lines
                .iter()
                .any(|l| l.contains("min_area = 800") && l.contains("200 at 320x240")),
            "{lines:?}"
        );
        // A tiny frame keeps values in range.
        let t = q.clone().at_frame_size(8, 6);
        assert!(t.search_window >= 1.0 && t.validate().is_ok());
    }

    #[test]
    fn scale_axes_scales_radii_along_each_axis_and_the_tracker_isotropically() {
        let q = Params {
            scale_to_frame: true,
            scale_axes: true,
            scale_reference_width: 640,
            scale_reference_height: 480,
            close_radius: 3,
            open_radius: 2,
            min_area: 400,
            search_window: 60.0,
            ..Params::paper()
        };
        // 1920x1080: 3 across, 2.25 down.
        let r = q.clone().at_frame_size(1920, 1080);
        let a = r.frame_axes.expect("1920x1080 is not 4:3");
        assert_eq!((r.close_radius, a.close_radius_y), (9, 7));
        assert_eq!((r.open_radius, a.open_radius_y), (6, 5));
        assert_eq!(r.radii_y(), (7, 5));
        let s = (3.0f64 * 2.25).sqrt();
        assert!((a.nx - s / 3.0).abs() < 1e-12 && (a.ny - s / 2.25).abs() < 1e-12);
        // Areas by the area ratio, the tracker's lengths by its root (in its coordinates).
        assert_eq!(r.min_area, (400.0f64 * 6.75).round() as u32);
        assert!((r.search_window - 60.0 * s).abs() < 1e-9);
        // The reference's aspect: circles, as without scale_axes.
        let same = q.clone().at_frame_size(1280, 960);
        assert_eq!(same.frame_axes, None);
        assert_eq!(
            same,
            Params {
                scale_axes: true,
                ..q.clone()
            }
            .at_frame_size(1280, 960)
        );
        assert_eq!((same.close_radius, same.radii_y()), (6, (6, 4)));
        let off = Params {
            scale_axes: false,
            ..q.clone()
        };
        assert_eq!(off.clone().at_frame_size(1920, 1080).frame_axes, None);
        assert_eq!(
            off.clone().at_frame_size(1920, 1080).close_radius,
            (3.0 * s).round() as u32
        );
        // What `params --describe` and the app show.
        let lines = q.describe_pixels(1920, 1080);
        let has = |t: &str| lines.iter().any(|l| l.contains(t));
        assert!(
            has("close_radius = 9 px across, 7 px down at 1920x1080"),
            "{lines:?}"
        );
        assert!(
            has("search_window = 155.88 px (180 across, 135 down in the frame)"),
            "{lines:?}"
        );
        assert_eq!(q.pixel_value("open_radius", 1920, 1080), Some(6.0));
        assert_eq!(q.across_down("close_radius", 1920, 1080), Some((9.0, 7.0)));
        assert_eq!(
            q.across_down("search_window", 1920, 1080),
            Some((180.0, 135.0))
        );
        assert_eq!(q.across_down("min_area", 1920, 1080), None);
        assert_eq!(q.across_down("search_window", 1280, 960), None);
    }
}
