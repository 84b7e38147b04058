#!/usr/bin/env bash
# Sets everything up, builds Trafficscope (release) and runs it on the bundled clip.
# Extra arguments go to the binary, e.g. scripts/run.sh track clip.mp4 --out out
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release --quiet
exec target/release/trafficscope "$@"
