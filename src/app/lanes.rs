//! The track-lanes panel (N, or View → Track lanes): one lane per pipeline track and
//! ground-truth object over the clip, zoomable and pannable, with the evaluation's errors as
//! marks. The lanes themselves are computed by [`trafficscope::viewer::lanes`]; this module
//! draws them, caches them and turns clicks into commands.

use super::clip::Clip;
use super::command::Command;
pub use super::command::LaneCmd;
use super::eval_panel::{self, EvalState};
use super::labels::LabelState;
use super::theme;
use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};
use std::collections::HashSet;
use trafficscope::ground_truth::Label;
use trafficscope::viewer::lanes::{
    self, ErrorKind, Lane, LaneAxis, LaneFilter, LaneSource, StretchKind,
};
use trafficscope::viewer::playback::TimeCommand;

/// Height of one lane, points.
const ROW: f32 = 14.0;
/// Width of the names column, points.
const NAMES: f32 = 104.0;

/// (generation, frames analysed, labels revision, issues' frames): what the lanes were built from.
type Key = (u64, usize, u64, usize);

/// The panel's state: filter, axis, the lanes as last built, and the tracks the minimum length
/// hides everywhere.
#[derive(Default)]
pub struct LanesState {
    pub open: bool,
    pub filter: LaneFilter,
    pub axis: Option<LaneAxis>,
    cache: Option<(Key, Vec<Lane>)>,
    /// Track ids (as the store lists them) shorter than the minimum length.
    pub hidden: HashSet<u32>,
}

impl LanesState {
    /// The lanes as last built.
    pub fn lanes(&self) -> &[Lane] {
        self.cache.as_ref().map_or(&[], |c| &c.1)
    }

    /// Whether the pipeline object `id` is hidden by the minimum-length filter.
    pub fn hides(&self, id: u32) -> bool {
        self.hidden.contains(&id)
    }
}

/// Rebuilds the lanes (and the hidden set) when the results, the labels or the evaluation
/// changed. The evaluation's issues are computed here too, so errors show without its panel.
pub fn refresh(st: &mut LanesState, clip: Option<&Clip>, eval: &mut EvalState) {
    if clip.is_some_and(|c| c.ground_truth.is_some()) {
        eval_panel::report(clip, eval);
    }
    let Some(clip) = clip else {
        st.cache = None;
        st.hidden.clear();
        return;
    };
    let issues = eval
        .issues
        .as_ref()
        .filter(|_| clip.ground_truth.is_some())
        .map(|i| i.1.as_slice())
        .unwrap_or(&[]);
    let key = (
        clip.generation,
        clip.store.frames_done(),
        clip.labels_revision,
        issues.len() + eval.first * 100_003 + eval.last,
    );
    let frames = clip.info.frame_count.max(1);
    if st.axis.is_none_or(|a| a.frames != frames) {
        st.axis = Some(LaneAxis::whole(frames));
    }
    if st.cache.as_ref().map(|c| c.0) != Some(key) {
        let built = lanes::build(&clip.store, clip.ground_truth.as_ref(), issues);
        st.cache = Some((key, built));
    }
    st.hidden.clear();
    if st.filter.min_length > 1 {
        let short: HashSet<u32> = st
            .lanes()
            .iter()
            .filter(|l| l.source == LaneSource::Track && l.len() < st.filter.min_length)
            .map(|l| l.id)
            .collect();
        let aliased = clip
            .store
            .aliases
            .iter()
            .filter(|(_, to)| short.contains(to));
        let aliased: Vec<u32> = aliased.map(|(from, _)| *from).collect();
        st.hidden.extend(short);
        st.hidden.extend(aliased);
    }
}

/// Applies a lanes command.
pub fn apply(
    st: &mut LanesState,
    clip: Option<&mut Clip>,
    labelling: &mut LabelState,
    cmd: LaneCmd,
) {
    match cmd {
        LaneCmd::Toggle => st.open = !st.open,
        LaneCmd::Pick { source, id, frame } => {
            let Some(clip) = clip else {
                return;
            };
            match source {
                LaneSource::Track => clip.selected = Some(id),
                LaneSource::Truth => labelling.selected = Some(id),
            }
            clip.time.apply(TimeCommand::Pause);
            clip.time.apply(TimeCommand::Seek(frame.saturating_sub(1)));
        }
        // (lanes_ui hands these on as labelling commands)
        LaneCmd::Label(_) => {}
    }
}

pub fn label_color(l: Label) -> Color32 {
    match l.class() {
        Some(c) => theme::class_color(c),
        None => theme::GROUND_TRUTH_IGNORE,
    }
}

pub fn error_color(k: ErrorKind) -> Color32 {
    match k {
        ErrorKind::FalsePositive => theme::EVAL_FP,
        ErrorKind::Miss => theme::EVAL_MISS,
        ErrorKind::WrongClass => theme::EVAL_CLASS,
        ErrorKind::IdSwitch => theme::EVAL_IDSW,
    }
}

/// The panel at the bottom, above the timeline.
/// `(label_selected, max_h)`: the object selected for labelling, and the most height the panel
/// may take.
pub fn lanes_ui(
    st: &mut LanesState,
    clip: Option<&Clip>,
    eval: &mut EvalState,
    (label_selected, max_h): (Option<u32>, f32),
    ui: &mut egui::Ui,
    out: &mut Vec<Command>,
) {
    refresh(st, clip, eval);
    let mut cmds = Vec::new();
    // At most `max_h`: the frame above keeps its minimum size.
    egui::Panel::bottom("lanes")
        .resizable(true)
        .default_size(300.0_f32.min(max_h))
        .size_range(max_h.min(80.0)..=max_h)
        .show(ui, |ui| {
            let Some(clip) = clip else {
                return;
            };
            let frame = clip.time.frame_idx + 1;
            let selected = (clip.selected, label_selected);
            filter_ui(st, ui);
            let Some(mut axis) = st.axis else {
                return;
            };
            let shown: Vec<&Lane> = st.lanes().iter().filter(|l| st.filter.shows(l)).collect();
            let width = (ui.available_width() - NAMES).max(50.0);
            ruler_ui(ui, &mut axis, width, frame);
            egui::ScrollArea::vertical()
                .auto_shrink([false, false])
                .show_rows(ui, ROW, shown.len(), |ui, range| {
                    ui.spacing_mut().item_spacing.y = 0.0;
                    for lane in &shown[range] {
                        let sel = match lane.source {
                            LaneSource::Track => selected.0 == Some(lane.id),
                            LaneSource::Truth => selected.1 == Some(lane.id),
                        };
                        let sel = (sel, selected.1);
                        lane_row_ui(ui, lane, &mut axis, width, frame, sel, &mut cmds);
                    }
                });
            st.axis = Some(axis);
        });
    out.extend(cmds.into_iter().map(|c| match c {
        LaneCmd::Label(l) => Command::Label(l),
        c => Command::Lanes(c),
    }));
}

/// Sources, classes, minimum length, error kind; how many lanes are shown.
fn filter_ui(st: &mut LanesState, ui: &mut egui::Ui) {
    let total = st.lanes().len();
    let shown = st.lanes().iter().filter(|l| st.filter.shows(l)).count();
    let f = &mut st.filter;
    ui.horizontal_wrapped(|ui| {
        ui.strong("Track lanes");
        ui.checkbox(&mut f.tracks, "Tracks");
        ui.checkbox(&mut f.truth, "Ground truth");
        ui.separator();
        for (i, l) in [Label::Car, Label::Bike, Label::Pedestrian, Label::Ignore]
            .into_iter()
            .enumerate()
        {
            let text = egui::RichText::new(l.name()).color(label_color(l));
            ui.toggle_value(&mut f.labels[i], text);
        }
        ui.separator();
        let l = ui.label("Min length");
        ui.add(egui::DragValue::new(&mut f.min_length).range(1..=100_000))
            .labelled_by(l.id)
            .on_hover_text("frames; shorter tracks are hidden everywhere (view, object list)");
        ui.separator();
        // "Show [lanes with an ID switch] 15 of 32 lanes": the label before the choice, which
        // says what it filters (after it, "Errors 32 of 32 lanes" read as if every lane had one).
        let l = ui.label("Show");
        egui::ComboBox::from_id_salt("lane_errors")
            .selected_text(error_filter_name(f.error))
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut f.error, None, error_filter_name(None));
                for k in ErrorKind::ALL {
                    ui.selectable_value(&mut f.error, Some(k), error_filter_name(Some(k)));
                }
            })
            .response
            .labelled_by(l.id);
        ui.label(format!("{shown} of {total} lanes"));
        if let Some(a) = st.axis.as_mut() {
            if ui.button("Zoom in").clicked() {
                a.zoom(2.0, 0.5);
            }
            if ui.button("Zoom out").clicked() {
                a.zoom(0.5, 0.5);
            }
            if ui.button("Whole clip").clicked() {
                *a = LaneAxis::whole(a.frames);
            }
        }
    });
}

/// The lanes the error filter `kind` shows, as its choice reads.
pub fn error_filter_name(kind: Option<ErrorKind>) -> String {
    match kind {
        None => "all lanes".into(),
        Some(ErrorKind::IdSwitch) => "lanes with an ID switch".into(),
        Some(k) => format!("lanes with a {}", k.name()),
    }
}

/// Zoom (wheel) and pan (drag) on the axis over `rect`'s lane area.
fn navigate(ui: &egui::Ui, r: &egui::Response, bars: Rect, axis: &mut LaneAxis, wheel: bool) {
    if r.dragged() {
        axis.pan(-(r.drag_delta().x / bars.width()) as f64);
    }
    if !r.hovered() {
        return;
    }
    let Some(p) = r.hover_pos() else { return };
    let x = ((p.x - bars.left()) / bars.width()).clamp(0.0, 1.0) as f64;
    let (zoom, scroll) = ui.input(|i| (i.zoom_delta(), i.smooth_scroll_delta));
    if zoom != 1.0 {
        axis.zoom(zoom as f64, x);
    } else if wheel && scroll.y != 0.0 {
        axis.zoom((1.0 + scroll.y as f64 / 200.0).clamp(0.5, 2.0), x);
    }
    if scroll.x != 0.0 {
        axis.pan(-(scroll.x / bars.width()) as f64);
    }
}

/// Frame numbers over the lanes; the wheel zooms here, a drag pans.
fn ruler_ui(ui: &mut egui::Ui, axis: &mut LaneAxis, width: f32, frame: usize) {
    let (rect, r) = ui.allocate_exact_size(Vec2::new(NAMES + width, 16.0), Sense::drag());
    let bars = Rect::from_min_size(rect.min + Vec2::new(NAMES, 0.0), Vec2::new(width, 16.0));
    navigate(ui, &r, bars, axis, true);
    let p = ui.painter_at(rect);
    p.rect_filled(bars, 0.0, theme::STRIP_BG);
    let step = nice_step(axis.span / (width as f64 / 70.0));
    let mut f = ((axis.start / step).ceil() * step).max(step);
    let font = egui::FontId::monospace(10.0);
    while f < axis.start + axis.span {
        let x = bars.left() + axis.pos(f + 0.5) as f32 * width;
        p.line_segment(
            [
                Pos2::new(x, bars.bottom() - 4.0),
                Pos2::new(x, bars.bottom()),
            ],
            Stroke::new(1.0, Color32::GRAY),
        );
        p.text(
            Pos2::new(x + 2.0, bars.top()),
            egui::Align2::LEFT_TOP,
            format!("{f}"),
            font.clone(),
            Color32::GRAY,
        );
        f += step;
    }
    let x = bars.left() + axis.pos(frame as f64 + 0.5) as f32 * width;
    p.line_segment(
        [Pos2::new(x, bars.top()), Pos2::new(x, bars.bottom())],
        Stroke::new(2.0, theme::SELECTED),
    );
    r.on_hover_text("wheel: zoom, drag: pan");
}

/// A round step (1, 2, 5 × 10^k frames) near `raw`.
fn nice_step(raw: f64) -> f64 {
    let raw = raw.max(1.0);
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p)
}

/// The accessible name of a lane (its name column and bar).
pub fn lane_name(lane: &Lane) -> String {
    let what = if lane.is_group {
        "group"
    } else {
        lane.label.name()
    };
    format!(
        "{} {} {what}",
        if lane.source == LaneSource::Track {
            "T"
        } else {
            "G"
        },
        lane.id
    )
}

fn stretch_color(lane: &Lane, kind: StretchKind) -> Option<Color32> {
    let base = if lane.is_group {
        theme::GROUP
    } else {
        label_color(lane.label)
    };
    let base = if lane.draft { theme::DRAFT } else { base };
    Some(match kind {
        StretchKind::Detected | StretchKind::Labelled => base,
        StretchKind::Predicted | StretchKind::Interpolated => base.gamma_multiply(0.45),
        StretchKind::Grouped => theme::GROUP.gamma_multiply(0.6),
        StretchKind::Missing => return None,
    })
}

/// One lane: its name (a click selects the object and shows its first frame) and its bar (a
/// click selects it and shows the frame under the pointer; a drag pans, the wheel zooms with
/// Ctrl); a ground-truth lane's menu (right click) edits the object as a whole
/// ([`truth_menu`]). `(selected, label_selected)`: this lane is selected; the ground-truth
/// object selected.
fn lane_row_ui(
    ui: &mut egui::Ui,
    lane: &Lane,
    axis: &mut LaneAxis,
    width: f32,
    frame: usize,
    (selected, label_selected): (bool, Option<u32>),
    cmds: &mut Vec<LaneCmd>,
) {
    let name = lane_name(lane);
    let (rect, _) = ui.allocate_exact_size(Vec2::new(NAMES + width, ROW), Sense::hover());
    let names = Rect::from_min_size(rect.min, Vec2::new(NAMES - 4.0, ROW));
    let bars = Rect::from_min_size(rect.min + Vec2::new(NAMES, 0.0), Vec2::new(width, ROW));
    let head = ui.interact(
        names,
        ui.scope_id().with(("lane-name", &name)),
        Sense::click(),
    );
    let bar = ui.interact(
        bars,
        ui.scope_id().with(("lane-bar", &name)),
        Sense::click_and_drag(),
    );
    let n = name.clone();
    head.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, true, n.clone()));
    bar.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, true, format!("lane {name}")));
    navigate(ui, &bar, bars, axis, false);
    let p = ui.painter_at(rect);
    if selected {
        p.rect_filled(rect, 0.0, theme::SELECTED.gamma_multiply(0.15));
    }
    let text_color = if lane.source == LaneSource::Truth {
        Color32::WHITE
    } else {
        label_color(lane.label)
    };
    p.text(
        names.left_center(),
        egui::Align2::LEFT_CENTER,
        &name,
        egui::FontId::monospace(10.0),
        text_color,
    );
    let x_of = |f: f64| bars.left() + (axis.pos(f) as f32 * width);
    let (y0, y1) = (bars.top() + 2.0, bars.bottom() - 2.0);
    for s in &lane.stretches {
        let (a, b) = (x_of(s.first as f64), x_of(s.last as f64 + 1.0));
        if b < bars.left() || a > bars.right() {
            continue;
        }
        let r = Rect::from_x_y_ranges(a..=b.max(a + 1.0), y0..=y1);
        match stretch_color(lane, s.kind) {
            Some(c) => {
                p.rect_filled(r, 0.0, c);
            }
            None => {
                let mid = bars.center().y;
                p.line_segment(
                    [Pos2::new(a, mid), Pos2::new(b, mid)],
                    Stroke::new(1.0, Color32::GRAY),
                );
            }
        }
    }
    // Keyframes: small ticks on the top edge, at most one per 4 points (a lane labelled in
    // every frame stays readable zoomed out).
    let mut last_x = f32::NEG_INFINITY;
    for &k in &lane.keyframes {
        let x = x_of(k as f64 + 0.5);
        if x - last_x >= 4.0 && x >= bars.left() && x <= bars.right() {
            let tip = Pos2::new(x, bars.top() + 4.0);
            let l = Pos2::new(x - 2.0, bars.top());
            let r = Pos2::new(x + 2.0, bars.top());
            p.add(egui::Shape::convex_polygon(
                vec![l, r, tip],
                Color32::WHITE,
                Stroke::NONE,
            ));
            last_x = x;
        }
    }
    for &(f, kind) in &lane.errors {
        let x = x_of(f as f64 + 0.5);
        p.line_segment(
            [Pos2::new(x, bars.top()), Pos2::new(x, bars.bottom())],
            Stroke::new(2.0, error_color(kind)),
        );
    }
    let x = x_of(frame as f64 + 0.5);
    p.line_segment(
        [Pos2::new(x, rect.top()), Pos2::new(x, rect.bottom())],
        Stroke::new(1.0, theme::SELECTED),
    );
    if head.clicked() {
        cmds.push(LaneCmd::Pick {
            source: lane.source,
            id: lane.id,
            frame: lane.first,
        });
    }
    if bar.clicked() {
        if let Some(pos) = bar.interact_pointer_pos() {
            let x = ((pos.x - bars.left()) / bars.width()).clamp(0.0, 1.0) as f64;
            cmds.push(LaneCmd::Pick {
                source: lane.source,
                id: lane.id,
                frame: axis.frame_at(x),
            });
        }
    }
    if lane.source == LaneSource::Truth {
        for r in [&head, &bar] {
            r.context_menu(|ui| truth_menu(ui, lane, frame, label_selected, cmds));
        }
    }
    let r = bar.on_hover_ui(|ui| hover_ui(ui, lane, axis, bars));
    let _ = r;
}

/// A ground-truth lane's menu: accept its draft, cut it at the frame showing (`frame`,
/// 1-based), join it into the object selected (its boxes taken for that one).
fn truth_menu(
    ui: &mut egui::Ui,
    lane: &Lane,
    frame: usize,
    label_selected: Option<u32>,
    cmds: &mut Vec<LaneCmd>,
) {
    use super::labels::LabelCmd as L;
    let id = lane.id;
    let pick = |cmds: &mut Vec<LaneCmd>, then: L| {
        cmds.push(LaneCmd::Label(L::Select(Some(id))));
        cmds.push(LaneCmd::Label(then));
    };
    if lane.draft && ui.button(format!("Accept draft #{id}")).clicked() {
        pick(cmds, L::Accept { all: false });
        ui.close();
    }
    if ui.button(format!("Cut #{id} at frame {frame}")).clicked() {
        pick(cmds, L::Split);
        ui.close();
    }
    if let Some(keep) = label_selected.filter(|k| *k != id) {
        if ui
            .button(format!("Join #{id} into #{keep} (its boxes for #{keep})"))
            .clicked()
        {
            cmds.push(LaneCmd::Label(L::Join(id)));
            ui.close();
        }
    }
}

/// A lane's name and frames, as the object list has them: a track's from its first detection
/// to its last, and the frames it was only predicted in after that (it coasts `max_missed`
/// frames before it is dropped) said apart. ("T 4 pedestrian: frames 1-159" beside the list's
/// "#4 pedestrian frames 1–149" looked like two different objects.)
pub fn span_text(lane: &Lane) -> String {
    let draft = if lane.draft { ", draft" } else { "" };
    let name = lane_name(lane);
    let detected = lane
        .stretches
        .iter()
        .rev()
        .find(|s| s.kind == StretchKind::Detected)
        .map(|s| s.last);
    match detected {
        Some(d) if lane.source == LaneSource::Track && d < lane.last => format!(
            "{name}: frames {}–{d} ({} frames){draft}, then predicted only to {}",
            lane.first,
            d + 1 - lane.first,
            lane.last
        ),
        _ => format!(
            "{name}: frames {}–{} ({} frames){draft}",
            lane.first,
            lane.last,
            lane.len()
        ),
    }
}

/// What the pointer is over: the lane, the frame, its stretch and errors there.
fn hover_ui(ui: &mut egui::Ui, lane: &Lane, axis: &LaneAxis, bars: Rect) {
    let Some(p) = ui.ctx().pointer_hover_pos() else {
        return;
    };
    let f = axis.frame_at(((p.x - bars.left()) / bars.width()).clamp(0.0, 1.0) as f64);
    let what = lane.stretch_at(f).map_or("not there", |s| match s.kind {
        StretchKind::Detected => "detected",
        StretchKind::Predicted => "predicted only",
        StretchKind::Grouped => "inside a group",
        StretchKind::Labelled => "labelled",
        StretchKind::Interpolated => "interpolated",
        StretchKind::Missing => "missing",
    });
    ui.label(span_text(lane));
    ui.label(format!("frame {f}: {what}"));
    let errs: Vec<&str> = lane
        .errors
        .iter()
        .filter(|e| e.0 == f)
        .map(|e| e.1.name())
        .collect();
    if !errs.is_empty() {
        ui.label(format!("errors here: {}", errs.join(", ")));
    }
    if !lane.errors.is_empty() {
        ui.label(format!("{} errors on this lane", lane.errors.len()));
    }
    if !lane.linked.is_empty() {
        let ids: Vec<String> = lane.linked.iter().map(|i| i.to_string()).collect();
        let rel = if lane.is_group { "holds" } else { "in groups" };
        ui.label(format!("{rel} {}", ids.join(", ")));
    }
}
