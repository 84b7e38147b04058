//! The results files `track` writes from its tracks, in the layouts benchmarks read:
//!
//! - `tracks.txt`: MOTChallenge results, `frame,id,left,top,width,height,conf,-1,-1,-1`
//!   (columns 8–10 are world coordinates there, unknown: −1), which TrackEval's MOTChallenge
//!   protocol accepts as it is;
//! - `classes.csv`: where the classes go, `id,class,first,last` — each run of frames (1-based,
//!   first and last line of the id in `tracks.txt`) in which an id has one class (class names
//!   `car`, `bike`, `pedestrian`); one row per id unless its class changes along the track;
//! - on request, one MOT results file per class (`tracks_car.txt` …), and the KITTI tracking
//!   layout (`tracks_kitti.txt`: `frame id type -1 -1 -10 left top right bottom -1 -1 -1 -1000
//!   -1000 -1000 -10 score`, frames 0-based as KITTI numbers them, types `Car`, `Cyclist`,
//!   `Pedestrian`).
//!
//! The input is the internal layout of [`super::output::final_tracks`] (the class as a MOT16 id
//! in column 8), which the readers still accept (files written before this layout).

use crate::class::Class;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// One line of the internal layout: its fields as written, and the class of column 8.
struct Line<'a> {
    fields: Vec<&'a str>,
    frame: usize,
    id: u32,
    class: Option<Class>,
}

fn lines(text: &str) -> impl Iterator<Item = Line<'_>> {
    text.lines().filter_map(|l| {
        let fields: Vec<&str> = l.split(',').collect();
        if fields.len() != 10 {
            return None;
        }
        let frame = fields[0].parse().ok()?;
        let id = fields[1].parse().ok()?;
        let class = fields[7].parse::<i64>().ok().and_then(Class::from_mot_id);
        Some(Line {
            fields,
            frame,
            id,
            class,
        })
    })
}

/// The MOTChallenge results line of `l`: its first seven fields, then `-1,-1,-1`.
fn mot_line(l: &Line, out: &mut String) {
    out.push_str(&l.fields[..7].join(","));
    out.push_str(",-1,-1,-1\n");
}

/// `tracks.txt` in the MOTChallenge results layout (columns 8–10 = −1).
pub fn mot_results(internal: &str) -> String {
    let mut out = String::with_capacity(internal.len());
    for l in lines(internal) {
        mot_line(&l, &mut out);
    }
    out
}

pub use crate::ground_truth::classes::ClassRun;

/// The class runs of the tracks, by id then first frame. A run ends where the id's class
/// changes (in frame order); lines without a class start no run.
pub fn class_runs(internal: &str) -> Vec<ClassRun> {
    let mut by_id: BTreeMap<u32, Vec<(usize, Class)>> = BTreeMap::new();
    for l in lines(internal) {
        if let Some(c) = l.class {
            by_id.entry(l.id).or_default().push((l.frame, c));
        }
    }
    let mut runs = Vec::new();
    for (id, mut frames) in by_id {
        frames.sort_by_key(|f| f.0);
        let mut current: Option<ClassRun> = None;
        for (frame, class) in frames {
            match &mut current {
                Some(r) if r.class == class => r.last = frame,
                _ => {
                    runs.extend(current.take());
                    current = Some(ClassRun {
                        id,
                        class,
                        first: frame,
                        last: frame,
                    });
                }
            }
        }
        runs.extend(current);
    }
    runs
}

/// The text of `classes.csv`.
pub fn classes_csv(runs: &[ClassRun]) -> String {
    crate::ground_truth::classes::to_csv(runs)
}

/// The MOT results lines of one class only (`tracks_car.txt` …).
pub fn per_class(internal: &str, class: Class) -> String {
    let mut out = String::new();
    for l in lines(internal).filter(|l| l.class == Some(class)) {
        mot_line(&l, &mut out);
    }
    out
}

/// KITTI's type name of a class.
pub fn kitti_type(class: Option<Class>) -> &'static str {
    match class {
        Some(Class::Car) => "Car",
        Some(Class::Bike) => "Cyclist",
        Some(Class::Pedestrian) => "Pedestrian",
        None => "DontCare",
    }
}

/// The tracks in the KITTI tracking layout (space-separated, 0-based frames, class names).
pub fn kitti(internal: &str) -> String {
    let mut out = String::new();
    for l in lines(internal) {
        let v = |k: usize| l.fields[k].parse::<f64>().unwrap_or(f64::NAN);
        let (x, y, w, h) = (v(2), v(3), v(4), v(5));
        let r2 = |a: f64| format!("{:.2}", a);
        let _ = writeln!(
            out,
            "{} {} {} -1 -1 -10 {} {} {} {} -1 -1 -1 -1000 -1000 -1000 -10 {}",
            l.frame.saturating_sub(1),
            l.id,
            kitti_type(l.class),
            r2(x),
            r2(y),
            r2(x + w),
            r2(y + h),
            l.fields[6]
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const INTERNAL: &str = "1,1,10,20,30,40,1,3,-1,-1\n1,2,5,5,10,30,1,1,-1,-1\n2,1,11,20,30,40,1,3,-1,-1\n3,1,12.5,20,30,40,1,4,-1,-1\n";

    #[test]
    fn results_keep_the_boxes_and_move_the_class_out() {
        assert_eq!(
            mot_results(INTERNAL),
            "1,1,10,20,30,40,1,-1,-1,-1\n1,2,5,5,10,30,1,-1,-1,-1\n2,1,11,20,30,40,1,-1,-1,-1\n3,1,12.5,20,30,40,1,-1,-1,-1\n"
        );
        let runs = class_runs(INTERNAL);
        assert_eq!(
            classes_csv(&runs),
            "id,class,first,last\n1,car,1,2\n1,bike,3,3\n2,pedestrian,1,1\n"
        );
        assert_eq!(
            per_class(INTERNAL, Class::Pedestrian),
            "1,2,5,5,10,30,1,-1,-1,-1\n"
        );
        assert_eq!(
            kitti(INTERNAL).lines().nth(3).unwrap(),
            "2 1 Cyclist -1 -1 -10 12.50 20.00 42.50 60.00 -1 -1 -1 -1000 -1000 -1000 -10 1"
        );
    }
}
