//! The track-lanes panel: one lane per track and ground-truth object, errors marked, a click
//! selects and jumps, the filters (source, error kind, minimum length) hide lanes, and the
//! minimum length hides short tracks in the view and the object list too.

use super::support::{analysed, app_harness, bundled, clip};
use crate::app::labels::LabelCmd;
use crate::app::*;
use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use trafficscope::geometry::BBox;
use trafficscope::viewer::lanes::{ErrorKind, LaneSource};

#[test]
fn lanes_show_every_track_mark_errors_select_jump_and_filter() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app_harness(
        (1200.0, 900.0),
        StartOptions {
            source: Some(bundled()),
            label_file: Some(dir.path().join("labels.json")),
            frame_no: Some(200),
            ..Default::default()
        },
    );
    analysed(&mut h);
    h.key_press_modifiers(Modifiers::NONE, Key::N);
    h.run_steps(3);
    assert!(h.state().lanes.open, "N opens the lanes");
    let tracks: Vec<_> = h
        .state()
        .lanes
        .lanes()
        .iter()
        .filter(|l| l.source == LaneSource::Track)
        .cloned()
        .collect();
    assert_eq!(
        tracks.len(),
        clip(&h).store.objects.len(),
        "one lane per track"
    );

    // Each track lane's frames read as the object list's (its detections), the frames it was
    // predicted in after its last detection said apart.
    let mut coasting = 0;
    for l in &tracks {
        let o = &clip(&h).store.objects[&l.id];
        let (first, last) = (o.first_frame_idx + 1, o.last_frame_idx + 1);
        let text = crate::app::lanes::span_text(l);
        let frames = format!("frames {first}–{last} (");
        assert!(text.contains(&frames), "{text:?}: {frames:?}");
        if l.last > last {
            coasting += 1;
            assert!(
                text.ends_with(&format!("then predicted only to {}", l.last)),
                "{text:?}"
            );
        }
    }
    assert!(coasting > 0, "some track coasts after its last detection");

    // A click on the longest lane's bar selects it and shows the frame under the pointer.
    // (of those in view: the panel draws only the rows that it shows)
    let bar_name =
        |l: &trafficscope::viewer::lanes::Lane| format!("lane {}", crate::app::lanes::lane_name(l));
    let longest = tracks
        .iter()
        .filter(|l| h.query_by_label(&bar_name(l)).is_some())
        .max_by_key(|l| l.len())
        .unwrap()
        .clone();
    let name = bar_name(&longest);
    let node = h.get_by_label(&name);
    let rect = node.rect();
    node.click();
    h.run_steps(3);
    let axis = h.state().lanes.axis.unwrap();
    let expected = axis.frame_at(0.5);
    assert_eq!(clip(&h).selected, Some(longest.id));
    assert_eq!(clip(&h).time.frame_idx + 1, expected, "bar {rect:?}");
    // The name column shows its first frame.
    h.get_by_label(&crate::app::lanes::lane_name(&longest))
        .click();
    h.run_steps(3);
    assert_eq!(clip(&h).time.frame_idx + 1, longest.first);

    // The clip's ground truth (frames 470-700, found by itself): the evaluation's errors are
    // marks on the lanes they concern, as many as the evaluation counts.
    let lanes = h.state().lanes.lanes().to_vec();
    let truth: Vec<_> = lanes
        .iter()
        .filter(|l| l.source == LaneSource::Truth)
        .collect();
    assert_eq!(
        truth.len(),
        clip(&h).ground_truth.as_ref().unwrap().objects.len()
    );
    let issues = h
        .state()
        .eval
        .issues
        .as_ref()
        .expect("issues without the panel")
        .1
        .clone();
    let count = |kind: ErrorKind, source: LaneSource| -> usize {
        lanes
            .iter()
            .filter(|l| l.source == source)
            .map(|l| l.errors.iter().filter(|e| e.1 == kind).count())
            .sum()
    };
    let fp: usize = issues.iter().map(|i| i.false_positives.len()).sum();
    let miss: usize = issues.iter().map(|i| i.misses.len()).sum();
    assert!(fp > 0 && miss > 0, "{fp} {miss}");
    assert_eq!(count(ErrorKind::FalsePositive, LaneSource::Track), fp);
    assert_eq!(count(ErrorKind::Miss, LaneSource::Truth), miss);
    // A box drawn where nothing moves is a miss at once.
    let k = 600;
    h.state_mut().command(Command::GoTo(k));
    h.state_mut().command(Command::Label(LabelCmd::Draw {
        frame: k,
        bbox: BBox::new(2.0, 2.0, 12.0, 12.0),
    }));
    h.run_steps(4);
    let new_id = clip(&h)
        .labels
        .as_ref()
        .unwrap()
        .editor
        .objects()
        .map(|o| o.id)
        .max();
    let lanes = h.state().lanes.lanes().to_vec();
    let drawn = lanes
        .iter()
        .find(|l| l.source == LaneSource::Truth && Some(l.id) == new_id)
        .expect("a lane for the drawn object");
    assert_eq!(drawn.errors, vec![(k, ErrorKind::Miss)]);
    assert_eq!(
        (drawn.first, drawn.last, drawn.keyframes.clone()),
        (k, k, vec![k])
    );
    let fp_ids: Vec<u32> = lanes
        .iter()
        .filter(|l| l.source == LaneSource::Track && l.has_error(ErrorKind::FalsePositive))
        .map(|l| l.id)
        .collect();
    // The error filter keeps the lanes with false positives.
    h.state_mut().lanes.filter.error = Some(ErrorKind::FalsePositive);
    h.run_steps(2);
    let shown = lanes
        .iter()
        .filter(|l| h.state().lanes.filter.shows(l))
        .count();
    assert_eq!(shown, fp_ids.len());
    // It says what it shows: "Show [lanes with a false positive] N of M lanes" (not "Errors N
    // of M lanes", which read as if N lanes had errors whatever the choice).
    assert!(h.query_by_label("Show").is_some());
    assert!(h.query_by_label("Errors").is_none());
    h.get_by_label(&format!("{shown} of {} lanes", lanes.len()));
    assert_eq!(
        crate::app::lanes::error_filter_name(Some(ErrorKind::FalsePositive)),
        "lanes with a false positive"
    );
    assert!(
        h.query_by_label_contains("lanes with a false positive")
            .is_some()
            || h.query_by_value("lanes with a false positive").is_some(),
        "the choice shown"
    );
    h.state_mut().lanes.filter.error = None;
    // Tracks off (the checkbox): only the ground truth's lane.
    h.get_by_label("Tracks").click();
    h.run_steps(2);
    assert!(h.query_by_label(&name).is_none());
    let g = lanes
        .iter()
        .find(|l| l.source == LaneSource::Truth)
        .unwrap();
    assert!(h.query_by_label(&crate::app::lanes::lane_name(g)).is_some());
    h.get_by_label("Tracks").click();
    h.run_steps(2);

    // The minimum length hides short tracks everywhere: lanes, object list, view.
    let short = tracks.iter().min_by_key(|l| l.len()).unwrap().clone();
    assert!(short.len() < longest.len());
    let listed =
        |h: &egui_kittest::Harness<'static, TrafficscopeApp>| super::support::listed_ids(h.state());
    assert!(listed(&h).contains(&short.id), "listed before");
    h.state_mut().lanes.filter.min_length = short.len() + 1;
    h.run_steps(3);
    assert!(h.state().lanes.hides(short.id));
    assert!(!h.state().lanes.hides(longest.id));
    assert!(!listed(&h).contains(&short.id), "not listed");
    assert!(listed(&h).contains(&longest.id));
    let short_name = format!("lane {}", crate::app::lanes::lane_name(&short));
    assert!(h.query_by_label(&short_name).is_none());
}
