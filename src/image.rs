//! Plain owned images: the values that flow between pipeline steps.
//!
//! [`ColorImage`] is 8-bit BGR, interleaved, row-major; [`Mask`] is one byte per pixel,
//! 0 (background) or 255 (foreground). Both convert to borrowed OpenCV `Mat`s without copying
//! when an OpenCV operation is the right tool.

use opencv::core::{Mat, CV_8UC1, CV_8UC3};
use opencv::prelude::*;

/// An 8-bit, 3-channel BGR image.
#[derive(Clone, PartialEq, Eq)]
pub struct ColorImage {
    pub width: usize,
    pub height: usize,
    /// `height * width * 3` bytes, B, G, R per pixel, rows top to bottom.
    pub data: Vec<u8>,
}

impl std::fmt::Debug for ColorImage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ColorImage({}x{})", self.width, self.height)
    }
}

impl ColorImage {
    /// A black image.
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            data: vec![0; width * height * 3],
        }
    }

    /// An image filled with one BGR colour.
    pub fn filled(width: usize, height: usize, bgr: [u8; 3]) -> Self {
        let mut data = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            data.extend_from_slice(&bgr);
        }
        Self {
            width,
            height,
            data,
        }
    }

    /// The BGR value at (x, y).
    pub fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        let i = (y * self.width + x) * 3;
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }

    /// Sets the BGR value at (x, y).
    pub fn set_pixel(&mut self, x: usize, y: usize, bgr: [u8; 3]) {
        let i = (y * self.width + x) * 3;
        self.data[i..i + 3].copy_from_slice(&bgr);
    }

    /// Copies an 8-bit 1- or 3-channel OpenCV `Mat` (grey is expanded to BGR).
    pub fn from_mat(mat: &Mat) -> crate::Result<Self> {
        let width = mat.cols() as usize;
        let height = mat.rows() as usize;
        // `Mat::clone` is a deep copy: copy only when the rows are not contiguous.
        let owned;
        let mat = if mat.is_continuous() {
            mat
        } else {
            owned = mat.try_clone()?;
            &owned
        };
        match mat.typ() {
            t if t == CV_8UC3 => Ok(Self {
                width,
                height,
                data: mat.data_bytes()?.to_vec(),
            }),
            t if t == CV_8UC1 => {
                let grey = mat.data_bytes()?;
                let mut data = Vec::with_capacity(grey.len() * 3);
                for &v in grey {
                    data.extend_from_slice(&[v, v, v]);
                }
                Ok(Self {
                    width,
                    height,
                    data,
                })
            }
            t => Err(crate::Error::Invalid(format!(
                "unsupported pixel format (OpenCV type {t}); expected 8-bit grey or BGR"
            ))),
        }
    }

    /// A borrowed OpenCV view of this image (no copy).
    pub fn as_mat(&self) -> crate::Result<opencv::boxed_ref::BoxedRef<'_, Mat>> {
        let len = self.width * self.height;
        assert_eq!(
            self.data.len(),
            len * 3,
            "ColorImage data does not match its size"
        );
        // SAFETY: `Vec3b` is `#[repr(C)]` over `[u8; 3]`: same size and alignment as three bytes,
        // and the slice covers exactly `len * 3` initialised bytes borrowed from `self`.
        let pixels: &[opencv::core::Vec3b] =
            unsafe { std::slice::from_raw_parts(self.data.as_ptr().cast(), len) };
        Ok(Mat::new_rows_cols_with_data(
            self.height as i32,
            self.width as i32,
            pixels,
        )?)
    }
}

/// A binary mask, one byte per pixel: 0 or 255.
#[derive(Clone, PartialEq, Eq)]
pub struct Mask {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

impl std::fmt::Debug for Mask {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "Mask({}x{})", self.width, self.height)?;
        if self.width <= 40 && self.height <= 40 {
            for row in self.data.chunks(self.width.max(1)) {
                let line: String = row
                    .iter()
                    .map(|&v| if v != 0 { '#' } else { '.' })
                    .collect();
                writeln!(f, "{line}")?;
            }
        }
        Ok(())
    }
}

impl Mask {
    /// An all-background mask.
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            data: vec![0; width * height],
        }
    }

    /// A mask from rows of text, `#` (or any non-`.` character) foreground and `.` background.
    /// Handy for tests on tiny literal images.
    pub fn from_ascii(rows: &[&str]) -> Self {
        let height = rows.len();
        let width = rows.first().map_or(0, |r| r.len());
        let mut data = Vec::with_capacity(width * height);
        for r in rows {
            assert_eq!(r.len(), width, "all rows must have the same length");
            data.extend(r.bytes().map(|b| if b == b'.' { 0 } else { 255 }));
        }
        Self {
            width,
            height,
            data,
        }
    }

    /// Whether (x, y) is foreground.
    pub fn get(&self, x: usize, y: usize) -> bool {
        self.data[y * self.width + x] != 0
    }

    /// Sets (x, y) to foreground or background.
    pub fn set(&mut self, x: usize, y: usize, on: bool) {
        self.data[y * self.width + x] = if on { 255 } else { 0 };
    }

    /// The number of foreground pixels.
    pub fn count(&self) -> usize {
        self.data.iter().filter(|&&v| v != 0).count()
    }

    /// A borrowed OpenCV view (CV_8UC1, no copy).
    pub fn as_mat(&self) -> crate::Result<opencv::boxed_ref::BoxedRef<'_, Mat>> {
        Ok(Mat::new_rows_cols_with_data(
            self.height as i32,
            self.width as i32,
            &self.data,
        )?)
    }

    /// Copies an 8-bit single-channel OpenCV `Mat`; any non-zero value becomes 255.
    pub fn from_mat(mat: &Mat) -> crate::Result<Self> {
        if mat.typ() != CV_8UC1 {
            return Err(crate::Error::Invalid(format!(
                "expected an 8-bit single-channel mask, got OpenCV type {}",
                mat.typ()
            )));
        }
        let owned;
        let mat = if mat.is_continuous() {
            mat
        } else {
            owned = mat.try_clone()?;
            &owned
        };
        let data = mat
            .data_bytes()?
            .iter()
            .map(|&v| if v != 0 { 255 } else { 0 })
            .collect();
        Ok(Self {
            width: mat.cols() as usize,
            height: mat.rows() as usize,
            data,
        })
    }
}
