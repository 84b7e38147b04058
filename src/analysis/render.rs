//! The video of a run with its overlays (`track --render out.mp4`): each frame of the source,
//! decoded again from a source of its own, with every object's box in its class's colour, its
//! id and class, and its trajectory (the last [`TRAIL`] box centres); tentative objects thin,
//! predicted (missed) ones with a thin box; the frame number in the corner. Written by OpenCV's
//! `VideoWriter` (FFmpeg): `mp4v` for .mp4 / .mov / .m4v, `MJPG` for .avi, `VP80` for .webm,
//! at the source's frame rate (25 when it has none).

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

/// Writes the rendered video frame by frame, as the results come.
pub struct Renderer {
    source: Box<dyn FrameSource>,
    writer: videoio::VideoWriter,
    trails: HashMap<u32, VecDeque<Point>>,
    path: PathBuf,
    written: usize,
    /// Counting lines to draw: name, a, b.
    lines: Vec<(String, Point, Point)>,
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

    /// Draws the overlays of `r` over the next frame of the source and writes it.
    pub fn frame(&mut self, r: &FrameResult) -> Result<()> {
        let Some(img) = self.source.next_frame()? else {
            return Err(Error::Invalid(format!(
                "rendering {}: the clip ended before frame {}",
                self.path.display(),
                r.frame_idx + 1
            )));
        };
        let mut mat = Mat::default();
        img.as_mat()?.copy_to(&mut mat)?;
        self.draw(&mut mat, r)?;
        self.writer.write(&mat)?;
        self.written += 1;
        Ok(())
    }

    fn draw(&mut self, mat: &mut Mat, r: &FrameResult) -> Result<()> {
        let live: std::collections::HashSet<u32> = r.objects.iter().map(|o| o.id).collect();
        self.trails.retain(|id, _| live.contains(id));
        for o in &r.objects {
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
            text(
                mat,
                &label,
                Point::new(rect.x, (rect.y - 3).max(10)),
                0.4,
                colour,
            )?;
        }
        let white = Scalar::new(255.0, 255.0, 255.0, 0.0);
        for (name, a, b) in &self.lines {
            imgproc::line(mat, *a, *b, white, 2, imgproc::LINE_AA, 0)?;
            text(mat, name, *a + Point::new(4, -4), 0.45, white)?;
        }
        text(
            mat,
            &format!("frame {}", r.frame_idx + 1),
            Point::new(6, 16),
            0.5,
            white,
        )?;
        Ok(())
    }

    /// Closes the file; returns the number of frames written.
    pub fn finish(mut self) -> Result<usize> {
        self.writer.release()?;
        Ok(self.written)
    }
}
