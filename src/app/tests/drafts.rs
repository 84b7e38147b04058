//! Drafts anywhere: the pipeline's tracks promoted for any window of frames (labelled or not),
//! R extending the selected draft instead of making unlinked objects, and the evaluation
//! window following the labels as they grow until one is chosen.

use super::support::{analysed, app_harness, bundled, clip, shown};
use crate::app::labels::LabelCmd;
use crate::app::*;
use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use trafficscope::geometry::BBox;

fn go_to(h: &mut Harness<'static, TrafficscopeApp>, frame: usize) {
    h.state_mut().command(Command::GoTo(frame));
    h.step();
    shown(h);
    h.step();
}

fn objects(h: &Harness<'static, TrafficscopeApp>) -> Vec<trafficscope::ground_truth::GtObject> {
    clip(h)
        .labels
        .as_ref()
        .map(|l| l.editor.objects().cloned().collect())
        .unwrap_or_default()
}

#[test]
fn tracks_are_promoted_where_nothing_is_labelled_and_r_extends_the_selected_draft() {
    // The clip alone in a folder: nothing labelled anywhere.
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("clip").join("highway.mp4");
    std::fs::create_dir_all(copy.parent().unwrap()).unwrap();
    std::fs::copy(bundled(), &copy).unwrap();
    let mut h = app_harness(
        (1280.0, 800.0),
        StartOptions {
            source: Some(copy),
            label_file: Some(dir.path().join("labels.json")),
            label_mode: true,
            frame_no: Some(101),
            ..Default::default()
        },
    );
    analysed(&mut h);
    shown(&mut h);
    // One box at frame 101, the evaluation open, then boxes up to frame 110: the window follows
    // the labels (101–110), not the first box alone.
    let draw = |h: &mut Harness<'static, TrafficscopeApp>, frame: usize| {
        h.state_mut().command(Command::Label(LabelCmd::Draw {
            frame,
            bbox: BBox::new(5.0, 5.0, 12.0, 12.0),
        }));
        h.step();
    };
    draw(&mut h, 101);
    h.key_press(Key::E);
    h.run_steps(3);
    assert_eq!((h.state().eval.first, h.state().eval.last), (101, 101));
    for f in 102..=110 {
        draw(&mut h, f);
    }
    h.run_steps(3);
    assert_eq!((h.state().eval.first, h.state().eval.last), (101, 110));

    // A window where nothing is labelled (the evaluation scores labelled frames only): Shift+R
    // promotes the tracks of the frames asked for.
    // (what the panel's "Window: frames A through B" fields set)
    h.state_mut().labelling.draft_window = Some((301, 310));
    h.run_steps(2);
    h.get_by_label_contains("Tracks in 301–310");
    go_to(&mut h, 305);
    h.key_press_modifiers(Modifiers::SHIFT, Key::R);
    h.run_steps(3);
    let drafts: Vec<_> = objects(&h).into_iter().filter(|o| o.draft).collect();
    assert!(!drafts.is_empty(), "{:?}", h.state().labelling.message);
    for o in &drafts {
        assert!(
            o.boxes.iter().all(|b| (301..=310).contains(&b.frame)),
            "object {} has boxes outside 301–310",
            o.id
        );
    }

    // A draft whose track goes on after frame 310, selected; R at frame 311 extends it.
    let store = &clip(&h).store;
    let (_, id) = h
        .state()
        .labelling
        .draft_sources
        .iter()
        .map(|(s, i)| (*s, *i))
        .find(|(s, _)| {
            store.records[310]
                .objects
                .iter()
                .any(|o| o.id == *s && o.detected && !o.is_group)
        })
        .expect("a promoted track still tracked at frame 311");
    let before = objects(&h).len();
    go_to(&mut h, 311);
    h.state_mut()
        .command(Command::Label(LabelCmd::Select(Some(id))));
    h.step();
    h.key_press(Key::R);
    h.run_steps(3);
    assert_eq!(objects(&h).len(), before, "R made a new object");
    let o = objects(&h).into_iter().find(|o| o.id == id).unwrap();
    assert!(o.box_at(311).is_some(), "{:?}", h.state().labelling.message);

    // R with nothing selected at frame 312: the tracks promoted before extend their drafts.
    h.state_mut()
        .command(Command::Label(LabelCmd::Select(None)));
    go_to(&mut h, 312);
    h.key_press(Key::R);
    h.run_steps(3);
    let promoted: std::collections::BTreeSet<u32> = h
        .state()
        .labelling
        .draft_sources
        .values()
        .copied()
        .collect();
    let drafts = objects(&h).iter().filter(|o| o.draft).count();
    assert_eq!(drafts, promoted.len(), "one draft per track");

    // Ctrl+R at frame 401 with Propagate 5 frames: drafts for 401–405, nothing else, no window
    // set; one undo step takes them all back.
    h.state_mut()
        .command(Command::Label(LabelCmd::Select(None)));
    h.state_mut().labelling.propagate_n = 5;
    go_to(&mut h, 401);
    h.get_by_label_contains("Tracks in 401–405 (Ctrl+R)");
    let before: Vec<_> = objects(&h);
    h.key_press_modifiers(Modifiers::COMMAND, Key::R);
    h.run_steps(3);
    let after = objects(&h);
    let added: Vec<_> = after
        .iter()
        .flat_map(|o| o.boxes.iter().map(move |b| (o.id, b.frame)))
        .filter(|(id, f)| !before.iter().any(|o| o.id == *id && o.box_at(*f).is_some()))
        .collect();
    assert!(!added.is_empty(), "{:?}", h.state().labelling.message);
    assert!(
        added.iter().all(|(_, f)| (401..=405).contains(f)),
        "boxes outside 401–405: {added:?}"
    );
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert_eq!(objects(&h), before, "one undo takes the promotion back");
}

/// A car boxed by hand in frame 1, then its track promoted over frames 1–100 (Shift+R): the
/// track's boxes extend the labeller's object (as estimates), rather than start a second object
/// for the same car from frame 2 (the real-window trial saw "4 new draft(s), 0 extended").
#[test]
fn a_track_promoted_over_an_object_labelled_by_hand_extends_it() {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("highway.mp4");
    std::fs::copy(bundled(), &copy).unwrap();
    let mut h = app_harness(
        (1280.0, 800.0),
        StartOptions {
            source: Some(copy),
            label_mode: true,
            params: Some(trafficscope::params::Params::recommended()),
            ..Default::default()
        },
    );
    analysed(&mut h);
    shown(&mut h);
    // The box of a track that is detected in frame 1 and goes on, drawn as the labeller would.
    let store = &clip(&h).store;
    let (track, bbox) = store.records[0]
        .objects
        .iter()
        .find(|o| {
            o.detected && !o.is_group && store.records[50].objects.iter().any(|p| p.id == o.id)
        })
        .map(|o| (o.id, o.bbox))
        .expect("a track in frames 1 and 51");
    h.state_mut()
        .command(Command::Label(LabelCmd::Draw { frame: 1, bbox }));
    h.step();
    let hand = objects(&h)[0].id;
    h.state_mut().labelling.draft_window = Some((1, 100));
    h.run_steps(2);
    h.key_press_modifiers(Modifiers::SHIFT, Key::R);
    h.run_steps(3);
    let o = objects(&h)
        .into_iter()
        .find(|o| o.id == hand)
        .expect("the hand-made object");
    assert!(
        o.boxes.len() > 40,
        "track {track} did not extend it: {:?}",
        h.state().labelling.message
    );
    assert!(
        !o.box_at(1).unwrap().estimate,
        "the labeller's box stays theirs"
    );
    assert!(o.box_at(51).is_some_and(|b| b.estimate));
    let msg = h.state().labelling.message.clone().unwrap_or_default();
    assert!(!msg.contains("0 extended"), "{msg}");
}

/// A pedestrian clip with nothing labelled: before anything is drawn, the class of new boxes
/// shown (the panel and the status line) is the one a drag would give — pedestrian, the class
/// the pipeline sees most —, not the car the app starts with (the real window said "new
/// boxes: car" on vtest.avi, then drew a pedestrian).
#[test]
fn on_a_pedestrian_clip_new_boxes_are_shown_as_pedestrians_before_the_first_box() {
    use trafficscope::ground_truth::Label;
    use trafficscope::video::synth::{SceneSpec, SynthObject};
    let walkers = (0..4)
        .map(|i| SynthObject {
            x: 20.0 + 60.0 * i as f64,
            y: 60.0 + 30.0 * (i % 2) as f64,
            w: 16.0,
            h: 40.0,
            vx: if i % 2 == 0 { 1.5 } else { -1.5 },
            vy: 0.0,
            start_frame: 0,
            end_frame: 140,
            color: [30 + 50 * i as u8, 60, 220 - 50 * i as u8],
        })
        .collect();
    let spec = SceneSpec {
        width: 320,
        height: 240,
        frames: 140,
        objects: walkers,
        noise: 3,
        seed: 7,
        jerk: None,
    };
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("frames");
    std::fs::create_dir(&frames).unwrap();
    for k in 0..spec.frames {
        let name = frames.join(format!("in{:06}.png", k + 1));
        assert!(opencv::imgcodecs::imwrite(
            name.to_str().unwrap(),
            &spec.frame(k).as_mat().unwrap(),
            &opencv::core::Vector::new()
        )
        .unwrap());
    }
    let mut h = app_harness(
        (1280.0, 800.0),
        StartOptions {
            source: Some(frames),
            label_file: Some(dir.path().join("labels.json")),
            label_mode: true,
            frame_no: Some(120),
            ..Default::default()
        },
    );
    analysed(&mut h);
    shown(&mut h);
    h.run_steps(2);
    let peds = clip(&h)
        .store
        .objects
        .values()
        .filter(|o| o.class == trafficscope::class::Class::Pedestrian)
        .count();
    assert!(peds >= 2, "the scene's walkers are pedestrians ({peds})");
    assert_eq!(h.state().labelling.new_label, Label::Pedestrian);
    // And a box drawn now is one.
    h.state_mut().command(Command::Label(LabelCmd::Draw {
        frame: 120,
        bbox: BBox::new(5.0, 5.0, 12.0, 30.0),
    }));
    h.step();
    assert!(objects(&h).iter().all(|o| o.label == Label::Pedestrian));
    // The new box is selected, and the panel's id field holds its id (ready to change).
    h.run_steps(2);
    let st = &h.state().labelling;
    let id = st.selected.expect("the new object is selected");
    assert_eq!(st.id_text, id.to_string());
}
