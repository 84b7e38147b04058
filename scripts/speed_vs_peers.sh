#!/usr/bin/env bash
# Side-by-side speed of `trafficscope track` and the OpenCV peer (../shared/peers/opencv_peer.py)
# on the same clip in one run: the figures of the README's "Speed" table.
#
#   scripts/speed_vs_peers.sh [CLIP] [RUNS]     default: ../shared/data/pets2009-s2l1/vtest.avi, 3
#
# Each command runs RUNS times, interleaved (track, decode, mog2, track, decode, mog2, ...), and
# the median fps is reported; the NumPy `paper` peer runs once (about a minute). Needs a release
# build (cargo build --release) and `pip install opencv-python-headless numpy`.
set -euo pipefail
cd "$(dirname "$0")/.."
CLIP=${1:-../shared/data/pets2009-s2l1/vtest.avi}
RUNS=${2:-3}
PEER=${PEER:-../shared/peers/opencv_peer.py}
BIN=target/release/trafficscope
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
fps_track() { "$BIN" track "$CLIP" --out "$OUT/t" -q 2>&1 | sed -n 's/.*(\([0-9.]*\) fps).*/\1/p'; }
fps_peer() { python3 "$PEER" "$1" "$CLIP" | sed -n 's/.*"fps": \([0-9.]*\).*/\1/p'; }
median() { sort -n | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
: > "$OUT/track"; : > "$OUT/decode"; : > "$OUT/mog2"
for _ in $(seq "$RUNS"); do
  fps_track >> "$OUT/track"
  fps_peer decode >> "$OUT/decode"
  fps_peer mog2 >> "$OUT/mog2"
done
T=$(median < "$OUT/track"); D=$(median < "$OUT/decode"); M=$(median < "$OUT/mog2")
P=$(fps_peer paper)
echo "clip: $CLIP ($RUNS runs each, median fps; paper peer once)"
echo "track fps:       $T   (all runs: $(tr '\n' ' ' < "$OUT/track"))"
echo "peer decode fps: $D   (all runs: $(tr '\n' ' ' < "$OUT/decode"))"
echo "peer mog2 fps:   $M   (all runs: $(tr '\n' ' ' < "$OUT/mog2"))"
echo "peer paper fps:  $P"
awk -v t="$T" -v d="$D" -v m="$M" -v p="$P" 'BEGIN {
  printf "track / mog2   = %.2f  (target >= 6)\n", t / m;
  printf "track / paper  = %.1f  (target >= 30)\n", t / p;
  printf "track / decode = %.2f  (target >= 0.4)\n", t / d }'
