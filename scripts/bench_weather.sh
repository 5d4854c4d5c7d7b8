#!/usr/bin/env bash
# A sphinx-sized weather run (the paper's sphinx: 281 slabs of 32^3, 9.2 million
# voxels) on the Stanford bunny, timed stage by stage.
#
#   scripts/bench_weather.sh [YEARS] [BINARY]
#
# YEARS defaults to 1; BINARY to a fresh release build of this tree (pass an
# older build to compare two on the same box in one sitting). Prints the load
# average before and after, the stage seconds from report.json, wall clock and
# peak memory from /usr/bin/time, and the share of resampling and writing
# the weathered asset (every output).
set -euo pipefail
cd "$(dirname "$0")/.."
years="${1:-1}"
bin="${2:-}"
if [ -z "$bin" ]; then
  cargo build --release --quiet
  bin=target/release/stoneweather
fi
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
/usr/bin/time -f "wall %e s, max RSS %M kB" "$bin" weather fixtures/meshes/stanford-bunny.obj \
  -o "$out" --slabs 281 --resolution 32 --years "$years" --json > "$out/stdout.json"
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
python3 - "$out/report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
st = r["stage_seconds"]
print(f"{r['slabs']} slabs, {r['voxels']} voxels, {r['years']} years = {r['steps']} steps")
for k in ("read", "exposure", "cage", "setup", "simulate", "resample", "write"):
    print(f"  {k:9s} {st.get(k, 0.0):8.1f} s")
total = sum(st.values())
assets = st.get("resample", 0.0) + st.get("write", 0.0)
print(f"  resample + write {assets:.1f} s of {total:.1f} s: {100 * assets / total:.1f} %")
if r["steps"]:
    per = st['simulate'] / r['steps']
    print(f"  per step {per:.3f} s")
    steps100 = r["steps"] * 100.0 / r["years"] if r["years"] else 0
    if steps100 and r["years"] < 100:
        t100 = total - st['simulate'] + per * steps100
        print(f"  at 100 years ({steps100:.0f} steps at this rate): resample + write {100 * assets / t100:.1f} % of {t100:.0f} s")
print(f"  surface {r['surface_vertices']} vertices, {r['surface_triangles']} triangles at {r['voxel_size']:.4g} m")
for o in r["outputs"]:
    print(f"  {o['path'].split('/')[-1]:16s} {o['bytes'] / 1e6:8.1f} MB")
print(f"  eroded {r['eroded_volume']:.4e} m3, worst mass balance {max(r['mass_balance'].values()):.1e}")
PY
