//! Another tracker's results over the clip (File → Open results…): a MOT results file (with
//! its `classes.csv`), a KITTI tracking file or any ground-truth format, read as predictions.
//! While loaded, they are drawn over the frame (boxes with ids and classes in a colour of
//! their own, trajectories), the pipeline's boxes dimmed under them, and the evaluation
//! window scores them instead of the pipeline's results (its error navigation included).

use super::paint::{tag, Mapping, TagStyle};
use super::theme;
use egui::{Painter, Pos2, Stroke, StrokeKind};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use trafficscope::ground_truth::{self, Predictions};

/// Loaded results.
pub struct ForeignResults {
    pub path: PathBuf,
    pub predictions: Predictions,
    /// Indices into `predictions.detections`, by 1-based frame.
    by_frame: BTreeMap<usize, Vec<usize>>,
    /// Distinct ids.
    pub ids: usize,
    /// Increases with every load (for caches of derived results).
    pub revision: u64,
}

impl ForeignResults {
    /// Reads a results file; errors name the file and line.
    pub fn read(path: &Path, revision: u64) -> Result<Self, String> {
        let predictions =
            ground_truth::read_predictions(path, &ground_truth::ReadOptions::default())
                .map_err(|e| format!("Cannot open the results {}: {e}", path.display()))?;
        let mut by_frame: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
        for (i, d) in predictions.detections.iter().enumerate() {
            by_frame.entry(d.frame).or_default().push(i);
        }
        let ids = predictions
            .detections
            .iter()
            .map(|d| d.id)
            .collect::<std::collections::BTreeSet<_>>()
            .len();
        Ok(Self {
            path: path.to_path_buf(),
            predictions,
            by_frame,
            ids,
            revision,
        })
    }

    /// The boxes of a 1-based frame.
    pub fn at(&self, frame: usize) -> impl Iterator<Item = &ground_truth::Detection> {
        self.by_frame
            .get(&frame)
            .into_iter()
            .flatten()
            .filter_map(|&i| self.predictions.detections.get(i))
    }
}

/// The foreign boxes of a 1-based frame, with their trajectories over the last `trail` frames.
pub fn draw(
    painter: &Painter,
    m: &Mapping,
    f: &ForeignResults,
    frame: usize,
    trail: usize,
    font: &egui::FontId,
) {
    let colour = theme::FOREIGN;
    let mut paths: BTreeMap<u32, Vec<Pos2>> = BTreeMap::new();
    for k in frame.saturating_sub(trail).max(1)..=frame {
        for d in f.at(k) {
            let b = d.bbox;
            paths
                .entry(d.id)
                .or_default()
                .push(m.point(b.x + b.w / 2.0, b.y + b.h / 2.0));
        }
    }
    for d in f.at(frame) {
        if let Some(p) = paths.get(&d.id) {
            painter.line(p.clone(), Stroke::new(1.5, colour));
        }
        let rect = m.to_screen(&d.bbox);
        painter.rect_stroke(rect, 0.0, Stroke::new(2.0, colour), StrokeKind::Outside);
        tag(painter, tag_text(d), &tag_style(font), |size| {
            tag_spot(rect, size)
        });
    }
}

/// The tags [`draw`] puts on the boxes of a 1-based frame, as id and rectangle: the view
/// reserves them before it places the pipeline's tags, which then keep clear of them.
pub fn tag_rects(
    painter: &Painter,
    m: &Mapping,
    f: &ForeignResults,
    frame: usize,
    font: &egui::FontId,
) -> Vec<(u32, egui::Rect)> {
    let style = tag_style(font);
    f.at(frame)
        .map(|d| {
            let size = super::paint::tag_size(painter, &tag_text(d), &style);
            let spot = tag_spot(m.to_screen(&d.bbox), size);
            (d.id, egui::Rect::from_min_size(spot, size))
        })
        .collect()
}

fn tag_text(d: &ground_truth::Detection) -> String {
    format!("R{} {}", d.id, d.class.map_or("?", |c| c.name()))
}

/// A result's tag: a magenta pill with white text inside its box's bottom-left corner (bound
/// to it), unlike the pipeline's tags and the labels'.
fn tag_style(font: &egui::FontId) -> TagStyle {
    TagStyle {
        text: egui::Color32::WHITE,
        rounding: 6.0,
        ..TagStyle::on(theme::FOREIGN, font.clone())
    }
}

fn tag_spot(rect: egui::Rect, size: egui::Vec2) -> Pos2 {
    Pos2::new(
        rect.left() + 1.0,
        (rect.bottom() - size.y - 1.0).max(rect.top()),
    )
}
