//! Many clips in one run (`trafficscope batch`): which clips a folder or a manifest names
//! ([`clips`]), each clip's output folder with its completion marker and the fingerprint of its
//! inputs ([`marker`]), the summary of all clips ([`summary`]), and a batch's outputs read back
//! for review ([`review`]: the app's review queue).
//!
//! The per-clip work is `track`'s; what lives here is the policy around it: the clips in a
//! stable order, every N-th of them for a shard ([`Shard`]), a folder name per clip that is
//! unique in the batch, when a clip's outputs are complete and up to date (`done.json` with
//! the same fingerprint), and a folder that only appears complete once everything in it is
//! written (it is written beside its place and renamed into it, `done.json` last).

pub mod clips;
pub mod marker;
pub mod review;
pub mod summary;

pub use clips::{Clip, Shard};
pub use marker::{ClipResult, Done, Failed, Fingerprint, RunFiles, State};
