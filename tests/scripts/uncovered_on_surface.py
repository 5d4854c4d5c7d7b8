"""Reads the Points prim /Cage/uncovered of a cage stage with usd-core and
the input mesh with trimesh, and prints as JSON: how many points, the
largest distance from a point to the mesh (libigl's point-mesh distance),
the area the points stand for (the sum of their widths squared) and the
mesh's whole surface area."""
import json
import sys

import igl
import numpy as np
import trimesh
from pxr import Usd, UsdGeom

mesh = trimesh.load(sys.argv[1], force="mesh", process=False)
stage = Usd.Stage.Open(sys.argv[2])
if stage is None:
    sys.exit("usd-core cannot open " + sys.argv[2])
prim = stage.GetPrimAtPath("/Cage/uncovered")
if not prim or not prim.IsA(UsdGeom.Points):
    sys.exit("no Points prim /Cage/uncovered in " + sys.argv[2])
pts = UsdGeom.Points(prim)
p = np.array(pts.GetPointsAttr().Get() or [], dtype=np.float64).reshape(-1, 3)
w = np.array(pts.GetWidthsAttr().Get() or [], dtype=np.float64)
v = np.asarray(mesh.vertices, dtype=np.float64)
f = np.asarray(mesh.faces, dtype=np.int64)
if len(p):
    d2, _, _ = igl.point_mesh_squared_distance(p, v, f)
    max_dist = float(np.sqrt(d2.max()))
else:
    max_dist = 0.0
print(json.dumps({
    "points": int(len(p)),
    "max_distance": max_dist,
    "area": float((w * w).sum()),
    "mesh_area": float(mesh.area),
    "diagonal": float(np.linalg.norm(v.max(0) - v.min(0))),
}))
