#!/usr/bin/env bash
# The generalisation suite against the OpenCV MOG2 + SORT peer (../shared/peers/sort_peer.py):
# writes every scene variant of the real clips (examples/generalisation.rs --write-variants),
# tracks each with the peer and scores it with `eval` against the variant's exact ground truth,
# printing one table row per variant (MOTA, IDF1, detection F1). Needs Python with
# opencv-python-headless, numpy and scipy, and the release build.
#
#   scripts/generalisation_peers.sh [VARIANTS_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
DIR=${1:-target/variants}
BIN=target/release/trafficscope
PEER=${PEER:-../shared/peers/sort_peer.py}
mkdir -p "$DIR"
[ -n "${SKIP_WRITE:-}" ] || target/release/examples/generalisation --write-variants "$DIR" --json "$DIR/ours.json" > "$DIR/ours.md"
echo "| clip-variant | peer MOTA | peer IDF1 | peer F1 |"
echo "|---|---:|---:|---:|"
for gt in "$DIR"/*.json; do
  name=$(basename "$gt" .json)
  [ "$name" = ours ] && continue
  frames="$DIR/$name"
  python3 "$PEER" "$frames/%06d.png" "$DIR/$name.peer.txt" >/dev/null
  "$BIN" eval --gt "$gt" --pred "$DIR/$name.peer.txt" --frames "$(cat "$DIR/$name.window")" --format json --force \
    | python3 -c "import json,sys; d=json.load(sys.stdin); print(f\"| $name | {d['clear']['mota']:.3f} | {d['clear']['idf1']:.3f} | {d['detection']['f1']:.3f} |\")"
done
