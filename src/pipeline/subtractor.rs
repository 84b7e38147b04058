//! OpenCV's MOG2 and KNN background subtractors, selectable instead of the paper's model
//! (`background_model` = `"mog2"` or `"knn"`) so that the two can be compared on the same clip.
//! Shadow detection is off (a shadow would otherwise be a third label); the mask is 0 or 255.

use crate::image::{ColorImage, Mask};
use crate::params::{BackgroundModelKind, Params};
use crate::Result;
use opencv::core::{Mat, Ptr};
use opencv::prelude::*;
use opencv::video;

/// An OpenCV background subtractor.
pub enum OpenCvSubtractor {
    Mog2(Ptr<video::BackgroundSubtractorMOG2>),
    Knn(Ptr<video::BackgroundSubtractorKNN>),
}

impl OpenCvSubtractor {
    /// The subtractor the parameters ask for, or `None` for the paper's model.
    pub fn from_params(p: &Params) -> Result<Option<Self>> {
        Ok(match p.background_model {
            BackgroundModelKind::Paper => None,
            BackgroundModelKind::Mog2 => {
                Some(Self::Mog2(video::create_background_subtractor_mog2(
                    p.mog2_history as i32,
                    p.mog2_var_threshold,
                    false,
                )?))
            }
            BackgroundModelKind::Knn => Some(Self::Knn(video::create_background_subtractor_knn(
                p.knn_history as i32,
                p.knn_dist2_threshold,
                false,
            )?)),
        })
    }

    /// The foreground mask of the next frame (and the model's update).
    pub fn apply(&mut self, frame: &ColorImage, learning_rate: f64) -> Result<Mask> {
        let src = frame.as_mat()?;
        let mut fg = Mat::default();
        match self {
            Self::Mog2(s) => {
                video::BackgroundSubtractorTrait::apply(s, &src, &mut fg, learning_rate)?
            }
            Self::Knn(s) => {
                video::BackgroundSubtractorTrait::apply(s, &src, &mut fg, learning_rate)?
            }
        }
        Mask::from_mat(&fg)
    }

    /// The model's background image, or `None` before the first frame.
    pub fn background_image(&self) -> Result<Option<ColorImage>> {
        let mut bg = Mat::default();
        let got = match self {
            Self::Mog2(s) => {
                video::BackgroundSubtractorTraitConst::get_background_image(s, &mut bg)
            }
            Self::Knn(s) => video::BackgroundSubtractorTraitConst::get_background_image(s, &mut bg),
        };
        if got.is_err() || bg.empty() {
            return Ok(None);
        }
        ColorImage::from_mat(&bg).map(Some)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mog2_and_knn_find_a_moving_square() {
        for kind in [BackgroundModelKind::Mog2, BackgroundModelKind::Knn] {
            let p = Params {
                background_model: kind,
                ..Params::paper()
            };
            let mut s = OpenCvSubtractor::from_params(&p).unwrap().unwrap();
            let mut last = Mask::new(1, 1);
            for k in 0..60 {
                let mut img = ColorImage::filled(64, 48, [90, 100, 110]);
                if k >= 50 {
                    for y in 10..20 {
                        for x in (k - 40)..(k - 30) {
                            img.set_pixel(x, y, [250, 250, 250]);
                        }
                    }
                }
                last = s.apply(&img, -1.0).unwrap();
            }
            assert!(last.count() >= 90, "{kind:?}: {}", last.count());
            assert!(last.get(24, 15) && !last.get(60, 40), "{kind:?}");
        }
        let p = Params::paper();
        assert!(OpenCvSubtractor::from_params(&p).unwrap().is_none());
    }
}
