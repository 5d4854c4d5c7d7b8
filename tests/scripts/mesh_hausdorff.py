"""Symmetric Hausdorff distance between OpenVDB's mesh of a grid (an .npz
from vdb_ls2mesh.py) and our mesh file (any format trimesh reads,
process=False).

usage: mesh_hausdorff.py OPENVDB.npz OURS.ply

Each side is sampled at its vertices and 100,000 random surface points; each
sample's distance is to the closest point on the other mesh's triangles
(libigl's point_mesh_squared_distance). Prints JSON with the distances in world units
and in voxels."""
import json
import sys

import igl
import numpy as np
import trimesh

z = np.load(sys.argv[1])
h = float(z["voxel_size"])
a = trimesh.Trimesh(z["points"], z["faces"], process=False)
b = trimesh.load(sys.argv[2], process=False, force="mesh")


def one_way(src, dst):
    pts = np.vstack([src.vertices, trimesh.sample.sample_surface(src, 100000, seed=1)[0]])
    d2, _, _ = igl.point_mesh_squared_distance(
        pts, np.asarray(dst.vertices, dtype=np.float64), np.asarray(dst.faces, dtype=np.int64))
    return float(np.sqrt(d2).max())


ab = one_way(a, b)
ba = one_way(b, a)
print(json.dumps({"voxel_size": h, "openvdb_faces": int(len(a.faces)),
                  "ours_faces": int(len(b.faces)), "openvdb_to_ours": ab,
                  "ours_to_openvdb": ba, "hausdorff_voxels": max(ab, ba) / h}))
