#!/usr/bin/env bash
# Sets everything up, builds Trafficscope (release) and opens the app on the bundled clip.
# Extra arguments go to the binary, e.g. scripts/run.sh track clip.mp4 --out out
# Without a display (no DISPLAY or WAYLAND_DISPLAY), it runs the main job on the command line
# instead: `track` on the bundled clip, into ./trafficscope-out.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release --quiet
if [ $# -eq 0 ] && [ -z "${DISPLAY:-}" ] && [ -z "${WAYLAND_DISPLAY:-}" ]; then
  echo "run: no display here, so no window: tracking the bundled clip instead (see README for the app)" >&2
  exec target/release/trafficscope track --out trafficscope-out --masks
fi
exec target/release/trafficscope "$@"
