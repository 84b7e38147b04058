//! Synthetic scenes with exact truth, for tests and benchmarks.
//!
//! A textured static background, rectangles of known size moving at known constant velocity,
//! uniform pixel noise, and an optional one-frame camera jerk (the whole frame shifted). Every
//! frame and every true box is a pure function of the [`SceneSpec`] and the frame index, so
//! frames can be generated in any order.

use crate::geometry::BBox;
use crate::image::ColorImage;
use crate::video::{FrameSource, SourceInfo, SourceKind};
use crate::{Error, Result};

/// One moving rectangle.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthObject {
    /// Top-left corner at `start_frame`.
    pub x: f64,
    pub y: f64,
    pub w: f64,
    pub h: f64,
    /// Velocity, px/frame.
    pub vx: f64,
    pub vy: f64,
    /// First frame (0-based) and one past the last frame the object is in the scene.
    pub start_frame: usize,
    pub end_frame: usize,
    /// BGR colour.
    pub color: [u8; 3],
}

impl SynthObject {
    /// Its box in frame `k` (unclipped), if it is in the scene then.
    pub fn bbox_at(&self, k: usize) -> Option<BBox> {
        if k < self.start_frame || k >= self.end_frame {
            return None;
        }
        let t = (k - self.start_frame) as f64;
        Some(BBox::new(
            self.x + self.vx * t,
            self.y + self.vy * t,
            self.w,
            self.h,
        ))
    }
}

/// A whole synthetic clip.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneSpec {
    pub width: usize,
    pub height: usize,
    pub frames: usize,
    pub objects: Vec<SynthObject>,
    /// Uniform noise in ±`noise` grey levels, per pixel and channel.
    pub noise: u8,
    pub seed: u64,
    /// A one-frame camera jerk: (frame, dx, dy) shifts that whole frame by (dx, dy) pixels.
    pub jerk: Option<(usize, i32, i32)>,
}

fn mix(mut z: u64) -> u64 {
    // splitmix64 finaliser: a cheap, well-distributed hash.
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl SceneSpec {
    /// The background's colour at (x, y): smooth gradients plus a fine texture, 40..200.
    fn background(&self, x: i64, y: i64) -> [u8; 3] {
        let (xf, yf) = (x as f64, y as f64);
        let base = 120.0 + 40.0 * (xf / 23.0).sin() * (yf / 31.0).cos();
        let tex =
            ((mix(self.seed ^ ((x as u64) << 32) ^ (y as u64 & 0xffff_ffff)) % 41) as f64) - 20.0;
        let v = (base + tex).clamp(40.0, 200.0);
        [v as u8, (v * 0.9 + 10.0) as u8, (v * 0.8 + 20.0) as u8]
    }

    /// Frame `k`.
    pub fn frame(&self, k: usize) -> ColorImage {
        let (dx, dy) = match self.jerk {
            Some((f, dx, dy)) if f == k => (dx, dy),
            _ => (0, 0),
        };
        let mut img = ColorImage::new(self.width, self.height);
        for y in 0..self.height {
            for x in 0..self.width {
                // The camera moved by (dx, dy): the scene point seen at (x, y) is (x − dx, y − dy).
                let (sx, sy) = (x as i64 - i64::from(dx), y as i64 - i64::from(dy));
                let mut c = self.background(sx, sy);
                for o in &self.objects {
                    if let Some(b) = o.bbox_at(k) {
                        let (fx, fy) = (sx as f64 + 0.5, sy as f64 + 0.5);
                        if fx >= b.x && fx < b.x + b.w && fy >= b.y && fy < b.y + b.h {
                            c = o.color;
                        }
                    }
                }
                if self.noise > 0 {
                    let n = i64::from(self.noise);
                    for (ch, v) in c.iter_mut().enumerate() {
                        let r = mix(self
                            .seed
                            .wrapping_add(((k as u64) << 40) ^ ((y as u64) << 20) ^ x as u64)
                            ^ ch as u64);
                        let d = (r % (2 * n as u64 + 1)) as i64 - n;
                        *v = (i64::from(*v) + d).clamp(0, 255) as u8;
                    }
                }
                img.set_pixel(x, y, c);
            }
        }
        img
    }

    /// The true boxes of frame `k`: (object index, box clipped to the image), for objects at
    /// least partly inside.
    pub fn truth(&self, k: usize) -> Vec<(usize, BBox)> {
        let (w, h) = (self.width as f64, self.height as f64);
        self.objects
            .iter()
            .enumerate()
            .filter_map(|(i, o)| {
                let b = o.bbox_at(k)?;
                let (x0, y0) = (b.x.max(0.0), b.y.max(0.0));
                let (x1, y1) = ((b.x + b.w).min(w), (b.y + b.h).min(h));
                (x1 > x0 && y1 > y0).then(|| (i, BBox::new(x0, y0, x1 - x0, y1 - y0)))
            })
            .collect()
    }

    /// A frame source over this scene.
    pub fn source(&self) -> SynthSource {
        SynthSource {
            info: SourceInfo {
                path: "synthetic".into(),
                kind: SourceKind::ImageFolder,
                frame_count: self.frames,
                width: self.width,
                height: self.height,
                fps: Some(25.0),
            },
            spec: self.clone(),
            next: 0,
        }
    }
}

/// A [`FrameSource`] that generates a [`SceneSpec`]'s frames.
pub struct SynthSource {
    info: SourceInfo,
    spec: SceneSpec,
    next: usize,
}

impl FrameSource for SynthSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<ColorImage>> {
        if self.next >= self.spec.frames {
            return Ok(None);
        }
        self.read_frame(self.next).map(Some)
    }

    fn read_frame(&mut self, frame_idx: usize) -> Result<ColorImage> {
        if frame_idx >= self.spec.frames {
            return Err(Error::FrameOutOfRange {
                frame_no: frame_idx + 1,
                frame_count: self.spec.frames,
            });
        }
        self.next = frame_idx + 1;
        Ok(self.spec.frame(frame_idx))
    }
}

/// A standard test scene: 320x240, 220 frames, a car, a bike and a pedestrian, each appearing
/// whole inside the frame (so its first box has its true shape), noise ±3. Each is fast enough
/// to cover a pixel for fewer than `absorb_frames` (15) frames, so none is absorbed.
pub fn three_objects_scene(jerk: Option<(usize, i32, i32)>) -> SceneSpec {
    SceneSpec {
        width: 320,
        height: 240,
        frames: 220,
        objects: vec![
            // Car: 48x24 (h/w 0.5), left to right, in view during the background's initialisation.
            SynthObject {
                x: 10.0,
                y: 40.0,
                w: 48.0,
                h: 24.0,
                vx: 4.0,
                vy: 0.0,
                start_frame: 0,
                end_frame: 220,
                color: [20, 20, 230],
            },
            // Bike: 20x27 (h/w 1.35), right to left.
            SynthObject {
                x: 300.0,
                y: 120.0,
                w: 20.0,
                h: 27.0,
                vx: -1.5,
                vy: 0.2,
                start_frame: 30,
                end_frame: 220,
                color: [230, 30, 30],
            },
            // Pedestrian: 12x36 (h/w 3), top to bottom, appearing after the initialisation (a slow
            // object in view during it inflates the std image where it walks: the paper's model).
            SynthObject {
                x: 200.0,
                y: 10.0,
                w: 12.0,
                h: 36.0,
                vx: 0.0,
                vy: 3.0,
                start_frame: 100,
                end_frame: 220,
                color: [250, 250, 250],
            },
        ],
        noise: 3,
        seed: 7,
        jerk,
    }
}

/// A pedestrian-sized rectangle (12x36) entering the scene at `start` (0-based frame).
fn walker(
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
    start: usize,
    end: usize,
    color: [u8; 3],
) -> SynthObject {
    SynthObject {
        x,
        y,
        w: 12.0,
        h: 36.0,
        vx,
        vy,
        start_frame: start,
        end_frame: end,
        color,
    }
}

/// Three pedestrians that meet in one blob and come out crossed, for merges and splits of more
/// than two objects: 320x240, 150 frames. They appear in frame 100 (after the background's
/// initialisation); A walks right and B left along y = 100..136, C down along x = 120..132; all
/// three boxes are centred on (126, 118) at frame 120 and overlap in frames 118–122; with the
/// closing they are one blob in frames 116–124 and apart again from frame 125 on.
pub fn three_crossing_scene() -> SceneSpec {
    SceneSpec {
        width: 320,
        height: 240,
        frames: 150,
        objects: vec![
            walker(40.0, 100.0, 4.0, 0.0, 100, 150, [250, 250, 250]),
            walker(200.0, 100.0, -4.0, 0.0, 100, 150, [20, 20, 230]),
            walker(120.0, 20.0, 0.0, 4.0, 100, 150, [230, 30, 30]),
        ],
        noise: 3,
        seed: 11,
        jerk: None,
    }
}

/// A group that a newcomer joins and leaves: 320x240, 160 frames. A (4 px/frame) catches up with
/// B (3 px/frame) walking right along y = 100..136: one blob (with the closing) in frames
/// 114–146, apart from 147. C appears in frame 122 just below them, walks up into the pair
/// (one blob with it from frame 124) and out of its top (apart from frame 138: a partial
/// split, A and B stay together), and leaves the scene at frame 144.
pub fn newcomer_scene() -> SceneSpec {
    SceneSpec {
        width: 320,
        height: 240,
        frames: 160,
        objects: vec![
            walker(24.0, 100.0, 4.0, 0.0, 100, 160, [250, 250, 250]),
            walker(54.0, 100.0, 3.0, 0.0, 100, 160, [20, 20, 230]),
            walker(116.0, 152.0, 3.5, -6.0, 122, 144, [230, 30, 30]),
        ],
        noise: 3,
        seed: 13,
        jerk: None,
    }
}

/// A static grey pillar (60x120 at x = 140..200, y = 60..180), in the scene from the first
/// frame (so the background takes it in) and drawn over the walkers listed before it.
fn pillar(frames: usize) -> SynthObject {
    SynthObject {
        x: 140.0,
        y: 60.0,
        w: 60.0,
        h: 120.0,
        vx: 0.0,
        vy: 0.0,
        start_frame: 0,
        end_frame: frames,
        color: [128, 128, 128],
    }
}

/// An occlusion, for re-identification: 320x240, 200 frames. A red walker (12x36, 3 px/frame
/// right along y = 100..136) appears in frame 100 at x = 20, passes behind the pillar
/// ([`pillar`]: wholly hidden in frames 140–156, too little of it seen for `min_area` from
/// about frame 139 to 157) and comes out on the far side. With `swap`, the red walker stays
/// behind the pillar (it ends there in frame 150) and a blue one comes out instead where and
/// when the red one would have: re-identification by position alone would give it the red
/// one's id.
pub fn occlusion_scene(swap: bool) -> SceneSpec {
    let red = [20, 20, 230];
    let blue = [230, 30, 30];
    let mut objects = if swap {
        vec![
            walker(20.0, 100.0, 3.0, 0.0, 100, 150, red),
            walker(20.0 + 3.0 * 50.0, 100.0, 3.0, 0.0, 150, 200, blue),
        ]
    } else {
        vec![walker(20.0, 100.0, 3.0, 0.0, 100, 200, red)]
    };
    objects.push(pillar(200));
    SceneSpec {
        width: 320,
        height: 240,
        frames: 200,
        objects,
        noise: 3,
        seed: 17,
        jerk: None,
    }
}

/// Tentative blips: 320x240, 160 frames. One walker (3 px/frame down along x = 60..72, frames
/// 100–159) and six 20x20 squares far from it, each in the scene for one or two frames only
/// (frames 110, 111–112, 120, 130–131, 140, 150): noise a tracker should not count.
pub fn blips_scene() -> SceneSpec {
    let mut objects = vec![walker(60.0, 10.0, 0.0, 3.0, 100, 160, [250, 250, 250])];
    for (i, &(start, len)) in [(110, 1), (111, 2), (120, 1), (130, 2), (140, 1), (150, 1)]
        .iter()
        .enumerate()
    {
        objects.push(SynthObject {
            x: 150.0 + 50.0 * (i % 3) as f64,
            y: 40.0 + 60.0 * (i / 3) as f64,
            w: 20.0,
            h: 20.0,
            vx: 0.0,
            vy: 0.0,
            start_frame: start,
            end_frame: start + len,
            color: [230, 30, 30],
        });
    }
    SceneSpec {
        width: 320,
        height: 240,
        frames: 160,
        objects,
        noise: 3,
        seed: 19,
        jerk: None,
    }
}

/// Two people walking side by side, for cutting a blob of several people back into people:
/// 320x240, 200 frames. A walker alone (right along y = 40..76, frames 100–199) shows the
/// tracker a person's size; from frame 130 two more (12x36 each, 1 px apart: one blob with the
/// closing) walk left side by side along y = 150..186.
pub fn pair_scene() -> SceneSpec {
    SceneSpec {
        width: 320,
        height: 240,
        frames: 200,
        objects: vec![
            walker(20.0, 40.0, 2.0, 0.0, 100, 200, [250, 250, 250]),
            walker(280.0, 150.0, -1.5, 0.0, 130, 200, [20, 20, 230]),
            walker(293.0, 150.0, -1.5, 0.0, 130, 200, [230, 30, 30]),
        ],
        noise: 3,
        seed: 23,
        jerk: None,
    }
}
