//! `classes.csv`, the classes of a MOTChallenge results file whose columns 8–10 are −1 (as
//! benchmarks read them): `id,class,first,last`, one row per run of frames (1-based,
//! inclusive) in which an id has one class, class names `car`, `bike`, `pedestrian` (also the
//! other names [`Class::from_name`] knows). The sidecar of `tracks.txt` is `classes.csv` beside
//! it; that of any other `NAME.txt`, `NAME.classes.csv`.

use super::model::Predictions;
use crate::class::Class;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// One row: an id's class over frames `first..=last` (1-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClassRun {
    pub id: u32,
    pub class: Class,
    pub first: usize,
    pub last: usize,
}

/// The sidecar file of a results file, when there is one.
pub fn sidecar_of(results: &Path) -> Option<PathBuf> {
    let dir = results.parent().unwrap_or(Path::new(""));
    let stem = results.file_stem()?.to_string_lossy().into_owned();
    let mut candidates = vec![dir.join(format!("{stem}.classes.csv"))];
    if stem == "tracks" {
        candidates.push(dir.join("classes.csv"));
    }
    candidates.into_iter().find(|p| p.is_file())
}

/// The sidecar a results file is written with: `classes.csv` beside `tracks.txt`,
/// `NAME.classes.csv` beside any other `NAME.txt` (the names [`sidecar_of`] looks for).
pub fn expected_sidecar(results: &Path) -> PathBuf {
    let dir = results.parent().unwrap_or(Path::new(""));
    let stem = results
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    if stem == "tracks" {
        dir.join("classes.csv")
    } else {
        dir.join(format!("{stem}.classes.csv"))
    }
}

/// Parses `classes.csv`; errors name the file, the line and the field.
pub fn parse(path: &Path, text: &str) -> Result<Vec<ClassRun>> {
    let mut runs = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let l = raw.trim_start_matches('\u{feff}').trim();
        if l.is_empty() || l.starts_with('#') || (line == 1 && l.starts_with("id")) {
            continue;
        }
        let err = |message: String| Error::Parse {
            path: path.to_path_buf(),
            line,
            message,
        };
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if f.len() != 4 {
            return Err(err(format!(
                "expected 4 columns (id,class,first,last), found {}",
                f.len()
            )));
        }
        let whole = |k: usize, name: &str, min: u64| -> Result<u64> {
            f[k].parse::<u64>()
                .ok()
                .filter(|&v| v >= min && v <= u64::from(u32::MAX))
                .ok_or_else(|| {
                    err(format!(
                        "column {} ({name}): '{}' is not a whole number ≥ {min}",
                        k + 1,
                        f[k]
                    ))
                })
        };
        let id = whole(0, "id", 0)? as u32;
        let class = Class::from_name(f[1]).ok_or_else(|| {
            err(format!(
                "column 2 (class): '{}' is not car, bike or pedestrian",
                f[1]
            ))
        })?;
        let first = whole(2, "first", 1)? as usize;
        let last = whole(3, "last", 1)? as usize;
        if last < first {
            return Err(err(format!(
                "column 4 (last): frame {last} is before the first, {first}"
            )));
        }
        runs.push(ClassRun {
            id,
            class,
            first,
            last,
        });
    }
    Ok(runs)
}

/// Reads a sidecar file.
pub fn read(path: &Path) -> Result<Vec<ClassRun>> {
    let text = crate::files::read_text(path)?;
    parse(path, &text)
}

/// The text of `classes.csv`: a header, then one row per run.
pub fn to_csv(runs: &[ClassRun]) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("id,class,first,last\n");
    for r in runs {
        let _ = writeln!(s, "{},{},{},{}", r.id, r.class.name(), r.first, r.last);
    }
    s
}

/// Gives each detection without a class the class of its id's run covering its frame.
pub fn apply(pred: &mut Predictions, runs: &[ClassRun]) {
    let mut by_id: std::collections::HashMap<u32, Vec<&ClassRun>> = Default::default();
    for r in runs {
        by_id.entry(r.id).or_default().push(r);
    }
    for d in pred.detections.iter_mut().filter(|d| d.class.is_none()) {
        d.class = by_id.get(&d.id).and_then(|rs| {
            rs.iter()
                .find(|r| (r.first..=r.last).contains(&d.frame))
                .map(|r| r.class)
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_bad_rows_with_line_and_column() {
        let p = Path::new("classes.csv");
        let e = parse(p, "id,class,first,last\n1,car,1,5\n2,truck,1,5\n").unwrap_err();
        assert!(
            e.to_string().contains(":3") || e.to_string().contains("line 3"),
            "{e}"
        );
        assert!(e.to_string().contains("truck"), "{e}");
        assert!(parse(p, "1,car,0,5\n")
            .unwrap_err()
            .to_string()
            .contains("first"));
        assert!(parse(p, "1,car,5,4\n")
            .unwrap_err()
            .to_string()
            .contains("before"));
        assert_eq!(
            parse(p, "id,class,first,last\n7,person,2,9\n").unwrap()[0].class,
            Class::Pedestrian
        );
    }
}
