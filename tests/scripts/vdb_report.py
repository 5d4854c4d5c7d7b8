"""Prints, as JSON, what pyopenvdb (OpenVDB 10) reports for each grid of a file:
{"grids": [{name, type, class, voxel_size, active_voxels, bbox_min, bbox_max,
min, max, half}]}, the keys of `stoneweather inspect --json`."""
import json
import sys

import pyopenvdb as vdb

grids, _ = vdb.readAll(sys.argv[1])
meta = {m.name: m.metadata for m in vdb.readAllGridMetadata(sys.argv[1])}
out = []
for g in grids:
    lo, hi = g.evalActiveVoxelBoundingBox()
    mn, mx = g.evalMinMax()
    out.append({
        "name": g.name,
        "type": g.valueTypeName,
        "class": str(g.gridClass),
        "voxel_size": g.transform.voxelSize()[0],
        "active_voxels": g.activeVoxelCount(),
        "bbox_min": list(lo),
        "bbox_max": list(hi),
        "min": list(mn) if isinstance(mn, tuple) else mn,
        "max": list(mx) if isinstance(mx, tuple) else mx,
        "half": bool(meta[g.name].get("is_saved_as_half_float", False)),
        "compression": meta[g.name].get("file_compression"),
    })
print(json.dumps({"grids": out}))
