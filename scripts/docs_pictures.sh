#!/usr/bin/env bash
# The demo column before and after weathering, rendered by Blender headless
# from the job's weathered.glb: docs/pictures/column-before.png (0 years) and
# docs/pictures/column-after.png (the demo's 20 industrial years at
# --intensity 50). Needs Debian's blender and a release build.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/stoneweather
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
"$bin" weather fixtures/demo/column.obj -o "$tmp/before" --slabs 60 --resolution 6 \
  --years 0 --environment industrial --outputs glb
"$bin" demo --out "$tmp/after" >/dev/null
for which in before after; do
  blender -b --factory-startup --python-exit-code 1 --python scripts/blender_render.py -- \
    "$tmp/$which/weathered.glb" "$PWD/docs/pictures/column-$which.png" >/dev/null
done
echo "wrote docs/pictures/column-before.png docs/pictures/column-after.png"
