//! Experiments over whole analyses: A/B comparison of two parameter sets ([`compare`]),
//! parameter sweeps ([`sweep`]), searches for the best parameters ([`tune`]) and stage timings
//! ([`bench`]).

pub mod bench;
pub mod compare;
pub mod sweep;
pub mod tune;
