#!/usr/bin/env bash
# Sets everything up and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
# Each step, and how long it took (on stderr: what a slow CI run spent its time on).
step() {
    local start=$SECONDS
    "$@"
    echo "test.sh: $* — $((SECONDS - start)) s" >&2
}
# Formatting first: it takes a second, so a formatting break fails before the long build.
cargo fmt --version >/dev/null 2>&1 || rustup component add rustfmt
step cargo fmt --all -- --check
step scripts/setup.sh
step cargo test --all-targets "$@"
# Doc-tests: `--all-targets` builds and runs every target but not the documentation's examples.
step cargo test --doc "$@"
# The library has no GUI: it builds without the `gui` feature (no egui, eframe, wgpu, rfd).
step cargo check --lib --no-default-features
# The layout: no file over 700 lines outside tests, no function over 120, no import cycle.
step python3 scripts/layout_check.py
step python3 scripts/import_cycles.py
# Every target (app, CLI, tests, examples, benches): no clippy warning at all. This includes
# no unwrap/expect on anything input can reach: src/lib.rs denies both in the library outside
# its tests, so the library's own check here fails on one.
cargo clippy --version >/dev/null 2>&1 || rustup component add clippy
step cargo clippy --all-targets -- -D warnings
echo "test.sh: all passed in $SECONDS s" >&2
