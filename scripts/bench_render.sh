#!/usr/bin/env bash
# The renderer's estimators on the marble bunny, in one sitting: path tracing
# by delta tracking and by the paper's ray marching (--photons 0), and the
# photon map, each timed, with the mean per-pixel standard error it reached and
# the RMS difference of each frame from a longer path-traced reference.
#
#   scripts/bench_render.sh [WIDTH HEIGHT] [BINARY]
#
# WIDTH x HEIGHT defaults to 160 x 120. Prints wall clock and peak memory
# (/usr/bin/time) and the summary of each run.
set -euo pipefail
cd "$(dirname "$0")/.."
w="${1:-160}"
h="${2:-120}"
bin="${3:-}"
if [ -z "$bin" ]; then
  cargo build --release --quiet
  bin=target/release/stoneweather
fi
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
mesh=fixtures/meshes/stanford-bunny.obj
run() {
  local name="$1"; shift
  /usr/bin/time -f "$name: wall %e s, max RSS %M kB" "$bin" render "$mesh" -o "$out/$name.exr" \
    --width "$w" --height "$h" --json "$@" > "$out/$name.json"
  python3 - "$out/$name.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"  {s['spp']} spp, {s['photons']} photons: mean {[round(v, 4) for v in s['mean']]}, "
      f"mean standard error {[round(v, 4) for v in s['standard_error']]}, {s['seconds']:.1f} s")
PY
}
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
run reference --spp 32 --photons 0 --seed 11
run delta --spp 8 --photons 0
run march --spp 8 --photons 0 --tracking march
run photons --spp 8 --photons 200000
run photons_1m --spp 8 --photons 1000000
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
# RMS difference from the reference over the stone's pixels (alpha 1), per
# channel mean, through OpenImageIO's oiiotool.
for name in delta march photons photons_1m; do
  printf '%s vs reference: ' "$name"
  oiiotool "$out/$name.exr" --ch R,G,B "$out/reference.exr" --ch R,G,B --sub --powc 2 \
    -o "$out/d2.exr" >/dev/null
  oiiotool --stats "$out/d2.exr" | grep "Stats Avg" | awk '{printf "RMS %.4f %.4f %.4f\n", sqrt($3), sqrt($4), sqrt($5)}'
done
