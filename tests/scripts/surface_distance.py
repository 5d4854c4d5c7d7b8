"""Distances from a weathered surface to the input mesh, with libigl.

usage: surface_distance.py INPUT_MESH SURFACE_MESH [--skip-below Y]

Prints JSON: {"vertices", "faces", "max", "p99", "mean"} of the exact
point-to-mesh distance (libigl point_mesh_squared_distance) from every vertex
of SURFACE_MESH (and from the centroid of each of its faces) to INPUT_MESH,
both loaded by trimesh with process=False. --skip-below Y leaves out points
whose up coordinate (Y) is below Y (the bunny's open base, closed by the
winding number with a cap the input does not have)."""
import json
import sys

import igl
import numpy as np
import trimesh

args = sys.argv[1:]
skip = None
if "--skip-below" in args:
    i = args.index("--skip-below")
    skip = float(args[i + 1])
    del args[i:i + 2]
src = trimesh.load(args[0], process=False, force="mesh")
out = trimesh.load(args[1], process=False, force="mesh")
V = np.asarray(src.vertices, dtype=np.float64)
F = np.asarray(src.faces, dtype=np.int64)
P = np.asarray(out.vertices, dtype=np.float64)
C = P[np.asarray(out.faces)].mean(axis=1)
if skip is not None:
    P = P[P[:, 1] >= skip]
    C = C[C[:, 1] >= skip]
pts = np.vstack([P, C])
d2, _, _ = igl.point_mesh_squared_distance(pts, V, F)
d = np.sqrt(d2)
print(json.dumps({
    "max_vertices": float(d[:len(P)].max()),
    "max_centroids": float(d[len(P):].max()),
    "vertices": int(len(P)),
    "faces": int(len(out.faces)),
    "points": int(len(pts)),
    "max": float(d.max()),
    "p99": float(np.percentile(d, 99)),
    "mean": float(d.mean()),
}))
