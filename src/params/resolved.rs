//! The parameters resolved at a frame size: what the pipeline's stages read.
//!
//! [`Params`] are the values as given (a file, a preset, the sliders): with `scale_to_frame`
//! their pixel sizes are values at the reference size. A [`Resolved`] is made only by resolving
//! them at a frame's size — [`Params::at_frame_size`] (pixel sizes in that frame's pixels), or
//! [`Params::resolved`] (that, then the changes of the run's scene measure) — and records that
//! size ([`Resolved::frame`]). The stages that need pixel sizes in the frame's pixels take a
//! `&Resolved` ([`crate::pipeline::Tracker::new`], [`crate::pipeline::detect_in`], …), so
//! handing them the values as given does not compile. A `Resolved` reads as the [`Params`] it
//! holds (it dereferences to them) but cannot be resolved again: the resolving methods take
//! the parameters as given by value, which a `Resolved` does not give.
//!
//! ```
//! use trafficscope::params::Params;
//! let r = Params::recommended().at_frame_size(1280, 960);
//! assert_eq!(r.frame(), (1280, 960));
//! // The default preset's sizes hold at 640x480: twice the length, four times the area.
//! assert_eq!(r.min_area, 4 * Params::recommended().min_area);
//! ```
//!
//! Resolving a `Resolved` again (which would scale its sizes twice) does not compile:
//!
//! ```compile_fail,E0507
//! use trafficscope::params::Params;
//! let r = Params::recommended().at_frame_size(1280, 960);
//! let _ = r.at_frame_size(1280, 960);
//! ```
//!
//! ```compile_fail,E0507
//! use trafficscope::params::Params;
//! let r = Params::recommended().resolved(1280, 960);
//! let _ = r.resolved(1280, 960);
//! ```
//!
//! nor does handing the values as given to a stage that needs them resolved:
//!
//! ```compile_fail,E0308
//! use trafficscope::params::Params;
//! let _ = trafficscope::pipeline::Tracker::new(&Params::recommended());
//! ```

use super::Params;

/// Parameters resolved at a frame size (see the module documentation): read-only, with the
/// frame size they hold at.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    pub(super) params: Params,
    pub(super) frame: (usize, usize),
}

impl Resolved {
    /// The frame size (width, height) the parameters were resolved at; `(0, 0)` for the
    /// values as given before any frame was seen (a pipeline's before its first frame).
    pub fn frame(&self) -> (usize, usize) {
        self.frame
    }

    /// A copy at the same frame with values changed by `change`, in the frame's own units:
    /// what `stabilize: auto` decided, the scene probe's smaller blobs and lowered floor. Not
    /// a scaling (nothing here resolves anything again).
    pub(crate) fn changed(&self, change: impl FnOnce(&mut Params)) -> Resolved {
        let mut r = self.clone();
        change(&mut r.params);
        r
    }
}

impl std::ops::Deref for Resolved {
    type Target = Params;

    fn deref(&self) -> &Params {
        &self.params
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::StabilizeKind;

    #[test]
    fn resolving_at_a_size_gives_the_same_values_each_time_and_keeps_the_size() {
        let mut stretched = Params::recommended();
        stretched.scale_reference_width = 320;
        for p in [Params::paper(), Params::recommended(), stretched] {
            for (w, h) in [(320, 240), (768, 576), (1920, 1080), (800, 240)] {
                let once = p.clone().at_frame_size(w, h);
                assert_eq!(once.frame(), (w, h));
                assert_eq!(p.clone().at_frame_size(w, h), once, "{w}x{h}");
                assert_eq!(p.clone().resolved(w, h), p.clone().resolved(w, h));
                // Without a scene measure, resolving is resolving at the frame size.
                assert_eq!(p.clone().resolved(w, h), once, "{w}x{h}");
                // A copy is the same, at the same size.
                assert_eq!(once.clone().frame(), (w, h));
                // A value changed in the frame's units keeps the size and every other value.
                let fixed = once.changed(|p| p.stabilize = StabilizeKind::Affine);
                assert_eq!(fixed.frame(), (w, h));
                assert_eq!(
                    *fixed,
                    Params {
                        stabilize: StabilizeKind::Affine,
                        ..(*once).clone()
                    }
                );
            }
        }
    }
}
