//! Presets on real footage, through the binary as a user runs it:
//! - `paper` writes byte for byte what the tool wrote before presets existed (golden hashes of
//!   tracks.txt, counts.json and the masks of the bundled clip, made with the build of main at
//!   b0a439a);
//! - `default` (the best measured, the tools' default) keeps its figures on both real clips (floors 0.02 below the
//!   measured values in src/params/presets.rs);
//! - every preset scores what the preset list (src/params/presets.rs, shown in the app and the
//!   README) says, within 0.02, with the counts exact;
//! - and exactly what the golden file `tests/golden/real_figures.json` holds (the pipeline is
//!   deterministic: any change to a figure is a change of behaviour, shown as a diff;
//!   `TRAFFICSCOPE_BLESS=1` writes the file anew after a change meant to move them).

use crate::common::run::Bounded;
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_trafficscope"));
    c.current_dir(repo()).env(
        "XDG_CACHE_HOME",
        std::env::temp_dir().join("trafficscope-test-cache"),
    );
    c
}

fn run(args: &[&str]) {
    let o = bin().args(args).output_bounded().expect("the binary runs");
    assert!(
        o.status.success(),
        "trafficscope {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// FNV-1a, 64 bits, continuing from `h`.
fn fnv(bytes: &[u8], mut h: u64) -> u64 {
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

const FNV_START: u64 = 0xcbf2_9ce4_8422_2325;

#[test]
fn paper_preset_is_byte_identical_to_the_tool_before_presets() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().to_str().unwrap();
    // The source as a relative path: counts.json names it as given.
    run(&[
        "track",
        "assets/highway.mp4",
        "--preset",
        "paper",
        "--out",
        dir,
        "--masks",
        "-q",
    ]);
    let read = |name: &str| std::fs::read(out.path().join(name)).unwrap();
    // tracks.txt in the MOTChallenge results layout (columns 8–10 = −1, the classes in
    // classes.csv). In the earlier layout, with the class in column 8, the hash was
    // 0xfd26_338e_5d49_dd5f;
    // what the file says (frame, id, box, class) is unchanged: see the parsed hash below.
    assert_eq!(
        fnv(&read("tracks.txt"), FNV_START),
        0xf13e_22a0_4698_33b7,
        "tracks.txt"
    );
    assert_eq!(
        parsed_hash(&out.path().join("tracks.txt")),
        PAPER_PARSED_HASH,
        "tracks.txt + classes.csv as read (frame, id, box, class)"
    );
    assert_eq!(
        fnv(&read("counts.json"), FNV_START),
        0x35dc_4450_48d3_d4b1,
        "counts.json"
    );
    let mut names: Vec<_> = std::fs::read_dir(out.path().join("masks"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(names.len(), 700);
    let h = names.iter().fold(FNV_START, |h, n| {
        fnv(&std::fs::read(out.path().join("masks").join(n)).unwrap(), h)
    });
    assert_eq!(h, 0x8767_fae9_f9dc_a38c, "masks");
    // The tools' default is the `default` preset, not the paper's method.
    let o = bin().args(["params"]).output_bounded().unwrap();
    let d = bin()
        .args(["params", "--preset", "default"])
        .output_bounded()
        .unwrap();
    let p = bin()
        .args(["params", "--preset", "paper"])
        .output_bounded()
        .unwrap();
    assert_eq!(o.stdout, d.stdout);
    assert_ne!(o.stdout, p.stdout);
}

/// The hash of the tracks as the library reads them: frame, id, box and class of every line
/// (classes from column 8 in old files, from classes.csv beside new ones).
fn parsed_hash(tracks: &Path) -> u64 {
    let p = trafficscope::ground_truth::mot::read_predictions(tracks).unwrap();
    let text: String = p
        .detections
        .iter()
        .map(|d| {
            format!(
                "{},{},{},{},{},{},{:?}\n",
                d.frame, d.id, d.bbox.x, d.bbox.y, d.bbox.w, d.bbox.h, d.class
            )
        })
        .collect();
    fnv(text.as_bytes(), FNV_START)
}

/// [`parsed_hash`] of the `paper` preset's tracks.txt on the bundled clip, the same for the
/// file in the earlier layout (class in column 8) and for tracks.txt + classes.csv now.
const PAPER_PARSED_HASH: u64 = 0x05fe_8f0a_a27d_b52d;

/// With `TRAFFICSCOPE_BASELINE_BIN` set to a build from before the benchmark layout (e.g. main
/// at 3dd40bb), the tracks it writes and ours read the same, frame by frame, on every preset.
#[test]
fn tracks_read_the_same_as_the_old_layout() {
    let out = tempfile::tempdir().unwrap();
    let new = out.path().join("new");
    run(&[
        "track",
        "assets/highway.mp4",
        "--preset",
        "paper",
        "--out",
        new.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(parsed_hash(&new.join("tracks.txt")), PAPER_PARSED_HASH);
    let text = std::fs::read_to_string(new.join("tracks.txt")).unwrap();
    assert!(
        text.lines().all(|l| l.ends_with(",1,-1,-1,-1")),
        "columns 7–10"
    );
    let Some(old_bin) = std::env::var_os("TRAFFICSCOPE_BASELINE_BIN") else {
        eprintln!("TRAFFICSCOPE_BASELINE_BIN not set: compared with the recorded hash only");
        return;
    };
    for preset in ["paper", "default"] {
        let (old, new) = (
            out.path().join(format!("old-{preset}")),
            out.path().join(format!("new-{preset}")),
        );
        let o = Command::new(&old_bin)
            .current_dir(repo())
            .args([
                "track",
                "assets/highway.mp4",
                "--preset",
                preset,
                "-q",
                "--out",
            ])
            .arg(&old)
            .output_bounded()
            .unwrap();
        assert!(o.status.success());
        run(&[
            "track",
            "assets/highway.mp4",
            "--preset",
            preset,
            "-q",
            "--out",
            new.to_str().unwrap(),
        ]);
        let old_text = std::fs::read_to_string(old.join("tracks.txt")).unwrap();
        assert!(
            old_text.lines().any(|l| !l.ends_with(",-1,-1,-1")),
            "the old layout"
        );
        let a = trafficscope::ground_truth::mot::read_predictions(&old.join("tracks.txt")).unwrap();
        let b = trafficscope::ground_truth::mot::read_predictions(&new.join("tracks.txt")).unwrap();
        assert!(a.detections.iter().all(|d| d.class.is_some()));
        assert_eq!(a, b, "{preset}");
    }
}

use crate::common::data::shared_data as data;

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn number(v: &serde_json::Value, pointer: &str) -> f64 {
    v.pointer(pointer)
        .and_then(serde_json::Value::as_f64)
        .unwrap_or_else(|| panic!("{pointer} missing"))
}

/// What a preset scores on the real clips, measured as the README says (the figures of
/// [`trafficscope::params::presets::Scores`]).
struct Figures {
    pets_mota: f64,
    pets_idf1: f64,
    /// PETS 1–400: identity purity and the objects mixed (`eval`'s `purity`).
    pets_purity: f64,
    pets_mixed: u64,
    highway_mota: f64,
    cdnet_f: f64,
    /// Cars, bikes, pedestrians counted on the whole of vtest.avi and of the bundled clip.
    vtest_counts: [u32; 3],
    highway_counts: [u32; 3],
}

impl Figures {
    /// The figures as the golden file holds them (rounded to 6 decimals: exact for a
    /// deterministic pipeline, readable in a diff).
    fn golden(&self) -> serde_json::Value {
        let r = |v: f64| (v * 1e6).round() / 1e6;
        serde_json::json!({
            "pets_mota": r(self.pets_mota),
            "pets_idf1": r(self.pets_idf1),
            "pets_purity": r(self.pets_purity),
            "pets_mixed": self.pets_mixed,
            "highway_mota": r(self.highway_mota),
            "cdnet_f": r(self.cdnet_f),
            "vtest_counts": self.vtest_counts,
            "highway_counts": self.highway_counts,
        })
    }
}

/// Compares the figures of every preset with `tests/golden/real_figures.json`, or writes it
/// with `TRAFFICSCOPE_BLESS=1`; a difference fails with every figure that moved.
fn check_golden(now: &std::collections::BTreeMap<String, serde_json::Value>) {
    let path = repo().join("tests/golden/real_figures.json");
    let text = serde_json::to_string_pretty(now).unwrap() + "\n";
    if std::env::var_os("TRAFFICSCOPE_BLESS").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, text).unwrap();
        eprintln!("wrote {}", path.display());
        return;
    }
    let was: std::collections::BTreeMap<String, serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let mut diff = Vec::new();
    for preset in was
        .keys()
        .chain(now.keys())
        .collect::<std::collections::BTreeSet<_>>()
    {
        let (a, b) = (was.get(preset), now.get(preset));
        let keys: std::collections::BTreeSet<&String> = [a, b]
            .into_iter()
            .flatten()
            .filter_map(|v| v.as_object())
            .flat_map(|o| o.keys())
            .collect();
        for k in keys {
            let (x, y) = (a.and_then(|v| v.get(k)), b.and_then(|v| v.get(k)));
            if x != y {
                diff.push(format!("  {preset}.{k}: golden {x:?}, now {y:?}"));
            }
        }
    }
    assert!(
        diff.is_empty(),
        "the real-clip figures moved from {}:\n{}\n(run with TRAFFICSCOPE_BLESS=1 to write them, if the change is meant)",
        path.display(),
        diff.join("\n")
    );
}

fn counts_of(path: &Path) -> [u32; 3] {
    let c = json(path);
    ["car", "bike", "pedestrian"].map(|k| number(&c, &format!("/totals/{k}")) as u32)
}

/// Runs `preset` (`None`: no `--preset`, the tools' default) on vtest.avi (PETS S2L1 1–400
/// against gt.txt), the bundled clip (against ground_truth/highway.json) and CDnet highway
/// 470–700 (mask F-measure).
fn measure(data: &Path, preset: Option<&str>, out: &Path) -> Figures {
    let o = |p: &str| out.join(p).to_str().unwrap().to_string();
    let track = |source: &str, dir: &str, masks: bool| {
        let dir = o(dir);
        let mut args = vec!["track", source, "--out", &dir, "-q"];
        if let Some(p) = preset {
            args.extend(["--preset", p]);
        }
        if masks {
            args.push("--masks");
        }
        run(&args);
    };
    let eval = |extra: &[&str], pred: &str, report: &str| {
        let (pred, report) = (o(pred), o(report));
        let mut args = vec![
            "eval", "--pred", &pred, "--format", "json", "--out", &report,
        ];
        args.extend_from_slice(extra);
        run(&args);
        json(Path::new(&report))
    };
    let vtest = data.join("pets2009-s2l1/vtest.avi");
    track(vtest.to_str().unwrap(), "pets", false);
    let gt = data.join("pets2009-s2l1/gt.txt");
    let pets = eval(
        &[
            "--gt",
            gt.to_str().unwrap(),
            "--frames",
            "1..400",
            "--class",
            "pedestrian",
        ],
        "pets/tracks.txt",
        "pets.json",
    );
    track("assets/highway.mp4", "hw", false);
    let hw = eval(
        &["--gt", "ground_truth/highway.json"],
        "hw/tracks.txt",
        "hw.json",
    );
    let cdnet = data.join("cdnet-highway");
    track(cdnet.join("input").to_str().unwrap(), "cd", true);
    run(&[
        "eval-masks",
        "--gt",
        cdnet.join("groundtruth").to_str().unwrap(),
        "--pred",
        &o("cd/masks"),
        "--format",
        "json",
        "--out",
        &o("cd.json"),
    ]);
    let cd = json(&out.join("cd.json"));
    Figures {
        pets_mota: number(&pets, "/clear/mota"),
        pets_idf1: number(&pets, "/clear/idf1"),
        pets_purity: number(&pets, "/purity/purity"),
        pets_mixed: number(&pets, "/purity/mixed") as u64,
        highway_mota: number(&hw, "/clear/mota"),
        cdnet_f: number(&cd, "/total/f_measure"),
        vtest_counts: counts_of(&out.join("pets/counts.json")),
        highway_counts: counts_of(&out.join("hw/counts.json")),
    }
}

#[test]
fn default_preset_keeps_its_figures_on_the_real_clips() {
    let Some(data) = data() else { return };
    let out = tempfile::tempdir().unwrap();
    // With no --preset: the default is the `default` preset.
    let f = measure(&data, None, out.path());
    let figures = [
        ("PETS MOTA", f.pets_mota, 0.656),
        ("PETS IDF1", f.pets_idf1, 0.788),
        ("PETS purity", f.pets_purity, 0.955),
        ("highway MOTA", f.highway_mota, 0.829),
        ("CDnet F", f.cdnet_f, 0.908),
    ];
    for (name, got, measured) in figures {
        eprintln!("{name}: {got:.4} (measured {measured})");
        assert!(
            got >= measured - 0.02,
            "{name} {got:.4} fell more than 0.02 below {measured}"
        );
    }
    // Tracks that take over another person on PETS 1–400: 2 of 10 (4 of 10 before a lost object
    // had to be within reach of where it was last seen, 3 of 11 after; 2 since, 2026-12-25, no
    // object goes through the frame's edge and back, the colours of the blobs cut into people are
    // known and a person does not take a detection dressed otherwise).
    assert!(f.pets_mixed <= 2, "{} mixed objects on PETS", f.pets_mixed);
    // The bundled highway clip has only cars: no pedestrian or bike counted there.
    let [_, bike, ped] = f.highway_counts;
    assert_eq!((bike, ped), (0, 0), "bikes and pedestrians on the highway");
    // 19 people walk through vtest.avi: 19 ± 4 pedestrians, at most 3 cars and bikes.
    let [car, bike, ped] = f.vtest_counts;
    eprintln!("vtest counts: {car} cars, {bike} bikes, {ped} pedestrians");
    assert!((15..=23).contains(&ped), "{ped} pedestrians on vtest");
    assert!(car + bike <= 3, "{car} cars and {bike} bikes on vtest");
}

/// Every preset's scores, as the app's preset list and the README show them, are what it
/// scores: each figure within 0.02 (either way) and the counts exact.
#[test]
fn every_preset_scores_what_the_preset_list_says() {
    let Some(data) = data() else { return };
    let mut golden = std::collections::BTreeMap::new();
    for preset in trafficscope::params::presets::PRESETS {
        let out = tempfile::tempdir().unwrap();
        let f = measure(&data, Some(preset.name), out.path());
        golden.insert(preset.name.to_string(), f.golden());
        let s = &preset.scores;
        let figures = [
            ("PETS MOTA", f.pets_mota, s.pets_mota),
            ("PETS IDF1", f.pets_idf1, s.pets_idf1),
            ("highway MOTA", f.highway_mota, s.highway_mota),
            ("CDnet F", f.cdnet_f, s.cdnet_f),
        ];
        for (name, got, stated) in figures {
            let stated = stated.unwrap_or_else(|| panic!("{}: no {name} stated", preset.name));
            eprintln!("{}: {name} {got:.4} (stated {stated})", preset.name);
            assert!(
                (got - stated).abs() <= 0.02,
                "{}: {name} is {got:.4}, the preset list says {stated}",
                preset.name
            );
        }
        assert_eq!(
            Some(f.vtest_counts),
            s.vtest_counts,
            "{}: vtest counts",
            preset.name
        );
        assert_eq!(
            Some(f.highway_counts),
            s.highway_counts,
            "{}: highway counts",
            preset.name
        );
    }
    check_golden(&golden);
}
