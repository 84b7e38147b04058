//! `convert` between the layouts the tool writes and reads, judged by the formats' own tools:
//! a mixed-class clip's `tracks.txt` (the bundled clip's, classes changed) converted to CVAT,
//! a MOTChallenge sequence folder and COCO, with what Datumaro and TrackEval read in them
//! (`tests/fixtures/convert/`, made by `scripts/interop_fixtures.py`); round trips between
//! every pair of formats; the NGSIM view's COCO file through the project's JSON and back.

use crate::common::run::Bounded;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use trafficscope::geometry::BBox;
use trafficscope::ground_truth::{
    self, mot_seq, ClipInfo, Format, GroundTruth, GtBox, GtObject, Label, ReadOptions,
};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fixtures() -> PathBuf {
    root().join("tests/fixtures/convert")
}

fn clip() -> String {
    root().join("assets/highway.mp4").display().to_string()
}

fn run(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_trafficscope"))
        .env("OPENCV_LOG_LEVEL", "ERROR")
        .args(args)
        .output_bounded()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&read(p)).unwrap()
}

/// One box as a tool reports it: 1-based frame, id, our class name (or `ignore`), the box.
type Rec = (usize, u32, String, [f64; 4]);

/// The boxes of the mixed clip, from its files as `track` wrote them (classes.csv: one row per
/// id), with the class names `convert` writes.
fn mixed_boxes() -> Vec<Rec> {
    let dir = fixtures().join("mixed");
    let mut class = BTreeMap::new();
    for l in read(&dir.join("classes.csv")).lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        let before = class.insert(f[0].parse::<u32>().unwrap(), f[1].to_string());
        assert!(before.is_none(), "one class per id in the fixture: {l}");
    }
    let mut out: Vec<Rec> = read(&dir.join("tracks.txt"))
        .lines()
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            let id = f[1] as u32;
            (
                f[0] as usize,
                id,
                class[&id].clone(),
                [f[2], f[3], f[4], f[5]],
            )
        })
        .collect();
    out.sort_by_key(|a| (a.0, a.1));
    out
}

/// Tool records `[frame, id, label, x, y, w, h, ignore]` mapped to ours (no ignore box here).
fn tool_boxes(
    v: &serde_json::Value,
    frame: impl Fn(&serde_json::Value) -> usize,
    id_offset: u32,
) -> Vec<Rec> {
    let mut out: Vec<Rec> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            assert_eq!(r[7], false, "no ignore box in the mixed clip: {r}");
            let label = match r[2].as_str().unwrap() {
                "person" => "pedestrian",
                "bicycle" => "bike",
                other => other,
            };
            let n = |k: usize| r[k].as_f64().unwrap();
            (
                frame(&r[0]),
                r[1].as_u64().unwrap() as u32 + id_offset,
                label.to_string(),
                [n(3), n(4), n(5), n(6)],
            )
        })
        .collect();
    out.sort_by_key(|a| (a.0, a.1));
    out
}

fn assert_same_boxes(what: &str, got: &[Rec], want: &[Rec]) {
    assert_eq!(got.len(), want.len(), "{what}: box count");
    for (g, w) in got.iter().zip(want) {
        let close = g.3.iter().zip(&w.3).all(|(a, b)| (a - b).abs() < 1e-6);
        assert!(
            g.0 == w.0 && g.1 == w.1 && g.2 == w.2 && close,
            "{what}: {g:?} != {w:?}"
        );
    }
}

#[test]
fn tracks_convert_with_their_classes_csv_to_cvat_as_datumaro_reads_it() {
    let dir = tempfile::tempdir().unwrap();
    let src = fixtures().join("mixed/tracks.txt");
    let xml = dir.path().join("mixed.xml");
    let (ok, err) = run(&[
        "convert",
        src.to_str().unwrap(),
        xml.to_str().unwrap(),
        "--to",
        "cvat",
        "--clip",
        &clip(),
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("classes: from"), "{err}");
    // Byte for byte what Datumaro read, and Datumaro read every box with its track and class.
    assert_eq!(read(&xml), read(&fixtures().join("mixed.xml")));
    let dm = json(&fixtures().join("datumaro.json"));
    let boxes = tool_boxes(&dm["cvat"], |f| f.as_u64().unwrap() as usize + 1, 1);
    let want = mixed_boxes();
    assert_same_boxes("Datumaro's CVAT import", &boxes, &want);
    let classes: std::collections::BTreeSet<&str> = want.iter().map(|r| r.2.as_str()).collect();
    assert_eq!(classes.len(), 3, "the clip has every class: {classes:?}");

    // Without its classes.csv a results file needs --class, and says so.
    let alone = dir.path().join("tracks.txt");
    std::fs::copy(&src, &alone).unwrap();
    let out = dir.path().join("alone.xml");
    let (ok, err) = run(&["convert", alone.to_str().unwrap(), out.to_str().unwrap()]);
    assert!(
        !ok && err.contains("classes.csv") && err.contains("--class"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written on an error");
    let (ok, err) = run(&[
        "convert",
        alone.to_str().unwrap(),
        out.to_str().unwrap(),
        "--class",
        "bike",
    ]);
    assert!(ok, "{err}");
}

#[test]
fn results_are_written_as_track_writes_them_and_trackeval_takes_them() {
    let dir = tempfile::tempdir().unwrap();
    let src = fixtures().join("mixed/tracks.txt");
    let out = dir.path().join("tracks.txt");
    let (ok, err) = run(&[
        "convert",
        src.to_str().unwrap(),
        out.to_str().unwrap(),
        "--to",
        "results",
    ]);
    assert!(ok, "{err}");
    assert_eq!(read(&out), read(&src));
    assert_eq!(
        read(&dir.path().join("classes.csv")),
        read(&fixtures().join("mixed/classes.csv"))
    );
    // Any other name gets NAME.classes.csv; columns 8–10 are −1 whatever the class.
    let json_gt = dir.path().join("gt.json");
    let (ok, err) = run(&[
        "convert",
        src.to_str().unwrap(),
        json_gt.to_str().unwrap(),
        "--clip",
        &clip(),
    ]);
    assert!(ok, "{err}");
    let seq = dir.path().join("seq.txt");
    let (ok, err) = run(&[
        "convert",
        json_gt.to_str().unwrap(),
        seq.to_str().unwrap(),
        "--to",
        "results",
    ]);
    assert!(ok, "{err}");
    assert_eq!(read(&seq), read(&src));
    assert!(read(&seq).lines().all(|l| l.ends_with(",1,-1,-1,-1")));
    assert_eq!(
        read(&dir.path().join("seq.classes.csv")),
        read(&fixtures().join("mixed/classes.csv"))
    );
    // TrackEval scored that same file (cars and bikes too) without refusing it.
    let te = json(&fixtures().join("trackeval.json"));
    let boxes = mixed_boxes();
    assert_eq!(te["results"]["dets"], boxes.len());
    let ids: std::collections::BTreeSet<u32> = boxes.iter().map(|r| r.1).collect();
    assert_eq!(te["results"]["ids"], ids.len());
}

#[test]
fn mot16_to_a_folder_is_a_sequence_trackeval_and_datumaro_read() {
    let dir = tempfile::tempdir().unwrap();
    let src = fixtures().join("mixed/tracks.txt");
    let seq = dir.path().join("HW-MIXED");
    let (ok, err) = run(&[
        "convert",
        src.to_str().unwrap(),
        seq.to_str().unwrap(),
        "--to",
        "mot16",
        "--clip",
        &clip(),
    ]);
    assert!(ok, "{err}");
    for f in ["gt/gt.txt", "seqinfo.ini"] {
        assert_eq!(
            read(&seq.join(f)),
            read(&fixtures().join("HW-MIXED").join(f)),
            "{f}"
        );
    }
    let ini = read(&seq.join("seqinfo.ini"));
    for line in [
        "name=HW-MIXED",
        "seqLength=700",
        "imWidth=320",
        "imHeight=240",
    ] {
        assert!(ini.lines().any(|l| l == line), "{line} in\n{ini}");
    }
    assert!(ini.contains("frameRate="), "{ini}");
    // TrackEval found the sequence's length in seqinfo.ini and every pedestrian box and track.
    let te = json(&fixtures().join("trackeval.json"));
    let p = &te["pedestrians"];
    assert_eq!(p["seq_length"], 700);
    let want = mixed_boxes();
    let peds: Vec<&Rec> = want.iter().filter(|r| r.2 == "pedestrian").collect();
    let ped_ids: std::collections::BTreeSet<u32> = peds.iter().map(|r| r.1).collect();
    assert_eq!(p["gt_dets"], peds.len());
    assert_eq!(p["gt_ids"], ped_ids.len());
    for k in ["hota", "mota", "idf1"] {
        assert!((p[k].as_f64().unwrap() - 1.0).abs() < 1e-12, "{k}: {p}");
    }
    // Datumaro: one item per frame of seqinfo.ini, of its size, and every box of every class.
    let dm = &json(&fixtures().join("datumaro.json"))["mot_seq"];
    assert_eq!(dm["items"], 700);
    assert_eq!(dm["size"], serde_json::json!([[240, 320]]));
    let boxes = tool_boxes(&dm["boxes"], |f| f.as_u64().unwrap() as usize, 0);
    assert_same_boxes("Datumaro's MOT import", &boxes, &want);

    // A .txt path is still one MOT16 file; a folder needs the clip's frame rate and size.
    let file = dir.path().join("gt.txt");
    let (ok, err) = run(&["convert", seq.to_str().unwrap(), file.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert_eq!(read(&file), read(&seq.join("gt/gt.txt")));
    let (ok, err) = run(&[
        "convert",
        file.to_str().unwrap(),
        dir.path().join("S").to_str().unwrap(),
        "--to",
        "mot-seq",
    ]);
    assert!(!ok && err.contains("--clip"), "{err}");
    let (ok, err) = run(&[
        "convert",
        file.to_str().unwrap(),
        dir.path().join("S").to_str().unwrap(),
        "--to",
        "mot-seq",
        "--clip-name",
        "hw.mp4",
        "--clip-frames",
        "700",
        "--clip-size",
        "320x240",
    ]);
    assert!(!ok && err.contains("--frame-rate"), "{err}");
    assert!(
        !dir.path().join("S").exists(),
        "nothing written on an error"
    );
}

#[test]
fn coco_keeps_every_box_track_and_image_name_in_datumaro() {
    let dir = tempfile::tempdir().unwrap();
    let src = fixtures().join("mixed/tracks.txt");
    let coco = dir.path().join("mixed.coco.json");
    let (ok, err) = run(&[
        "convert",
        src.to_str().unwrap(),
        coco.to_str().unwrap(),
        "--to",
        "coco",
        "--clip",
        &clip(),
    ]);
    assert!(ok, "{err}");
    assert_eq!(read(&coco), read(&fixtures().join("mixed.coco.json")));
    let dm = &json(&fixtures().join("datumaro.json"))["coco"];
    let images = dm["images"].as_array().unwrap();
    assert_eq!(images.len(), 700);
    for (k, im) in images.iter().enumerate() {
        assert_eq!(im[0], format!("{:06}", k + 1));
        assert_eq!((im[1].as_u64(), im[2].as_u64()), (Some(320), Some(240)));
    }
    let boxes = tool_boxes(
        &dm["boxes"],
        |f| f.as_str().unwrap().parse::<usize>().unwrap(),
        0,
    );
    assert_same_boxes("Datumaro's COCO import", &boxes, &mixed_boxes());
    // And back: the tracks, by track_id.
    let back = ground_truth::read_ground_truth(&coco, &ReadOptions::default()).unwrap();
    let mixed = ground_truth::read_ground_truth(&src, &ReadOptions::default()).unwrap();
    assert_eq!(canonical(&back), canonical(&mixed));
}

/// Every box: (frame, id, label or ignore, the box to 1e-6 px).
fn canonical(gt: &GroundTruth) -> Vec<(usize, u32, &'static str, [i64; 4])> {
    let q = |v: f64| (v * 1e6).round() as i64;
    let mut out: Vec<_> = gt
        .objects
        .iter()
        .flat_map(|o| {
            o.boxes.iter().map(move |b| {
                let label = if o.is_ignore(b) {
                    "ignore"
                } else {
                    o.label.name()
                };
                let r = b.bbox;
                (b.frame, o.id, label, [q(r.x), q(r.y), q(r.w), q(r.h)])
            })
        })
        .collect();
    out.sort();
    out
}

/// Every class, an ignore object, a box not considered, a gap, an occluded box, fractions.
fn synthetic() -> GroundTruth {
    let mut objects = Vec::new();
    let mut add = |id: u32, label: Label, frames: &[usize]| {
        let mut o = GtObject::new(id, label);
        for &f in frames {
            let x = 10.25 + 3.5 * f as f64 + f64::from(id) * 20.0;
            o.boxes.push(GtBox::keyframe(
                f,
                BBox::new(x, 5.125 * f64::from(id), 12.5, 30.0),
            ));
        }
        objects.push(o);
        objects.len() - 1
    };
    let car = add(1, Label::Car, &[1, 2, 3, 4, 5]);
    let ped = add(2, Label::Pedestrian, &[3, 4, 8, 9, 10]);
    add(3, Label::Bike, &(1..=12).collect::<Vec<_>>());
    add(7, Label::Ignore, &[6, 7]);
    objects[car].boxes[2].occluded = true;
    objects[ped].boxes[3].consider = false;
    let mut gt = GroundTruth {
        clip: Some(ClipInfo {
            file_name: "synth.mp4".into(),
            frame_count: 12,
            width: 200,
            height: 100,
        }),
        objects,
        ..Default::default()
    };
    gt.normalize().unwrap();
    gt
}

const FORMATS: [Format; 6] = [
    Format::Json,
    Format::Mot16,
    Format::MotSeq,
    Format::Cvat,
    Format::Coco,
    Format::Kitti,
];

/// Writes `gt` in `format` under `dir` and reads it back (the clip kept, as `--clip` would).
fn through(gt: &GroundTruth, format: Format, dir: &Path, n: usize) -> GroundTruth {
    let path = dir.join(format!("{n}-{format:?}"));
    match format {
        Format::MotSeq => {
            let info = mot_seq::SeqInfo {
                name: "synth".into(),
                frame_rate: 25.0,
                length: 12,
                width: 200,
                height: 100,
                im_dir: "img1".into(),
                im_ext: ".jpg".into(),
            };
            mot_seq::write(&path, gt, &info).unwrap();
        }
        f => ground_truth::write_ground_truth(&path, gt, f).unwrap(),
    }
    assert_eq!(ground_truth::detect_format(&path).unwrap(), format);
    let mut back = ground_truth::read_ground_truth(&path, &ReadOptions::default())
        .unwrap_or_else(|e| panic!("{format:?}: {e}"));
    if back.clip.is_none() {
        back.clip = gt.clip.clone();
    }
    back
}

#[test]
fn every_pair_of_formats_keeps_every_box_identity_class_ignore_flag_and_frame() {
    let dir = tempfile::tempdir().unwrap();
    let gt = synthetic();
    let want = canonical(&gt);
    let mut n = 0;
    for a in FORMATS {
        for b in FORMATS {
            n += 1;
            let once = through(&gt, a, dir.path(), n);
            assert_eq!(canonical(&once), want, "{a:?}");
            let twice = through(&once, b, dir.path(), n);
            assert_eq!(canonical(&twice), want, "{a:?} → {b:?}");
            let back = through(&twice, a, dir.path(), n);
            assert_eq!(canonical(&back), want, "{a:?} → {b:?} → {a:?}");
        }
    }
    // The formats that keep more than that keep it too.
    for f in [Format::Json, Format::Cvat, Format::Coco, Format::Kitti] {
        let back = through(&gt, f, dir.path(), 0);
        let occluded = |g: &GroundTruth| g.objects[0].boxes[2].occluded;
        assert!(occluded(&back), "{f:?} keeps the occluded flag");
    }
    // Results: the considered boxes of the classes, the classes beside them.
    let path = dir.path().join("tracks.txt");
    ground_truth::write_ground_truth(&path, &gt, Format::MotResults).unwrap();
    let back = ground_truth::read_ground_truth(&path, &ReadOptions::default()).unwrap();
    let considered: Vec<_> = want.iter().filter(|r| r.2 != "ignore").cloned().collect();
    assert_eq!(canonical(&back), considered);
}

#[test]
fn ngsim_coco_goes_to_json_and_back_box_for_box() {
    let Some(data) = crate::common::data::shared_data() else {
        return;
    };
    let seq = data.join("ngsim-us101-seq1");
    let gt_json = seq.join("annotations/GT.json");
    let images = seq.join("images/test");
    let dir = tempfile::tempdir().unwrap();
    let ours = dir.path().join("ngsim.json");
    let (ok, err) = run(&[
        "convert",
        gt_json.to_str().unwrap(),
        ours.to_str().unwrap(),
        "--clip",
        images.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert_eq!(ground_truth::detect_format(&ours).unwrap(), Format::Json);
    let back = dir.path().join("back.coco.json");
    let (ok, err) = run(&[
        "convert",
        ours.to_str().unwrap(),
        back.to_str().unwrap(),
        "--to",
        "coco",
        "--clip",
        images.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let bbox = |a: &serde_json::Value| -> Vec<f64> {
        a["bbox"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    // Per image name, the sorted boxes with their category names.
    let boxes = |v: &serde_json::Value| {
        let names: BTreeMap<u64, String> = v["images"]
            .as_array()
            .unwrap()
            .iter()
            .map(|i| {
                (
                    i["id"].as_u64().unwrap(),
                    i["file_name"].as_str().unwrap().to_string(),
                )
            })
            .collect();
        let cats: BTreeMap<u64, String> = v["categories"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| {
                (
                    c["id"].as_u64().unwrap(),
                    c["name"].as_str().unwrap().to_string(),
                )
            })
            .collect();
        let mut by_image: BTreeMap<String, Vec<(String, String)>> =
            names.values().map(|n| (n.clone(), Vec::new())).collect();
        for a in v["annotations"].as_array().unwrap() {
            let name = &names[&a["image_id"].as_u64().unwrap()];
            let cat = cats[&a["category_id"].as_u64().unwrap()].clone();
            by_image
                .get_mut(name)
                .unwrap()
                .push((format!("{:?}", bbox(a)), cat));
        }
        for b in by_image.values_mut() {
            b.sort();
        }
        by_image
    };
    let source = json(&gt_json);
    let want = boxes(&source);
    let got = boxes(&json(&back));
    assert_eq!(want.len(), 177);
    assert_eq!(want.values().map(Vec::len).sum::<usize>(), 6292);
    assert_eq!(got, want);

    // Datumaro's COCO import of the same conversion (scripts/interop_fixtures.py --data) found
    // GT.json's image names and boxes: its hashes are those of GT.json's own (boxes as their
    // corners, which Datumaro keeps, as 32-bit floats).
    let stem = |n: &str| n.rsplit_once('.').map_or(n, |(s, _)| s).to_string();
    let names: BTreeMap<u64, String> = source["images"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| {
            (
                i["id"].as_u64().unwrap(),
                stem(i["file_name"].as_str().unwrap()),
            )
        })
        .collect();
    let mut items: Vec<&String> = names.values().collect();
    items.sort();
    let mut lines: Vec<String> = source["annotations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| {
            let b = bbox(a);
            let name = &names[&a["image_id"].as_u64().unwrap()];
            // Datumaro holds the corners as 32-bit floats: their bits, in hexadecimal.
            let c = |v: f64| format!("{:08x}", (v as f32).to_bits());
            format!(
                "{name} {} {} {} {} car",
                c(b[0]),
                c(b[1]),
                c(b[0] + b[2]),
                c(b[1] + b[3])
            )
        })
        .collect();
    lines.sort();
    let join = |v: Vec<String>| v.join("\n");
    let dm = &json(&fixtures().join("datumaro.json"))["ngsim"];
    assert_eq!(dm["items"], items.len());
    assert_eq!(dm["boxes"], lines.len());
    let items: Vec<String> = items.into_iter().cloned().collect();
    assert_eq!(dm["names_fnv"], format!("{:016x}", fnv(&join(items))));
    assert_eq!(dm["boxes_fnv"], format!("{:016x}", fnv(&join(lines))));
}

/// FNV-1a, 64 bits.
fn fnv(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    })
}
