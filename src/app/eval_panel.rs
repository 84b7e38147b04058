//! The evaluation window: the paper's A–L table for a window of frames (one row per frame, then
//! the total and the mean row), with TP, FP, FN, MOTA and IDF1 and the objects counted against
//! the ground truth's per class (counting accuracy), computed from the current results
//! against the loaded ground truth; it follows re-runs. Export as CSV, Markdown, LaTeX or JSON
//! (the same text as `trafficscope eval`), or copy it.

use super::clip::Clip;
use super::command::Command;
pub use super::command::IssueKind;
use super::paint::Mapping;
use super::tags::{outline_style, priority, TagLayer, OUTLINE_TAG};
use super::theme;
use egui::{Color32, Pos2, Rect, Sense, Stroke, StrokeKind, Vec2};
use std::collections::HashMap;
use std::path::Path;
use trafficscope::eval::pixel::{PixelCounts, PixelScores};
use trafficscope::eval::report::ReportFormat;
use trafficscope::eval::{self, EvalOptions, FrameIssues, Report};
use trafficscope::ground_truth::FrameRange;

/// (generation, frames analysed, labels revision, first, last, foreign results revision): what a cached result was
/// computed from.
type Key = (u64, usize, u64, usize, usize, u64);

/// Pixel counts, scores and the number of frames scored, or why not.
pub type PixelResult = Result<(PixelCounts, PixelScores, usize), String>;

/// The window chosen and the last report (recomputed when the results, the labels or the
/// window change).
#[derive(Default)]
pub struct EvalState {
    pub open: bool,
    /// 1-based, inclusive; 0 = the ground truth's annotated frames.
    pub first: usize,
    pub last: usize,
    pub report: Option<(Key, Result<Report, String>)>,
    pub issues: Option<(Key, Vec<FrameIssues>)>,
    /// CDnet pixel scores of the window, when the clip is a CDnet `input/` folder.
    pub pixel: Option<(Key, PixelResult)>,
    /// CDnet label images read so far (frame → labels), and the ROI.
    cdnet: HashMap<usize, Vec<u8>>,
    cdnet_roi: Option<Option<Vec<u8>>>,
    /// Where a drag on the timeline strip started (1-based frame).
    pub drag_anchor: Option<usize>,
    /// The window's fields as typed (applied on Enter or when the field loses focus).
    pub first_text: String,
    pub last_text: String,
    /// Why the window is not what was asked for (clipped to the annotated frames).
    pub note: Option<String>,
    /// The window the user chose (typed or dragged), before it is clipped to the labelled
    /// frames for scoring; `None`: the default window, which follows the labels as they grow.
    pub asked: Option<(usize, usize)>,
    /// How the A–L table follows the frame shown (see [`table_ui`]).
    pub table: super::eval_report::TableFollow,
}

impl EvalState {
    /// The window as the user chose it (or the default one), not clipped to the labelled
    /// frames: what promotion to drafts uses. `None` before any window is known.
    pub fn window_asked(&self) -> Option<(usize, usize)> {
        self.asked
            .or((self.first > 0).then_some((self.first, self.last)))
    }
}

/// The window `first..=last` within the ground truth's annotated frames `w`: clipped (with a
/// note) when it reaches beyond them, refused (the annotated frames, with a note) when it has
/// none of them. Frames without ground truth are never scored.
pub fn clip_to_annotated(
    first: usize,
    last: usize,
    w: FrameRange,
) -> (usize, usize, Option<String>) {
    let (f, l) = (first.max(w.first), last.min(w.last));
    if (f, l) == (first, last) {
        return (first, last, None);
    }
    if f > l {
        let note = format!(
            "Frames {first}–{last} have no ground truth (it annotates frames {}–{}): the window is frames {}–{}.",
            w.first, w.last, w.first, w.last
        );
        return (w.first, w.last, Some(note));
    }
    let note = format!(
        "The ground truth annotates frames {}–{} only: the window {first}–{last} is clipped to {f}–{l} (frames without ground truth are not scored).",
        w.first, w.last
    );
    (f, l, Some(note))
}

pub use trafficscope::ground_truth::cdnet::truth_dir_of_input as cdnet_truth_dir;

fn key_of(clip: &Clip, st: &EvalState) -> Option<Key> {
    Some((
        clip.generation,
        clip.store.frames_done(),
        clip.labels_revision,
        st.first,
        st.last,
        clip.foreign.as_ref().map_or(0, |f| f.revision),
    ))
}

/// The report for the current window, cached on (generation, frames done, labels, window);
/// the per-frame issues and pixel scores along with it.
pub fn report<'a>(
    clip: Option<&Clip>,
    st: &'a mut EvalState,
) -> Option<&'a Result<Report, String>> {
    let clip = clip?;
    let cdnet = cdnet_truth_dir(&clip.path);
    let before = (st.first, st.last);
    if let Some((a, b)) = st.asked {
        (st.first, st.last) = (a, b);
    } else {
        // The ground truth's annotated frames (as they are now: the window follows the labels
        // until one is chosen), else CDnet's temporalROI, else the whole clip.
        let w = clip
            .ground_truth
            .as_ref()
            .and_then(|g| g.default_window())
            .or_else(|| {
                let dir = cdnet.as_ref()?;
                trafficscope::ground_truth::cdnet::temporal_roi_of(dir)
                    .ok()
                    .flatten()
            })
            .or_else(|| {
                cdnet
                    .as_ref()
                    .and_then(|_| FrameRange::new(1, clip.info.frame_count.max(1)).ok())
            })?;
        let n = clip.info.frame_count.max(1);
        (st.first, st.last) = (w.first.min(n), w.last.min(n));
    }
    if let Some(w) = clip.ground_truth.as_ref().and_then(|g| g.default_window()) {
        let (f, l, note) = clip_to_annotated(st.first, st.last, w);
        // Said when the window changes (a message about the last typing stays otherwise).
        if note.is_some() && (f, l) != before {
            st.note = note;
        }
        (st.first, st.last) = (f, l);
    }
    let key = key_of(clip, st)?;
    if let Some(dir) = &cdnet {
        if st.pixel.as_ref().map(|p| p.0) != Some(key) {
            let r = pixel_scores(st, dir, &clip.store, st.first, st.last);
            st.pixel = Some((key, r));
        }
    } else {
        st.pixel = None;
    }
    let gt = clip.ground_truth.as_ref()?;
    if st.report.as_ref().map(|r| r.0) != Some(key) {
        // Another tracker's results under review, else the pipeline's.
        let pred = match &clip.foreign {
            Some(f) => f.predictions.clone(),
            None => trafficscope::experiment::compare::predictions(&clip.store),
        };
        let window = FrameRange::new(st.first, st.last).map_err(|e| e.to_string());
        let opts = window.map(|w| EvalOptions {
            window: Some(w),
            ..Default::default()
        });
        let result = opts
            .clone()
            .and_then(|o| eval::evaluate(gt, &pred, &o).map_err(|e| e.to_string()));
        let issues = opts
            .ok()
            .and_then(|o| eval::frame_issues(gt, &pred, &o).ok())
            .unwrap_or_default();
        st.report = Some((key, result));
        st.issues = Some((key, issues));
    }
    st.report.as_ref().map(|r| &r.1)
}

/// CDnet pixel scores of the analysed masks over `first..=last` (frames with a label image and
/// a result; CDnet's temporalROI is not applied: the window is the user's).
fn pixel_scores(
    st: &mut EvalState,
    dir: &Path,
    store: &trafficscope::analysis::AnalysisStore,
    first: usize,
    last: usize,
) -> PixelResult {
    use trafficscope::ground_truth::cdnet;
    if st.cdnet_roi.is_none() {
        let roi = cdnet::roi_path_of(dir);
        st.cdnet_roi = Some(match roi {
            Some(p) => Some(cdnet::read_gray(&p).map_err(|e| e.to_string())?.data),
            None => None,
        });
    }
    let mut counts = PixelCounts::default();
    let mut frames = 0;
    for f in first..=last {
        let Some(r) = f.checked_sub(1).and_then(|k| store.record(k)) else {
            continue;
        };
        if let std::collections::hash_map::Entry::Vacant(slot) = st.cdnet.entry(f) {
            let p = cdnet::label_path(dir, f);
            if !p.is_file() {
                continue;
            }
            let img = cdnet::read_gray(&p).map_err(|e| e.to_string())?;
            slot.insert(img.data);
        }
        let Some(gt) = st.cdnet.get(&f) else { continue };
        let mask = r.mask.decode();
        if mask.data.len() != gt.len() {
            return Err(format!(
                "frame {f}: the CDnet label image does not have the clip's size"
            ));
        }
        let roi = st.cdnet_roi.as_ref().and_then(|r| r.as_deref());
        counts.add_frame(&mask.data, gt, roi);
        frames += 1;
    }
    Ok((counts, counts.scores(), frames))
}

/// The next (or previous) frame of the window after (before) `from` (1-based) with an issue
/// of this kind.
pub fn next_issue(st: &EvalState, kind: IssueKind, from: usize, forward: bool) -> Option<usize> {
    let (_, issues) = st.issues.as_ref()?;
    let hit = |i: &&FrameIssues| kind.count(i) > 0;
    if forward {
        issues
            .iter()
            .filter(|i| i.frame > from)
            .find(hit)
            .map(|i| i.frame)
    } else {
        issues
            .iter()
            .rev()
            .filter(|i| i.frame < from)
            .find(hit)
            .map(|i| i.frame)
    }
}

/// Highlights the boxes behind this frame's false positives, misses, wrong classes and ID
/// switches, each outlined in its error's colour (a second outline on the same box around the
/// first) with a tag saying what is wrong, in `tags`. `results`: another tracker's results are
/// scored (its ids are `R17`, as their tags say), else the pipeline's tracks (`track 17`); the
/// ground truth's objects are `G7`, as theirs say.
pub fn draw_highlights(
    st: &EvalState,
    painter: &egui::Painter,
    m: &Mapping,
    (frame, results): (usize, bool),
    tags: &mut TagLayer,
) {
    let who = |id: &u32| {
        if results {
            format!("R{id}")
        } else {
            format!("track {id}")
        }
    };
    let Some((_, issues)) = st.issues.as_ref() else {
        return;
    };
    let Some(i) = issues.iter().find(|i| i.frame == frame) else {
        return;
    };
    let mut outlined: Vec<[u64; 4]> = Vec::new();
    let mut mark = |b: &trafficscope::geometry::BBox, color: Color32, text: String, short: &str| {
        let key = [b.x, b.y, b.w, b.h].map(f64::to_bits);
        let nth = outlined.iter().filter(|k| **k == key).count();
        outlined.push(key);
        let r = m.to_screen(b).expand(3.0 + 4.0 * nth as f32);
        painter.rect_stroke(r, 2.0, Stroke::new(3.0, color), StrokeKind::Outside);
        // An error must not hide behind a tag: placed before the others but the selection's.
        let text = (text, short.to_string());
        tags.push_at(
            OUTLINE_TAG,
            r,
            text,
            outline_style(color),
            priority::OUTLINE,
        );
    };
    for (id, b) in &i.false_positives {
        mark(b, theme::EVAL_FP, format!("FP: {}", who(id)), "FP");
    }
    for (id, b) in &i.misses {
        mark(b, theme::EVAL_MISS, format!("missed: G{id}"), "missed");
    }
    for (g, p, b) in &i.wrong_class {
        let text = format!("wrong class: G{g} / {}", who(p));
        mark(b, theme::EVAL_CLASS, text, "class");
    }
    for (g, p, b) in &i.id_switches {
        let text = format!("ID switch: G{g} now {}", who(p));
        mark(b, theme::EVAL_IDSW, text, "ID sw.");
    }
}

/// A strip under the timeline slider: the evaluation window shaded; dragging on it chooses the
/// window.
pub fn window_strip_ui(clip: &Clip, st: &mut EvalState, ui: &mut egui::Ui, width: f32) {
    let n = clip.info.frame_count.max(1);
    let current = clip.time.frame_no();
    let (rect, resp) = ui.allocate_exact_size(Vec2::new(width, 16.0), Sense::click_and_drag());
    let frame_at = |x: f32| -> usize {
        let t = ((x - rect.left()) / rect.width().max(1.0)).clamp(0.0, 1.0);
        ((t * (n - 1) as f32).round() as usize + 1).clamp(1, n)
    };
    let x_of =
        |f: usize| rect.left() + rect.width() * ((f.max(1) - 1) as f32 / (n - 1).max(1) as f32);
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, theme::STRIP_BG);
    let (a, b) = (st.first, st.last);
    if a > 0 {
        let r = Rect::from_min_max(
            Pos2::new(x_of(a), rect.top()),
            Pos2::new(x_of(b).max(x_of(a) + 2.0), rect.bottom()),
        );
        painter.rect_filled(r, 2.0, theme::SELECTED.gamma_multiply(0.45));
    }
    painter.line_segment(
        [
            Pos2::new(x_of(current), rect.top()),
            Pos2::new(x_of(current), rect.bottom()),
        ],
        Stroke::new(1.5, theme::SELECTED),
    );
    painter.text(
        rect.left_center() + Vec2::new(4.0, 0.0),
        egui::Align2::LEFT_CENTER,
        format!("evaluation window {a}–{b}: drag here to choose"),
        egui::FontId::proportional(11.0),
        Color32::WHITE,
    );
    let resp = resp.on_hover_text("drag to choose the evaluation window");
    if resp.drag_started() {
        if let Some(p) = ui.input(|i| i.pointer.press_origin()) {
            st.drag_anchor = Some(frame_at(p.x));
        }
    }
    if let (Some(anchor), Some(p)) = (st.drag_anchor, resp.interact_pointer_pos()) {
        if resp.dragged() || resp.drag_stopped() {
            let f = frame_at(p.x);
            (st.first, st.last) = (anchor.min(f), anchor.max(f));
            st.asked = Some((st.first, st.last));
            st.note = None;
        }
    }
    if resp.drag_stopped() {
        st.drag_anchor = None;
    }
}

/// `max_h`: the most the dock may take (the frame above keeps its minimum size).
pub fn eval_ui(
    clip: Option<&Clip>,
    st: &mut EvalState,
    max_h: f32,
    ui: &mut egui::Ui,
    out: &mut Vec<Command>,
) {
    let mut open = st.open;
    let mut cmds = Vec::new();
    let frame_count = clip.map(|c| c.info.frame_count).unwrap_or(1);
    let has_gt = clip.is_some_and(|c| c.ground_truth.is_some());
    let partial = clip.is_some_and(|c| !c.store.finished);
    let scoring = clip.and_then(|c| c.foreign.as_ref()).map(|f| {
        format!(
            "Scoring the results {} ({} boxes, {} ids), not the pipeline's (File > Close results).",
            f.path.display(),
            f.predictions.detections.len(),
            f.ids
        )
    });
    // The report first: it sets the default window (the ground truth's annotated frames).
    let report = report(clip, st).cloned();
    let issues: Vec<FrameIssues> = st.issues.as_ref().map(|i| i.1.clone()).unwrap_or_default();
    let pixel = st.pixel.as_ref().map(|p| p.1.clone());
    let (mut first, mut last) = (st.first, st.last);
    let (mut first_text, mut last_text) = (st.first_text.clone(), st.last_text.clone());
    let mut typed = false;
    let note = st.note.clone();
    let (current, followed) = (clip.map_or(0, |c| c.time.frame_no()), &mut st.table);
    // Docked under the frame (never over it): resizable, its contents scroll.
    let max_h = max_h.min(ui.ctx().content_rect().height() * 0.45);
    egui::Panel::bottom("eval_dock").resizable(true).default_size(240.0_f32.min(max_h)).size_range(max_h.min(90.0)..=max_h).show(ui, |ui| {
        ui.horizontal(|ui| {
            ui.strong("Evaluation");
            if ui.small_button("Close").on_hover_text("E opens it again").clicked() {
                open = false;
            }
        });
        egui::ScrollArea::both().id_salt("eval_scroll").auto_shrink([false, false]).show(ui, |ui| {
        if !has_gt && pixel.is_none() {
            ui.label("Load ground truth (File > Load ground truth…) to evaluate.");
            return;
        }
        if !has_gt {
            ui.label("No box ground truth loaded: the CDnet pixel scores only (File > Load ground truth… for the A-L table).");
        }
        ui.horizontal(|ui| {
            frame_field_ui(ui, "Frames", &mut first_text, &mut first, frame_count, &mut typed);
            frame_field_ui(ui, "to", &mut last_text, &mut last, frame_count, &mut typed);
            for (label, format) in [("CSV", ReportFormat::Csv), ("Markdown", ReportFormat::Markdown), ("LaTeX", ReportFormat::Latex), ("JSON", ReportFormat::Json)] {
                if ui.button(format!("Export {label}…")).clicked() {
                    cmds.push(Command::ExportEval(format));
                }
            }
            if ui.button("Copy").on_hover_text("the table as Markdown").clicked() {
                cmds.push(Command::CopyEval);
            }
        });
        if let Some(n) = &note {
            ui.colored_label(theme::ERROR_TEXT, n);
        }
        if let Some(t) = &scoring {
            ui.colored_label(theme::FOREIGN, t);
        } else if partial {
            ui.weak("The analysis is still running: the table covers the frames analysed so far.");
        }
        ui.horizontal_wrapped(|ui| {
            ui.label("Jump to:");
            for kind in IssueKind::ALL {
                let total: usize = issues.iter().map(|i| kind.count(i)).sum();
                let prev = ui.add_enabled(total > 0, egui::Button::new("<")).on_hover_text(format!("previous frame with a {}", kind.name()));
                ui.label(format!("{} ({total})", kind.name()));
                let next = ui.add_enabled(total > 0, egui::Button::new(">")).on_hover_text(format!("next frame with a {}", kind.name()));
                if prev.clicked() {
                    cmds.push(Command::JumpToIssue(kind, false));
                }
                if next.clicked() {
                    cmds.push(Command::JumpToIssue(kind, true));
                }
                ui.separator();
            }
        });
        if let Some(p) = &pixel {
            match p {
                Ok((c, s, n)) => {
                    ui.label(format!(
                        "CDnet pixel scores over {n} frames: F {:.4}  precision {:.4}  recall {:.4}  specificity {:.4}  FPR {:.4}  FNR {:.4}  PWC {:.3}   (TP {} FP {} TN {} FN {})",
                        s.f_measure, s.precision, s.recall, s.specificity, s.fpr, s.fnr, s.pwc, c.tp, c.fp, c.tn, c.fn_
                    ));
                }
                Err(e) => {
                    ui.colored_label(theme::ERROR_TEXT, format!("CDnet pixel scores: {e}"));
                }
            }
        }
        match &report {
            None => {}
            Some(Err(e)) => {
                ui.colored_label(theme::ERROR_TEXT, e);
            }
            Some(Ok(r)) => super::eval_report::report_ui(ui, r, (current, followed), &mut cmds),
        }
        });
    });
    st.open = open;
    (st.first_text, st.last_text) = (first_text, last_text);
    if typed {
        st.note = None;
    }
    if typed && last < first {
        st.note = Some(format!(
            "Frames {first}–{last}: the window ends before it starts; it stays frames {}–{}.",
            st.first, st.last
        ));
    } else if (first, last) != (st.first, st.last) {
        (st.first, st.last) = (first, last.max(first));
        st.asked = Some((st.first, st.last));
    }
    out.extend(cmds);
}

/// A frame number typed into a field: applied on Enter or when the field loses focus (a value
/// outside the clip is clamped then, not at each keystroke); shows `value` while not edited.
fn frame_field_ui(
    ui: &mut egui::Ui,
    label: &str,
    text: &mut String,
    value: &mut usize,
    frame_count: usize,
    typed: &mut bool,
) {
    let l = ui.label(label);
    let r = ui
        .add(egui::TextEdit::singleline(text).desired_width(52.0))
        .labelled_by(l.id);
    if r.lost_focus() {
        match text.trim().parse::<usize>() {
            Ok(v) => {
                *value = v.clamp(1, frame_count.max(1));
                *typed = true;
            }
            Err(_) => *text = value.to_string(),
        }
    } else if !r.has_focus() {
        *text = value.to_string();
    }
}

/// Markdown and CSV exports of a CDnet clip end with the pixel scores (the other formats are
/// exactly `trafficscope eval`'s).
pub fn with_pixel_rows(text: String, st: &EvalState, format: Option<ReportFormat>) -> String {
    let Some((_, Ok((c, s, n)))) = &st.pixel else {
        return text;
    };
    match format.unwrap_or(ReportFormat::Markdown) {
        ReportFormat::Markdown => format!(
            "{text}\nCDnet pixel scores over {n} frames:\n\n| TP | FP | TN | FN | Re | Sp | FPR | FNR | PWC | Pr | F |\n|---|---|---|---|---|---|---|---|---|---|---|\n| {} | {} | {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |\n",
            c.tp, c.fp, c.tn, c.fn_, s.recall, s.specificity, s.fpr, s.fnr, s.pwc, s.precision, s.f_measure
        ),
        _ => text,
    }
}
