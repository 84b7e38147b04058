//! Tags bound to their boxes: with the evaluation panel open (the frame view
//! small), another tracker's results loaded, or in label mode, no tag painted over the frame
//! overlaps another — read from the shapes the frame painted, whatever drew them — and the
//! outlines name a result by its id (`FP: R4`).

use super::support::{analysed, app_harness, bundled_harness, clip, shown, tracks_as_results};
use crate::app::tags::RESULT_TAG;
use crate::app::*;
use egui::{Key, Rect, Shape};
use egui_kittest::Harness;
use std::fmt::Write as _;
use trafficscope::video::synth::{SceneSpec, SynthObject};

/// The tags painted over the frame view in the last frame: each text painted there, with the
/// filled rectangle behind it (its tag), or the text's own rectangle when it has none.
fn painted_tags(h: &Harness<'static, TrafficscopeApp>) -> Vec<(String, Rect)> {
    let shapes = &h.output().shapes;
    let texts: Vec<_> = shapes
        .iter()
        .filter_map(|s| match &s.shape {
            Shape::Text(t) => Some((s.clip_rect, t)),
            _ => None,
        })
        .collect();
    // The view's painter is clipped to the view: its status tag ("frame N") says where.
    let image = clip(h).image_rect.expect("the frame is drawn");
    let area = texts
        .iter()
        .find(|(c, t)| t.galley.text().starts_with("frame ") && c.contains(image.center()))
        .map(|(c, _)| *c)
        .expect("the status tag over the frame");
    let fills: Vec<Rect> = shapes
        .iter()
        .filter(|s| s.clip_rect == area)
        .filter_map(|s| match &s.shape {
            Shape::Rect(r) if r.fill.a() > 0 => Some(r.rect),
            _ => None,
        })
        .collect();
    texts
        .iter()
        .filter(|(c, _)| *c == area)
        .map(|(_, t)| {
            let own = Rect::from_min_size(t.pos, t.galley.size());
            let bg = fills
                .iter()
                .filter(|f| f.expand(0.5).contains_rect(own))
                .min_by(|a, b| a.area().total_cmp(&b.area()))
                .copied()
                .unwrap_or(own);
            (t.galley.text().to_string(), bg.intersect(area))
        })
        .collect()
}

/// No two of the painted tags overlap; returns how many there are.
fn assert_apart(tags: &[(String, Rect)], at: &str) -> usize {
    for (i, (p, a)) in tags.iter().enumerate() {
        for (q, b) in &tags[i + 1..] {
            assert!(
                !a.shrink(0.5).intersects(b.shrink(0.5)),
                "{at}: the tag {p:?} at {a:?} overlaps {q:?} at {b:?}"
            );
        }
    }
    tags.len()
}

/// Every pipeline object's tag drawn on 0-based frame `k` touches its box on screen.
fn assert_bound(h: &Harness<'static, TrafficscopeApp>, k: usize) {
    let c = clip(h);
    let image = c.image_rect.expect("the frame is drawn");
    let scale = image.width() / c.info.width as f32;
    let record = c.store.record(k).expect("analysed");
    for (id, tag) in &c.tags_drawn {
        let Some(o) = record.objects.iter().find(|o| o.id == *id) else {
            continue;
        };
        let b = o.bbox;
        let min = image.min + egui::vec2(b.x as f32, b.y as f32) * scale;
        let anchor = Rect::from_min_size(min, egui::vec2(b.w as f32, b.h as f32) * scale);
        assert!(
            tag.intersects(anchor.expand(0.5)),
            "frame {}: the tag of {id} at {tag:?} is off its box {anchor:?}",
            k + 1
        );
    }
}

/// Seeks to a 0-based frame and lets it be drawn.
fn show(h: &mut Harness<'static, TrafficscopeApp>, k: usize) {
    h.state_mut().command(Command::Time(TimeCommand::Seek(k)));
    h.step();
    shown(h);
    h.run_steps(2);
}

/// The 0-based frames with the most boxes (the pipeline's and the ground truth's) and errors
/// of the evaluation, the `n` most crowded first.
fn crowded_frames(h: &Harness<'static, TrafficscopeApp>, n: usize) -> Vec<usize> {
    let c = clip(h);
    let issues = h.state().eval.issues.as_ref().map(|(_, i)| i.clone());
    let mut frames: Vec<(usize, usize)> = (0..c.info.frame_count)
        .filter_map(|k| {
            let r = c.store.record(k)?;
            let gt = c.ground_truth.as_ref().map_or(0, |g| {
                g.objects
                    .iter()
                    .filter(|o| o.box_at(k + 1).is_some())
                    .count()
            });
            let errors = issues
                .iter()
                .flatten()
                .find(|i| i.frame == k + 1)
                .map_or(0, |i| {
                    i.false_positives.len()
                        + i.misses.len()
                        + i.wrong_class.len()
                        + i.id_switches.len()
                });
            Some((k, r.objects.len() + gt + errors))
        })
        .collect();
    frames.sort_by_key(|&(k, n)| (std::cmp::Reverse(n), k));
    frames.into_iter().take(n).map(|(k, _)| k).collect()
}

/// The bundled clip at 1280×800 with the evaluation panel open (the frame view about 450
/// points wide): on its most crowded frames no painted tag overlaps another.
#[test]
fn with_the_evaluation_open_no_painted_tag_overlaps_another() {
    let mut h = bundled_harness((1280.0, 800.0));
    analysed(&mut h);
    h.key_press(Key::E);
    h.run_steps(3);
    assert!(h.state().eval.issues.is_some(), "the evaluation ran");
    let mut most = 0;
    for k in crowded_frames(&h, usize::MAX) {
        show(&mut h, k);
        most = most.max(assert_apart(&painted_tags(&h), &format!("frame {}", k + 1)));
        assert_bound(&h, k);
    }
    assert!(most >= 4, "the most crowded frame shows {most} tags");
}

/// Another tracker's results over the pipeline's boxes, scored with the evaluation open: no
/// painted tag overlaps another, the results' tags read `R<id>`, and the outlines name the
/// results by the same ids (`FP: R4`, never `track 4`).
#[test]
fn with_results_loaded_tags_stay_apart_and_outlines_name_the_results() {
    let mut h = bundled_harness((1280.0, 800.0));
    analysed(&mut h);
    let dir = tempfile::tempdir().unwrap();
    let path = tracks_as_results(&h, dir.path(), 2.0);
    h.state_mut().command(Command::OpenResults(path));
    h.run_steps(2);
    assert!(
        h.state().error_text().is_none(),
        "{:?}",
        h.state().error_text()
    );
    h.key_press(Key::E);
    h.run_steps(3);
    let (mut outlines, mut most, mut boxes, mut tagged) = (0, 0, 0, 0);
    for k in crowded_frames(&h, usize::MAX) {
        show(&mut h, k);
        let tags = painted_tags(&h);
        most = most.max(assert_apart(&tags, &format!("frame {}", k + 1)));
        let c = clip(&h);
        boxes += c.foreign.as_ref().expect("results").at(k + 1).count();
        tagged += c
            .tags_drawn
            .iter()
            .filter(|(id, _)| *id == RESULT_TAG)
            .count();
        for (t, _) in &tags {
            assert!(!t.contains("track "), "frame {}: {t:?}", k + 1);
            if t.starts_with("FP: ") || t.starts_with("ID switch") || t.starts_with("wrong class") {
                assert!(t.contains('R'), "frame {}: {t:?}", k + 1);
                outlines += 1;
            }
        }
    }
    assert!(outlines > 0, "some outline names a result");
    // Where a tag has no room the outline on its box, or the tag of the track under it, names
    // it; but nearly every result shows its own.
    assert!(
        tagged as f64 >= 0.9 * boxes as f64,
        "{tagged} of {boxes} results' tags shown"
    );
    assert!(most >= 4, "the most crowded frame shows {most} tags");
}

/// The app in label mode on a copy of the bundled clip (its ground truth beside it), analysed;
/// the folder lives as long as the first value.
fn label_mode_harness() -> (tempfile::TempDir, Harness<'static, TrafficscopeApp>) {
    let (dir, source) = super::support::clip_in_tempdir();
    let mut h = app_harness(
        (1280.0, 800.0),
        StartOptions {
            source: Some(source),
            label_mode: true,
            ..Default::default()
        },
    );
    analysed(&mut h);
    (dir, h)
}

/// Label mode over the bundled clip's ground truth with the evaluation open: the labels' tags
/// are placed like the others, none over another.
#[test]
fn in_label_mode_no_painted_tag_overlaps_another() {
    let (_dir, mut h) = label_mode_harness();
    h.key_press(Key::E);
    h.run_steps(3);
    let mut most = 0;
    for k in crowded_frames(&h, usize::MAX) {
        show(&mut h, k);
        most = most.max(assert_apart(&painted_tags(&h), &format!("frame {}", k + 1)));
    }
    assert!(most >= 4, "the most crowded frame shows {most} tags");
}

/// A crowd like PETS's (two rows of pedestrians walking past each other, a few left out of the
/// ground truth and a few there only in it, for false positives and misses) in a window of
/// 1280×800 with the evaluation open: no painted tag overlaps another, each track's touches
/// its box, and the tags with no room are counted on the status (`N tags hidden`).
#[test]
fn in_a_crowd_tags_stay_apart_and_the_hidden_ones_are_counted() {
    let spec = crowd_scene();
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("frames");
    std::fs::create_dir(&frames).unwrap();
    for k in 0..spec.frames {
        let m = spec.frame(k);
        let name = frames.join(format!("in{:06}.png", k + 1));
        assert!(opencv::imgcodecs::imwrite(
            name.to_str().unwrap(),
            &m.as_mat().unwrap(),
            &opencv::core::Vector::new()
        )
        .unwrap());
    }
    // The ground truth (MOTChallenge 2015, pedestrians): every third walker left out, and two
    // boxes where nobody walks.
    let mut gt = String::new();
    for k in 0..spec.frames {
        for (i, b) in spec.truth(k) {
            if i % 3 != 2 {
                let _ = writeln!(
                    gt,
                    "{},{},{},{},{},{},1,-1,-1,-1",
                    k + 1,
                    i + 1,
                    b.x,
                    b.y,
                    b.w,
                    b.h
                );
            }
        }
        for (j, x) in [(90, 30.0), (91, 250.0)] {
            let _ = writeln!(gt, "{},{j},{x},200,14,34,1,-1,-1,-1", k + 1);
        }
    }
    let gt_path = dir.path().join("gt.txt");
    std::fs::write(&gt_path, gt).unwrap();
    let mut h = app_harness(
        (1280.0, 800.0),
        StartOptions {
            source: Some(frames),
            ground_truth: Some(gt_path),
            gt_class: Some(trafficscope::class::Class::Pedestrian),
            ..Default::default()
        },
    );
    analysed(&mut h);
    assert!(
        clip(&h).ground_truth.is_some(),
        "{:?}",
        h.state().error_text()
    );
    h.key_press(Key::E);
    h.run_steps(3);
    let (mut hidden, mut most) = (false, 0);
    for k in crowded_frames(&h, usize::MAX) {
        show(&mut h, k);
        let tags = painted_tags(&h);
        most = most.max(assert_apart(&tags, &format!("frame {}", k + 1)));
        assert_bound(&h, k);
        hidden |= tags.iter().any(|(t, _)| t.contains(" tags hidden"));
    }
    assert!(
        hidden,
        "in the crowd some tags have no room, and the status says how many"
    );
}

/// Two rows of pedestrians (14×34) walking in opposite directions, close together.
fn crowd_scene() -> SceneSpec {
    let mut objects = Vec::new();
    for i in 0..8 {
        objects.push(SynthObject {
            x: 10.0 + 22.0 * i as f64,
            y: 60.0 + 6.0 * (i % 3) as f64,
            w: 14.0,
            h: 34.0,
            vx: 1.6,
            vy: 0.0,
            start_frame: 0,
            end_frame: 160,
            color: [30 + 25 * i as u8, 40, 220 - 20 * i as u8],
        });
        objects.push(SynthObject {
            x: 300.0 - 22.0 * i as f64,
            y: 104.0 + 6.0 * (i % 2) as f64,
            w: 14.0,
            h: 34.0,
            vx: -1.6,
            vy: 0.0,
            start_frame: 0,
            end_frame: 160,
            color: [220 - 20 * i as u8, 200, 30 + 25 * i as u8],
        });
    }
    SceneSpec {
        width: 320,
        height: 240,
        frames: 160,
        objects,
        noise: 3,
        seed: 32,
        jerk: None,
    }
}

/// PETS 2009 S2.L1 (`../shared/data`, skipped where it is not) with its ground truth in a
/// window of 1280×800, the evaluation open (the frame view about 450 points wide): on the most
/// crowded frames no painted tag overlaps another and each track's touches its box.
#[test]
fn on_pets_with_the_evaluation_open_tags_stay_apart() {
    let Some(data) = super::support::shared_data("pets2009-s2l1") else {
        return;
    };
    let mut h = app_harness(
        (1280.0, 800.0),
        StartOptions {
            source: Some(data.join("vtest.avi")),
            ground_truth: Some(data.join("gt.txt")),
            gt_class: Some(trafficscope::class::Class::Pedestrian),
            ..Default::default()
        },
    );
    analysed(&mut h);
    h.key_press(Key::E);
    h.run_steps(3);
    let width = clip(&h).image_rect.expect("drawn").width();
    assert!(width < 600.0, "the frame view is small: {width}");
    let mut most = 0;
    for k in crowded_frames(&h, 40) {
        show(&mut h, k);
        most = most.max(assert_apart(&painted_tags(&h), &format!("frame {}", k + 1)));
        assert_bound(&h, k);
    }
    assert!(most >= 8, "the most crowded frame shows {most} tags");
}

/// The selected label's tag is shown, just outside its handles (which no tag may cover): with
/// every spot touching a narrow box over a handle, a person's selected box had no tag.
#[test]
fn the_selected_labels_tag_is_shown_beside_its_handles() {
    let (_dir, mut h) = label_mode_harness();
    // A person-sized box on the grass, drawn (and so selected).
    super::support::drag_pixels(&mut h, (40.0, 200.0), (48.0, 225.0));
    let id = h
        .state()
        .labelling
        .selected
        .expect("the box drawn is selected");
    h.hover_at(egui::Pos2::new(5.0, 790.0));
    h.run_steps(2);
    let tags = painted_tags(&h);
    assert!(
        tags.iter().any(|(t, _)| t.starts_with(&format!("G{id} "))),
        "no tag for the selected G{id}: {tags:?}"
    );
    assert_apart(&tags, "with a label selected");
}

/// Zoomed in on one car, the boxes out of the view are not counted as tags left out for want of
/// room: the status said "10 tags hidden: point at a box" with one car and its tag in sight.
#[test]
fn boxes_out_of_the_zoomed_view_are_not_counted_as_hidden_tags() {
    let mut h = bundled_harness((1100.0, 720.0));
    analysed(&mut h);
    // A frame with several cars.
    let k = (0..clip(&h).store.records.len())
        .max_by_key(|&k| clip(&h).store.records[k].objects.len())
        .unwrap();
    let n = clip(&h).store.records[k].objects.len();
    assert!(n >= 3, "{n} cars in frame {}", k + 1);
    show(&mut h, k);
    let image = clip(&h).image_rect.expect("drawn");
    let fit = image.width() / clip(&h).info.width as f32;
    // Zoom 8 centred on the first car's box.
    let b = clip(&h).store.records[k].objects[0].bbox;
    let (w, hh) = (clip(&h).info.width as f32, clip(&h).info.height as f32);
    let zoom = 8.0;
    let (cx, cy) = (b.x + b.w / 2.0, b.y + b.h / 2.0);
    let scale = fit * zoom;
    h.state_mut().clip.as_mut().unwrap().view = crate::app::clip::ViewTransform {
        zoom,
        pan: egui::Vec2::new(
            (w / 2.0 - cx as f32) * scale,
            (hh / 2.0 - cy as f32) * scale,
        ),
    };
    h.run_steps(3);
    // The texts painted: the status ("frame N…") and the car's tag.
    let texts: Vec<String> = h
        .output()
        .shapes
        .iter()
        .filter_map(|s| match &s.shape {
            Shape::Text(t) => Some(t.galley.text().to_string()),
            _ => None,
        })
        .collect();
    // The view's status ("frame 187", not the timeline's "frame 187 / 700").
    let status = texts
        .iter()
        .find(|t| t.starts_with("frame ") && !t.contains(" / "))
        .cloned()
        .expect("the status");
    assert!(
        texts.iter().any(|t| t.contains(" car")),
        "the car's tag: {texts:?}"
    );
    assert!(!status.contains("hidden"), "{status:?}");
}
