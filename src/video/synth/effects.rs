//! Effects over a [`SceneSpec`]'s frames, with exact truth: cast shadows that move with an
//! object, and a static region that flaps (like tape or a flag in the wind). Kept apart from
//! [`SceneSpec`] so that its literal constructions stay as they are.

use super::SceneSpec;
use crate::image::ColorImage;
use crate::pipeline::BBox;
use crate::video::{FrameSource, SourceInfo};
use crate::Result;

/// A cast shadow: a rectangle at an offset from an object's box, moving with it, where the
/// background (not the objects) is darkened by `factor` (every channel, so its colour stays).
#[derive(Debug, Clone, PartialEq)]
pub struct CastShadow {
    /// Index of the object in the scene's objects.
    pub object: usize,
    /// Offset of the shadow's top-left corner from the object box's, and its size.
    pub dx: f64,
    pub dy: f64,
    pub w: f64,
    pub h: f64,
    /// Brightness factor, for example 0.6.
    pub factor: f64,
}

/// A static region that flaps, like tape turning over in the wind: white until `start_frame`,
/// then red and white by turns, `period` frames each (so its pixels are never foreground for
/// long enough to be absorbed into the background).
#[derive(Debug, Clone, PartialEq)]
pub struct Flapper {
    pub region: BBox,
    pub start_frame: usize,
    pub period: usize,
}

impl Flapper {
    /// Whether it shows its red side in frame `k`.
    pub fn is_red(&self, k: usize) -> bool {
        k >= self.start_frame && ((k - self.start_frame) / self.period.max(1)) % 2 == 1
    }
}

/// A scene with effects.
#[derive(Debug, Clone, PartialEq)]
pub struct EffectScene {
    pub scene: SceneSpec,
    pub shadows: Vec<CastShadow>,
    pub flappers: Vec<Flapper>,
}

impl EffectScene {
    /// The shadow's rectangle in frame `k`, if its object is in the scene then.
    pub fn shadow_at(&self, s: &CastShadow, k: usize) -> Option<BBox> {
        let b = self.scene.objects.get(s.object)?.bbox_at(k)?;
        Some(BBox::new(b.x + s.dx, b.y + s.dy, s.w, s.h))
    }

    /// Frame `k`.
    pub fn frame(&self, k: usize) -> ColorImage {
        let mut img = self.scene.frame(k);
        let inside = |b: &BBox, x: usize, y: usize| {
            let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
            fx >= b.x && fx < b.x + b.w && fy >= b.y && fy < b.y + b.h
        };
        let objects: Vec<BBox> = self
            .scene
            .objects
            .iter()
            .filter_map(|o| o.bbox_at(k))
            .collect();
        for s in &self.shadows {
            let Some(sb) = self.shadow_at(s, k) else {
                continue;
            };
            for y in 0..img.height {
                for x in 0..img.width {
                    if inside(&sb, x, y) && !objects.iter().any(|b| inside(b, x, y)) {
                        let p = img.pixel(x, y);
                        let d = p.map(|v| (f64::from(v) * s.factor).round() as u8);
                        img.set_pixel(x, y, d);
                    }
                }
            }
        }
        for f in &self.flappers {
            let c = if f.is_red(k) {
                [40, 40, 220]
            } else {
                [235, 235, 235]
            };
            for y in 0..img.height {
                for x in 0..img.width {
                    if inside(&f.region, x, y) {
                        img.set_pixel(x, y, c);
                    }
                }
            }
        }
        img
    }

    /// A frame source over this scene.
    pub fn source(&self) -> EffectSource {
        EffectSource {
            info: self.scene.source().info().clone(),
            spec: self.clone(),
            next: 0,
        }
    }
}

/// A [`FrameSource`] that generates an [`EffectScene`]'s frames.
pub struct EffectSource {
    info: SourceInfo,
    spec: EffectScene,
    next: usize,
}

impl FrameSource for EffectSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<ColorImage>> {
        if self.next >= self.spec.scene.frames {
            return Ok(None);
        }
        self.read_frame(self.next).map(Some)
    }

    fn read_frame(&mut self, frame_idx: usize) -> Result<ColorImage> {
        if frame_idx >= self.spec.scene.frames {
            return Err(crate::Error::FrameOutOfRange {
                frame_no: frame_idx + 1,
                frame_count: self.spec.scene.frames,
            });
        }
        self.next = frame_idx + 1;
        Ok(self.spec.frame(frame_idx))
    }
}

/// [`super::three_objects_scene`] with a cast shadow under the car (below and to the right
/// of it, 0.55 as bright) and a flapping strip of tape in the bottom-right corner, clear of
/// every object's path.
pub fn shadow_and_tape_scene() -> EffectScene {
    EffectScene {
        scene: super::three_objects_scene(None),
        shadows: vec![CastShadow {
            object: 0,
            dx: 8.0,
            dy: 24.0,
            w: 48.0,
            h: 14.0,
            factor: 0.55,
        }],
        flappers: vec![Flapper {
            region: BBox::new(240.0, 200.0, 70.0, 16.0),
            start_frame: 110,
            period: 3,
        }],
    }
}

/// A scene at `k` times the size: every length (frame, boxes, speeds, shadow) multiplied.
pub fn scaled(spec: &EffectScene, k: f64) -> EffectScene {
    let mut s = spec.clone();
    s.scene.width = (spec.scene.width as f64 * k).round() as usize;
    s.scene.height = (spec.scene.height as f64 * k).round() as usize;
    for o in &mut s.scene.objects {
        (o.x, o.y, o.w, o.h, o.vx, o.vy) = (o.x * k, o.y * k, o.w * k, o.h * k, o.vx * k, o.vy * k);
    }
    for sh in &mut s.shadows {
        (sh.dx, sh.dy, sh.w, sh.h) = (sh.dx * k, sh.dy * k, sh.w * k, sh.h * k);
    }
    for f in &mut s.flappers {
        let r = f.region;
        f.region = BBox::new(r.x * k, r.y * k, r.w * k, r.h * k);
    }
    s
}
