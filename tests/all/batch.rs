//! `trafficscope batch` on real clips: copies of the bundled clip, an image folder of its first
//! frames, a corrupt file; outputs per clip, skips and re-runs, shards, a manifest with ground
//! truth.

use crate::common::bad_inputs::{highway, random_mp4};
use crate::common::run::Bounded;
use opencv::prelude::*;
use opencv::{imgcodecs, videoio};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_trafficscope"));
    c.env(
        "XDG_CACHE_HOME",
        std::env::temp_dir().join("trafficscope-test-cache"),
    );
    c
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output_bounded().expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The first `n` frames of the bundled clip as `dir/name/in000001.png …`.
fn image_folder(dir: &Path, name: &str, n: usize) -> PathBuf {
    let p = dir.join(name);
    std::fs::create_dir_all(&p).unwrap();
    let mut cap = videoio::VideoCapture::from_file(s(&highway()), videoio::CAP_FFMPEG).unwrap();
    let mut m = opencv::core::Mat::default();
    for k in 1..=n {
        assert!(cap.read(&mut m).unwrap());
        let f = p.join(format!("in{k:06}.png"));
        assert!(imgcodecs::imwrite(s(&f), &m, &opencv::core::Vector::new()).unwrap());
    }
    p
}

/// The summary's rows by clip: (status, the whole row as a map of column → cell).
fn summary(out: &Path) -> BTreeMap<String, BTreeMap<String, String>> {
    let text = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            // The error cell may be quoted with commas inside: the tests read the cells before it.
            let cells: Vec<String> = l.split(',').map(String::from).collect();
            let row: BTreeMap<String, String> = header.iter().cloned().zip(cells).collect();
            (row["clip"].clone(), row)
        })
        .collect()
}

fn statuses(out: &Path) -> BTreeMap<String, String> {
    summary(out)
        .into_iter()
        .map(|(k, r)| (k, r["status"].clone()))
        .collect()
}

fn status_map(pairs: &[(&str, &str)]) -> BTreeMap<String, String> {
    pairs
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect()
}

#[test]
fn batch_runs_a_folder_skips_what_is_done_reruns_on_a_change_and_survives_a_bad_clip() {
    let dir = tempfile::tempdir().unwrap();
    let clips = dir.path().join("clips");
    std::fs::create_dir_all(&clips).unwrap();
    std::fs::copy(highway(), clips.join("cam1.mp4")).unwrap();
    // A camera per folder: found in its subfolder, named by its path.
    std::fs::create_dir_all(clips.join("north")).unwrap();
    std::fs::copy(highway(), clips.join("north/cam1.mp4")).unwrap();
    image_folder(&clips, "frames", 30);
    random_mp4(&clips);
    std::fs::write(clips.join("notes.txt"), "not a clip").unwrap();
    let out = dir.path().join("out");
    let args = [
        "batch",
        s(&clips),
        "--out",
        s(&out),
        "--max-frames",
        "30",
        "--preset",
        "paper",
    ];
    let o = run(&args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "a clip failed: {err}");
    assert!(err.contains("random: failed"), "{err}");
    assert!(err.contains("[4/4]"), "progress per clip: {err}");
    assert_eq!(
        statuses(&out),
        status_map(&[
            ("cam1", "ok"),
            ("frames", "ok"),
            ("north__cam1", "ok"),
            ("random", "failed")
        ])
    );
    let rows = summary(&out);
    assert_eq!(rows["cam1"]["frames"], "30");
    assert_eq!(rows["frames"]["frames"], "30");
    assert!(!rows["random"]["error"].is_empty());
    for name in ["cam1", "frames"] {
        for f in ["tracks.txt", "classes.csv", "counts.json", "done.json"] {
            assert!(out.join(name).join(f).is_file(), "{name}/{f}");
        }
    }
    assert!(out.join("random/failed.json").is_file());
    assert!(!out.join("random/done.json").exists());
    assert!(out.join("summary.md").is_file());
    assert_no_leftovers(&out);

    // The per-clip outputs are track's, byte for byte.
    let single = dir.path().join("single");
    let t = run(&[
        "track",
        s(&clips.join("cam1.mp4")),
        "--out",
        s(&single),
        "--max-frames",
        "30",
        "--preset",
        "paper",
        "-q",
    ]);
    assert!(t.status.success(), "{}", stderr(&t));
    for f in ["tracks.txt", "classes.csv", "counts.json"] {
        assert_eq!(
            std::fs::read(single.join(f)).unwrap(),
            std::fs::read(out.join("cam1").join(f)).unwrap(),
            "{f}"
        );
    }

    // Again: the finished clips are skipped (their files untouched), the bad one tried again.
    let stamp = |p: PathBuf| std::fs::metadata(p).unwrap().modified().unwrap();
    let before = stamp(out.join("cam1/tracks.txt"));
    let o = run(&args);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(
        statuses(&out),
        status_map(&[
            ("cam1", "skipped"),
            ("frames", "skipped"),
            ("north__cam1", "skipped"),
            ("random", "failed")
        ])
    );
    assert_eq!(before, stamp(out.join("cam1/tracks.txt")));
    assert_eq!(summary(&out)["cam1"]["frames"], "30", "results kept");

    // A changed parameter runs every clip again; the same parameters skip them again.
    let params = dir.path().join("p.json");
    std::fs::write(&params, r#"{"min_area": 150}"#).unwrap();
    let mut changed = args.to_vec();
    changed.extend(["--params", s(&params), "-q"]);
    let o = run(&changed);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("random: failed"),
        "failures are reported with -q"
    );
    assert!(!stderr(&o).contains("[1/4] cam1"), "no progress with -q");
    assert_eq!(
        statuses(&out),
        status_map(&[
            ("cam1", "ok"),
            ("frames", "ok"),
            ("north__cam1", "ok"),
            ("random", "failed")
        ])
    );
    let counts = std::fs::read_to_string(out.join("cam1/counts.json")).unwrap();
    assert!(counts.contains("\"min_area\": 150"), "{counts}");
    let o = run(&changed);
    assert_eq!(statuses(&out)["cam1"], "skipped", "{}", stderr(&o));
    // --force runs it anyway.
    changed.push("--force");
    run(&changed);
    assert_eq!(statuses(&out)["cam1"], "ok");
}

#[test]
fn batch_shards_cover_every_clip_exactly_once_and_the_summary_sees_them_all() {
    let dir = tempfile::tempdir().unwrap();
    let clips = dir.path().join("clips");
    std::fs::create_dir_all(&clips).unwrap();
    for n in ["a.mp4", "b.mp4"] {
        std::fs::copy(highway(), clips.join(n)).unwrap();
    }
    image_folder(&clips, "c", 12);
    let out = dir.path().join("out");
    let shard = |i: &str| {
        let o = run(&[
            "batch",
            s(&clips),
            "--out",
            s(&out),
            "--max-frames",
            "12",
            "--shard",
            i,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        // The clips this shard ran, from its progress lines "[k/n] NAME (SOURCE)".
        stderr(&o)
            .lines()
            .filter(|l| l.starts_with('[') && l.contains(": ok,"))
            .map(|l| {
                l.split_whitespace()
                    .nth(1)
                    .unwrap()
                    .trim_end_matches(':')
                    .to_string()
            })
            .collect::<Vec<_>>()
    };
    let first = shard("1/2");
    assert_eq!(
        first,
        ["a", "c"],
        "every 2nd clip from the 1st, in name order"
    );
    assert_eq!(
        statuses(&out),
        status_map(&[("a", "ok"), ("b", "pending"), ("c", "ok")])
    );
    let second = shard("2/2");
    assert_eq!(second, ["b"]);
    // The last shard's summary covers the clips of the first.
    assert_eq!(
        statuses(&out),
        status_map(&[("a", "ok"), ("b", "ok"), ("c", "ok")])
    );
    for n in ["a", "b", "c"] {
        assert!(out.join(n).join("done.json").is_file(), "{n}");
    }
    let o = run(&["batch", s(&clips), "--out", s(&out), "--shard", "3/2"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
}

#[test]
fn batch_manifest_with_ground_truth_lines_and_clips_sharing_a_file_name() {
    let dir = tempfile::tempdir().unwrap();
    for sub in ["north", "south"] {
        std::fs::create_dir_all(dir.path().join(sub)).unwrap();
        std::fs::copy(highway(), dir.path().join(sub).join("highway.mp4")).unwrap();
    }
    let gt = Path::new(env!("CARGO_MANIFEST_DIR")).join("ground_truth/highway.json");
    std::fs::write(
        dir.path().join("lines.json"),
        r#"{"lines": [{"name": "mid", "a": [0, 120], "b": [320, 120]}]}"#,
    )
    .unwrap();
    let manifest = dir.path().join("clips.csv");
    std::fs::write(
        &manifest,
        format!(
            "clip,gt,lines,preset\nnorth/highway.mp4,{},lines.json,\nsouth/highway.mp4,,,paper\n",
            s(&gt)
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = run(&[
        "batch",
        s(&manifest),
        "--out",
        s(&out),
        "--max-frames",
        "600",
    ]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let rows = summary(&out);
    let keys: Vec<&String> = rows.keys().collect();
    assert_eq!(keys, ["north__highway", "south__highway"], "{err}");
    let north = &rows["north__highway"];
    assert_eq!(north["status"], "ok");
    let mota: f64 = north["mota"].parse().unwrap();
    let idf1: f64 = north["idf1"].parse().unwrap();
    let f1: f64 = north["detection_f1"].parse().unwrap();
    assert!(mota > 0.0 && idf1 > 0.0 && f1 > 0.0, "{north:?}");
    assert!(err.contains("frames 470..600"), "{err}");
    let crossings: u32 = north["line:mid"].parse().unwrap();
    assert!(
        crossings > 0,
        "cars cross the middle of the highway: {north:?}"
    );
    assert!(out.join("north__highway/lines.json").is_file());
    let south = &rows["south__highway"];
    assert_eq!(south["mota"], "", "no ground truth, no scores");
    assert_eq!(south["line:mid"], "");
    assert!(!out.join("south__highway/lines.json").exists());

    // The scores are the library's evaluation, as `eval` gives them.
    let e = run(&[
        "eval",
        "--gt",
        s(&gt),
        "--pred",
        s(&out.join("north__highway/tracks.txt")),
        "--frames",
        "470..600",
        "--format",
        "json",
        "--force",
    ]);
    assert!(e.status.success(), "{}", stderr(&e));
    let report: serde_json::Value = serde_json::from_slice(&e.stdout).unwrap();
    let want = report["clear"]["mota"].as_f64().unwrap();
    assert!((want - mota).abs() < 1e-4, "{want} vs {mota}");

    // A manifest naming an unknown column is refused before any clip.
    std::fs::write(&manifest, "clip,colour\nnorth/highway.mp4,red\n").unwrap();
    let o = run(&["batch", s(&manifest), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("colour"), "{}", stderr(&o));
}

/// Every file of every clip folder of a batch's output (`done.json` without its result's
/// `seconds`, the one value that depends on the run), by clip and file name.
fn outputs(out: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut files = BTreeMap::new();
    for e in std::fs::read_dir(out).unwrap() {
        let clip = e.unwrap().path();
        if !clip.is_dir() {
            continue;
        }
        let name = clip.file_name().unwrap().to_string_lossy().into_owned();
        for f in std::fs::read_dir(&clip).unwrap() {
            let f = f.unwrap().path();
            let file = f.file_name().unwrap().to_string_lossy().into_owned();
            let mut bytes = std::fs::read(&f).unwrap();
            if file == "done.json" {
                let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                v["result"]
                    .as_object_mut()
                    .unwrap()
                    .remove("seconds")
                    .unwrap();
                bytes = serde_json::to_vec(&v).unwrap();
            }
            files.insert(format!("{name}/{file}"), bytes);
        }
    }
    files
}

/// Asserts two batches' outputs are the same files with the same bytes, naming what differs.
fn assert_same_outputs(a: &BTreeMap<String, Vec<u8>>, b: &BTreeMap<String, Vec<u8>>, what: &str) {
    let names = |m: &BTreeMap<String, Vec<u8>>| m.keys().cloned().collect::<Vec<_>>();
    assert_eq!(names(a), names(b), "{what}: the same files");
    for (name, bytes) in a {
        if *bytes != b[name] {
            let (x, y) = (
                String::from_utf8_lossy(bytes),
                String::from_utf8_lossy(&b[name]),
            );
            let line = x.lines().zip(y.lines()).find(|(p, q)| p != q);
            panic!("{what}: {name} differs, first at {line:?}");
        }
    }
}

/// No staging folder (`.NAME.partial`) or other hidden file is left in a batch's output.
fn assert_no_leftovers(out: &Path) {
    let leftovers: Vec<String> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

fn done_clips(out: &Path) -> usize {
    std::fs::read_dir(out)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
                .filter(|e| e.path().join("done.json").is_file())
                .count()
        })
        .unwrap_or(0)
}

#[test]
fn a_batch_killed_half_way_and_restarted_or_run_in_concurrent_shards_writes_what_one_run_writes() {
    let dir = tempfile::tempdir().unwrap();
    let clips = dir.path().join("clips");
    std::fs::create_dir_all(&clips).unwrap();
    for n in ["a.mp4", "b.mp4", "c.mp4", "d.mp4"] {
        std::fs::copy(highway(), clips.join(n)).unwrap();
    }
    image_folder(&clips, "e", 60);
    image_folder(&clips, "f", 40);
    let batch = |out: &Path, extra: &[&str]| {
        let mut c = bin();
        c.args([
            "batch",
            s(&clips),
            "--out",
            s(out),
            "--max-frames",
            "150",
            "-q",
        ])
        .args(extra);
        c
    };
    // One uninterrupted run.
    let whole = dir.path().join("whole");
    let o = batch(&whole, &[]).output_bounded().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let reference = outputs(&whole);
    assert_eq!(done_clips(&whole), 6);
    assert!(reference.contains_key("a/tracks.txt") && reference.contains_key("f/counts.json"));

    // Killed once two clips are done, then started again.
    let killed = dir.path().join("killed");
    let mut child = batch(&killed, &[]).spawn().unwrap();
    let start = std::time::Instant::now();
    while done_clips(&killed) < 2 {
        assert!(
            start.elapsed() < std::time::Duration::from_secs(300),
            "two clips in five minutes"
        );
        assert!(child.try_wait().unwrap().is_none(), "ended before the kill");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let at_kill = done_clips(&killed);
    assert!(at_kill < 6, "killed half-way: {at_kill} of 6 done");
    let o = batch(&killed, &[]).output_bounded().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let st = statuses(&killed);
    assert_eq!(
        st.values().filter(|s| *s == "skipped").count(),
        at_kill,
        "what was done is skipped: {st:?}"
    );
    assert_same_outputs(&outputs(&killed), &reference, "killed and restarted");
    assert_no_leftovers(&killed);

    // Two shards at once into one folder (what GNU parallel or a job array does).
    let sharded = dir.path().join("sharded");
    let mut one = batch(&sharded, &["--shard", "1/2"]).spawn().unwrap();
    let mut two = batch(&sharded, &["--shard", "2/2"]).spawn().unwrap();
    assert!(one.wait().unwrap().success() && two.wait().unwrap().success());
    assert_same_outputs(&outputs(&sharded), &reference, "two concurrent shards");
    let o = batch(&sharded, &["--summary-only"])
        .output_bounded()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(statuses(&sharded).len(), 6);
    assert!(statuses(&sharded)
        .values()
        .all(|s| s == "ok" || s == "skipped"));
}
