//! Counting lines in the app: drawn on the view (the line tool), counted live per class and
//! direction up to the frame on screen, saved and loaded as lines files, exported as `lines.json`
//! (the same file as `track --line`).

use super::clip::Clip;
use super::command::Command;
pub use super::command::LineCmd;
use super::paint::{tag, Mapping, TagStyle};
use super::theme;
use egui::{Color32, Pos2, Stroke, Vec2};

use trafficscope::analysis::counting::{self, CountingLine, LineCounter, LinesFile, LinesReport};

/// The lines of the open clip, the tool state and the live counter.
#[derive(Default)]
pub struct LinesState {
    pub tool: bool,
    pub lines: Vec<CountingLine>,
    /// Increases when the lines change.
    revision: u64,
    /// The line being drawn: start and current end, image pixels.
    pub drawing: Option<(Pos2, Pos2)>,
    /// (generation, lines revision, frames counted) and the counter.
    counter: Option<((u64, u64), usize, LineCounter)>,
    pub message: Option<String>,
}

impl LinesState {
    /// Whether the side panel shows the lines' section: the tool is on, there are lines, or
    /// something was done with them (removing the last line keeps Load… at hand).
    pub fn in_use(&self) -> bool {
        self.tool || !self.lines.is_empty() || self.message.is_some()
    }

    /// The counter over the analysed frames (brought up to date incrementally).
    pub fn counter(&mut self, clip: &Clip) -> &LineCounter {
        let key = (clip.generation, self.revision);
        let done = clip.store.frames_done().min(clip.store.records.len());
        let stale = !matches!(&self.counter, Some((k, n, _)) if *k == key && *n <= done);
        if stale {
            self.counter = Some((key, 0, LineCounter::new(self.lines.clone())));
        }
        if let Some((_, n, c)) = self.counter.as_mut() {
            for r in &clip.store.records[*n..done] {
                c.step(r.frame_idx, &r.objects);
            }
            *n = done;
            // Counting follows each object's final class.
            c.relabel(|id| clip.store.objects.get(&id).map(|o| o.class));
        }
        match &self.counter {
            Some((_, _, c)) => c,
            None => unreachable_counter(),
        }
    }

    pub fn changed(&mut self) {
        self.revision += 1;
        self.counter = None;
    }
}

fn unreachable_counter() -> &'static LineCounter {
    static EMPTY: std::sync::OnceLock<LineCounter> = std::sync::OnceLock::new();
    EMPTY.get_or_init(LineCounter::default)
}

fn next_name(lines: &[CountingLine]) -> String {
    (1..)
        .map(|i| format!("line{i}"))
        .find(|n| lines.iter().all(|l| &l.name != n))
        .unwrap_or_else(|| "line".into())
}

/// Applies one command (the dialogs aside: they are asked for by the command module).
pub fn apply(
    st: &mut LinesState,
    clip: Option<&Clip>,
    notices: &mut crate::app::notices::Notices,
    cmd: LineCmd,
) {
    let size = clip.map(|c| (c.info.width, c.info.height));
    let result: Result<Option<String>, String> = match cmd {
        LineCmd::ToggleTool => {
            st.tool = !st.tool;
            st.drawing = None;
            Ok(None)
        }
        LineCmd::Add { a, b } => {
            let line = CountingLine::new(next_name(&st.lines), a, b);
            let mut all = st.lines.clone();
            all.push(line.clone());
            match counting::validate_lines(&mut all) {
                Ok(()) => {
                    st.lines = all;
                    st.changed();
                    Ok(Some(format!("added {}", line.name)))
                }
                Err(e) => Err(e.to_string()),
            }
        }
        LineCmd::Remove(i) => {
            if i < st.lines.len() {
                let l = st.lines.remove(i);
                st.changed();
                Ok(Some(format!("removed {}", l.name)))
            } else {
                Ok(None)
            }
        }
        LineCmd::Clear => {
            st.lines.clear();
            st.changed();
            Ok(Some("removed every line".into()))
        }
        LineCmd::Load(_) | LineCmd::Save(_) | LineCmd::Export(_) => line_files(st, clip, size, cmd),
        LineCmd::LoadDialog | LineCmd::SaveDialog | LineCmd::ExportDialog => return,
    };
    match result {
        Ok(Some(m)) => st.message = Some(m),
        Ok(None) => {}
        Err(e) => notices.error("lines", format!("Counting lines: {e}")),
    }
}

/// The lines of a `lines.json` the app or `track --line` exported (its counts left aside), read
/// as a lines file; `None` when it is not one.
fn from_export(path: &std::path::Path) -> Option<Vec<CountingLine>> {
    let text = std::fs::read_to_string(path).ok()?;
    let report: counting::LinesReport = serde_json::from_str(&text).ok()?;
    let lines: Vec<serde_json::Value> = report
        .lines
        .iter()
        .map(|l| serde_json::json!({"name": l.name, "a": [l.a.0, l.a.1], "b": [l.b.0, l.b.1]}))
        .collect();
    let file = serde_json::json!({ "lines": lines }).to_string();
    counting::parse_lines(&file, path).ok()
}

/// Lines files in and out: load and save the lines, export `lines.json` with the counts.
fn line_files(
    st: &mut LinesState,
    clip: Option<&Clip>,
    size: Option<(usize, usize)>,
    cmd: LineCmd,
) -> Result<Option<String>, String> {
    match cmd {
        LineCmd::Load(p) => match counting::load_lines(&p).or_else(|e| from_export(&p).ok_or(e)) {
            Ok(lines) => {
                let outside: Vec<&str> = match size {
                    Some((w, h)) => lines
                        .iter()
                        .filter(|l| !l.touches_frame(w, h))
                        .map(|l| l.name.as_str())
                        .collect(),
                    None => Vec::new(),
                };
                if outside.is_empty() {
                    let n = lines.len();
                    st.lines = lines;
                    st.changed();
                    Ok(Some(format!("loaded {n} line(s) from {}", p.display())))
                } else {
                    Err(format!(
                        "{}: line(s) {} lie outside the frame",
                        p.display(),
                        outside.join(", ")
                    ))
                }
            }
            Err(e) => Err(e.to_string()),
        },
        LineCmd::Save(p) => {
            let file = LinesFile {
                lines: st.lines.clone(),
            };
            super::dialogs::write_json(&p, &file)
                .map(|()| Some(format!("saved the lines to {}", p.display())))
        }
        LineCmd::Export(p) => match clip {
            Some(clip) => {
                let counter = st.counter(clip).clone();
                let report = LinesReport::new(
                    clip.path.display().to_string(),
                    clip.store.frames_done(),
                    &counter,
                );
                super::dialogs::write_json(&p, &report)
                    .map(|()| Some(format!("wrote {}", p.display())))
            }
            None => Ok(None),
        },
        _ => Ok(None),
    }
}

/// Pointer input of the line tool: a drag draws a line.
pub fn view_input(st: &mut LinesState, response: &egui::Response, m: &Mapping) -> Vec<Command> {
    let mut cmds = Vec::new();
    if let Some((a, q)) = super::paint::drag_ends(response, m, &mut st.drawing) {
        if a.distance(q) >= 3.0 {
            cmds.push(Command::Lines(LineCmd::Add {
                a: (f64::from(a.x), f64::from(a.y)),
                b: (f64::from(q.x), f64::from(q.y)),
            }));
        }
    }
    cmds
}

/// Draws the lines with their names, their `+` side and the counts up to `frame_idx`.
pub fn draw(
    st: &mut LinesState,
    clip: &Clip,
    painter: &egui::Painter,
    m: &Mapping,
    frame_idx: usize,
) {
    if st.lines.is_empty() && st.drawing.is_none() {
        return;
    }
    let counts = st.counter(clip).counts_through(frame_idx);
    let st = &*st;
    let pt = |p: (f64, f64)| m.image_rect.min + Vec2::new(p.0 as f32, p.1 as f32) * m.scale;
    let font = egui::FontId::proportional(13.0);
    for (i, l) in st.lines.iter().enumerate() {
        let (a, b) = (pt(l.a), pt(l.b));
        painter.line_segment([a, b], Stroke::new(3.0, Color32::BLACK));
        painter.line_segment([a, b], Stroke::new(2.0, theme::LINE));
        painter.circle_filled(a, 3.5, theme::LINE);
        painter.circle_filled(b, 3.5, theme::LINE);
        // The positive side: a tick and "+" on the right-hand side of a -> b (y down).
        let mid = a + (b - a) * 0.5;
        let d = (b - a).normalized();
        let right = Vec2::new(-d.y, d.x);
        painter.line_segment([mid, mid + right * 10.0], Stroke::new(2.0, theme::LINE));
        painter.text(
            mid + right * 16.0,
            egui::Align2::CENTER_CENTER,
            "+",
            font.clone(),
            theme::LINE,
        );
        let c = counts.get(i).copied().unwrap_or_default();
        let text = format!(
            "{}  +{} / -{}  (car {} bike {} ped {})",
            l.name,
            c.positive.total(),
            c.negative.total(),
            c.total().car,
            c.total().bike,
            c.total().pedestrian
        );
        let style = TagStyle {
            rounding: 3.0,
            pad: Vec2::new(6.0, 2.0),
            ..TagStyle::on(theme::LINE, font.clone())
        };
        tag(painter, text, &style, |size| label_spot(mid, right, size));
    }
    if let Some((a, b)) = st.drawing {
        let (a, b) = (
            pt((f64::from(a.x), f64::from(a.y))),
            pt((f64::from(b.x), f64::from(b.y))),
        );
        painter.line_segment([a, b], Stroke::new(2.0, theme::SELECTED));
    }
}

/// Where a line's name and counts go (the top-left corner of a tag of `size`): wholly on its
/// negative side, `LABEL_GAP` points from the line, its middle opposite the line's middle
/// `mid` (`right` the unit normal towards the `+` side). Centred on a point beside the line, a
/// tag wider than that gap covered the line and its `+` (a vertical line hid both).
fn label_spot(mid: Pos2, right: Vec2, size: Vec2) -> Pos2 {
    // How far the tag reaches along `right` from its centre.
    let reach = (right.x.abs() * size.x + right.y.abs() * size.y) * 0.5;
    mid - right * (LABEL_GAP + reach) - size * 0.5
}

/// The gap between a line and its tag, in points.
const LABEL_GAP: f32 = 6.0;

fn counts_row(ui: &mut egui::Ui, name: &str, c: &trafficscope::pipeline::Counts) {
    ui.label(name);
    ui.label(c.car.to_string());
    ui.label(c.bike.to_string());
    ui.label(c.pedestrian.to_string());
    ui.end_row();
}

/// The counting-lines section of the side panel.
pub fn panel_ui(st: &mut LinesState, clip: &Clip, ui: &mut egui::Ui, out: &mut Vec<Command>) {
    let mut cmds = Vec::new();
    let k = clip.time.frame_idx;
    let (now, all) = {
        let c = st.counter(clip);
        (c.counts_through(k), c.counts())
    };
    let st = &*st;
    ui.heading("Counting lines");
    ui.horizontal_wrapped(|ui| {
        if ui
            .selectable_label(st.tool, "Draw a line (Shift+L)")
            .on_hover_text("then drag on the frame")
            .clicked()
        {
            cmds.push(LineCmd::ToggleTool);
        }
        if ui.button("Load…").clicked() {
            cmds.push(LineCmd::LoadDialog);
        }
        if ui
            .add_enabled(!st.lines.is_empty(), egui::Button::new("Save…"))
            .clicked()
        {
            cmds.push(LineCmd::SaveDialog);
        }
        if ui
            .add_enabled(
                !st.lines.is_empty(),
                egui::Button::new("Export lines.json…"),
            )
            .clicked()
        {
            cmds.push(LineCmd::ExportDialog);
        }
    });
    if st.lines.is_empty() {
        ui.weak("No lines. Objects crossing a line are counted per class and direction.");
    }
    for (i, l) in st.lines.iter().enumerate() {
        let (c, t) = (
            now.get(i).copied().unwrap_or_default(),
            all.get(i).copied().unwrap_or_default(),
        );
        ui.horizontal(|ui| {
            ui.strong(&l.name);
            ui.weak(format!(
                "({:.0},{:.0}) to ({:.0},{:.0})",
                l.a.0, l.a.1, l.b.0, l.b.1
            ));
            if ui.small_button("Remove").clicked() {
                cmds.push(LineCmd::Remove(i));
            }
        });
        egui::Grid::new(("line_counts", i))
            .num_columns(4)
            .show(ui, |ui| {
                ui.label("");
                ui.label("cars");
                ui.label("bikes");
                ui.label("peds");
                ui.end_row();
                counts_row(ui, "+ so far", &c.positive);
                counts_row(ui, "- so far", &c.negative);
                counts_row(ui, "+ whole clip", &t.positive);
                counts_row(ui, "- whole clip", &t.negative);
            });
    }
    if st.lines.len() > 1 && ui.button("Remove all").clicked() {
        cmds.push(LineCmd::Clear);
    }
    if let Some(m) = &st.message {
        ui.weak(m.clone());
    }
    ui.separator();
    out.extend(cmds.into_iter().map(Command::Lines));
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui::Rect;

    /// The tag of a line drawn in any direction leaves the line and its `+` in sight.
    #[test]
    fn a_lines_tag_covers_neither_the_line_nor_its_plus() {
        let size = Vec2::new(230.0, 18.0);
        for deg in (0..360).step_by(15) {
            let t = (deg as f32).to_radians();
            let (a, b) = (
                Pos2::new(400.0, 300.0),
                Pos2::new(400.0, 300.0) + Vec2::angled(t) * 200.0,
            );
            let mid = a + (b - a) * 0.5;
            let d = (b - a).normalized();
            let right = Vec2::new(-d.y, d.x);
            let r = Rect::from_min_size(label_spot(mid, right, size), size);
            assert!(!r.contains(mid + right * 16.0), "{deg}°: the + is covered");
            for k in 0..=100 {
                let p = a + (b - a) * (k as f32 / 100.0);
                assert!(!r.contains(p), "{deg}°: the line is covered at {p:?}");
            }
            // Opposite the line's middle, and near it.
            assert!((r.center() - mid).dot(d).abs() < 0.5, "{deg}°: {r:?}");
            let nearest = [
                r.left_top(),
                r.right_top(),
                r.left_bottom(),
                r.right_bottom(),
            ]
            .into_iter()
            .map(|c| (c - mid).dot(-right))
            .fold(f32::INFINITY, f32::min);
            assert!(
                (nearest - LABEL_GAP).abs() < 0.5,
                "{deg}°: {nearest} from the line"
            );
        }
    }
}
