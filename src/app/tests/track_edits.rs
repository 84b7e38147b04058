//! Track-level edits of drafts in few actions, from the objects list's and the track lanes'
//! menus (right click): a draft's boxes taken for an object already labelled (Join), a draft cut where its
//! identity changes and accepted from its lane's menu; each one undoable step.

use super::support::{analysed, app_harness, bundled, editor, editor_mut, shown};
use crate::app::command::LaneCmd;
use crate::app::labels::LabelCmd;
use crate::app::*;
use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use trafficscope::geometry::BBox;
use trafficscope::ground_truth::Label;
use trafficscope::labelling::Candidate;
use trafficscope::viewer::lanes::LaneSource;

fn b(f: usize) -> BBox {
    BBox::new(20.0 + 2.0 * (f as f64 - 180.0), 150.0, 30.0, 20.0)
}

/// Label mode at frame 200 of the bundled clip; an object labelled by hand (keyframes at 180
/// and 200, interpolated between) and two drafts: one over frames 195–215 of the same car
/// (a little off it), one over 230–250 of another.
fn setup() -> (
    Harness<'static, TrafficscopeApp>,
    tempfile::TempDir,
    (u32, u32, u32),
) {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app_harness(
        (1200.0, 1000.0),
        StartOptions {
            source: Some(bundled()),
            label_file: Some(dir.path().join("labels.json")),
            label_mode: true,
            frame_no: Some(200),
            ..Default::default()
        },
    );
    analysed(&mut h);
    shown(&mut h);
    h.state_mut().command(Command::Label(LabelCmd::Draw {
        frame: 180,
        bbox: b(180),
    }));
    h.run_steps(2);
    let mine = h.state().labelling.selected.unwrap();
    for cmd in [
        LabelCmd::SetBox {
            id: mine,
            frame: 200,
            bbox: b(200),
            coalesce: None,
        },
        LabelCmd::Interpolate { all: false },
    ] {
        h.state_mut().command(Command::Label(cmd));
    }
    h.run_steps(2);
    let cand = |source_id, frames: std::ops::RangeInclusive<usize>, dy: f64| Candidate {
        source_id,
        label: Label::Car,
        boxes: frames
            .map(|f| (f, BBox::new(b(f).x + 3.0, b(f).y + dy, 33.0, 21.0)))
            .collect(),
    };
    let e = editor_mut(&mut h);
    let ids = e
        .promote(&[cand(1, 195..=215, 12.0), cand(2, 230..=250, 40.0)])
        .unwrap();
    crate::app::labels::labels_changed(h.state_mut().clip.as_mut().unwrap());
    h.run_steps(2);
    (h, dir, (mine, ids[0], ids[1]))
}

#[test]
fn a_drafts_boxes_are_taken_for_a_labelled_object_from_the_list() {
    let (mut h, _dir, (mine, draft, _)) = setup();
    let before = editor(&h).object(mine).unwrap().clone();
    let steps = editor(&h).undo_len();
    h.state_mut()
        .command(Command::Label(LabelCmd::Select(Some(mine))));
    h.run_steps(2);
    // A right click on the draft's row in the list, then its menu.
    h.get_by_label_contains(&format!("#{draft} car"))
        .click_secondary();
    h.run_steps(2);
    h.get_by_label(&format!(
        "Join #{draft} into #{mine} (its boxes for #{mine})"
    ))
    .click();
    h.run_steps(2);
    assert!(
        editor(&h).object(draft).is_none(),
        "the draft is gone: {:?}",
        h.state().labelling.message
    );
    let o = editor(&h).object(mine).unwrap().clone();
    // Its own boxes (checked, and interpolated between them) stay; the draft's fill the rest,
    // as estimates (a correction spreads to them).
    for f in 180..=200 {
        assert_eq!(o.box_at(f), before.box_at(f), "frame {f}");
    }
    for f in 201..=215 {
        let x = o.box_at(f).unwrap_or_else(|| panic!("frame {f}"));
        assert!(
            x.estimate && (x.bbox.x - b(f).x - 3.0).abs() < 1e-9,
            "{x:?}"
        );
    }
    assert_eq!(editor(&h).undo_len(), steps + 1);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert!(editor(&h).object(draft).is_some());
    assert_eq!(editor(&h).object(mine), Some(&before));
}

#[test]
fn a_draft_is_cut_and_accepted_from_its_lane() {
    let (mut h, _dir, (_, _, other)) = setup();
    h.state_mut().command(Command::Lanes(LaneCmd::Toggle));
    // (the ground-truth lanes only: all in view)
    h.state_mut().lanes.filter.tracks = false;
    h.state_mut().command(Command::GoTo(240));
    h.run_steps(3);
    shown(&mut h);
    h.run_steps(2);
    let lane = h
        .state()
        .lanes
        .lanes()
        .iter()
        .find(|l| l.source == LaneSource::Truth && l.id == other)
        .cloned()
        .expect("a lane for the draft");
    assert!(lane.draft);
    let name = crate::app::lanes::lane_name(&lane);
    h.get_by_label(&name).click_secondary();
    h.run_steps(2);
    h.get_by_label(&format!("Cut #{other} at frame 240"))
        .click();
    h.run_steps(3);
    let rest = editor(&h).next_id() - 1;
    assert_ne!(rest, other);
    let (a, c) = (
        editor(&h).object(other).unwrap().clone(),
        editor(&h).object(rest).unwrap().clone(),
    );
    assert_eq!(
        (a.boxes.last().unwrap().frame, c.boxes[0].frame),
        (239, 240)
    );
    assert!(a.draft && c.draft, "both parts are still drafts");
    // The first part's lane: accepted from its menu.
    let lane = h
        .state()
        .lanes
        .lanes()
        .iter()
        .find(|l| l.source == LaneSource::Truth && l.id == other)
        .cloned()
        .unwrap();
    h.get_by_label(&crate::app::lanes::lane_name(&lane))
        .click_secondary();
    h.run_steps(2);
    h.get_by_label(&format!("Accept draft #{other}")).click();
    h.run_steps(3);
    assert!(!editor(&h).object(other).unwrap().draft);
    assert!(editor(&h).object(rest).unwrap().draft);
    // One step each.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert!(editor(&h).object(other).unwrap().draft);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert!(editor(&h).object(rest).is_none());
    assert_eq!(editor(&h).object(other).unwrap().boxes.len(), 21);
}
