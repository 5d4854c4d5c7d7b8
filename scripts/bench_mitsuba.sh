#!/usr/bin/env bash
# Time to reach Mitsuba 3's RMSE (scalar_rgb, volpath), ours against Mitsuba,
# in one sitting:
#
#   scripts/bench_mitsuba.sh [SIZE]                  scene (a), SIZE x SIZE (64)
#   scripts/bench_mitsuba.sh bunny DIR [W H]         a weather folder's medium
#                                                    baked at 1 mm (32 x 24)
#
# Scene (a) is the Mitsuba comparison's dielectric sphere; `bunny` bakes the
# weathered stone of DIR (e.g. the Stanford bunny's weather folder) into a
# grid inside its weathered surface (examples/weathered_grid.rs). Needs the
# test tools (.tools/venv with mitsuba and OpenImageIO:
# scripts/install-test-tools.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
if [ "${1:-}" = bunny ]; then
  dir="$2"
  cargo build --release --quiet --example weathered_grid
  target/release/examples/weathered_grid bake "$dir" 0.001 "$tmp/baked" > /dev/null
  .tools/venv/bin/python scripts/bench_mitsuba.py bunny "$tmp/baked" "${3:-32}" "${4:-24}" \
    target/release/examples/weathered_grid
else
  size="${1:-64}"
  cargo build --release --quiet --example render_sphere
  target/release/examples/render_sphere --obj "$tmp/sphere.obj"
  .tools/venv/bin/python scripts/bench_mitsuba.py sphere "$tmp/sphere.obj" "$size" \
    target/release/examples/render_sphere
fi
