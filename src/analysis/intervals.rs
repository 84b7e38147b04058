//! Counts per time interval (`track --interval 60s` or `--interval 500`, frames): for each
//! interval, the objects counted (confirmed, not groups, by their final class) whose first
//! detection falls in it, and each counting line's crossings in it, per direction and class.
//!
//! `intervals.csv`: `interval,first_frame,last_frame,start_s,end_s,counter,direction,car,bike,
//! pedestrian,total` — interval numbers from 1, frames 1-based inclusive, seconds from the clip's
//! frame rate (empty without one); `counter` is `objects` (direction `all`) or a line's name
//! (directions `positive` and `negative`). Every interval of the clip has its rows, zeros too.

use super::counting::{Direction, LinesReport};
use crate::class::Class;
use crate::pipeline::ObjectRecord;
use crate::{Error, Result};
use std::fmt::Write as _;

/// An interval length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Interval {
    Frames(usize),
    Seconds(f64),
}

impl Interval {
    /// `500` (frames), `500f`, `60s`, `1.5min` / `2m`.
    pub fn parse(text: &str) -> Result<Self> {
        let t = text.trim().to_ascii_lowercase();
        let bad = || {
            Error::Invalid(format!(
                "--interval {text}: expected a number of frames (500) or a duration (60s, 2min), greater than 0"
            ))
        };
        let (num, unit) = match t.find(|c: char| c.is_ascii_alphabetic()) {
            Some(i) => (&t[..i], &t[i..]),
            None => (t.as_str(), "f"),
        };
        let v: f64 = num.trim().parse().map_err(|_| bad())?;
        if !(v.is_finite() && v > 0.0) {
            return Err(bad());
        }
        match unit {
            "f" | "frames" => {
                if v.fract() != 0.0 {
                    return Err(bad());
                }
                Ok(Interval::Frames(v as usize))
            }
            "s" | "sec" => Ok(Interval::Seconds(v)),
            "m" | "min" => Ok(Interval::Seconds(v * 60.0)),
            _ => Err(bad()),
        }
    }

    /// The interval's length in frames (fractional for durations).
    pub fn frames(self, fps: Option<f64>) -> Result<f64> {
        match self {
            Interval::Frames(n) => Ok(n as f64),
            Interval::Seconds(s) => match fps.filter(|f| f.is_finite() && *f > 0.0) {
                Some(f) => Ok(s * f),
                None => Err(Error::Invalid(
                    "--interval in seconds needs the clip's frame rate, which this source does not give: give it in frames, or give the frame rate with --fps".into(),
                )),
            },
        }
    }
}

/// Per class counts of one row.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Row([u32; 3]);

impl Row {
    fn add(&mut self, c: Class) {
        let k = Class::ALL.iter().position(|&x| x == c).unwrap_or(0);
        self.0[k] += 1;
    }
}

/// `intervals.csv` for a run of `frames` frames (see the module docs).
pub fn intervals_csv(
    objects: &[ObjectRecord],
    lines: Option<&LinesReport>,
    frames: usize,
    interval: Interval,
    fps: Option<f64>,
) -> Result<String> {
    let len = interval.frames(fps)?;
    let bin = |frame_idx: usize| (frame_idx as f64 / len).floor() as usize;
    let n = if frames == 0 { 0 } else { bin(frames - 1) + 1 };
    let mut objects_rows = vec![Row::default(); n];
    for o in objects.iter().filter(|o| o.counted()) {
        if let Some(r) = objects_rows.get_mut(bin(o.first_frame_idx)) {
            r.add(o.class);
        }
    }
    let line_list = lines.map(|l| l.lines.as_slice()).unwrap_or(&[]);
    // Per line, per interval: (positive, negative).
    let mut line_rows = vec![vec![(Row::default(), Row::default()); n]; line_list.len()];
    for (li, l) in line_list.iter().enumerate() {
        for c in &l.crossings {
            if let Some(r) = line_rows[li].get_mut(bin(c.frame.saturating_sub(1))) {
                match c.direction {
                    Direction::Positive => r.0.add(c.class),
                    Direction::Negative => r.1.add(c.class),
                }
            }
        }
    }
    let mut s = String::from(
        "interval,first_frame,last_frame,start_s,end_s,counter,direction,car,bike,pedestrian,total\n",
    );
    for k in 0..n {
        // Frames (0-based) f with bin(f) == k.
        let first = (k as f64 * len).ceil() as usize;
        let last = ((((k + 1) as f64) * len).ceil() as usize)
            .min(frames)
            .saturating_sub(1);
        let secs = |f: usize| match fps.filter(|f| *f > 0.0) {
            Some(r) => format!("{:.3}", f as f64 / r),
            None => String::new(),
        };
        let head = format!(
            "{},{},{},{},{}",
            k + 1,
            first + 1,
            last + 1,
            secs(first),
            secs(last + 1)
        );
        let mut row = |counter: &str, dir: &str, r: &Row| {
            let t: u32 = r.0.iter().sum();
            let _ = writeln!(
                s,
                "{head},{counter},{dir},{},{},{},{t}",
                r.0[0], r.0[1], r.0[2]
            );
        };
        row("objects", "all", &objects_rows[k]);
        for (li, l) in line_list.iter().enumerate() {
            row(&l.name, "positive", &line_rows[li][k].0);
            row(&l.name, "negative", &line_rows[li][k].1);
        }
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_frames_and_durations() {
        assert_eq!(Interval::parse("500").unwrap(), Interval::Frames(500));
        assert_eq!(Interval::parse("60s").unwrap(), Interval::Seconds(60.0));
        assert_eq!(Interval::parse("2min").unwrap(), Interval::Seconds(120.0));
        for bad in ["0", "-5", "1.5", "10h", "s", ""] {
            assert!(Interval::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(Interval::Seconds(2.0).frames(Some(25.0)).unwrap(), 50.0);
        assert!(Interval::Seconds(2.0).frames(None).is_err());
    }

    #[test]
    fn every_interval_has_rows_and_frames_cover_the_clip() {
        let csv = intervals_csv(&[], None, 1050, Interval::Frames(500), Some(25.0)).unwrap();
        let rows: Vec<&str> = csv.lines().skip(1).collect();
        assert_eq!(rows.len(), 3);
        assert_eq!(rows[0], "1,1,500,0.000,20.000,objects,all,0,0,0,0");
        assert_eq!(rows[2], "3,1001,1050,40.000,42.000,objects,all,0,0,0,0");
    }
}
