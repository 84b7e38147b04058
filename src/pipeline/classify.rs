//! Recognition by bounding-box aspect ratio (§5), scale invariant.
//!
//! Height < `car_max_ratio`·width → car; height > `pedestrian_min_ratio`·width → pedestrian;
//! otherwise → bike. The paper decides once, from the object's box when it is first detected.

use crate::class::Class;
use crate::params::Params;
use crate::pipeline::BBox;

/// The class of a box of this width and height.
pub fn classify(bbox: &BBox, params: &Params) -> Class {
    if bbox.h < params.car_max_ratio * bbox.w {
        Class::Car
    } else if bbox.h > params.pedestrian_min_ratio * bbox.w {
        Class::Pedestrian
    } else {
        Class::Bike
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aspect_ratio_rule_at_the_paper_thresholds() {
        let p = Params::default();
        let b = |w, h| BBox::new(0.0, 0.0, w, h);
        assert_eq!(classify(&b(40.0, 20.0), &p), Class::Car);
        assert_eq!(classify(&b(10.0, 11.9), &p), Class::Car);
        assert_eq!(classify(&b(10.0, 12.0), &p), Class::Bike); // 12 is not < 12
        assert_eq!(classify(&b(10.0, 15.0), &p), Class::Bike); // 15 is not > 15
        assert_eq!(classify(&b(10.0, 15.1), &p), Class::Pedestrian);
        // Scale invariant.
        assert_eq!(classify(&b(100.0, 300.0), &p), classify(&b(1.0, 3.0), &p));
    }
}
