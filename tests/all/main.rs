//! The integration tests, in one test binary: each file here is a module (`cli`,
//! `eval_motmetrics`, ...), so OpenCV and the library are linked once instead of once per file.
//! Run one file's tests with `cargo test --test all -- cli::`. The helpers shared with the
//! app's tests stay in `tests/common/` (`src/app/tests/robust.rs` includes one of them).
//!
//! The tests run as threads of one process: none may change process-wide state (environment
//! variables, the current directory, the panic hook); a test that needs another environment runs
//! the binary as a child process with it (`cli`, `crash_safety`).

#[path = "../common/mod.rs"]
mod common;

mod batch;
mod cdnet;
mod cli;
mod convert;
mod counting;
mod crash_safety;
mod cvat_labels;
mod detection;
mod eval_benchmark;
mod eval_cli;
mod eval_matching;
mod eval_motmetrics;
mod eval_trackeval;
mod fuzz_corpus;
mod fuzz_regressions;
mod generalisation;
mod ground_truth_files;
mod groups;
mod memory_limits;
mod presets;
mod rerun;
mod resolution;
mod robustness;
mod stabilize;
mod sweep;
mod synthetic;
mod tracking;
mod tracking_data;
mod tune;
mod video;
