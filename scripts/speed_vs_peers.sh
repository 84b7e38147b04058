#!/usr/bin/env bash
# Side-by-side speed of `trafficscope track` (one row per preset) and the OpenCV peer
# (../shared/peers/opencv_peer.py) on the same clip in one run: the figures of the README's
# "Speed" table.
#
#   scripts/speed_vs_peers.sh [CLIP] [RUNS]     default: ../shared/data/pets2009-s2l1/vtest.avi, 3
#   PRESETS="paper default" scripts/speed_vs_peers.sh     (the presets timed; default: paper default)
#   NUMPY=0 scripts/speed_vs_peers.sh                     (without the NumPy peer, about a minute)
#   BASELINE=OLD_BINARY scripts/speed_vs_peers.sh         (also times another build of `track`,
#                                                          per preset, interleaved: before/after)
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
fps_track() { "${2:-$BIN}" track "$CLIP" --out "$OUT/t" --preset "$1" -q 2>&1 | sed -n 's/.*(\([0-9.]*\) fps).*/\1/p'; }
BASELINE=${BASELINE:-}
fps_peer() { python3 "$PEER" "$1" "$CLIP" | sed -n 's/.*"fps": \([0-9.]*\).*/\1/p'; }
median() { sort -n | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
: > "$OUT/decode"; : > "$OUT/mog2"
for p in $PRESETS; do : > "$OUT/track_$p"; : > "$OUT/base_$p"; done
for _ in $(seq "$RUNS"); do
  for p in $PRESETS; do
    fps_track "$p" >> "$OUT/track_$p"
    if [ -n "$BASELINE" ]; then fps_track "$p" "$BASELINE" >> "$OUT/base_$p"; fi
  done
  fps_peer decode >> "$OUT/decode"
  fps_peer mog2 >> "$OUT/mog2"
done
D=$(median < "$OUT/decode"); M=$(median < "$OUT/mog2")
if [ "${NUMPY:-1}" = 1 ]; then P=$(fps_peer paper); else P=0; fi
echo "clip: $CLIP ($RUNS runs each, median fps; paper peer once)"
echo "peer decode fps: $D   (all runs: $(tr '\n' ' ' < "$OUT/decode"))"
echo "peer mog2 fps:   $M   (all runs: $(tr '\n' ' ' < "$OUT/mog2"))"
echo "peer paper fps:  $P"
for p in $PRESETS; do
  T=$(median < "$OUT/track_$p")
  echo "track --preset $p fps: $T   (all runs: $(tr '\n' ' ' < "$OUT/track_$p"))"
  awk -v p="$p" -v t="$T" -v d="$D" -v m="$M" -v q="$P" 'BEGIN {
    printf "  %s: track / decode = %.2f   track / mog2 = %.2f   track / numpy paper = %.1f\n", p, t / d, t / m, (q > 0 ? t / q : 0) }'
  if [ -n "$BASELINE" ]; then
    B=$(median < "$OUT/base_$p")
    echo "  baseline $BASELINE --preset $p fps: $B   (all runs: $(tr '\n' ' ' < "$OUT/base_$p"))"
    awk -v b="$B" -v t="$T" -v d="$D" -v m="$M" 'BEGIN {
      printf "    baseline / decode = %.2f   baseline / mog2 = %.2f   this build / baseline = %.2f\n", b / d, b / m, t / b }'
  fi
done
