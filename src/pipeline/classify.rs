//! Recognition by bounding-box aspect ratio (§5), scale invariant.
//!
//! Height < `car_max_ratio`·width → car; height > `pedestrian_min_ratio`·width → pedestrian;
//! otherwise → bike. The paper decides once, from the object's box when it is first detected.

use crate::class::Class;
use crate::params::{Params, Resolved};
use crate::pipeline::BBox;

/// The class of a box of this width and height (its aspect ratio: the same at any frame size).
pub fn classify(bbox: &BBox, params: &Params) -> Class {
    if bbox.h < params.car_max_ratio * bbox.w {
        Class::Car
    } else if bbox.h > params.pedestrian_min_ratio * bbox.w {
        Class::Pedestrian
    } else {
        Class::Bike
    }
}

/// The shape of one detection: aspect ratio h/w and area in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    pub ratio: f64,
    pub area: u32,
}

impl Shape {
    pub fn of(bbox: &BBox, area: u32) -> Self {
        Self {
            ratio: bbox.h / bbox.w.max(1e-9),
            area,
        }
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// Recognition over time (beyond the paper, its §8): once an object has `classify_after`
/// detections, its class is decided from the median aspect ratio of all of them (and, with
/// `car_min_area`, a median area that large makes it a car); before that, and when
/// `classify_after` is 0, `None` (the paper's first-box rule stands). `car_min_area` is in the
/// frame's pixels: the parameters are resolved at its size.
pub fn classify_over_time(shapes: &[Shape], params: &Resolved) -> Option<Class> {
    let n = params.classify_after as usize;
    if n == 0 || shapes.len() < n {
        return None;
    }
    let ratio = median(shapes.iter().map(|s| s.ratio).collect());
    let area = median(shapes.iter().map(|s| f64::from(s.area)).collect());
    if params.car_min_area > 0 && area >= f64::from(params.car_min_area) {
        return Some(Class::Car);
    }
    Some(if ratio < params.car_max_ratio {
        Class::Car
    } else if ratio > params.pedestrian_min_ratio {
        Class::Pedestrian
    } else {
        Class::Bike
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aspect_ratio_rule_at_the_paper_thresholds() {
        let p = Params::paper();
        let b = |w, h| BBox::new(0.0, 0.0, w, h);
        assert_eq!(classify(&b(40.0, 20.0), &p), Class::Car);
        assert_eq!(classify(&b(10.0, 11.9), &p), Class::Car);
        assert_eq!(classify(&b(10.0, 12.0), &p), Class::Bike); // 12 is not < 12
        assert_eq!(classify(&b(10.0, 15.0), &p), Class::Bike); // 15 is not > 15
        assert_eq!(classify(&b(10.0, 15.1), &p), Class::Pedestrian);
        // Scale invariant.
        assert_eq!(classify(&b(100.0, 300.0), &p), classify(&b(1.0, 3.0), &p));
    }

    #[test]
    fn over_time_the_median_shape_decides() {
        let p = Params {
            classify_after: 3,
            ..Params::paper()
        }
        .at_frame_size(320, 240);
        let tall = Shape {
            ratio: 2.5,
            area: 400,
        };
        let wide = Shape {
            ratio: 0.6,
            area: 400,
        };
        // An object entering the frame: its first box is wide, then it shows its true shape.
        assert_eq!(
            classify_over_time(&[wide, tall], &p),
            None,
            "not yet 3 detections"
        );
        assert_eq!(
            classify_over_time(&[wide, tall, tall], &p),
            Some(Class::Pedestrian)
        );
        assert_eq!(
            classify_over_time(&[wide, wide, tall], &p),
            Some(Class::Car)
        );
        assert_eq!(
            classify_over_time(&[tall; 5], &Params::paper().at_frame_size(320, 240)),
            None,
            "0 keeps the paper's rule"
        );
        let prior = Params {
            classify_after: 3,
            car_min_area: 1000,
            ..Params::paper()
        }
        .at_frame_size(320, 240);
        let big_tall = Shape {
            ratio: 2.5,
            area: 5000,
        };
        assert_eq!(classify_over_time(&[big_tall; 3], &prior), Some(Class::Car));
    }
}
