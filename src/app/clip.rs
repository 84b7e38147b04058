//! An open clip and everything the app keeps about it: frames, analysis, view, ground truth,
//! labels, A/B.

use super::*;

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
    pub a: Option<compare::Scores>,
    pub b: Option<compare::Scores>,
}

/// An open clip and everything derived from it.
pub struct Clip {
    pub path: PathBuf,
    pub info: SourceInfo,
    pub frames: FrameServer,
    pub analysis: Option<AnalysisHandle>,
    pub store: AnalysisStore,
    pub time: TimeControl,
    pub params: Params,
    /// The frame on screen (its index and pixels): overlays are drawn for this frame, which is
    /// the requested one as soon as it is decoded.
    pub shown: Option<(usize, Arc<ColorImage>)>,
    pub texture: Option<egui::TextureHandle>,
    pub(crate) texture_frame: Option<usize>,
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
    pub labels: Option<labels::Labels>,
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
    /// Another tracker's results under review (File → Open results…): drawn over the frame
    /// and scored by the evaluation window instead of the pipeline's.
    pub foreign: Option<super::foreign::ForeignResults>,
}

impl Clip {
    /// The results the view shows: A's when it is asked for and pinned, else the current ones.
    pub fn shown_store(&self) -> &AnalysisStore {
        match (&self.pinned, self.show_pinned) {
            (Some(p), true) => &p.store,
            _ => &self.store,
        }
    }

    /// Whether the frame on screen is the current frame of the timeline.
    pub fn is_current_shown(&self) -> bool {
        self.shown.as_ref().map(|(k, _)| *k) == Some(self.time.frame_idx)
    }
}
