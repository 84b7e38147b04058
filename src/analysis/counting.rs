//! Counting lines: how many objects of each class crossed a segment drawn on the frame, and in
//! which direction.
//!
//! A [`CountingLine`] is a segment from `a` to `b` in pixel coordinates of the frame (x to the
//! right, y down). An object crosses it when the segment between two of its consecutive
//! detected centres (the centre of its box) properly intersects the line's segment:
//!
//! - the two centres lie strictly on opposite sides of the line (a centre exactly on the line
//!   is skipped: the crossing is judged from the last centre strictly on one side to the next
//!   strictly on the other), and
//! - the line's endpoints lie strictly on opposite sides of the object's step (a path through an
//!   endpoint, or passing beyond it, does not cross).
//!
//! **Direction.** With the cross product `(b − a) × (p − a)` of a point `p`, [`Direction::Positive`]
//! is a crossing from a negative to a positive side: from the left-hand side of `a → b` to its
//! right-hand side, as seen on the screen. For a horizontal line with `a` on the left and `b` on
//! the right, positive is downwards; for a vertical line with `a` at the top and `b` at the
//! bottom, positive is leftwards. [`Direction::Negative`] is the other way.
//!
//! **Net crossings.** Each object counts at most once per line, in the direction of its net
//! crossing: its crossings of the segment added up (+1 positive, −1 negative). An object that
//! crosses and comes back counts nothing; one whose centre jitters over the line as it passes
//! (positive, negative, positive) counts once, positive — not as a wrong-way object too. The
//! crossing is dated at the frame of the crossing that made the net one (frame by frame, a
//! count can therefore be taken back when the object crosses back).
//!
//! **Which points.** Only detected centres are used (not the Kalman predictions of frames an
//! object was missed in): the step between two detections on either side of a gap is one step,
//! and the crossing is dated at the frame of the second detection. Groups (merged objects, see
//! [`crate::pipeline::tracker`]) are not counted; a child hidden in a group that comes out on
//! the other side of a line is counted at the frame it is detected again.
//!
//! **Class.** As for the totals, the object's final class (with `classify_after` a class can be
//! revised while the object is tracked; [`LineCounter::observe`] relabels the object's earlier
//! crossings when that happens, so live counts always show the current best class).
//!
//! The counter works frame by frame ([`LineCounter::step`], for live counts while a clip is
//! analysed or played; [`LineCounter::counts_through`] for the counts up to any frame) and over
//! a whole result ([`count_objects`]); both give the same crossings.

use crate::analysis::output::Totals;
use crate::class::Class;
use crate::pipeline::{Counts, ObjectRecord, TrackObservation};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;

/// A counting line: a named segment from `a` to `b`, in pixels of the frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CountingLine {
    /// Its name (unique among the lines of a run). In a file it may be left out: `line1`,
    /// `line2`, … by position.
    #[serde(default)]
    pub name: String,
    /// The endpoints `[x, y]`.
    pub a: (f64, f64),
    pub b: (f64, f64),
}

/// A lines file: `{"lines": [{"name": "north", "a": [x, y], "b": [x, y]}, …]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinesFile {
    pub lines: Vec<CountingLine>,
}

/// The way an object crossed a line (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// From the left-hand side of `a → b` to its right-hand side (as seen on the screen).
    Positive,
    /// From the right-hand side of `a → b` to its left-hand side.
    Negative,
}

impl Direction {
    pub fn name(self) -> &'static str {
        match self {
            Direction::Positive => "positive",
            Direction::Negative => "negative",
        }
    }
}

impl std::fmt::Display for Direction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `(b − a) × (p − a)`: positive on the right-hand side of `a → b` on the screen (y down).
fn orient(a: (f64, f64), b: (f64, f64), p: (f64, f64)) -> f64 {
    (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0)
}

fn sign(v: f64) -> i8 {
    if v > 0.0 {
        1
    } else if v < 0.0 {
        -1
    } else {
        0
    }
}

impl CountingLine {
    pub fn new(name: impl Into<String>, a: (f64, f64), b: (f64, f64)) -> Self {
        Self {
            name: name.into(),
            a,
            b,
        }
    }

    /// Parses `[NAME=]X1,Y1,X2,Y2` (the form of `track --line`); without a name the line is
    /// called `default_name`. The line is validated ([`CountingLine::validate`]).
    pub fn parse(spec: &str, default_name: &str) -> Result<Self> {
        let (name, coords) = match spec.split_once('=') {
            Some((n, c)) => (n.trim(), c),
            None => (default_name, spec),
        };
        let bad = |why: String| {
            Error::Invalid(format!(
                "counting line {spec:?}: {why} (expected [NAME=]X1,Y1,X2,Y2 in pixels, for example north=0,300,768,300)"
            ))
        };
        let parts: Vec<&str> = coords.split(',').map(str::trim).collect();
        if parts.len() != 4 {
            return Err(bad(format!("{} coordinates instead of 4", parts.len())));
        }
        let mut v = [0.0; 4];
        for (slot, p) in v.iter_mut().zip(&parts) {
            *slot = p
                .parse::<f64>()
                .map_err(|_| bad(format!("{p:?} is not a number")))?;
        }
        let line = CountingLine::new(name, (v[0], v[1]), (v[2], v[3]));
        line.validate().map_err(|e| bad(e.to_string()))?;
        Ok(line)
    }

    /// Finite coordinates, distinct endpoints, a non-empty name.
    pub fn validate(&self) -> Result<()> {
        let coords = [self.a.0, self.a.1, self.b.0, self.b.1];
        if coords.iter().any(|v| !v.is_finite()) {
            return Err(Error::Invalid(format!(
                "line {:?}: coordinates must be finite numbers",
                self.name
            )));
        }
        if self.a == self.b {
            return Err(Error::Invalid(format!(
                "line {:?}: its two endpoints are the same point ({}, {})",
                self.name, self.a.0, self.a.1
            )));
        }
        if self.name.trim().is_empty() {
            return Err(Error::Invalid("a counting line needs a name".into()));
        }
        Ok(())
    }

    /// Whether some part of the segment is inside the frame `[0, width] × [0, height]` (a line
    /// wholly outside it can never be crossed by a centre). Endpoints may lie outside.
    pub fn touches_frame(&self, width: usize, height: usize) -> bool {
        // Liang–Barsky clipping of the segment to the frame.
        let (w, h) = (width as f64, height as f64);
        let (dx, dy) = (self.b.0 - self.a.0, self.b.1 - self.a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-dx, self.a.0),
            (dx, w - self.a.0),
            (-dy, self.a.1),
            (dy, h - self.a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return false;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        t0 <= t1
    }

    /// How the step from `p` to `q` crosses the line, if it does (see the module documentation;
    /// `p` and `q` must be strictly on either side for a crossing).
    pub fn crossing(&self, p: (f64, f64), q: (f64, f64)) -> Option<Direction> {
        let (sp, sq) = (
            sign(orient(self.a, self.b, p)),
            sign(orient(self.a, self.b, q)),
        );
        if sp == 0 || sq == 0 || sp == sq {
            return None;
        }
        let (sa, sb) = (sign(orient(p, q, self.a)), sign(orient(p, q, self.b)));
        if sa == 0 || sb == 0 || sa == sb {
            return None;
        }
        Some(if sp < 0 {
            Direction::Positive
        } else {
            Direction::Negative
        })
    }

    /// Which side of the line `p` is on: 1 right-hand (positive), −1 left-hand, 0 on it.
    pub fn side(&self, p: (f64, f64)) -> i8 {
        sign(orient(self.a, self.b, p))
    }
}

/// Names the unnamed lines `line1`, `line2`, … by position, and checks each line and that the
/// names are unique.
pub fn validate_lines(lines: &mut [CountingLine]) -> Result<()> {
    for (i, l) in lines.iter_mut().enumerate() {
        if l.name.trim().is_empty() {
            l.name = format!("line{}", i + 1);
        }
        l.validate()?;
    }
    for (i, l) in lines.iter().enumerate() {
        if lines[..i].iter().any(|o| o.name == l.name) {
            return Err(Error::Invalid(format!(
                "two counting lines are called {:?}: give each its own name",
                l.name
            )));
        }
    }
    Ok(())
}

/// Reads a lines file (`{"lines": [...]}`); unnamed lines are named by position
/// ([`validate_lines`]). A file that does not parse gives [`Error::Parse`] with its line; a
/// line that does not validate, [`Error::Parse`] naming the entry.
pub fn load_lines(path: &Path) -> Result<Vec<CountingLine>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io("reading", path, e))?;
    parse_lines(&text, path)
}

/// [`load_lines`] from text already read (`path` is for the messages).
pub fn parse_lines(text: &str, path: &Path) -> Result<Vec<CountingLine>> {
    let file: LinesFile = serde_json::from_str(text).map_err(|e| Error::Parse {
        path: path.to_path_buf(),
        line: e.line(),
        message: format!("not a lines file ({{\"lines\": [{{\"name\": …, \"a\": [x, y], \"b\": [x, y]}}]}}): {e}"),
    })?;
    let mut lines = file.lines;
    let at = |line: usize, message: String| Error::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    if lines.is_empty() {
        return Err(at(0, "\"lines\" is empty".into()));
    }
    for (i, l) in lines.iter_mut().enumerate() {
        if l.name.trim().is_empty() {
            l.name = format!("line{}", i + 1);
        }
        l.validate()
            .map_err(|e| at(0, format!("lines[{i}]: {e}")))?;
    }
    validate_lines(&mut lines).map_err(|e| at(0, e.to_string()))?;
    Ok(lines)
}

/// One object crossing one line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Crossing {
    /// Index of the line in the counter's lines.
    pub line: usize,
    /// The object's id.
    pub id: u32,
    /// 0-based index of the frame of the detection on the far side.
    pub frame_idx: usize,
    pub class: Class,
    pub direction: Direction,
}

/// Objects counted on one line, per direction and class.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct LineCounts {
    pub positive: Counts,
    pub negative: Counts,
}

impl LineCounts {
    /// Both directions together.
    pub fn total(&self) -> Counts {
        Counts {
            car: self.positive.car + self.negative.car,
            bike: self.positive.bike + self.negative.bike,
            pedestrian: self.positive.pedestrian + self.negative.pedestrian,
        }
    }

    fn add(&mut self, c: &Crossing) {
        match c.direction {
            Direction::Positive => self.positive.add(c.class),
            Direction::Negative => self.negative.add(c.class),
        }
    }
}

/// What the counter knows of one object on one line.
#[derive(Debug, Clone, Copy)]
struct Side {
    /// The last detected centre strictly on one side of the line.
    last: (f64, f64),
    /// The crossings of the segment so far, added up (+1 positive, −1 negative), within −1..=1.
    net: i8,
}

/// Counts crossings of a set of lines, frame by frame.
#[derive(Debug, Clone, Default)]
pub struct LineCounter {
    lines: Vec<CountingLine>,
    state: HashMap<(usize, u32), Side>,
    classes: HashMap<u32, Class>,
    events: Vec<Crossing>,
}

impl LineCounter {
    /// A counter for these lines (assumed valid: see [`validate_lines`]).
    pub fn new(lines: Vec<CountingLine>) -> Self {
        Self {
            lines,
            ..Self::default()
        }
    }

    pub fn lines(&self) -> &[CountingLine] {
        &self.lines
    }

    /// Forgets every object and crossing (for a new run), keeping the lines.
    pub fn reset(&mut self) {
        self.state.clear();
        self.classes.clear();
        self.events.clear();
    }

    /// One frame of tracking results: every detected object that is not a group, in id order
    /// (tentative objects left out).
    /// Frames must come in order (the counter keeps each object's last centre).
    pub fn step(&mut self, frame_idx: usize, objects: &[TrackObservation]) {
        let mut seen: Vec<&TrackObservation> = objects
            .iter()
            .filter(|o| o.detected && !o.is_group && o.confirmed)
            .collect();
        seen.sort_by_key(|o| o.id);
        for o in seen {
            self.observe(frame_idx, o.id, o.class, o.bbox.center());
        }
    }

    /// One detected centre of object `id`, of class `class` (its class as of this frame).
    pub fn observe(&mut self, frame_idx: usize, id: u32, class: Class, centre: (f64, f64)) {
        if !(centre.0.is_finite() && centre.1.is_finite()) {
            return;
        }
        if self.classes.insert(id, class).is_some_and(|c| c != class) {
            for e in self.events.iter_mut().filter(|e| e.id == id) {
                e.class = class;
            }
        }
        for (li, line) in self.lines.iter().enumerate() {
            let s = line.side(centre);
            if s == 0 {
                continue;
            }
            let Some(st) = self.state.get_mut(&(li, id)) else {
                self.state.insert(
                    (li, id),
                    Side {
                        last: centre,
                        net: 0,
                    },
                );
                continue;
            };
            if let Some(direction) = line.crossing(st.last, centre) {
                st.net = (st.net
                    + match direction {
                        Direction::Positive => 1,
                        Direction::Negative => -1,
                    })
                .clamp(-1, 1);
                // The object's one crossing of this line follows its net.
                self.events.retain(|e| !(e.line == li && e.id == id));
                if st.net != 0 {
                    self.events.push(Crossing {
                        line: li,
                        id,
                        frame_idx,
                        class,
                        direction,
                    });
                }
            }
            st.last = centre;
        }
    }

    /// Every crossing so far, in the order found (by frame, then object id).
    pub fn events(&self) -> &[Crossing] {
        &self.events
    }

    /// The counts of each line (in the order of [`LineCounter::lines`]) so far.
    pub fn counts(&self) -> Vec<LineCounts> {
        self.counts_through(usize::MAX)
    }

    /// The counts of each line from the crossings up to and including frame `frame_idx`
    /// (0-based): what to show when the viewer is at that frame.
    pub fn counts_through(&self, frame_idx: usize) -> Vec<LineCounts> {
        let mut out = vec![LineCounts::default(); self.lines.len()];
        for e in self.events.iter().filter(|e| e.frame_idx <= frame_idx) {
            if let Some(c) = out.get_mut(e.line) {
                c.add(e);
            }
        }
        out
    }

    /// Relabels every crossing with its object's class as `class_of` gives it (for example the
    /// final classes of a finished run).
    pub fn relabel(&mut self, class_of: impl Fn(u32) -> Option<Class>) {
        for e in &mut self.events {
            if let Some(c) = class_of(e.id) {
                e.class = c;
            }
        }
    }
}

/// The crossings of a whole result: each object's detected centres, frame by frame, with its
/// final class, for the objects counted (confirmed, not groups). The same crossings as
/// [`LineCounter::step`] over the run's frames, except with tentative objects
/// (`confirm_hits` above 1): frame by frame, an object's crossings before its confirmation are
/// not seen (it is not known yet that it will be confirmed), here they are.
pub fn count_objects(lines: &[CountingLine], objects: &[ObjectRecord]) -> LineCounter {
    let mut points: Vec<(usize, u32, Class, (f64, f64))> = objects
        .iter()
        .filter(|r| r.counted())
        .flat_map(|r| {
            r.trajectory
                .iter()
                .filter(|p| p.detected)
                .map(move |p| (p.frame_idx, r.id, r.class, (p.x, p.y)))
        })
        .collect();
    points.sort_by_key(|&(f, id, _, _)| (f, id));
    let mut counter = LineCounter::new(lines.to_vec());
    for (f, id, class, c) in points {
        counter.observe(f, id, class, c);
    }
    counter
}

/// One crossing in `lines.json` (1-based frame).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CrossingOut {
    pub id: u32,
    pub frame: usize,
    pub class: Class,
    pub direction: Direction,
}

/// One line in `lines.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LineReport {
    pub name: String,
    pub a: (f64, f64),
    pub b: (f64, f64),
    pub positive: Totals,
    pub negative: Totals,
    pub total: Totals,
    pub crossings: Vec<CrossingOut>,
}

/// The whole of `lines.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinesReport {
    pub source: String,
    pub frames: usize,
    /// What `positive` means, in words.
    pub positive_means: String,
    pub lines: Vec<LineReport>,
}

/// What [`Direction::Positive`] means, as written in `lines.json`.
pub const POSITIVE_MEANS: &str = "from the left-hand side of a->b to its right-hand side as seen on the screen (cross product (b-a)x(p-a) from negative to positive, y down): downwards for a line drawn left to right, leftwards for a line drawn top to bottom";

impl LinesReport {
    pub fn new(source: String, frames: usize, counter: &LineCounter) -> Self {
        let counts = counter.counts();
        let lines = counter
            .lines()
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let c = counts.get(i).copied().unwrap_or_default();
                LineReport {
                    name: l.name.clone(),
                    a: l.a,
                    b: l.b,
                    positive: c.positive.into(),
                    negative: c.negative.into(),
                    total: c.total().into(),
                    crossings: counter
                        .events()
                        .iter()
                        .filter(|e| e.line == i)
                        .map(|e| CrossingOut {
                            id: e.id,
                            frame: e.frame_idx + 1,
                            class: e.class,
                            direction: e.direction,
                        })
                        .collect(),
                }
            })
            .collect();
        Self {
            source,
            frames,
            positive_means: POSITIVE_MEANS.into(),
            lines,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn h_line() -> CountingLine {
        // Horizontal, drawn left to right: positive is downwards.
        CountingLine::new("h", (100.0, 100.0), (200.0, 100.0))
    }

    fn run(line: &CountingLine, path: &[(f64, f64)]) -> Vec<(usize, Direction)> {
        let mut c = LineCounter::new(vec![line.clone()]);
        for (k, &p) in path.iter().enumerate() {
            c.observe(k, 7, Class::Car, p);
        }
        c.events()
            .iter()
            .map(|e| (e.frame_idx, e.direction))
            .collect()
    }

    #[test]
    fn a_crossing_is_found_with_its_direction_and_frame() {
        let l = h_line();
        let down = [(150.0, 80.0), (150.0, 95.0), (150.0, 105.0), (150.0, 120.0)];
        assert_eq!(run(&l, &down), vec![(2, Direction::Positive)]);
        let up: Vec<_> = down.iter().rev().copied().collect();
        assert_eq!(run(&l, &up), vec![(2, Direction::Negative)]);
        // Vertical line drawn top to bottom: moving right is negative, left is positive.
        let v = CountingLine::new("v", (50.0, 0.0), (50.0, 100.0));
        assert_eq!(
            run(&v, &[(40.0, 50.0), (60.0, 50.0)]),
            vec![(1, Direction::Negative)]
        );
        assert_eq!(
            run(&v, &[(60.0, 50.0), (40.0, 50.0)]),
            vec![(1, Direction::Positive)]
        );
        // Diagonal step through the middle.
        assert_eq!(
            run(&l, &[(120.0, 90.0), (180.0, 110.0)]),
            vec![(1, Direction::Positive)]
        );
    }

    #[test]
    fn passing_beyond_or_through_an_endpoint_does_not_count() {
        let l = h_line();
        // Beyond the segment's end.
        assert!(run(&l, &[(210.0, 90.0), (210.0, 110.0)]).is_empty());
        assert!(run(&l, &[(99.0, 90.0), (99.0, 110.0)]).is_empty());
        // Exactly through an endpoint: touching, not a proper intersection.
        assert!(run(&l, &[(200.0, 90.0), (200.0, 110.0)]).is_empty());
        assert!(run(&l, &[(90.0, 90.0), (110.0, 110.0)]).is_empty());
        // Just inside the endpoint counts.
        assert_eq!(run(&l, &[(199.9, 90.0), (199.9, 110.0)]).len(), 1);
    }

    #[test]
    fn parallel_and_on_the_line_paths_do_not_count() {
        let l = h_line();
        // Parallel, above it.
        assert!(run(&l, &[(50.0, 90.0), (150.0, 90.0), (250.0, 90.0)]).is_empty());
        // Along the line itself (collinear): never strictly on a side.
        assert!(run(&l, &[(50.0, 100.0), (150.0, 100.0), (250.0, 100.0)]).is_empty());
        // Touching the line and going back.
        assert!(run(&l, &[(150.0, 90.0), (150.0, 100.0), (150.0, 90.0)]).is_empty());
        // Stepping onto the line, then over it: one crossing, dated when it is over.
        assert_eq!(
            run(&l, &[(150.0, 90.0), (150.0, 100.0), (150.0, 110.0)]),
            vec![(2, Direction::Positive)]
        );
    }

    #[test]
    fn back_and_forth_counts_the_net_crossing_once() {
        let l = h_line();
        // Jitter over the line as an object passes it: once, positive, at the last crossing.
        let zigzag = [
            (150.0, 90.0),
            (150.0, 110.0),
            (150.0, 90.0),
            (150.0, 110.0),
            (150.0, 90.0),
            (150.0, 110.0),
        ];
        assert_eq!(run(&l, &zigzag), vec![(5, Direction::Positive)]);
        // Over and back: nothing.
        assert_eq!(run(&l, &zigzag[..5]), vec![]);
        // A car on a one-way road whose centre wobbles at the line: one positive, no wrong way.
        let wobble = [
            (150.0, 80.0),
            (150.0, 99.0),
            (150.0, 101.0),
            (150.0, 99.5),
            (150.0, 102.0),
            (150.0, 120.0),
        ];
        assert_eq!(run(&l, &wobble), vec![(4, Direction::Positive)]);
        // Through it, around its end and through it again the same way: once negative.
        let around = [
            (150.0, 110.0),
            (150.0, 90.0),
            (300.0, 90.0),
            (300.0, 110.0),
            (150.0, 110.0),
            (150.0, 90.0),
        ];
        assert_eq!(run(&l, &around), vec![(5, Direction::Negative)], "{:?}", l);
    }

    #[test]
    fn counts_per_class_direction_and_frame_and_class_revisions() {
        let lines = vec![
            h_line(),
            CountingLine::new("v", (150.0, 0.0), (150.0, 300.0)),
        ];
        let mut c = LineCounter::new(lines);
        // Object 1 (car) crosses h downwards at frame 1 and v leftwards at frame 2.
        c.observe(0, 1, Class::Car, (160.0, 90.0));
        c.observe(1, 1, Class::Car, (160.0, 110.0));
        c.observe(2, 1, Class::Car, (140.0, 110.0));
        // Object 2 (pedestrian) crosses h upwards at frame 3.
        c.observe(2, 2, Class::Pedestrian, (120.0, 120.0));
        c.observe(3, 2, Class::Pedestrian, (120.0, 80.0));
        let all = c.counts();
        assert_eq!(all[0].positive.car, 1);
        assert_eq!(all[0].negative.pedestrian, 1);
        assert_eq!(all[0].total().total(), 2);
        assert_eq!(all[1].positive.car, 1);
        assert_eq!(c.counts_through(1)[0].total().total(), 1);
        assert_eq!(c.counts_through(1)[1].total().total(), 0);
        assert_eq!(c.counts_through(0)[0].total().total(), 0);
        // Object 1's class is revised to bike: its crossings follow.
        c.observe(4, 1, Class::Bike, (140.0, 111.0));
        let all = c.counts();
        assert_eq!((all[0].positive.car, all[0].positive.bike), (0, 1));
        c.relabel(|id| (id == 2).then_some(Class::Car));
        assert_eq!(c.counts()[0].negative.car, 1);
    }

    #[test]
    fn whole_result_and_frame_by_frame_agree_and_groups_and_gaps_are_handled() {
        use crate::geometry::BBox;
        use crate::pipeline::tracker::TrajectoryPoint;
        let pt = |f: usize, x: f64, y: f64, detected: bool| TrajectoryPoint {
            frame_idx: f,
            x,
            y,
            detected,
        };
        let rec =
            |id: u32, class: Class, is_group: bool, traj: Vec<TrajectoryPoint>| ObjectRecord {
                id,
                class,
                first_frame_idx: traj[0].frame_idx,
                last_frame_idx: traj[traj.len() - 1].frame_idx,
                first_bbox: BBox::new(0.0, 0.0, 1.0, 1.0),
                trajectory: traj,
                is_group,
                children: vec![],
                parents: vec![],
                links: vec![],
                confirmed: true,
                aliases: vec![],
                linked: vec![],
                same_blob_as: None,
                blob_mates: vec![],
            };
        let objects = vec![
            // Crosses during a gap: the predicted point is ignored, counted at frame 3.
            rec(
                1,
                Class::Car,
                false,
                vec![
                    pt(0, 150.0, 80.0, true),
                    pt(1, 150.0, 90.0, true),
                    pt(2, 150.0, 105.0, false),
                    pt(3, 150.0, 120.0, true),
                ],
            ),
            // A group crossing is not counted.
            rec(
                2,
                Class::Car,
                true,
                vec![pt(0, 160.0, 80.0, true), pt(1, 160.0, 120.0, true)],
            ),
        ];
        let lines = vec![h_line()];
        let whole = count_objects(&lines, &objects);
        assert_eq!(
            whole.events(),
            &[Crossing {
                line: 0,
                id: 1,
                frame_idx: 3,
                class: Class::Car,
                direction: Direction::Positive
            }]
        );
        let report = LinesReport::new("x".into(), 4, &whole);
        assert_eq!(report.lines[0].crossings[0].frame, 4, "1-based in the file");
        assert_eq!(report.lines[0].positive.car, 1);
        assert_eq!(report.lines[0].total.total, 1);
    }

    #[test]
    fn parsing_and_validation_give_clear_errors() {
        let l = CountingLine::parse("north=0,300,768,300", "line1").unwrap();
        assert_eq!(l, CountingLine::new("north", (0.0, 300.0), (768.0, 300.0)));
        let l = CountingLine::parse(" 1.5, -2 ,3,4", "line2").unwrap();
        assert_eq!(l, CountingLine::new("line2", (1.5, -2.0), (3.0, 4.0)));
        for (bad, why) in [
            ("1,2,3", "3 coordinates"),
            ("1,2,3,4,5", "5 coordinates"),
            ("a,2,3,4", "\"a\" is not a number"),
            ("1,2,1,2", "same point"),
            ("nan,2,3,4", "finite"),
            ("1,inf,3,4", "finite"),
            ("=1,2,3,4", "needs a name"),
            ("", "1 coordinates"),
        ] {
            let e = CountingLine::parse(bad, "line1").unwrap_err().to_string();
            assert!(e.contains(why), "{bad:?}: {e}");
            assert!(e.contains("[NAME=]X1,Y1,X2,Y2"), "{e}");
        }
        let mut two = vec![
            CountingLine::new("x", (0.0, 0.0), (1.0, 1.0)),
            CountingLine::new("x", (0.0, 0.0), (2.0, 1.0)),
        ];
        assert!(validate_lines(&mut two)
            .unwrap_err()
            .to_string()
            .contains("two counting lines are called \"x\""));
        let mut unnamed = vec![
            CountingLine::new("", (0.0, 0.0), (1.0, 1.0)),
            CountingLine::new("b", (0.0, 0.0), (2.0, 1.0)),
        ];
        validate_lines(&mut unnamed).unwrap();
        assert_eq!(unnamed[0].name, "line1");
    }

    #[test]
    fn lines_files_parse_or_say_where_they_are_wrong() {
        let p = Path::new("lines.json");
        let ok = parse_lines(
            r#"{"lines": [{"name": "north", "a": [0, 300], "b": [768, 300.5]}, {"a": [1, 1], "b": [2, 2]}]}"#,
            p,
        )
        .unwrap();
        assert_eq!(ok[0].b, (768.0, 300.5));
        assert_eq!(ok[1].name, "line2");
        let err = |text: &str| parse_lines(text, p).unwrap_err().to_string();
        let e = err("{\"lines\": [\n  {\"name\": \"n\", \"a\": [0, 1], \"b\": [2]}\n]}");
        assert!(e.starts_with("lines.json:2:"), "{e}");
        let e = err("{\"lines\": [\n{\"name\": \"n\",\n \"a\": [0, 1], \"b\": [2, 3], \"c\": 1}]}");
        assert!(
            e.starts_with("lines.json:3:") && e.contains("unknown field"),
            "{e}"
        );
        let e = err("{\"lines\": [{\"a\": [0, 1e999], \"b\": [2, 3]}]}");
        assert!(e.starts_with("lines.json:1:"), "{e}");
        let e = err(r#"{"lines": [{"name": "n", "a": [0, 1], "b": [0, 1]}]}"#);
        assert!(e.contains("lines[0]") && e.contains("same point"), "{e}");
        let e = err(r#"{"lines": []}"#);
        assert!(e.contains("empty"), "{e}");
        let e = err(
            r#"{"lines": [{"name": "n", "a": [0, 1], "b": [2, 1]}, {"name": "n", "a": [0, 1], "b": [3, 1]}]}"#,
        );
        assert!(e.contains("two counting lines"), "{e}");
        let e = load_lines(Path::new("/nonexistent/lines.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("reading /nonexistent/lines.json"), "{e}");
    }

    #[test]
    fn touches_frame_accepts_lines_reaching_into_the_frame() {
        let l = |a: (f64, f64), b: (f64, f64)| CountingLine::new("l", a, b);
        assert!(l((10.0, 10.0), (20.0, 20.0)).touches_frame(100, 100));
        assert!(l((-50.0, 50.0), (150.0, 50.0)).touches_frame(100, 100));
        assert!(l((-50.0, -10.0), (150.0, 200.0)).touches_frame(100, 100));
        assert!(!l((-50.0, -10.0), (-1.0, 200.0)).touches_frame(100, 100));
        assert!(!l((200.0, 10.0), (300.0, 10.0)).touches_frame(100, 100));
        assert!(!l((0.0, -5.0), (100.0, -5.0)).touches_frame(100, 100));
        assert!(l((0.0, 0.0), (100.0, 0.0)).touches_frame(100, 100));
    }
}
