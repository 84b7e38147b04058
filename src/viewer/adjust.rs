//! Brightness, contrast and gamma of the picture on screen (for dark or washed-out clips): the
//! view only, never the frames the analysis reads.

use crate::image::ColorImage;
use serde::{Deserialize, Serialize};

/// How the frame is shown. The identity leaves every pixel as decoded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ViewAdjust {
    /// Added to every level, as a fraction of full scale (−1..1).
    pub brightness: f32,
    /// Levels spread around mid-grey by this factor (0.2..4; 1 = unchanged).
    pub contrast: f32,
    /// Levels raised to 1/gamma (0.2..5; above 1 brightens the shadows).
    pub gamma: f32,
}

impl Default for ViewAdjust {
    fn default() -> Self {
        Self {
            brightness: 0.0,
            contrast: 1.0,
            gamma: 1.0,
        }
    }
}

impl ViewAdjust {
    pub const BRIGHTNESS: std::ops::RangeInclusive<f32> = -1.0..=1.0;
    pub const CONTRAST: std::ops::RangeInclusive<f32> = 0.2..=4.0;
    pub const GAMMA: std::ops::RangeInclusive<f32> = 0.2..=5.0;

    pub fn is_identity(&self) -> bool {
        *self == Self::default()
    }

    /// The values brought into their ranges (a non-finite one reset).
    pub fn clamped(&self) -> Self {
        let c = |v: f32, r: std::ops::RangeInclusive<f32>, d: f32| {
            if v.is_finite() {
                v.clamp(*r.start(), *r.end())
            } else {
                d
            }
        };
        Self {
            brightness: c(self.brightness, Self::BRIGHTNESS, 0.0),
            contrast: c(self.contrast, Self::CONTRAST, 1.0),
            gamma: c(self.gamma, Self::GAMMA, 1.0),
        }
    }

    /// The level each input level is shown at: contrast around mid-grey, then brightness, then
    /// gamma.
    pub fn lut(&self) -> [u8; 256] {
        let a = self.clamped();
        let mut out = [0u8; 256];
        for (i, o) in out.iter_mut().enumerate() {
            let v = i as f32 / 255.0;
            let v = ((v - 0.5) * a.contrast + 0.5 + a.brightness).clamp(0.0, 1.0);
            let v = v.powf(1.0 / a.gamma);
            *o = (v * 255.0).round().clamp(0.0, 255.0) as u8;
        }
        out
    }

    /// `img` as shown (a copy; the identity copies it unchanged).
    pub fn apply(&self, img: &ColorImage) -> ColorImage {
        let lut = self.lut();
        ColorImage {
            width: img.width,
            height: img.height,
            data: img.data.iter().map(|&v| lut[v as usize]).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_identity_changes_nothing_and_each_control_does_what_it_says() {
        let id = ViewAdjust::default();
        assert!(id.is_identity());
        let lut = id.lut();
        assert!((0..256).all(|i| lut[i] == i as u8));
        let brighter = ViewAdjust {
            brightness: 0.2,
            ..id
        }
        .lut();
        assert_eq!(brighter[0], 51);
        assert_eq!(brighter[255], 255);
        assert_eq!(brighter[100], 151);
        let contrast = ViewAdjust {
            contrast: 2.0,
            ..id
        }
        .lut();
        assert!(contrast[64] < 10 && contrast[192] > 245);
        assert!((contrast[128] as i32 - 128).abs() <= 1);
        let gamma = ViewAdjust { gamma: 2.0, ..id }.lut();
        assert_eq!((gamma[0], gamma[255]), (0, 255));
        assert!(gamma[64] > 120, "shadows brightened: {}", gamma[64]);
        // Monotone whatever the values.
        for a in [
            ViewAdjust {
                brightness: -0.5,
                contrast: 3.0,
                gamma: 0.3,
            },
            ViewAdjust {
                brightness: f32::NAN,
                contrast: 100.0,
                gamma: 0.0,
            },
        ] {
            let l = a.lut();
            assert!(l.windows(2).all(|w| w[0] <= w[1]), "{a:?}");
        }
        assert_eq!(
            ViewAdjust {
                brightness: f32::NAN,
                contrast: 100.0,
                gamma: 0.0
            }
            .clamped(),
            ViewAdjust {
                brightness: 0.0,
                contrast: 4.0,
                gamma: 0.2
            }
        );
        let img = ColorImage {
            width: 1,
            height: 1,
            data: vec![10, 100, 200],
        };
        let out = ViewAdjust {
            brightness: 0.2,
            ..id
        }
        .apply(&img);
        assert_eq!(out.data, vec![61, 151, 251]);
        assert_eq!(
            img.data,
            vec![10, 100, 200],
            "the frame itself is untouched"
        );
    }
}
