#!/usr/bin/env bash
# The demo column before and after weathering, rendered by Blender headless
# from the job's weathered.glb: docs/pictures/column-before.png (0 years) and
# docs/pictures/column-after.png (the demo's 20 industrial years at
# --intensity 10); and as our own renderer sees the stone, the demo's frames
# (docs/pictures/column-render-before.png, -after.png, path traced, 100 x 200
# at 4 samples) and the marble bunny (docs/pictures/bunny-render.png, 480 x
# 360, 16 samples, a million photons), fresh (bunny-render.png) and after 20
# industrial years at --intensity 10, its folder rendered with its grids
# (bunny-weathered-render.png: soot, salt, iron stain and decay in the
# medium); and a limestone column in rain from its front, from the front and
# the back (column-washed-front.png, column-washed-back.png). Needs Debian's
# blender and a release build.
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
cp "$tmp/after/before.png" docs/pictures/column-render-before.png
cp "$tmp/after/after.png" docs/pictures/column-render-after.png
"$bin" render fixtures/meshes/stanford-bunny.obj -o "$tmp/bunny.exr" --width 480 --height 360 \
  --spp 16 --photons 1000000 >/dev/null
cp "$tmp/bunny.png" docs/pictures/bunny-render.png
"$bin" weather fixtures/meshes/stanford-bunny.obj -o "$tmp/bunny-weathered" --slabs 60 \
  --resolution 4 --environment industrial --intensity 10 --years 20 --outputs vdb,ply >/dev/null
"$bin" render "$tmp/bunny-weathered" -o "$tmp/bunny-weathered.exr" --width 480 --height 360 \
  --spp 16 --photons 1000000 >/dev/null
cp "$tmp/bunny-weathered.png" docs/pictures/bunny-weathered-render.png
# The paper's Figure 9 pattern: a limestone column in industrial air with rain from its
# front (+z), 10 years at --intensity 20: the washed front recedes and stays clean, the
# sheltered back and the capital's underside keep gypsum and soot.
"$bin" weather fixtures/demo/column.obj -o "$tmp/washed" --slabs 60 --resolution 6 \
  --stone limestone --environment industrial --rain-dir 0,-0.6,-0.8 --intensity 20 \
  --years 10 --outputs glb >/dev/null
for side in front back; do
  blender -b --factory-startup --python-exit-code 1 --python scripts/blender_render.py -- \
    "$tmp/washed/weathered.glb" "$PWD/docs/pictures/column-washed-$side.png" 360 540 "$side" >/dev/null
done
echo "wrote docs/pictures/column-{before,after}.png, column-render-{before,after}.png, bunny-render.png, bunny-weathered-render.png, column-washed-{front,back}.png"
