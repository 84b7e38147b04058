//! Named parameter sets: the paper's method, the best measured configuration, and alternatives,
//! each with the scores measured on the two real clips (the commands are in the README,
//! *Presets*).
//!
//! A preset is a list of overrides of [`Params::paper`]; `track --preset NAME`, `params
//! --preset NAME`, the app's preset list. A parameter file given with a preset overrides it
//! ([`Params::from_file_over`]).

use super::{known, Key, Params};

/// Scores measured with a preset (`None`: not measured).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Scores {
    /// PETS S2L1 frames 1–400, `eval --class pedestrian`: MOTA and IDF1.
    pub pets_mota: Option<f64>,
    pub pets_idf1: Option<f64>,
    /// Bundled highway clip against `ground_truth/highway.json` (470–700): MOTA.
    pub highway_mota: Option<f64>,
    /// CDnet highway 470–700: F-measure of the final masks.
    pub cdnet_f: Option<f64>,
    /// vtest.avi whole clip: objects counted (cars, bikes, pedestrians).
    pub vtest_counts: Option<[u32; 3]>,
    /// Bundled highway clip, whole: objects counted (cars, bikes, pedestrians).
    pub highway_counts: Option<[u32; 3]>,
}

impl Scores {
    /// One line for display ("PETS MOTA 0.06 IDF1 0.25 · highway MOTA 0.65 · CDnet F 0.88 · …").
    pub fn summary(&self) -> String {
        let f = |name: &str, v: Option<f64>| v.map(|v| format!("{name} {v:.3}"));
        let c = |name: &str, v: Option<[u32; 3]>| {
            v.map(|[car, bike, ped]| format!("{name}: {car} cars, {bike} bikes, {ped} pedestrians"))
        };
        let parts: Vec<String> = [
            f("PETS MOTA", self.pets_mota),
            f("IDF1", self.pets_idf1),
            f("highway MOTA", self.highway_mota),
            f("CDnet F", self.cdnet_f),
            c("vtest counts", self.vtest_counts),
            c("highway counts", self.highway_counts),
        ]
        .into_iter()
        .flatten()
        .collect();
        if parts.is_empty() {
            "not measured".into()
        } else {
            parts.join(" · ")
        }
    }
}

/// A named parameter set.
#[derive(Debug, Clone, Copy)]
pub struct Preset {
    /// Its name for `--preset` (lower case, no spaces).
    pub name: &'static str,
    /// Its name in the app.
    pub label: &'static str,
    /// What it is, in a sentence.
    pub doc: &'static str,
    /// The values that differ from [`Params::paper`], in groups applied in order (a later
    /// value of a key wins).
    pub overrides: &'static [&'static [(Key, f64)]],
    pub scores: Scores,
}

impl Preset {
    /// Its parameters.
    pub fn params(&self) -> Params {
        let mut p = Params::paper();
        // Every override is a known key with a value in its range, checked while compiling
        // ([`known`]).
        for &(key, v) in self.overrides.iter().copied().flatten() {
            p.put(key, v);
        }
        p
    }
}

/// The pixel sizes of the best measured configuration: values at 640x480, scaled with the
/// frame (`default` and `shaky`).
const BEST_SIZES: &[(Key, f64)] = &[
    known("close_radius", 3.0),
    known("open_radius", 2.0),
    known("min_area", 400.0),
    known("search_window", 60.0),
    known("scale_to_frame", 1.0),
    known("scale_reference_width", 640.0),
    known("scale_reference_height", 480.0),
    known("scale_axes", 1.0),
    known("adapt_to_scene", 1.0),
];

/// The foreground test of the best measured configuration (`default` and `shaky`).
const BEST_DETECTION: &[(Key, f64)] = &[
    known("min_std", 20.0),
    known("shadows", 1.0),
    known("stabilize", 3.0),
    known("half_precision", 1.0),
    known("stabilized_match_radius", 0.0),
    known("shadow_min_brightness", 0.6),
    known("shadow_max_brightness", 0.9),
    known("shadow_max_chroma", 0.08),
];

/// The tracking of the best measured configuration: tentative objects, re-identification,
/// people side by side cut apart, classes over the whole track (`default` and `shaky`).
const BEST_TRACKING: &[(Key, f64)] = &[
    known("confirm_hits", 8.0),
    known("confirm_window", 12.0),
    known("max_missed", 10.0),
    known("reid_frames", 60.0),
    known("split_wide_after", 50.0),
    known("classify_after", 1.0),
];

/// Every preset, the paper's first.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "paper",
        label: "Paper",
        doc: "the paper's method exactly (its outputs are those of the tool before any preset)",
        overrides: &[],
        scores: Scores {
            pets_mota: Some(0.057),
            pets_idf1: Some(0.249),
            highway_mota: Some(0.649),
            cdnet_f: Some(0.877),
            vtest_counts: Some([75, 14, 99]),
            highway_counts: Some([33, 3, 10]),
        },
    },
    Preset {
        name: "default",
        label: "Best measured",
        doc: "the best configuration measured on the real clips: values checked against the \
              clip's first frames (smaller, faster or darker objects relax the smallest blob, the \
              morphology, the tracking times and shadow suppression; a shaking camera is \
              stabilised), pixel sizes given at 640x480 and scaled with the frame, cast-shadow suppression, a steadier \
              foreground test (std floor 20), the background model in 16-bit floats, closing 3 and opening 2 px, components of at \
              least 400 px², a 60 px search window (all at 640x480); objects confirmed after 8 \
              detections in 12 frames, kept 10 missed frames, re-identified by colour for 60 \
              frames, blobs of people side by side cut into people, classes by the median \
              aspect ratio of the whole track",
        overrides: &[BEST_SIZES, BEST_DETECTION, BEST_TRACKING],
        scores: Scores {
            pets_mota: Some(0.661),
            pets_idf1: Some(0.788),
            highway_mota: Some(0.930),
            cdnet_f: Some(0.974),
            vtest_counts: Some([0, 0, 21]),
            highway_counts: Some([9, 0, 0]),
        },
    },
    Preset {
        name: "shaky",
        label: "Shaking camera",
        doc: "the default preset with camera-shake compensation (affine) on from the first \
              frame, whatever the first frames measure: for a camera that shakes (a mount in \
              the wind, a handheld camera) when `stabilize: auto` does not see it in the \
              initialisation frames (the default's `auto` decides by itself on every clip)",
        overrides: &[
            BEST_SIZES,
            BEST_DETECTION,
            BEST_TRACKING,
            &[known("stabilize", 2.0)],
        ],
        scores: Scores {
            pets_mota: Some(0.660),
            pets_idf1: Some(0.787),
            highway_mota: Some(0.925),
            cdnet_f: Some(0.969),
            vtest_counts: Some([0, 0, 21]),
            highway_counts: Some([10, 0, 0]),
        },
    },
    Preset {
        name: "steadier",
        label: "Steadier (c 2.5, std floor 12, close 3)",
        doc: "the paper's method with a steadier foreground test and a larger closing",
        overrides: &[&[known("c", 2.5), known("min_std", 12.0), known("close_radius", 3.0)]],
        scores: Scores {
            pets_mota: Some(0.187),
            pets_idf1: Some(0.288),
            highway_mota: Some(0.700),
            cdnet_f: Some(0.898),
            vtest_counts: Some([29, 16, 98]),
            highway_counts: Some([15, 1, 5]),
        },
    },
    Preset {
        name: "mog2",
        label: "OpenCV MOG2",
        doc: "OpenCV's MOG2 background model instead of the paper's",
        overrides: &[&[known("background_model", 1.0)]],
        scores: Scores {
            pets_mota: Some(-0.518),
            pets_idf1: Some(0.102),
            highway_mota: Some(-0.055),
            cdnet_f: Some(0.492),
            vtest_counts: Some([97, 31, 69]),
            highway_counts: Some([102, 27, 47]),
        },
    },
    Preset {
        name: "knn",
        label: "OpenCV KNN",
        doc: "OpenCV's KNN background model instead of the paper's",
        overrides: &[&[known("background_model", 2.0)]],
        scores: Scores {
            pets_mota: Some(-0.234),
            pets_idf1: Some(0.206),
            highway_mota: Some(0.693),
            cdnet_f: Some(0.956),
            vtest_counts: Some([102, 24, 75]),
            highway_counts: Some([72, 6, 37]),
        },
    },
];

/// The preset the tools use when none is named: the best measured configuration.
pub const DEFAULT_PRESET: &str = "default";

/// The preset of a name.
pub fn find(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}

impl Params {
    /// The tools' default configuration: the [`DEFAULT_PRESET`] preset, the best measured
    /// (the paper's method is [`Params::paper`]).
    pub fn recommended() -> Params {
        find(DEFAULT_PRESET)
            .map(Preset::params)
            .unwrap_or_else(Params::paper)
    }

    /// The parameters of a named preset ([`PRESETS`]); an unknown name is an error that lists
    /// the known ones.
    pub fn preset(name: &str) -> crate::Result<Params> {
        find(name).map(Preset::params).ok_or_else(|| {
            let names: Vec<&str> = PRESETS.iter().map(|p| p.name).collect();
            crate::Error::Params(format!(
                "unknown preset {name:?}; presets: {}",
                names.join(", ")
            ))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shaky_is_the_default_with_compensation_always_on() {
        let shaky = Params::preset("shaky").unwrap();
        let default = Params::preset("default").unwrap();
        assert_eq!(default.stabilize, crate::params::StabilizeKind::Auto);
        assert_eq!(
            shaky,
            Params {
                stabilize: crate::params::StabilizeKind::Affine,
                ..default
            }
        );
    }

    #[test]
    fn every_preset_is_valid_and_names_are_unique() {
        for (i, p) in PRESETS.iter().enumerate() {
            for &(key, v) in p.overrides.iter().copied().flatten() {
                let mut q = Params::paper();
                q.set(key.name(), v)
                    .unwrap_or_else(|e| panic!("preset {}: {e}", p.name));
            }
            p.params().validate().unwrap();
            assert!(PRESETS[..i]
                .iter()
                .all(|o| o.name != p.name && o.label != p.label));
            assert!(!p.name.contains(' ') && p.name == p.name.to_lowercase());
        }
        assert_eq!(PRESETS[0].name, "paper");
    }

    #[test]
    fn paper_is_the_paper_and_unknown_names_are_refused() {
        assert_eq!(Params::preset("paper").unwrap(), Params::paper());
        assert_ne!(Params::preset("default").unwrap(), Params::paper());
        let e = Params::preset("best").unwrap_err().to_string();
        assert!(
            e.contains("\"best\"") && e.contains("paper, default"),
            "{e}"
        );
    }

    #[test]
    fn a_file_overrides_a_preset() {
        let base = Params::preset("steadier").unwrap();
        let p = Params::from_json_str_over(base.clone(), r#"{"c": 3.0}"#).unwrap();
        assert_eq!(p.c, 3.0);
        assert_eq!(p.min_std, base.min_std);
        assert_eq!(p.close_radius, 3);
    }
}
