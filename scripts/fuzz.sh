#!/usr/bin/env bash
# Runs each cargo-fuzz target for N seconds (default 120) and prints one summary line per
# target: seconds, executions, crashes. Crashes are left in fuzz/artifacts/<target>/.
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]
#
# cargo-fuzz needs nightly features; on a stable toolchain RUSTC_BOOTSTRAP=1 enables them.
# The targets are built without a sanitizer (-s none): the parsers are safe Rust, and what is
# looked for is a panic (libFuzzer reports it as a crash), a failed round-trip assertion, an input
# over 25 s (a timeout) or over 2 GB (libFuzzer's default -rss_limit_mb, an oom).
set -uo pipefail
cd "$(dirname "$0")/../fuzz"
secs="${1:-120}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then targets=(mot cvat json params eval frames); fi
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz
export RUSTC_BOOTSTRAP=1
cargo fuzz build -s none || exit 1
status=0
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t" "artifacts/$t"
  log="artifacts/$t/last_run.log"
  before=$(ls "artifacts/$t" | grep -c -E '^(crash|timeout|oom|leak)-' || true)
  # Work on a copy so the committed seeds stay as they are.
  work="$(mktemp -d)"
  cp corpus/"$t"/* "$work"/ 2>/dev/null || true
  cargo fuzz run -s none "$t" "$work" -- -max_total_time="$secs" -max_len=65536 \
    -timeout=25 -print_final_stats=1 >"$log" 2>&1
  rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  after=$(ls "artifacts/$t" | grep -c -E '^(crash|timeout|oom|leak)-' || true)
  crashes=$((after - before))
  echo "$t: ${secs} s, ${execs:-?} executions, corpus $(ls "$work" | wc -l) inputs, exit $rc, ${crashes} new crash files in fuzz/artifacts/$t"
  rm -rf "$work"
  [ "$rc" -ne 0 ] && status=1
done
exit $status
