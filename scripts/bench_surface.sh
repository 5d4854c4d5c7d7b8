#!/usr/bin/env bash
# Times our surface extraction (marching tetrahedra, src/surface/extract.rs)
# against OpenVDB 10's volumeToMesh (pyopenvdb convertToPolygons, isovalue 0,
# adaptivity 0: what `vdb_tool -ls2mesh` runs) on the same level set, in one
# run on one machine: the Stanford bunny voxelized by us at DIM voxels across
# (default 512), and OpenVDB's own level-set sphere of radius 200 voxels.
# Both read the grid from the file first, untimed. Figures go to
# docs/benchmarks.md.
#   scripts/bench_surface.sh [DIM] [RUNS]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
dim="${1:-512}"
runs="${2:-5}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$root"
cargo build --release --quiet --example surface_bench
cargo build --release --quiet
target/release/stoneweather voxelize fixtures/meshes/stanford-bunny.obj -o "$work/bunny.vdb" --dim "$dim" >/dev/null
/usr/bin/python3 - "$work/sphere.vdb" <<'PY'
import sys
import pyopenvdb as vdb
g = vdb.createLevelSetSphere(radius=20.0, center=(0, 0, 0), voxelSize=0.1, halfWidth=3.0)
g.name = "surface"
vdb.write(sys.argv[1], grids=[g])
PY
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
for f in bunny sphere; do
  echo "== $f"
  /usr/bin/python3 - "$work/$f.vdb" "$runs" <<'PY'
import json, sys, time
import pyopenvdb as vdb
g = vdb.read(sys.argv[1], "surface")
times = []
for _ in range(int(sys.argv[2])):
    t = time.perf_counter()
    pts, tris, quads = g.convertToPolygons(isovalue=0.0, adaptivity=0.0)
    times.append(time.perf_counter() - t)
times.sort()
print(json.dumps({"mesher": "OpenVDB volumeToMesh", "active_voxels": g.activeVoxelCount(), "runs": len(times),
                  "best_s": round(times[0], 4), "median_s": round(times[len(times) // 2], 4),
                  "vertices": len(pts), "triangles": len(tris) + 2 * len(quads)}))
PY
  target/release/examples/surface_bench "$work/$f.vdb" surface "$runs"
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
