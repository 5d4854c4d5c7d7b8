#!/usr/bin/env bash
# Time to reach Mitsuba 3's RMSE (scalar_rgb, volpath, 256 spp) on the
# Mitsuba comparison's scene (a), ours against Mitsuba, in one sitting:
#
#   scripts/bench_mitsuba.sh [SIZE]
#
# SIZE x SIZE pixels (default 64). Needs the test tools (.tools/venv with
# mitsuba and OpenImageIO: scripts/install-test-tools.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
size="${1:-64}"
cargo build --release --quiet --example render_sphere
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
target/release/examples/render_sphere --obj "$tmp/sphere.obj"
.tools/venv/bin/python scripts/bench_mitsuba.py "$tmp/sphere.obj" "$size" target/release/examples/render_sphere
