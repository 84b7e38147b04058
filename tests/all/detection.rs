//! Detection beyond the paper on synthetic scenes with exact truth: cast-shadow suppression, a
//! flapping region excluded by a region of interest, and pixel sizes that scale with the frame.

use std::sync::Arc;
use trafficscope::pipeline::roi::{Polygon, Roi, RoiFile};
use trafficscope::pipeline::{BBox, FrameResult};
use trafficscope::video::synth::effects::{scaled, shadow_and_tape_scene, EffectScene};
use trafficscope::Params;

fn run(spec: &EffectScene, params: &Params, roi: Option<Arc<Roi>>) -> Vec<FrameResult> {
    let mut results = Vec::new();
    trafficscope::analysis::run::run_in(Box::new(spec.source()), params, roi, None, |r| {
        results.push(r.clone());
        Ok(())
    })
    .expect("pipeline runs");
    results
}

fn shadow_params() -> Params {
    Params {
        shadows: true,
        shadow_min_brightness: 0.4,
        shadow_max_brightness: 0.9,
        shadow_max_chroma: 0.1,
        ..Params::paper()
    }
}

/// Foreground pixels of `r`'s final mask inside `b`.
fn mask_pixels_in(r: &FrameResult, b: &BBox) -> usize {
    let w = r.mask.width;
    let mut n = 0;
    for y in (b.y.max(0.0) as usize)..((b.y + b.h).min(r.mask.height as f64) as usize) {
        for x in (b.x.max(0.0) as usize)..((b.x + b.w).min(w as f64) as usize) {
            n += usize::from(r.mask.data[y * w + x] != 0);
        }
    }
    n
}

/// The best IoU of a detection with `truth`.
fn best_iou(r: &FrameResult, truth: &BBox) -> f64 {
    r.detections
        .iter()
        .map(|d| d.bbox.iou(truth))
        .fold(0.0, f64::max)
}

#[test]
fn shadow_suppression_removes_the_cast_shadow_and_keeps_the_car() {
    let spec = shadow_and_tape_scene();
    let shadow = &spec.shadows[0];
    // Frames where the car and its shadow are wholly inside the frame.
    let frames: Vec<usize> = (5..60)
        .filter(|&k| {
            let (Some(c), Some(s)) = (spec.scene.objects[0].bbox_at(k), spec.shadow_at(shadow, k))
            else {
                return false;
            };
            c.x >= 0.0 && s.x + s.w <= spec.scene.width as f64
        })
        .collect();
    assert!(frames.len() > 40, "{}", frames.len());
    let score = |results: &[FrameResult]| {
        let (mut iou, mut shadow_px, mut shadow_area) = (0.0, 0, 0.0);
        for &k in &frames {
            let r = &results[k];
            let car = spec.scene.objects[0].bbox_at(k).unwrap();
            iou += best_iou(r, &car);
            // The shadow's rectangle below the car (it does not overlap the car's box).
            let s = spec.shadow_at(shadow, k).unwrap();
            let below = BBox::new(s.x, car.y + car.h, s.w, s.y + s.h - (car.y + car.h));
            shadow_px += mask_pixels_in(r, &below);
            shadow_area += below.w * below.h;
        }
        (iou / frames.len() as f64, shadow_px as f64 / shadow_area)
    };
    let (iou_paper, shadow_paper) = score(&run(&spec, &Params::paper(), None));
    let (iou_on, shadow_on) = score(&run(&spec, &shadow_params(), None));
    eprintln!("paper: IoU {iou_paper:.3}, shadow {shadow_paper:.3}; shadows on: IoU {iou_on:.3}, shadow {shadow_on:.3}");
    // The paper's method detects the shadow with the car: the box is car + shadow.
    assert!(shadow_paper > 0.8, "{shadow_paper}");
    assert!(iou_paper < 0.7, "{iou_paper}");
    // Suppressed: (almost) no shadow pixel is foreground and the box is the car's.
    assert!(shadow_on < 0.05, "{shadow_on}");
    assert!(iou_on > 0.85, "{iou_on}");
}

/// The three objects (by their exact boxes) found in each frame where they are wholly inside.
fn objects_found(spec: &EffectScene, results: &[FrameResult]) -> usize {
    let mut found = 0;
    for r in results {
        for (i, b) in spec.scene.truth(r.frame_idx) {
            let whole = spec.scene.objects[i]
                .bbox_at(r.frame_idx)
                .is_some_and(|u| (u.w * u.h - b.w * b.h).abs() < 1e-9);
            let hit = r
                .objects
                .iter()
                .any(|o| o.detected && o.bbox.iou(&b) >= 0.5);
            found += usize::from(whole && hit);
        }
    }
    found
}

#[test]
fn a_flapping_region_is_excluded_by_a_region_of_interest() {
    let spec = shadow_and_tape_scene();
    let tape = spec.flappers[0].region;
    let on_tape = |results: &[FrameResult]| {
        results
            .iter()
            .flat_map(|r| &r.objects)
            .filter(|o| o.detected && o.bbox.iou(&tape) > 0.3)
            .map(|o| o.id)
            .collect::<std::collections::BTreeSet<u32>>()
    };
    let params = shadow_params();
    let whole = run(&spec, &params, None);
    // The tape turns red every other 3 frames from frame 110: tracked as objects.
    assert!(
        !on_tape(&whole).is_empty(),
        "the tape should be detected without a region"
    );
    let file = RoiFile {
        exclude: vec![Polygon {
            name: "tape".into(),
            points: vec![
                (236.0, 196.0),
                (314.0, 196.0),
                (314.0, 220.0),
                (236.0, 220.0),
            ],
        }],
        ..Default::default()
    };
    let roi = Arc::new(Roi::from_polygons(&file, spec.scene.width, spec.scene.height).unwrap());
    let inside = run(&spec, &params, Some(roi.clone()));
    assert!(on_tape(&inside).is_empty(), "{:?}", on_tape(&inside));
    // Not a pixel of the tape is in the final masks.
    assert!(inside.iter().all(|r| mask_pixels_in(r, &tape) == 0));
    assert!(whole.iter().any(|r| mask_pixels_in(r, &tape) > 500));
    // The objects are found as often as without the region.
    let (a, b) = (objects_found(&spec, &whole), objects_found(&spec, &inside));
    assert!(
        a > 200 && b == a,
        "found {a} without the region, {b} with it"
    );
}

#[test]
fn pixel_sizes_scale_with_the_frame() {
    let native = shadow_and_tape_scene();
    let double = scaled(&native, 2.0);
    let counts = |spec: &EffectScene, params: &Params| {
        let summary =
            trafficscope::analysis::run::run(Box::new(spec.source()), params, None, |_| Ok(()))
                .expect("pipeline runs");
        let c = summary.counts;
        [c.car, c.bike, c.pedestrian]
    };
    let params = Params {
        scale_to_frame: true,
        min_area: 120,
        ..shadow_params()
    };
    let at_native = counts(&native, &params);
    let at_double = counts(&double, &params);
    eprintln!("counts (car, bike, pedestrian): native {at_native:?}, 2× {at_double:?}");
    assert_eq!(at_native, at_double);
    // The pixel values really were scaled (4× the area at twice the size).
    let p = params
        .clone()
        .at_frame_size(double.scene.width, double.scene.height);
    assert_eq!(p.min_area, 480);
    assert_eq!((p.close_radius, p.open_radius), (4, 2));
    // Without scaling, the same pixel sizes at twice the size are not the same method: the
    // search window (half as large relative to the motion) and the radii differ.
    let fixed = Params {
        scale_to_frame: false,
        ..params.clone()
    };
    assert_eq!(
        fixed
            .clone()
            .at_frame_size(640, 480)
            .first_changed_stage(&fixed),
        None
    );
}
