#!/usr/bin/env bash
# The camera-shake figures of the README: the realistic shaken clip made from the CDnet highway
# frames (examples/shaken_clip.rs, seed 15), and the same camera held still, tracked with
# `init_frames` 20 and each `stabilize` / `match_radius`, scored with eval-masks (frames
# 470-700, the ROI that is inside the road in every frame).
#
#   scripts/shake_figures.sh [SEED]        (needs a release build: cargo build --release --examples)
#   PRESET=default scripts/shake_figures.sh   (the parameters under the rows; default: paper)
set -euo pipefail
cd "$(dirname "$0")/.."
SEED=${1:-15}
DATA=${DATA:-../shared/data}
BIN=${BIN:-target/release/trafficscope}
PRESET=${PRESET:-paper}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
target/release/examples/shaken_clip "$DATA/cdnet-highway" "$OUT/shaken" "$SEED" 2>/dev/null
target/release/examples/shaken_clip "$DATA/cdnet-highway" "$OUT/still" "$SEED" --still 2>/dev/null
score() { # name clip params
  echo "$3" > "$OUT/p.json"
  "$BIN" track "$OUT/$2/input" --out "$OUT/r" --masks -q --preset "$PRESET" --params "$OUT/p.json" 2>/dev/null
  "$BIN" eval-masks --gt "$OUT/$2/groundtruth" --pred "$OUT/r/masks" --format json --out "$OUT/s.json"
  python3 - "$1" "$3" "$OUT/s.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[3]))
t = d["total"]
print(f"| {sys.argv[1]} | `{sys.argv[2]}` | {t['precision']:.3f} | {t['recall']:.3f} | {t['f_measure']:.4f} |")
PY
  rm -rf "$OUT/r"
}
echo "preset $PRESET"
echo "| clip | params | precision | recall | F |"
echo "|---|---|---:|---:|---:|"
score still still '{"init_frames": 20}'
score "still, match_radius 1" still '{"init_frames": 20, "match_radius": 1}'
score shaken shaken '{"init_frames": 20}'
score shaken shaken '{"init_frames": 20, "match_radius": 1}'
for s in translation affine; do
  for r in 0 1 2; do
    score shaken shaken "{\"init_frames\": 20, \"stabilize\": \"$s\", \"stabilized_match_radius\": $r}"
  done
done
