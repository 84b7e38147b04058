//! The review queue: a batch's results (`trafficscope batch --out DIR`) clip by clip. The panel
//! lists the clips of the batch's summary — name, status, objects counted, score — with the
//! current one highlighted; a click opens a clip, Next / Previous (Page Down / Page Up) step
//! through them, failed clips skipped unless asked. Opening a clip (in the command module) loads
//! its results as the results under review, its ground truth and its lines, with the parameters
//! it was run with.

use super::command::{Command, QueueCmd};
use super::theme;
use std::path::Path;
use trafficscope::experiment::batch::review::{Review, ReviewClip};
use trafficscope::experiment::batch::summary::Status;
use trafficscope::labelling::project::absolute;

/// The batch under review.
pub struct QueueState {
    pub review: Option<Review>,
    /// The position of the clip opened last.
    pub current: Option<usize>,
    /// Next / Previous pass over failed clips.
    pub skip_failed: bool,
    /// The panel is shown.
    pub open: bool,
}

impl Default for QueueState {
    fn default() -> Self {
        Self {
            review: None,
            current: None,
            skip_failed: true,
            open: true,
        }
    }
}

impl QueueState {
    /// The clip at a position.
    pub fn clip(&self, i: usize) -> Option<&ReviewClip> {
        self.review.as_ref().and_then(|r| r.clips.get(i))
    }

    /// The clip to open first: the first that did not fail (when they are skipped), else the
    /// first.
    pub fn first(&self) -> Option<usize> {
        let clips = &self.review.as_ref()?.clips;
        let usable = |c: &ReviewClip| !(self.skip_failed && c.status == Status::Failed);
        clips
            .iter()
            .position(usable)
            .or((!clips.is_empty()).then_some(0))
    }

    /// The next (or previous) clip from the current one, failed clips passed over when they
    /// are skipped; None at the end.
    pub fn step(&self, forward: bool) -> Option<usize> {
        let clips = &self.review.as_ref()?.clips;
        let usable = |i: &usize| {
            clips
                .get(*i)
                .is_some_and(|c| !(self.skip_failed && c.status == Status::Failed))
        };
        match (self.current, forward) {
            (None, _) => self.first(),
            (Some(k), true) => (k + 1..clips.len()).find(usable),
            (Some(k), false) => (0..k).rev().find(usable),
        }
    }
}

/// "12" (objects), "0.612" (MOTA; else "F1 0.850", the detection F1), for a row.
fn counts_and_score(c: &ReviewClip) -> (String, String) {
    let Some(r) = &c.result else {
        return (String::new(), String::new());
    };
    let score = match r.scores {
        Some(s) => match s.mota {
            Some(m) => format!("{m:.3}"),
            None => format!("F1 {:.3}", s.detection_f1),
        },
        None => String::new(),
    };
    (r.counts.total().to_string(), score)
}

/// A clip's status as the panel's count says it: a clip the last `batch` left as it was (up
/// to date, "skipped" in `summary.csv`) is done, like one it ran ("skipped" beside the panel's
/// "2 done" and its "Skip failed clips" read as if it had been left out).
pub fn status_name(s: Status) -> &'static str {
    match s {
        Status::Ok | Status::Skipped => "done",
        s => s.name(),
    }
}

fn status_text(c: &ReviewClip) -> egui::RichText {
    let t = egui::RichText::new(status_name(c.status));
    match c.status {
        Status::Failed => t.color(theme::ERROR_TEXT).strong(),
        Status::Pending => t.color(theme::MUTED),
        _ => t,
    }
}

/// The queue's panel (left), while a batch is open and the panel is shown.
pub fn queue_ui(
    st: &QueueState,
    clip_path: Option<&Path>,
    ui: &mut egui::Ui,
    cmds: &mut Vec<Command>,
) {
    let Some(review) = st.review.as_ref().filter(|_| st.open) else {
        return;
    };
    let w = super::panels::side_width(ui.ctx().content_rect().width());
    egui::Panel::left("queue_panel")
        .resizable(false)
        .exact_size(w)
        .show(ui, |ui| {
            super::panels::fixed_width_scroll(ui, "queue_scroll", |ui| {
                queue_contents_ui(st, review, clip_path, ui, cmds)
            });
        });
}

fn queue_contents_ui(
    st: &QueueState,
    review: &Review,
    clip_path: Option<&Path>,
    ui: &mut egui::Ui,
    cmds: &mut Vec<Command>,
) {
    let push = |cmds: &mut Vec<Command>, c| cmds.push(Command::Queue(c));
    ui.horizontal(|ui| {
        ui.heading("Review queue");
        if ui
            .small_button("Close")
            .on_hover_text("close the review queue")
            .clicked()
        {
            push(cmds, QueueCmd::Close);
        }
    });
    let dir = review.dir.file_name().map(|n| n.to_string_lossy());
    ui.label(format!("Batch {}", dir.unwrap_or_default()))
        .on_hover_text(review.dir.display().to_string());
    let count = |s: Status| review.clips.iter().filter(|c| c.status == s).count();
    let done = count(Status::Ok) + count(Status::Skipped);
    ui.label(format!(
        "{} clips: {done} done, {} failed, {} pending",
        review.clips.len(),
        count(Status::Failed),
        count(Status::Pending)
    ));
    ui.horizontal(|ui| {
        let prev = st.step(false);
        let next = st.step(true);
        let b = ui.add_enabled(prev.is_some(), egui::Button::new("< Previous"));
        if b.on_hover_text("the previous clip (Page Up)").clicked() {
            push(cmds, QueueCmd::Step(false));
        }
        if let Some(k) = st.current {
            ui.label(format!("{} of {}", k + 1, review.clips.len()));
        }
        let b = ui.add_enabled(next.is_some(), egui::Button::new("Next >"));
        if b.on_hover_text("the next clip (Page Down)").clicked() {
            push(cmds, QueueCmd::Step(true));
        }
    });
    let mut skip = st.skip_failed;
    if ui.checkbox(&mut skip, "Skip failed clips").changed() {
        push(cmds, QueueCmd::SkipFailed(skip));
    }
    ui.separator();
    egui::Grid::new("queue_rows")
        .num_columns(4)
        .striped(true)
        .show(ui, |ui| {
            ui.strong("clip");
            ui.strong("status");
            ui.strong("objects");
            ui.strong("MOTA");
            ui.end_row();
            for (i, c) in review.clips.iter().enumerate() {
                let here = st.current == Some(i);
                let mut row = ui.selectable_label(here, &c.name);
                if !c.error.is_empty() {
                    row = row.on_hover_text(&c.error);
                }
                if row.clicked() && !here {
                    push(cmds, QueueCmd::Go(i));
                }
                let r = ui.label(status_text(c));
                if c.status == Status::Skipped {
                    r.on_hover_text("up to date: the last batch run kept its results");
                }
                let (objects, score) = counts_and_score(c);
                ui.label(objects);
                ui.label(score);
                ui.end_row();
            }
        });
    if let Some(c) = st.current.and_then(|k| review.clips.get(k)) {
        ui.separator();
        current_ui(c, clip_path, ui);
    }
}

/// What the batch says of the current clip.
fn current_ui(c: &ReviewClip, clip_path: Option<&Path>, ui: &mut egui::Ui) {
    ui.strong(format!("This clip: {}", c.name));
    ui.label(format!("Source: {}", c.source.display()));
    if c.source_missing() {
        ui.colored_label(theme::ERROR_TEXT, "The source is missing.");
    } else if clip_path.is_some_and(|p| p != absolute(&c.source)) {
        ui.colored_label(theme::MUTED, "Another clip is open now.");
    }
    if c.status == Status::Failed {
        ui.colored_label(theme::ERROR_TEXT, format!("Failed: {}", c.error));
    }
    if let Some(r) = &c.result {
        let k = r.counts;
        ui.label(format!(
            "{} frames: {} cars, {} bikes, {} pedestrians",
            r.frames, k.car, k.bike, k.pedestrian
        ));
        for l in &r.lines {
            ui.label(format!(
                "line {}: {} crossings ({} +, {} -)",
                l.name, l.total, l.positive, l.negative
            ));
        }
        if let Some(s) = r.scores {
            let mut t = format!("frames {}..{}:", s.first, s.last);
            if let (Some(m), Some(i)) = (s.mota, s.idf1) {
                t.push_str(&format!(" MOTA {m:.3}, IDF1 {i:.3},"));
            }
            t.push_str(&format!(" detection F1 {:.3}", s.detection_f1));
            ui.label(t);
        }
    }
    let name = |p: &Path| p.display().to_string();
    let files = [
        ("Results", c.tracks.as_deref()),
        ("Ground truth", c.gt.as_deref()),
        ("Lines", c.lines.as_deref()),
    ];
    for (what, p) in files {
        ui.label(format!("{what}: {}", p.map_or("none".into(), name)));
    }
}
