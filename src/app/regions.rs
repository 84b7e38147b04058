//! Regions of interest in the app: drawn on the view like counting lines (the region tool: a
//! drag draws a rectangle to exclude, or to include), listed in the side panel, saved and
//! loaded as the polygons files of `track --roi`. Every change re-runs detection (from the
//! stored raw masks when there are any) with the new region. A CDnet folder's `ROI.bmp` is used
//! by itself when the clip has no regions of its own.

use super::clip::Clip;
use super::command::Command;
pub use super::command::RegionCmd;
use super::paint::Mapping;
use super::theme;
use egui::{Color32, Pos2, Stroke, Vec2};
use std::sync::Arc;
use trafficscope::analysis::rerun::{self, Rerun};
use trafficscope::analysis::{AnalysisHandle, Request};
use trafficscope::pipeline::roi::{self, Polygon, Roi, RoiFile};

/// The regions of the open clip and the tool state.
#[derive(Default)]
pub struct RegionsState {
    pub tool: bool,
    pub exclude: bool,
    pub file: RoiFile,
    /// A CDnet folder's ROI.bmp, used when `file` has no polygon.
    pub cdnet: Option<Arc<Roi>>,
    pub drawing: Option<(Pos2, Pos2)>,
    pub message: Option<String>,
}

impl RegionsState {
    /// Fresh for a newly opened clip (its CDnet ROI.bmp, if any).
    pub fn for_clip(path: &std::path::Path, width: usize, height: usize) -> Self {
        let cdnet = roi::cdnet_roi_beside(path)
            .and_then(|p| Roi::load(&p, width, height).ok())
            .filter(|r| !r.is_whole_frame())
            .map(Arc::new);
        Self {
            exclude: true,
            cdnet,
            ..Default::default()
        }
    }

    /// The region detection uses at a frame size (`None`: the whole frame).
    pub fn roi(&self, width: usize, height: usize) -> Result<Option<Arc<Roi>>, String> {
        if self.file.include.is_empty() && self.file.exclude.is_empty() {
            return Ok(self.cdnet.clone());
        }
        Roi::from_polygons(&self.file, width, height)
            .map(|r| (!r.is_whole_frame()).then(|| Arc::new(r)))
            .map_err(|e| e.to_string())
    }
}

fn rect(a: (f64, f64), b: (f64, f64), name: String) -> Polygon {
    let (x0, x1) = (a.0.min(b.0), a.0.max(b.0));
    let (y0, y1) = (a.1.min(b.1), a.1.max(b.1));
    Polygon {
        name,
        points: vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)],
    }
}

/// Applies one command (the dialogs aside: they are asked for by the command module); a change
/// of the regions re-runs the analysis (`ctx` repaints as it proceeds).
pub fn apply(st: &mut RegionsState, clip: Option<&mut Clip>, ctx: &egui::Context, cmd: RegionCmd) {
    let Some(clip) = clip else {
        return;
    };
    let (w, h) = (clip.info.width, clip.info.height);
    let before = st.file.clone();
    let result: Result<Option<String>, String> = match cmd {
        RegionCmd::ToggleTool => {
            st.tool = !st.tool;
            st.drawing = None;
            Ok(None)
        }
        RegionCmd::SetExclude(e) => {
            st.exclude = e;
            Ok(None)
        }
        RegionCmd::Add { a, b } => {
            let (kind, list) = if st.exclude {
                ("exclude", &mut st.file.exclude)
            } else {
                ("include", &mut st.file.include)
            };
            let name = format!("{kind}{}", list.len() + 1);
            list.push(rect(a, b, name.clone()));
            Ok(Some(format!("added {name}")))
        }
        RegionCmd::Remove { exclude, index } => {
            let list = if exclude {
                &mut st.file.exclude
            } else {
                &mut st.file.include
            };
            if index < list.len() {
                let p = list.remove(index);
                Ok(Some(format!("removed {}", p.name)))
            } else {
                Ok(None)
            }
        }
        RegionCmd::Clear => {
            st.file = RoiFile::default();
            Ok(None)
        }
        RegionCmd::Load(p) => std::fs::read_to_string(&p)
            .map_err(|e| format!("{}: {e}", p.display()))
            .and_then(|t| roi::parse_roi_file(&t, &p).map_err(|e| e.to_string()))
            .and_then(|f| {
                Roi::from_polygons(&f, w, h).map_err(|e| format!("{}: {e}", p.display()))?;
                st.file = f;
                Ok(Some(format!("loaded the regions of {}", p.display())))
            }),
        RegionCmd::Save(p) => super::dialogs::write_json(&p, &st.file)
            .map(|()| Some(format!("saved the regions to {}", p.display()))),
        RegionCmd::LoadDialog | RegionCmd::SaveDialog => return,
    };
    // A region that covers nothing is refused (the file stays as it was).
    let checked = result.and_then(|m| st.roi(w, h).map(|_| m));
    match checked {
        Ok(m) => st.message = m,
        Err(e) => {
            st.file = before.clone();
            st.message = Some(e);
        }
    }
    if st.file != before {
        rerun_with_regions(st, clip, ctx);
    }
}

/// Re-runs detection (and what follows) with the current regions.
pub fn rerun_with_regions(st: &RegionsState, clip: &mut Clip, ctx: &egui::Context) {
    let ctx = ctx.clone();
    let roi = st.roi(clip.info.width, clip.info.height).ok().flatten();
    let notify = move || ctx.request_repaint();
    if let Some(a) = clip.analysis.take() {
        a.cancel();
    }
    clip.preview = None;
    clip.generation += 1;
    clip.settle();
    let all_raw = clip.store.finished && clip.store.records.iter().all(|r| r.raw.is_some());
    let plan = if all_raw {
        Rerun::Detection
    } else {
        Rerun::Background
    };
    let (path, cache) = (clip.path.clone(), clip.frames.cache());
    let r = roi.clone();
    let n = notify.clone();
    let full = move |p| AnalysisHandle::start(Request::clip(path).within(r).filling(cache), p, n);
    let params = clip.params.clone();
    clip.analysis = rerun::start(plan, &mut clip.store, &params, roi, full, notify);
}

/// Pointer input of the region tool: a drag draws a rectangle.
pub fn view_input(st: &mut RegionsState, response: &egui::Response, m: &Mapping) -> Vec<Command> {
    let mut cmds = Vec::new();
    if let Some((a, q)) = super::paint::drag_ends(response, m, &mut st.drawing) {
        if (a.x - q.x).abs() >= 3.0 && (a.y - q.y).abs() >= 3.0 {
            cmds.push(Command::Regions(RegionCmd::Add {
                a: (f64::from(a.x), f64::from(a.y)),
                b: (f64::from(q.x), f64::from(q.y)),
            }));
        }
    }
    cmds
}

/// Draws the regions: included ones outlined, excluded ones outlined and shaded, with names.
pub fn draw(st: &RegionsState, painter: &egui::Painter, m: &Mapping) {
    let pt = |p: (f64, f64)| m.image_rect.min + Vec2::new(p.0 as f32, p.1 as f32) * m.scale;
    let font = egui::FontId::proportional(12.0);
    for (polys, colour, fill) in [
        (
            &st.file.include,
            theme::REGION_INCLUDE,
            Color32::TRANSPARENT,
        ),
        (
            &st.file.exclude,
            theme::REGION_EXCLUDE,
            theme::REGION_EXCLUDE.gamma_multiply(0.25),
        ),
    ] {
        for p in polys {
            let pts: Vec<Pos2> = p.points.iter().map(|&q| pt(q)).collect();
            painter.add(egui::Shape::convex_polygon(pts.clone(), fill, Stroke::NONE));
            painter.add(egui::Shape::closed_line(
                pts.clone(),
                Stroke::new(2.0, colour),
            ));
            if let Some(first) = pts.first() {
                painter.text(
                    *first + Vec2::new(4.0, 2.0),
                    egui::Align2::LEFT_TOP,
                    &p.name,
                    font.clone(),
                    colour,
                );
            }
        }
    }
    if let Some((a, b)) = st.drawing {
        let r = egui::Rect::from_two_pos(
            pt((f64::from(a.x), f64::from(a.y))),
            pt((f64::from(b.x), f64::from(b.y))),
        );
        painter.rect_stroke(
            r,
            0.0,
            Stroke::new(2.0, theme::SELECTED),
            egui::StrokeKind::Middle,
        );
    }
}

/// The regions section of the side panel.
pub fn panel_ui(st: &RegionsState, ui: &mut egui::Ui, out: &mut Vec<Command>) {
    let mut cmds = Vec::new();
    ui.heading("Regions of interest");
    ui.horizontal_wrapped(|ui| {
        if ui
            .selectable_label(st.tool, "Draw a region")
            .on_hover_text("then drag a rectangle on the frame")
            .clicked()
        {
            cmds.push(RegionCmd::ToggleTool);
        }
        let mut exclude = st.exclude;
        ui.radio_value(&mut exclude, true, "exclude");
        ui.radio_value(&mut exclude, false, "include");
        if exclude != st.exclude {
            cmds.push(RegionCmd::SetExclude(exclude));
        }
        if ui.button("Load…").clicked() {
            cmds.push(RegionCmd::LoadDialog);
        }
        let any = !(st.file.include.is_empty() && st.file.exclude.is_empty());
        if ui.add_enabled(any, egui::Button::new("Save…")).clicked() {
            cmds.push(RegionCmd::SaveDialog);
        }
        if ui
            .add_enabled(any, egui::Button::new("Remove all"))
            .clicked()
        {
            cmds.push(RegionCmd::Clear);
        }
    });
    if st.file.include.is_empty() && st.file.exclude.is_empty() {
        ui.weak(match &st.cdnet {
            Some(r) => format!("The CDnet region ({}) is used.", r.origin),
            None => "Detection uses the whole frame.".into(),
        });
    }
    for (exclude, polys) in [(false, &st.file.include), (true, &st.file.exclude)] {
        for (index, p) in polys.iter().enumerate() {
            ui.horizontal(|ui| {
                ui.strong(&p.name);
                ui.weak(if exclude { "excluded" } else { "included" });
                if ui.small_button("Remove").clicked() {
                    cmds.push(RegionCmd::Remove { exclude, index });
                }
            });
        }
    }
    if let Some(m) = &st.message {
        ui.weak(m.clone());
    }
    ui.separator();
    out.extend(cmds.into_iter().map(Command::Regions));
}
