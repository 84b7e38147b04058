//! Inputs found by fuzzing the parsers (fuzz/, scripts/fuzz.sh) or by reviewing them for what
//! a fuzzer would find, kept as regression tests: each must give an error (or a result), never
//! a panic, an overflow or an unbounded allocation.

use std::path::Path;
use trafficscope::ground_truth::{cvat, json, mot};
use trafficscope::Params;

fn cvat_track(boxes: &str, meta: &str) -> String {
    format!("<annotations><version>1.1</version>{meta}<track id=\"0\" label=\"car\">\n{boxes}</track></annotations>")
}

fn cvat_box(frame: &str) -> String {
    format!("<box frame=\"{frame}\" outside=\"0\" occluded=\"0\" keyframe=\"1\" xtl=\"1\" ytl=\"1\" xbr=\"5\" ybr=\"5\"/>\n")
}

#[test]
fn cvat_boxes_far_apart_are_refused_not_filled() {
    // Review: two boxes 4e9 frames apart would have been filled with 4e9 interpolated boxes.
    let text = cvat_track(&(cvat_box("0") + &cvat_box("4000000000")), "");
    let e = cvat::parse(Path::new("f.xml"), &text)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("f.xml:3") && e.contains("more than the 1000000"),
        "{e}"
    );
    // With the clip's size in the file, a box beyond it is refused at its line.
    let meta = "<meta><task><size>10</size><original_size><width>64</width><height>48</height></original_size></task></meta>";
    let text = cvat_track(&(cvat_box("0") + &cvat_box("10")), meta);
    let e = cvat::parse(Path::new("f.xml"), &text)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("f.xml:3") && e.contains("<size> is 10 frames"),
        "{e}"
    );
    // The largest frame number does not overflow.
    let text = cvat_track(&cvat_box(&usize::MAX.to_string()), "");
    let e = cvat::parse(Path::new("f.xml"), &text)
        .unwrap_err()
        .to_string();
    assert!(e.contains("too large"), "{e}");
}

#[test]
fn odd_but_valid_inputs_do_not_panic() {
    let p = Path::new("f");
    for text in [
        "",
        "\u{feff}",
        "#\n",
        "1 1 1 1 1 1 1 1 1",
        "4294967295,4294967295,0,0,1,1,1,1,1",
    ] {
        let _ = mot::parse_ground_truth(p, text, None);
        let _ = mot::parse_predictions(p, text);
    }
    for text in [
        "",
        "{",
        "[]",
        "{\"format\":\"trafficscope-ground-truth\",\"version\":1}",
        "\"\u{1F600}\"",
    ] {
        assert!(json::parse(p, text).is_err());
        assert!(Params::from_json_str(text).is_err());
    }
    assert!(cvat::parse(p, "<a").is_err());
}
