#!/usr/bin/env bash
# Regenerates the small .tess seeds of fuzz_decode from hand-written OFF meshes: ./make_decode_seeds.sh TESSERA_BIN
set -euo pipefail
bin=${1:?path to the tessera binary}
dir=$(cd "$(dirname "$0")" && pwd)/fuzz_decode
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf 'OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 3\n' >"$tmp/tetra.off"
printf 'OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 1 1\n3 0 1 2\n3 0 1 3\n3 0 1 4\n' >"$tmp/fin.off"
printf 'OFF\n6 3 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 2 2\n3 3 3\n3 0 1 2\n3 2 1 3\n3 0 0 1\n' >"$tmp/open.off"
printf 'OFF\n7 8 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n-1 0 0\n0 -1 0\n0 0 -1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 3\n3 0 4 5\n3 0 5 6\n3 0 6 4\n3 4 6 5\n' >"$tmp/bowtie.off"
for m in tetra fin open bowtie; do "$bin" encode "$tmp/$m.off" -o "$dir/$m.tess" --bits 10 >/dev/null; done
"$bin" encode "$tmp/tetra.off" -o "$dir/tetra_b1.tess" --bits 1 >/dev/null
for c in fast strips gtm shelling surgery guided; do
  for m in tetra fin open bowtie; do "$bin" encode "$tmp/$m.off" -o "$dir/${c}_$m.tess" --bits 10 --codec $c >/dev/null; done
done
# Progressive streams (codec/progressive): an icosahedron, a closed 8x6 torus grid (several LODs) and the
# awkward meshes above (no collapse is legal there: base mesh only).
printf 'OFF\n12 20 0\n-1 1.61803 0\n1 1.61803 0\n-1 -1.61803 0\n1 -1.61803 0\n0 -1 1.61803\n0 1 1.61803\n0 -1 -1.61803\n0 1 -1.61803\n1.61803 0 -1\n1.61803 0 1\n-1.61803 0 -1\n-1.61803 0 1\n3 0 11 5\n3 0 5 1\n3 0 1 7\n3 0 7 10\n3 0 10 11\n3 1 5 9\n3 5 11 4\n3 11 10 2\n3 10 7 6\n3 7 1 8\n3 3 9 4\n3 3 4 2\n3 3 2 6\n3 3 6 8\n3 3 8 9\n3 4 9 5\n3 2 4 11\n3 6 2 10\n3 8 6 7\n3 9 8 1\n' >"$tmp/ico.off"
{
  echo OFF; echo "48 96 0"
  for i in 0 1 2 3 4 5 6 7; do for j in 0 1 2 3 4 5; do
    awk -v i=$i -v j=$j 'BEGIN { u = i * 6.283185 / 8; v = j * 6.283185 / 6; printf "%.4f %.4f %.4f\n", (1 + 0.4 * cos(v)) * cos(u), (1 + 0.4 * cos(v)) * sin(u), 0.4 * sin(v) + 0.01 * i * j }'
  done; done
  for i in 0 1 2 3 4 5 6 7; do for j in 0 1 2 3 4 5; do
    a=$((i * 6 + j)); b=$((((i + 1) % 8) * 6 + j)); c=$((((i + 1) % 8) * 6 + (j + 1) % 6)); d=$((i * 6 + (j + 1) % 6))
    echo "3 $a $b $c"; echo "3 $a $c $d"
  done; done
} >"$tmp/torus.off"
for m in ico torus tetra fin open bowtie; do
  "$bin" encode "$tmp/$m.off" -o "$dir/progressive_$m.tess" --bits 10 --progressive >/dev/null
done
# The vertex-removal method (header byte 7 = 1): batches of triangle selections + edge-swap bits.
for m in ico torus tetra bowtie; do
  "$bin" encode "$tmp/$m.off" -o "$dir/progressive_removal_$m.tess" --bits 10 --progressive --method removal >/dev/null
done
for m in tetra fin open bowtie; do
  "$bin" encode "$tmp/$m.off" -o "$dir/guided_pf_$m.tess" --bits 10 --codec guided --guided-mode positions-first >/dev/null
done
