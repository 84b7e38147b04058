//! The paper's adaptive background model (§1).
//!
//! - Initialisation: the mean image is the per-pixel, per-channel **median** of the first
//!   `init_frames` frames (for an even count, the average of the two middle values, as NumPy's
//!   median); the std image is the per-pixel, per-channel mean of |frame − median| over them.
//! - Foreground (Eq. 1): |I − mean| > c · max(std, min_std) for **any** channel.
//! - Absorption: a per-pixel counter of consecutive foreground frames; a pixel foreground for
//!   more than `absorb_frames` frames is removed from the mask and treated as background.
//! - Update on background pixels (after absorption): mean ← (1−α)·mean + α·I,
//!   std ← (1−α)·std + α·|I − mean| (with the mean before this frame's update).
//!
//! Rows are processed in parallel; every pixel is independent, so the result does not depend
//! on the number of threads.

use crate::image::{ColorImage, Mask};
use crate::params::Params;
use crate::{Error, Result};
use rayon::prelude::*;

/// Rows per parallel work item.
const ROWS_PER_TASK: usize = 16;

/// The per-pixel state of the model.
#[derive(Clone)]
pub struct BackgroundModel {
    pub width: usize,
    pub height: usize,
    /// Mean image, `height * width * 3`, BGR.
    pub mean: Vec<f32>,
    /// Std-dev image (mean absolute deviation), same layout.
    pub std: Vec<f32>,
    /// Consecutive foreground frames per pixel.
    pub counter: Vec<u16>,
}

impl std::fmt::Debug for BackgroundModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "BackgroundModel({}x{})", self.width, self.height)
    }
}

fn median_of(values: &mut [u8]) -> f32 {
    let n = values.len();
    values.sort_unstable();
    if n % 2 == 1 {
        f32::from(values[n / 2])
    } else {
        (f32::from(values[n / 2 - 1]) + f32::from(values[n / 2])) / 2.0
    }
}

impl BackgroundModel {
    /// Builds the model from the initialisation frames (all of the same size, at least one).
    pub fn from_frames(frames: &[ColorImage], _params: &Params) -> Result<Self> {
        let first = frames
            .first()
            .ok_or_else(|| Error::Invalid("no frames to build the background from".into()))?;
        let (width, height) = (first.width, first.height);
        if frames
            .iter()
            .any(|f| f.width != width || f.height != height)
        {
            return Err(Error::Invalid(
                "initialisation frames differ in size".into(),
            ));
        }
        let len = width * height * 3;
        let mut mean = vec![0f32; len];
        let mut std = vec![0f32; len];
        let n = frames.len();
        let chunk = width * 3 * ROWS_PER_TASK;
        mean.par_chunks_mut(chunk)
            .zip(std.par_chunks_mut(chunk))
            .enumerate()
            .for_each(|(task, (mean, std))| {
                let base = task * chunk;
                let mut values = vec![0u8; n];
                for i in 0..mean.len() {
                    for (v, f) in values.iter_mut().zip(frames) {
                        *v = f.data[base + i];
                    }
                    let m = median_of(&mut values);
                    let mad = values
                        .iter()
                        .map(|&v| (f32::from(v) - m).abs())
                        .sum::<f32>()
                        / n as f32;
                    mean[i] = m;
                    std[i] = mad;
                }
            });
        Ok(Self {
            width,
            height,
            mean,
            std,
            counter: vec![0; width * height],
        })
    }

    /// Judges one frame: returns its foreground mask (after absorption) and updates the model.
    pub fn apply(&mut self, frame: &ColorImage, params: &Params) -> Result<Mask> {
        if frame.width != self.width || frame.height != self.height {
            return Err(Error::Invalid(format!(
                "frame is {}x{}, the background model is {}x{}",
                frame.width, frame.height, self.width, self.height
            )));
        }
        let c = params.c as f32;
        let min_std = params.min_std as f32;
        let alpha = params.alpha as f32;
        let absorb = params.absorb_frames.min(u32::from(u16::MAX - 1)) as u16;
        let mut mask = Mask::new(self.width, self.height);
        let px = self.width * ROWS_PER_TASK;
        mask.data
            .par_chunks_mut(px)
            .zip(self.counter.par_chunks_mut(px))
            .zip(self.mean.par_chunks_mut(px * 3))
            .zip(self.std.par_chunks_mut(px * 3))
            .zip(frame.data.par_chunks(px * 3))
            .for_each(|((((mask, counter), mean), std), img)| {
                for p in 0..mask.len() {
                    let j = p * 3;
                    let mut diff = [0f32; 3];
                    let mut fg = false;
                    for ch in 0..3 {
                        let d = (f32::from(img[j + ch]) - mean[j + ch]).abs();
                        diff[ch] = d;
                        fg |= d > c * std[j + ch].max(min_std);
                    }
                    counter[p] = if fg { counter[p].saturating_add(1) } else { 0 };
                    if fg && counter[p] > absorb {
                        fg = false;
                    }
                    if fg {
                        mask[p] = 255;
                    } else if alpha > 0.0 {
                        for ch in 0..3 {
                            let i = f32::from(img[j + ch]);
                            mean[j + ch] += alpha * (i - mean[j + ch]);
                            std[j + ch] += alpha * (diff[ch] - std[j + ch]);
                        }
                    }
                }
            });
        Ok(mask)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grey(w: usize, h: usize, values: &[u8]) -> ColorImage {
        let mut img = ColorImage::new(w, h);
        for (i, &v) in values.iter().enumerate() {
            img.data[i * 3..i * 3 + 3].copy_from_slice(&[v, v, v]);
        }
        img
    }

    #[test]
    fn median_and_mean_absolute_deviation() {
        // One pixel over 4 frames: 10, 20, 30, 100 → median 25, MAD (15+5+5+75)/4 = 25.
        let frames: Vec<_> = [10u8, 20, 30, 100]
            .iter()
            .map(|&v| grey(1, 1, &[v]))
            .collect();
        let m = BackgroundModel::from_frames(&frames, &Params::default()).unwrap();
        assert_eq!(m.mean, vec![25.0; 3]);
        assert_eq!(m.std, vec![25.0; 3]);
        // Odd count: 1, 2, 9 → median 2, MAD (1+0+7)/3.
        let frames: Vec<_> = [9u8, 1, 2].iter().map(|&v| grey(1, 1, &[v])).collect();
        let m = BackgroundModel::from_frames(&frames, &Params::default()).unwrap();
        assert_eq!(m.mean[0], 2.0);
        assert!((m.std[0] - 8.0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn any_channel_test_with_c() {
        let p = Params {
            c: 2.0,
            min_std: 0.0,
            alpha: 0.0,
            ..Params::default()
        };
        let mut m = BackgroundModel {
            width: 3,
            height: 1,
            mean: vec![100.0; 9],
            std: vec![5.0; 9],
            counter: vec![0; 3],
        };
        let mut img = ColorImage::filled(3, 1, [100, 100, 100]);
        img.set_pixel(0, 0, [100, 111, 100]); // one channel off by 11 > 2·5
        img.set_pixel(1, 0, [110, 110, 110]); // 10 is not > 10
        let mask = m.apply(&img, &p).unwrap();
        assert_eq!(mask.data, vec![255, 0, 0]);
    }

    #[test]
    fn absorption_after_absorb_frames_and_selective_update() {
        let p = Params {
            c: 2.0,
            min_std: 1.0,
            alpha: 0.5,
            absorb_frames: 3,
            ..Params::default()
        };
        let mut m = BackgroundModel {
            width: 2,
            height: 1,
            mean: vec![0.0; 6],
            std: vec![1.0; 6],
            counter: vec![0; 2],
        };
        let img = grey(2, 1, &[50, 1]);
        // Pixel 0 is foreground for frames 1..=3 and the model does not move there.
        for _ in 0..3 {
            let mask = m.apply(&img, &p).unwrap();
            assert_eq!(mask.data[0], 255);
            assert_eq!(m.mean[0], 0.0);
        }
        // Pixel 1: |1 − mean| = 1 is not > 2, background: updated every frame.
        // 3 updates of mean towards 1 with α = 0.5: 0.5, 0.75, 0.875.
        assert!((m.mean[3] - 0.875).abs() < 1e-6, "{}", m.mean[3]);
        // Frame 4: foreground for more than 3 frames → absorbed, and now updated.
        let mask = m.apply(&img, &p).unwrap();
        assert_eq!(mask.data[0], 0);
        assert_eq!(m.mean[0], 25.0);
        // std ← 0.5·1 + 0.5·|50 − 0| = 25.5
        assert_eq!(m.std[0], 25.5);
    }

    #[test]
    fn std_floor_keeps_static_pixels_quiet() {
        let frames: Vec<_> = (0..5).map(|_| grey(1, 1, &[80])).collect();
        let mut p = Params {
            min_std: 2.0,
            ..Params::default()
        };
        let mut m = BackgroundModel::from_frames(&frames, &p).unwrap();
        assert_eq!(m.std[0], 0.0);
        assert_eq!(m.apply(&grey(1, 1, &[83]), &p).unwrap().data[0], 0); // 3 < 2.1·2
        p.min_std = 0.0;
        assert_eq!(m.apply(&grey(1, 1, &[81]), &p).unwrap().data[0], 255);
    }
}
