"""Writes, with OpenVDB's own tools (pyopenvdb), a .vdb holding a narrow-band
level set sphere `sphere` (createLevelSetSphere, radius R, centre C, voxel
size H) and a fog volume `fog` of the same sphere, 1 inside and ramping
linearly to 0 over one voxel each side of the surface, so its 0.5 iso lies
on the sphere. Prints {"radius", "center", "voxel_size"} as JSON.

Usage: /usr/bin/python3 vdb_sphere.py OUT.vdb [R CX CY CZ H]"""
import json
import sys

import numpy as np
import pyopenvdb as vdb

out = sys.argv[1]
r, cx, cy, cz, h = (float(x) for x in (sys.argv[2:7] if len(sys.argv) > 6 else (0.3, 0.1, -0.2, 0.05, 0.01)))
sphere = vdb.createLevelSetSphere(radius=r, center=(cx, cy, cz), voxelSize=h, halfWidth=3.0)
sphere.name = "sphere"

# The fog on a dense block of index space around the sphere.
n = int(np.ceil((r + 3 * h) / h))
lo = [int(np.floor(c / h)) - n for c in (cx, cy, cz)]
size = 2 * n + 2
idx = np.indices((size, size, size), dtype=np.float64)
pos = [(idx[a] + lo[a]) * h for a in range(3)]
dist = np.sqrt((pos[0] - cx) ** 2 + (pos[1] - cy) ** 2 + (pos[2] - cz) ** 2) - r
fog_values = np.clip(0.5 - dist / (2 * h), 0.0, 1.0).astype(np.float32)
fog = vdb.FloatGrid(0.0)
fog.transform = vdb.createLinearTransform(voxelSize=h)
fog.copyFromArray(fog_values, ijk=tuple(lo), tolerance=0.0)
fog.name = "fog"
fog.gridClass = vdb.GridClass.FOG_VOLUME
vdb.write(out, grids=[sphere, fog])
print(json.dumps({"radius": r, "center": [cx, cy, cz], "voxel_size": h}))
