"""Independent reader for the mesh writer tests: loads OBJ, PLY or GLB with
trimesh (process=False, so vertices keep file order and are neither merged nor
split) and writes what it found into the folder OUT as little-endian float64
files, which the Rust test reads:

- vertices.f64 (n x 3), faces.f64 (m x 3);
- colors.f64: vertex colors as trimesh holds them (uint8 RGBA, n x 4), when
  the visual is per-vertex;
- for PLY, every vertex property of `metadata['_ply_raw']` as ply_NAME.f64;
- for GLB, every numeric entry of `vertex_attributes` as attr_NAME.f64.

Prints a one-line JSON summary: counts, the files written, is_watertight and
is_winding_consistent. Usage: trimesh_load.py MESH OUT"""
import json
import os
import sys

import numpy as np
import trimesh

path, out = sys.argv[1], sys.argv[2]
os.makedirs(out, exist_ok=True)
mesh = trimesh.load(path, process=False, force="mesh")
files = []


def save(name, values):
    np.asarray(values, dtype="<f8").reshape(-1).tofile(os.path.join(out, name + ".f64"))
    files.append(name)


save("vertices", mesh.vertices)
save("faces", mesh.faces)
visual = mesh.visual
if getattr(visual, "kind", None) == "vertex":
    save("colors", visual.vertex_colors)
raw = mesh.metadata.get("_ply_raw")
if raw is not None:
    vdata = raw["vertex"]["data"]
    for name in vdata.dtype.names:
        save("ply_" + name, vdata[name])
for name, values in mesh.vertex_attributes.items():
    arr = np.asarray(values)
    if arr.dtype.kind in "fiu":
        save("attr_" + name, arr)
print(
    json.dumps(
        {
            "vertices": len(mesh.vertices),
            "faces": len(mesh.faces),
            "files": files,
            "is_watertight": bool(mesh.is_watertight),
            "is_winding_consistent": bool(mesh.is_winding_consistent),
        }
    )
)
