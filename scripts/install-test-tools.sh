#!/usr/bin/env bash
# Installs the independent tools the test suite checks our outputs with.
# Idempotent: re-running skips what is already present.
#   - Debian: OpenVDB 10 (vdb_print, vdb_tool, pyopenvdb for /usr/bin/python3),
#     OpenImageIO tools, python3-venv, Blender 3.4 (headless glTF + .vdb import
#     and Cycles render, tests/scripts/blender_check.py).
#   - PyPI, in .tools/venv: trimesh, usd-core, libigl, pymeshlab (MeshLab's own
#     readers), Mitsuba 3 (the reference renderer, scalar_rgb), OpenImageIO's
#     Python module (reads our EXR frames), numpy (kept apart from
#     Debian's numpy 1.24 that pyopenvdb needs; see ../shared/reference/validators.md).
#   - npm, in .tools/node: gltf-validator.
#   - rustup: clippy, for the house rules (scripts/house_check.sh).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
tools="$root/.tools"
mkdir -p "$tools"

if ! cargo clippy --version >/dev/null 2>&1 && command -v rustup >/dev/null 2>&1; then
  rustup component add clippy
fi

need_apt=0
command -v vdb_print >/dev/null 2>&1 || need_apt=1
/usr/bin/python3 -c 'import pyopenvdb' >/dev/null 2>&1 || need_apt=1
/usr/bin/python3 -c 'import venv, ensurepip' >/dev/null 2>&1 || need_apt=1
command -v oiiotool >/dev/null 2>&1 || need_apt=1
command -v blender >/dev/null 2>&1 || need_apt=1
# pymeshlab's wheel links libGL, libOpenGL, fontconfig and X11 client libraries.
for lib in libGL.so.1 libOpenGL.so.0 libfontconfig.so.1 libX11.so.6; do
  ldconfig -p 2>/dev/null | grep -q "$lib" || need_apt=1
done
if [ "$need_apt" = 1 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq libopenvdb-tools python3-openvdb python3-venv python3-numpy openimageio-tools blender \
    libgl1 libopengl0 libglx0 libfontconfig1 libx11-6 >/dev/null
fi

venv="$tools/venv"
if [ ! -x "$venv/bin/python" ]; then
  /usr/bin/python3 -m venv "$venv"
fi
if ! "$venv/bin/python" -c 'import trimesh, pxr, igl, numpy, PIL, jsonschema, pymeshlab, mitsuba, OpenImageIO' >/dev/null 2>&1; then
  "$venv/bin/pip" install -q --disable-pip-version-check \
    'numpy>=1.26' 'trimesh>=4' 'usd-core' 'libigl' 'scipy' 'pillow' 'jsonschema' 'pymeshlab' \
    'mitsuba>=3.5' 'openimageio'
fi

node_dir="$tools/node"
if [ ! -d "$node_dir/node_modules/gltf-validator" ]; then
  mkdir -p "$node_dir"
  (cd "$node_dir" && npm init -y >/dev/null 2>&1 && npm install --silent --no-audit --no-fund gltf-validator >/dev/null)
fi
echo "test tools ready in $tools"
