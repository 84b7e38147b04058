//! The project's ground-truth JSON. (The body is in `fuzz/bodies.rs`, shared with `tests/all/fuzz_corpus.rs`.)
#![no_main]
#[path = "../bodies.rs"]
mod bodies;

libfuzzer_sys::fuzz_target!(|data: &[u8]| bodies::json(data));
