"""Where a cage leaves the surface uncovered: clusters of the /Cage/uncovered
points of a `stoneweather slabs ... -o cage.usda` file, biggest first.

    .tools/venv/bin/python scripts/diag/cage_misses.py cage.usda MESH.obj

Needs usd-core, trimesh and scipy in the venv (`pip install scipy`; the test
tools install the others). Prints each cluster's size, mean point and extent
as a fraction of the mesh's bounding-box diagonal (single linkage at 2 %).
"""
import sys

import numpy as np
import trimesh
from pxr import Usd, UsdGeom
from scipy.cluster.hierarchy import fcluster, linkage

stage = Usd.Stage.Open(sys.argv[1])
points = np.array(UsdGeom.Points(stage.GetPrimAtPath("/Cage/uncovered")).GetPointsAttr().Get())
print(len(points), "uncovered samples")
mesh = trimesh.load(sys.argv[2], force="mesh")
diagonal = np.linalg.norm(mesh.bounds[1] - mesh.bounds[0])
if len(points) > 1:
    labels = fcluster(linkage(points, "single"), 0.02 * diagonal, "distance")
    for label in sorted(set(labels), key=lambda l: -(labels == l).sum())[:12]:
        q = points[labels == label]
        extent = (q.max(0) - q.min(0)) / diagonal
        print(len(q), np.round(q.mean(0), 4), "extent", np.round(extent, 3))
