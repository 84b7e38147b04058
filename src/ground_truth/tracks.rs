//! A results file as `track` writes it — `tracks.txt`
//! (`frame,id,left,top,width,height,conf,-1,-1,-1`) with its classes in the `classes.csv` beside
//! it ([`super::classes`]) — read as ground truth and written from it.
//!
//! Reading, each line's class is the first of: a MOT16 class id in column 8 (files written
//! before the benchmark layout), the sidecar's run of the line's id covering its frame, the
//! class given by the caller (`--class`); a line with none of them is an error that names it.
//! Every box is considered (a results file has no ignore flag; its confidence is not kept). An
//! object of the model has one class: an id whose class changes along its track takes its final
//! class, the one `counts.json` counts it as ([`changing_ids`] names them).
//!
//! Writing ([`write`]) gives exactly what `track` writes: the considered boxes of the non-ignore
//! objects, conf 1, columns 8–10 −1, and one `classes.csv` row per object.

use super::classes::{self, ClassRun};
use super::model::{GroundTruth, GtBox, GtObject, Label};
use super::mot::{self, TEN_FIELDS_RES};
use crate::class::Class;
use crate::{Error, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Reads a results file as ground truth, with the classes of its sidecar when there is one;
/// `fallback` is the class of lines neither gives.
pub fn read_ground_truth(path: &Path, fallback: Option<Class>) -> Result<GroundTruth> {
    let text = crate::files::read_text(path)?;
    let side = classes::sidecar_of(path);
    let runs = match &side {
        Some(p) => classes::read(p)?,
        None => Vec::new(),
    };
    parse_ground_truth(
        path,
        &text,
        side.as_deref().map(|p| (p, &runs[..])),
        fallback,
    )
}

/// [`read_ground_truth`] on text already read; `sidecar` is the classes file (its path, for
/// errors, and its runs), `path` names the results file in errors.
pub fn parse_ground_truth(
    path: &Path,
    text: &str,
    sidecar: Option<(&Path, &[ClassRun])>,
    fallback: Option<Class>,
) -> Result<GroundTruth> {
    let rows = mot::parse_rows(path, text, &TEN_FIELDS_RES)?;
    mot::check_not_empty(path, &rows, &TEN_FIELDS_RES)?;
    mot::check_unique(path, &rows)?;
    let mut by_id: BTreeMap<u32, Vec<&ClassRun>> = BTreeMap::new();
    for r in sidecar.map(|s| s.1).unwrap_or(&[]) {
        by_id.entry(r.id).or_default().push(r);
    }
    // id → boxes with their classes.
    let mut objects: BTreeMap<u32, Vec<(GtBox, Class)>> = BTreeMap::new();
    for r in &rows {
        let (frame, id, c8) = (r.v[0] as usize, r.v[1] as u32, r.v[7]);
        let in_column = Class::from_mot_id(c8 as i64).filter(|_| c8.fract() == 0.0);
        let in_sidecar = || {
            by_id.get(&id).and_then(|runs| {
                runs.iter()
                    .find(|run| (run.first..=run.last).contains(&frame))
                    .map(|run| run.class)
            })
        };
        let class = in_column.or_else(in_sidecar).or(fallback).ok_or_else(|| {
            let sidecar = match sidecar {
                Some((p, _)) => format!("{} gives none for id {id} in frame {frame}", p.display()),
                None => format!(
                    "there is no {} beside it",
                    classes::expected_sidecar(path).display()
                ),
            };
            Error::Parse {
                path: path.to_path_buf(),
                line: r.line,
                message: format!(
                    "column 8 (class): '{}' is no MOT class id and {sidecar}: give the class of such objects with --class car|bike|pedestrian",
                    mot::num(c8)
                ),
            }
        })?;
        objects
            .entry(id)
            .or_default()
            .push((GtBox::keyframe(frame, mot::bbox_of(r)), class));
    }
    let objects = objects
        .into_iter()
        .map(|(id, mut boxes)| {
            boxes.sort_by_key(|(b, _)| b.frame);
            let last = boxes.last().map(|(_, c)| *c).unwrap_or(Class::Car);
            let mut o = GtObject::new(id, Label::from(last));
            o.boxes = boxes.into_iter().map(|(b, _)| b).collect();
            o
        })
        .collect();
    GroundTruth {
        objects,
        ..Default::default()
    }
    .normalized_from(path)
}

/// The ids of `runs` that have more than one class.
pub fn changing_ids(runs: &[ClassRun]) -> Vec<u32> {
    let mut classes: BTreeMap<u32, Vec<Class>> = BTreeMap::new();
    for r in runs {
        let c = classes.entry(r.id).or_default();
        if !c.contains(&r.class) {
            c.push(r.class);
        }
    }
    classes
        .into_iter()
        .filter(|(_, c)| c.len() > 1)
        .map(|(id, _)| id)
        .collect()
}

/// The rows of `classes.csv` for the ground truth written as results: one per non-ignore
/// object with a considered box, from its first to its last considered box, by id.
pub fn class_runs(gt: &GroundTruth) -> Vec<ClassRun> {
    let mut runs: Vec<ClassRun> = gt
        .objects
        .iter()
        .filter_map(|o| {
            let class = o.label.class()?;
            let mut considered = o.boxes.iter().filter(|b| b.consider).map(|b| b.frame);
            let first = considered.next()?;
            let last = considered.next_back().unwrap_or(first);
            Some(ClassRun {
                id: o.id,
                class,
                first,
                last,
            })
        })
        .collect();
    runs.sort_by_key(|r| (r.id, r.first));
    runs
}

/// Writes the ground truth as `track` writes its results: the results file at `path`, its
/// classes in [`classes::expected_sidecar`] (each atomically; the classes first). Returns the sidecar.
pub fn write(path: &Path, gt: &GroundTruth) -> Result<PathBuf> {
    let side = classes::expected_sidecar(path);
    crate::files::write_atomic(&side, classes::to_csv(&class_runs(gt)).as_bytes())?;
    crate::files::write_atomic(path, mot::to_results(gt).as_bytes())?;
    Ok(side)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_come_from_column_8_then_the_sidecar_then_the_fallback() {
        let p = Path::new("tracks.txt");
        let text = "1,1,10,20,30,40,1,-1,-1,-1\n1,2,5,5,10,30,1,-1,-1,-1\n2,1,11,20,30,40,1,-1,-1,-1\n2,3,1,1,2,2,1,4,-1,-1\n";
        let runs = classes::parse(
            Path::new("classes.csv"),
            "id,class,first,last\n1,car,1,1\n1,pedestrian,2,2\n",
        )
        .unwrap();
        let side = Some((Path::new("classes.csv"), &runs[..]));
        let e = parse_ground_truth(p, text, side, None).unwrap_err();
        assert!(matches!(e, Error::Parse { line: 2, .. }), "{e}");
        assert!(
            e.to_string().contains("id 2 in frame 1") && e.to_string().contains("--class"),
            "{e}"
        );
        let gt = parse_ground_truth(p, text, side, Some(Class::Bike)).unwrap();
        let labels: Vec<(u32, Label, usize)> = gt
            .objects
            .iter()
            .map(|o| (o.id, o.label, o.boxes.len()))
            .collect();
        // Id 1 changes class: its final one. Id 3 has its class in column 8.
        assert_eq!(
            labels,
            vec![
                (1, Label::Pedestrian, 2),
                (2, Label::Bike, 1),
                (3, Label::Bike, 1)
            ]
        );
        assert_eq!(changing_ids(&runs), vec![1]);
        let e = parse_ground_truth(p, text, None, None).unwrap_err();
        assert!(e.to_string().contains("no classes.csv beside it"), "{e}");
    }

    #[test]
    fn written_as_track_writes_it() {
        let p = Path::new("tracks.txt");
        let runs = classes::parse(
            Path::new("classes.csv"),
            "id,class,first,last\n1,car,1,2\n2,pedestrian,1,1\n",
        )
        .unwrap();
        let text =
            "1,1,10,20,30,40,1,-1,-1,-1\n1,2,5,5,10,30,1,-1,-1,-1\n2,1,11.5,20,30,40,1,-1,-1,-1\n";
        let gt =
            parse_ground_truth(p, text, Some((Path::new("classes.csv"), &runs[..])), None).unwrap();
        assert_eq!(mot::to_results(&gt), text);
        assert_eq!(class_runs(&gt), runs);
        assert_eq!(
            classes::expected_sidecar(Path::new("a/tracks.txt")),
            Path::new("a/classes.csv")
        );
        assert_eq!(
            classes::expected_sidecar(Path::new("a/seq.txt")),
            Path::new("a/seq.classes.csv")
        );
    }
}
