//! The choice parameters: the background model and the camera-shake compensation.

use serde::{Deserialize, Serialize};

/// The background models one can choose (`background_model`).
pub const BACKGROUND_MODELS: &[&str] = &["paper", "mog2", "knn"];

/// Which background model finds the foreground.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackgroundModelKind {
    /// The paper's median/MAD model with absorption and selective update.
    #[default]
    Paper,
    /// OpenCV's `BackgroundSubtractorMOG2`.
    Mog2,
    /// OpenCV's `BackgroundSubtractorKNN`.
    Knn,
}

impl BackgroundModelKind {
    pub(super) fn index(self) -> f64 {
        match self {
            Self::Paper => 0.0,
            Self::Mog2 => 1.0,
            Self::Knn => 2.0,
        }
    }

    pub(super) fn from_index(i: f64) -> Self {
        match i as u32 {
            1 => Self::Mog2,
            2 => Self::Knn,
            _ => Self::Paper,
        }
    }
}

/// The camera-shake compensation modes (`stabilize`).
pub const STABILIZE_MODES: &[&str] = &["off", "translation", "affine", "auto"];

/// Camera-shake compensation: how each frame is registered to the background before the
/// foreground test (see [`crate::pipeline::stabilize`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StabilizeKind {
    /// No compensation (the paper's method).
    #[default]
    Off,
    /// A global translation per frame (tracked corners and RANSAC, refined by dense
    /// Lucas–Kanade).
    Translation,
    /// A global affine map per frame (the same, a similarity then an affine fit).
    Affine,
    /// Decided from the clip: its initialisation frames' global motion against the first is
    /// measured, and frames are registered (affine) when it shakes, not at all when it stands
    /// still ([`crate::pipeline::Pipeline`]; the decision in `motion.csv` and the app).
    Auto,
}

impl StabilizeKind {
    pub(super) fn index(self) -> f64 {
        match self {
            Self::Off => 0.0,
            Self::Translation => 1.0,
            Self::Affine => 2.0,
            Self::Auto => 3.0,
        }
    }

    pub(super) fn from_index(i: f64) -> Self {
        match i as u32 {
            1 => Self::Translation,
            2 => Self::Affine,
            3 => Self::Auto,
            _ => Self::Off,
        }
    }
}
