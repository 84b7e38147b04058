//! Tracking beyond the paper through the whole pipeline, on synthetic scenes with exact truth:
//! tentative objects (`confirm_hits`), re-identification after an occlusion (`reid_frames`),
//! and groups written as their children's boxes (`merge_split`).

use std::collections::BTreeSet;
use trafficscope::analysis::output::{final_tracks, mot_lines};
use trafficscope::pipeline::{FrameResult, ObjectRecord};
use trafficscope::video::synth::{
    blips_scene, occlusion_scene, pair_scene, three_crossing_scene, SceneSpec,
};
use trafficscope::Params;

struct Run {
    results: Vec<FrameResult>,
    objects: Vec<ObjectRecord>,
    total: u32,
    /// tracks.txt as `track` writes it.
    tracks: String,
}

fn run(spec: &SceneSpec, params: &Params) -> Run {
    let mut results = Vec::new();
    let mut lines = String::new();
    let summary = trafficscope::analysis::run::run(Box::new(spec.source()), params, None, |r| {
        mot_lines(r, &mut lines);
        results.push(r.clone());
        Ok(())
    })
    .expect("pipeline runs");
    Run {
        tracks: final_tracks(&lines, &summary.objects),
        results,
        total: summary.counts.total(),
        objects: summary.objects,
    }
}

/// (1-based frame, id) of each tracks.txt line.
fn lines_of(tracks: &str) -> Vec<(usize, u32)> {
    tracks
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[1].parse().unwrap())
        })
        .collect()
}

/// The ids of the detected objects matching true object `i` (IoU ≥ 0.5) over the run.
fn ids_of(spec: &SceneSpec, r: &Run, i: usize) -> BTreeSet<u32> {
    let mut ids = BTreeSet::new();
    for res in &r.results {
        for (j, b) in spec.truth(res.frame_idx) {
            if j != i {
                continue;
            }
            for o in res.objects.iter().filter(|o| o.detected && !o.is_group) {
                if o.bbox.iou(&b) >= 0.5 {
                    ids.insert(o.id);
                }
            }
        }
    }
    ids
}

#[test]
fn tentative_blips_are_neither_counted_nor_written() {
    let spec = blips_scene();
    let paper = run(&spec, &Params::paper());
    assert!(
        paper.total >= 6,
        "the paper counts the blips: {} objects",
        paper.total
    );
    let p = Params {
        confirm_hits: 3,
        confirm_window: 5,
        ..Params::paper()
    };
    let r = run(&spec, &p);
    assert_eq!(r.total, 1, "the walker only");
    let walker = ids_of(&spec, &r, 0);
    assert_eq!(walker.len(), 1, "{walker:?}");
    let id = *walker.first().unwrap();
    let lines = lines_of(&r.tracks);
    assert!(
        lines.iter().all(|&(_, i)| i == id),
        "only the walker is written"
    );
    // Written from its first frame (frame 101, 1-based, when it appears), not from its
    // confirmation.
    let rec = r.objects.iter().find(|o| o.id == id).unwrap();
    assert_eq!(lines.first().map(|l| l.0), Some(rec.first_frame_idx + 1));
    assert!(rec.first_frame_idx <= 101, "{}", rec.first_frame_idx);
    let dropped: Vec<_> = r.objects.iter().filter(|o| !o.confirmed).collect();
    assert!(
        dropped.len() >= 5,
        "the blips are listed, uncounted: {dropped:?}"
    );
    assert!(dropped.iter().all(|o| !o.counted()));
    // Observations of tentative objects say so (for drawing).
    assert!(r
        .results
        .iter()
        .flat_map(|f| &f.objects)
        .any(|o| !o.confirmed));
}

fn reid() -> Params {
    Params {
        reid_frames: 40,
        ..Params::paper()
    }
}

#[test]
fn an_object_coming_out_of_an_occlusion_is_reidentified() {
    let spec = occlusion_scene(false);
    let paper = run(&spec, &Params::paper());
    assert_eq!(
        ids_of(&spec, &paper, 0).len(),
        2,
        "the paper gives it a new id"
    );
    assert_eq!(paper.total, 2);
    let r = run(&spec, &reid());
    let ids = ids_of(&spec, &r, 0);
    assert_eq!(ids.len(), 1, "one id before and after the pillar: {ids:?}");
    assert_eq!(r.total, 1, "counted once");
    // Its trajectory goes on through the occlusion (predicted) and on after it.
    let rec = r.objects.iter().find(|o| ids.contains(&o.id)).unwrap();
    assert!(rec.last_frame_idx >= 190);
    assert!(rec
        .trajectory
        .iter()
        .any(|p| p.frame_idx == 150 && !p.detected));
    // With tentative objects: re-identified when the new object is confirmed; its lines in
    // tracks.txt carry the earlier id.
    let p = Params {
        confirm_hits: 3,
        confirm_window: 5,
        ..reid()
    };
    let r = run(&spec, &p);
    assert_eq!(r.total, 1);
    let back = r.objects.iter().find(|o| !o.aliases.is_empty()).unwrap();
    let written: BTreeSet<u32> = lines_of(&r.tracks).iter().map(|l| l.1).collect();
    assert_eq!(written, BTreeSet::from([back.id]), "{:?}", back.aliases);
    assert!(lines_of(&r.tracks).iter().any(|l| l.0 > 170));
}

#[test]
fn two_people_side_by_side_are_cut_into_two() {
    let spec = pair_scene();
    let paper = run(&spec, &Params::paper());
    for i in [1, 2] {
        assert!(
            ids_of(&spec, &paper, i).is_empty(),
            "one box for the pair: no match for person {i}"
        );
    }
    let r = run(
        &spec,
        &Params {
            split_wide_after: 20,
            ..Params::paper()
        },
    );
    let (b, c) = (ids_of(&spec, &r, 1), ids_of(&spec, &r, 2));
    assert!(!b.is_empty() && !c.is_empty(), "{b:?} {c:?}");
    assert!(b.is_disjoint(&c), "{b:?} {c:?}");
    // Found in most frames of the pair.
    let found = |i: usize| {
        r.results
            .iter()
            .filter(|res| {
                spec.truth(res.frame_idx).iter().any(|&(j, t)| {
                    j == i
                        && res
                            .objects
                            .iter()
                            .any(|o| o.detected && o.bbox.iou(&t) >= 0.5)
                })
            })
            .count()
    };
    assert!(found(1) > 50 && found(2) > 50, "{} {}", found(1), found(2));
    // The lone walker is one object all along.
    assert_eq!(ids_of(&spec, &r, 0).len(), 1);
}

#[test]
fn another_object_coming_out_where_one_went_in_is_not_taken_for_it() {
    let spec = occlusion_scene(true);
    let r = run(&spec, &reid());
    let (red, blue) = (ids_of(&spec, &r, 0), ids_of(&spec, &r, 1));
    assert_eq!((red.len(), blue.len()), (1, 1), "{red:?} {blue:?}");
    assert_ne!(red, blue, "the colours differ: a new object");
    assert_eq!(r.total, 2);
    // By position alone (any colour accepted) the blue one would take the red one's id.
    let blind = run(
        &spec,
        &Params {
            reid_max_distance: 1.0,
            ..reid()
        },
    );
    assert_eq!(ids_of(&spec, &blind, 0), ids_of(&spec, &blind, 1));
}

#[test]
fn a_group_is_written_as_its_children_not_as_one_box() {
    let spec = three_crossing_scene();
    let p = Params {
        merge_split: true,
        ..Params::paper()
    };
    let r = run(&spec, &p);
    let groups: BTreeSet<u32> = r
        .objects
        .iter()
        .filter(|o| o.is_group)
        .map(|o| o.id)
        .collect();
    assert_eq!(groups.len(), 1);
    let lines = lines_of(&r.tracks);
    assert!(
        lines.iter().all(|(_, id)| !groups.contains(id)),
        "no line of the group"
    );
    let people: BTreeSet<u32> = (0..3).flat_map(|i| ids_of(&spec, &r, i)).collect();
    assert_eq!(people.len(), 3, "{people:?}");
    // Every frame from the first where all three are seen apart has a line for each of them,
    // while they are one blob (frames 117–125, 1-based) too.
    for f in 106..=150 {
        let ids: BTreeSet<u32> = lines.iter().filter(|l| l.0 == f).map(|l| l.1).collect();
        assert_eq!(ids, people, "frame {f}");
    }
}
