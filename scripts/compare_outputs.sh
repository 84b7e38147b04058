#!/usr/bin/env bash
# Byte-for-byte comparison of what two builds of `trafficscope track --masks` write
# (tracks.txt, counts.json and every mask PNG) on vtest.avi, the CDnet highway frames and the
# bundled clip. Used to check that a speed change leaves the results unchanged.
#
#   scripts/compare_outputs.sh OLD_BINARY [NEW_BINARY]    (NEW defaults to target/release/trafficscope)
#
# Extra `track` arguments: OLD_ARGS for the old binary, NEW_ARGS for the new one. Since the
# default became the best measured preset, the paper's method is `--preset paper`: compare a
# build from before presets with NEW_ARGS='--preset paper'.
#
# For example: git worktree add /tmp/base <commit> && (cd /tmp/base && cargo build --release),
# then scripts/compare_outputs.sh /tmp/base/target/release/trafficscope
set -euo pipefail
cd "$(dirname "$0")/.."
OLD=$1
NEW=${2:-target/release/trafficscope}
DATA=${DATA:-../shared/data}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
status=0
for pair in "vtest $DATA/pets2009-s2l1/vtest.avi" "highway $DATA/cdnet-highway/input" "bundled assets/highway.mp4"; do
  set -- $pair
  [ -e "$2" ] || { echo "$1: $2 is missing, skipped"; continue; }
  # shellcheck disable=SC2086
  "$OLD" track "$2" --out "$OUT/old/$1" --masks -q ${OLD_ARGS:-} 2>/dev/null
  # shellcheck disable=SC2086
  "$NEW" track "$2" --out "$OUT/new/$1" --masks -q ${NEW_ARGS:-} 2>/dev/null
  if diff -r -q "$OUT/old/$1" "$OUT/new/$1" >/dev/null; then
    echo "$1: identical ($(wc -l < "$OUT/new/$1/tracks.txt") track lines, $(ls "$OUT/new/$1/masks" | wc -l) masks, counts.json)"
  else
    echo "$1: DIFFERENT"; diff -r -q "$OUT/old/$1" "$OUT/new/$1" | head -5; status=1
  fi
done
exit $status
