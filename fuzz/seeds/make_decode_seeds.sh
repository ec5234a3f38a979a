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
for c in strips gtm guided; do
  for m in tetra fin open bowtie; do "$bin" encode "$tmp/$m.off" -o "$dir/${c}_$m.tess" --bits 10 --codec $c >/dev/null; done
done
for m in tetra fin open bowtie; do
  "$bin" encode "$tmp/$m.off" -o "$dir/guided_pf_$m.tess" --bits 10 --codec guided --guided-mode positions-first >/dev/null
done
