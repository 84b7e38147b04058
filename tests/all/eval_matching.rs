//! Matching and the A–L table on hand-made frames: ties, continuation, ignore boxes, id
//! switches, empty frames, thresholds, and a hand-computed A–L example.

use trafficscope::class::Class;
use trafficscope::eval::{evaluate, Continuity, EvalOptions, Report};
use trafficscope::geometry::BBox;
use trafficscope::ground_truth::{
    Detection, FrameRange, GroundTruth, GtBox, GtObject, Label, Predictions,
};

fn b(x: f64, y: f64, w: f64, h: f64) -> BBox {
    BBox::new(x, y, w, h)
}

/// Ground truth from (id, label, [(frame, box)]).
type Objects<'a> = [(u32, Label, &'a [(usize, BBox)])];

fn gt(objects: &Objects) -> GroundTruth {
    let mut g = GroundTruth::default();
    for (id, label, boxes) in objects {
        let mut o = GtObject::new(*id, *label);
        o.boxes = boxes
            .iter()
            .map(|&(f, bb)| GtBox::keyframe(f, bb))
            .collect();
        g.objects.push(o);
    }
    g.normalize().unwrap();
    g
}

fn pred(dets: &[(usize, u32, Option<Class>, BBox)]) -> Predictions {
    Predictions {
        detections: dets
            .iter()
            .map(|&(frame, id, class, bbox)| Detection {
                frame,
                id,
                bbox,
                class,
                conf: 1.0,
            })
            .collect(),
        clip: None,
    }
}

fn run(g: &GroundTruth, p: &Predictions, first: usize, last: usize) -> Report {
    run_with(g, p, first, last, 0.5, Continuity::PreviousFrame)
}

fn run_with(
    g: &GroundTruth,
    p: &Predictions,
    first: usize,
    last: usize,
    iou: f64,
    continuity: Continuity,
) -> Report {
    let opts = EvalOptions {
        iou_threshold: iou,
        continuity,
        window: Some(FrameRange::new(first, last).unwrap()),
    };
    evaluate(g, p, &opts).unwrap()
}

const CAR: Option<Class> = Some(Class::Car);

#[test]
fn two_equal_predictions_for_one_object_give_one_tp_and_one_fp() {
    let g = gt(&[(1, Label::Car, &[(1, b(0.0, 0.0, 10.0, 10.0))])]);
    let p = pred(&[
        (1, 5, CAR, b(1.0, 0.0, 10.0, 10.0)),
        (1, 6, CAR, b(1.0, 0.0, 10.0, 10.0)),
    ]);
    let r = run(&g, &p, 1, 1);
    assert_eq!((r.clear.tp, r.clear.fp, r.clear.fn_), (1, 1, 0));
    assert!((r.clear.motp - 90.0 / 110.0).abs() < 1e-12);
}

#[test]
fn continuing_last_frames_match_beats_a_better_iou() {
    // Frame 1: only prediction 7 overlaps. Frame 2: prediction 8 fits better (IoU 1) but 7
    // still passes (IoU 0.6): TrackEval keeps 7, so no switch and 8 is a false positive.
    let o = b(0.0, 0.0, 10.0, 10.0);
    let g = gt(&[(1, Label::Car, &[(1, o), (2, o)])]);
    let p = pred(&[
        (1, 7, CAR, o),
        (2, 7, CAR, b(0.0, 0.0, 10.0, 6.0)),
        (2, 8, CAR, o),
    ]);
    let r = run(&g, &p, 1, 2);
    assert_eq!(r.clear.idsw, 0);
    assert_eq!((r.clear.tp, r.clear.fp), (2, 1));
    assert!((r.clear.motp - 0.8).abs() < 1e-12);
    // On an exact tie too: equal IoU for 7 and 8 in frame 2, the match continues with 7.
    let p = pred(&[
        (1, 7, CAR, o),
        (2, 8, CAR, b(1.0, 0.0, 10.0, 10.0)),
        (2, 7, CAR, b(-1.0, 0.0, 10.0, 10.0)),
    ]);
    let r = run(&g, &p, 1, 2);
    assert_eq!(r.clear.idsw, 0);
}

#[test]
fn the_assignment_is_optimal_not_greedy() {
    // Greedy would give prediction 1 to object 1 (IoU 0.82) and leave object 2 unmatched.
    let g = gt(&[
        (1, Label::Car, &[(1, b(0.0, 0.0, 10.0, 10.0))]),
        (2, Label::Car, &[(1, b(3.0, 0.0, 10.0, 10.0))]),
    ]);
    let p = pred(&[
        (1, 1, CAR, b(1.0, 0.0, 10.0, 10.0)),
        (1, 2, CAR, b(-2.0, 0.0, 10.0, 10.0)),
    ]);
    let r = run(&g, &p, 1, 1);
    assert_eq!(r.clear.tp, 2, "{:?}", r.clear);
    assert_eq!(r.clear.fn_, 0);
}

#[test]
fn predictions_on_ignore_boxes_are_neither_true_nor_false_positives() {
    let car = b(0.0, 0.0, 10.0, 10.0);
    let zone = b(100.0, 100.0, 20.0, 20.0);
    let mut g = gt(&[
        (1, Label::Car, &[(1, car)]),
        (2, Label::Ignore, &[(1, zone)]),
    ]);
    // A third object whose box is marked consider = 0 (MOT) in this frame.
    let mut o = GtObject::new(3, Label::Pedestrian);
    o.boxes.push(GtBox {
        consider: false,
        ..GtBox::keyframe(1, b(200.0, 0.0, 10.0, 30.0))
    });
    g.objects.push(o);
    let p = pred(&[
        (1, 1, CAR, car),
        (1, 2, CAR, b(101.0, 100.0, 20.0, 20.0)),
        (1, 3, Some(Class::Pedestrian), b(200.0, 1.0, 10.0, 30.0)),
        (1, 4, CAR, b(300.0, 0.0, 10.0, 10.0)),
    ]);
    let r = run(&g, &p, 1, 1);
    assert_eq!(
        (r.clear.tp, r.clear.fp, r.clear.fn_),
        (1, 1, 0),
        "only prediction 4 is a false positive"
    );
    assert_eq!(r.clear.gt, 1, "ignore boxes are not ground-truth objects");
    let row = r.per_frame[0].columns;
    assert_eq!((row.j, row.k, row.a, row.b, row.h), (2, 1, 1, 1, 0));
    // A prediction half on the ignore box (IoU < 0.5) is a false positive.
    let p = pred(&[(1, 2, CAR, b(110.0, 100.0, 20.0, 20.0))]);
    let r = run(&g, &p, 1, 1);
    assert_eq!(r.clear.fp, 1);
}

#[test]
fn a_switch_of_ids_is_counted_and_fragments_too() {
    let o = b(0.0, 0.0, 10.0, 10.0);
    let g = gt(&[(1, Label::Car, &[(1, o), (2, o), (3, o), (4, o), (5, o)])]);
    // 7, 7, 8 (switch), missed, 7 (switch back, and a fragment).
    let p = pred(&[
        (1, 7, CAR, o),
        (2, 7, CAR, o),
        (3, 8, CAR, o),
        (5, 7, CAR, o),
    ]);
    let r = run(&g, &p, 1, 5);
    assert_eq!(r.clear.idsw, 2);
    assert_eq!(r.clear.frag, 1);
    assert_eq!((r.clear.tp, r.clear.fn_), (4, 1));
    assert!((r.clear.mota - (1.0 - 3.0 / 5.0)).abs() < 1e-12);
    assert!((r.clear.moda - 0.8).abs() < 1e-12);
    assert_eq!(
        (r.clear.mt, r.clear.pt, r.clear.ml),
        (1, 0, 0),
        "4 of 5 frames = 80 % is mostly tracked"
    );
    // Identity: 7 covers 3 frames, 8 one: IDTP 3, IDFP 1, IDFN 2.
    assert_eq!((r.clear.idtp, r.clear.idfp, r.clear.idfn), (3, 1, 2));
    assert!((r.clear.idf1 - 6.0 / 9.0).abs() < 1e-12);
}

#[test]
fn continuity_modes_differ_after_a_miss() {
    // Frame 1: 7 matches. Frame 2: nothing. Frame 3: 7 (IoU 0.6) and 8 (IoU 1).
    let o = b(0.0, 0.0, 10.0, 10.0);
    let g = gt(&[(1, Label::Car, &[(1, o), (2, o), (3, o)])]);
    let p = pred(&[
        (1, 7, CAR, o),
        (3, 7, CAR, b(0.0, 0.0, 10.0, 6.0)),
        (3, 8, CAR, o),
    ]);
    // TrackEval: only the previous frame's match is preferred, so 8 wins: a switch.
    assert_eq!(
        run_with(&g, &p, 1, 3, 0.5, Continuity::PreviousFrame)
            .clear
            .idsw,
        1
    );
    // py-motmetrics: the last match (frame 1) is continued.
    assert_eq!(
        run_with(&g, &p, 1, 3, 0.5, Continuity::LastMatch)
            .clear
            .idsw,
        0
    );
}

#[test]
fn empty_frames_count_in_the_window_and_mean() {
    let o = b(0.0, 0.0, 10.0, 10.0);
    let g = gt(&[(1, Label::Car, &[(2, o)])]);
    let p = pred(&[(4, 9, CAR, o)]);
    let r = run(&g, &p, 1, 5);
    assert_eq!(r.window.frames, 5);
    assert_eq!(r.per_frame.len(), 5);
    assert_eq!(
        r.per_frame[0].columns,
        Default::default(),
        "frame 1 is empty"
    );
    assert_eq!(
        (r.per_frame[1].columns.fn_, r.per_frame[3].columns.fp),
        (1, 1)
    );
    assert_eq!((r.total.k, r.total.j, r.total.b), (1, 1, 1));
    assert!((r.mean.k - 0.2).abs() < 1e-12);
    assert!((r.clear.mota - (1.0 - 2.0)).abs() < 1e-12);
    // A window with nothing at all: ratios are undefined, counts zero, no panic.
    let r = run(&g, &p, 10, 12);
    assert_eq!((r.clear.tp, r.clear.gt), (0, 0));
    assert!(r.clear.mota.is_nan() && r.clear.motp.is_nan());
    let json = trafficscope::eval::report::render(&r, trafficscope::eval::ReportFormat::Json);
    assert!(json.contains("\"mota\": null"), "{json}");
}

#[test]
fn the_iou_threshold_is_configurable() {
    let g = gt(&[(1, Label::Car, &[(1, b(0.0, 0.0, 10.0, 10.0))])]);
    // 10x10 shifted by 4: IoU 60/140 = 0.4286.
    let p = pred(&[(1, 1, CAR, b(4.0, 0.0, 10.0, 10.0))]);
    assert_eq!(
        run_with(&g, &p, 1, 1, 0.5, Continuity::PreviousFrame)
            .clear
            .tp,
        0
    );
    assert_eq!(
        run_with(&g, &p, 1, 1, 0.4, Continuity::PreviousFrame)
            .clear
            .tp,
        1
    );
    // Exactly at the threshold counts: shifted by 10/3 → IoU exactly 0.5 up to rounding.
    let p = pred(&[(1, 1, CAR, b(10.0 / 3.0, 0.0, 10.0, 10.0))]);
    assert_eq!(run(&g, &p, 1, 1).clear.tp, 1);
}

#[test]
fn a_to_l_on_a_hand_computed_frame() {
    // Ground truth: cars 1, 2; bike 3; pedestrian 4.
    // Predictions: car on car 1 (A), car on the bike (B), pedestrian on the pedestrian (G),
    // bike on nothing (E), car on nothing (B), pedestrian on car 2 (H). Every object is
    // matched (car 2 by the pedestrian prediction), so there is no FN.
    let s = |x: f64| b(x, 0.0, 10.0, 10.0);
    let g = gt(&[
        (1, Label::Car, &[(1, s(0.0))]),
        (2, Label::Car, &[(1, s(100.0))]),
        (3, Label::Bike, &[(1, s(200.0))]),
        (4, Label::Pedestrian, &[(1, s(300.0))]),
    ]);
    let ped = Some(Class::Pedestrian);
    let p = pred(&[
        (1, 1, CAR, s(1.0)),
        (1, 2, CAR, s(201.0)),
        (1, 3, ped, s(301.0)),
        (1, 4, Some(Class::Bike), s(500.0)),
        (1, 5, CAR, s(600.0)),
        (1, 6, ped, s(101.0)),
    ]);
    let r = run(&g, &p, 1, 1);
    let c = r.per_frame[0].columns;
    assert_eq!([c.a, c.b, c.c], [1, 2, 2], "cars: A B C");
    assert_eq!([c.d, c.e, c.f], [0, 1, 1], "bikes: D E F");
    assert_eq!([c.g, c.h, c.i], [1, 1, 1], "pedestrians: G H I");
    assert_eq!([c.j, c.k, c.l], [6, 4, 2], "J K L");
    assert_eq!([c.tp, c.fp, c.fn_], [4, 2, 0]);
    // Per class: cars — predictions 1, 2, 5 against cars 1, 2: one TP, two FP, one FN.
    let car = &r.per_class["car"];
    assert_eq!((car.tp, car.fp, car.fn_), (1, 2, 1));
    let bike = &r.per_class["bike"];
    assert_eq!((bike.tp, bike.fp, bike.fn_), (0, 1, 1));
    // The Markdown table has the frame row, the total and the mean.
    let md = trafficscope::eval::report::render(&r, trafficscope::eval::ReportFormat::Markdown);
    assert!(
        md.contains("| 1 | 1 | 2 | 2 | 0 | 1 | 1 | 1 | 1 | 1 | 6 | 4 | 2 | 4 | 2 | 0 |"),
        "{md}"
    );
    assert!(md.contains("| **Mean** | 1.00 | 2.00 |"), "{md}");
}

#[test]
fn json_export_has_the_keys_scripts_read() {
    let o = b(0.0, 0.0, 10.0, 10.0);
    let g = gt(&[(1, Label::Car, &[(1, o), (2, o)])]);
    let p = pred(&[(1, 7, CAR, o)]);
    let r = run(&g, &p, 1, 2);
    let v: serde_json::Value = serde_json::from_str(&trafficscope::eval::report::render(
        &r,
        trafficscope::eval::ReportFormat::Json,
    ))
    .unwrap();
    assert_eq!(v["window"]["first"], 1);
    assert_eq!(v["window"]["last"], 2);
    assert_eq!(v["window"]["frames"], 2);
    let f0 = &v["per_frame"][0];
    for k in [
        "frame", "A", "B", "C", "D", "E", "F", "G", "H", "I", "J", "K", "L", "tp", "fp", "fn",
    ] {
        assert!(f0.get(k).is_some(), "per_frame lacks {k}");
    }
    for k in ["A", "B", "C", "D", "E", "F", "G", "H", "I", "J", "K", "L"] {
        assert!(
            v["total"].get(k).is_some() && v["mean"].get(k).is_some(),
            "total/mean lack {k}"
        );
    }
    for k in ["mota", "motp", "idf1", "idsw", "tp", "fp", "fn"] {
        assert!(v["clear"].get(k).is_some(), "clear lacks {k}");
    }
    assert_eq!(v["clear"]["fn"], 1);
    assert_eq!(v["mean"]["C"], 1.0);
    assert_eq!(v["per_frame"][1]["fn"], 1);
}

#[test]
fn frame_issues_name_the_boxes_behind_fp_fn_wrong_class_and_id_switches() {
    use trafficscope::eval::frame_issues;
    // Object 1 (car) is tracked by 10 then by 11 in frame 3 (an id switch); object 2
    // (pedestrian) is detected as a car in frame 1 (wrong class) and missed in frame 2; a
    // detection far away in frame 2 is a false positive.
    let g = gt(&[
        (
            1,
            Label::Car,
            &[
                (1, b(0.0, 0.0, 10.0, 10.0)),
                (2, b(1.0, 0.0, 10.0, 10.0)),
                (3, b(2.0, 0.0, 10.0, 10.0)),
            ],
        ),
        (
            2,
            Label::Pedestrian,
            &[(1, b(50.0, 0.0, 5.0, 15.0)), (2, b(51.0, 0.0, 5.0, 15.0))],
        ),
    ]);
    let p = pred(&[
        (1, 10, Some(Class::Car), b(0.0, 0.0, 10.0, 10.0)),
        (1, 20, Some(Class::Car), b(50.0, 0.0, 5.0, 15.0)),
        (2, 10, Some(Class::Car), b(1.0, 0.0, 10.0, 10.0)),
        (2, 30, Some(Class::Bike), b(200.0, 0.0, 5.0, 5.0)),
        (3, 11, Some(Class::Car), b(2.0, 0.0, 10.0, 10.0)),
    ]);
    let opts = EvalOptions {
        window: Some(FrameRange::new(1, 3).unwrap()),
        ..Default::default()
    };
    let issues = frame_issues(&g, &p, &opts).unwrap();
    assert_eq!(issues.len(), 3);
    assert_eq!(
        issues[0].wrong_class,
        vec![(2, 20, b(50.0, 0.0, 5.0, 15.0))]
    );
    assert!(issues[0].false_positives.is_empty() && issues[0].misses.is_empty());
    assert_eq!(
        issues[1].false_positives,
        vec![(30, b(200.0, 0.0, 5.0, 5.0))]
    );
    assert_eq!(issues[1].misses, vec![(2, b(51.0, 0.0, 5.0, 15.0))]);
    assert!(issues[1].id_switches.is_empty());
    assert_eq!(
        issues[2].id_switches,
        vec![(1, 11, b(2.0, 0.0, 10.0, 10.0))]
    );
    // The same counts as the report.
    let r = evaluate(&g, &p, &opts).unwrap();
    let fp: usize = issues.iter().map(|i| i.false_positives.len()).sum();
    let fn_: usize = issues.iter().map(|i| i.misses.len()).sum();
    let sw: usize = issues.iter().map(|i| i.id_switches.len()).sum();
    assert_eq!(
        (fp as u64, fn_ as u64, sw as u64),
        (r.clear.fp, r.clear.fn_, r.clear.idsw)
    );
}

#[test]
fn the_tables_say_na_for_the_hota_of_a_class_with_no_object_and_no_detection() {
    let boxes = [(1, b(0.0, 0.0, 10.0, 10.0)), (2, b(1.0, 0.0, 10.0, 10.0))];
    let g = gt(&[(1, Label::Car, &boxes)]);
    let p = pred(&[
        (1, 7, Some(Class::Car), b(0.0, 0.0, 10.0, 10.0)),
        (2, 7, Some(Class::Car), b(1.0, 0.0, 10.0, 10.0)),
    ]);
    let r = run(&g, &p, 1, 2);
    // The JSON keeps TrackEval's values for the empty classes.
    assert_eq!(r.per_class_hota["bike"].hota, 0.0);
    let md = trafficscope::eval::report::render(&r, trafficscope::eval::ReportFormat::Markdown);
    let row = |name: &str| {
        md.lines()
            .find(|l| l.starts_with(&format!("| {name} |")))
            .unwrap_or_else(|| panic!("no {name} row: {md}"))
            .to_string()
    };
    // overall, car, bike, pedestrian
    assert_eq!(row("HOTA"), "| HOTA | 1.0000 | 1.0000 | n/a | n/a |");
    assert_eq!(row("LocA"), "| LocA | 1.0000 | 1.0000 | n/a | n/a |");
    let csv = trafficscope::eval::report::render(&r, trafficscope::eval::ReportFormat::Csv);
    let hota = csv.lines().find(|l| l.starts_with("HOTA,")).unwrap();
    assert!(
        hota.ends_with(",n/a,n/a") && !hota.contains(",0,"),
        "{hota}"
    );
}
