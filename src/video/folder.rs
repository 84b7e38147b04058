//! A folder of numbered images, one per frame (CDnet's `in000001.jpg …`).

use super::{check_size, FrameSource, SourceInfo, SourceKind};
use crate::image::ColorImage;
use crate::{Error, Result};
use opencv::imgcodecs;
use opencv::prelude::*;
use std::path::{Path, PathBuf};

const EXTENSIONS: &[&str] = &[
    "jpg", "jpeg", "png", "bmp", "tif", "tiff", "webp", "pgm", "ppm",
];

/// Whether the file's extension is one of an image folder's (jpg, png, bmp, …).
pub fn is_image_file(path: &Path) -> bool {
    path.extension()
        .is_some_and(|x| EXTENSIONS.contains(&x.to_string_lossy().to_ascii_lowercase().as_str()))
}

/// Image files of a folder, in the order of the number in their names (then by name).
pub struct ImageFolderSource {
    info: SourceInfo,
    files: Vec<PathBuf>,
    next: usize,
}

/// The key image files are put in frame order by: the number in the name (see
/// [`frame_number`]), then the name. COCO files name their images this way.
pub fn natural_key(file_name: &str) -> (Option<u64>, String) {
    (frame_number(Path::new(file_name)), file_name.to_string())
}

/// The last run of digits in a file stem, for natural ordering (`in000010` after `in000009`).
fn frame_number(path: &Path) -> Option<u64> {
    let stem = path.file_stem()?.to_string_lossy();
    let digits: String = stem
        .chars()
        .rev()
        .skip_while(|c| !c.is_ascii_digit())
        .take_while(|c| c.is_ascii_digit())
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect();
    digits.parse().ok()
}

impl ImageFolderSource {
    /// Lists the folder's images and reads the first to learn the frame size.
    pub fn open(dir: &Path) -> Result<Self> {
        let entries = std::fs::read_dir(dir).map_err(|e| Error::io("listing", dir, e))?;
        let mut files: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && is_image_file(p))
            .collect();
        if files.is_empty() {
            return Err(Error::Source {
                path: dir.into(),
                reason: format!("the folder holds no images ({})", EXTENSIONS.join(", ")),
            });
        }
        files.sort_by(|a, b| {
            (frame_number(a), a.file_name()).cmp(&(frame_number(b), b.file_name()))
        });
        let first = read_image(&files[0])?;
        check_size(&files[0], first.width, first.height)?;
        let info = SourceInfo {
            path: dir.to_path_buf(),
            kind: SourceKind::ImageFolder,
            frame_count: files.len(),
            width: first.width,
            height: first.height,
            fps: None,
        };
        Ok(Self {
            info,
            files,
            next: 0,
        })
    }

    /// The image files, in frame order.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }
}

/// The file names of an image folder's frames, in frame order, when `path` is a folder (COCO
/// ground truth names its frames by them); `None` for a video file.
pub fn frame_file_names(path: &Path) -> Result<Option<Vec<String>>> {
    if !path.is_dir() {
        return Ok(None);
    }
    Ok(Some(
        ImageFolderSource::open(path)?
            .files()
            .iter()
            .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().into_owned()))
            .collect(),
    ))
}

fn read_image(path: &Path) -> Result<ColorImage> {
    let mat = imgcodecs::imread(path, imgcodecs::IMREAD_COLOR)?;
    if mat.empty() {
        return Err(Error::Source {
            path: path.into(),
            reason: "not a readable image (corrupt or unknown format)".into(),
        });
    }
    ColorImage::from_mat(&mat)
}

impl FrameSource for ImageFolderSource {
    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn next_frame(&mut self) -> Result<Option<ColorImage>> {
        if self.next >= self.files.len() {
            return Ok(None);
        }
        let img = self.read_frame(self.next)?;
        Ok(Some(img))
    }

    fn read_frame(&mut self, frame_idx: usize) -> Result<ColorImage> {
        let path = self.files.get(frame_idx).ok_or(Error::FrameOutOfRange {
            frame_no: frame_idx + 1,
            frame_count: self.files.len(),
        })?;
        let img = read_image(path)?;
        if img.width != self.info.width || img.height != self.info.height {
            return Err(Error::Source {
                path: path.clone(),
                reason: format!(
                    "frame {} is {}x{}, but the first frame is {}x{}; all frames must have one size",
                    frame_idx + 1,
                    img.width,
                    img.height,
                    self.info.width,
                    self.info.height
                ),
            });
        }
        self.next = frame_idx + 1;
        Ok(img)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order_of_numbered_names() {
        assert_eq!(frame_number(Path::new("in000010.jpg")), Some(10));
        assert_eq!(frame_number(Path::new("frame_7_left.png")), Some(7));
        assert_eq!(frame_number(Path::new("x.png")), None);
    }
}
