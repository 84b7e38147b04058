//! Regression on real data for the tracking beyond the paper's method: PETS S2L1 (frames
//! 1–400 against its ground truth, and the objects counted over the whole clip) and the
//! bundled highway clip (against `ground_truth/highway.json`, and its counts), with the
//! recommended tracking parameters over the Steadier detection (`c` 2.5, `min_std` 12,
//! `close_radius` 3). Each floor is the measured figure less 0.02 (counts: a small margin).

use std::path::{Path, PathBuf};
use trafficscope::analysis::output::{final_tracks, mot_lines};
use trafficscope::class::Class;
use trafficscope::eval::{self, EvalOptions};
use trafficscope::ground_truth::{self, FrameRange, ReadOptions};
use trafficscope::pipeline::Counts;
use trafficscope::{video, Params};

/// The recommended tracking parameters over the Steadier detection.
fn tuned() -> Params {
    Params {
        c: 2.5,
        min_std: 12.0,
        close_radius: 3,
        split_wide_after: 50,
        classify_after: 1,
        confirm_hits: 8,
        confirm_window: 12,
        max_missed: 10,
        reid_frames: 60,
        ..Params::paper()
    }
}

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Tracks `source` with `params`: tracks.txt (as `track` writes it, in `dir`) and the counts.
fn track(source: &Path, params: &Params, dir: &Path) -> (PathBuf, Counts) {
    let (text, summary) = tracks_of(source, params);
    let path = dir.join("tracks.txt");
    std::fs::write(&path, text).unwrap();
    (path, summary.counts)
}

/// The text of tracks.txt as `track` writes it, and the run's summary.
fn tracks_of(source: &Path, params: &Params) -> (String, trafficscope::analysis::run::RunSummary) {
    let mut lines = String::new();
    let summary =
        trafficscope::analysis::run::run(video::open(source).unwrap(), params, None, |r| {
            mot_lines(r, &mut lines);
            Ok(())
        })
        .unwrap();
    (final_tracks(&lines, &summary.objects), summary)
}

/// The app's results for `clip`: its analysis store once a run with `params` is over.
fn app_store(clip: std::path::PathBuf, params: Params) -> trafficscope::analysis::AnalysisStore {
    use trafficscope::analysis::{AnalysisHandle, AnalysisStore, Request};
    let mut store = AnalysisStore::default();
    AnalysisHandle::start(Request::clip(clip), params, || {})
        .wait_into(&mut store)
        .unwrap();
    store
}

fn score(gt: &Path, class: Option<Class>, pred: &Path, window: Option<FrameRange>) -> eval::Report {
    let read = ReadOptions {
        class,
        min_area: ground_truth::cdnet::DEFAULT_MIN_AREA,
        frames: None,
        ..Default::default()
    };
    let gt = ground_truth::read_ground_truth(gt, &read).unwrap();
    let pred = ground_truth::read_predictions(
        pred,
        &ReadOptions {
            class: None,
            ..read
        },
    )
    .unwrap();
    let opts = EvalOptions {
        window,
        ..EvalOptions::default()
    };
    eval::evaluate(&gt, &pred, &opts).unwrap()
}

/// Measured 0.516 and 0.482 (frames 1–400); whole clip 29 pedestrians, 0 cars, 0 bikes. (0.517
/// and 0.503, 24 pedestrians and a car, before a lost object had to be within reach of where it
/// was last seen to be taken back: on the paper's detection, whose blobs break into pieces,
/// that costs this configuration 0.021 IDF1 while the default preset gains 0.012 and its
/// identity purity rises from 0.791 to 0.863.) 0.516 and 0.491, 32 pedestrians, a car and a bike
/// since 2026-12-25: an object gone through the frame's edge is no longer taken back by one
/// who enters later (the ground truth's ids never come back either), so people who walk out
/// and in again are counted again; 0.523 and 0.488, 31 pedestrians, a car and two bikes with
/// the colour gate of the association.
const PETS_MOTA_FLOOR: f64 = 0.496;
const PETS_IDF1_FLOOR: f64 = 0.462;

#[test]
fn pets_tracks_and_counts_with_the_tuned_tracking() {
    let data = manifest().join("../shared/data/pets2009-s2l1");
    if !data.exists() {
        assert!(
            std::env::var_os("CI").is_none(),
            "{} is missing on CI",
            data.display()
        );
        eprintln!("skipped: {} is not here", data.display());
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (tracks, counts) = track(&data.join("vtest.avi"), &tuned(), dir.path());
    let r = score(
        &data.join("gt.txt"),
        Some(Class::Pedestrian),
        &tracks,
        Some(FrameRange {
            first: 1,
            last: 400,
        }),
    );
    eprintln!(
        "PETS 1–400: MOTA {:.4}, IDF1 {:.4}, IDSW {}; counted in the window {} of {}; whole clip {counts:?}",
        r.clear.mota, r.clear.idf1, r.clear.idsw, r.counts.pred.total, r.counts.gt.total
    );
    assert!(r.clear.mota >= PETS_MOTA_FLOOR, "MOTA {:.4}", r.clear.mota);
    assert!(r.clear.idf1 >= PETS_IDF1_FLOOR, "IDF1 {:.4}", r.clear.idf1);
    // 19 people walk through the clip, some of them out and in again.
    assert!(
        (19..=34).contains(&counts.pedestrian),
        "pedestrians counted: {counts:?}"
    );
    // 0 cars and bikes measured, then 1 and 1, then (2026-12-25, a person not taking a
    // detection dressed otherwise: an object coasts and a new one starts) 1 and 2.
    assert!(counts.car + counts.bike <= 3, "cars and bikes: {counts:?}");
    // The paper's tracking on the same detection counts several times more.
    let paper = Params {
        c: 2.5,
        min_std: 12.0,
        close_radius: 3,
        ..Params::paper()
    };
    let (_, paper_counts) = track(&data.join("vtest.avi"), &paper, dir.path());
    assert!(
        paper_counts.total() > 3 * counts.total(),
        "{paper_counts:?}"
    );
}

/// Measured 0.700 (frames 470–700); whole clip 10 cars, no bike, no pedestrian.
const HIGHWAY_MOTA_FLOOR: f64 = 0.68;

#[test]
fn highway_tracks_and_counts_with_the_tuned_tracking() {
    let dir = tempfile::tempdir().unwrap();
    let (tracks, counts) = track(&manifest().join("assets/highway.mp4"), &tuned(), dir.path());
    let r = score(
        &manifest().join("ground_truth/highway.json"),
        None,
        &tracks,
        None,
    );
    eprintln!(
        "highway: MOTA {:.4}, IDF1 {:.4}; whole clip {counts:?}",
        r.clear.mota, r.clear.idf1
    );
    assert!(
        r.clear.mota >= HIGHWAY_MOTA_FLOOR,
        "MOTA {:.4}",
        r.clear.mota
    );
    assert_eq!(
        (counts.pedestrian, counts.bike),
        (0, 0),
        "cars only on that road: {counts:?}"
    );
    assert!((8..=13).contains(&counts.car), "{counts:?}");
}

/// With `merge_split` on, an object that ends hidden in a group is written (its estimated box)
/// until the group ends. A later fragment linked to it must start after that, or tracks.txt
/// holds two boxes of one id in a frame, which no reader accepts (on vtest.avi it did: a
/// fragment from frame 536 was linked to an object hidden in a group from 475 to 742).
#[test]
fn groups_and_linked_fragments_write_one_box_per_id_and_frame() {
    let Some(data) = crate::common::data::shared_data() else {
        return;
    };
    let data = data.join("pets2009-s2l1");
    let params = Params {
        merge_split: true,
        ..Params::recommended()
    };
    let dir = tempfile::tempdir().unwrap();
    let (text, summary) = tracks_of(&data.join("vtest.avi"), &params);
    let hidden = summary
        .objects
        .iter()
        .filter(|o| !o.links.is_empty())
        .count();
    let linked: usize = summary.objects.iter().map(|o| o.linked.len()).sum();
    assert!(
        hidden > 0 && linked > 0,
        "groups {hidden}, linked fragments {linked}"
    );
    let mut seen = std::collections::HashSet::new();
    for (n, line) in text.lines().enumerate() {
        let mut f = line.split(',');
        let key = (f.next().unwrap().to_owned(), f.next().unwrap().to_owned());
        assert!(
            seen.insert(key.clone()),
            "line {}: frame {}, id {} twice",
            n + 1,
            key.0,
            key.1
        );
    }
    let path = dir.path().join("tracks.txt");
    std::fs::write(&path, &text).unwrap();
    let r = score(
        &data.join("gt.txt"),
        Some(Class::Pedestrian),
        &path,
        Some(FrameRange {
            first: 1,
            last: 400,
        }),
    );
    eprintln!(
        "merge_split: MOTA {:.4}, IDF1 {:.4}",
        r.clear.mota, r.clear.idf1
    );
}

/// The default preset on vtest.avi links fragments born on a split half of a person's blob
/// (`supersedes`); the app's results (its analysis store) and `tracks.txt` then hold the same
/// boxes, one per object and frame, without the earlier part's boxes of the overlap.
#[test]
fn split_blob_links_leave_one_box_per_object_and_frame_in_the_file_and_the_app() {
    use trafficscope::analysis::predictions;
    let Some(data) = crate::common::data::shared_data() else {
        return;
    };
    let clip = data.join("pets2009-s2l1/vtest.avi");
    let params = Params::recommended();
    let (text, summary) = tracks_of(&clip, &params);
    let overlaps: Vec<_> = summary
        .objects
        .iter()
        .flat_map(|o| o.linked.iter().map(move |l| (o.id, l)))
        .filter(|(_, l)| l.supersedes.is_some())
        .collect();
    assert!(!overlaps.is_empty(), "no split-blob link on vtest.avi");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tracks.txt");
    std::fs::write(&path, &text).unwrap();
    let file = trafficscope::ground_truth::mot::read_predictions(&path).unwrap();
    let key = |d: &trafficscope::ground_truth::Detection| {
        // tracks.txt has 2 decimals.
        let r = |v: f64| (v * 100.0).round() as i64;
        (
            d.frame,
            d.id,
            r(d.bbox.x),
            r(d.bbox.y),
            r(d.bbox.w),
            r(d.bbox.h),
        )
    };
    let mut seen = std::collections::HashSet::new();
    for d in &file.detections {
        assert!(
            seen.insert((d.frame, d.id)),
            "frame {}: id {} twice",
            d.frame,
            d.id
        );
    }
    // In each overlap the object keeps a box in every frame (the fragment's where it was
    // detected, the earlier part's where not).
    for (id, l) in &overlaps {
        for f in l.from..=l.after {
            assert!(
                seen.contains(&(f + 1, *id)),
                "object {id} has no box in frame {} of its overlap",
                f + 1
            );
        }
    }
    let store = app_store(clip, params);
    // The app shows and lists each linked fragment as its object: no box and no row under
    // an alias, one row per object of counts.json.
    assert!(store
        .records
        .iter()
        .all(|r| r.objects.iter().all(|o| !store.aliases.contains_key(&o.id))));
    assert!(store
        .objects
        .keys()
        .all(|id| !store.aliases.contains_key(id)));
    let confirmed = summary.objects.iter().filter(|o| o.confirmed).count();
    assert_eq!(store.objects.len(), confirmed, "rows in the objects list");
    let app = predictions(&store);
    let mut a: Vec<_> = app.detections.iter().map(key).collect();
    let mut b: Vec<_> = file.detections.iter().map(key).collect();
    a.sort_unstable();
    b.sort_unstable();
    assert_eq!(
        a.len(),
        b.len(),
        "boxes: app {}, tracks.txt {}",
        a.len(),
        b.len()
    );
    assert!(a == b, "the app's boxes differ from tracks.txt");
}

/// On vtest.avi the default counts the man at the parked car's open boot (frames 746–765) once:
/// his blob, twice a person's width there, is cut into two slices that are never seen apart.
/// `counts.json`'s objects, the totals and the app's objects list and running count agree.
#[test]
fn slices_never_apart_are_one_object_in_the_counts_and_the_app() {
    let Some(data) = crate::common::data::shared_data() else {
        return;
    };
    let clip = data.join("pets2009-s2l1/vtest.avi");
    let params = Params::recommended();
    let (_, summary) = tracks_of(&clip, &params);
    let one: Vec<_> = summary
        .objects
        .iter()
        .filter_map(|o| o.same_blob_as.map(|h| (o.id, h)))
        .collect();
    assert_eq!(one.len(), 1, "{one:?}");
    let (id, head) = one[0];
    let o = summary.objects.iter().find(|o| o.id == id).unwrap();
    let h = summary.objects.iter().find(|o| o.id == head).unwrap();
    assert!(!o.counted() && h.counted());
    assert_eq!(
        (o.first_frame_idx, o.last_frame_idx),
        (h.first_frame_idx, h.last_frame_idx),
        "born and ended together"
    );
    assert!(o.first_frame_idx > 700, "the man at the car: {o:?}");
    let counted = summary.objects.iter().filter(|o| o.counted()).count() as u32;
    assert_eq!(counted, summary.counts.total());
    let store = app_store(clip, params);
    assert_eq!(store.objects[&id].counted_as, Some(head));
    assert_eq!(store.objects[&head].counted_as, None);
    let last = store.frame_counts.last().unwrap().cumulative;
    assert_eq!(
        last,
        [store.totals.car, store.totals.bike, store.totals.pedestrian],
        "the running count ends at the totals"
    );
}
