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

#[test]
fn json_numbers_survive_a_save_and_load_exactly() {
    // fuzz/json: x = 244444444444444444444444444444444444444418.0 was read as
    // 2.4444444444444448e41, written so, and read back as 2.4444444444444444e41: a label file
    // changed by a save and load. serde_json's float_roundtrip feature reads numbers exactly.
    let p = Path::new("f.json");
    for x in [
        "244444444444444444444444444444444444444418.0",
        "0.1",
        "123.456789012345678",
        "1e-300",
        "9007199254740993",
    ] {
        let text = format!(
            "{{\"format\": \"trafficscope-ground-truth\", \"version\": 1, \"clip\": {{\"file_name\": \"a.mp4\", \"frame_count\": 10, \"width\": 64, \"height\": 48}}, \"objects\": [{{\"id\": 1, \"class\": \"car\", \"boxes\": [{{\"frame\": 2, \"x\": {x}, \"y\": 1, \"w\": 2, \"h\": 3}}]}}]}}"
        );
        let gt = json::parse(p, &text).unwrap();
        let again = json::parse(p, &json::to_string(&gt).unwrap()).unwrap();
        assert_eq!(again, gt, "x = {x}");
        let exact: f64 = x.parse().unwrap();
        assert_eq!(
            gt.objects[0].boxes[0].bbox.x, exact,
            "x = {x} is read exactly"
        );
    }
}

#[test]
fn cvat_many_long_gaps_are_refused_by_their_total() {
    // Each gap is within the per-gap limit, but 30 tracks of two boxes
    // 999,999 frames apart ask for 30 million interpolated boxes from 5 kB of XML.
    let mut xml = String::from("<annotations><version>1.1</version>");
    for id in 0..30 {
        xml.push_str(&format!(
            "<track id=\"{id}\" label=\"car\">{}{}</track>",
            cvat_box("0"),
            cvat_box("999999")
        ));
    }
    xml.push_str("</annotations>");
    assert!(xml.len() < 8_000);
    let e = cvat::parse(Path::new("many.xml"), &xml)
        .unwrap_err()
        .to_string();
    assert!(e.contains("interpolated boxes in all"), "{e}");
    assert!(e.contains("<track id=\"10\">"), "{e}");
    // A few short gaps are filled as before.
    let mut xml = String::from("<annotations><version>1.1</version>");
    for id in 0..2 {
        xml.push_str(&format!(
            "<track id=\"{id}\" label=\"car\">{}{}</track>",
            cvat_box("0"),
            cvat_box("99")
        ));
    }
    xml.push_str("</annotations>");
    let gt = cvat::parse(Path::new("few.xml"), &xml).unwrap();
    assert_eq!(gt.objects.iter().map(|o| o.boxes.len()).sum::<usize>(), 200);
}
