//! Label mode's object list and keyframe navigation: every ground-truth object listed with its
//! class, span, keyframes and draft state; selected, re-classed, re-id'd, accepted and deleted
//! from the list; Ctrl+Left/Right and Ctrl+Home/End go to its keyframes and its ends.

use super::support::{analysed, app_harness, bundled, clip, editor};
use crate::app::labels::LabelCmd;
use crate::app::*;
use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use trafficscope::geometry::BBox;
use trafficscope::ground_truth::Label;

fn frame(h: &Harness<'static, TrafficscopeApp>) -> usize {
    clip(h).time.frame_idx + 1
}

#[test]
fn the_object_list_selects_edits_and_navigates_keyframes() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app_harness(
        (1200.0, 1000.0),
        StartOptions {
            source: Some(bundled()),
            label_file: Some(dir.path().join("labels.json")),
            label_mode: true,
            frame_no: Some(100),
            ..Default::default()
        },
    );
    analysed(&mut h);
    h.run_steps(2);
    // The clip's ground truth (10 objects from frame 470 on) is listed.
    assert_eq!(editor(&h).objects().count(), 10);
    assert!(h
        .query_by_label_contains("Ground-truth objects (10, 0 drafts)")
        .is_some());
    // An object with keyframes at 100, 110 and 120 (drawn, then placed, then interpolated).
    let b = |x: f64| BBox::new(x, 120.0, 30.0, 20.0);
    h.state_mut().command(Command::Label(LabelCmd::Draw {
        frame: 100,
        bbox: b(10.0),
    }));
    h.run_steps(2);
    let id = h
        .state()
        .labelling
        .selected
        .expect("the new object is selected");
    for (f, x) in [(110, 40.0), (120, 70.0)] {
        h.state_mut().command(Command::Label(LabelCmd::SetBox {
            id,
            frame: f,
            bbox: b(x),
            coalesce: None,
        }));
    }
    h.state_mut()
        .command(Command::Label(LabelCmd::Interpolate { all: false }));
    h.run_steps(3);
    let row = format!("#{id} car  100–120");
    assert!(h.query_by_label(&row).is_some(), "listed: {row}");
    // Keyframe navigation from frame 100.
    for (m, k, expect) in [
        (Modifiers::COMMAND, Key::ArrowRight, 110),
        (Modifiers::COMMAND, Key::ArrowRight, 120),
        (Modifiers::COMMAND, Key::ArrowRight, 120),
        (Modifiers::COMMAND, Key::ArrowLeft, 110),
        (Modifiers::COMMAND, Key::Home, 100),
        (Modifiers::COMMAND, Key::End, 120),
    ] {
        h.key_press_modifiers(m, k);
        h.run_steps(2);
        assert_eq!(frame(&h), expect, "{k:?}");
    }
    // The buttons do the same.
    h.get_by_label("Previous keyframe (Ctrl+Left)").click();
    h.run_steps(2);
    assert_eq!(frame(&h), 110);

    // Selecting another object from the list shows its first frame (it has no box here).
    h.get_by_label_contains("#3 car  480–700").click();
    h.run_steps(2);
    assert_eq!(h.state().labelling.selected, Some(3));
    assert_eq!(frame(&h), 480);
    // Five frames before its first box (within Propagate N, 10): the click selects it and
    // stays, to draw its box here (Shift+drag), and says where its nearest box is.
    h.state_mut().command(Command::GoTo(475));
    h.state_mut()
        .command(Command::Label(LabelCmd::Select(None)));
    h.run_steps(2);
    h.get_by_label_contains("#3 car  480–700").click();
    h.run_steps(2);
    assert_eq!(h.state().labelling.selected, Some(3));
    assert_eq!(frame(&h), 475);
    let said = h.state().labelling.message.clone().unwrap_or_default();
    assert!(said.contains("nearest is in frame 480"), "{said}");
    // Its class (a key) and its id (the panel) change.
    h.key_press(Key::Num2);
    h.run_steps(2);
    assert_eq!(editor(&h).object(3).unwrap().label, Label::Bike);
    h.state_mut().labelling.id_text = "55".into();
    h.get_by_label("Change id").click();
    h.run_steps(2);
    assert!(editor(&h).object(3).is_none());
    assert_eq!(editor(&h).object(55).unwrap().label, Label::Bike);
    assert!(h.query_by_label_contains("#55 bike  480–700").is_some());

    // Drafts from the pipeline's tracks of frame 100: accepted and deleted from their rows.
    h.state_mut().command(Command::GoTo(100));
    h.state_mut()
        .command(Command::Label(LabelCmd::PromoteTracks {
            frames: crate::app::labels::Promote::Here,
        }));
    h.run_steps(3);
    let drafts: Vec<u32> = editor(&h)
        .objects()
        .filter(|o| o.draft)
        .map(|o| o.id)
        .collect();
    assert!(!drafts.is_empty(), "tracks in frame 100");
    let d = drafts[0];
    assert!(h.query_by_label_contains(&format!("#{d} ")).is_some());
    h.get_by_label(&format!("Accept #{d}")).click();
    h.run_steps(2);
    assert!(!editor(&h).object(d).unwrap().draft);
    assert!(h.query_by_label(&format!("Accept #{d}")).is_none());
    h.get_by_label(&format!("Delete #{d}")).click();
    h.run_steps(2);
    assert!(editor(&h).object(d).is_none());
    assert!(h.query_by_label(&format!("Delete #{d}")).is_none());
    // One step each: undo brings the object back.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert!(editor(&h).object(d).is_some());
}
