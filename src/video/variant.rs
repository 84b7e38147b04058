//! Scene variants of a real clip with exact ground truth: the same footage at a lower frame
//! rate, a smaller size, darker, or more heavily compressed — what another camera of the same
//! kind of scene would give. Built in code, deterministic, so that a change to a default can be
//! measured on scenes it was not tuned on (`examples/generalisation.rs`, `tests/generalisation.rs`).
//!
//! A [`Variant`] applied to a source ([`VariantSource`]) keeps every `step`-th frame (frame
//! rate ÷ `step`), resizes it by `scale` (area averaging), multiplies its pixel values by
//! `gain` (a darker exposure; values clamp at 255), and re-encodes it as JPEG at
//! `jpeg_quality`, in that order. [`Variant::ground_truth`] maps ground truth the same way:
//! frames renumbered, boxes scaled.

use super::{FrameSource, SourceInfo};
use crate::ground_truth::{ClipInfo, FrameRange, GroundTruth};
use crate::image::ColorImage;
use crate::{Error, Result};
use opencv::core::{Mat, Size, Vector};
use opencv::{imgcodecs, imgproc};

/// How a variant differs from its clip.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// A short name for tables (`quarter-rate`, `half-size`, …).
    pub name: String,
    /// Every `step`-th frame is kept (1: all).
    pub step: usize,
    /// The frame size factor (1: the clip's).
    pub scale: f64,
    /// Pixel values multiplied by this (1: unchanged; 0.5: half as bright), then `offset`
    /// added (values clamp at 0 and 255).
    pub gain: f64,
    /// Added to every pixel value after the gain (0: none; haze is a gain below 1 with a
    /// grey added: contrasts shrink, the brightness stays).
    pub offset: f64,
    /// JPEG re-encoding quality (`None`: none).
    pub jpeg_quality: Option<i32>,
}

impl Variant {
    /// The clip itself.
    pub fn original() -> Self {
        Self {
            name: "original".into(),
            step: 1,
            scale: 1.0,
            gain: 1.0,
            offset: 0.0,
            jpeg_quality: None,
        }
    }

    /// The suite: the clip, at a quarter and an eighth of its frame rate, at half its size,
    /// darker (half the light), heavily compressed (JPEG quality 20), and two combinations.
    pub fn suite() -> Vec<Variant> {
        let v = |name: &str, step, scale, gain, q| Variant {
            name: name.into(),
            step,
            scale,
            gain,
            offset: 0.0,
            jpeg_quality: q,
        };
        vec![
            Self::original(),
            v("quarter-rate", 4, 1.0, 1.0, None),
            v("eighth-rate", 8, 1.0, 1.0, None),
            v("half-size", 1, 0.5, 1.0, None),
            v("darker", 1, 1.0, 0.5, None),
            v("jpeg-20", 1, 1.0, 1.0, Some(20)),
            v("quarter-rate-half-size", 4, 0.5, 1.0, None),
            v("darker-jpeg-20-half-size", 1, 0.5, 0.5, Some(20)),
            // Haze or fog: half the contrast around the same brightness.
            Variant {
                offset: 64.0,
                ..v("hazy", 1, 1.0, 0.5, None)
            },
            // An exposure too long: 1.6 times the light, the bright parts clipped.
            v("brighter", 1, 1.0, 1.6, None),
        ]
    }

    /// Refuses values that make no clip.
    pub fn check(&self) -> Result<()> {
        let ok = self.step >= 1
            && self.scale.is_finite()
            && self.scale > 0.0
            && self.scale <= 4.0
            && self.gain.is_finite()
            && self.gain > 0.0
            && self.offset.is_finite()
            && self.offset.abs() <= 255.0
            && self.jpeg_quality.is_none_or(|q| (1..=100).contains(&q));
        if ok {
            Ok(())
        } else {
            Err(Error::Invalid(format!("bad scene variant: {self:?}")))
        }
    }

    /// The frame size of the variant of a `width × height` clip.
    pub fn size(&self, width: usize, height: usize) -> (usize, usize) {
        let f = |v: usize| ((v as f64 * self.scale).round() as usize).max(1);
        (f(width), f(height))
    }

    /// The variant's frame count of a clip of `frames` frames.
    pub fn frames(&self, frames: usize) -> usize {
        frames.div_ceil(self.step)
    }

    /// The variant frame (1-based) that clip frame `frame` (1-based) becomes, if it is kept.
    pub fn frame_of(&self, frame: usize) -> Option<usize> {
        let k = frame.checked_sub(1)?;
        (k % self.step == 0).then_some(k / self.step + 1)
    }

    /// The variant's frames of a clip's window: those the variant keeps (`None` when it keeps
    /// none of them).
    pub fn window(&self, w: FrameRange) -> Option<FrameRange> {
        let first = (w.first - 1).div_ceil(self.step) + 1;
        let last = (w.last - 1) / self.step + 1;
        FrameRange::new(first, last).ok()
    }

    /// The ground truth of the variant: boxes of dropped frames removed, frames renumbered,
    /// boxes scaled; the clip info and annotated range follow.
    pub fn ground_truth(&self, gt: &GroundTruth, name: &str) -> GroundTruth {
        let mut out = gt.clone();
        for o in &mut out.objects {
            o.boxes = o
                .boxes
                .iter()
                .filter_map(|b| {
                    let frame = self.frame_of(b.frame)?;
                    let mut b = *b;
                    b.frame = frame;
                    b.bbox.x *= self.scale;
                    b.bbox.y *= self.scale;
                    b.bbox.w *= self.scale;
                    b.bbox.h *= self.scale;
                    Some(b)
                })
                .collect();
        }
        out.objects.retain(|o| !o.boxes.is_empty());
        out.annotated = gt.annotated.and_then(|r| self.window(r));
        out.clip = gt.clip.as_ref().map(|c| {
            let (w, h) = self.size(c.width as usize, c.height as usize);
            ClipInfo {
                file_name: name.to_string(),
                frame_count: self.frames(c.frame_count),
                width: w as u32,
                height: h as u32,
            }
        });
        out
    }

    /// One frame of the clip as the variant shows it.
    pub fn apply(&self, frame: ColorImage) -> Result<ColorImage> {
        let (w, h) = self.size(frame.width, frame.height);
        let mut img = if (w, h) != (frame.width, frame.height) {
            let src = frame.as_mat()?;
            let mut dst = Mat::default();
            imgproc::resize(
                &src,
                &mut dst,
                Size::new(w as i32, h as i32),
                0.0,
                0.0,
                imgproc::INTER_AREA,
            )?;
            ColorImage::from_mat(&dst)?
        } else {
            frame
        };
        if self.gain != 1.0 || self.offset != 0.0 {
            for v in &mut img.data {
                *v = (f64::from(*v) * self.gain + self.offset)
                    .round()
                    .clamp(0.0, 255.0) as u8;
            }
        }
        if let Some(q) = self.jpeg_quality {
            let mut buf = Vector::<u8>::new();
            let params = Vector::<i32>::from_slice(&[imgcodecs::IMWRITE_JPEG_QUALITY, q]);
            let src = img.as_mat()?;
            imgcodecs::imencode(".jpg", &src, &mut buf, &params)?;
            let decoded = imgcodecs::imdecode(&buf, imgcodecs::IMREAD_COLOR)?;
            img = ColorImage::from_mat(&decoded)?;
        }
        Ok(img)
    }
}

/// A clip seen as one of its [`Variant`]s.
pub struct VariantSource {
    inner: Box<dyn FrameSource>,
    variant: Variant,
    info: SourceInfo,
    next: usize,
}

impl VariantSource {
    pub fn new(inner: Box<dyn FrameSource>, variant: Variant) -> Result<Self> {
        variant.check()?;
        let mut info = inner.info().clone();
        let (w, h) = variant.size(info.width, info.height);
        info.width = w;
        info.height = h;
        info.frame_count = variant.frames(info.frame_count);
        info.fps = info.fps.map(|f| f / variant.step as f64);
        Ok(Self {
            inner,
            variant,
            info,
            next: 0,
        })
    }
}

impl FrameSource for VariantSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<ColorImage>> {
        // Frames between the kept ones are decoded and dropped (decoding in order is exact).
        let mut kept = None;
        for i in 0..self.variant.step {
            match self.inner.next_frame()? {
                Some(f) if i == 0 => kept = Some(f),
                Some(_) => {}
                None => break,
            }
        }
        let Some(f) = kept else {
            return Ok(None);
        };
        self.next += 1;
        self.variant.apply(f).map(Some)
    }

    fn read_frame(&mut self, frame_idx: usize) -> Result<ColorImage> {
        let f = self.inner.read_frame(frame_idx * self.variant.step)?;
        // The next frame in order is the kept one after this.
        for _ in 1..self.variant.step {
            if self.inner.next_frame()?.is_none() {
                break;
            }
        }
        self.next = frame_idx + 1;
        self.variant.apply(f)
    }

    fn sequential_only(&mut self) {
        self.inner.sequential_only();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::BBox;
    use crate::ground_truth::{GtBox, GtObject, Label};

    #[test]
    fn ground_truth_follows_the_frames_kept_and_the_size() {
        let mut o = GtObject::new(1, Label::Car);
        for f in 1..=9 {
            o.boxes
                .push(GtBox::keyframe(f, BBox::new(f as f64, 10.0, 20.0, 8.0)));
        }
        let gt = GroundTruth {
            clip: Some(ClipInfo {
                file_name: "a.avi".into(),
                frame_count: 9,
                width: 100,
                height: 80,
            }),
            annotated: Some(FrameRange { first: 2, last: 9 }),
            provenance: None,
            objects: vec![o],
        };
        let v = Variant {
            name: "t".into(),
            step: 4,
            scale: 0.5,
            gain: 1.0,
            offset: 0.0,
            jpeg_quality: None,
        };
        let g = v.ground_truth(&gt, "a-t");
        // Frames 1, 5, 9 are kept as 1, 2, 3.
        let frames: Vec<usize> = g.objects[0].boxes.iter().map(|b| b.frame).collect();
        assert_eq!(frames, vec![1, 2, 3]);
        assert_eq!(g.objects[0].boxes[1].bbox, BBox::new(2.5, 5.0, 10.0, 4.0));
        assert_eq!(g.annotated, Some(FrameRange { first: 2, last: 3 }));
        let c = g.clip.unwrap();
        assert_eq!((c.frame_count, c.width, c.height), (3, 50, 40));
        assert_eq!(v.frame_of(6), None);
        assert_eq!(
            v.window(FrameRange { first: 2, last: 9 }),
            Some(FrameRange { first: 2, last: 3 })
        );
        assert_eq!(v.window(FrameRange { first: 2, last: 4 }), None);
        assert!(Variant {
            step: 0,
            ..v.clone()
        }
        .check()
        .is_err());
    }
}
