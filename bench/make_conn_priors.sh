#!/usr/bin/env bash
# Regenerates src/tessera/codec/edgebreaker/conn_priors.h: extracts CGAL's data/meshes to a temporary directory
# and trains on the meshes listed in bench/conn_priors_train.txt (bench/conn_priors_heldout.txt: the held-out
# ones, for `bench_conn_priors eval`). Usage: bash bench/make_conn_priors.sh <build>/bench/bench_conn_priors
set -euo pipefail
trainer=$(realpath "$1")
src=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz -C "$tmp" --wildcards 'data/meshes/*.off'
cd "$tmp/data/meshes"
"$trainer" train "$src/src/tessera/codec/edgebreaker/conn_priors.h" "@$src/bench/conn_priors_train.txt"
