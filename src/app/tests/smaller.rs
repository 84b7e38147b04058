//! The smaller rough edges: fine slider steps on every slider, an exported `lines.json` loaded
//! back as lines, Escape closing a menu, new boxes of the clip's class, the object list's count,
//! the Copy confirmation, settings written every few seconds.

use super::support::{analysed, app_harness, bundled, bundled_harness, clip, shown};
use crate::app::labels::LabelCmd;
use crate::app::lines::LineCmd;
use crate::app::*;
use egui::{Key, Modifiers};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use trafficscope::geometry::BBox;

fn harness() -> Harness<'static, TrafficscopeApp> {
    bundled_harness((1280.0, 800.0))
}

/// Drags `label`'s slider by `dx` points, with Shift held or not; the value after.
fn drag_slider(
    h: &mut Harness<'static, TrafficscopeApp>,
    label: &str,
    dx: f32,
    shift: bool,
) -> f64 {
    let slider = h
        .query_all_by_label(label)
        .nth(1)
        .expect("the slider")
        .rect();
    let start = slider.center();
    if shift {
        h.event(egui::Event::ModifiersChanged(Modifiers::SHIFT));
    }
    h.hover_at(start);
    h.step();
    h.drag_at(start);
    h.step();
    for k in 1..=4 {
        h.hover_at(start + egui::vec2(dx * k as f32 / 4.0, 0.0));
        h.step();
    }
    h.drop_at(start + egui::vec2(dx, 0.0));
    h.step();
    h.event(egui::Event::ModifiersChanged(Modifiers::NONE));
    h.run_steps(2);
    clip(h).params.get(label).unwrap()
}

#[test]
fn shift_drag_moves_an_integer_logarithmic_slider_in_fine_steps() {
    // Tall enough for the detection parameters to show without scrolling.
    let mut h = bundled_harness((1280.0, 1800.0));
    h.key_press(Key::P);
    h.run_steps(3);
    let before = clip(&h).params.get("min_area").unwrap();
    let fine = drag_slider(&mut h, "min_area", 12.0, true);
    let d_fine = (fine - before).abs();
    let coarse = drag_slider(&mut h, "min_area", 12.0, false);
    let d_coarse = (coarse - fine).abs();
    assert!(
        d_fine > 0.0,
        "Shift+drag did nothing: {before} → {fine} (without: {})",
        drag_slider(&mut h, "min_area", 12.0, false)
    );
    assert!(
        d_fine * 4.0 < d_coarse,
        "fine {before} → {fine}, coarse {fine} → {coarse}"
    );
}

#[test]
fn an_exported_lines_json_loads_back_as_lines_and_load_stays_after_the_last_line() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness();
    analysed(&mut h);
    h.state_mut().command(Command::Lines(LineCmd::Add {
        a: (0.0, 120.0),
        b: (320.0, 120.0),
    }));
    h.run_steps(2);
    let lines = h.state().lines.lines.clone();
    let out = dir.path().join("lines.json");
    h.state_mut()
        .command(Command::Lines(LineCmd::Export(out.clone())));
    h.run_steps(2);
    assert!(out.exists());
    h.state_mut().command(Command::Lines(LineCmd::Remove(0)));
    h.run_steps(3);
    assert!(h.state().lines.lines.is_empty());
    // Load… is still there once the last line is gone.
    h.get_by_label("Load…");
    h.state_mut().command(Command::Lines(LineCmd::Load(out)));
    h.run_steps(2);
    assert_eq!(h.state().error_text(), None);
    assert_eq!(h.state().lines.lines, lines);
}

#[test]
fn escape_closes_an_open_menu() {
    let mut h = harness();
    shown(&mut h);
    h.get_by_label("File").click();
    h.run_steps(3);
    assert!(egui::Popup::is_any_open(&h.ctx), "the File menu opened");
    h.key_press(Key::Escape);
    h.run_steps(3);
    assert!(
        !egui::Popup::is_any_open(&h.ctx),
        "Escape left the menu open"
    );
}

#[test]
fn new_boxes_take_the_class_the_pipeline_sees_most_and_the_list_counts_what_it_shows() {
    // The clip alone in a folder: nothing labelled.
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("clip").join("highway.mp4");
    std::fs::create_dir_all(copy.parent().unwrap()).unwrap();
    std::fs::copy(bundled(), &copy).unwrap();
    let mut h = app_harness(
        (1280.0, 800.0),
        StartOptions {
            source: Some(copy),
            label_file: Some(dir.path().join("labels.json")),
            ..Default::default()
        },
    );
    analysed(&mut h);
    // A clip of pedestrians, as far as the pipeline is concerned.
    if let Some(c) = h.state_mut().clip.as_mut() {
        for o in c.store.objects.values_mut() {
            o.class = trafficscope::class::Class::Pedestrian;
        }
    }
    h.state_mut().command(Command::Label(LabelCmd::Draw {
        frame: 5,
        bbox: BBox::new(10.0, 10.0, 20.0, 30.0),
    }));
    h.run_steps(2);
    let l = clip(&h).labels.as_ref().unwrap();
    let o = l.editor.objects().next().unwrap();
    assert_eq!(o.label, trafficscope::ground_truth::Label::Pedestrian);

    // The list filtered to cars (there are none now): the heading says so.
    h.state_mut().object_filter = ClassFilter::Only(trafficscope::class::Class::Car);
    h.run_steps(2);
    let all = clip(&h).panel_store().0.objects.len();
    h.get_by_label(&format!("Objects (0 of {all})"));
    h.get_by_label("None of this kind.");
}

#[test]
fn copying_the_evaluation_table_says_so() {
    let mut h = harness();
    analysed(&mut h);
    h.key_press(Key::E);
    h.run_steps(3);
    h.get_by_label("Copy").click();
    h.run_steps(3);
    let n = h.state().notice_text().unwrap_or_default();
    assert!(n.contains("Copied the evaluation table"), "{n:?}");
}

#[test]
fn settings_are_written_every_few_seconds_not_only_at_quit() {
    let h = harness();
    // eframe calls `save` at this interval: a kill loses at most that much.
    let every = eframe::App::auto_save_interval(h.state());
    assert!(every <= std::time::Duration::from_secs(5), "{every:?}");
}
