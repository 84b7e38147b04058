//! Experiments over whole analyses: A/B comparison of two parameter sets ([`compare`]),
//! parameter sweeps ([`sweep`]), searches for the best parameters ([`tune`]) and stage timings
//! ([`bench`]), and many clips in one run ([`batch`]).

pub mod batch;
pub mod bench;
pub mod compare;
pub mod sweep;
pub mod tune;
