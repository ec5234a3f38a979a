#!/usr/bin/env bash
# Runs every libFuzzer target in BUILD/fuzz for FUZZ_SECONDS each (default 20), seeded from fuzz/seeds/<target>/.
# Fails when a target crashes, leaks, times out or exceeds its memory limit.
set -uo pipefail
BUILD=${1:-build-fuzz}
SECONDS_EACH=${FUZZ_SECONDS:-20}
status=0
shopt -s nullglob
for f in "$BUILD"/fuzz_*; do
  [ -x "$f" ] || continue
  name=$(basename "$f")
  work="$BUILD/corpus/$name"
  mkdir -p "$work" "$BUILD/artifacts/$name"
  dirs=("$work")
  [ -d "fuzz/seeds/$name" ] && dirs+=("fuzz/seeds/$name")
  echo "== $name (${SECONDS_EACH}s)"
  if ! "$f" -max_total_time="$SECONDS_EACH" -rss_limit_mb=2048 -timeout=10 -print_final_stats=0 \
        -artifact_prefix="$BUILD/artifacts/$name/" "${dirs[@]}" > "$BUILD/$name.log" 2>&1; then
    echo "fuzz target $name failed:"; tail -40 "$BUILD/$name.log"; status=1
  else
    grep -E "^#[0-9]+.*(DONE|pulse)" "$BUILD/$name.log" | tail -1
  fi
done
exit $status
