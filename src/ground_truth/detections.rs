//! Another detector's boxes: MOTChallenge detection files (`det.txt`), one box per line,
//! `frame,id,left,top,width,height,conf[,x,y,z]` (7 or 10 columns; the id is −1 there and
//! ignored; frames 1-based). Errors name the file, the line and the column.

use crate::geometry::BBox;
use crate::{Error, Result};
use std::collections::BTreeMap;
use std::path::Path;

/// One detection: its box and confidence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExternalDetection {
    pub bbox: BBox,
    pub conf: f64,
}

/// Detections by 1-based frame, in the order of the file.
pub type DetectionsByFrame = BTreeMap<usize, Vec<ExternalDetection>>;

const NAMES: [&str; 7] = ["frame", "id", "left", "top", "width", "height", "conf"];

/// Parses a MOT detection file.
pub fn parse(path: &Path, text: &str) -> Result<DetectionsByFrame> {
    let mut out = DetectionsByFrame::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let l = raw.trim_start_matches('\u{feff}').trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let err = |message: String| Error::Parse {
            path: path.to_path_buf(),
            line,
            message,
        };
        let f: Vec<&str> = if l.contains(',') {
            l.split(',').map(str::trim).collect()
        } else {
            l.split_whitespace().collect()
        };
        if f.len() != 7 && f.len() != 10 {
            return Err(err(format!(
                "expected 7 or 10 columns (frame,id,left,top,width,height,conf[,x,y,z]), found {}",
                f.len()
            )));
        }
        let mut v = [0.0f64; 7];
        for (k, x) in v.iter_mut().enumerate() {
            *x = f[k]
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    err(format!(
                        "column {} ({}): '{}' is not a number",
                        k + 1,
                        NAMES[k],
                        f[k]
                    ))
                })?;
        }
        if v[0] < 1.0 || v[0].fract() != 0.0 || v[0] > f64::from(u32::MAX) {
            return Err(err(format!(
                "column 1 (frame): '{}' is not a whole number ≥ 1",
                f[0]
            )));
        }
        if v[4] <= 0.0 || v[5] <= 0.0 {
            let k = if v[4] <= 0.0 { 4 } else { 5 };
            return Err(err(format!(
                "column {} ({}): '{}' is not positive (an empty box)",
                k + 1,
                NAMES[k],
                f[k]
            )));
        }
        out.entry(v[0] as usize)
            .or_default()
            .push(ExternalDetection {
                bbox: BBox::new(v[2], v[3], v[4], v[5]),
                conf: v[6],
            });
    }
    Ok(out)
}

/// Reads a MOT detection file.
pub fn read(path: &Path) -> Result<DetectionsByFrame> {
    let text = crate::files::read_text(path)?;
    parse(path, &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_seven_and_ten_columns_and_names_bad_fields() {
        let p = Path::new("det.txt");
        let d = parse(
            p,
            "1,-1,10,20,30,40,0.9,-1,-1,-1\n1,-1,50,20,30,40,0.2\n3,-1,1,2,3,4,1\n",
        )
        .unwrap();
        assert_eq!(d[&1].len(), 2);
        assert_eq!(d[&3][0].bbox, BBox::new(1.0, 2.0, 3.0, 4.0));
        let e = parse(p, "1,-1,10,20,30,40,0.9\n2,-1,10,20,0,40,0.9\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("det.txt:2") && e.contains("width"), "{e}");
        let e = parse(p, "0,-1,10,20,30,40,0.9\n").unwrap_err().to_string();
        assert!(e.contains("frame"), "{e}");
        let e = parse(p, "1,-1,10,20,30,40\n").unwrap_err().to_string();
        assert!(e.contains("7 or 10"), "{e}");
    }
}
