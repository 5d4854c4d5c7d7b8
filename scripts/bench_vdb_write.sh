#!/usr/bin/env bash
# Times our .vdb writer against pyopenvdb (OpenVDB 10.0.1, Debian) writing the
# same level set of about 4 million active voxels with the same codec (blosc +
# active mask, full precision), in one run on one machine. Figures go to
# docs/benchmarks.md.
#   scripts/bench_vdb_write.sh [RUNS]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
runs="${1:-7}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$root"
cargo build --release --quiet --example vdb_write_bench
/usr/bin/python3 - "$work" "$runs" <<'PY'
import json, os, sys, time
import pyopenvdb as vdb
work, runs = sys.argv[1], int(sys.argv[2])
g = vdb.createLevelSetSphere(radius=23.0, center=(0, 0, 0), voxelSize=0.1, halfWidth=3.0)
g.name = "surface"
src = os.path.join(work, "src.vdb")
vdb.write(src, grids=[g])
# The grid as read back from the file, so both writers start from the same grid.
g = vdb.read(src, "surface")
times = []
out = os.path.join(work, "pyopenvdb.vdb")
for _ in range(runs):
    t = time.perf_counter()
    vdb.write(out, grids=[g])
    times.append(time.perf_counter() - t)
times.sort()
print(json.dumps({"writer": "pyopenvdb", "active_voxels": g.activeVoxelCount(), "runs": runs,
                  "best_s": round(times[0], 4), "median_s": round(times[len(times) // 2], 4),
                  "bytes": os.path.getsize(out)}))
PY
"$root/target/release/examples/vdb_write_bench" "$work/src.vdb" "$work/ours.vdb" "$runs"
vdb_print -l "$work/ours.vdb" | grep -E "Number of active voxels" | sed 's/^/check ours: /'
