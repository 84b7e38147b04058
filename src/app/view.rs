//! The frame view: the frame, zoomable and pannable, with the overlays drawn over it.

use super::clip::{Clip, ViewTransform};
use super::command::Command;
use super::eval_panel::EvalState;
use super::labels::LabelState;
use super::lanes::LanesState;
use super::lines::LinesState;
use super::paint::{dashed_rect, tag, tag_size, Mapping, TagStyle};
use super::regions::RegionsState;
use super::settings::Overlays;
use super::tags::{self, priority, TagLayer};
use super::theme;
use egui::{Color32, Pos2, Rect, Sense, Stroke, StrokeKind, Vec2};
use trafficscope::analysis::{AnalysisStore, FrameRecord, RleMask};
use trafficscope::image::ColorImage;

/// The least height the frame view keeps, whatever is docked under it (points).
pub const MIN_FRAME_H: f32 = 200.0;

/// What a dock under the frame may take, shared with `sharing` docks still to lay out, so that
/// the frame keeps [`MIN_FRAME_H`].
pub fn dock_room(ui: &egui::Ui, sharing: usize) -> f32 {
    let left = ui.available_rect_before_wrap().height() - MIN_FRAME_H;
    (left / sharing.max(1) as f32).max(60.0)
}

/// BGR → an egui image (RGB, opaque).
pub fn to_egui_image(img: &ColorImage) -> egui::ColorImage {
    let mut rgb = Vec::with_capacity(img.width * img.height * 3);
    for px in img.data.chunks_exact(3) {
        rgb.extend_from_slice(&[px[2], px[1], px[0]]);
    }
    egui::ColorImage::from_rgb([img.width, img.height], &rgb)
}

/// A mask as a tinted, transparent image.
pub fn mask_image(mask: &RleMask, color: Color32) -> egui::ColorImage {
    let (w, h) = (mask.width as usize, mask.height as usize);
    let mut pixels = vec![Color32::TRANSPARENT; w * h];
    for &(s, l) in &mask.runs {
        pixels[s as usize..(s + l) as usize].fill(color);
    }
    egui::ColorImage {
        size: [w, h],
        pixels,
        source_size: Vec2::new(w as f32, h as f32),
    }
}

/// Uploads the frame on screen and its mask as textures when they changed.
fn update_textures(clip: &mut Clip, ctx: &egui::Context, overlays: &super::settings::Overlays) {
    let opacity = overlays.mask_opacity;
    let picture = overlays.picture.clamped();
    if let Some((k, img)) = &clip.shown {
        if clip.texture_frame != Some(*k) || clip.texture_picture != picture {
            let image = if picture.is_identity() {
                to_egui_image(img)
            } else {
                to_egui_image(&picture.apply(img))
            };
            clip.texture_picture = picture;
            match &mut clip.texture {
                Some(t) => t.set(image, egui::TextureOptions::NEAREST),
                None => {
                    clip.texture =
                        Some(ctx.load_texture("frame", image, egui::TextureOptions::NEAREST))
                }
            }
            clip.texture_frame = Some(*k);
        }
        // The mask shown: the preview's, A's or B's; the key says which, for this frame.
        let tag = if clip.preview.as_ref().is_some_and(|p| p.frame_idx == *k) {
            2
        } else if clip.show_pinned && clip.pinned.is_some() {
            1
        } else {
            0
        };
        let mask_key = (*k, clip.generation, tag);
        let mask = match tag {
            2 => clip.preview.as_ref().map(|p| &p.mask),
            _ => clip.shown_store().record(*k).map(|r| &r.mask),
        };
        if let Some(mask) = mask {
            if clip.mask_frame != Some(mask_key) {
                let tint = theme::MASK.gamma_multiply(opacity);
                let image = mask_image(mask, tint);
                match &mut clip.mask_texture {
                    Some(t) => t.set(image, egui::TextureOptions::NEAREST),
                    None => {
                        clip.mask_texture =
                            Some(ctx.load_texture("mask", image, egui::TextureOptions::NEAREST))
                    }
                }
                clip.mask_frame = Some(mask_key);
            }
        }
    }
}

/// What the view draws with: the painter (clipped to the view), the mapping and the font.
struct Canvas<'a> {
    painter: &'a egui::Painter,
    m: Mapping,
    font: egui::FontId,
    /// The frame's tags, placed at the end so that none overlaps another.
    tags: std::cell::RefCell<TagLayer>,
}

/// What the frame view shows and changes: the clip (its textures, view, hovered object), the
/// tools' drawing state and label mode's gestures.
pub struct ViewParts<'a> {
    pub clip: Option<&'a mut Clip>,
    pub overlays: &'a Overlays,
    pub lines: &'a mut LinesState,
    pub regions: &'a mut RegionsState,
    pub labelling: &'a mut LabelState,
    pub lanes: &'a LanesState,
    pub eval: &'a EvalState,
    /// The press under way closes a menu and does nothing on the frame.
    pub press_blocked: bool,
}

/// The central panel.
pub fn central_ui(mut app: ViewParts<'_>, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
    let overlays = app.overlays.clone();
    let line_tool = app.lines.tool;
    let region_tool = app.regions.tool && !line_tool;
    let drawing_tool = line_tool || region_tool;
    let regions = !(app.regions.file.include.is_empty() && app.regions.file.exclude.is_empty());
    let label_mode = app.labelling.mode && !drawing_tool;
    let mut clicked: Option<Option<u32>> = None;
    let mut label_input: Option<(egui::Response, Mapping)> = None;
    let frame = egui::Frame::NONE.fill(theme::VIEW_BG);
    egui::CentralPanel::default().frame(frame).show(ui, |ui| {
        let Some(clip) = app.clip.as_deref_mut() else {
            return draw_no_clip(ui);
        };
        update_textures(clip, ui.ctx(), &overlays);
        let (response, painter) = ui.allocate_painter(ui.available_size(), Sense::click_and_drag());
        let m = navigate(clip, ui, &response, label_mode || drawing_tool);
        let area = response.rect;
        let painter = painter.with_clip_rect(area);
        let c = Canvas {
            painter: &painter,
            m,
            font: egui::FontId::monospace(12.0),
            tags: std::cell::RefCell::new(TagLayer::default()),
        };
        let Some(texture) = &clip.texture else {
            return draw_loading(&painter, area);
        };
        let uv = Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0));
        painter.image(texture.id(), m.image_rect, uv, Color32::WHITE);
        let Some(shown_idx) = clip.shown.as_ref().map(|(k, _)| *k) else {
            return;
        };
        let preview = clip.preview.as_ref().filter(|p| p.frame_idx == shown_idx);
        let store = clip.shown_store();
        let record = if preview.is_some() {
            None
        } else {
            store.record(shown_idx)
        };
        if overlays.mask
            && (record.is_some() || preview.is_some())
            && clip.mask_frame.map(|k| k.0) == Some(shown_idx)
        {
            if let Some(t) = &clip.mask_texture {
                painter.image(t.id(), m.image_rect, uv, Color32::WHITE);
            }
        }
        if let (Some(gt), true) = (&clip.ground_truth, overlays.ground_truth && !label_mode) {
            draw_ground_truth(&c, gt, shown_idx + 1);
        }
        let hovered = response
            .hover_pos()
            .map(|p| m.to_image(p))
            .zip(record)
            .and_then(|(p, r)| object_at(r, p))
            .filter(|id| !app.lanes.hides(*id));
        let blocked = app.press_blocked;
        if response.clicked() && !label_mode && !drawing_tool && !blocked {
            clicked = Some(hovered);
        }
        if let Some(r) = record {
            // In label mode only the label's selection is highlighted (never two at once).
            let selected = clip.selected.filter(|_| !label_mode);
            let look = Look {
                selected,
                hovered: hovered.filter(|_| !label_mode),
                // Under another tracker's results, the pipeline's boxes are dimmed.
                label_mode: label_mode || clip.foreign.is_some(),
                search_window: clip.params.search_window as f32,
                hidden: &app.lanes.hidden,
            };
            draw_pipeline(&c, store, r, &overlays, shown_idx, &look);
        }
        if let (Some(f), true) = (&clip.foreign, overlays.boxes) {
            draw_foreign(&c, f, &overlays, shown_idx);
        }
        if let (Some(p), true) = (preview, overlays.boxes) {
            draw_preview(&c, p);
        }
        if app.eval.open {
            let at = (shown_idx + 1, clip.foreign.is_some());
            super::eval_panel::draw_highlights(
                app.eval,
                c.painter,
                &m,
                at,
                &mut c.tags.borrow_mut(),
            );
        }
        if label_mode {
            let at = (&m, shown_idx + 1);
            super::labels::draw(clip, app.labelling, &painter, at, &mut c.tags.borrow_mut());
        }
        if (label_mode || drawing_tool || regions || !app.lines.lines.is_empty()) && !blocked {
            label_input = Some((response.clone(), m));
        }
        let new_label = label_mode.then_some(app.labelling.new_label);
        let status = status_text(clip, shown_idx, new_label);
        let drawn = finish_tags(c, &status, area, response.hover_pos());
        draw_status(&painter, with_hidden(status, drawn.hidden), area);
        clip.hovered = hovered;
        clip.tags_drawn = drawn.placed;
    });
    if let Some(sel) = clicked {
        cmds.push(Command::Select(sel));
    }
    if let Some((response, mapping)) = label_input {
        tool_input(
            &mut app,
            ui,
            &response,
            &mapping,
            (line_tool, label_mode),
            cmds,
        );
    }
}

/// "Loading…" where the frame will be, until its first texture.
fn draw_loading(painter: &egui::Painter, area: Rect) {
    painter.text(
        area.center(),
        egui::Align2::CENTER_CENTER,
        "Loading…",
        egui::FontId::proportional(18.0),
        theme::MUTED,
    );
}

/// What the view says with no clip open.
fn draw_no_clip(ui: &mut egui::Ui) {
    ui.centered_and_justified(|ui| {
        ui.label("No clip open. File > Open video…, or drop a video or an image folder here.");
    });
}

/// Another tracker's boxes (and trails, with the trajectories overlay).
fn draw_foreign(
    c: &Canvas,
    f: &super::foreign::ForeignResults,
    overlays: &super::settings::Overlays,
    shown_idx: usize,
) {
    let trail = if overlays.trajectories {
        overlays.trajectory_len
    } else {
        0
    };
    let at = (shown_idx + 1, trail);
    super::foreign::draw(c.painter, &c.m, f, at, &c.font, &mut c.tags.borrow_mut());
}

/// The status tag's look.
fn status_style() -> TagStyle {
    TagStyle {
        font: egui::FontId::proportional(14.0),
        fill: theme::STATUS_BG,
        text: Color32::WHITE,
        rounding: 3.0,
        pad: Vec2::splat(6.0),
        stroke: Stroke::NONE,
    }
}

/// Where the status tag goes: the top-left corner of the view.
fn status_corner(area: Rect) -> Pos2 {
    area.left_top() + Vec2::new(5.0, 3.0)
}

/// The status tag in the top-left corner of the view.
fn draw_status(painter: &egui::Painter, status: String, area: Rect) {
    tag(painter, status, &status_style(), |_| status_corner(area));
}

/// The status with the count of tags left out for want of room.
fn with_hidden(status: String, hidden: usize) -> String {
    match hidden {
        0 => status,
        1 => format!("{status}   1 tag hidden: point at a box"),
        n => format!("{status}   {n} tags hidden: point at a box"),
    }
}

/// Places and paints the frame's tags (the boxes' under the pointer first), clear of the
/// status tag — with room for the count of hidden tags it may get.
fn finish_tags(c: Canvas, status: &str, area: Rect, pointer: Option<Pos2>) -> tags::Drawn {
    let room = with_hidden(status.to_string(), 999);
    let size = tag_size(c.painter, &room, &status_style());
    let mut layer = c.tags.into_inner();
    layer.keep_clear(Rect::from_min_size(status_corner(area), size));
    layer.finish(c.painter, area, pointer)
}

/// The mapping of the frame as the view shows it in this frame; then zoom around the pointer
/// (wheel), pan (drag; right or middle drag while a tool takes the left button), reset on
/// double-click, for the next.
fn navigate(clip: &mut Clip, ui: &egui::Ui, response: &egui::Response, tool: bool) -> Mapping {
    let area = response.rect;
    let (w, h) = (clip.info.width as f32, clip.info.height as f32);
    let fit = (area.width() / w).min(area.height() / h);
    let scale = fit * clip.view.zoom;
    let image_rect = Rect::from_center_size(
        area.center() + clip.view.pan,
        Vec2::new(w * scale, h * scale),
    );
    clip.image_rect = Some(image_rect);
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            let factor = (scroll / 200.0).exp();
            let new_zoom = (clip.view.zoom * factor).clamp(0.1, 40.0);
            if let Some(p) = response.hover_pos() {
                let anchor = p - area.center() - clip.view.pan;
                clip.view.pan -= anchor * (new_zoom / clip.view.zoom - 1.0);
            }
            clip.view.zoom = new_zoom;
        }
    }
    let pan_drag = if tool {
        response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
    } else {
        response.dragged()
    };
    if pan_drag {
        clip.view.pan += response.drag_delta();
    }
    if response.double_clicked() {
        clip.view = ViewTransform::default();
    }
    Mapping {
        image_rect,
        scale,
        size: Vec2::new(w, h),
    }
}

/// Ground truth's boxes, dashed, under the detections, with their tags (`G7 car`, dark and
/// outlined in the box's colour).
fn draw_ground_truth(c: &Canvas, gt: &trafficscope::ground_truth::GroundTruth, frame_no: usize) {
    for o in &gt.objects {
        if let Some(b) = o.box_at(frame_no) {
            let color = if o.is_ignore(b) {
                theme::GROUND_TRUTH_IGNORE
            } else {
                theme::GROUND_TRUTH
            };
            let r = c.m.to_screen(&b.bbox);
            dashed_rect(c.painter, r, Stroke::new(1.5, color));
            let text = (
                format!("G{} {}", o.id, o.label.name()),
                format!("G{}", o.id),
            );
            let style = tags::label_style(color, color, &c.font);
            c.tags
                .borrow_mut()
                .push(tags::GROUND_TRUTH_TAG, r, text, style);
        }
    }
}

/// The detected object under image point `p` (the smallest box holding it).
fn object_at(r: &FrameRecord, p: Pos2) -> Option<u32> {
    let (x, y) = (f64::from(p.x), f64::from(p.y));
    r.objects
        .iter()
        .filter(|o| {
            x >= o.bbox.x && x <= o.bbox.x + o.bbox.w && y >= o.bbox.y && y <= o.bbox.y + o.bbox.h
        })
        .min_by(|a, b| a.bbox.area().total_cmp(&b.bbox.area()))
        .map(|o| o.id)
}

fn draw_trajectories(
    c: &Canvas,
    store: &AnalysisStore,
    r: &FrameRecord,
    span: (usize, usize),
    look: &Look<'_>,
) {
    let (from, to) = span;
    for o in r.objects.iter().filter(|o| !look.hidden.contains(&o.id)) {
        let Some(summary) = store.objects.get(&o.id) else {
            continue;
        };
        // Each point where this frame shows its place (the same unless stabilising).
        let at = |p: &trafficscope::analysis::PathPoint| {
            let (x, y) = super::motion_plot::to_shown(store, r, p.frame_idx, (p.x, p.y));
            c.m.point(x, y)
        };
        let pts: Vec<Pos2> = summary.path_between(from, to).iter().map(at).collect();
        if pts.len() >= 2 {
            let color = if o.is_group {
                theme::GROUP
            } else {
                theme::class_color(o.class)
            };
            c.painter.add(egui::Shape::line(
                pts,
                Stroke::new(2.0, color.gamma_multiply(0.8)),
            ));
        }
    }
}

/// Kalman predictions with their search windows.
fn draw_predictions(c: &Canvas, r: &FrameRecord, search_window: f32) {
    for o in &r.objects {
        let p = c.m.point(o.predicted.0, o.predicted.1);
        c.painter.circle_filled(p, 3.0, theme::PREDICTION);
        let half = Vec2::splat(search_window) * c.m.scale;
        let stroke = Stroke::new(1.0, theme::PREDICTION.gamma_multiply(0.7));
        c.painter.rect_stroke(
            Rect::from_center_size(p, half * 2.0),
            0.0,
            stroke,
            StrokeKind::Middle,
        );
    }
}

/// Every object hidden in a group (at any depth), at its estimated place, with its id: the
/// parent/child links of this frame.
fn draw_links(c: &Canvas, store: &AnalysisStore, r: &FrameRecord, shown_idx: usize) {
    let link = Stroke::new(1.5, theme::GROUP);
    for o in r.objects.iter().filter(|o| o.is_group) {
        let gc = c.m.to_screen(&o.bbox).center();
        for hdn in &o.hidden {
            let hr = c.m.to_screen(&hdn.bbox);
            c.painter
                .extend(egui::Shape::dashed_line(&[gc, hr.center()], link, 4.0, 3.0));
            dashed_rect(
                c.painter,
                hr,
                Stroke::new(1.0, theme::class_color(hdn.class).gamma_multiply(0.7)),
            );
            c.painter.circle_stroke(hr.center(), 4.0, link);
            let text = (format!("{} in {}", hdn.id, o.id), hdn.id.to_string());
            let style = tags::label_style(theme::GROUP, theme::GROUP, &c.font);
            let rank = priority::MEMBER;
            c.tags
                .borrow_mut()
                .push_at(tags::MEMBER_TAG, hr, text, style, rank);
        }
        for child in o.children.iter().filter(|_| o.hidden.is_empty()) {
            let last = store
                .objects
                .get(child)
                .and_then(|cs| cs.path_between(0, shown_idx).last().copied());
            if let Some(p) = last {
                let cp = c.m.point(p.x, p.y);
                c.painter
                    .extend(egui::Shape::dashed_line(&[gc, cp], link, 4.0, 3.0));
                c.painter.circle_stroke(cp, 4.0, link);
            }
        }
    }
}

/// The tracked objects' boxes with their ids; `highlight(id)`: `Some(true)` selected,
/// `Some(false)` hovered. Dashed while only predicted; faint while tentative; dimmed in label
/// mode.
fn draw_boxes(
    c: &Canvas,
    r: &FrameRecord,
    highlight: impl Fn(u32) -> Option<bool>,
    label_mode: bool,
    hidden: &std::collections::HashSet<u32>,
) {
    for o in r.objects.iter().filter(|o| !hidden.contains(&o.id)) {
        let rect = c.m.to_screen(&o.bbox);
        let (color, width) = match highlight(o.id) {
            Some(true) => (theme::SELECTED, 3.0),
            Some(false) => (theme::HOVERED, 2.5),
            None if o.is_group => (theme::GROUP, 1.5),
            None => (theme::class_color(o.class), 1.5),
        };
        // In label mode the pipeline's boxes stay in the background; a tentative object (not
        // confirmed yet: neither counted nor written) is drawn faint and thin.
        let color = if label_mode {
            color.gamma_multiply(0.45)
        } else {
            color
        };
        let (color, width) = if o.confirmed {
            (color, width)
        } else {
            (color.gamma_multiply(0.5), 1.0)
        };
        if o.detected {
            c.painter
                .rect_stroke(rect, 0.0, Stroke::new(width, color), StrokeKind::Outside);
        } else {
            dashed_rect(
                c.painter,
                rect,
                Stroke::new(width, color.gamma_multiply(0.6)),
            );
        }
        let label = match (o.is_group, o.confirmed) {
            (true, _) => format!("{} group", o.id),
            (false, true) => format!("{} {}", o.id, o.class),
            (false, false) => format!("{} {} (tentative)", o.id, o.class),
        };
        // The selected and hovered objects' tags first, the others around them; under labels
        // or results, after theirs.
        let rank = match (highlight(o.id), label_mode) {
            (Some(_), _) => priority::SELECTED,
            (None, true) => priority::DIMMED,
            (None, false) => priority::OBJECT,
        };
        let style = tags::track_style(color, &c.font);
        let text = (label, o.id.to_string());
        c.tags.borrow_mut().push_at(o.id, rect, text, style, rank);
    }
}

/// The status over the frame: its number, and whether it is still being decoded or analysed.
fn status_text(
    clip: &Clip,
    shown_idx: usize,
    label_mode: Option<trafficscope::ground_truth::Label>,
) -> String {
    let preview = clip.preview.as_ref().filter(|p| p.frame_idx == shown_idx);
    let store = clip.shown_store();
    let mut status = format!("frame {}", shown_idx + 1);
    if !clip.is_current_shown() {
        status.push_str(&format!(" (decoding frame {}…)", clip.time.frame_no()));
    }
    if let Some(p) = preview {
        status.push_str(&format!(
            " — preview with the new parameters ({}); re-analysis at frame {}",
            if p.exact { "exact" } else { "approximate" },
            clip.store.frames_done()
        ));
    } else if store.record(shown_idx).is_none() {
        status.push_str(" — not analysed yet");
    } else if !store.is_fresh(shown_idx) {
        status.push_str(" — previous parameters' result (re-analysis under way)");
    }
    if clip.pinned.is_some() {
        status.push_str(if clip.show_pinned { "   [A]" } else { "   [B]" });
    }
    if let Some(label) = label_mode {
        status.push_str(&format!("   LABEL MODE (new boxes: {})", label.name()));
    }
    status
}

/// The line tool's or label mode's pointer input, and the counting lines over everything.
fn tool_input(
    app: &mut ViewParts<'_>,
    ui: &egui::Ui,
    response: &egui::Response,
    mapping: &Mapping,
    (line_tool, label_mode): (bool, bool),
    out: &mut Vec<Command>,
) {
    let mut cmds = Vec::new();
    if line_tool {
        cmds = super::lines::view_input(app.lines, response, mapping);
    } else if app.regions.tool {
        cmds = super::regions::view_input(app.regions, response, mapping);
    } else if let (true, Some(clip)) = (label_mode, app.clip.as_deref()) {
        super::labels::view_input(clip, app.labelling, response, mapping, &mut cmds);
    }
    // The lines over everything, with their counts up to this frame.
    let clip = app.clip.as_deref();
    if let Some((clip, k)) = clip.and_then(|c| c.shown.as_ref().map(|(k, _)| (c, *k))) {
        let painter = egui::Painter::new(ui.ctx().clone(), response.layer_id, response.rect);
        super::regions::draw(app.regions, &painter, mapping);
        super::lines::draw(app.lines, clip, &painter, mapping, k);
    }
    out.extend(cmds);
}

/// How the pipeline's objects are drawn in this frame.
struct Look<'a> {
    /// Tracks hidden by the lanes' minimum length.
    hidden: &'a std::collections::HashSet<u32>,
    selected: Option<u32>,
    hovered: Option<u32>,
    label_mode: bool,
    search_window: f32,
}

/// The pipeline's overlays of one frame: trajectories, predictions, links, boxes.
fn draw_pipeline(
    c: &Canvas,
    store: &AnalysisStore,
    r: &FrameRecord,
    overlays: &super::settings::Overlays,
    shown_idx: usize,
    look: &Look<'_>,
) {
    if overlays.trajectories {
        let span = (shown_idx.saturating_sub(overlays.trajectory_len), shown_idx);
        draw_trajectories(c, store, r, span, look);
    }
    if overlays.predictions {
        draw_predictions(c, r, look.search_window);
    }
    if overlays.links {
        draw_links(c, store, r, shown_idx);
    }
    if overlays.boxes {
        let highlight = |id: u32| {
            if Some(id) == look.selected {
                Some(true)
            } else if Some(id) == look.hovered {
                Some(false)
            } else {
                None
            }
        };
        draw_boxes(c, r, highlight, look.label_mode, look.hidden);
    }
}

/// A parameter change's preview: its detections, dashed, with their classes.
fn draw_preview(c: &Canvas, p: &trafficscope::analysis::Preview) {
    for (d, class) in &p.detections {
        let rect = c.m.to_screen(&d.bbox);
        let color = theme::class_color(*class);
        dashed_rect(c.painter, rect, Stroke::new(2.0, color));
        // On a background like every other tag, placed clear of the others.
        let style = tags::track_style(color, &c.font);
        let text = (format!("preview {class}"), "preview".to_string());
        c.tags
            .borrow_mut()
            .push(tags::PREVIEW_TAG, rect, text, style);
    }
}
