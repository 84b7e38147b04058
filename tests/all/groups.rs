//! Merges and splits of several objects (`merge_split`) through the whole pipeline, on synthetic
//! scenes with exact truth.

use std::collections::{BTreeMap, BTreeSet};
use trafficscope::pipeline::{BBox, FrameResult, ObjectRecord};
use trafficscope::video::synth::{newcomer_scene, three_crossing_scene, SceneSpec};
use trafficscope::Params;

fn run(spec: &SceneSpec, params: &Params) -> (Vec<FrameResult>, Vec<ObjectRecord>) {
    let mut results = Vec::new();
    let summary = trafficscope::analysis::run::run(Box::new(spec.source()), params, None, |r| {
        results.push(r.clone());
        Ok(())
    })
    .expect("pipeline runs");
    (results, summary.objects)
}

fn merge_split() -> Params {
    Params {
        merge_split: true,
        ..Params::paper()
    }
}

/// Whether two boxes are within `gap` pixels of each other.
fn near(a: &BBox, b: &BBox, gap: f64) -> bool {
    a.x - gap <= b.x + b.w
        && b.x - gap <= a.x + a.w
        && a.y - gap <= b.y + b.h
        && b.y - gap <= a.y + a.h
}

/// For each true object, the ids of the detected objects matching it (IoU ≥ 0.6) in the frames
/// where it is whole and well apart from every other object; and in how many of those frames
/// it was found.
fn ids_when_apart(spec: &SceneSpec, results: &[FrameResult]) -> Vec<(BTreeSet<u32>, usize, usize)> {
    let mut out = vec![(BTreeSet::new(), 0, 0); spec.objects.len()];
    for r in results {
        let truth = spec.truth(r.frame_idx);
        for &(i, b) in &truth {
            let whole = spec.objects[i]
                .bbox_at(r.frame_idx)
                .is_some_and(|u| (u.w * u.h - b.w * b.h).abs() < 1e-9);
            let apart = truth.iter().all(|&(j, o)| j == i || !near(&b, &o, 8.0));
            if !(whole && apart) {
                continue;
            }
            out[i].2 += 1;
            if let Some(o) = r
                .objects
                .iter()
                .find(|o| o.detected && !o.is_group && o.bbox.iou(&b) >= 0.6)
            {
                out[i].0.insert(o.id);
                out[i].1 += 1;
            }
        }
    }
    out
}

#[test]
fn three_pedestrians_merge_into_one_blob_and_split_keeping_their_ids() {
    let spec = three_crossing_scene();
    let (results, objects) = run(&spec, &merge_split());
    let found = ids_when_apart(&spec, &results);
    for (i, (ids, hit, total)) in found.iter().enumerate() {
        assert!(*total > 20, "object {i} is apart long enough: {total}");
        assert_eq!(hit, total, "object {i} found whenever apart");
        assert_eq!(ids.len(), 1, "object {i} keeps one id: {ids:?}");
    }
    // One group, of the three, while they are one blob.
    let groups: Vec<&ObjectRecord> = objects.iter().filter(|o| o.is_group).collect();
    assert_eq!(groups.len(), 1, "{groups:#?}");
    let g = groups[0];
    let mut children: Vec<u32> = found.iter().map(|f| *f.0.first().unwrap()).collect();
    children.sort_unstable();
    let mut gc = g.children.clone();
    gc.sort_unstable();
    assert_eq!(gc, children);
    assert!(
        (115..=118).contains(&g.first_frame_idx),
        "{}",
        g.first_frame_idx
    );
    for l in &g.links {
        let split = l.split_frame_idx.unwrap();
        assert!((123..=126).contains(&split), "{l:?}");
    }
    // Counting: three pedestrians, the group not counted.
    let counted = objects.iter().filter(|o| !o.is_group).count();
    assert_eq!(counted, 3, "{objects:#?}");

    // Without merge_split the crossing costs identities (what the feature is for).
    let (results, _) = run(&spec, &Params::paper());
    let switched = ids_when_apart(&spec, &results)
        .iter()
        .filter(|f| f.0.len() > 1)
        .count();
    assert!(switched >= 1, "without merge_split some object changes id");
}

#[test]
fn a_newcomer_joins_a_pair_leaves_it_and_the_pair_stays_a_group() {
    let spec = newcomer_scene();
    let (results, objects) = run(&spec, &merge_split());
    let found = ids_when_apart(&spec, &results);
    for (i, (ids, hit, total)) in found.iter().enumerate() {
        assert!(*total >= 5, "object {i} is apart long enough: {total}");
        assert_eq!(hit, total, "object {i} found whenever apart");
        assert_eq!(ids.len(), 1, "object {i} keeps one id: {ids:?}");
    }
    let (a, b, c) = (
        *found[0].0.first().unwrap(),
        *found[1].0.first().unwrap(),
        *found[2].0.first().unwrap(),
    );
    // The group's children, frame by frame, as the app sees them.
    let mut children: BTreeMap<usize, (u32, Vec<u32>)> = BTreeMap::new();
    for r in &results {
        let groups: Vec<_> = r.objects.iter().filter(|o| o.is_group).collect();
        assert!(groups.len() <= 1, "frame {}: {groups:?}", r.frame_idx);
        if let Some(g) = groups.first() {
            let mut ch = g.children.clone();
            ch.sort_unstable();
            children.insert(r.frame_idx, (g.id, ch));
        }
    }
    let group_ids: BTreeSet<u32> = children.values().map(|v| v.0).collect();
    assert_eq!(group_ids.len(), 1, "one group throughout: {children:?}");
    let mut ab = vec![a, b];
    ab.sort_unstable();
    let mut abc = vec![a, b, c];
    abc.sort_unstable();
    assert_eq!(children[&120].1, ab, "{children:?}");
    assert_eq!(children[&130].1, abc, "the newcomer joined: {children:?}");
    assert_eq!(
        children[&142].1, ab,
        "partial split: the pair stays the group: {children:?}"
    );
    assert!(!children.contains_key(&150), "the pair split: {children:?}");
    let g = objects.iter().find(|o| o.is_group).unwrap();
    let rc = objects.iter().find(|o| o.id == c).unwrap();
    assert_eq!(rc.parents, vec![g.id]);
    let l = rc.links[0];
    assert!((123..=125).contains(&l.merged_frame_idx), "{l:?}");
    assert!(
        l.split_frame_idx.is_some_and(|s| (137..=139).contains(&s)),
        "{l:?}"
    );
    assert_eq!(objects.iter().filter(|o| !o.is_group).count(), 3);
}

#[test]
fn without_merge_split_no_groups_are_made() {
    for spec in [three_crossing_scene(), newcomer_scene()] {
        let (results, objects) = run(&spec, &Params::paper());
        assert!(results
            .iter()
            .all(|r| r.objects.iter().all(|o| !o.is_group)));
        assert!(objects
            .iter()
            .all(|o| !o.is_group && o.links.is_empty() && o.parents.is_empty()));
    }
}
