#!/usr/bin/env bash
# Reproduces the `tessera measure` vs MeshLab "Hausdorff Distance" comparison (values and wall times).
#
#   scripts/compare_meshlab.sh [BUILD_DIR]      (needs: make bench-deps; a build with -DTESSERA_BUILD_BENCH=ON)
#
# For each pair (a corpus mesh A and a copy B with uniform vertex noise written by bench_measure perturb) and each
# sample count N, runs
#   - meshlabserver twice, "Hausdorff Distance" A->B and then B->A, sampling vertices + edges + faces with
#     SampleNum S = (N - V)/2, so that MeshLab's total V + S (edges) + S (faces) equals tessera's N, and
#     MaxDist = the diagonal (MeshLab drops samples farther than MaxDist);
#   - tessera measure --samples N (both directions, certified bounds at the default 1e-4 tolerance), and again
#     with --tolerance 0 (sampling only).
# Both timings are wall time of the whole process including loading the files; MeshLab runs against an Xvfb display
# started once beforehand, so X server start-up is not counted against it. Prints a Markdown table.
# Environment: PAIRS (default "bunny00 mannequin-devil elephant-with-holes"), SAMPLES (default "default 1000000"),
# NOISE (default 1e-3 of the diagonal), REPEAT (best of, default 3).
set -euo pipefail
BUILD=${1:-build}
TESSERA="$BUILD/tessera"
PERTURB="$BUILD/bench/bench_measure"
DATA="$BUILD/data"
PAIRS=${PAIRS:-"bunny00 mannequin-devil elephant-with-holes"}
SAMPLES=${SAMPLES:-"default 1000000"}
NOISE=${NOISE:-1e-3}
REPEAT=${REPEAT:-3}
for tool in "$TESSERA" "$PERTURB"; do
  [ -x "$tool" ] || { echo "compare_meshlab.sh: $tool not found (cmake -DTESSERA_BUILD_BENCH=ON, build)" >&2; exit 1; }
done
command -v meshlabserver >/dev/null && command -v Xvfb >/dev/null ||
  { echo "compare_meshlab.sh: meshlabserver / Xvfb missing (make bench-deps)" >&2; exit 1; }

WORK=$(mktemp -d)
DISPLAY_NUM=:$((90 + RANDOM % 100))
Xvfb "$DISPLAY_NUM" -screen 0 640x480x24 >/dev/null 2>&1 &
XVFB_PID=$!
trap 'kill $XVFB_PID 2>/dev/null || true; rm -rf "$WORK"' EXIT
sleep 1
export DISPLAY=$DISPLAY_NUM

now() { date +%s.%N; }
off_counts() { sed -n '2p' "$1" | awk '{print $1, $2}'; }  # "V F" of an OFF file without comments

filter() {  # sampled-mesh-index target-index samplenum maxdist
  cat <<EOF
 <filter name="Hausdorff Distance">
  <Param type="RichMesh" value="$1" name="SampledMesh"/>
  <Param type="RichMesh" value="$2" name="TargetMesh"/>
  <Param type="RichBool" value="false" name="SaveSample"/>
  <Param type="RichBool" value="true" name="SampleVert"/>
  <Param type="RichBool" value="true" name="SampleEdge"/>
  <Param type="RichBool" value="false" name="SampleFauxEdge"/>
  <Param type="RichBool" value="true" name="SampleFace"/>
  <Param type="RichInt" value="$3" name="SampleNum"/>
  <Param type="RichAbsPerc" value="$4" min="0" max="$4" name="MaxDist"/>
 </filter>
EOF
}

json_num() {  # file object key  -> value of key inside "object": {...} (tessera's pretty JSON, one key a line)
  awk -v obj="\"$2\"" -v key="\"$3\"" '
    index($0, obj) { inside = 1 }
    inside && index($0, key ":") { gsub(/[ ,]/, "", $0); split($0, kv, ":"); print kv[2]; exit }' "$1"
}

pct() { awk -v a="$1" -v b="$2" 'BEGIN { if (b == 0) print "n/a"; else printf "%+.2f%%", 100 * (a - b) / b }'; }

echo "| pair | direction | samples | MeshLab max / mean / RMS | tessera max / mean / RMS | diff max / mean / RMS | tessera bounds [L, U] |"
echo "|---|---|---|---|---|---|---|"
TIMES=()
for name in $PAIRS; do
  A="$DATA/$name.off"
  B="$WORK/$name-noise.off"
  "$PERTURB" perturb "$A" "$B" --amplitude "$NOISE" --seed 7
  read -r VA FA < <(off_counts "$A")
  read -r VB FB < <(off_counts "$B")
  for N in $SAMPLES; do
    if [ "$N" = default ]; then NA=$((10 * FA)); NB=$((10 * FB)); TARG=""; else NA=$N; NB=$N; TARG="--samples $N"; fi
    SA=$(((NA - VA) / 2)); SB=$(((NB - VB) / 2))
    # tessera (also gives the diagonal used as MeshLab's MaxDist)
    best_t=1e9; best_t0=1e9
    for _ in $(seq "$REPEAT"); do
      t0=$(now); "$TESSERA" measure "$A" "$B" $TARG --json > "$WORK/t.json"; t1=$(now)
      best_t=$(awk -v a="$best_t" -v b="$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')" 'BEGIN { print (b < a) ? b : a }')
      t0=$(now); "$TESSERA" measure "$A" "$B" $TARG --tolerance 0 --json > /dev/null; t1=$(now)
      best_t0=$(awk -v a="$best_t0" -v b="$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')" 'BEGIN { print (b < a) ? b : a }')
    done
    DIAG=$(awk -F': ' '/"diagonal"/ { gsub(/,/, "", $2); print $2; exit }' "$WORK/t.json")
    MAXD=$(awk -v d="$DIAG" 'BEGIN { printf "%.6f", 2 * d }')
    # One meshlabserver process per direction (a second Hausdorff filter in the same script re-measures the first
    # direction in MeshLab 2020.09); the time reported is the sum of both processes.
    { echo '<!DOCTYPE FilterScript>'; echo '<FilterScript>'; filter 0 1 "$SA" "$MAXD"; echo '</FilterScript>'; } > "$WORK/ab.mlx"
    { echo '<!DOCTYPE FilterScript>'; echo '<FilterScript>'; filter 0 1 "$SB" "$MAXD"; echo '</FilterScript>'; } > "$WORK/ba.mlx"
    best_m=1e9
    for _ in $(seq "$REPEAT"); do
      rm -f "$WORK/ab.log" "$WORK/ba.log"  # meshlabserver appends to its log
      t0=$(now)
      meshlabserver -i "$A" -i "$B" -s "$WORK/ab.mlx" -l "$WORK/ab.log" > /dev/null 2>&1
      meshlabserver -i "$B" -i "$A" -s "$WORK/ba.mlx" -l "$WORK/ba.log" > /dev/null 2>&1
      t1=$(now)
      best_m=$(awk -v a="$best_m" -v b="$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')" 'BEGIN { print (b < a) ? b : a }')
    done
    # MeshLab log: "Sampled K pts ..." then the absolute "min : . max . mean : . RMS : ." line.
    ML=()
    for log in "$WORK/ab.log" "$WORK/ba.log"; do
      ML+=("$(awk '/Sampled/ { n = $2 } /min :/ { if (n != "") { print n, $5, $8, $11; n = "" } }' "$log")")
    done
    dir=0
    for key in a_to_b b_to_a; do
      read -r mn mmax mmean mrms <<< "${ML[$dir]}"
      tmax=$(json_num "$WORK/t.json" $key max); tmean=$(json_num "$WORK/t.json" $key mean)
      trms=$(json_num "$WORK/t.json" $key rms); tn=$(json_num "$WORK/t.json" $key samples)
      tl=$(json_num "$WORK/t.json" $key lower_bound); tu=$(json_num "$WORK/t.json" $key upper_bound)
      label=$([ $key = a_to_b ] && echo "A->B" || echo "B->A")
      printf '| %s | %s | %s / %s | %.6g / %.6g / %.6g | %.6g / %.6g / %.6g | %s / %s / %s | [%.6g, %.6g] |\n' \
        "$name" "$label" "$mn" "$tn" "$mmax" "$mmean" "$mrms" "$tmax" "$tmean" "$trms" \
        "$(pct "$tmax" "$mmax")" "$(pct "$tmean" "$mmean")" "$(pct "$trms" "$mrms")" "$tl" "$tu"
      dir=$((dir + 1))
    done
    TIMES+=("| $name ($FA / $FB faces) | $NA + $NB | $best_m s | $best_t0 s | $best_t s | $(awk -v m="$best_m" -v t="$best_t0" 'BEGIN { printf "%.1fx", m / t }') | $(awk -v m="$best_m" -v t="$best_t" 'BEGIN { printf "%.1fx", m / t }') |")
  done
done
echo
echo "Wall time, both directions, including loading (best of $REPEAT; $(nproc) cores):"
echo
echo "| pair | samples A->B + B->A | meshlabserver | tessera (sampling) | tessera (+ bounds 1e-4) | speed-up | speed-up with bounds |"
echo "|---|---|---|---|---|---|---|"
printf '%s\n' "${TIMES[@]}"
