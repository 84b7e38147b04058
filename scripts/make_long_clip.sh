#!/usr/bin/env bash
# Makes the long 1080p H.264 clip of the speed and memory measurements (README, "Speed") from the
# real footage: vtest.avi (PETS 2009 S2L1, 768x576, 795 frames at 10 fps) scaled to 1920x1080
# and looped to 15000 frames, played at 25 fps: 10 minutes. B-frames on (x264 defaults).
# The clip is not committed (about 200 MB).
#
#   scripts/make_long_clip.sh [OUT] [FRAMES]    default OUT=target/long_1080p.mp4, FRAMES=15000
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-target/long_1080p.mp4}
FRAMES=${2:-15000}
SRC=${SRC:-../shared/data/pets2009-s2l1/vtest.avi}
command -v ffmpeg >/dev/null || { echo "make_long_clip: needs ffmpeg (apt-get install ffmpeg)" >&2; exit 1; }
[ -f "$SRC" ] || { echo "make_long_clip: $SRC is missing" >&2; exit 1; }
LOOPS=$(( (FRAMES + 794) / 795 ))
mkdir -p "$(dirname "$OUT")"
ffmpeg -hide_banner -loglevel error -y -stream_loop "$((LOOPS - 1))" -i "$SRC" \
  -vf "scale=1920:1080:flags=bicubic,setpts=N/(25*TB)" -r 25 -frames:v "$FRAMES" \
  -c:v libx264 -preset veryfast -crf 23 -pix_fmt yuv420p -an "$OUT"
echo "$OUT: $(ffprobe -v error -count_packets -select_streams v -show_entries stream=width,height,nb_read_packets,duration -of csv=p=0 "$OUT")"
