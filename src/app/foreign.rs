//! Another tracker's results over the clip (File → Open results…): a MOT results file (with
//! its `classes.csv`), a KITTI tracking file or any ground-truth format, read as predictions.
//! While loaded, they are drawn over the frame (boxes with ids and classes in a colour of
//! their own, trajectories), the pipeline's boxes dimmed under them, and the evaluation
//! window scores them instead of the pipeline's results (its error navigation included).

use super::paint::{bracket_rect, Mapping};
use super::tags::{priority, result_style, TagLayer, RESULT_TAG};
use super::theme;
use egui::{Painter, Pos2, Stroke};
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

/// The foreign boxes of a 1-based frame (thin outlines with corner brackets), with their
/// trajectories over the last `trail` frames; their tags (`R17 car`, a pill) go to `tags`.
pub fn draw(
    painter: &Painter,
    m: &Mapping,
    f: &ForeignResults,
    (frame, trail): (usize, usize),
    font: &egui::FontId,
    tags: &mut TagLayer,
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
        bracket_rect(painter, rect, Stroke::new(3.0, colour));
        let text = (
            format!("R{} {}", d.id, d.class.map_or("?", |c| c.name())),
            format!("R{}", d.id),
        );
        tags.push_at(
            RESULT_TAG,
            rect,
            text,
            result_style(font),
            priority::FOREGROUND,
        );
    }
}
