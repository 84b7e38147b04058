//! Frame sources: video files (OpenCV's FFmpeg backend) and folders of numbered images
//! (CDnet's `input/in000001.jpg …`), behind one interface.
//!
//! Frame access is **frame-exact**: frame k is the k-th decoded frame of the source whether it
//! is reached by reading from the start or by seeking. OpenCV's `CAP_PROP_POS_FRAMES` seek is not
//! exact on streams with B-frames, so [`VideoFileSource`] keeps a hash of every frame it has
//! decoded in order and verifies where a seek really landed before decoding forward to the
//! target (see [`VideoFileSource::read_frame`]).

mod file;
mod folder;
mod prefix;
pub mod sample;
pub mod shaken;
pub mod synth;
pub mod variant;

pub use file::{SeekStats, VideoFileSource};
pub use folder::{frame_file_names, is_image_file, natural_key, ImageFolderSource};
pub use prefix::FirstFrames;

use crate::image::ColorImage;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// Frames larger than this in either dimension are refused (a sane limit against bad files).
pub const MAX_DIMENSION: usize = 16_384;

/// What a source is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SourceKind {
    VideoFile,
    ImageFolder,
}

/// Facts about a source, known when it is opened.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SourceInfo {
    pub path: PathBuf,
    pub kind: SourceKind,
    /// Number of frames. For a video file this is the container's figure, which can be wrong
    /// for damaged files; reading sequentially stops where decoding stops.
    pub frame_count: usize,
    pub width: usize,
    pub height: usize,
    /// Frames per second, where the source says (image folders: none).
    pub fps: Option<f64>,
}

impl SourceInfo {
    /// The file name shown to users (and recorded in ground-truth files).
    pub fn file_name(&self) -> String {
        self.path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| self.path.display().to_string())
    }
}

/// A source of frames. `frame_idx` is 0-based; users see `frame_idx + 1`.
pub trait FrameSource: Send {
    /// Facts about the source.
    fn info(&self) -> &SourceInfo;

    /// The next frame in decoding order, or `None` at the end. After [`FrameSource::read_frame`]
    /// of frame k, the next frame is k + 1.
    fn next_frame(&mut self) -> Result<Option<ColorImage>>;

    /// Frame `frame_idx` (0-based), exactly.
    fn read_frame(&mut self, frame_idx: usize) -> Result<ColorImage>;

    /// Tells the source it will only be read in order from here on (a whole run): it may stop
    /// keeping what random access needs (a video file stops hashing every frame). Random
    /// access stays correct afterwards, only slower.
    fn sequential_only(&mut self) {}
}

/// Opens a video file or an image folder.
pub fn open(path: &Path) -> Result<Box<dyn FrameSource>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::Source {
        path: path.to_path_buf(),
        reason: match e.kind() {
            std::io::ErrorKind::NotFound => "no such file or folder".into(),
            _ => e.to_string(),
        },
    })?;
    if meta.is_dir() {
        Ok(Box::new(ImageFolderSource::open(path)?))
    } else if meta.len() == 0 {
        Err(Error::Source {
            path: path.to_path_buf(),
            reason: "the file is empty (0 bytes)".into(),
        })
    } else {
        Ok(Box::new(VideoFileSource::open(path)?))
    }
}

/// The highest frame rate a user can give a source (frames per second).
pub const MAX_FRAME_RATE: f64 = 1000.0;

/// `source` at `fps` frames per second, whatever it says itself (an image folder says
/// nothing). Everything else is the source's. A rate that is not a number above 0 and at most
/// [`MAX_FRAME_RATE`] is an error.
pub fn with_frame_rate(source: Box<dyn FrameSource>, fps: f64) -> Result<Box<dyn FrameSource>> {
    if !(fps.is_finite() && fps > 0.0 && fps <= MAX_FRAME_RATE) {
        return Err(Error::Invalid(format!(
            "frame rate {fps}: expected frames per second above 0 and at most {MAX_FRAME_RATE}"
        )));
    }
    let mut info = source.info().clone();
    info.fps = Some(fps);
    Ok(Box::new(AtFrameRate {
        inner: source,
        info,
    }))
}

/// See [`with_frame_rate`].
struct AtFrameRate {
    inner: Box<dyn FrameSource>,
    info: SourceInfo,
}

impl FrameSource for AtFrameRate {
    fn info(&self) -> &SourceInfo {
        &self.info
    }
    fn next_frame(&mut self) -> Result<Option<ColorImage>> {
        self.inner.next_frame()
    }
    fn read_frame(&mut self, frame_idx: usize) -> Result<ColorImage> {
        self.inner.read_frame(frame_idx)
    }
    fn sequential_only(&mut self) {
        self.inner.sequential_only()
    }
}

fn check_size(path: &Path, width: usize, height: usize) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(Error::Source {
            path: path.into(),
            reason: format!("frames have no pixels ({width}x{height})"),
        });
    }
    if width > MAX_DIMENSION || height > MAX_DIMENSION {
        return Err(Error::Source {
            path: path.into(),
            reason: format!(
                "frame size {width}x{height} is beyond the limit of {MAX_DIMENSION} pixels per side"
            ),
        });
    }
    Ok(())
}
