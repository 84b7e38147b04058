//! The first frames of a source only: what an experiment that scores a window of frames needs
//! analysed (the pipeline is causal, so frames after the window change nothing before it).

use super::{FrameSource, SourceInfo};
use crate::image::ColorImage;
use crate::{Error, Result};

/// A source cut after its first `frames` frames (its `frame_count` says so).
pub struct FirstFrames {
    inner: Box<dyn FrameSource>,
    info: SourceInfo,
    next: usize,
}

impl FirstFrames {
    /// The first `frames` frames of `inner` (all of them when it has fewer).
    pub fn new(inner: Box<dyn FrameSource>, frames: usize) -> Self {
        let mut info = inner.info().clone();
        info.frame_count = info.frame_count.min(frames);
        Self {
            inner,
            info,
            next: 0,
        }
    }
}

impl FrameSource for FirstFrames {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<ColorImage>> {
        if self.next >= self.info.frame_count {
            return Ok(None);
        }
        let f = self.inner.next_frame()?;
        self.next += 1;
        Ok(f)
    }

    fn read_frame(&mut self, frame_idx: usize) -> Result<ColorImage> {
        if frame_idx >= self.info.frame_count {
            return Err(Error::FrameOutOfRange {
                frame_no: frame_idx + 1,
                frame_count: self.info.frame_count,
            });
        }
        self.next = frame_idx + 1;
        self.inner.read_frame(frame_idx)
    }

    fn sequential_only(&mut self) {
        self.inner.sequential_only();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_source_ends_after_its_first_frames() {
        let spec = crate::video::synth::three_objects_scene(None);
        let mut s = FirstFrames::new(Box::new(spec.source()), 5);
        assert_eq!(s.info().frame_count, 5);
        let mut n = 0;
        while s.next_frame().unwrap().is_some() {
            n += 1;
        }
        assert_eq!(n, 5);
        assert!(s.read_frame(5).is_err());
        assert_eq!(s.read_frame(2).unwrap(), spec.frame(2));
        let all = FirstFrames::new(Box::new(spec.source()), 10_000);
        assert_eq!(all.info().frame_count, spec.frames);
    }
}
