#!/usr/bin/env bash
# Times our voxelizer against OpenVDB 10's createLevelSetFromPolygons on the
# same mesh, voxel size and half-width, in one run, with peak memory of each.
# Usage: scripts/bench_voxelize.sh [MESH] [DIM] [REPEATS]
set -euo pipefail
cd "$(dirname "$0")/.."
mesh="${1:-fixtures/meshes/stanford-bunny.obj}"
dim="${2:-512}"
reps="${3:-3}"
cargo build --release --quiet --example voxelize_bunny
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
# The exact same triangles for OpenVDB: dumped by our reader (positions f64, indices u32).
./target/release/examples/voxelize_bunny "$mesh" "$dim" --dump "$tmp/p" "$tmp/t" > "$tmp/vs"
vs="$(cat "$tmp/vs")"
echo "mesh $mesh, dim $dim, voxel size $vs m, half-width 3, $(nproc) cores"
for r in $(seq "$reps"); do
  ours=$( { /usr/bin/time -f "%M" ./target/release/examples/voxelize_bunny "$mesh" "$dim" > "$tmp/o"; } 2> "$tmp/om"; cat "$tmp/o")
  theirs=$( { /usr/bin/time -f "%M" /usr/bin/python3 tests/scripts/openvdb_levelset.py "$tmp/p" "$tmp/t" "$vs" 3 "$tmp/ovdb" --time > "$tmp/t2"; } 2> "$tmp/tm"; cat "$tmp/t2")
  echo "run $r: ours: $ours, peak RSS $(tail -1 "$tmp/om") KiB | OpenVDB createLevelSetFromPolygons: ${theirs} s, peak RSS $(tail -1 "$tmp/tm") KiB (python process)"
done
