//! Regions of interest: where detection (and so tracking and counting) happens.
//!
//! A [`Roi`] is a binary image of the frame's size. Detection keeps a connected component only
//! when at least half of its pixels lie inside the region, and then keeps it whole
//! ([`super::detect::detect_packed`]): so a flapping tape, a flag or a tree outside the region
//! is never detected, tracked or counted, while a pedestrian who walks past it is not cut in
//! two by the region's edge. It comes from
//!
//! - **a mask image** (PNG, BMP, …, the frame's size): non-zero pixels are inside. A CDnet
//!   folder's `ROI.bmp` (beside its `input/`) is this ([`cdnet_roi_beside`]);
//! - **a polygons file** (JSON, in pixels of the frame, like a counting-lines file):
//!
//!   ```json
//!   {"include": [{"name": "road", "points": [[0, 100], [320, 100], [320, 240], [0, 240]]}],
//!    "exclude": [{"name": "tape", "points": [[520, 330], [768, 300], [768, 380], [520, 400]]}]}
//!   ```
//!
//!   A pixel is inside when its centre lies in one of the `include` polygons (no `include`:
//!   the whole frame) and in none of the `exclude` polygons (even-odd rule for a polygon that
//!   crosses itself). Each polygon has at least 3 points; `name` may be left out (`include1`,
//!   `exclude1`, … by position). Both keys are optional, but not both empty.
//!
//! With stabilisation on, the region is in the background's coordinates (those of the clip's
//! first frame), that is, attached to the scene.

use super::bitmask::BitImage;
use crate::image::Mask;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One polygon of a region file, in pixels of the frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Polygon {
    #[serde(default)]
    pub name: String,
    /// The vertices `[x, y]`, in order (closed by itself).
    pub points: Vec<(f64, f64)>,
}

/// A polygons file: the regions detection keeps and the ones it leaves out.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoiFile {
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub include: Vec<Polygon>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub exclude: Vec<Polygon>,
}

/// A region of interest at a frame size.
#[derive(Debug, Clone, PartialEq)]
pub struct Roi {
    bits: BitImage,
    /// Where it came from (for messages).
    pub origin: String,
}

impl Roi {
    /// The region of a mask: non-zero pixels are inside.
    pub fn from_mask(mask: &Mask, origin: impl Into<String>) -> Result<Self> {
        if mask.data.len() != mask.width * mask.height {
            return Err(Error::Invalid("malformed region mask".into()));
        }
        Ok(Self {
            bits: BitImage::from_mask(mask),
            origin: origin.into(),
        })
    }

    /// The region of a polygons file at a frame size.
    pub fn from_polygons(file: &RoiFile, width: usize, height: usize) -> Result<Self> {
        if file.include.is_empty() && file.exclude.is_empty() {
            return Err(Error::Invalid(
                "a region file needs at least one polygon in \"include\" or \"exclude\"".into(),
            ));
        }
        let mut bits = BitImage::new(width, height);
        if file.include.is_empty() {
            bits.complement();
        }
        for (kind, polys, set) in [
            ("include", &file.include, true),
            ("exclude", &file.exclude, false),
        ] {
            for (i, p) in polys.iter().enumerate() {
                let name = if p.name.trim().is_empty() {
                    format!("{kind}{}", i + 1)
                } else {
                    p.name.clone()
                };
                if p.points.len() < 3 {
                    return Err(Error::Invalid(format!(
                        "{kind} polygon {name:?} has {} points; a polygon needs at least 3",
                        p.points.len()
                    )));
                }
                if p.points
                    .iter()
                    .any(|&(x, y)| !x.is_finite() || !y.is_finite())
                {
                    return Err(Error::Invalid(format!(
                        "{kind} polygon {name:?} has a coordinate that is not a number"
                    )));
                }
                if fill_polygon(&mut bits, &p.points, set) == 0 {
                    return Err(Error::Invalid(format!(
                        "{kind} polygon {name:?} covers no pixel of the {width}x{height} frame"
                    )));
                }
            }
        }
        Ok(Self {
            bits,
            origin: "polygons".into(),
        })
    }

    /// Reads a region for a `width` × `height` frame: a `.json` polygons file, or a mask image
    /// of that size. Errors name the file.
    pub fn load(path: &Path, width: usize, height: usize) -> Result<Self> {
        let is_json = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        let mut roi = if is_json {
            let text = std::fs::read_to_string(path).map_err(|e| Error::io("reading", path, e))?;
            let file = parse_roi_file(&text, path)?;
            Self::from_polygons(&file, width, height).map_err(|e| Error::Parse {
                path: path.into(),
                line: 0,
                message: e.to_string(),
            })?
        } else {
            let mask = read_mask_image(path)?;
            if (mask.width, mask.height) != (width, height) {
                return Err(Error::Source {
                    path: path.into(),
                    reason: format!(
                        "the region mask is {}x{}, the frames are {width}x{height}",
                        mask.width, mask.height
                    ),
                });
            }
            Self::from_mask(&mask, "")?
        };
        if roi.area() == 0 {
            return Err(Error::Source {
                path: path.into(),
                reason: "the region of interest is empty (no pixel inside)".into(),
            });
        }
        roi.origin = path.display().to_string();
        Ok(roi)
    }

    pub fn width(&self) -> usize {
        self.bits.width
    }

    pub fn height(&self) -> usize {
        self.bits.height
    }

    /// Whether pixel (x, y) is inside (outside the frame: no).
    pub fn contains(&self, x: usize, y: usize) -> bool {
        x < self.bits.width && y < self.bits.height && self.bits.get(x, y)
    }

    /// Pixels inside.
    pub fn area(&self) -> u64 {
        self.bits
            .data
            .iter()
            .map(|w| u64::from(w.count_ones()))
            .sum()
    }

    /// Whether every pixel is inside (the region then changes nothing).
    pub fn is_whole_frame(&self) -> bool {
        self.area() == (self.bits.width * self.bits.height) as u64
    }

    /// The region as a mask (255 inside).
    pub fn to_mask(&self) -> Mask {
        self.bits.to_mask()
    }

    /// The region, packed.
    pub fn bits(&self) -> &BitImage {
        &self.bits
    }

    /// An error unless the region is `width × height`.
    pub fn check_size(&self, width: usize, height: usize) -> Result<()> {
        if (width, height) != (self.bits.width, self.bits.height) {
            return Err(Error::Invalid(format!(
                "the region of interest ({}) is {}x{}, the frames are {width}x{height}",
                self.origin, self.bits.width, self.bits.height
            )));
        }
        Ok(())
    }

    /// Clears the pixels of `mask` outside the region (same size required).
    pub fn restrict(&self, mask: &mut BitImage) -> Result<()> {
        if (mask.width, mask.height) != (self.bits.width, self.bits.height) {
            return Err(Error::Invalid(format!(
                "the region of interest ({}) is {}x{}, the frames are {}x{}",
                self.origin, self.bits.width, self.bits.height, mask.width, mask.height
            )));
        }
        for (m, r) in mask.data.iter_mut().zip(&self.bits.data) {
            *m &= *r;
        }
        Ok(())
    }
}

/// Parses a polygons file (`path` is for the messages).
pub fn parse_roi_file(text: &str, path: &Path) -> Result<RoiFile> {
    serde_json::from_str(text).map_err(|e| Error::Parse {
        path: path.to_path_buf(),
        line: e.line(),
        message: format!(
            "not a region file ({{\"include\": [{{\"name\": …, \"points\": [[x, y], …]}}], \"exclude\": […]}}): {e}"
        ),
    })
}

/// Reads an image as a mask (non-zero = set).
fn read_mask_image(path: &Path) -> Result<Mask> {
    use opencv::prelude::*;
    if !path.is_file() {
        return Err(Error::Source {
            path: path.into(),
            reason: "no such file".into(),
        });
    }
    let m = opencv::imgcodecs::imread(path, opencv::imgcodecs::IMREAD_GRAYSCALE)?;
    if m.empty() {
        return Err(Error::Source {
            path: path.into(),
            reason: "not a readable image (a region is a PNG/BMP mask or a .json polygons file)"
                .into(),
        });
    }
    let (w, h) = (m.cols() as usize, m.rows() as usize);
    let m = if m.is_continuous() { m } else { m.try_clone()? };
    let data = m.data_bytes()?.to_vec();
    if data.len() != w * h {
        return Err(Error::Invalid(format!(
            "{}: unexpected image layout",
            path.display()
        )));
    }
    Ok(Mask {
        width: w,
        height: h,
        data,
    })
}

/// The `ROI.bmp` of a CDnet folder when `source` is its `input/` folder (or a file in it).
pub fn cdnet_roi_beside(source: &Path) -> Option<PathBuf> {
    let dir = if source.is_dir() {
        source
    } else {
        source.parent()?
    };
    if dir.file_name()? != "input" {
        return None;
    }
    let roi = dir.parent()?.join("ROI.bmp");
    roi.is_file().then_some(roi)
}

/// Sets (`set`) or clears the pixels whose centre lies inside the polygon (even-odd rule);
/// returns how many pixels of the frame it covers.
fn fill_polygon(bits: &mut BitImage, pts: &[(f64, f64)], set: bool) -> u64 {
    let (w, h) = (bits.width, bits.height);
    let mut xs: Vec<f64> = Vec::new();
    let mut covered = 0u64;
    for y in 0..h {
        let yc = y as f64 + 0.5;
        xs.clear();
        for (i, &(x0, y0)) in pts.iter().enumerate() {
            let (x1, y1) = pts[(i + 1) % pts.len()];
            // Half-open in y, so that a vertex on the scan line counts once.
            if (y0 <= yc) != (y1 <= yc) {
                xs.push(x0 + (yc - y0) / (y1 - y0) * (x1 - x0));
            }
        }
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks_exact(2) {
            // Pixels x with x + 0.5 in [a, b).
            let first = (pair[0] - 0.5).ceil().max(0.0);
            let end = (pair[1] - 0.5).ceil().min(w as f64);
            if end <= first {
                continue;
            }
            let (first, end) = (first as usize, end as usize);
            covered += (end - first) as u64;
            let row = &mut bits.data[y * bits.words..(y + 1) * bits.words];
            for x in first..end {
                if set {
                    row[x / 64] |= 1u64 << (x % 64);
                } else {
                    row[x / 64] &= !(1u64 << (x % 64));
                }
            }
        }
    }
    covered
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(name: &str, x0: f64, y0: f64, x1: f64, y1: f64) -> Polygon {
        Polygon {
            name: name.into(),
            points: vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)],
        }
    }

    #[test]
    fn polygons_cover_exactly_the_pixel_centres_inside() {
        let file = RoiFile {
            include: vec![square("a", 2.0, 3.0, 12.0, 8.0)],
            exclude: vec![square("b", 4.0, 4.0, 6.0, 6.0)],
        };
        let roi = Roi::from_polygons(&file, 20, 10).unwrap();
        assert_eq!(roi.area(), 10 * 5 - 4);
        assert!(roi.contains(2, 3) && roi.contains(11, 7));
        assert!(!roi.contains(12, 7) && !roi.contains(1, 3) && !roi.contains(2, 8));
        assert!(!roi.contains(4, 4) && !roi.contains(5, 5) && roi.contains(6, 6));
        // Exclude only: the rest of the frame.
        let ex = RoiFile {
            exclude: vec![square("", 0.0, 0.0, 5.0, 10.0)],
            ..Default::default()
        };
        let roi = Roi::from_polygons(&ex, 20, 10).unwrap();
        assert_eq!(roi.area(), 150);
        // A triangle: the half of a square below its diagonal, pixel centres on it excluded.
        let tri = RoiFile {
            include: vec![Polygon {
                name: String::new(),
                points: vec![(0.0, 0.0), (10.0, 10.0), (0.0, 10.0)],
            }],
            ..Default::default()
        };
        assert_eq!(Roi::from_polygons(&tri, 10, 10).unwrap().area(), 45);
    }

    #[test]
    fn bad_regions_are_refused_with_the_polygon_named() {
        let none = Roi::from_polygons(&RoiFile::default(), 10, 10).unwrap_err();
        assert!(none.to_string().contains("at least one polygon"), "{none}");
        let two = RoiFile {
            include: vec![Polygon {
                name: "road".into(),
                points: vec![(0.0, 0.0), (1.0, 1.0)],
            }],
            ..Default::default()
        };
        let e = Roi::from_polygons(&two, 10, 10).unwrap_err().to_string();
        assert!(e.contains("\"road\"") && e.contains("at least 3"), "{e}");
        let outside = RoiFile {
            exclude: vec![square("", 50.0, 50.0, 60.0, 60.0)],
            ..Default::default()
        };
        let e = Roi::from_polygons(&outside, 10, 10)
            .unwrap_err()
            .to_string();
        assert!(e.contains("exclude1") && e.contains("10x10"), "{e}");
        let nan = RoiFile {
            include: vec![square("n", 0.0, 0.0, f64::NAN, 3.0)],
            ..Default::default()
        };
        assert!(Roi::from_polygons(&nan, 10, 10).is_err());
        let e = parse_roi_file("{\"include\": 3}", Path::new("r.json"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("r.json:1") && e.contains("not a region file"),
            "{e}"
        );
        assert!(parse_roi_file("{\"polygons\": []}", Path::new("r.json")).is_err());
    }

    #[test]
    fn restrict_clears_outside_and_checks_the_size() {
        let file = RoiFile {
            include: vec![square("", 0.0, 0.0, 70.0, 2.0)],
            ..Default::default()
        };
        let roi = Roi::from_polygons(&file, 100, 4).unwrap();
        let mut m = Mask::new(100, 4);
        m.data.fill(255);
        let mut bits = BitImage::from_mask(&m);
        roi.restrict(&mut bits).unwrap();
        let out = bits.to_mask();
        assert_eq!(out.data.iter().filter(|&&v| v != 0).count(), 140);
        assert_eq!(out.data[69], 255);
        assert_eq!(out.data[70], 0);
        assert_eq!(out.data[2 * 100], 0);
        let mut other = BitImage::new(50, 4);
        assert!(roi.restrict(&mut other).is_err());
    }

    #[test]
    fn mask_files_load_and_must_match_the_frame() {
        let dir = tempfile::tempdir().unwrap();
        let mut m = Mask::new(16, 8);
        for y in 0..8 {
            for x in 0..4 {
                m.data[y * 16 + x] = 255;
            }
        }
        let p = dir.path().join("roi.png");
        crate::analysis::output::write_mask_png(&p, &m).unwrap();
        let roi = Roi::load(&p, 16, 8).unwrap();
        assert_eq!(roi.area(), 32);
        assert_eq!(roi.to_mask(), m);
        let e = Roi::load(&p, 32, 8).unwrap_err().to_string();
        assert!(e.contains("16x8") && e.contains("32x8"), "{e}");
        let e = Roi::load(&dir.path().join("missing.bmp"), 16, 8).unwrap_err();
        assert!(e.to_string().contains("missing.bmp"), "{e}");
        let junk = dir.path().join("junk.png");
        std::fs::write(&junk, b"not an image").unwrap();
        assert!(Roi::load(&junk, 16, 8).is_err());
        let empty = dir.path().join("empty.png");
        crate::analysis::output::write_mask_png(&empty, &Mask::new(16, 8)).unwrap();
        let e = Roi::load(&empty, 16, 8).unwrap_err().to_string();
        assert!(e.contains("empty"), "{e}");
        let j = dir.path().join("r.json");
        std::fs::write(
            &j,
            r#"{"exclude": [{"points": [[0,0],[8,0],[8,8],[0,8]]}]}"#,
        )
        .unwrap();
        assert_eq!(Roi::load(&j, 16, 8).unwrap().area(), 64);
    }

    #[test]
    fn cdnet_roi_is_found_beside_input() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("input");
        std::fs::create_dir(&input).unwrap();
        assert_eq!(cdnet_roi_beside(&input), None);
        std::fs::write(dir.path().join("ROI.bmp"), b"x").unwrap();
        assert_eq!(cdnet_roi_beside(&input), Some(dir.path().join("ROI.bmp")));
        assert_eq!(cdnet_roi_beside(dir.path()), None);
    }
}
