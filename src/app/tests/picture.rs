//! View adjustments: brightness, contrast and gamma change the picture on screen, not the
//! analysis; the View menu resets them.

use super::support::{analysed, bundled, clip, shown};
use crate::app::*;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use trafficscope::viewer::adjust::ViewAdjust;

/// Mean grey level of the rendered frame (the middle of the drawn image).
fn mean_level(h: &mut Harness<'static, TrafficscopeApp>) -> f64 {
    let r = clip(h).image_rect.expect("the frame is drawn").shrink(20.0);
    let img = h.render().expect("rendered");
    let ppp = h.ctx.pixels_per_point();
    let (mut sum, mut n) = (0.0, 0.0);
    for y in (r.top() * ppp) as u32..(r.bottom() * ppp) as u32 {
        for x in (r.left() * ppp) as u32..(r.right() * ppp) as u32 {
            let p = img.get_pixel(x, y);
            sum += (f64::from(p[0]) + f64::from(p[1]) + f64::from(p[2])) / 3.0;
            n += 1.0;
        }
    }
    sum / n
}

#[test]
fn brightness_contrast_and_gamma_change_the_view_only() {
    let mut h = Harness::builder()
        .with_size(egui::Vec2::new(760.0, 520.0))
        .wgpu()
        .build_eframe(|cc| {
            TrafficscopeApp::new(
                cc,
                StartOptions {
                    source: Some(bundled()),
                    params: Some(trafficscope::Params::paper()),
                    frame_no: Some(100),
                    fresh_settings: true,
                    ..Default::default()
                },
            )
        });
    analysed(&mut h);
    shown(&mut h);
    {
        let o = &mut h.state_mut().settings.overlays;
        (o.mask, o.boxes, o.trajectories, o.links) = (false, false, false, false);
        h.state_mut().settings.show_side_panel = false;
    }
    h.run_steps(3);
    let plain = mean_level(&mut h);
    let generation = clip(&h).generation;
    let detections: usize = clip(&h)
        .store
        .records
        .iter()
        .map(|r| r.detections.len())
        .sum();
    let set = |h: &mut Harness<'static, TrafficscopeApp>, a: ViewAdjust| {
        h.state_mut().settings.overlays.picture = a;
        h.run_steps(3);
    };
    set(
        &mut h,
        ViewAdjust {
            brightness: 0.25,
            ..Default::default()
        },
    );
    let bright = mean_level(&mut h);
    assert!(bright > plain + 40.0, "{plain} -> {bright}");
    set(
        &mut h,
        ViewAdjust {
            gamma: 2.0,
            ..Default::default()
        },
    );
    let gamma = mean_level(&mut h);
    assert!(gamma > plain + 20.0, "{plain} -> {gamma}");
    set(
        &mut h,
        ViewAdjust {
            contrast: 0.3,
            ..Default::default()
        },
    );
    let flat = mean_level(&mut h);
    // Levels pulled towards mid-grey.
    assert!(
        (flat - 128.0).abs() < (plain - 128.0).abs(),
        "{plain} -> {flat}"
    );
    // The analysis is what it was: no re-run, the same detections.
    assert_eq!(clip(&h).generation, generation);
    let after: usize = clip(&h)
        .store
        .records
        .iter()
        .map(|r| r.detections.len())
        .sum();
    assert_eq!(after, detections);
    // View → Reset picture.
    h.get_by_label("View").click();
    h.run_steps(2);
    h.get_by_label("Reset picture").click();
    h.run_steps(3);
    assert!(h.state().settings.overlays.picture.is_identity());
    let back = mean_level(&mut h);
    assert!((back - plain).abs() < 1.0, "{plain} vs {back}");
}
