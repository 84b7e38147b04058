//! The table of every parameter: its stage, kind, range, unit, the paper's value and what it
//! does. Validation, the sliders, sweeps and re-runs all read it.

use super::{Kind::*, ParamSpec, Stage::*, BACKGROUND_MODELS, STABILIZE_MODES};

/// Every parameter, in display order (grouped by stage).
#[rustfmt::skip]
pub const SPECS: &[ParamSpec] = &[
    ParamSpec { key: "c", stage: Background, kind: Float, min: 0.1, max: 20.0, unit: "σ", paper: Some(2.1),
        doc: "foreground when |I − mean| > c·std on any channel" },
    ParamSpec { key: "init_frames", stage: Background, kind: Int, min: 1.0, max: 10_000.0, unit: "frames", paper: Some(100.0),
        doc: "frames whose per-pixel median initialises the mean image" },
    ParamSpec { key: "absorb_frames", stage: Background, kind: Int, min: 1.0, max: 100_000.0, unit: "frames", paper: Some(15.0),
        doc: "a pixel foreground for longer is absorbed into the background" },
    ParamSpec { key: "alpha", stage: Background, kind: Float, min: 0.0, max: 1.0, unit: "", paper: None,
        doc: "running-average rate of the background update" },
    ParamSpec { key: "min_std", stage: Background, kind: Float, min: 0.0, max: 255.0, unit: "grey levels", paper: None,
        doc: "floor of the std image" },
    ParamSpec { key: "close_radius", stage: Detection, kind: Int, min: 0.0, max: 50.0, unit: "px", paper: None,
        doc: "radius of the closing's elliptical element (0 = off)" },
    ParamSpec { key: "open_radius", stage: Detection, kind: Int, min: 0.0, max: 50.0, unit: "px", paper: None,
        doc: "radius of the opening's elliptical element (0 = off)" },
    ParamSpec { key: "min_area", stage: Detection, kind: Int, min: 0.0, max: 10_000_000.0, unit: "px²", paper: Some(200.0),
        doc: "smaller connected components are removed" },
    ParamSpec { key: "scale_to_frame", stage: Detection, kind: Bool, min: 0.0, max: 1.0, unit: "", paper: Some(0.0),
        doc: "pixel sizes are values at the reference frame size and scale with the frame (off: pixels at any size)" },
    ParamSpec { key: "scale_reference_width", stage: Detection, kind: Int, min: 16.0, max: 100_000.0, unit: "px", paper: None,
        doc: "with scale_to_frame: width of the frame at which pixel sizes hold" },
    ParamSpec { key: "scale_reference_height", stage: Detection, kind: Int, min: 16.0, max: 100_000.0, unit: "px", paper: None,
        doc: "with scale_to_frame: height of the frame at which pixel sizes hold" },
    ParamSpec { key: "scale_axes", stage: Detection, kind: Bool, min: 0.0, max: 1.0, unit: "", paper: Some(0.0),
        doc: "with scale_to_frame: lengths along x follow the frame's width and along y its height (a stretched frame holds exactly)" },
    ParamSpec { key: "search_window", stage: Tracking, kind: Float, min: 1.0, max: 10_000.0, unit: "px", paper: None,
        doc: "half-size of the search window around a prediction" },
    ParamSpec { key: "max_missed", stage: Tracking, kind: Int, min: 1.0, max: 100_000.0, unit: "frames", paper: Some(5.0),
        doc: "an object not detected this many frames in a row is deleted" },
    ParamSpec { key: "process_noise", stage: Tracking, kind: Float, min: 1e-6, max: 1e6, unit: "px²/frame³", paper: None,
        doc: "spectral density q of the Kalman process noise Q" },
    ParamSpec { key: "measurement_noise", stage: Tracking, kind: Float, min: 1e-6, max: 1e6, unit: "px²", paper: None,
        doc: "variance r of the measured centre, R = r·I" },
    ParamSpec { key: "initial_velocity_variance", stage: Tracking, kind: Float, min: 1e-6, max: 1e6, unit: "(px/frame)²", paper: None,
        doc: "initial variance of a new object's velocity" },
    ParamSpec { key: "merge_split", stage: Tracking, kind: Bool, min: 0.0, max: 1.0, unit: "", paper: Some(0.0),
        doc: "handle occlusions by merging and splitting objects" },
    ParamSpec { key: "merge_distance", stage: Tracking, kind: Float, min: 0.0, max: 10_000.0, unit: "px", paper: Some(15.0),
        doc: "centroid distance for a merge or a split" },
    ParamSpec { key: "confirm_hits", stage: Tracking, kind: Int, min: 1.0, max: 1000.0, unit: "detections", paper: Some(1.0),
        doc: "detections before a new object is confirmed (counted, written); 1 = at once" },
    ParamSpec { key: "confirm_window", stage: Tracking, kind: Int, min: 1.0, max: 10_000.0, unit: "frames", paper: None,
        doc: "frames from the first detection within which confirm_hits must come" },
    ParamSpec { key: "iou_weight", stage: Tracking, kind: Float, min: 0.0, max: 1.0, unit: "", paper: Some(0.0),
        doc: "weight of box overlap (1 − IoU) against centroid distance in the association" },
    ParamSpec { key: "gate_iou", stage: Tracking, kind: Float, min: 0.0, max: 1.0, unit: "IoU", paper: Some(0.0),
        doc: "a detection overlapping the predicted box this much gates in too (0 = window only)" },
    ParamSpec { key: "reid_frames", stage: Tracking, kind: Int, min: 0.0, max: 100_000.0, unit: "frames", paper: Some(0.0),
        doc: "a lost object can be re-identified this many frames after its deletion (0 = off)" },
    ParamSpec { key: "reid_max_distance", stage: Tracking, kind: Float, min: 0.0, max: 1.0, unit: "", paper: None,
        doc: "largest colour-histogram distance for a re-identification, and between a pedestrian and a detection it takes" },
    ParamSpec { key: "split_wide_after", stage: Tracking, kind: Int, min: 0.0, max: 1_000_000.0, unit: "boxes", paper: Some(0.0),
        doc: "cut blobs of people side by side into people after learning a person's size from this many boxes (0 = off)" },
    ParamSpec { key: "background_model", stage: Background, kind: Choice(BACKGROUND_MODELS), min: 0.0, max: 2.0, unit: "", paper: Some(0.0),
        doc: "background model: paper, mog2 (OpenCV MOG2) or knn (OpenCV KNN)" },
    ParamSpec { key: "stabilize", stage: Background, kind: Choice(STABILIZE_MODES), min: 0.0, max: 3.0, unit: "", paper: Some(0.0),
        doc: "camera-shake compensation: off, translation, affine (frames registered to the background), or auto (affine when the first frames shake)" },
    ParamSpec { key: "shadows", stage: Background, kind: Bool, min: 0.0, max: 1.0, unit: "", paper: Some(0.0),
        doc: "cast-shadow suppression: a darker copy of the background mean is background (paper model only)" },
    ParamSpec { key: "half_precision", stage: Background, kind: Bool, min: 0.0, max: 1.0, unit: "", paper: Some(0.0),
        doc: "mean and std kept as 16-bit floats: half the memory traffic, values rounded to 11 significant bits (paper model only)" },
    ParamSpec { key: "model_scale", stage: Background, kind: Int, min: 0.0, max: 2.0, unit: "", paper: Some(1.0),
        doc: "the model judges frames at full size (1) or half their width and height (2: a quarter of the memory traffic); 0 = half on high-resolution frames with large objects (adapt_to_scene) (paper model only)" },
    ParamSpec { key: "shadow_min_brightness", stage: Background, kind: Float, min: 0.0, max: 1.0, unit: "I/mean", paper: None,
        doc: "shadow: least brightness ratio (darker is an object)" },
    ParamSpec { key: "shadow_max_brightness", stage: Background, kind: Float, min: 0.0, max: 1.0, unit: "I/mean", paper: None,
        doc: "shadow: greatest brightness ratio" },
    ParamSpec { key: "shadow_max_chroma", stage: Background, kind: Float, min: 0.0, max: 1.0, unit: "tan", paper: None,
        doc: "shadow: greatest chromaticity distortion (angle's tangent between pixel and mean)" },
    ParamSpec { key: "adapt_to_scene", stage: Background, kind: Bool, min: 0.0, max: 1.0, unit: "", paper: Some(0.0),
        doc: "relax the smallest blob, search window, tracking times and shadow suppression to the objects the first frames show" },
    ParamSpec { key: "match_radius", stage: Background, kind: Int, min: 0.0, max: 3.0, unit: "px", paper: Some(0.0),
        doc: "foreground only when the pixel differs from the model everywhere within this radius (0 = own place only)" },
    ParamSpec { key: "stabilized_match_radius", stage: Background, kind: Int, min: 0.0, max: 3.0, unit: "px", paper: None,
        doc: "match radius of a frame the stabiliser moved by half a pixel or more, when larger (its residual misalignment)" },
    ParamSpec { key: "mog2_history", stage: Background, kind: Int, min: 1.0, max: 100_000.0, unit: "frames", paper: None,
        doc: "MOG2: frames of history" },
    ParamSpec { key: "mog2_var_threshold", stage: Background, kind: Float, min: 0.1, max: 1000.0, unit: "σ²", paper: None,
        doc: "MOG2: squared Mahalanobis distance threshold" },
    ParamSpec { key: "knn_history", stage: Background, kind: Int, min: 1.0, max: 100_000.0, unit: "frames", paper: None,
        doc: "KNN: frames of history" },
    ParamSpec { key: "knn_dist2_threshold", stage: Background, kind: Float, min: 1.0, max: 100_000.0, unit: "grey²", paper: None,
        doc: "KNN: squared distance threshold" },
    ParamSpec { key: "learning_rate", stage: Background, kind: Float, min: -1.0, max: 1.0, unit: "", paper: None,
        doc: "MOG2/KNN learning rate (−1: automatic)" },
    ParamSpec { key: "classify_after", stage: Recognition, kind: Int, min: 0.0, max: 10_000.0, unit: "frames", paper: Some(0.0),
        doc: "class from the median aspect ratio of the first N detections (0 = the paper's first box)" },
    ParamSpec { key: "car_min_area", stage: Recognition, kind: Int, min: 0.0, max: 10_000_000.0, unit: "px²", paper: None,
        doc: "median area at least this → car (0 = off; with classify_after)" },
    ParamSpec { key: "car_max_ratio", stage: Recognition, kind: Float, min: 0.01, max: 100.0, unit: "h/w", paper: Some(1.2),
        doc: "height < ratio·width → car" },
    ParamSpec { key: "pedestrian_min_ratio", stage: Recognition, kind: Float, min: 0.01, max: 100.0, unit: "h/w", paper: Some(1.5),
        doc: "height > ratio·width → pedestrian; in between → bike" },
];

/// The spec of a parameter by its JSON key.
pub fn spec(key: &str) -> Option<&'static ParamSpec> {
    SPECS.iter().find(|s| s.key == key)
}

/// A parameter's key checked against [`SPECS`] while the program compiles: made by
/// [`Key::new`] in a constant, where a key that is not in the table stops the compilation, so a
/// misspelt key in a table of the code (the presets, the pixel sizes) cannot build. Set with
/// [`Params::put`](super::Params::put), which cannot fail; keys read at run time (files, the
/// command line) go through [`Params::set`](super::Params::set), which checks them.
///
/// ```
/// use trafficscope::params::{Key, Params};
/// const MIN_AREA: Key = Key::new("min_area");
/// let mut p = Params::paper();
/// p.put(MIN_AREA, 300.0);
/// assert_eq!(p.min_area, 300);
/// ```
///
/// A misspelt key does not compile:
///
/// ```compile_fail
/// use trafficscope::params::Key;
/// const MIN_AREA: Key = Key::new("min_aera");
/// let _ = MIN_AREA;
/// ```
///
/// nor does a value out of its key's range in a table ([`known`]):
///
/// ```compile_fail
/// const TOO_LARGE: (trafficscope::params::Key, f64) = trafficscope::params::known("c", 50.0);
/// let _ = TOO_LARGE;
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Key(&'static ParamSpec);

impl Key {
    /// The key `name`. Meant for constants (`const K: Key = Key::new("min_area")`): evaluated
    /// there, an unknown name is a compile error; called at run time, it panics on one.
    pub const fn new(name: &str) -> Key {
        let mut i = 0;
        while i < SPECS.len() {
            if same(SPECS[i].key, name) {
                return Key(&SPECS[i]);
            }
            i += 1;
        }
        panic!("not a parameter key: every key is in params::SPECS");
    }

    /// The JSON key.
    pub fn name(self) -> &'static str {
        self.0.key
    }

    /// Its entry in [`SPECS`].
    pub fn spec(self) -> &'static ParamSpec {
        self.0
    }
}

impl PartialEq for Key {
    fn eq(&self, other: &Key) -> bool {
        self.0.key == other.0.key
    }
}

impl Eq for Key {}

/// A parameter's value known while the program compiles: the key checked as by [`Key::new`]
/// and the value in the key's range (a whole number for whole-number kinds), or the
/// compilation stops. For tables of values (the presets' overrides).
pub const fn known(name: &str, value: f64) -> (Key, f64) {
    let key = Key::new(name);
    let s = key.0;
    let whole = match s.kind {
        Float => true,
        _ => value == value as i64 as f64,
    };
    if !(value >= s.min && value <= s.max && whole) {
        panic!("a parameter value out of its key's range (see params::SPECS)");
    }
    (key, value)
}

/// `a == b`, in a constant.
const fn same(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}
