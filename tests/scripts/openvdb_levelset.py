"""OpenVDB's own level set of a triangle mesh, for comparison with ours.
Runs under Debian's /usr/bin/python3 (pyopenvdb). Usage:
  openvdb_levelset.py POINTS TRIS VOXEL_SIZE HALF_WIDTH OUT [--time]
POINTS: float64 xyz triples; TRIS: uint32 index triples (little endian).
OUT: per active voxel, int32 i, j, k and float32 value (16 bytes), in the order
OpenVDB iterates them. With --time, prints the seconds createLevelSetFromPolygons took."""
import sys
import time

import numpy as np
import pyopenvdb as vdb

pts = np.fromfile(sys.argv[1], dtype="<f8").reshape(-1, 3).astype(np.float32)
tris = np.fromfile(sys.argv[2], dtype="<u4").reshape(-1, 3).astype(np.int32)
vs = float(sys.argv[3])
hw = float(sys.argv[4])
t0 = time.perf_counter()
grid = vdb.FloatGrid.createLevelSetFromPolygons(
    pts, triangles=tris, transform=vdb.createLinearTransform(voxelSize=vs), halfWidth=hw
)
elapsed = time.perf_counter() - t0
rec = []
for item in grid.citerOnValues():
    if item.count != 1:
        raise SystemExit("unexpected active tile in a level set")
    rec.append((item.min[0], item.min[1], item.min[2], item.value))
arr = np.array(rec, dtype=[("i", "<i4"), ("j", "<i4"), ("k", "<i4"), ("v", "<f4")])
arr.tofile(sys.argv[5])
if "--time" in sys.argv:
    print(f"{elapsed:.4f}")
