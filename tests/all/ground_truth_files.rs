//! Ground-truth files: round trips MOT → JSON → MOT and CVAT → JSON → CVAT, MOT15 with a
//! class, and errors that name the file, the line and the field.

use std::path::{Path, PathBuf};
use trafficscope::class::Class;
use trafficscope::ground_truth::{
    self, cvat, json, mot, BoxKind, ClipInfo, Format, Label, ReadOptions,
};
use trafficscope::Error;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/eval/gt")
        .join(name)
}

#[test]
fn mot16_to_json_to_mot16_is_exact() {
    let path = fixture("mot16.txt");
    let original = std::fs::read_to_string(&path).unwrap();
    let mut gt = mot::read_ground_truth(&path, None).unwrap();
    assert_eq!(gt.objects.len(), 4);
    let ignore = gt.objects.iter().find(|o| o.id == 3).unwrap();
    assert_eq!((ignore.label, ignore.mot_class), (Label::Ignore, Some(7)));
    let bike = gt.objects.iter().find(|o| o.id == 4).unwrap();
    assert_eq!((bike.label, bike.mot_class), (Label::Bike, Some(5)));
    assert_eq!(gt.objects[1].boxes[0].visibility, Some(0.75));
    // JSON needs the clip.
    assert!(json::to_string(&gt)
        .unwrap_err()
        .to_string()
        .contains("--clip"));
    gt.clip = Some(ClipInfo {
        file_name: "seq.mp4".into(),
        frame_count: 3,
        width: 640,
        height: 480,
    });
    let dir = tempfile::tempdir().unwrap();
    let j = dir.path().join("seq.json");
    ground_truth::write_ground_truth(&j, &gt, Format::Json).unwrap();
    let back = ground_truth::read_ground_truth(&j, &ReadOptions::default()).unwrap();
    assert_eq!(back, gt);
    assert_eq!(mot::to_mot16(&back), original);
}

#[test]
fn cvat_to_json_to_cvat() {
    let gt = cvat::read(&fixture("cvat.xml")).unwrap();
    assert_eq!(
        gt.clip,
        Some(ClipInfo {
            file_name: "street.mp4".into(),
            frame_count: 10,
            width: 640,
            height: 480
        })
    );
    assert_eq!(gt.objects.len(), 2);
    let car = &gt.objects[0];
    assert_eq!((car.id, car.label), (1, Label::Car));
    // CVAT frames 0, 1 → 1, 2; the outside box at CVAT frame 2 ends the track.
    assert_eq!(
        car.boxes.iter().map(|b| b.frame).collect::<Vec<_>>(),
        vec![1, 2]
    );
    assert_eq!(car.boxes[1].kind, BoxKind::Interpolated);
    assert!(car.boxes[1].occluded);
    assert_eq!(car.boxes[0].bbox.w, 40.0);
    let person = &gt.objects[1];
    assert_eq!(person.label, Label::Pedestrian);
    // Keyframes at CVAT 3 and 6; 4 and 5 are filled by interpolation.
    assert_eq!(
        person.boxes.iter().map(|b| b.frame).collect::<Vec<_>>(),
        vec![4, 5, 6, 7]
    );
    assert_eq!(person.boxes[1].kind, BoxKind::Interpolated);
    assert!((person.boxes[1].bbox.x - 110.0).abs() < 1e-9);

    let dir = tempfile::tempdir().unwrap();
    let j = dir.path().join("street.json");
    json::write(&j, &gt).unwrap();
    let via_json = json::read(&j).unwrap();
    assert_eq!(via_json, gt);
    let xml = cvat::to_string(&via_json).unwrap();
    let x = dir.path().join("street.xml");
    std::fs::write(&x, &xml).unwrap();
    let again = cvat::read(&x).unwrap();
    assert_eq!(
        again, gt,
        "CVAT → JSON → CVAT keeps every box, its kind and flags"
    );
    assert_eq!(cvat::to_string(&again).unwrap(), xml, "export is stable");
    assert!(
        xml.contains("<box frame=\"2\" keyframe=\"1\" outside=\"1\""),
        "{xml}"
    );
}

#[test]
fn mot15_needs_a_class_and_conf_zero_is_ignore() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("gt.txt");
    std::fs::write(&p, "1,1,10,20,30,60,1,-4.1,-7.3,0\n1,2,50,20,30,60,0,-1,-1,-1\n2,1,11,20,30,60,1,-4.2,-7.3,0\n").unwrap();
    let e = mot::read_ground_truth(&p, None).unwrap_err().to_string();
    assert!(e.contains("--class") && e.contains("gt.txt:1"), "{e}");
    let gt = mot::read_ground_truth(&p, Some(Class::Pedestrian)).unwrap();
    assert!(gt.objects.iter().all(|o| o.label == Label::Pedestrian));
    let o2 = gt.objects.iter().find(|o| o.id == 2).unwrap();
    assert!(!o2.boxes[0].consider, "conf 0 marks an ignore box");
    let preds = gt.to_predictions();
    assert_eq!(
        preds.detections.len(),
        2,
        "ignore boxes are not predictions"
    );
}

fn parse_error(e: Error) -> (usize, String) {
    match e {
        Error::Parse { line, message, .. } => (line, message),
        other => panic!("expected a parse error, got {other}"),
    }
}

#[test]
fn bad_mot_lines_name_line_and_field() {
    let p = Path::new("bad.txt");
    let (line, msg) = parse_error(
        mot::parse_ground_truth(p, "1,1,10,20,30,60,1,1,1\n\n2,1,x,20,30,60,1,1,1\n", None)
            .unwrap_err(),
    );
    assert_eq!(line, 3);
    assert!(
        msg.contains("column 3 (left)") && msg.contains("'x'"),
        "{msg}"
    );
    let (line, msg) = parse_error(
        mot::parse_ground_truth(p, "1,1,10,20,30,60,1,1,1\n1,1,10,20,30,60,1,1,1\n", None)
            .unwrap_err(),
    );
    assert_eq!(line, 2);
    assert!(
        msg.contains("already has a box in frame 1 (line 1)"),
        "{msg}"
    );
    let (line, msg) =
        parse_error(mot::parse_ground_truth(p, "0,1,10,20,30,60,1,1,1\n", None).unwrap_err());
    assert_eq!(line, 1);
    assert!(msg.contains("column 1 (frame)"), "{msg}");
    let (_, msg) =
        parse_error(mot::parse_ground_truth(p, "1,1,10,20,-3,60,1,1,1\n", None).unwrap_err());
    assert!(
        msg.contains("column 5 (width)") && msg.contains("negative"),
        "{msg}"
    );
    let (line, msg) = parse_error(
        mot::parse_predictions(p, "1,1,10,20,30,60,1,3,-1,-1\n1,2,10,20,30\n").unwrap_err(),
    );
    assert_eq!(line, 2);
    assert!(msg.contains("expected 10 columns"), "{msg}");
    let (_, msg) = parse_error(
        mot::parse_ground_truth(p, "1,1,10,20,30,60,1,1,1\n2,1,10,20,30,60,1,3,1\n", None)
            .unwrap_err(),
    );
    assert!(msg.contains("changes class"), "{msg}");
}

#[test]
fn bad_cvat_names_line_and_attribute() {
    let p = Path::new("bad.xml");
    let text = "<annotations>\n<track id=\"0\" label=\"car\">\n<box frame=\"0\" outside=\"0\" keyframe=\"1\" xtl=\"a\" ytl=\"0\" xbr=\"5\" ybr=\"5\"/>\n</track>\n</annotations>\n";
    let (line, msg) = parse_error(cvat::parse(p, text).unwrap_err());
    assert_eq!(line, 3);
    assert!(msg.contains("xtl"), "{msg}");
    // (truck, bus and van are read as car through the default label map: tests/all/cvat_labels.rs)
    let text = "<annotations>\n<track id=\"0\" label=\"tram\">\n</track>\n</annotations>\n";
    let (line, msg) = parse_error(cvat::parse(p, text).unwrap_err());
    assert_eq!(line, 2);
    assert!(msg.contains("tram"), "{msg}");
    let (_, msg) = parse_error(
        cvat::parse(
            p,
            "<annotations><track id=\"0\" label=\"car\"></annotations>",
        )
        .unwrap_err(),
    );
    assert!(msg.contains("XML"), "{msg}");
    let (_, msg) = parse_error(
        cvat::parse(
            p,
            "<annotations><image id=\"0\" name=\"a.jpg\"/></annotations>",
        )
        .unwrap_err(),
    );
    assert!(msg.contains("CVAT for images"), "{msg}");
}

#[test]
fn formats_are_recognised_by_content() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("noext");
    std::fs::copy(fixture("cvat.xml"), &a).unwrap();
    assert_eq!(ground_truth::detect_format(&a).unwrap(), Format::Cvat);
    std::fs::copy(fixture("mot16.txt"), &a).unwrap();
    assert_eq!(ground_truth::detect_format(&a).unwrap(), Format::Mot16);
    std::fs::write(&a, "1,2,3\n").unwrap();
    let e = ground_truth::detect_format(&a).unwrap_err().to_string();
    assert!(
        e.contains("noext:1") && e.contains("this line has 3"),
        "{e}"
    );
}
