//! The whole pipeline on synthetic scenes with exact truth.

use std::collections::{BTreeSet, HashMap};
use trafficscope::class::Class;
use trafficscope::pipeline::FrameResult;
use trafficscope::video::synth::{three_objects_scene, SceneSpec};
use trafficscope::Params;

struct Outcome {
    results: Vec<FrameResult>,
    summary: trafficscope::analysis::run::RunSummary,
}

fn run(spec: &SceneSpec, params: &Params) -> Outcome {
    let mut results = Vec::new();
    let summary = trafficscope::analysis::run::run(Box::new(spec.source()), params, None, |r| {
        results.push(r.clone());
        Ok(())
    })
    .expect("pipeline runs");
    Outcome { results, summary }
}

/// For each true object: the ids of the detected objects that overlap it (IoU ≥ 0.6), and in
/// how many of the frames where it is fully inside the image it was found.
/// Per true object: the detected ids that overlapped it, and (found, fully inside) frames.
type Matches = (
    HashMap<usize, BTreeSet<u32>>,
    HashMap<usize, (usize, usize)>,
);

fn match_truth(spec: &SceneSpec, out: &Outcome) -> Matches {
    let mut ids: HashMap<usize, BTreeSet<u32>> = HashMap::new();
    let mut found: HashMap<usize, (usize, usize)> = HashMap::new();
    for r in &out.results {
        for (i, b) in spec.truth(r.frame_idx) {
            let whole = spec.objects[i]
                .bbox_at(r.frame_idx)
                .map(|u| (u.w * u.h - b.w * b.h).abs() < 1e-9)
                .unwrap_or(false);
            let hit = r
                .objects
                .iter()
                .filter(|o| o.detected)
                .find(|o| o.bbox.iou(&b) >= 0.6);
            if let Some(o) = hit {
                ids.entry(i).or_default().insert(o.id);
            }
            if whole {
                let e = found.entry(i).or_default();
                e.1 += 1;
                if hit.is_some() {
                    e.0 += 1;
                }
            }
        }
    }
    (ids, found)
}

#[test]
fn objects_are_found_keep_their_ids_get_their_class_and_are_counted_once() {
    let spec = three_objects_scene(None);
    let out = run(&spec, &Params::paper());
    assert_eq!(
        out.results.len(),
        spec.frames,
        "every frame gets a result, the first init_frames too"
    );
    for (k, r) in out.results.iter().enumerate() {
        assert_eq!(r.frame_idx, k);
    }
    let (ids, found) = match_truth(&spec, &out);
    for i in 0..spec.objects.len() {
        let (hit, total) = found[&i];
        assert!(total > 50, "object {i} is in view long enough");
        assert_eq!(
            hit, total,
            "object {i} found in {hit} of the {total} frames where it is whole"
        );
        assert_eq!(ids[&i].len(), 1, "object {i} keeps one id: {:?}", ids[&i]);
    }
    let class_of = |i: usize| {
        let id = *ids[&i].iter().next().unwrap();
        out.summary
            .objects
            .iter()
            .find(|o| o.id == id)
            .unwrap()
            .class
    };
    assert_eq!(class_of(0), Class::Car);
    assert_eq!(class_of(1), Class::Bike);
    assert_eq!(class_of(2), Class::Pedestrian);
    let c = out.summary.counts;
    assert_eq!(
        (c.car, c.bike, c.pedestrian),
        (1, 1, 1),
        "each object counted once, nothing else: {c:?}"
    );
    // No false positives anywhere: every detection overlaps a true object.
    for r in &out.results {
        let truth = spec.truth(r.frame_idx);
        for d in &r.detections {
            assert!(
                truth.iter().any(|(_, b)| b.iou(&d.bbox) > 0.3),
                "frame {}: false detection {:?}",
                r.frame_idx + 1,
                d.bbox
            );
        }
    }
}

#[test]
fn trajectories_follow_the_true_centres() {
    let spec = three_objects_scene(None);
    let out = run(&spec, &Params::paper());
    let (ids, _) = match_truth(&spec, &out);
    let car_id = *ids[&0].iter().next().unwrap();
    let car = out.summary.objects.iter().find(|o| o.id == car_id).unwrap();
    for p in car.trajectory.iter().filter(|p| p.detected) {
        if let Some((_, b)) = spec.truth(p.frame_idx).into_iter().find(|(i, _)| *i == 0) {
            let (cx, cy) = b.center();
            assert!(
                (p.x - cx).abs() <= 1.0 && (p.y - cy).abs() <= 1.0,
                "frame {}: {p:?} vs ({cx}, {cy})",
                p.frame_idx + 1
            );
        }
    }
}

#[test]
fn a_one_frame_camera_jerk_does_not_break_the_tracks() {
    let jerk_frame = 150;
    let spec = three_objects_scene(Some((jerk_frame, 6, -4)));
    let out = run(&spec, &Params::paper());
    // The jerk makes the whole textured background foreground for that frame (the paper's
    // known weakness) ...
    let r = &out.results[jerk_frame];
    let true_area: f64 = spec.truth(jerk_frame).iter().map(|(_, b)| b.area()).sum();
    assert!(
        r.mask.count() as f64 > 3.0 * true_area,
        "the jerk frame has false foreground"
    );
    // ... but the objects are only missed once: before and after, the same ids.
    let (ids, found) = match_truth(&spec, &out);
    for i in 0..spec.objects.len() {
        assert_eq!(
            ids[&i].len(),
            1,
            "object {i} keeps its id across the jerk: {:?}",
            ids[&i]
        );
        let (hit, total) = found[&i];
        assert!(
            total - hit <= 1,
            "object {i} missed in more than the jerk frame: {hit}/{total}"
        );
    }
    // The false objects of the jerk frame are gone max_missed frames later.
    let p = Params::paper();
    let later = &out.results[jerk_frame + p.max_missed as usize + 1];
    assert_eq!(
        later.objects.len(),
        spec.truth(jerk_frame + p.max_missed as usize + 1).len()
    );
}

#[test]
fn a_clip_shorter_than_init_frames_still_gets_every_frame() {
    let mut spec = three_objects_scene(None);
    spec.frames = 40;
    let out = run(&spec, &Params::paper());
    assert_eq!(out.results.len(), 40);
}

#[test]
fn results_do_not_depend_on_the_number_of_threads() {
    let spec = three_objects_scene(None);
    let masks = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            run(&spec, &Params::paper())
                .results
                .into_iter()
                .map(|r| r.mask.data)
                .collect::<Vec<_>>()
        })
    };
    assert!(masks(1) == masks(3));
}

/// An object entering from the border: its first box is cut, so the paper's first-box rule
/// gets its class wrong; recognition over time (`classify_after`) gets it right, and counts it
/// once, as what it is.
#[test]
fn recognition_over_time_fixes_an_object_entering_the_frame() {
    use trafficscope::video::synth::SynthObject;
    let mut spec = three_objects_scene(None);
    // A car (48x24) entering from the left edge after the initialisation.
    spec.objects = vec![SynthObject {
        x: -44.0,
        y: 150.0,
        w: 48.0,
        h: 24.0,
        vx: 4.0,
        vy: 0.0,
        start_frame: 110,
        end_frame: 200,
        color: [20, 20, 230],
    }];
    let paper = run(&spec, &Params::paper());
    let over_time = run(
        &spec,
        &Params {
            classify_after: 8,
            ..Params::paper()
        },
    );
    assert_eq!(
        over_time.summary.counts.car, 1,
        "{:?}",
        over_time.summary.counts
    );
    assert_eq!(over_time.summary.counts.total(), 1);
    let first_class = paper.summary.objects[0].class;
    assert_ne!(
        first_class,
        Class::Car,
        "the paper's rule sees the cut first box (tall) and misses"
    );
}

/// Whole runs overlap each frame's background test with the detection and tracking of the
/// frame before ([`Pipeline::overlap_stages`]); every result, raw masks included, and the
/// objects at the end must be those of one frame at a time.
#[test]
fn overlapped_stages_give_the_results_of_one_frame_at_a_time() {
    use trafficscope::pipeline::Pipeline;
    let spec = three_objects_scene(Some((70, 6, -4)));
    for params in [Params::paper(), Params::recommended()] {
        let go = |overlap: bool| {
            let mut p = Pipeline::new(params.clone()).expect("params");
            p.overlap_stages(overlap);
            p.keep_raw_masks(true);
            let mut out = Vec::new();
            let mut pushed = Vec::new();
            for k in 0..spec.frames {
                p.push_with(spec.frame(k), &mut |r| {
                    out.push(format!("{r:?}"));
                    Ok(())
                })
                .expect("push");
                pushed.push(out.len());
            }
            p.finish_with(&mut |r| {
                out.push(format!("{r:?}"));
                Ok(())
            })
            .expect("finish");
            let (objects, counts) = p.into_objects();
            (out, pushed, format!("{objects:?} {counts:?}"))
        };
        let (one, pushed_one, end_one) = go(false);
        let (overlapped, pushed_overlapped, end_overlapped) = go(true);
        assert_eq!(one.len(), spec.frames);
        assert!(one == overlapped, "results differ");
        assert_eq!(end_one, end_overlapped);
        // Overlapped, each result after the initialisation comes one push later.
        let k = spec.frames - 1;
        assert_eq!(pushed_one[k], spec.frames);
        assert_eq!(pushed_overlapped[k], spec.frames - 1);
    }
}
