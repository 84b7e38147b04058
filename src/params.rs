//! Every tunable constant of the method, with its paper's value, its range and its unit.
//!
//! The same validated [`Params`] drives the CLI (`track --params FILE`) and the GUI. A parameter
//! file is JSON: an object with any subset of the keys below; missing keys take the values of
//! the base it is read over (a preset; [`Params::paper`] by default),
//! unknown keys, wrong types and out-of-range values are refused with the key, the value and the
//! allowed range in the message.
//!
//! Values the paper (Bansal & Mullur) gives are marked "paper"; the others are our documented
//! choices, picked to generalise across clips rather than to fit one.

use serde::{Deserialize, Serialize};
use std::path::Path;

pub mod presets;
pub mod resolved;
pub mod scale;
pub mod scene;
pub use presets::{Preset, Scores, DEFAULT_PRESET, PRESETS};
pub use resolved::Resolved;
pub use scene::SceneMeasure;

/// The pipeline stage a parameter belongs to (what a change of it invalidates).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Background model and foreground test (per pixel).
    Background,
    /// Morphology, connected components and the area filter.
    Detection,
    /// Kalman tracking, gating, deletion, merges and splits.
    Tracking,
    /// Recognition by aspect ratio and counting.
    Recognition,
}

/// The kind of value a parameter holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Float,
    Int,
    Bool,
    /// One of these names, in JSON as a string; as a number, its index.
    Choice(&'static [&'static str]),
}

mod kinds;
pub use kinds::{BackgroundModelKind, StabilizeKind, BACKGROUND_MODELS, STABILIZE_MODES};

/// Description of one parameter: everything a slider, a validator or a sweep needs.
#[derive(Debug, Clone, Copy)]
pub struct ParamSpec {
    /// The JSON key.
    pub key: &'static str,
    pub stage: Stage,
    pub kind: Kind,
    /// Inclusive range of allowed values (booleans: 0..=1).
    pub min: f64,
    pub max: f64,
    /// The unit, for display ("px", "frames", "" for none).
    pub unit: &'static str,
    /// The paper's value, where it gives one.
    pub paper: Option<f64>,
    /// One line of documentation.
    pub doc: &'static str,
}

/// All parameters of the method. See the module documentation and [`SPECS`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Foreground threshold factor: a pixel is foreground when |I − mean| > c·std on any channel.
    pub c: f64,
    /// Frames whose per-pixel median is the initial mean image (paper: 100).
    pub init_frames: u32,
    /// A pixel foreground for more than this many consecutive frames is absorbed into the
    /// background (paper: 15).
    pub absorb_frames: u32,
    /// Running-average rate of the mean and std update on background pixels (paper: not given).
    pub alpha: f64,
    /// Floor of the std image, in grey levels, so that perfectly static pixels (std 0) do not
    /// turn foreground at the least change (paper: not given).
    pub min_std: f64,
    /// Radius of the elliptical structuring element of the closing (0 = no closing).
    pub close_radius: u32,
    /// Radius of the elliptical structuring element of the opening (0 = no opening).
    pub open_radius: u32,
    /// Connected components with a smaller area (pixels) are removed (paper: 200).
    pub min_area: u32,
    /// Half-size of the square search window around each Kalman prediction, in pixels.
    pub search_window: f64,
    /// An object not detected for this many consecutive frames is deleted (paper: 5).
    pub max_missed: u32,
    /// Spectral density q of the white-noise acceleration model: Q = q·[[T⁴/4, T³/2], [T³/2, T²]]
    /// per axis, in px²/frame⁴·frame.
    pub process_noise: f64,
    /// Variance of the measured centre, R = r·I₂, in px².
    pub measurement_noise: f64,
    /// Initial variance of each velocity component of a new object, in (px/frame)².
    pub initial_velocity_variance: f64,
    /// Merge and split handling of occlusions (the paper's final system had it off).
    pub merge_split: bool,
    /// Distance between predicted and blob centroids for a merge or split, in pixels (paper: 15).
    pub merge_distance: f64,
    /// Height < car_max_ratio·width → car (paper: 1.2).
    pub car_max_ratio: f64,
    /// Height > pedestrian_min_ratio·width → pedestrian; between the two → bike (paper: 1.5).
    pub pedestrian_min_ratio: f64,
    /// The background model: the paper's (default), or OpenCV's MOG2 or KNN for comparison.
    pub background_model: BackgroundModelKind,
    /// MOG2: frames of history.
    pub mog2_history: u32,
    /// MOG2: squared Mahalanobis distance threshold (OpenCV's default 16, i.e. 4σ).
    pub mog2_var_threshold: f64,
    /// KNN: frames of history.
    pub knn_history: u32,
    /// KNN: squared distance threshold (OpenCV's default 400).
    pub knn_dist2_threshold: f64,
    /// MOG2/KNN: learning rate, or −1 for OpenCV's automatic rate (1/history).
    pub learning_rate: f64,
    /// Decide an object's class from the median aspect ratio of its first this many detections
    /// (revised while it is tracked); 0 keeps the paper's rule (its first box alone).
    pub classify_after: u32,
    /// Area prior: an object whose median area is at least this many pixels is a car whatever
    /// its aspect ratio (0 = off). Used with `classify_after`.
    pub car_min_area: u32,
    /// Camera-shake compensation: off (default), translation or affine.
    #[serde(default)]
    pub stabilize: StabilizeKind,
    /// A pixel is foreground only when it differs from the background model at every model
    /// pixel within this radius (0 = only its own place, the paper's test). Left out of the
    /// JSON written while 0, so outputs with the paper's values stay as they were.
    #[serde(default, skip_serializing_if = "is_zero_u")]
    pub match_radius: u32,
    /// The match radius of a frame the stabiliser moved (a frame corner by half a pixel or
    /// more), when larger than `match_radius`: a warped frame keeps a residual misalignment of
    /// a pixel or so, which the neighbourhood test absorbs; frames of a fixed camera, barely
    /// moved, keep `match_radius` (measured in the README's camera-shake table). Left out of
    /// the JSON at its default (1); with `stabilize` off (the paper) it does nothing.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub stabilized_match_radius: u32,
    /// A new object is tentative until it has this many detections (1 = confirmed at once, the
    /// paper): not counted, not written to tracks.txt, drawn as tentative.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub confirm_hits: u32,
    /// The `confirm_hits` detections must come within this many frames from the first one
    /// (values below `confirm_hits` count as `confirm_hits`); a tentative object that can no
    /// longer make it is dropped, uncounted.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub confirm_window: u32,
    /// Weight of box overlap in the association cost: (1 − w)·distance/search_window +
    /// w·(1 − IoU of the predicted and detected boxes); 0 = centroid distance only (the paper).
    #[serde(default, skip_serializing_if = "is_zero_f")]
    pub iou_weight: f64,
    /// A detection also gates into an object's search window when its box overlaps the
    /// object's predicted box by at least this IoU (0 = the square window only).
    #[serde(default, skip_serializing_if = "is_zero_f")]
    pub gate_iou: f64,
    /// Re-identification: a confirmed object lost (deleted after `max_missed` misses) is kept
    /// this many more frames, hidden, and a new detection near its prediction that looks like
    /// it (colour histogram) takes its id back instead of starting a new object (0 = off).
    #[serde(default, skip_serializing_if = "is_zero_u")]
    pub reid_frames: u32,
    /// Re-identification: the largest Hellinger distance (0 same colours, 1 disjoint) between
    /// the colour histograms of the lost object and the detection.
    #[serde(
        default = "default_reid_max_distance",
        skip_serializing_if = "is_default_reid"
    )]
    pub reid_max_distance: f64,
    /// Blobs of people side by side are cut into one slice per person once this many boxes of
    /// single tracked pedestrians have taught the tracker a person's size across the frame
    /// (see [`crate::pipeline::tracking::sizes`]; 0 = off).
    #[serde(default, skip_serializing_if = "is_zero_u")]
    pub split_wide_after: u32,
    // Beyond the paper, below: each is left out of the serialised parameters (the `params` of
    // `counts.json`) while it has the value that keeps the paper's method, so that the paper's
    // outputs stay byte-identical; [`Params::to_json_pretty`] writes every key.
    /// Cast-shadow suppression ([`crate::pipeline::shadow`]): foreground pixels that are a
    /// darker copy of the background mean are background.
    #[serde(default, skip_serializing_if = "is_false")]
    pub shadows: bool,
    /// The background model's mean and std kept as IEEE 16-bit floats (computations in f32,
    /// each stored value rounded): half the memory the per-pixel pass reads and writes.
    #[serde(default, skip_serializing_if = "is_false")]
    pub half_precision: bool,
    /// The paper's model judges frames at their size (1, the paper's) or at half their width
    /// and height (2: each model pixel a 2×2 block's mean, the mask brought back to the
    /// frame's size; a quarter of the model's memory traffic). 0 chooses with
    /// `adapt_to_scene`: half size on frames of at least
    /// [`crate::pipeline::HALVED_MIN_PIXELS`] pixels whose objects are at least
    /// [`crate::pipeline::HALVED_MIN_LENGTH`] px long, else full size (full size without the
    /// measure, and with stabilisation). Left out of the JSON at 1.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub model_scale: u32,
    /// Shadow: the least brightness ratio I/mean (darker is an object, not a shadow).
    #[serde(
        default = "off::shadow_min_brightness",
        skip_serializing_if = "off::is_shadow_min_brightness"
    )]
    pub shadow_min_brightness: f64,
    /// Shadow: the greatest brightness ratio I/mean.
    #[serde(
        default = "off::shadow_max_brightness",
        skip_serializing_if = "off::is_shadow_max_brightness"
    )]
    pub shadow_max_brightness: f64,
    /// Shadow: the greatest chromaticity distortion (|I − a·mean| / (a·|mean|), a tangent).
    #[serde(
        default = "off::shadow_max_chroma",
        skip_serializing_if = "off::is_shadow_max_chroma"
    )]
    pub shadow_max_chroma: f64,
    /// Pixel sizes (`min_area`, the morphology radii, `search_window`, `merge_distance`,
    /// `car_min_area`) are the values at a `scale_reference_width × scale_reference_height`
    /// frame and scale with the frame's size ([`Params::at_frame_size`]); off (the paper):
    /// pixels at whatever size the frame has.
    #[serde(default, skip_serializing_if = "is_false")]
    pub scale_to_frame: bool,
    /// The frame size at which the pixel sizes hold, with `scale_to_frame` (default 320×240).
    #[serde(
        default = "off::scale_reference_width",
        skip_serializing_if = "off::is_scale_reference_width"
    )]
    pub scale_reference_width: u32,
    #[serde(
        default = "off::scale_reference_height",
        skip_serializing_if = "off::is_scale_reference_height"
    )]
    pub scale_reference_height: u32,
    /// With `scale_to_frame`: lengths along x follow the frame's width and along y its height
    /// (fractions of each), so that the same footage stretched to another aspect ratio holds
    /// exactly; off: both follow √(frame area) ([`Params::at_frame_size`]).
    #[serde(default, skip_serializing_if = "is_false")]
    pub scale_axes: bool,
    /// Values checked against the clip itself before the first frame is judged
    /// ([`crate::pipeline::scene`]): the smallest blob, the search window, the time constants
    /// of tracking and shadow suppression relaxed where the objects the first frames show are
    /// smaller, faster or darker than those of the scenes the values were measured on.
    #[serde(default, skip_serializing_if = "is_false")]
    pub adapt_to_scene: bool,
    /// Set by [`Params::at_frame_size`] with `scale_axes` on a frame whose aspect is not the
    /// reference's: the vertical morphology radii and the map into the tracker's isotropic
    /// coordinates. Not a parameter (never read from or written to a file).
    #[serde(skip)]
    pub frame_axes: Option<FrameAxes>,
    /// What a run measured of its clip's first frames, for the re-runs of later stages
    /// ([`Params::resolved`]). Not a parameter (never read from or written to a file).
    #[serde(skip)]
    pub scene: Option<Box<SceneMeasure>>,
}

/// The per-axis geometry of a frame whose aspect ratio differs from the reference's
/// (`scale_axes`): `close_radius` and `open_radius` are then the horizontal radii.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameAxes {
    /// Vertical radius of the closing and of the opening element.
    pub close_radius_y: u32,
    pub open_radius_y: u32,
    /// The tracker works in coordinates `(x·nx, y·ny)`, where a length is the same along both
    /// axes; `nx·ny = 1`.
    pub nx: f64,
    pub ny: f64,
}

mod skip;
use skip::{
    default_reid_max_distance, is_default_reid, is_false, is_one, is_zero_f, is_zero_u, off, one,
};

// No `Default`: the paper's method (`Params::paper`) and the tools' default (the `default`
// preset, `Params::recommended`) differ, and each caller names the one it means.
impl Params {
    /// The paper's method: its values wherever it gives one, and ours (documented) where it
    /// leaves one open; every mechanism beyond the paper off. The `paper` preset.
    pub fn paper() -> Self {
        Self {
            c: 2.1,
            init_frames: 100,
            absorb_frames: 15,
            alpha: 0.05,
            min_std: 10.0,
            close_radius: 2,
            open_radius: 1,
            min_area: 200,
            search_window: 30.0,
            max_missed: 5,
            process_noise: 1.0,
            measurement_noise: 4.0,
            initial_velocity_variance: 25.0,
            merge_split: false,
            merge_distance: 15.0,
            car_max_ratio: 1.2,
            pedestrian_min_ratio: 1.5,
            background_model: BackgroundModelKind::Paper,
            mog2_history: 500,
            mog2_var_threshold: 16.0,
            knn_history: 500,
            knn_dist2_threshold: 400.0,
            learning_rate: -1.0,
            classify_after: 0,
            car_min_area: 0,
            stabilize: StabilizeKind::Off,
            match_radius: 0,
            stabilized_match_radius: 1,
            confirm_hits: 1,
            confirm_window: 1,
            iou_weight: 0.0,
            gate_iou: 0.0,
            reid_frames: 0,
            reid_max_distance: default_reid_max_distance(),
            split_wide_after: 0,
            shadows: false,
            half_precision: false,
            model_scale: 1,
            shadow_min_brightness: off::shadow_min_brightness(),
            shadow_max_brightness: off::shadow_max_brightness(),
            shadow_max_chroma: off::shadow_max_chroma(),
            scale_to_frame: false,
            scale_reference_width: off::scale_reference_width(),
            scale_reference_height: off::scale_reference_height(),
            scale_axes: false,
            adapt_to_scene: false,
            frame_axes: None,
            scene: None,
        }
    }
}

use Kind::*;
use Stage::*;

mod specs;
pub use specs::{known, spec, Key, SPECS};

fn err(msg: String) -> crate::Error {
    crate::Error::Params(msg)
}

impl Params {
    /// The parameters where `other` differs from these, each as `key: this -> other`, in the
    /// order of [`SPECS`].
    pub fn differences(&self, other: &Params) -> Vec<String> {
        SPECS
            .iter()
            .filter(|s| self.get(s.key) != other.get(s.key))
            .map(|s| {
                format!(
                    "{}: {} -> {}",
                    s.key,
                    self.display_value(s.key),
                    other.display_value(s.key)
                )
            })
            .collect()
    }

    /// The value of a parameter as a number (booleans: 0 or 1).
    pub fn get(&self, key: &str) -> Option<f64> {
        Some(match key {
            "c" => self.c,
            "init_frames" => self.init_frames as f64,
            "absorb_frames" => self.absorb_frames as f64,
            "alpha" => self.alpha,
            "min_std" => self.min_std,
            "close_radius" => self.close_radius as f64,
            "open_radius" => self.open_radius as f64,
            "min_area" => self.min_area as f64,
            "search_window" => self.search_window,
            "max_missed" => self.max_missed as f64,
            "process_noise" => self.process_noise,
            "measurement_noise" => self.measurement_noise,
            "initial_velocity_variance" => self.initial_velocity_variance,
            "merge_split" => f64::from(u8::from(self.merge_split)),
            "merge_distance" => self.merge_distance,
            "car_max_ratio" => self.car_max_ratio,
            "pedestrian_min_ratio" => self.pedestrian_min_ratio,
            "background_model" => self.background_model.index(),
            "mog2_history" => self.mog2_history as f64,
            "mog2_var_threshold" => self.mog2_var_threshold,
            "knn_history" => self.knn_history as f64,
            "knn_dist2_threshold" => self.knn_dist2_threshold,
            "learning_rate" => self.learning_rate,
            "classify_after" => self.classify_after as f64,
            "car_min_area" => self.car_min_area as f64,
            "stabilize" => self.stabilize.index(),
            "match_radius" => self.match_radius as f64,
            "stabilized_match_radius" => self.stabilized_match_radius as f64,
            "confirm_hits" => self.confirm_hits as f64,
            "confirm_window" => self.confirm_window as f64,
            "iou_weight" => self.iou_weight,
            "gate_iou" => self.gate_iou,
            "reid_frames" => self.reid_frames as f64,
            "reid_max_distance" => self.reid_max_distance,
            "split_wide_after" => self.split_wide_after as f64,
            "shadows" => f64::from(u8::from(self.shadows)),
            "half_precision" => f64::from(u8::from(self.half_precision)),
            "model_scale" => f64::from(self.model_scale),
            "shadow_min_brightness" => self.shadow_min_brightness,
            "shadow_max_brightness" => self.shadow_max_brightness,
            "shadow_max_chroma" => self.shadow_max_chroma,
            "scale_to_frame" => f64::from(u8::from(self.scale_to_frame)),
            "scale_reference_width" => f64::from(self.scale_reference_width),
            "scale_reference_height" => f64::from(self.scale_reference_height),
            "scale_axes" => f64::from(u8::from(self.scale_axes)),
            "adapt_to_scene" => f64::from(u8::from(self.adapt_to_scene)),
            _ => return None,
        })
    }

    /// Sets a parameter from a number, validating its key, type and range.
    pub fn set(&mut self, key: &str, value: f64) -> crate::Result<()> {
        let spec = spec(key).ok_or_else(|| unknown_key(key))?;
        check_value(spec, value)?;
        self.assign(spec.key, value);
        Ok(())
    }

    /// Sets the parameter of a checked [`Key`]: cannot fail. A value out of the key's range is
    /// clamped to it and a whole-number kind's value rounded (NaN is the range's least value),
    /// so the parameters stay valid.
    pub fn put(&mut self, key: Key, value: f64) {
        let s = key.spec();
        let v = if value.is_nan() { s.min } else { value };
        let v = if s.kind == Float { v } else { v.round() };
        self.assign(s.key, v.clamp(s.min, s.max));
    }

    /// Stores a checked value under a key of [`SPECS`] (every key has its arm, see the tests).
    fn assign(&mut self, key: &str, v: f64) {
        match key {
            "c" => self.c = v,
            "init_frames" => self.init_frames = v as u32,
            "absorb_frames" => self.absorb_frames = v as u32,
            "alpha" => self.alpha = v,
            "min_std" => self.min_std = v,
            "close_radius" => self.close_radius = v as u32,
            "open_radius" => self.open_radius = v as u32,
            "min_area" => self.min_area = v as u32,
            "search_window" => self.search_window = v,
            "max_missed" => self.max_missed = v as u32,
            "process_noise" => self.process_noise = v,
            "measurement_noise" => self.measurement_noise = v,
            "initial_velocity_variance" => self.initial_velocity_variance = v,
            "merge_split" => self.merge_split = v != 0.0,
            "merge_distance" => self.merge_distance = v,
            "car_max_ratio" => self.car_max_ratio = v,
            "pedestrian_min_ratio" => self.pedestrian_min_ratio = v,
            "background_model" => self.background_model = BackgroundModelKind::from_index(v),
            "mog2_history" => self.mog2_history = v as u32,
            "mog2_var_threshold" => self.mog2_var_threshold = v,
            "knn_history" => self.knn_history = v as u32,
            "knn_dist2_threshold" => self.knn_dist2_threshold = v,
            "learning_rate" => self.learning_rate = v,
            "classify_after" => self.classify_after = v as u32,
            "car_min_area" => self.car_min_area = v as u32,
            "stabilize" => self.stabilize = StabilizeKind::from_index(v),
            "match_radius" => self.match_radius = v as u32,
            "stabilized_match_radius" => self.stabilized_match_radius = v as u32,
            "confirm_hits" => self.confirm_hits = v as u32,
            "confirm_window" => self.confirm_window = v as u32,
            "iou_weight" => self.iou_weight = v,
            "gate_iou" => self.gate_iou = v,
            "reid_frames" => self.reid_frames = v as u32,
            "reid_max_distance" => self.reid_max_distance = v,
            "split_wide_after" => self.split_wide_after = v as u32,
            "shadows" => self.shadows = v != 0.0,
            "half_precision" => self.half_precision = v != 0.0,
            "model_scale" => self.model_scale = v as u32,
            "shadow_min_brightness" => self.shadow_min_brightness = v,
            "shadow_max_brightness" => self.shadow_max_brightness = v,
            "shadow_max_chroma" => self.shadow_max_chroma = v,
            "scale_to_frame" => self.scale_to_frame = v != 0.0,
            "scale_reference_width" => self.scale_reference_width = v as u32,
            "scale_reference_height" => self.scale_reference_height = v as u32,
            "scale_axes" => self.scale_axes = v != 0.0,
            "adapt_to_scene" => self.adapt_to_scene = v != 0.0,
            _ => {}
        }
    }

    /// The earliest pipeline stage whose parameters differ between `self` and `other` (what a
    /// change from one to the other invalidates), or `None` when they are equal.
    pub fn first_changed_stage(&self, other: &Params) -> Option<Stage> {
        SPECS
            .iter()
            .filter(|s| self.get(s.key) != other.get(s.key))
            .map(|s| s.stage)
            .min()
    }

    /// The earliest stage a re-run from stored results must start from to go from `self` to
    /// `other`: [`Params::first_changed_stage`], except that while either stabilises
    /// (`stabilize` not off; `auto` counts, unless it is replaced by the run's decision, see
    /// [`crate::analysis::AnalysisStore::settle`]) a change of detection or tracking re-runs from
    /// the background too.
    /// The stored masks and boxes are in the frames' coordinates, while detection and tracking
    /// work in the background's, so they cannot be re-run from what is stored.
    pub fn rerun_from(&self, other: &Params) -> Option<Stage> {
        let stage = self.first_changed_stage(other)?;
        let stabilized =
            self.stabilize != StabilizeKind::Off || other.stabilize != StabilizeKind::Off;
        // Re-identification needs each detection's colour histogram, made from the pixels in
        // the detection step: a detection re-run from stored masks has no pixels, and a run
        // without re-identification stored no histograms.
        let colours_missing =
            other.reid_frames > 0 && (self.reid_frames == 0 || stage == Detection);
        Some(match stage {
            Detection | Tracking if stabilized || colours_missing => Background,
            s => s,
        })
    }

    /// The value of a parameter as text for display (choices by name).
    pub fn display_value(&self, key: &str) -> String {
        match (spec(key), self.get(key)) {
            (
                Some(ParamSpec {
                    kind: Choice(names),
                    ..
                }),
                Some(v),
            ) => names.get(v as usize).copied().unwrap_or("?").to_string(),
            (Some(ParamSpec { kind: Bool, .. }), Some(v)) => (v != 0.0).to_string(),
            (_, Some(v)) => format!("{v}"),
            _ => String::new(),
        }
    }

    /// Checks every value against its range, and the cross-parameter rule
    /// `car_max_ratio <= pedestrian_min_ratio`.
    pub fn validate(&self) -> crate::Result<()> {
        for s in SPECS {
            let v = self.get(s.key).ok_or_else(|| unknown_key(s.key))?;
            check_value(s, v)?;
        }
        if self.shadow_min_brightness > self.shadow_max_brightness {
            return Err(err(format!(
                "shadow_min_brightness ({}) must not exceed shadow_max_brightness ({})",
                self.shadow_min_brightness, self.shadow_max_brightness
            )));
        }
        if self.car_max_ratio > self.pedestrian_min_ratio {
            return Err(err(format!(
                "car_max_ratio ({}) must not exceed pedestrian_min_ratio ({})",
                self.car_max_ratio, self.pedestrian_min_ratio
            )));
        }
        Ok(())
    }

    /// Parses a JSON parameter set: any subset of the keys, the rest at the paper's values
    /// ([`Params::paper`]; [`Params::from_json_str_over`] for another base).
    pub fn from_json_str(text: &str) -> crate::Result<Self> {
        Self::from_json_str_over(Params::paper(), text)
    }

    /// Parses a JSON parameter set over `base`: the keys given replace `base`'s values (a
    /// preset with a file's overrides).
    pub fn from_json_str_over(base: Params, text: &str) -> crate::Result<Self> {
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            err(format!(
                "not valid JSON at line {} column {}: {e}",
                e.line(),
                e.column()
            ))
        })?;
        let map = value
            .as_object()
            .ok_or_else(|| err("a parameter file must be a JSON object of key: value".into()))?;
        let mut p = base;
        for (key, v) in map {
            let spec = spec(key).ok_or_else(|| unknown_key(key))?;
            let number = match (spec.kind, v) {
                (Bool, serde_json::Value::Bool(b)) => f64::from(u8::from(*b)),
                (Choice(names), serde_json::Value::String(name)) => {
                    match names.iter().position(|n| n == name) {
                        Some(i) => i as f64,
                        None => {
                            return Err(err(format!(
                                "parameter `{key}`: \"{name}\" is not one of {}",
                                names
                                    .iter()
                                    .map(|n| format!("\"{n}\""))
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            )))
                        }
                    }
                }
                (Float, serde_json::Value::Number(n)) => n.as_f64().unwrap_or(f64::NAN),
                (Int, serde_json::Value::Number(n)) => match n.as_f64() {
                    Some(f) if f.fract() == 0.0 => f,
                    _ => {
                        return Err(err(format!(
                            "parameter `{key}`: expected a whole number in {}, got {v}",
                            range_text(spec)
                        )))
                    }
                },
                _ => {
                    let expected = match spec.kind {
                        Bool => "true or false".to_string(),
                        Choice(names) => format!("one of {}", names.join(", ")),
                        Int => format!("a whole number in {}", range_text(spec)),
                        Float => format!("a number in {}", range_text(spec)),
                    };
                    return Err(err(format!(
                        "parameter `{key}`: expected {expected}, got {v}"
                    )));
                }
            };
            p.set(key, number)?;
        }
        p.validate()?;
        Ok(p)
    }

    /// Reads and validates a parameter file over the paper's values ([`Params::paper`]); errors
    /// name the file.
    pub fn from_file(path: &Path) -> crate::Result<Self> {
        Self::from_file_over(Params::paper(), path)
    }

    /// [`Params::from_file`] over `base` (see [`Params::from_json_str_over`]).
    pub fn from_file_over(base: Params, path: &Path) -> crate::Result<Self> {
        let text =
            std::fs::read_to_string(path).map_err(|e| crate::Error::io("reading", path, e))?;
        Self::from_json_str_over(base, &text)
            .map_err(|e| err(format!("{e} (in {})", path.display())))
    }

    /// The parameters as pretty JSON (every key: also those the serialisation leaves out at
    /// their paper values, after the others).
    pub fn to_json_pretty(&self) -> String {
        let mut text = serde_json::to_string_pretty(self).unwrap_or_default();
        let present: serde_json::Map<String, serde_json::Value> =
            serde_json::from_str(&text).unwrap_or_default();
        let mut extra = String::new();
        for s in SPECS.iter().filter(|s| !present.contains_key(s.key)) {
            let v = self.get(s.key).unwrap_or_default();
            let value = match s.kind {
                Bool => (v != 0.0).to_string(),
                Int => format!("{}", v as i64),
                Float => serde_json::to_string(&v).unwrap_or_default(),
                Choice(names) => format!("\"{}\"", names.get(v as usize).copied().unwrap_or("")),
            };
            extra.push_str(&format!(",\n  \"{}\": {value}", s.key));
        }
        if let Some(end) = text.rfind("\n}") {
            text.insert_str(end, &extra);
        }
        text
    }

    /// Whether the tracking and recognition beyond the paper are all off
    /// (tentative objects, overlap in the association, re-identification): outputs then keep
    /// the paper's format.
    pub fn paper_tracking(&self) -> bool {
        self.confirm_hits == 1
            && self.iou_weight == 0.0
            && self.gate_iou == 0.0
            && self.reid_frames == 0
            && self.split_wide_after == 0
    }
}

fn range_text(s: &ParamSpec) -> String {
    match s.kind {
        Bool => "true/false".into(),
        Choice(names) => names.join(" | "),
        Int => format!("{}..={}", s.min, s.max),
        Float => format!("[{}, {}]", s.min, s.max),
    }
}

fn unknown_key(key: &str) -> crate::Error {
    let known: Vec<&str> = SPECS.iter().map(|s| s.key).collect();
    err(format!(
        "unknown parameter `{key}`; known parameters: {}",
        known.join(", ")
    ))
}

fn check_value(s: &ParamSpec, v: f64) -> crate::Result<()> {
    if !v.is_finite() || v < s.min || v > s.max || (s.kind != Float && v.fract() != 0.0) {
        return Err(err(format!(
            "parameter `{}` = {v} is out of range: allowed {} ({})",
            s.key,
            range_text(s),
            s.doc
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_every_spec_has_a_field() {
        let p = Params::paper();
        p.validate().unwrap();
        for s in SPECS {
            assert!(p.get(s.key).is_some(), "{}", s.key);
            if let Some(paper) = s.paper {
                assert_eq!(
                    p.get(s.key).unwrap(),
                    paper,
                    "default of {} differs from the paper",
                    s.key
                );
            }
        }
        // Every printed key has a spec, and the other way round.
        let json: serde_json::Value = serde_json::from_str(&p.to_json_pretty()).unwrap();
        let keys: Vec<_> = json.as_object().unwrap().keys().cloned().collect();
        assert_eq!(keys.len(), SPECS.len());
        for k in keys {
            assert!(spec(&k).is_some(), "{k}");
        }
    }

    #[test]
    fn every_key_can_be_set_and_put_keeps_values_in_range() {
        // Every key of the table has its arm in `assign`: a value set is the value read.
        for s in SPECS {
            let mut p = Params::paper();
            let v = if s.max > s.min { s.min + 1.0 } else { s.min };
            let v = if v > s.max { s.max } else { v };
            p.set(s.key, v).unwrap();
            assert_eq!(p.get(s.key), Some(v), "{}", s.key);
        }
        const MIN_AREA: Key = Key::new("min_area");
        const C: Key = Key::new("c");
        let mut p = Params::paper();
        p.put(MIN_AREA, 12.6);
        p.put(C, 1e9);
        assert_eq!((p.min_area, p.c), (13, 20.0));
        p.put(MIN_AREA, f64::NAN);
        assert_eq!(p.min_area, 0);
        p.validate().unwrap();
        assert_eq!(known("c", 2.5), (C, 2.5));
        assert_eq!(MIN_AREA.name(), "min_area");
    }

    #[test]
    fn partial_file_takes_defaults() {
        let p = Params::from_json_str(r#"{"c": 3.0, "merge_split": true}"#).unwrap();
        assert_eq!(p.c, 3.0);
        assert!(p.merge_split);
        assert_eq!(p.init_frames, 100);
    }

    #[test]
    fn bad_values_are_refused_with_key_value_and_range() {
        let e = Params::from_json_str(r#"{"c": -1}"#)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`c`") && e.contains("-1") && e.contains("[0.1, 20]"),
            "{e}"
        );
        let e = Params::from_json_str(r#"{"min_area": "big"}"#)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("min_area") && e.contains("\"big\"") && e.contains("whole number"),
            "{e}"
        );
        let e = Params::from_json_str(r#"{"min_area": 2.5}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("min_area") && e.contains("2.5"), "{e}");
        let e = Params::from_json_str(r#"{"colour": 1}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown parameter `colour`"), "{e}");
        let e = Params::from_json_str(r#"{"c": 2.1,"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1"), "{e}");
        let e = Params::from_json_str(r#"[1,2]"#).unwrap_err().to_string();
        assert!(e.contains("JSON object"), "{e}");
        let e = Params::from_json_str(r#"{"car_max_ratio": 2.0}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("car_max_ratio"), "{e}");
    }

    #[test]
    fn stabilize_is_a_background_choice() {
        let p = Params::from_json_str(r#"{"stabilize": "translation"}"#).unwrap();
        assert_eq!(p.stabilize, StabilizeKind::Translation);
        let a = Params::from_json_str(r#"{"stabilize": "affine"}"#).unwrap();
        assert_eq!(a.stabilize, StabilizeKind::Affine);
        assert_eq!(Params::paper().stabilize, StabilizeKind::Off);
        assert_eq!(a.display_value("stabilize"), "affine");
        assert_eq!(
            Params::paper().first_changed_stage(&p),
            Some(Stage::Background)
        );
        let e = Params::from_json_str(r#"{"stabilize": "rotation"}"#)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`stabilize`")
                && e.contains("\"rotation\"")
                && e.contains("\"off\", \"translation\", \"affine\""),
            "{e}"
        );
        let e = Params::from_json_str(r#"{"stabilize": true}"#)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("stabilize") && e.contains("off, translation, affine"),
            "{e}"
        );
        assert!(Params::from_json_str(r#"{"stabilize": 3}"#).is_err());
        // While stabilising, a detection change re-runs from the background.
        let mut q = p.clone();
        q.min_area = 300;
        assert_eq!(p.first_changed_stage(&q), Some(Stage::Detection));
        assert_eq!(p.rerun_from(&q), Some(Stage::Background));
        q.car_max_ratio = 1.0;
        q.min_area = p.min_area;
        assert_eq!(p.rerun_from(&q), Some(Stage::Recognition));
        let d = Params {
            min_area: 300,
            ..Params::paper()
        };
        assert_eq!(Params::paper().rerun_from(&d), Some(Stage::Detection));
    }

    #[test]
    fn tracking_beyond_the_paper_is_left_out_of_files_at_the_paper_values() {
        let p = Params::paper();
        assert!(p.paper_tracking());
        let v = serde_json::to_value(&p).unwrap();
        for key in [
            "confirm_hits",
            "iou_weight",
            "reid_frames",
            "split_wide_after",
        ] {
            assert!(v.get(key).is_none(), "{key} written at its paper value");
            assert!(p.to_json_pretty().contains(key), "`params` shows {key}");
        }
        let q = Params {
            confirm_hits: 3,
            reid_frames: 20,
            ..Params::paper()
        };
        assert!(!q.paper_tracking());
        let v = serde_json::to_value(&q).unwrap();
        assert_eq!(v["confirm_hits"], 3);
        assert_eq!(Params::from_json_str(&q.to_json_pretty()).unwrap(), q);
        // Re-identification needs the detections' colours: a detection change, or turning it
        // on, re-runs from the background; a tracking change with colours stored does not.
        assert_eq!(p.rerun_from(&q), Some(Stage::Background));
        let r = Params {
            reid_max_distance: 0.5,
            ..q.clone()
        };
        assert_eq!(q.rerun_from(&r), Some(Stage::Tracking));
        let s = Params {
            min_area: 300,
            ..q.clone()
        };
        assert_eq!(q.rerun_from(&s), Some(Stage::Background));
    }

    #[test]
    fn round_trip_through_json() {
        let mut p = Params::paper();
        p.set("alpha", 0.01).unwrap();
        let back = Params::from_json_str(&p.to_json_pretty()).unwrap();
        assert_eq!(p, back);
    }
}
