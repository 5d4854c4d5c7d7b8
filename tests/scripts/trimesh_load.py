"""Independent reader for the mesh writer tests: loads OBJ, PLY or GLB with
trimesh (process=False, so vertices keep file order and are neither merged nor
split) and writes what it found into the folder OUT as little-endian float64
files, which the Rust test reads:

- vertices.f64 (n x 3), faces.f64 (m x 3);
- colors.f64: vertex colors as trimesh holds them (uint8 RGBA, n x 4), when
  the visual is per-vertex (OBJ, PLY); material_colors.f64: the glTF COLOR_0
  values as stored, which trimesh keeps beside the material (n x 3);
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
loaded = trimesh.load(path, process=False)
if isinstance(loaded, trimesh.Scene):
    # A glTF scene: its one mesh, which must sit under an identity transform
    # (the writer adds none). The geometry itself is taken because
    # `Scene.dump` and `force="mesh"` copy it without the COLOR_0 that trimesh
    # keeps beside the material.
    assert len(loaded.geometry) == 1, f"{path}: {len(loaded.geometry)} meshes"
    nodes = loaded.graph.nodes_geometry
    assert len(nodes) == 1, f"{path}: the mesh is used by {len(nodes)} nodes"
    transform, name = loaded.graph[nodes[0]]
    assert np.allclose(transform, np.eye(4), rtol=0, atol=0), transform
    mesh = loaded.geometry[name]
else:
    mesh = loaded
files = []


def save(name, values):
    np.asarray(values, dtype="<f8").reshape(-1).tofile(os.path.join(out, name + ".f64"))
    files.append(name)


save("vertices", mesh.vertices)
save("faces", mesh.faces)
visual = mesh.visual
if getattr(visual, "kind", None) == "vertex":
    save("colors", visual.vertex_colors)
elif "color" in getattr(visual, "vertex_attributes", {}):
    # A glTF primitive with a material: trimesh keeps COLOR_0 as read, beside
    # the material, in the visual's vertex attributes.
    save("material_colors", visual.vertex_attributes["color"])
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
