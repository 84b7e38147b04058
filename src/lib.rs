//! Trafficscope: the method of Bansal & Mullur, "Vehicle Detection & Tracking", as a library.
//!
//! Adaptive background subtraction → morphology → connected components → Kalman tracking →
//! aspect-ratio recognition → counting, plus ground truth and evaluation. Nothing here knows
//! about a user interface: the GUI and the CLI are thin layers over these modules.
//!
//! # Conventions
//! - Frame numbers shown to users and written to files are **1-based** (as in MOTChallenge and
//!   CDnet). Inside the library, `frame_idx` values are 0-based; `frame_no` values are 1-based.
//! - Pixel coordinates: x to the right, y down, origin at the top-left corner of the image.
//! - Colour images are 8-bit BGR, interleaved (OpenCV's order).
//! - No `unwrap`/`expect` on anything input can reach: clippy's `unwrap_used` and `expect_used`
//!   are on for the library (tests may unwrap). Check with `cargo clippy --lib -- -D warnings`.

#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]
// Inside an `unsafe fn` (the AVX2 kernels), each unsafe operation is in an `unsafe` block with
// the reason it holds; each `unsafe fn` says in `# Safety` what its caller must guarantee.
#![deny(unsafe_op_in_unsafe_fn, clippy::undocumented_unsafe_blocks)]

// In the order data flows: shared types, then video → pipeline → analysis → ground truth and
// evaluation → experiments → labelling → viewer.
pub mod class;
pub mod error;
pub mod files;
pub mod geometry;
pub mod image;
pub mod params;

pub mod video;

pub mod pipeline;

pub mod analysis;

pub mod eval;
pub mod ground_truth;

pub mod experiment;

pub mod labelling;

pub mod viewer;

pub use error::{Error, Result};
pub use params::Params;
