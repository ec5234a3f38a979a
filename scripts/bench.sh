#!/usr/bin/env bash
# `make bench` runs this after building with -DTESSERA_BUILD_BENCH=ON: tessera's codec against Draco (cl 7, 10),
# meshoptimizer+zstd and OpenCTM MG2 on the dev corpus, then the scale run (bunny refined to 19.3 M triangles),
# then the other bench/ programs that were built (strips, gtm, simplify, io, rd, measure).
# Writes BUILD/bench/codecs.{md,csv}, BUILD/bench/scale.{md,csv} and one .md (and .csv where the program writes
# one) per other program; prints the tables. See docs/bench.md.
#
# Environment: BENCH_BITS (default 12), BENCH_SCALE_LEVELS (default 4; 0 skips the scale run),
# BENCH_SCALE_CODECS (default tessera,draco-cl10), BENCH_ARGS (extra arguments for the corpus run).
set -euo pipefail
BUILD=${1:-build}
BIN="$BUILD/bench/bench_codecs"
OUT="$BUILD/bench"
BITS=${BENCH_BITS:-12}
LEVELS=${BENCH_SCALE_LEVELS:-4}
SCALE_CODECS=${BENCH_SCALE_CODECS:-tessera,draco-cl10}
if [ ! -x "$BIN" ]; then
  echo "bench.sh: $BIN not found (configure with -DTESSERA_BUILD_BENCH=ON and build)" >&2
  exit 1
fi
if [ ! -f "$BUILD/data/bunny00.off" ]; then
  echo "bench.sh: $BUILD/data has no dev corpus (install libcgal-demo: make deps, then re-run cmake)" >&2
  exit 1
fi
mkdir -p "$OUT/work"
# Decoded artefacts of the memory runs go to OUT/work; the corpus in BUILD/data is only read.
# shellcheck disable=SC2086
"$BIN" "$BUILD/data" --bits "$BITS" --csv "$OUT/codecs.csv" --work "$OUT/work" ${BENCH_ARGS:-} | tee "$OUT/codecs.md"
if [ "$LEVELS" -gt 0 ]; then
  "$BIN" "$BUILD/data" --bits "$BITS" --scale "$LEVELS" --scale-codecs "$SCALE_CODECS" \
    --scale-csv "$OUT/scale.csv" | tee "$OUT/scale.md"
fi
# The other bench programs of bench/ (each prints its own markdown table); one failing does not stop the rest.
status=0
run_other() {  # NAME OUTPUT-STEM ARGS...
  local name=$1 stem=$2
  shift 2
  [ -x "$BUILD/bench/$name" ] || return 0
  echo
  echo "== $name"
  "$BUILD/bench/$name" "$@" | tee "$OUT/$stem.md" || { echo "bench.sh: $name failed" >&2; status=1; }
}
run_other bench_strips strips "$BUILD/data" --csv "$OUT/strips.csv"
run_other bench_gtm gtm "$BUILD/data"
run_other bench_simplify simplify "$BUILD/data" --csv "$OUT/simplify.csv"
run_other bench_io io 8 "$OUT/work"
# Rate-distortion of the progressive stream vs Draco files (PNG plots need gnuplot: make bench-deps).
run_other bench_rd rd "$BUILD/data" --out "$OUT/rd"
if [ -x "$BUILD/bench/bench_measure" ]; then
  "$BUILD/bench/bench_measure" perturb "$BUILD/data/bunny00.off" "$OUT/work/bunny00-perturbed.off" &&
    run_other bench_measure measure time "$BUILD/data/bunny00.off" "$OUT/work/bunny00-perturbed.off"
fi

echo
if [ "$LEVELS" -gt 0 ]; then echo "bench.sh: wrote $OUT/codecs.{csv,md} $OUT/scale.{csv,md}"; else echo "bench.sh: wrote $OUT/codecs.{csv,md}"; fi
exit $status
