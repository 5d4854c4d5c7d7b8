"""Reads a .vdb with pyopenvdb (Debian's /usr/bin/python3) and prints one JSON
object: per grid its name, class, voxel size, background, active voxel count,
min/max, and the values at the index coordinates given as I,J,K arguments.
Usage: vdb_probe.py FILE [I,J,K ...]"""
import json
import sys

import pyopenvdb as vdb

grids, meta = vdb.readAll(sys.argv[1])
coords = [tuple(int(c) for c in a.split(",")) for a in sys.argv[2:]]
out = []
for g in grids:
    acc = g.getConstAccessor()
    lo, hi = g.evalMinMax()
    out.append(
        {
            "name": g.name,
            "class": str(g.gridClass),
            "voxel_size": list(g.transform.voxelSize()),
            "background": g.background,
            "active_voxels": g.activeVoxelCount(),
            "min": lo,
            "max": hi,
            "probe": [[acc.getValue(c), acc.isValueOn(c)] for c in coords],
        }
    )
print(json.dumps(out))
