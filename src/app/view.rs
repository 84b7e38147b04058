//! The frame view: the frame, zoomable and pannable, with the overlays drawn over it.

use super::{theme, Clip, Command, TrafficscopeApp};
use egui::{emath::RectTransform, Color32, Pos2, Rect, Sense, Stroke, StrokeKind, Vec2};
use trafficscope::analysis::RleMask;
use trafficscope::image::ColorImage;
use trafficscope::pipeline::BBox;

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
fn update_textures(clip: &mut Clip, ctx: &egui::Context, opacity: f32) {
    if let Some((k, img)) = &clip.shown {
        if clip.texture_frame != Some(*k) {
            let image = to_egui_image(img);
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

pub(super) fn dashed_rect(painter: &egui::Painter, r: Rect, stroke: Stroke) {
    let corners = [
        r.left_top(),
        r.right_top(),
        r.right_bottom(),
        r.left_bottom(),
        r.left_top(),
    ];
    for w in corners.windows(2) {
        painter.extend(egui::Shape::dashed_line(&[w[0], w[1]], stroke, 6.0, 4.0));
    }
}

/// The central panel.
pub fn central_ui(app: &mut TrafficscopeApp, ui: &mut egui::Ui) {
    let opacity = app.settings.overlays.mask_opacity;
    let overlays = app.settings.overlays.clone();
    let mut clicked: Option<Option<u32>> = None;
    let line_tool = app.lines.tool;
    let label_mode = app.labelling.mode && !line_tool;
    let mut label_input: Option<(egui::Response, super::labels::Mapping)> = None;
    egui::CentralPanel::default().frame(egui::Frame::NONE.fill(Color32::from_gray(24))).show(ui, |ui| {
        let Some(clip) = app.clip.as_mut() else {
            ui.centered_and_justified(|ui| {
                ui.label("No clip open. File > Open video…, or drop a video or an image folder here.");
            });
            return;
        };
        let ctx = ui.ctx().clone();
        update_textures(clip, &ctx, opacity);
        let (response, painter) = ui.allocate_painter(ui.available_size(), Sense::click_and_drag());
        let area = response.rect;
        let (w, h) = (clip.info.width as f32, clip.info.height as f32);
        let fit = (area.width() / w).min(area.height() / h);
        let scale = fit * clip.view.zoom;
        let image_rect = Rect::from_center_size(area.center() + clip.view.pan, Vec2::new(w * scale, h * scale));
        let screen_from_image = RectTransform::from_to(Rect::from_min_size(Pos2::ZERO, Vec2::new(w, h)), image_rect);
        let image_from_screen = screen_from_image.inverse();
        clip.image_rect = Some(image_rect);

        // Zoom around the pointer; pan by dragging; double-click resets.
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
        let pan_drag = if label_mode || line_tool {
            response.dragged_by(egui::PointerButton::Secondary) || response.dragged_by(egui::PointerButton::Middle)
        } else {
            response.dragged()
        };
        if pan_drag {
            clip.view.pan += response.drag_delta();
        }
        if response.double_clicked() {
            clip.view = super::ViewTransform::default();
        }

        let painter = painter.with_clip_rect(area);
        let Some(texture) = &clip.texture else {
            painter.text(area.center(), egui::Align2::CENTER_CENTER, "Loading…", egui::FontId::proportional(18.0), Color32::GRAY);
            return;
        };
        let uv = Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0));
        painter.image(texture.id(), image_rect, uv, Color32::WHITE);
        let Some(shown_idx) = clip.shown.as_ref().map(|(k, _)| *k) else { return };
        let preview = clip.preview.as_ref().filter(|p| p.frame_idx == shown_idx);
        let store = clip.shown_store();
        let record = if preview.is_some() { None } else { store.record(shown_idx) };
        if overlays.mask && (record.is_some() || preview.is_some()) && clip.mask_frame.map(|k| k.0) == Some(shown_idx) {
            if let Some(t) = &clip.mask_texture {
                painter.image(t.id(), image_rect, uv, Color32::WHITE);
            }
        }
        let to_screen = |b: &BBox| {
            Rect::from_min_max(
                screen_from_image * Pos2::new(b.x as f32, b.y as f32),
                screen_from_image * Pos2::new((b.x + b.w) as f32, (b.y + b.h) as f32),
            )
        };
        let font = egui::FontId::monospace(12.0);

        // Ground truth, dashed, under the detections.
        if overlays.ground_truth && !label_mode {
            if let Some(gt) = &clip.ground_truth {
                let frame_no = shown_idx + 1;
                for o in &gt.objects {
                    if let Some(b) = o.box_at(frame_no) {
                        let ignore = o.is_ignore(b);
                        let color = if ignore { theme::GROUND_TRUTH_IGNORE } else { theme::GROUND_TRUTH };
                        let r = to_screen(&b.bbox);
                        dashed_rect(&painter, r, Stroke::new(1.5, color));
                        painter.text(r.left_bottom(), egui::Align2::LEFT_TOP, format!("GT {} {}", o.id, o.label.name()), font.clone(), color);
                    }
                }
            }
        }

        // Hover: the detected object under the pointer.
        let pointer_in_image = response.hover_pos().map(|p| image_from_screen * p);
        let mut hovered = None;
        if let (Some(p), Some(r)) = (pointer_in_image, record) {
            hovered = r
                .objects
                .iter()
                .filter(|o| {
                    let b = o.bbox;
                    (p.x as f64) >= b.x && (p.x as f64) <= b.x + b.w && (p.y as f64) >= b.y && (p.y as f64) <= b.y + b.h
                })
                .min_by(|a, b| a.bbox.area().total_cmp(&b.bbox.area()))
                .map(|o| o.id);
        }
        if response.clicked() && !label_mode && !line_tool {
            clicked = Some(hovered);
        }

        if let Some(r) = record {
            if overlays.trajectories {
                let from = shown_idx.saturating_sub(overlays.trajectory_len);
                for o in &r.objects {
                    if let Some(summary) = store.objects.get(&o.id) {
                        let pts: Vec<Pos2> = summary
                            .path_between(from, shown_idx)
                            .iter()
                            .map(|p| screen_from_image * Pos2::new(p.x as f32, p.y as f32))
                            .collect();
                        if pts.len() >= 2 {
                            let color = if o.is_group { theme::GROUP } else { theme::class_color(o.class) };
                            painter.add(egui::Shape::line(pts, Stroke::new(2.0, color.gamma_multiply(0.8))));
                        }
                    }
                }
            }
            if overlays.predictions {
                let win = clip.params.search_window as f32;
                for o in &r.objects {
                    let c = screen_from_image * Pos2::new(o.predicted.0 as f32, o.predicted.1 as f32);
                    painter.circle_filled(c, 3.0, theme::PREDICTION);
                    let half = Vec2::splat(win) * scale;
                    painter.rect_stroke(Rect::from_center_size(c, half * 2.0), 0.0, Stroke::new(1.0, theme::PREDICTION.gamma_multiply(0.7)), StrokeKind::Middle);
                }
            }
            if overlays.links {
                for o in r.objects.iter().filter(|o| o.is_group) {
                    let gc = to_screen(&o.bbox).center();
                    // Every object hidden in the group (at any depth), at its estimated place,
                    // with its id: the parent/child links of this frame.
                    for hdn in &o.hidden {
                        let hr = to_screen(&hdn.bbox);
                        painter.extend(egui::Shape::dashed_line(&[gc, hr.center()], Stroke::new(1.5, theme::GROUP), 4.0, 3.0));
                        dashed_rect(&painter, hr, Stroke::new(1.0, theme::class_color(hdn.class).gamma_multiply(0.7)));
                        painter.circle_stroke(hr.center(), 4.0, Stroke::new(1.5, theme::GROUP));
                        painter.text(hr.center() + Vec2::new(5.0, -5.0), egui::Align2::LEFT_BOTTOM, format!("{} in {}", hdn.id, o.id), font.clone(), theme::GROUP);
                    }
                    for child in o.children.iter().filter(|_| o.hidden.is_empty()) {
                        if let Some(cs) = store.objects.get(child) {
                            if let Some(p) = cs.path_between(0, shown_idx).last() {
                                let cp = screen_from_image * Pos2::new(p.x as f32, p.y as f32);
                                painter.extend(egui::Shape::dashed_line(&[gc, cp], Stroke::new(1.5, theme::GROUP), 4.0, 3.0));
                                painter.circle_stroke(cp, 4.0, Stroke::new(1.5, theme::GROUP));
                            }
                        }
                    }
                }
            }
            if overlays.boxes {
                for o in &r.objects {
                    let rect = to_screen(&o.bbox);
                    let color = if o.is_group { theme::GROUP } else { theme::class_color(o.class) };
                    let width = if Some(o.id) == clip.selected { 3.0 } else if Some(o.id) == hovered { 2.5 } else { 1.5 };
                    let color = if Some(o.id) == clip.selected {
                        theme::SELECTED
                    } else if Some(o.id) == hovered {
                        theme::HOVERED
                    } else {
                        color
                    };
                    // In label mode the pipeline's boxes stay in the background.
                    let color = if label_mode { color.gamma_multiply(0.45) } else { color };
                    if o.detected {
                        painter.rect_stroke(rect, 0.0, Stroke::new(width, color), StrokeKind::Outside);
                    } else {
                        dashed_rect(&painter, rect, Stroke::new(width, color.gamma_multiply(0.6)));
                    }
                    let label = if o.is_group { format!("{} group", o.id) } else { format!("{} {}", o.id, o.class) };
                    let galley = painter.layout_no_wrap(label, font.clone(), Color32::BLACK);
                    // Above the box, or inside it when the box touches the top of the view.
                    let above = rect.top() - galley.size().y >= area.top();
                    let top = if above { rect.top() - galley.size().y } else { rect.top() };
                    let bg = Rect::from_min_size(Pos2::new(rect.left(), top), galley.size() + Vec2::new(4.0, 0.0));
                    painter.rect_filled(bg, 0.0, color);
                    painter.galley(bg.min + Vec2::new(2.0, 0.0), galley, Color32::BLACK);
                }
            }
        }

        if let (Some(p), true) = (preview, overlays.boxes) {
            for (d, class) in &p.detections {
                let rect = to_screen(&d.bbox);
                let color = theme::class_color(*class);
                dashed_rect(&painter, rect, Stroke::new(2.0, color));
                painter.text(rect.left_top(), egui::Align2::LEFT_BOTTOM, format!("preview {class}"), font.clone(), color);
            }
        }

        let mapping = super::labels::Mapping { image_rect, scale, size: Vec2::new(w, h) };
        if app.eval.open {
            super::eval_panel::draw_highlights(&app.eval, &painter, &mapping, shown_idx + 1);
        }
        if label_mode {
            super::labels::draw(clip, &app.labelling, &painter, &mapping, shown_idx + 1);
        }
        if label_mode || line_tool || !app.lines.lines.is_empty() {
            label_input = Some((response.clone(), mapping));
        }

        // Status over the frame: its number, and whether it is still being decoded or analysed.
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
        } else if record.is_none() {
            status.push_str(" — not analysed yet");
        } else if !store.is_fresh(shown_idx) {
            status.push_str(" — previous parameters' result (re-analysis under way)");
        }
        if clip.pinned.is_some() {
            status.push_str(if clip.show_pinned { "   [A]" } else { "   [B]" });
        }
        if label_mode {
            status.push_str(&format!("   LABEL MODE (new boxes: {})", app.labelling.new_label.name()));
        }
        let pos = area.left_top() + Vec2::new(8.0, 6.0);
        let galley = painter.layout_no_wrap(status, egui::FontId::proportional(14.0), Color32::WHITE);
        painter.rect_filled(Rect::from_min_size(pos - Vec2::splat(3.0), galley.size() + Vec2::splat(6.0)), 3.0, Color32::from_black_alpha(160));
        painter.galley(pos, galley, Color32::WHITE);
        clip.hovered = hovered;
    });
    if let Some(sel) = clicked {
        app.command(Command::Select(sel));
    }
    if let Some((response, mapping)) = label_input {
        let mut cmds = Vec::new();
        if line_tool {
            cmds = super::lines::view_input(app, &response, &mapping);
        } else if label_mode {
            super::labels::view_input(app, &response, &mapping, &mut cmds);
        }
        // The lines over everything, with their counts up to this frame.
        if let Some(k) = app
            .clip
            .as_ref()
            .and_then(|c| c.shown.as_ref().map(|(k, _)| *k))
        {
            let painter = egui::Painter::new(ui.ctx().clone(), response.layer_id, response.rect);
            super::lines::draw(app, &painter, &mapping, k);
        }
        for c in cmds {
            app.command(c);
        }
    }
}
