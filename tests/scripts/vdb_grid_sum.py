"""Reads one grid of a .vdb with pyopenvdb (Debian's /usr/bin/python3) and
prints, as JSON, the sum of its values over the active bounding box, how many
are above a threshold, and the largest.
Usage: vdb_grid_sum.py FILE GRID THRESHOLD"""
import json
import sys

import numpy as np
import pyopenvdb as vdb

grid = vdb.read(sys.argv[1], sys.argv[2])
lo, hi = grid.evalActiveVoxelBoundingBox()
values = np.zeros(tuple(h - l + 1 for l, h in zip(lo, hi)), dtype=np.float32)
grid.copyToArray(values, ijk=lo)
threshold = float(sys.argv[3])
print(json.dumps({
    "sum": float(values.sum(dtype=np.float64)),
    "above": int((values > threshold).sum()),
    "max": float(values.max()),
}))
