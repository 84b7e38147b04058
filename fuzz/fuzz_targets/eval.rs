//! The evaluation on parsed MOT ground truth and predictions, over a frame window. (The body is in `fuzz/bodies.rs`, shared with `tests/all/fuzz_corpus.rs`.)
#![no_main]
#[path = "../bodies.rs"]
mod bodies;

libfuzzer_sys::fuzz_target!(|data: &[u8]| bodies::eval(data));
