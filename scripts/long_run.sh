#!/usr/bin/env bash
# A long run: a clip of 700 x 29 = 20,300 frames made by looping the bundled highway clip
# (stream copy, no re-encoding), through `trafficscope track` under /usr/bin/time -v with its
# RSS sampled every second from /proc/PID/status, then through the app's analysis
# (examples/long_analysis.rs: AnalysisHandle + AnalysisStore). Prints the samples and the
# peak and final RSS of each.
#
#   scripts/long_run.sh [LOOPS]     (default 29 → 20,300 frames)
#
# Uses the dev build (target/debug): no release build needed.
set -euo pipefail
cd "$(dirname "$0")/.."
loops="${1:-29}"
work="${LONG_RUN_DIR:-$(mktemp -d)}"
clip="$work/long.mp4"
command -v /usr/bin/time >/dev/null || apt-get install -y time
if [ ! -f "$clip" ]; then
  ffmpeg -loglevel error -y -stream_loop $((loops - 1)) -i assets/highway.mp4 -c copy "$clip"
fi
frames=$(ffprobe -v error -count_packets -select_streams v:0 -show_entries stream=nb_read_packets -of csv=p=0 "$clip")
echo "clip: $clip, $frames frames"
cargo build -q --bin trafficscope --example long_analysis

sample() { # PID LOG: VmRSS every second while PID lives
  local pid=$1 t=0
  while kill -0 "$pid" 2>/dev/null; do
    local rss
    rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
    [ -n "$rss" ] && echo "$t,$rss" >>"$2"
    sleep 1
    t=$((t + 1))
  done
}

echo "== track (seconds,rss_kib) =="
: >"$work/track_rss.csv"
/usr/bin/time -v -o "$work/track_time.txt" target/debug/trafficscope track "$clip" --out "$work/out" -q &
tpid=$!
sleep 0.2
pid=$(pgrep -P "$tpid" -x trafficscope || echo "$tpid")
sample "$pid" "$work/track_rss.csv"
wait "$tpid" || echo "track exited with $?"
awk -F, 'NR % 10 == 1' "$work/track_rss.csv"
grep -E "Maximum resident|Elapsed|Exit status" "$work/track_time.txt"
first=$(sed -n 5p "$work/track_rss.csv" | cut -d, -f2)
last=$(tail -1 "$work/track_rss.csv" | cut -d, -f2)
peak=$(cut -d, -f2 "$work/track_rss.csv" | sort -n | tail -1)
echo "track: RSS at 5 s ${first} KiB, peak ${peak} KiB, final ${last} KiB"
tail -c 300 "$work/out/counts.json" >/dev/null

echo "== app analysis (seconds,frames,rss_kib,store_kib) =="
target/debug/examples/long_analysis "$clip" | awk -F, 'NR == 1 || NR % 10 == 2 || /^done/'
