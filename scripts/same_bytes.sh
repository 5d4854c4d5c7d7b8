#!/usr/bin/env bash
# Checks that a change left the outputs byte-identical: runs the same jobs
# with two builds (`demo`; `weather` on the bunny; `slabs` on spot; `voxelize`
# and `surface` on the bunny; `voxelize` of the .glb, .usdc and .usda meshes
# and two OBJ; `quarry` slices of the four stones) and
# compares every file they write, report.json and summaries with their
# timings and the output folder's path removed.
#   scripts/same_bytes.sh OLD_BINARY [NEW_BINARY]
# NEW_BINARY defaults to a fresh release build of this tree. Prints one line
# per file, "same" or "DIFFERENT", and exits 1 if any differs.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
old="$(realpath "$1")"
new="${2:-}"
if [ -z "$new" ]; then
  (cd "$root" && cargo build --release --quiet)
  new="$root/target/release/stoneweather"
fi
new="$(realpath "$new")"
meshes="$root/fixtures/meshes"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
run() {
  local bin="$1" out="$2"
  mkdir -p "$out"
  (cd "$out" && "$bin" demo --out demo >/dev/null)
  "$bin" weather "$meshes/stanford-bunny.obj" -o "$out/weather" --slabs 60 --resolution 6 --years 5 \
    --environment industrial --intensity 20 --epochs 2 --target-triangles 5000 >/dev/null 2>&1
  "$bin" slabs "$meshes/spot.obj" -o "$out/spot-cage.usda" --slabs 100 --density --json > "$out/slabs.json" 2>/dev/null
  "$bin" voxelize "$meshes/stanford-bunny.obj" -o "$out/bunny.vdb" --dim 128 --json > "$out/voxelize.json"
  "$bin" surface "$out/weather/weathered.vdb" -o "$out/surface.ply" --json > "$out/surface.json"
  for m in stanford-bunny.glb chess-rook.usdc utah-teapot.usda fandisk.obj teapot.obj; do
    "$bin" voxelize "$meshes/$m" -o "$out/vox-$m.vdb" --dim 64 --fill-interior >/dev/null
  done
  for stone in granite marble sandstone limestone; do
    "$bin" quarry --stone "$stone" --slice x=0.3 --seed 3 --size 256 -o "$out/quarry-$stone.png" >/dev/null
  done
}
run "$old" "$work/old"
run "$new" "$work/new"
status=0
cd "$work/old"
while IFS= read -r f; do
  a="$work/old/$f"; b="$work/new/$f"
  if [ ! -e "$b" ]; then echo "MISSING in new: $f"; status=1; continue; fi
  case "$f" in
    *.json)
      norm='import json,sys
def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in ("stage_seconds", "seconds", "elapsed_s")}
    if isinstance(v, list):
        return [strip(x) for x in v]
    if isinstance(v, str):
        return v.replace(sys.argv[2], "OUT")
    return v
print(json.dumps(strip(json.load(open(sys.argv[1]))), sort_keys=True))'
      if [ "$(python3 -c "$norm" "$a" "$work/old")" = "$(python3 -c "$norm" "$b" "$work/new")" ]; then echo "same      $f (timings removed)"; else echo "DIFFERENT $f"; status=1; fi ;;
    *)
      if cmp -s "$a" "$b"; then echo "same      $f"; else echo "DIFFERENT $f"; status=1; fi ;;
  esac
done < <(find . -type f | sed 's|^\./||' | sort)
(cd "$work/new" && find . -type f | sed 's|^\./||' | sort) | while IFS= read -r f; do
  [ -e "$work/old/$f" ] || { echo "NEW only: $f"; }
done
exit "$status"
