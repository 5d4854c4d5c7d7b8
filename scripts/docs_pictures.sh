#!/usr/bin/env bash
# The demo column before and after weathering, rendered by Blender headless
# from the job's weathered.glb: docs/pictures/column-before.png (0 years) and
# docs/pictures/column-after.png (the demo's 20 industrial years at
# --intensity 10); and as our own renderer sees the stone, the demo's frames
# (docs/pictures/column-render-before.png, -after.png, path traced, 100 x 200
# at 4 samples) and the marble bunny (docs/pictures/bunny-render.png, 480 x
# 360, 16 samples, a million photons), fresh (bunny-render.png) and after 20
# industrial years at --intensity 3, its folder rendered with its grids
# (bunny-weathered-render.png: soot, salt, iron stain and decay in the
# medium); the same bunny by Blender (bunny-before.png, bunny-after.png);
# and a limestone column in rain from its front, from the front and the back
# (column-washed-front.png, column-washed-back.png). Needs Debian's blender and a
# release build.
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
# The marble bunny before and after 20 industrial years at --intensity 3, on a cage
# of 300 slabs of 12³ (1 mm voxels): Blender's view of the weathered surface's albedo
# (bunny-before.png, bunny-after.png) and our renderer's, with the grids in the medium.
"$bin" weather fixtures/meshes/stanford-bunny.obj -o "$tmp/bunny-fresh" --slabs 300 \
  --resolution 12 --environment industrial --years 0 --outputs glb >/dev/null
"$bin" weather fixtures/meshes/stanford-bunny.obj -o "$tmp/bunny-weathered" --slabs 300 \
  --resolution 12 --environment industrial --intensity 3 --years 20 --outputs vdb,ply,glb >/dev/null
for which in fresh weathered; do
  name=$([ "$which" = fresh ] && echo before || echo after)
  blender -b --factory-startup --python-exit-code 1 --python scripts/blender_render.py -- \
    "$tmp/bunny-$which/weathered.glb" "$PWD/docs/pictures/bunny-$name.png" 480 480 >/dev/null
done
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
echo "wrote docs/pictures/column-{before,after}.png, column-render-{before,after}.png, bunny-render.png, bunny-{before,after}.png, bunny-weathered-render.png, column-washed-{front,back}.png"
