#!/usr/bin/env bash
# The real-footage figures for one build and one set of `track` arguments:
# PETS S2L1 1-400 MOTA/IDF1 (pedestrians), vtest counts, highway (bundled) MOTA vs
# ground_truth/highway.json and counts, CDnet highway 470-700 F-measure, NGSIM US-101 frames
# 21-177 detection F1 at IoU 0.5 (COCO boxes), and the counts of vtest scaled to 1920x1080 (made with scripts/make_long_clip.sh OUT 795 when missing).
#
#   scripts/real_figures.sh [BIN] [TRACK ARGS…]     e.g. scripts/real_figures.sh target/release/trafficscope --preset paper
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${1:-target/release/trafficscope}
shift || true
DATA=${DATA:-../shared/data}
HD=${HD:-target/vtest_1080p.mp4}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
[ -f "$HD" ] || scripts/make_long_clip.sh "$HD" 795 >/dev/null
counts() { python3 -c "import json,sys; t=json.load(open(sys.argv[1]))['totals']; print(f\"car {t['car']} bike {t['bike']} ped {t['pedestrian']}\")" "$1"; }
clear() { python3 -c "import json,sys; c=json.load(open(sys.argv[1]))['clear']; print(f\"MOTA {c['mota']:.3f} IDF1 {c['idf1']:.3f} FP {c['fp']} FN {c['fn']} IDSW {c['idsw']}\")" "$1"; }
"$BIN" track "$DATA/pets2009-s2l1/vtest.avi" --out "$OUT/pets" -q "$@"
"$BIN" eval --gt "$DATA/pets2009-s2l1/gt.txt" --pred "$OUT/pets/tracks.txt" --frames 1..400 --class pedestrian --format json --out "$OUT/pets.json"
echo "PETS 1-400: $(clear "$OUT/pets.json")"
echo "vtest counts: $(counts "$OUT/pets/counts.json")"
"$BIN" track assets/highway.mp4 --out "$OUT/hw" -q "$@"
"$BIN" eval --gt ground_truth/highway.json --pred "$OUT/hw/tracks.txt" --format json --out "$OUT/hw.json"
echo "highway.mp4 vs highway.json: $(clear "$OUT/hw.json")"
echo "highway.mp4 counts: $(counts "$OUT/hw/counts.json")"
"$BIN" track "$DATA/cdnet-highway/input" --out "$OUT/cd" -q --masks "$@"
"$BIN" eval-masks --gt "$DATA/cdnet-highway/groundtruth" --pred "$OUT/cd/masks" --frames 470..700 --format json --out "$OUT/cd.json"
python3 -c "import json,sys; t=json.load(open(sys.argv[1]))['total']; print(f\"CDnet highway 470-700: F {t['f_measure']:.4f} precision {t['precision']:.3f} recall {t['recall']:.3f}\")" "$OUT/cd.json"
"$BIN" track "$DATA/ngsim-us101-seq1/images/test" --out "$OUT/ng" -q "$@"
"$BIN" eval --gt "$DATA/ngsim-us101-seq1/annotations/GT.json" --pred "$OUT/ng/tracks.txt" --frames 21..177 --format json --out "$OUT/ng.json"
python3 -c "import json,sys; d=json.load(open(sys.argv[1]))['detection']; print(f\"NGSIM 21-177: detection F1 {d['f1']:.3f} precision {d['precision']:.3f} recall {d['recall']:.3f}\")" "$OUT/ng.json"
"$BIN" track "$HD" --out "$OUT/hd" -q "$@"
echo "vtest 1920x1080 counts: $(counts "$OUT/hd/counts.json")"
