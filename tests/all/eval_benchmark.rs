//! `eval` over a MOTChallenge folder of two sequences (tests/fixtures/eval/trackeval/bench:
//! seqmaps/bench.txt, SEQ/gt/gt.txt, SEQ/seqinfo.ini; bench_results/SEQ.txt): per-sequence
//! and combined rows agree with TrackEval's (bench_expected.json, scripts/trackeval_fixtures.py)
//! to 1e-6.

use crate::common::run::Bounded;
use std::path::{Path, PathBuf};
use std::process::Command;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/eval/trackeval")
}

fn run(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_trafficscope"))
        .args(args)
        .output_bounded()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn bench_eval(gt: &Path, pred: &Path, format: &str) -> (bool, String, String) {
    run(&[
        "eval",
        "--gt",
        gt.to_str().unwrap(),
        "--pred",
        pred.to_str().unwrap(),
        "--format",
        format,
    ])
}

#[test]
fn two_sequences_score_and_combine_as_trackeval() {
    let (gt, pred) = (fixtures().join("bench"), fixtures().join("bench_results"));
    let (ok, out, err) = bench_eval(&gt, &pred, "json");
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let want: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(fixtures().join("bench_expected.json")).unwrap(),
    )
    .unwrap();
    let seqs = v["sequences"].as_array().unwrap();
    assert_eq!(seqs.len(), 2);
    let rows = seqs.iter().chain(std::iter::once(&v["combined"]));
    for row in rows {
        let name = row["name"].as_str().unwrap();
        let w = &want[name];
        assert!(w.is_object(), "{name}");
        for (ours, theirs) in [
            ("/hota/hota", "hota"),
            ("/hota/deta", "deta"),
            ("/hota/assa", "assa"),
            ("/hota/loca", "loca"),
            ("/clear/mota", "mota"),
            ("/clear/motp", "motp"),
            ("/clear/idf1", "idf1"),
            ("/clear/idp", "idp"),
            ("/clear/idr", "idr"),
        ] {
            let a = row.pointer(ours).unwrap().as_f64().unwrap();
            let b = w[theirs].as_f64().unwrap();
            assert!(
                (a - b).abs() < 1e-6,
                "{name} {ours}: ours {a}, TrackEval {b}"
            );
        }
        for (ours, theirs) in [
            ("/clear/tp", "tp"),
            ("/clear/fp", "fp"),
            ("/clear/fn", "fn"),
            ("/clear/idsw", "idsw"),
            ("/clear/idtp", "idtp"),
        ] {
            assert_eq!(
                row.pointer(ours).unwrap().as_u64(),
                w[theirs].as_u64(),
                "{name} {ours}"
            );
        }
    }
    // The combined row is not the mean of the sequences' HOTA.
    let mean = (seqs[0]["hota"]["hota"].as_f64().unwrap()
        + seqs[1]["hota"]["hota"].as_f64().unwrap())
        / 2.0;
    assert!((v["combined"]["hota"]["hota"].as_f64().unwrap() - mean).abs() > 1e-4);
    for (fmt, header) in [
        ("md", "| Sequence |"),
        ("csv", "sequence,frames,hota"),
        ("latex", "\\begin{tabular}"),
    ] {
        let (ok, out, err) = bench_eval(&gt, &pred, fmt);
        assert!(ok, "{err}");
        assert!(out.contains(header), "{fmt}: {out}");
        for seq in ["SEQ-A", "SEQ-B", "COMBINED"] {
            assert!(out.contains(seq), "{fmt}: {seq}");
        }
    }
}

#[test]
fn a_missing_or_overlong_results_file_is_an_error_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let pred = tmp.path().join("res");
    std::fs::create_dir(&pred).unwrap();
    std::fs::copy(
        fixtures().join("bench_results/SEQ-A.txt"),
        pred.join("SEQ-A.txt"),
    )
    .unwrap();
    let gt = fixtures().join("bench");
    let (ok, _, err) = bench_eval(&gt, &pred, "md");
    assert!(
        !ok && err.contains("SEQ-B") && err.contains("missing"),
        "{err}"
    );
    std::fs::write(pred.join("SEQ-B.txt"), "9999,1,0,0,10,10,1,-1,-1,-1\n").unwrap();
    let (ok, _, err) = bench_eval(&gt, &pred, "md");
    assert!(
        !ok && err.contains("9999") && err.contains("seqLength"),
        "{err}"
    );
    let (ok, _, err) = bench_eval(&gt, &fixtures().join("bench_results/SEQ-A.txt"), "md");
    assert!(!ok && err.contains("folder"), "{err}");
}
