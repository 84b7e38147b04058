#!/usr/bin/env bash
# Opens the app under Xvfb on a clip and saves a screenshot of the window.
#   scripts/screenshot.sh [SOURCE] [OUT.png] [FRAME] [SECONDS]
# SOURCE defaults to the bundled clip, OUT to screenshot.png, FRAME (1-based) to 250, and the app
# gets SECONDS (default 12) to open and analyse the clip before the picture is taken.
# TUNE=1 opens the parameters panel too.
set -euo pipefail
cd "$(dirname "$0")/.."
SOURCE=${1:-}
OUT=${2:-screenshot.png}
FRAME=${3:-250}
WAIT=${4:-12}
command -v Xvfb >/dev/null || { echo "screenshot: needs Xvfb (apt-get install xvfb)" >&2; exit 1; }
command -v import >/dev/null || { echo "screenshot: needs ImageMagick's import (apt-get install imagemagick)" >&2; exit 1; }
[ -x target/release/trafficscope ] || cargo build --release --quiet
DISP=:$(( 90 + RANDOM % 100 ))
Xvfb "$DISP" -screen 0 1280x800x24 >/dev/null 2>&1 &
XPID=$!
export XDG_RUNTIME_DIR=$(mktemp -d); chmod 700 "$XDG_RUNTIME_DIR"
trap 'kill $APID $XPID 2>/dev/null || true' EXIT
sleep 1
ARGS=(open --frame "$FRAME" ${TUNE:+--tune})
[ -n "$SOURCE" ] && ARGS+=("$SOURCE")
DISPLAY=$DISP target/release/trafficscope "${ARGS[@]}" &
APID=$!
sleep "$WAIT"
DISPLAY=$DISP import -window root "$OUT"
echo "screenshot: wrote $OUT"
