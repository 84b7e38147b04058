//! `trafficscope sweep`: one value per row, only the invalidated stages re-run.

use crate::common::run::Bounded;
use std::path::Path;
use std::process::Command;

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_trafficscope"));
    c.env(
        "XDG_CACHE_HOME",
        std::env::temp_dir().join("trafficscope-test-cache"),
    );
    c
}

fn repo(p: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(p)
        .to_string_lossy()
        .into_owned()
}

#[test]
fn sweep_of_a_detection_parameter_reruns_detection_only_and_scores_each_value() {
    let o = bin()
        .args([
            "sweep",
            &repo("assets/highway.mp4"),
            // The paper's method: with the default preset's re-identification a detection
            // change re-runs from the background (colour histograms need the pixels).
            "--preset",
            "paper",
            "--param",
            "min_area",
            "--from",
            "100",
            "--to",
            "500",
            "--step",
            "200",
        ])
        .args([
            "--gt",
            &repo("ground_truth/highway.json"),
            "--format",
            "csv",
        ])
        .output_bounded()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let text = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0]
        .starts_with("min_area,car,bike,pedestrian,total,f_measure,mota,idf1,hota,l_over_k"));
    assert_eq!(lines.len(), 4, "{text}");
    let mut totals = Vec::new();
    for (l, v) in lines[1..].iter().zip(["100", "300", "500"]) {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f[0], v);
        assert_eq!(f[13], "detection", "{l}");
        assert_eq!(f[14], "700", "{l}");
        let mota: f64 = f[6].parse().unwrap();
        assert!((-10.0..=1.0).contains(&mota), "{l}");
        let hota: f64 = f[8].parse().unwrap();
        assert!((0.0..=1.0).contains(&hota), "{l}");
        totals.push(f[4].parse::<u32>().unwrap());
    }
    assert!(
        totals[0] > totals[2],
        "a larger minimum area counts fewer objects: {totals:?}"
    );
}

#[test]
fn sweep_refuses_bad_arguments() {
    for (args, needle) in [
        (
            vec![
                "--param", "speed", "--from", "1", "--to", "2", "--step", "1",
            ],
            "unknown parameter `speed`",
        ),
        (
            vec!["--param", "c", "--from", "3", "--to", "1", "--step", "1"],
            "from ≤ to",
        ),
        (
            vec!["--param", "c", "--from", "1", "--to", "30", "--step", "10"],
            "out of range",
        ),
    ] {
        let o = bin()
            .arg("sweep")
            .arg(repo("assets/highway.mp4"))
            .args(&args)
            .output_bounded()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
