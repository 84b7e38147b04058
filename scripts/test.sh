#!/usr/bin/env bash
# Sets everything up and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo test --all-targets "$@"
# No unwrap/expect on anything input can reach (src/lib.rs turns the lints on for the library).
cargo clippy --version >/dev/null 2>&1 || rustup component add clippy >/dev/null 2>&1 || true
if cargo clippy --version >/dev/null 2>&1; then
  cargo clippy --lib -- -D clippy::unwrap_used -D clippy::expect_used
else
  echo "test.sh: clippy is not installed; the unwrap_used check was skipped" >&2
fi
