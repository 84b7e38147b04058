//! Experiments over whole analyses: A/B comparison of two parameter sets ([`compare`]),
//! parameter sweeps ([`sweep`]) and stage timings ([`bench`]).

pub mod bench;
pub mod compare;
pub mod sweep;
