//! A parameter change re-runs exactly the stages it invalidates, and the result is the same as
//! a whole new analysis with the new parameters.

use trafficscope::analysis::{AnalysisHandle, AnalysisStore, Request, StagesRan};
use trafficscope::params::Stage;
use trafficscope::video::synth::three_objects_scene;
use trafficscope::Params;

/// Applies the run's events until its `Finished`.
fn wait(h: AnalysisHandle, store: &mut AnalysisStore) {
    let t = std::time::Instant::now();
    let mut done = false;
    while !done {
        for e in h.drain() {
            done |= matches!(e, trafficscope::analysis::AnalysisEvent::Finished { .. });
            store.apply(e);
        }
        assert!(store.error.is_none(), "{:?}", store.error);
        assert!(t.elapsed().as_secs() < 120);
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}

fn full(params: &Params) -> AnalysisStore {
    let spec = three_objects_scene(None);
    let mut store = AnalysisStore::default();
    wait(
        AnalysisHandle::start(
            Request::source(Box::new(spec.source())),
            params.clone(),
            || {},
        ),
        &mut store,
    );
    store
}

fn same_results(a: &AnalysisStore, b: &AnalysisStore) {
    assert_eq!(a.records.len(), b.records.len());
    for (x, y) in a.records.iter().zip(&b.records) {
        assert_eq!(x.mask, y.mask, "frame {}", x.frame_idx + 1);
        assert_eq!(x.detections, y.detections, "frame {}", x.frame_idx + 1);
        assert_eq!(x.objects, y.objects, "frame {}", x.frame_idx + 1);
    }
    assert_eq!(a.totals, b.totals);
    assert_eq!(a.objects, b.objects);
}

/// Whether two analyses differ in any frame's mask, detections or objects (so a change of
/// parameters had an effect a re-run must reproduce).
fn differ(a: &AnalysisStore, b: &AnalysisStore) -> bool {
    a.records.len() != b.records.len()
        || a.records.iter().zip(&b.records).any(|(x, y)| {
            x.mask != y.mask || x.detections != y.detections || x.objects != y.objects
        })
}

#[test]
fn the_stage_of_each_parameter() {
    let p = Params::paper();
    let with = |key: &str, v: f64| {
        let mut q = p.clone();
        q.set(key, v).unwrap();
        p.first_changed_stage(&q)
    };
    assert_eq!(p.first_changed_stage(&p), None);
    assert_eq!(with("c", 3.0), Some(Stage::Background));
    assert_eq!(with("background_model", 1.0), Some(Stage::Background));
    assert_eq!(with("min_area", 300.0), Some(Stage::Detection));
    assert_eq!(with("close_radius", 3.0), Some(Stage::Detection));
    assert_eq!(with("search_window", 10.0), Some(Stage::Tracking));
    assert_eq!(with("merge_split", 1.0), Some(Stage::Tracking));
    assert_eq!(with("car_max_ratio", 1.0), Some(Stage::Recognition));
    // Several changes: the earliest stage wins.
    let mut q = p.clone();
    q.car_max_ratio = 1.0;
    q.min_area = 300;
    assert_eq!(p.first_changed_stage(&q), Some(Stage::Detection));
}

#[test]
fn a_full_analysis_runs_every_stage() {
    let store = full(&Params::paper());
    let n = store.records.len();
    assert_eq!(
        store.ran,
        Some(StagesRan {
            background: n,
            detection: n,
            tracking: n,
            recognition: 0
        })
    );
    assert!(store.has_all_raw_masks());
    assert!(
        store.init_model.is_some(),
        "the model after the initialisation frames is kept for previews"
    );
}

#[test]
fn a_detection_parameter_reruns_detection_and_tracking_only() {
    let before = full(&Params::paper());
    let new = Params {
        min_area: 400,
        close_radius: 1,
        ..Params::paper()
    };
    let reference = full(&new);
    assert!(
        differ(&before, &reference),
        "the new parameters change the results"
    );
    let mut store = before;
    let info = store.info.clone().unwrap();
    let h = AnalysisHandle::start(
        Request::masks(info, store.raw_masks().unwrap()),
        new.clone(),
        || {},
    );
    wait(h, &mut store);
    let n = store.records.len();
    assert_eq!(
        store.ran,
        Some(StagesRan {
            background: 0,
            detection: n,
            tracking: n,
            recognition: 0
        })
    );
    same_results(&store, &reference);
}

#[test]
fn a_tracking_parameter_reruns_tracking_only() {
    let mut store = full(&Params::paper());
    let new = Params {
        search_window: 6.0,
        max_missed: 2,
        ..Params::paper()
    };
    let reference = full(&new);
    assert!(
        differ(&store, &reference),
        "the new parameters change the results"
    );
    let info = store.info.clone().unwrap();
    let h = AnalysisHandle::start(
        Request::detections(info, store.detections()),
        new.clone(),
        || {},
    );
    wait(h, &mut store);
    let n = store.records.len();
    assert_eq!(
        store.ran,
        Some(StagesRan {
            background: 0,
            detection: 0,
            tracking: n,
            recognition: 0
        })
    );
    same_results(&store, &reference);
}

#[test]
fn a_recognition_threshold_reclassifies_and_recounts_only() {
    let mut store = full(&Params::paper());
    let before = store.totals;
    // Every object a car: heights below 5 × width.
    let new = Params {
        car_max_ratio: 5.0,
        pedestrian_min_ratio: 6.0,
        ..Params::paper()
    };
    store.reclassify(&new);
    let ran = store.ran.unwrap();
    assert_eq!((ran.background, ran.detection, ran.tracking), (0, 0, 0));
    assert_eq!(ran.recognition, store.objects.len());
    assert_ne!(store.totals, before);
    let reference = full(&new);
    assert_eq!(store.totals, reference.totals);
    assert_eq!(store.objects, reference.objects);
    for (a, b) in store.records.iter().zip(&reference.records) {
        assert_eq!(a.objects, b.objects);
    }
}

#[test]
fn recognition_over_time_reclassifies_like_a_full_run() {
    let mut store = full(&Params::paper());
    let new = Params {
        classify_after: 5,
        car_min_area: 5000,
        ..Params::paper()
    };
    store.reclassify(&new);
    let reference = full(&new);
    assert_eq!(store.totals, reference.totals);
    for (a, b) in store.records.iter().zip(&reference.records) {
        assert_eq!(a.objects, b.objects, "frame {}", a.frame_idx + 1);
    }
}

/// With the default preset (`adapt_to_scene`, `stabilize: auto`) on a clip whose first frames
/// change values (the NGSIM freeway: smaller blobs, shorter times, no shadow rule, no shake), a
/// tracking change still re-runs tracking only, with the run's own decisions, and gives what a
/// fresh run with the new parameters gives.
#[test]
fn with_the_scene_adapted_a_tracking_change_reruns_tracking_only_with_the_runs_decisions() {
    use trafficscope::analysis::rerun::{plan, start, Rerun};
    let Some(d) = crate::common::data::shared_data() else {
        return;
    };
    let clip = d.join("ngsim-us101-seq1/images/test");
    let run = |p: &Params| {
        let mut store = AnalysisStore::default();
        wait(
            AnalysisHandle::start(Request::clip(clip.clone()), p.clone(), || {}),
            &mut store,
        );
        store
    };
    let old = Params::recommended();
    let mut store = run(&old);
    let measure = store.scene.expect("the run measured the scene");
    assert_eq!(
        store.decided_stabilize,
        Some(trafficscope::params::StabilizeKind::Off)
    );
    let info = store.info.clone().unwrap();
    let resolved = store.settle(&old).resolved(info.width, info.height);
    assert!(resolved.min_area < 200 && !resolved.shadows, "{measure:?}");
    let new = Params {
        search_window: 40.0,
        ..old.clone()
    };
    let reference = run(&new);
    assert!(differ(&store, &reference), "the change has an effect");
    let n = info.frame_count;
    assert_eq!(plan(&store, n, &old, &new), Some(Rerun::Tracking));
    let h = start(
        Rerun::Tracking,
        &mut store,
        &new,
        None,
        |_| unreachable!(),
        || {},
    )
    .unwrap();
    wait(h, &mut store);
    assert_eq!(store.ran.unwrap().background, 0);
    same_results(&store, &reference);
    // A background change re-runs everything, which decides again.
    let brighter = Params {
        c: 2.5,
        ..old.clone()
    };
    assert_eq!(plan(&store, n, &old, &brighter), Some(Rerun::Background));
}
