//! Regions of interest in the app: a drawn region re-runs detection only, and nothing outside
//! it is detected; bad region files are refused with a message.

use super::support::{analysed, bundled_harness, clip};
use crate::app::regions::RegionCmd;
use crate::app::Command;

#[test]
fn a_region_re_runs_detection_and_keeps_only_what_lies_inside() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = bundled_harness((1200.0, 800.0));
    analysed(&mut h);
    let before: usize = clip(&h)
        .store
        .records
        .iter()
        .map(|r| r.detections.len())
        .sum();
    assert!(before > 100, "{before}");
    // Exclude all but the top 60 rows (the far end of the road).
    h.state_mut()
        .command(Command::Regions(RegionCmd::SetExclude(true)));
    h.state_mut().command(Command::Regions(RegionCmd::Add {
        a: (0.0, 60.0),
        b: (320.0, 240.0),
    }));
    h.run_steps(2);
    assert!(h
        .state()
        .regions
        .message
        .as_deref()
        .unwrap_or("")
        .contains("exclude1"));
    analysed(&mut h);
    let c = clip(&h);
    let ran = c.store.ran.unwrap_or_default();
    assert_eq!(ran.background, 0, "detection only: {ran:?}");
    assert!(ran.detection > 0, "{ran:?}");
    let after: usize = c.store.records.iter().map(|r| r.detections.len()).sum();
    assert!(after < before, "{after} vs {before}");
    for r in &c.store.records {
        for d in &r.detections {
            // At least half of its pixels above row 60: its top is above it.
            assert!(d.bbox.y < 60.0, "frame {}: {:?}", r.frame_idx + 1, d.bbox);
        }
    }
    // Saved as a polygons file that `track --roi` reads; a bad file is refused.
    let saved = dir.path().join("roi.json");
    h.state_mut()
        .command(Command::Regions(RegionCmd::Save(saved.clone())));
    h.run_steps(2);
    let back = trafficscope::pipeline::Roi::load(&saved, 320, 240).unwrap();
    assert_eq!(back.area(), 320 * 60);
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, r#"{"include": [{"points": [[0, 0], [5, 5]]}]}"#).unwrap();
    h.state_mut()
        .command(Command::Regions(RegionCmd::Load(bad)));
    h.run_steps(2);
    let m = h.state().regions.message.clone().unwrap_or_default();
    assert!(m.contains("at least 3"), "{m}");
    assert_eq!(h.state().regions.file.exclude.len(), 1);
}
