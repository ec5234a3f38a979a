#!/usr/bin/env bash
# Rows of the measured table in docs/surgery.md: ./scripts/surgery_table.sh BUILD_DIR (uses BUILD_DIR/tessera and
# the corpus in BUILD_DIR/data). Per mesh: `tessera encode --codec surgery --json`, `tessera encode --json`
# (Edgebreaker, for its connectivity) and `tessera decode --repeat 3 --json`.
set -euo pipefail
b=${1:?build directory}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for f in "$b"/data/*.off; do
  m=$(basename "$f" .off)
  "$b/tessera" encode "$f" -o "$tmp/s.tess" --codec surgery --json >"$tmp/s.json"
  "$b/tessera" encode "$f" -o "$tmp/e.tess" --json >"$tmp/e.json"
  "$b/tessera" decode "$tmp/s.tess" -o "$tmp/s.off" --repeat 3 --json >"$tmp/d.json"
  python3 - "$m" "$tmp" <<'PY'
import json, sys
m, t = sys.argv[1], sys.argv[2]
s, e, d = (json.load(open(f"{t}/{n}.json")) for n in ("s", "e", "d"))
V = s["vertices"]
enc = s["seconds"] - s["parallelogram_comparison_seconds"]
print(f"| {m} | {V} | {s['connectivity_bits']/V:.2f} | {s['vst_bits_per_vertex']:.2f} | {s['jump_bits_per_vertex']:.2f} "
      f"| {s['triangle_tree_bits_per_vertex']:.2f} | {s['marching_bits_per_vertex']:.2f} | {s['meta_bits_per_vertex']:.2f} "
      f"| {e['connectivity_bits']/V:.2f} | {s['geometry_bits']/V:.2f} (K={s['predictor_order']:.0f}) "
      f"| {s['parallelogram_geometry_bits_per_vertex']:.2f} | {s['jump_edges']:.0f} | {enc:.3f} | {d['seconds']:.3f} |")
PY
done
