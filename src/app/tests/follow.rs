//! F / Shift+F in label mode: the box follows a moving synthetic object (within IoU 0.8 of its
//! true box), lands as a draft's estimates, and stops where the object is not.

use super::support::{analysed, app_harness, clip};
use crate::app::labels::LabelCmd;
use crate::app::*;
use egui::{Key, Modifiers};
use trafficscope::ground_truth::BoxKind;

#[test]
fn propagation_follows_a_moving_object_and_stops_where_it_is_not() {
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("frames");
    std::fs::create_dir(&frames).unwrap();
    let spec = trafficscope::video::synth::three_objects_scene(None);
    for k in 0..spec.frames {
        let img = spec.frame(k);
        let m = img.as_mat().unwrap();
        let name = frames.join(format!("in{:06}.png", k + 1));
        assert!(opencv::imgcodecs::imwrite(
            name.to_str().unwrap(),
            &m,
            &opencv::core::Vector::new()
        )
        .unwrap());
    }
    let mut h = app_harness(
        (1100.0, 720.0),
        StartOptions {
            source: Some(frames),
            label_file: Some(dir.path().join("labels.json")),
            label_mode: true,
            frame_no: Some(61),
            ..Default::default()
        },
    );
    analysed(&mut h);
    // The bike (20×27, moving −1.5, +0.2 px per frame, in the scene from frame 31).
    let bike = spec.objects[1].clone();
    let truth = |f: usize| bike.bbox_at(f - 1).unwrap();
    h.state_mut().command(Command::Label(LabelCmd::Draw {
        frame: 61,
        bbox: truth(61),
    }));
    h.run_steps(2);
    let id = h.state().labelling.selected.unwrap();
    h.key_press(Key::F);
    h.run_steps(2);
    let o = clip(&h)
        .labels
        .as_ref()
        .unwrap()
        .editor
        .object(id)
        .unwrap()
        .clone();
    assert!(o.draft, "followed boxes are drafts to check");
    assert_eq!(o.boxes.len(), 11, "{:?}", h.state().labelling.message);
    for f in 62..=71 {
        let b = o.box_at(f).unwrap();
        assert_eq!(b.kind, BoxKind::Interpolated, "an estimate");
        assert!(
            b.bbox.iou(&truth(f)) >= 0.8,
            "frame {f}: {:?} vs {:?}",
            b.bbox,
            truth(f)
        );
    }
    // Copying the box would be off by the end: the object moved.
    assert!(truth(61).iou(&truth(71)) < 0.6);
    // Back 40 frames: followed to frame 31, then lost (the bike enters at 31).
    h.state_mut().labelling.propagate_n = 40;
    h.key_press_modifiers(Modifiers::SHIFT, Key::F);
    h.run_steps(2);
    let o = clip(&h)
        .labels
        .as_ref()
        .unwrap()
        .editor
        .object(id)
        .unwrap()
        .clone();
    for f in 32..=60 {
        let b = o.box_at(f).unwrap_or_else(|| panic!("frame {f}"));
        assert!(
            b.bbox.iou(&truth(f)) >= 0.8,
            "frame {f}: {:?} vs {:?}",
            b.bbox,
            truth(f)
        );
    }
    assert!(o.box_at(28).is_none(), "not followed where the bike is not");
    let m = h.state().labelling.message.clone().unwrap_or_default();
    assert!(m.contains("then lost"), "{m}");
    // Enter accepts the draft.
    h.key_press(Key::Enter);
    h.run_steps(2);
    assert!(
        !clip(&h)
            .labels
            .as_ref()
            .unwrap()
            .editor
            .object(id)
            .unwrap()
            .draft
    );
}
