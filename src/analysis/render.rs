//! The video of a run with its overlays (`track --render out.mp4`): each frame of the source,
//! decoded again from a source of its own, with every object's box in its class's colour, its
//! id and class, and its trajectory (the last [`TRAIL`] box centres); tentative objects thin,
//! predicted (missed) ones with a thin box; the frame number in the corner. Written by OpenCV's
//! `VideoWriter` (FFmpeg): `mp4v` for .mp4 / .mov / .m4v, `MJPG` for .avi, `VP80` for .webm,
//! at the source's frame rate (25 when it has none).
//!
//! The frames' objects are kept while the clip is tracked and drawn once the run is over, as
//! `tracks.txt` writes them ([`as_written`]): an object re-identified or linked as an earlier one
//! under that one's id, every object in its final class, one confirmed after its first
//! detections drawn as confirmed from the first, the boxes a linked fragment's take the place of
//! left out. (Drawn while the clip ran, the video showed ids that tracks.txt does not have and
//! pedestrians tagged "car" where their blob merged with others.)

use crate::class::Class;
use crate::pipeline::FrameResult;
use crate::video::FrameSource;
use crate::{Error, Result};
use opencv::core::{Mat, Point, Rect, Scalar, Size};
use opencv::prelude::*;
use opencv::{imgproc, videoio};
use std::collections::{HashMap, VecDeque};
use std::path::{Path, PathBuf};

/// Trajectory points drawn per object.
pub const TRAIL: usize = 40;

/// The colour of a class (BGR), as the app draws it.
pub fn class_colour(c: Class) -> Scalar {
    match c {
        Class::Car => Scalar::new(40.0, 170.0, 255.0, 0.0),
        Class::Bike => Scalar::new(120.0, 220.0, 80.0, 0.0),
        Class::Pedestrian => Scalar::new(255.0, 170.0, 90.0, 0.0),
    }
}

/// Text with a dark outline, legible on any background.
fn text(mat: &mut Mat, s: &str, at: Point, scale: f64, colour: Scalar) -> Result<()> {
    let dark = Scalar::new(0.0, 0.0, 0.0, 0.0);
    let font = imgproc::FONT_HERSHEY_SIMPLEX;
    imgproc::put_text(mat, s, at, font, scale, dark, 3, imgproc::LINE_AA, false)?;
    imgproc::put_text(mat, s, at, font, scale, colour, 1, imgproc::LINE_AA, false)?;
    Ok(())
}

/// The size of the tags' text.
const TAG_SCALE: f64 = 0.4;

/// Where a tag of `size` goes by its box `rect`: touching it above (left-aligned), below, then
/// above and below right-aligned, the first inside `bounds` that overlaps none of `placed`.
pub fn tag_spot(rect: Rect, size: Size, placed: &[Rect], bounds: Rect) -> Option<Rect> {
    let (w, h) = (size.width, size.height);
    let candidates = [
        (rect.x, rect.y - h),
        (rect.x, rect.y + rect.height),
        (rect.x + rect.width - w, rect.y - h),
        (rect.x + rect.width - w, rect.y + rect.height),
    ];
    candidates.into_iter().find_map(|(x, y)| {
        let x = x.clamp(bounds.x, (bounds.x + bounds.width - w).max(bounds.x));
        let r = Rect::new(x, y, w, h);
        let inside = r.y >= bounds.y && r.y + r.height <= bounds.y + bounds.height;
        let free = placed.iter().all(|p| (*p & r).area() == 0);
        (inside && free).then_some(r)
    })
}

/// One object's box in a frame, as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drawn {
    pub id: u32,
    pub class: Class,
    pub bbox: crate::geometry::BBox,
    pub detected: bool,
    pub confirmed: bool,
}

/// Keeps each frame's objects as the results come, and writes the video once the run is over
/// ([`Renderer::finish`]).
pub struct Renderer {
    source: Box<dyn FrameSource>,
    writer: videoio::VideoWriter,
    trails: HashMap<u32, VecDeque<Point>>,
    path: PathBuf,
    written: usize,
    /// Counting lines to draw: name, a, b.
    lines: Vec<(String, Point, Point)>,
    /// Each frame's objects (0-based frame index, objects), in order.
    frames: Vec<(usize, Vec<Drawn>)>,
}

/// The objects of one frame as `tracks.txt` writes them once the run is over (see the module
/// documentation); `frame_idx` is 0-based. Objects no record knows (none, after a whole run)
/// are drawn as they were.
pub fn as_written(
    frame_idx: usize,
    drawn: &[Drawn],
    fate: &HashMap<u32, (bool, Class, u32)>,
    superseded: &std::collections::HashSet<(usize, u32)>,
) -> Vec<Drawn> {
    let mut out: Vec<Drawn> = Vec::with_capacity(drawn.len());
    for d in drawn {
        if superseded.contains(&(frame_idx, d.id)) {
            continue;
        }
        let mut d = *d;
        if let Some(&(confirmed, class, id)) = fate.get(&d.id) {
            d.id = id;
            d.class = class;
            d.confirmed = confirmed;
        }
        // An earlier object coasting while the one re-identified as it was tentative: one box
        // per id, the detected one.
        match out.iter_mut().find(|o| o.id == d.id) {
            Some(o) if d.detected && !o.detected => *o = d,
            Some(_) => {}
            None => out.push(d),
        }
    }
    out
}

fn fourcc_of(path: &Path) -> Result<i32> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let code = match ext.as_str() {
        "mp4" | "mov" | "m4v" => ['m', 'p', '4', 'v'],
        "avi" => ['M', 'J', 'P', 'G'],
        "webm" => ['V', 'P', '8', '0'],
        _ => {
            return Err(Error::Invalid(format!(
                "--render {}: the file name must end in .mp4, .mov, .m4v, .avi or .webm",
                path.display()
            )))
        }
    };
    Ok(videoio::VideoWriter::fourcc(
        code[0], code[1], code[2], code[3],
    )?)
}

impl Renderer {
    /// A renderer drawing over the frames of `source` (a second source of the clip tracked)
    /// into the video file `path`.
    pub fn create(source: Box<dyn FrameSource>, path: &Path) -> Result<Self> {
        let fourcc = fourcc_of(path)?;
        let info = source.info().clone();
        let fps = info
            .fps
            .filter(|f| f.is_finite() && *f > 0.0)
            .unwrap_or(25.0);
        let size = Size::new(info.width as i32, info.height as i32);
        let writer = videoio::VideoWriter::new(path, fourcc, fps, size, true)?;
        if !writer.is_opened()? {
            return Err(Error::io(
                "writing",
                path,
                std::io::Error::other("OpenCV could not open a video writer for it"),
            ));
        }
        Ok(Self {
            source,
            writer,
            trails: HashMap::new(),
            path: path.to_path_buf(),
            written: 0,
            lines: Vec::new(),
            frames: Vec::new(),
        })
    }

    /// Draws these counting lines too (with their names).
    pub fn with_lines(mut self, lines: &[super::counting::CountingLine]) -> Self {
        let p = |(x, y): (f64, f64)| Point::new(x.round() as i32, y.round() as i32);
        self.lines = lines
            .iter()
            .map(|l| (l.name.clone(), p(l.a), p(l.b)))
            .collect();
        self
    }

    /// Keeps the objects of `r` (drawn by [`Renderer::finish`]).
    pub fn frame(&mut self, r: &FrameResult) -> Result<()> {
        let drawn = r
            .objects
            .iter()
            .map(|o| Drawn {
                id: o.id,
                class: o.class,
                bbox: o.bbox,
                detected: o.detected,
                confirmed: o.confirmed,
            })
            .collect();
        self.frames.push((r.frame_idx, drawn));
        Ok(())
    }

    /// Draws every frame kept over the source's frames, as `tracks.txt` writes the run's
    /// `objects` ([`as_written`]), and closes the file; returns the number of frames written.
    pub fn finish(mut self, objects: &[crate::pipeline::ObjectRecord]) -> Result<usize> {
        let fate = super::output::fates(objects);
        let superseded = crate::pipeline::tracker::superseded_boxes(objects);
        for (frame_idx, drawn) in std::mem::take(&mut self.frames) {
            let Some(img) = self.source.next_frame()? else {
                return Err(Error::Invalid(format!(
                    "rendering {}: the clip ended before frame {}",
                    self.path.display(),
                    frame_idx + 1
                )));
            };
            let mut mat = Mat::default();
            img.as_mat()?.copy_to(&mut mat)?;
            let shown = as_written(frame_idx, &drawn, &fate, &superseded);
            self.draw(&mut mat, frame_idx, &shown)?;
            self.writer.write(&mat)?;
            self.written += 1;
        }
        self.writer.release()?;
        Ok(self.written)
    }

    fn draw(&mut self, mat: &mut Mat, frame_idx: usize, objects: &[Drawn]) -> Result<()> {
        let mut tags = Vec::with_capacity(objects.len());
        let live: std::collections::HashSet<u32> = objects.iter().map(|o| o.id).collect();
        self.trails.retain(|id, _| live.contains(id));
        for o in objects {
            let colour = class_colour(o.class);
            let b = o.bbox;
            let centre = Point::new(
                (b.x + b.w / 2.0).round() as i32,
                (b.y + b.h / 2.0).round() as i32,
            );
            let trail = self.trails.entry(o.id).or_default();
            trail.push_back(centre);
            while trail.len() > TRAIL {
                trail.pop_front();
            }
            for (p, q) in trail.iter().zip(trail.iter().skip(1)) {
                imgproc::line(mat, *p, *q, colour, 1, imgproc::LINE_AA, 0)?;
            }
            let rect = Rect::new(
                b.x.round() as i32,
                b.y.round() as i32,
                b.w.round() as i32,
                b.h.round() as i32,
            );
            let thick = if o.detected && o.confirmed { 2 } else { 1 };
            imgproc::rectangle(mat, rect, colour, thick, imgproc::LINE_8, 0)?;
            let mut label = format!("{} {}", o.id, o.class.name());
            if !o.confirmed {
                label.push_str(" (tentative)");
            }
            tags.push((rect, label, o.id.to_string(), colour));
        }
        // The tags after the boxes, each where it overlaps no tag placed before it (above its
        // box, else below, else its id alone; left out when even that has no room).
        let mut placed: Vec<Rect> = Vec::new();
        let bounds = Rect::new(0, 0, mat.cols(), mat.rows());
        for (rect, full, short, colour) in tags {
            let size = |s: &str| -> Result<Size> {
                let mut base = 0;
                let z = imgproc::get_text_size(
                    s,
                    imgproc::FONT_HERSHEY_SIMPLEX,
                    TAG_SCALE,
                    3,
                    &mut base,
                )?;
                Ok(Size::new(z.width, z.height + base))
            };
            let spot = match tag_spot(rect, size(&full)?, &placed, bounds) {
                Some(r) => Some((r, full)),
                None => tag_spot(rect, size(&short)?, &placed, bounds).map(|r| (r, short)),
            };
            if let Some((r, label)) = spot {
                let base = r.y + r.height - 3;
                text(mat, &label, Point::new(r.x, base), TAG_SCALE, colour)?;
                placed.push(r);
            }
        }
        let white = Scalar::new(255.0, 255.0, 255.0, 0.0);
        for (name, a, b) in &self.lines {
            imgproc::line(mat, *a, *b, white, 2, imgproc::LINE_AA, 0)?;
            text(mat, name, *a + Point::new(4, -4), 0.45, white)?;
        }
        text(
            mat,
            &format!("frame {}", frame_idx + 1),
            Point::new(6, 16),
            0.5,
            white,
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::BBox;

    fn d(id: u32, class: Class, detected: bool, confirmed: bool) -> Drawn {
        Drawn {
            id,
            class,
            bbox: BBox::new(f64::from(id) * 10.0, 0.0, 8.0, 20.0),
            detected,
            confirmed,
        }
    }

    #[test]
    fn tags_take_a_free_spot_by_their_box() {
        let bounds = Rect::new(0, 0, 320, 240);
        let size = Size::new(60, 12);
        let a = Rect::new(100, 100, 20, 40);
        // Alone: above it.
        let first = tag_spot(a, size, &[], bounds).unwrap();
        assert_eq!(first, Rect::new(100, 88, 60, 12));
        // Above it taken (a neighbour's tag): below it.
        assert_eq!(
            tag_spot(a, size, &[first], bounds),
            Some(Rect::new(100, 140, 60, 12))
        );
        // At the top of the frame: below; at its right edge: moved in.
        let top = Rect::new(290, 2, 20, 40);
        assert_eq!(
            tag_spot(top, size, &[], bounds),
            Some(Rect::new(260, 42, 60, 12))
        );
        // No room anywhere: none.
        let all = [Rect::new(0, 0, 320, 240)];
        assert_eq!(tag_spot(a, size, &all, bounds), None);
    }

    #[test]
    fn a_frame_is_drawn_as_tracks_txt_writes_it() {
        // 8 was re-identified as 1 (a pedestrian in the end, a car in this frame, tentative
        // then); 1 was coasting here; 5 was never confirmed; 7's box here was taken over by a
        // linked fragment's.
        let fate: HashMap<u32, (bool, Class, u32)> = [
            (1, (true, Class::Pedestrian, 1)),
            (8, (true, Class::Pedestrian, 1)),
            (5, (false, Class::Pedestrian, 5)),
            (7, (true, Class::Car, 7)),
        ]
        .into_iter()
        .collect();
        let superseded = [(3usize, 7u32)].into_iter().collect();
        let frame = [
            d(1, Class::Pedestrian, false, true),
            d(8, Class::Car, true, false),
            d(5, Class::Pedestrian, true, false),
            d(7, Class::Car, true, true),
        ];
        let shown = as_written(3, &frame, &fate, &superseded);
        let mut want_1 = d(8, Class::Pedestrian, true, true);
        want_1.id = 1;
        assert_eq!(shown, vec![want_1, d(5, Class::Pedestrian, true, false)]);
        // In another frame 7's box is its own.
        assert_eq!(
            as_written(4, &frame[3..], &fate, &superseded),
            vec![frame[3]]
        );
    }
}
