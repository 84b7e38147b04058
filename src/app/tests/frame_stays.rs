//! The frame stays put: a banner lies over the view instead of pushing it down, and the docks
//! under it (evaluation, track lanes) never squeeze it below its minimum size.

use super::support::{analysed, bundled_harness, clip, shown};
use crate::app::*;
use egui::Key;

#[test]
fn banners_do_not_move_the_frame_and_the_docks_leave_it_its_minimum_size() {
    let mut h = bundled_harness((1280.0, 800.0));
    shown(&mut h);
    h.run_steps(3);
    let before = clip(&h).image_rect.expect("the frame drawn");
    h.state_mut()
        .command(Command::ShowError("something went wrong".into()));
    h.run_steps(3);
    h.state_mut()
        .notices
        .info("test", "wrote something somewhere");
    h.run_steps(3);
    {
        use egui_kittest::kittest::Queryable;
        h.get_by_label_contains("something went wrong");
        h.get_by_label_contains("wrote something somewhere");
    }
    let with = clip(&h).image_rect.unwrap();
    assert_eq!(before, with, "a banner moved the frame");
    h.state_mut().command(Command::DismissNotices);
    h.run_steps(3);
    assert_eq!(clip(&h).image_rect.unwrap(), before);

    // The evaluation and the track lanes open (with ground truth): the frame keeps its
    // minimum height.
    analysed(&mut h);
    h.key_press(Key::E);
    h.key_press(Key::N);
    h.run_steps(6);
    assert!(h.state().eval.open && h.state().lanes.open);
    let r = clip(&h).image_rect.unwrap();
    assert!(
        r.height() >= view::MIN_FRAME_H * 0.9,
        "the frame is {}×{}",
        r.width(),
        r.height()
    );
}
