//! CVAT: other label names through the label map (truck, bus, van → car by default; listed by
//! `convert`), and exports that declare their box attributes in `<meta>`, so that CVAT keeps them.

use crate::common::run::Bounded;
use std::path::Path;
use std::process::Command;
use trafficscope::ground_truth::{cvat, label_map::LabelMap, Label};

const TASK: &str = r#"<?xml version="1.0" encoding="utf-8"?>
<annotations>
  <version>1.1</version>
  <meta><task><size>10</size><original_size><width>320</width><height>240</height></original_size><source>clip.mp4</source></task></meta>
  <track id="0" label="truck" source="manual">
    <box frame="0" keyframe="1" outside="0" occluded="0" xtl="10" ytl="10" xbr="50" ybr="40" z_order="0"><attribute name="visibility">0.5</attribute></box>
    <box frame="2" keyframe="1" outside="1" occluded="0" xtl="10" ytl="10" xbr="50" ybr="40" z_order="0"/>
  </track>
  <track id="1" label="Bus" source="manual">
    <box frame="3" keyframe="1" outside="0" occluded="1" xtl="100" ytl="10" xbr="150" ybr="40" z_order="0"><attribute name="ignore">true</attribute></box>
  </track>
  <track id="2" label="person" source="manual">
    <box frame="4" keyframe="1" outside="0" occluded="0" xtl="200" ytl="10" xbr="210" ybr="40" z_order="0"/>
  </track>
</annotations>
"#;

#[test]
fn other_label_names_are_read_through_the_map_and_listed() {
    let (gt, mapped) = cvat::parse_with(Path::new("t.xml"), TASK, &LabelMap::default()).unwrap();
    let labels: Vec<Label> = gt.objects.iter().map(|o| o.label).collect();
    assert_eq!(labels, [Label::Car, Label::Car, Label::Pedestrian]);
    assert_eq!(
        mapped,
        vec![
            ("Bus".to_string(), Label::Car, 1),
            ("truck".to_string(), Label::Car, 1)
        ]
    );
    // Without a map, the name is refused with the track and the map in the message.
    let e = cvat::parse_with(Path::new("t.xml"), TASK, &LabelMap::parse("").unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("'truck'") && e.contains("--label-map"), "{e}");
    // A map of one's own.
    let (gt, _) = cvat::parse_with(
        Path::new("t.xml"),
        TASK,
        &LabelMap::parse("truck=ignore,bus=car").unwrap(),
    )
    .unwrap();
    assert_eq!(gt.objects[0].label, Label::Ignore);
}

#[test]
fn exports_declare_their_attributes_and_keep_them() {
    let (gt, _) = cvat::parse_with(Path::new("t.xml"), TASK, &LabelMap::default()).unwrap();
    let xml = cvat::to_string(&gt).unwrap();
    // Every label declares ignore (checkbox) and visibility (number) in <meta>.
    let meta = &xml[xml.find("<meta>").unwrap()..xml.find("</meta>").unwrap()];
    assert_eq!(meta.matches("<label>").count(), 4);
    // (the label `ignore` is one more <name>ignore</name>)
    assert_eq!(meta.matches("<name>ignore</name>").count(), 5, "{meta}");
    assert_eq!(meta.matches("<name>visibility</name>").count(), 4);
    assert_eq!(meta.matches("<input_type>checkbox</input_type>").count(), 4);
    assert_eq!(meta.matches("<input_type>number</input_type>").count(), 4);
    // Every attribute a box uses is declared, and the round trip keeps them.
    assert!(xml.contains(r#"<attribute name="ignore">true</attribute>"#));
    assert!(xml.contains(r#"<attribute name="visibility">0.5</attribute>"#));
    let back = cvat::parse(Path::new("back.xml"), &xml).unwrap();
    assert_eq!(back.objects, gt.objects);
}

#[test]
fn convert_lists_the_names_it_mapped() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("task.xml");
    std::fs::write(&input, TASK).unwrap();
    let out = dir.path().join("gt.json");
    let o = Command::new(env!("CARGO_BIN_EXE_trafficscope"))
        .args(["convert", input.to_str().unwrap(), out.to_str().unwrap()])
        .output_bounded()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("'truck' read as car") && err.contains("'Bus' read as car"),
        "{err}"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_trafficscope"))
        .args([
            "convert",
            input.to_str().unwrap(),
            out.to_str().unwrap(),
            "--label-map",
            "truck=boat",
        ])
        .output_bounded()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("boat"), "{err}");
}
