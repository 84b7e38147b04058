#!/usr/bin/env bash
# Side-by-side speed of `trafficscope track` (one row per preset) and the OpenCV peer
# (../shared/peers/opencv_peer.py) on the same clip in one run: the figures of the README's
# "Speed" table.
#
#   scripts/speed_vs_peers.sh [CLIP] [RUNS]     default: ../shared/data/pets2009-s2l1/vtest.avi, 3
#   PRESETS="paper default" scripts/speed_vs_peers.sh     (the presets timed; default: paper default)
#
# Each command runs RUNS times, interleaved (track per preset, decode, mog2, track, ...), and
# the median fps is reported; the NumPy `paper` peer runs once (about a minute). Needs a release
# build (cargo build --release) and `pip install opencv-python-headless numpy`. The machine
# should be otherwise idle: the ratios hold only for figures taken side by side.
set -euo pipefail
cd "$(dirname "$0")/.."
CLIP=${1:-../shared/data/pets2009-s2l1/vtest.avi}
RUNS=${2:-3}
PRESETS=${PRESETS:-paper default}
PEER=${PEER:-../shared/peers/opencv_peer.py}
BIN=target/release/trafficscope
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
fps_track() { "$BIN" track "$CLIP" --out "$OUT/t" --preset "$1" -q 2>&1 | sed -n 's/.*(\([0-9.]*\) fps).*/\1/p'; }
fps_peer() { python3 "$PEER" "$1" "$CLIP" | sed -n 's/.*"fps": \([0-9.]*\).*/\1/p'; }
median() { sort -n | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
: > "$OUT/decode"; : > "$OUT/mog2"
for p in $PRESETS; do : > "$OUT/track_$p"; done
for _ in $(seq "$RUNS"); do
  for p in $PRESETS; do fps_track "$p" >> "$OUT/track_$p"; done
  fps_peer decode >> "$OUT/decode"
  fps_peer mog2 >> "$OUT/mog2"
done
D=$(median < "$OUT/decode"); M=$(median < "$OUT/mog2")
P=$(fps_peer paper)
echo "clip: $CLIP ($RUNS runs each, median fps; paper peer once)"
echo "peer decode fps: $D   (all runs: $(tr '\n' ' ' < "$OUT/decode"))"
echo "peer mog2 fps:   $M   (all runs: $(tr '\n' ' ' < "$OUT/mog2"))"
echo "peer paper fps:  $P"
for p in $PRESETS; do
  T=$(median < "$OUT/track_$p")
  echo "track --preset $p fps: $T   (all runs: $(tr '\n' ' ' < "$OUT/track_$p"))"
  awk -v p="$p" -v t="$T" -v d="$D" -v m="$M" -v q="$P" 'BEGIN {
    printf "  %s: track / decode = %.2f   track / mog2 = %.2f   track / numpy paper = %.1f\n", p, t / d, t / m, t / q }'
done
