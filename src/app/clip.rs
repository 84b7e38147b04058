//! An open clip and everything the app keeps about it: frames, analysis, view, ground truth,
//! labels, A/B.

use super::foreign::ForeignResults;
use std::path::PathBuf;
use std::sync::Arc;
use trafficscope::analysis::{AnalysisHandle, AnalysisStore};
use trafficscope::eval;
use trafficscope::ground_truth::GroundTruth;
use trafficscope::image::ColorImage;
use trafficscope::labelling::session::LabelSession;
use trafficscope::video::SourceInfo;
use trafficscope::viewer::frames::FrameServer;
use trafficscope::viewer::playback::TimeControl;
use trafficscope::Params;

/// Which objects the list shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ClassFilter {
    #[default]
    All,
    Only(trafficscope::class::Class),
    Groups,
}

/// Zoom and pan of the frame view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewTransform {
    /// 1 = the frame fits the view.
    pub zoom: f32,
    /// Offset of the frame's centre from the view's centre, in screen points.
    pub pan: egui::Vec2,
}

impl Default for ViewTransform {
    fn default() -> Self {
        Self {
            zoom: 1.0,
            pan: egui::Vec2::ZERO,
        }
    }
}

/// Scores of one analysis against the loaded ground truth, and the objects it counted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scores {
    pub summary: eval::Summary,
    pub counted: u32,
}

impl std::ops::Deref for Scores {
    type Target = eval::Summary;
    fn deref(&self) -> &eval::Summary {
        &self.summary
    }
}

/// A pinned parameter set with its results (the "A" of an A/B comparison).
pub struct Pinned {
    pub params: Params,
    pub store: AnalysisStore,
    pub generation: u64,
}

/// The cached result of comparing A and B.
pub struct Comparison {
    pub key: (u64, u64),
    pub diffs: Vec<trafficscope::experiment::compare::FrameDifferences>,
    pub a: Option<Scores>,
    pub b: Option<Scores>,
}

/// An open clip and everything derived from it.
pub struct Clip {
    pub path: PathBuf,
    /// The app's data folder (labels of clips in folders the user cannot write go there).
    pub data_dir: Option<PathBuf>,
    pub info: SourceInfo,
    pub frames: FrameServer,
    pub analysis: Option<AnalysisHandle>,
    pub store: AnalysisStore,
    pub time: TimeControl,
    pub params: Params,
    /// Where `params` came from (the clip's own, the default preset, …), as the parameters
    /// panel says.
    pub params_origin: String,
    /// The frame on screen (its index and pixels): overlays are drawn for this frame, which is
    /// the requested one as soon as it is decoded.
    pub shown: Option<(usize, Arc<ColorImage>)>,
    pub texture: Option<egui::TextureHandle>,
    pub(crate) texture_frame: Option<usize>,
    /// The picture adjustment the frame texture was made with.
    pub(crate) texture_picture: trafficscope::viewer::adjust::ViewAdjust,
    pub mask_texture: Option<egui::TextureHandle>,
    /// (frame, generation, source) of the mask texture.
    pub(crate) mask_frame: Option<(usize, u64, u8)>,
    pub selected: Option<u32>,
    pub hovered: Option<u32>,
    pub view: ViewTransform,
    /// Where the frame was drawn last, in screen points.
    pub image_rect: Option<egui::Rect>,
    /// The ground truth the view and the evaluation use (the labels' current state).
    pub ground_truth: Option<GroundTruth>,
    pub ground_truth_path: Option<PathBuf>,
    /// The labels being edited, and the file they are saved to.
    pub labels: Option<LabelSession>,
    /// The editor revision `ground_truth` was taken at.
    pub(crate) labels_seen: u64,
    /// Increases whenever the ground truth changes (for caches of derived results).
    pub labels_revision: u64,
    /// The current frame with changed parameters, until the re-analysis reaches it.
    pub preview: Option<trafficscope::analysis::Preview>,
    pub pinned: Option<Pinned>,
    /// Whether the view shows A (the pinned set) instead of B.
    pub show_pinned: bool,
    pub comparison: Option<Comparison>,
    /// Increases with every new run (for caches of derived results).
    pub generation: u64,
    /// The objects' tags drawn on the last frame (object id, screen rectangle): none overlaps.
    pub tags_drawn: Vec<(u32, egui::Rect)>,
    /// Another tracker's results under review (File → Open results…): drawn over the frame
    /// and scored by the evaluation window instead of the pipeline's.
    pub foreign: Option<ForeignResults>,
    /// The last finished run's counts and objects (no per-frame records), which the panels keep
    /// showing while a re-run is under way, until its own results are complete.
    pub settled: Option<AnalysisStore>,
    /// (frame, generation, initial model known) of the last preview computed or found
    /// impossible: each is tried once.
    pub(crate) preview_tried: Option<(usize, u64, bool)>,
}

impl Clip {
    /// The results the view shows: A's when it is asked for and pinned, else the current ones.
    pub fn shown_store(&self) -> &AnalysisStore {
        match (&self.pinned, self.show_pinned) {
            (Some(p), true) => &p.store,
            _ => &self.store,
        }
    }

    /// The results the counts, the counts plot and the object list show, and whether they are
    /// being updated: while a re-run is under way, the last finished run's (so that nothing
    /// drops to 0 or jumps), else what [`Self::shown_store`] shows.
    pub fn panel_store(&self) -> (&AnalysisStore, bool) {
        let showing_a = self.show_pinned && self.pinned.is_some();
        match &self.settled {
            Some(s) if !(self.store.finished || showing_a) => (s, true),
            _ => (self.shown_store(), false),
        }
    }

    /// Before a re-run replaces the results: keeps the finished ones for the panels (a run
    /// interrupted by another change keeps the last finished results, not its part).
    pub(crate) fn settle(&mut self) {
        if self.store.finished {
            let records = std::mem::take(&mut self.store.records);
            self.settled = Some(self.store.clone());
            self.store.records = records;
        }
    }

    /// The parameters the results of frames a re-run has not reached yet were made with.
    pub(crate) fn shown_params(&self) -> Option<Params> {
        match &self.settled {
            Some(s) if !self.store.finished => s.params.clone(),
            _ => self.store.params.clone(),
        }
    }

    /// Keeps the preview of the current frame: while a re-run has not reached it (and the clip
    /// is not playing), the frame with the parameters in use, computed at once from the results
    /// shown; none once the re-run has reached it.
    pub(crate) fn update_preview(&mut self) {
        let k = self.time.frame_idx;
        let running = self.analysis.is_some() && !self.store.finished;
        if !running || self.store.is_fresh(k) || self.time.playing {
            self.preview = None;
            return;
        }
        let key = (k, self.generation, self.store.init_model.is_some());
        let current =
            |p: &trafficscope::analysis::Preview| p.frame_idx == k && p.params == self.params;
        if self.preview.as_ref().is_some_and(current) || self.preview_tried == Some(key) {
            return;
        }
        self.preview = None;
        let Some(frame) = self.shown.as_ref().filter(|(i, _)| *i == k) else {
            return;
        };
        let frame = frame.1.clone();
        self.preview_tried = Some(key);
        let base = self.shown_params().unwrap_or_else(|| self.params.clone());
        self.preview =
            trafficscope::analysis::preview_from(&self.store, &base, k, Some(&frame), &self.params)
                .ok()
                .flatten();
    }

    /// Whether the frame on screen is the current frame of the timeline.
    pub fn is_current_shown(&self) -> bool {
        self.shown.as_ref().map(|(k, _)| *k) == Some(self.time.frame_idx)
    }
}
