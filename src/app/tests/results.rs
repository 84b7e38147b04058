//! Reviewing another tracker's results (File → Open results…): a MOT results file in the
//! benchmark layout (columns 8–10 −1, classes in classes.csv) opened over the bundled clip, drawn
//! and scored live in the evaluation window instead of the pipeline's results, with the error
//! navigation on it; closing it scores the pipeline again.

use super::support::{analysed, bundled, clip};
use crate::app::eval_panel::IssueKind;
use crate::app::*;
use egui::Key;
use egui_kittest::kittest::Queryable;
use std::fmt::Write as _;

#[test]
fn a_foreign_results_file_is_shown_and_scored() {
    let mut h = egui_kittest::Harness::builder()
        .with_size(egui::Vec2::new(1100.0, 720.0))
        .wgpu()
        .build_eframe(|cc| {
            TrafficscopeApp::new(
                cc,
                StartOptions {
                    source: Some(bundled()),
                    params: Some(trafficscope::Params::paper()),
                    fresh_settings: true,
                    ..Default::default()
                },
            )
        });
    analysed(&mut h);
    let gt = clip(&h)
        .ground_truth
        .clone()
        .expect("ground_truth/highway.json loads");
    h.key_press(Key::E);
    h.run_steps(3);
    let ours = super::support::report(h.state_mut())
        .cloned()
        .unwrap()
        .unwrap();
    // "Another tracker": the ground truth's boxes, one object taking a new id half-way (an ID
    // switch), written as a benchmark would read it, with its classes beside it.
    let longest = gt
        .objects
        .iter()
        .filter(|o| o.label.class().is_some())
        .max_by_key(|o| o.boxes.len())
        .unwrap();
    let switch_at = longest.boxes[longest.boxes.len() / 2].frame;
    let (mut tracks, mut classes) = (String::new(), String::from("id,class,first,last\n"));
    let mut rows = Vec::new();
    for o in gt.objects.iter().filter(|o| o.label.class().is_some()) {
        for b in &o.boxes {
            let id = if o.id == longest.id && b.frame >= switch_at {
                999
            } else {
                o.id
            };
            rows.push((b.frame, id, b.bbox));
        }
        let (first, last) = (o.boxes[0].frame, o.boxes[o.boxes.len() - 1].frame);
        let name = o.label.name();
        if o.id == longest.id {
            let _ = writeln!(classes, "{},{name},{first},{}", o.id, switch_at - 1);
            let _ = writeln!(classes, "999,{name},{switch_at},{last}");
        } else {
            let _ = writeln!(classes, "{},{name},{first},{last}", o.id);
        }
    }
    rows.sort_by_key(|r| (r.0, r.1));
    for (f, id, b) in rows {
        let _ = writeln!(
            tracks,
            "{f},{id},{},{},{},{},1,-1,-1,-1",
            b.x, b.y, b.w, b.h
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tracks.txt");
    std::fs::write(&path, tracks).unwrap();
    std::fs::write(dir.path().join("classes.csv"), classes).unwrap();
    h.state_mut().command(Command::OpenResults(path.clone()));
    h.run_steps(3);
    assert!(
        h.state().error_text().is_none(),
        "{:?}",
        h.state().error_text()
    );
    assert!(clip(&h).foreign.is_some());
    h.get_by_label_contains("Scoring the results");
    let theirs = super::support::report(h.state_mut())
        .cloned()
        .unwrap()
        .unwrap();
    // What `trafficscope eval --gt highway.json --pred tracks.txt` gives.
    let opts = trafficscope::ground_truth::ReadOptions::default();
    let pred = trafficscope::ground_truth::read_predictions(&path, &opts).unwrap();
    assert!(
        pred.detections.iter().all(|d| d.class.is_some()),
        "classes from classes.csv"
    );
    let cli = trafficscope::eval::evaluate(&gt, &pred, &trafficscope::eval::EvalOptions::default())
        .unwrap();
    assert_eq!(cli.total, theirs.total);
    assert_eq!(cli.clear, theirs.clear);
    assert_eq!(cli.hota, theirs.hota);
    assert_eq!(
        (theirs.clear.idsw, theirs.clear.fp, theirs.clear.fn_),
        (1, 0, 0),
        "{:?}",
        theirs.clear
    );
    assert!(
        theirs.clear.mota > 0.99 && theirs.hota.hota > 0.5 && theirs.hota.hota < 1.0,
        "{:?} {:?}",
        theirs.clear,
        theirs.hota
    );
    assert_ne!(theirs.clear, ours.clear);
    h.get_by_label_contains(&format!("MOTA {:.3}", theirs.clear.mota));
    h.get_by_label_contains(&format!("HOTA {:.3}", theirs.hota.hota));
    // The detection scores beside them, the CLI's.
    assert_eq!(cli.detection, theirs.detection);
    h.get_by_label_contains(&format!(
        "Detection at IoU 0.5: precision {:.3}  recall {:.3}  F1 {:.3}",
        theirs.detection.precision, theirs.detection.recall, theirs.detection.f1
    ));
    // The error navigation works on them: the one ID switch is a jump away.
    h.state_mut().command(Command::Time(
        trafficscope::viewer::playback::TimeCommand::Seek(0),
    ));
    h.step();
    h.state_mut()
        .command(Command::JumpToIssue(IssueKind::IdSwitch, true));
    h.step();
    assert_eq!(clip(&h).time.frame_no(), switch_at);
    // Drawn over the frame: a render of this frame differs from one without the results.
    h.run_steps(3);
    let with = h.render().expect("a render");
    if let Some(p) = std::env::var_os("TRAFFICSCOPE_SHOT") {
        with.save(p).unwrap();
    }
    h.state_mut().command(Command::CloseResults);
    h.run_steps(3);
    let without = h.render().expect("a render");
    assert_ne!(
        with.as_raw(),
        without.as_raw(),
        "the results' boxes are drawn"
    );
    let back = super::support::report(h.state_mut())
        .cloned()
        .unwrap()
        .unwrap();
    assert_eq!(
        back.clear, ours.clear,
        "closed: the pipeline is scored again"
    );
    // A file that does not parse is a message, not a panic.
    std::fs::write(
        &path,
        "1,1,10,10,20,20,1,-1,-1,-1\n2,1,ten,10,20,20,1,-1,-1,-1\n",
    )
    .unwrap();
    h.state_mut().command(Command::OpenResults(path.clone()));
    h.run_steps(2);
    let e = h.state().error_text().unwrap_or_default();
    assert!(e.contains("tracks.txt:2"), "{e}");
    assert!(clip(&h).foreign.is_none());
}

#[test]
fn a_results_object_that_follows_two_people_is_shown_mixed_and_its_change_is_a_click_away() {
    let mut h = egui_kittest::Harness::builder()
        .with_size(egui::Vec2::new(1100.0, 720.0))
        .wgpu()
        .build_eframe(|cc| {
            TrafficscopeApp::new(
                cc,
                StartOptions {
                    source: Some(bundled()),
                    params: Some(trafficscope::Params::paper()),
                    fresh_settings: true,
                    ..Default::default()
                },
            )
        });
    analysed(&mut h);
    let gt = clip(&h).ground_truth.clone().expect("highway.json loads");
    // The two longest objects; id 777 follows the first until its middle frame, then the
    // second from its middle frame on (each at least 10 frames).
    let mut objects: Vec<_> = gt
        .objects
        .iter()
        .filter(|o| o.label.class().is_some())
        .collect();
    objects.sort_by_key(|o| std::cmp::Reverse(o.boxes.len()));
    let (a, b) = (objects[0], objects[1]);
    let (a_mid, b_mid) = (
        a.boxes[a.boxes.len() / 2].frame,
        b.boxes[b.boxes.len() / 2].frame,
    );
    let mut rows = Vec::new();
    for bx in a.boxes.iter().filter(|x| x.frame < a_mid) {
        rows.push((bx.frame, 777u32, bx.bbox));
    }
    for bx in b.boxes.iter().filter(|x| x.frame >= b_mid.max(a_mid)) {
        rows.push((bx.frame, 777u32, bx.bbox));
    }
    rows.sort_by_key(|r| r.0);
    let change = rows.iter().find(|r| r.0 >= b_mid.max(a_mid)).unwrap().0;
    let mut tracks = String::new();
    for (f, id, bx) in &rows {
        let _ = writeln!(
            tracks,
            "{f},{id},{},{},{},{},1,-1,-1,-1",
            bx.x, bx.y, bx.w, bx.h
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tracks.txt");
    std::fs::write(&path, tracks).unwrap();
    std::fs::write(
        dir.path().join("classes.csv"),
        format!(
            "id,class,first,last\n777,car,{},{}\n",
            rows[0].0,
            rows[rows.len() - 1].0
        ),
    )
    .unwrap();
    h.key_press(Key::E);
    h.run_steps(3);
    h.state_mut().command(Command::OpenResults(path));
    h.run_steps(3);
    assert!(
        h.state().error_text().is_none(),
        "{:?}",
        h.state().error_text()
    );
    let r = super::support::report(h.state_mut())
        .cloned()
        .unwrap()
        .unwrap();
    assert_eq!(
        (r.purity.mixed, r.purity.matched_objects),
        (1, 1),
        "{:?}",
        r.purity
    );
    assert_eq!(r.purity.objects[0].changes, vec![change]);
    h.get_by_label_contains("1 of 1 objects follow two or more people");
    h.get_by_label_contains("#777");
    h.get_by_label(&change.to_string()).click();
    h.run_steps(3);
    assert_eq!(clip(&h).time.frame_no(), change);
    assert_eq!(clip(&h).selected, Some(777));
}
