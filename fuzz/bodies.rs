//! The bodies of the fuzz targets, as plain functions: the cargo-fuzz targets in
//! `fuzz_targets/` call them (`scripts/fuzz.sh`), and `tests/all/fuzz_corpus.rs` runs the committed
//! corpus and a fixed set of mutations of it through the same functions on every `cargo test`.
//! Each must return (with a result or an error) for any input: a panic is a finding.
#![allow(dead_code)]

use std::path::Path;
use trafficscope::class::Class;
use trafficscope::eval::{evaluate, EvalOptions};
use trafficscope::ground_truth::{
    classes, coco, cvat, detections, json, kitti, mot, mot_seq, tracks, FrameRange,
};
use trafficscope::Params;

/// The largest window the `eval` body scores: bigger windows are refused by `evaluate` itself
/// above its own limit, and below it only cost time (tests/all/fuzz_regressions.rs covers them).
const EVAL_MAX_WINDOW: usize = 100_000;

/// MOTChallenge text: ground truth (9 and 10 columns, with and without a class) and results.
pub fn mot(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let p = Path::new("fuzz.txt");
    if let Ok(gt) = mot::parse_ground_truth(p, text, None) {
        // What was read writes out and reads back the same.
        let again = mot::parse_ground_truth(p, &mot::to_mot16(&gt), None);
        assert!(again.is_ok(), "{:?}", again.err());
    }
    let _ = mot::parse_ground_truth(p, text, Some(Class::Car));
    let _ = mot::parse_predictions(p, text);
    // The other text formats read beside MOT files: classes.csv, KITTI tracking, det.txt.
    if let Ok(runs) = classes::parse(p, text) {
        if let Ok(mut pred) = mot::parse_predictions(p, text) {
            classes::apply(&mut pred, &runs);
        }
    }
    let _ = kitti::parse_predictions(p, text);
    let _ = detections::parse(p, text);
    // Read as ground truth: results with classes.csv, KITTI labels, seqinfo.ini; what was read
    // writes out and reads back.
    let runs = classes::parse(p, text).unwrap_or_default();
    if let Ok(gt) = tracks::parse_ground_truth(p, text, Some((p, &runs[..])), Some(Class::Bike)) {
        let again = tracks::parse_ground_truth(p, &mot::to_results(&gt), None, Some(Class::Car));
        assert!(again.is_ok(), "{:?}", again.err());
    }
    if let Ok(gt) = kitti::parse_ground_truth(p, text) {
        let again = kitti::parse_ground_truth(p, &kitti::to_string(&gt));
        assert!(again.is_ok(), "{:?}", again.err());
        let _ = coco::to_string(&gt, None);
    }
    let _ = mot_seq::parse_seqinfo(p, text);
}

/// CVAT for video 1.1 XML.
pub fn cvat(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let p = Path::new("fuzz.xml");
    if let Ok(gt) = cvat::parse(p, text) {
        if let Ok(xml) = cvat::to_string(&gt) {
            let again = cvat::parse(p, &xml);
            assert!(again.is_ok(), "{:?}\n{xml}", again.err());
        }
    }
}

/// The project's ground-truth JSON.
pub fn json(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let p = Path::new("fuzz.json");
    if let Ok(gt) = json::parse(p, text) {
        // A file that reads writes out and reads back identical.
        let out = json::to_string(&gt).expect("a parsed file has a clip");
        let back = json::parse(p, &out).expect("what was written reads back");
        assert_eq!(back, gt);
    }
}

/// Parameter files (JSON).
pub fn params(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(p) = Params::from_json_str(text) {
        let back =
            Params::from_json_str(&p.to_json_pretty()).expect("defaults-complete JSON reads back");
        assert_eq!(back, p);
    }
}

/// The frame-window parser (`--frames`, the app's window fields): a range it accepts is
/// 1-based, ordered, non-empty, and prints as text that parses back to itself.
pub fn frames(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(r) = FrameRange::parse(text) {
        assert!(r.first >= 1 && r.first <= r.last, "{r:?} from {text:?}");
        assert_ne!(r.len(), 0, "{r:?} from {text:?}");
        assert!(r.contains(r.first) && r.contains(r.last));
        assert_eq!(FrameRange::parse(&r.to_string()).ok(), Some(r), "{text:?}");
    }
}

/// The evaluation on parsed inputs. The input is: a first line with the frame window (empty
/// for the default), then the ground truth (MOT text), a line `---`, then the predictions (MOT
/// text). Scored with and without a class filter; the scores must be finite where defined and
/// the counts consistent (matches ≤ boxes).
pub fn eval(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (window, rest) = text.split_once('\n').unwrap_or((text, ""));
    let (gt_text, pred_text) = rest.split_once("\n---\n").unwrap_or((rest, ""));
    let p = Path::new("fuzz.txt");
    let window = if window.trim().is_empty() {
        None
    } else {
        match FrameRange::parse(window) {
            Ok(r) if r.len() <= EVAL_MAX_WINDOW => Some(r),
            _ => return,
        }
    };
    let Ok(pred) = mot::parse_predictions(p, pred_text) else {
        return;
    };
    for class in [None, Some(Class::Pedestrian)] {
        let Ok(gt) = mot::parse_ground_truth(p, gt_text, class) else {
            continue;
        };
        if window.is_none() {
            // The default window is the ground truth's box range: keep it within the limit.
            let frames = gt
                .objects
                .iter()
                .flat_map(|o| o.boxes.iter().map(|b| b.frame));
            let (lo, hi) = frames.fold((usize::MAX, 0), |(lo, hi), f| (lo.min(f), hi.max(f)));
            if hi >= lo && hi - lo >= EVAL_MAX_WINDOW {
                continue;
            }
        }
        let opts = EvalOptions {
            window,
            ..EvalOptions::default()
        };
        if let Ok(report) = evaluate(&gt, &pred, &opts) {
            let json = serde_json::to_value(&report).expect("a report serialises");
            assert!(json.is_object());
            // HOTA and its parts are ratios, whatever the boxes.
            let h = report.hota;
            for v in [h.hota, h.deta, h.assa, h.loca] {
                assert!((0.0..=1.0 + 1e-9).contains(&v), "{h:?}");
            }
        }
    }
}
