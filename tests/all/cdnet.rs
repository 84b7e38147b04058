//! Regression on real data: the CDnet F-measure of the pipeline's masks on the highway video,
//! frames 470–700 (CDnet's temporal ROI starts at 470; this copy has 700 frames).

use std::path::Path;
use trafficscope::eval::pixel::PixelCounts;
use trafficscope::{video, Params};

/// Measured 0.877 with the defaults (see README); the floor leaves room for float noise only.
const F_MEASURE_FLOOR: f64 = 0.87;

#[test]
fn highway_f_measure_above_the_floor() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/cdnet-highway");
    if !data.exists() {
        assert!(
            std::env::var_os("CI").is_none(),
            "{} is missing on CI",
            data.display()
        );
        eprintln!("skipped: {} is not here", data.display());
        return;
    }
    let source = video::open(&data.join("input")).unwrap();
    let roi = opencv::imgcodecs::imread(
        data.join("ROI.bmp").to_str().unwrap(),
        opencv::imgcodecs::IMREAD_GRAYSCALE,
    )
    .unwrap();
    use opencv::prelude::*;
    let roi = roi.data_bytes().unwrap().to_vec();
    let mut counts = PixelCounts::default();
    let mut scored = 0;
    trafficscope::analysis::run::run(source, &Params::paper(), None, |r| {
        let k = r.frame_idx + 1;
        if (470..=700).contains(&k) {
            let gt_path = data.join(format!("groundtruth/gt{k:06}.png"));
            let gt = opencv::imgcodecs::imread(
                gt_path.to_str().unwrap(),
                opencv::imgcodecs::IMREAD_GRAYSCALE,
            )
            .unwrap();
            counts.add_frame(&r.mask.data, gt.data_bytes().unwrap(), Some(&roi));
            scored += 1;
        }
        Ok(())
    })
    .unwrap();
    assert_eq!(scored, 231);
    let s = counts.scores();
    eprintln!(
        "highway 470–700: F {:.4}, precision {:.4}, recall {:.4}, PWC {:.3}",
        s.f_measure, s.precision, s.recall, s.pwc
    );
    assert!(
        s.f_measure >= F_MEASURE_FLOOR,
        "F-measure {:.4} fell below {F_MEASURE_FLOOR}",
        s.f_measure
    );
}
