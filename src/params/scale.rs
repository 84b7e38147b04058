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

use super::{spec, Params};

/// The parameters that are pixel sizes, with the power of the scale they follow (1 for a
/// length, 2 for an area).
pub const PIXEL_KEYS: &[(&str, i32)] = &[
    ("close_radius", 1),
    ("open_radius", 1),
    ("min_area", 2),
    ("search_window", 1),
    ("merge_distance", 1),
    ("car_min_area", 2),
    ("process_noise", 2),
    ("measurement_noise", 2),
    ("initial_velocity_variance", 2),
];

impl Params {
    /// The length scale at a `width × height` frame: 1 with `scale_to_frame` off, otherwise
    /// `√(w·h / (W·H))` for the reference size `W × H`.
    pub fn pixel_scale(&self, width: usize, height: usize) -> f64 {
        if !self.scale_to_frame || width == 0 || height == 0 {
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
        let Some(&(_, power)) = PIXEL_KEYS.iter().find(|(k, _)| *k == key) else {
            return Some(v);
        };
        if !self.scale_to_frame {
            return Some(v);
        }
        let s = spec(key)?;
        let mut x = v * self.pixel_scale(width, height).powi(power);
        if s.kind != super::Kind::Float {
            x = x.round();
        }
        Some(x.clamp(s.min, s.max))
    }

    /// The parameters the pipeline uses at a `width × height` frame: with `scale_to_frame` on,
    /// each pixel size in [`PIXEL_KEYS`] scaled ([`Params::pixel_value`]); otherwise `self`.
    pub fn at_frame_size(&self, width: usize, height: usize) -> Params {
        let mut p = self.clone();
        if !self.scale_to_frame {
            return p;
        }
        for &(key, _) in PIXEL_KEYS {
            if let Some(v) = self.pixel_value(key, width, height) {
                // In range by construction (clamped to the spec's range).
                let _ = p.set(key, v);
            }
        }
        p
    }

    /// Lines describing the pixel value of each pixel-size parameter at a frame size (for
    /// `params --describe` and the app).
    pub fn describe_pixels(&self, width: usize, height: usize) -> Vec<String> {
        PIXEL_KEYS
            .iter()
            .filter_map(|&(key, _)| {
                let v = self.pixel_value(key, width, height)?;
                let unit = spec(key).map_or("", |s| s.unit);
                Some(if self.scale_to_frame {
                    format!(
                        "{key} = {} {unit} at {width}x{height} ({} at {}x{})",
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
        let p = Params::default();
        assert_eq!(p.at_frame_size(1920, 1080), p);
        let q = Params {
            scale_to_frame: true,
            ..Params::default()
        };
        assert_eq!(q.at_frame_size(320, 240), q);
        assert_eq!(q.pixel_scale(320, 240), 1.0);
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
            ..Params::default()
        };
        // 640x480: twice the length, four times the area.
        let r = q.at_frame_size(640, 480);
        assert_eq!(r.min_area, 800);
        assert_eq!((r.close_radius, r.open_radius), (4, 2));
        assert_eq!((r.search_window, r.merge_distance), (60.0, 30.0));
        // 768x576 → 1920x1080: the area grows by the frames' area ratio.
        let a = q.at_frame_size(768, 576);
        let b = q.at_frame_size(1920, 1080);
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
        assert_eq!(v.at_frame_size(640, 480), v);
        assert_eq!(v.at_frame_size(320, 240).min_area, 50);
        assert_eq!(v.at_frame_size(320, 240).close_radius, 1);
        let lines = q.describe_pixels(640, 480);
        assert!(
            lines
                .iter()
                .any(|l| l.contains("min_area = 800") && l.contains("200 at 320x240")),
            "{lines:?}"
        );
        // A tiny frame keeps values in range.
        let t = q.at_frame_size(8, 6);
        assert!(t.search_window >= 1.0 && t.validate().is_ok());
    }
}
