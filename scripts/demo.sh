#!/usr/bin/env bash
# `make demo`: the main job on a default real mesh (the Stanford bunny from Debian's libcgal-demo).
set -euo pipefail
BUILD=${1:-build}
T="$BUILD/tessera"
MESH="$BUILD/data/bunny00.off"
[ -x "$T" ] || { echo "demo: $T not built" >&2; exit 1; }
[ -f "$MESH" ] || { echo "demo: $MESH missing (make deps installs libcgal-demo; re-run cmake)" >&2; exit 1; }
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT

echo "== tessera info $MESH"
"$T" info "$MESH"
echo

if "$T" encode --help >/dev/null 2>&1; then
  echo "== encode -> decode -> measure (12 bits)"
  "$T" convert "$MESH" "$OUT/bunny.obj"
  "$T" encode "$MESH" -o "$OUT/bunny.tess" --bits 12
  "$T" decode "$OUT/bunny.tess" -o "$OUT/bunny_decoded.ply"
  obj=$(stat -c %s "$OUT/bunny.obj"); tess=$(stat -c %s "$OUT/bunny.tess")
  verts=$("$T" info --json "$MESH" | sed -n 's/.*"used_vertices": *\([0-9]*\).*/\1/p')
  awk -v o="$obj" -v t="$tess" -v v="$verts" 'BEGIN { printf "  .tess %d bytes, OBJ %d bytes: %.1fx smaller, %.2f bits/vertex\n", t, o, o / t, 8 * t / v }'
  if "$T" measure --help >/dev/null 2>&1; then
    "$T" measure "$MESH" "$OUT/bunny_decoded.ply"
  fi
fi
