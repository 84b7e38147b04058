//! What the serialisation of [`Params`](super::Params) leaves out: the default of each key
//! beyond the paper and the test that skips it while it keeps the paper's value (so that the
//! paper's outputs stay byte-identical).

pub(super) fn one() -> u32 {
    1
}
pub(super) fn is_one(v: &u32) -> bool {
    *v == 1
}
pub(super) fn is_zero_f(v: &f64) -> bool {
    *v == 0.0
}
pub(super) fn is_zero_u(v: &u32) -> bool {
    *v == 0
}
pub(super) fn default_reid_max_distance() -> f64 {
    0.35
}
pub(super) fn is_default_reid(v: &f64) -> bool {
    *v == default_reid_max_distance()
}

pub(super) fn is_false(b: &bool) -> bool {
    !*b
}

/// The values of the parameters beyond the paper that keep the paper's method (what they
/// deserialise to when left out).
pub(super) mod off {
    macro_rules! value {
        ($name:ident, $is:ident, $v:expr) => {
            pub fn $name() -> f64 {
                $v
            }
            pub fn $is(v: &f64) -> bool {
                *v == $v
            }
        };
    }
    value!(shadow_min_brightness, is_shadow_min_brightness, 0.5);
    value!(shadow_max_brightness, is_shadow_max_brightness, 0.9);
    value!(shadow_max_chroma, is_shadow_max_chroma, 0.05);
    pub fn scale_reference_width() -> u32 {
        320
    }
    pub fn is_scale_reference_width(v: &u32) -> bool {
        *v == 320
    }
    pub fn scale_reference_height() -> u32 {
        240
    }
    pub fn is_scale_reference_height(v: &u32) -> bool {
        *v == 240
    }
}
