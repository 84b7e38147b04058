//! Video files through OpenCV's FFmpeg backend, with frame-exact random access.

use super::{check_size, FrameSource, SourceInfo, SourceKind};
use crate::image::ColorImage;
use crate::{Error, Result};
use opencv::core::{Mat, Mat_AUTO_STEP, CV_8UC3};
use opencv::prelude::*;
use opencv::videoio::{self, VideoCapture};
use std::path::Path;

/// Seeking backwards, or forwards by more than this, uses a (verified) container seek;
/// shorter forward moves decode through.
const DECODE_THROUGH: usize = 48;
/// How far before the target a container seek aims, to leave room for the B-frame offset.
const SEEK_MARGIN: usize = 12;

/// A video file. Keeps the hash of every frame decoded in order from the start, so that a
/// container seek can be checked: after seeking, the frame that comes out is looked up among
/// the known hashes near the aimed position, and decoding goes forward from where it really is.
pub struct VideoFileSource {
    info: SourceInfo,
    cap: VideoCapture,
    /// Index of the frame the next `cap.read` returns, when known.
    pos: Option<usize>,
    /// `hashes[i]` is the hash of frame i, for the frames 0..hashes.len() decoded in order.
    hashes: Vec<u64>,
    /// Whether frames decoded in order extend `hashes` (off for a run that never seeks).
    index: bool,
    buf: Mat,
    stats: SeekStats,
}

/// How random access was served (for tests and benchmarks).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SeekStats {
    /// Container seeks whose landing frame was identified by its hash.
    pub verified_seeks: usize,
    /// Container seeks that could not be verified (then decoding restarted from the start).
    pub unverified_seeks: usize,
    /// Times the file was reopened to decode from the first frame.
    pub rewinds: usize,
    /// Frames decoded in all.
    pub decoded_frames: usize,
    /// Of those, the frames OpenCV decoded straight into the image's pixels (the others were
    /// copied out of its own buffer).
    pub in_place_frames: usize,
}

fn hash(img: &ColorImage) -> u64 {
    xxhash_rust::xxh3::xxh3_64(&img.data)
}

fn open_capture(path: &Path) -> Result<VideoCapture> {
    let cap = VideoCapture::from_file(path, videoio::CAP_FFMPEG).map_err(|e| Error::Source {
        path: path.into(),
        reason: format!("OpenCV could not open it: {}", e.message),
    })?;
    if !cap.is_opened()? {
        return Err(Error::Source {
            path: path.into(),
            reason:
                "not a video that OpenCV's FFmpeg backend can read (unknown format or damaged file)"
                    .into(),
        });
    }
    Ok(cap)
}

impl VideoFileSource {
    /// Opens the file and decodes its first frame to learn the frame size.
    pub fn open(path: &Path) -> Result<Self> {
        let cap = open_capture(path)?;
        let count = cap.get(videoio::CAP_PROP_FRAME_COUNT)?;
        let fps = cap.get(videoio::CAP_PROP_FPS)?;
        let mut src = Self {
            info: SourceInfo {
                path: path.to_path_buf(),
                kind: SourceKind::VideoFile,
                frame_count: if count.is_finite() && count > 0.0 {
                    count as usize
                } else {
                    0
                },
                width: 0,
                height: 0,
                fps: (fps.is_finite() && fps > 0.0).then_some(fps),
            },
            cap,
            pos: Some(0),
            hashes: Vec::new(),
            index: true,
            buf: Mat::default(),
            stats: SeekStats::default(),
        };
        let first = src.decode()?.ok_or_else(|| Error::Source {
            path: path.into(),
            reason: "the video has no frame that can be decoded".into(),
        })?;
        check_size(path, first.width, first.height)?;
        src.info.width = first.width;
        src.info.height = first.height;
        if src.info.frame_count == 0 {
            src.info.frame_count = 1;
        }
        // Back to the start, without trusting a seek: reopen.
        src.rewind()?;
        src.stats = SeekStats::default();
        Ok(src)
    }

    fn rewind(&mut self) -> Result<()> {
        self.cap = open_capture(&self.info.path)?;
        self.pos = Some(0);
        self.stats.rewinds += 1;
        Ok(())
    }

    /// Decodes the next frame, records its hash when it extends the known prefix.
    fn decode(&mut self) -> Result<Option<ColorImage>> {
        let Some(img) = self.read_into_new_image()? else {
            return Ok(None);
        };
        self.stats.decoded_frames += 1;
        if let Some(p) = self.pos {
            if self.index && p == self.hashes.len() {
                self.hashes.push(hash(&img));
            }
            self.pos = Some(p + 1);
        }
        Ok(Some(img))
    }

    /// Reads the next frame straight into a new image's pixels when its size is known (OpenCV
    /// writes into a `Mat` of the right size and type in place), which saves a copy of every
    /// frame; otherwise, or if OpenCV chose another buffer, copies out of the `Mat`.
    fn read_into_new_image(&mut self) -> Result<Option<ColorImage>> {
        let (w, h) = (self.info.width, self.info.height);
        if w == 0 || h == 0 {
            if !self.cap.read(&mut self.buf)? || self.buf.empty() {
                return Ok(None);
            }
            return ColorImage::from_mat(&self.buf).map(Some);
        }
        // The buffer is not zeroed first: OpenCV writes every byte of it when it decodes in
        // place, and it is only read (its length set) after that has been checked.
        let len = w * h * 3;
        let mut data: Vec<u8> = Vec::with_capacity(len);
        let copied = {
            // SAFETY: the header points at `data`'s allocation (exactly h·w·3 bytes, CV_8UC3,
            // contiguous) and is dropped at the end of this block, before `data` is used or
            // moved; OpenCV either writes the whole frame into it in place or allocates a
            // buffer of its own for the header (then `data` is never read).
            let mut m = unsafe {
                Mat::new_rows_cols_with_data_unsafe(
                    h as i32,
                    w as i32,
                    CV_8UC3,
                    data.as_mut_ptr().cast(),
                    Mat_AUTO_STEP,
                )?
            };
            if !self.cap.read(&mut m)? || m.empty() {
                return Ok(None);
            }
            let in_place = m.data() == data.as_ptr()
                && m.rows() == h as i32
                && m.cols() == w as i32
                && m.typ() == CV_8UC3
                && m.is_continuous();
            if in_place {
                self.stats.in_place_frames += 1;
                None
            } else {
                Some(ColorImage::from_mat(&m)?)
            }
        };
        let img = match copied {
            Some(img) => img,
            None => {
                // SAFETY: OpenCV has just written all `len` bytes of the frame into the buffer.
                unsafe { data.set_len(len) };
                ColorImage {
                    width: w,
                    height: h,
                    data,
                }
            }
        };
        Ok(Some(img))
    }

    /// Container seek near `target` (which must be in the known prefix), then finds out by the
    /// hashes which frame came out. Returns that frame's index and pixels, or `None` if the
    /// landing frame could not be identified.
    fn seek_verified(&mut self, target: usize) -> Result<Option<(usize, ColorImage)>> {
        let aim = target.saturating_sub(SEEK_MARGIN);
        self.pos = None;
        self.cap.set(videoio::CAP_PROP_POS_FRAMES, aim as f64)?;
        let Some(img) = self.decode()? else {
            return Ok(None);
        };
        let h = hash(&img);
        let lo = aim.saturating_sub(4 * SEEK_MARGIN);
        let hi = (aim + 4 * SEEK_MARGIN + 1).min(self.hashes.len());
        let hits: Vec<usize> = (lo..hi).filter(|&i| self.hashes[i] == h).collect();
        // A repeated frame (same hash twice nearby) is ambiguous: do not guess.
        if hits.len() == 1 && hits[0] <= target {
            self.pos = Some(hits[0] + 1);
            self.stats.verified_seeks += 1;
            return Ok(Some((hits[0], img)));
        }
        self.stats.unverified_seeks += 1;
        Ok(None)
    }

    /// How random access has been served so far.
    pub fn seek_stats(&self) -> SeekStats {
        self.stats
    }

    /// Number of frames whose hashes are known (decoded in order from the start).
    pub fn indexed_frames(&self) -> usize {
        self.hashes.len()
    }
}

impl FrameSource for VideoFileSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn sequential_only(&mut self) {
        self.index = false;
    }

    fn next_frame(&mut self) -> Result<Option<ColorImage>> {
        if self.pos.is_none() {
            return Err(Error::Invalid(
                "the video position is unknown after a failed seek".into(),
            ));
        }
        self.decode()
    }

    /// Frame `frame_idx`, exactly: decodes forward when the target is a little ahead, otherwise
    /// seeks (verified against the hash index), and when a seek cannot be verified, decodes from
    /// the start — slower, never wrong.
    fn read_frame(&mut self, frame_idx: usize) -> Result<ColorImage> {
        let out_of_range = |count| Error::FrameOutOfRange {
            frame_no: frame_idx + 1,
            frame_count: count,
        };
        let ahead =
            matches!(self.pos, Some(p) if p <= frame_idx && frame_idx - p <= DECODE_THROUGH);
        if !ahead {
            let known = self.hashes.len();
            let mut landed = None;
            if known > SEEK_MARGIN && frame_idx > SEEK_MARGIN {
                landed = self.seek_verified(frame_idx.min(known - 1))?;
            }
            match landed {
                Some((i, img)) if i == frame_idx => return Ok(img),
                Some(_) => {}
                None => {
                    let p = self.pos;
                    if !matches!(p, Some(p) if p <= frame_idx) {
                        self.rewind()?;
                    }
                }
            }
        }
        loop {
            let p = self.pos.unwrap_or(0);
            if p < frame_idx && p < self.hashes.len() {
                // A frame already indexed, on the way to the target: decode it without
                // converting it to BGR (about half the cost of a full read).
                if !self.cap.grab()? {
                    return Err(out_of_range(p));
                }
                self.stats.decoded_frames += 1;
                self.pos = Some(p + 1);
                continue;
            }
            let img = self.decode()?.ok_or_else(|| out_of_range(p))?;
            if p == frame_idx {
                return Ok(img);
            }
        }
    }
}
