"""Compares grids of OpenVDB files, voxel by voxel, with pyopenvdb (OpenVDB 10).

    vdb_compare.py REF.vdb OUT.vdb MODE [REF2 OUT2 MODE2 ...]

MODE is "exact" (f32 values bit-identical) or "half" (OUT's values must equal
REF's rounded to binary16, which is what writing as half does). For every grid
of REF, OUT must hold a grid of the same name, type, class, background,
transform and active voxel count, with every active voxel (tiles expanded) at
the same coordinate with the same value, and every inactive leaf voxel with the
same value. Prints one JSON line per pair; exits 1 on the first difference.
"""
import json
import sys

import numpy as np
import pyopenvdb as vdb


def half(v):
    if isinstance(v, tuple):
        return tuple(float(np.float32(np.float16(np.float32(c)))) for c in v)
    return float(np.float32(np.float16(np.float32(v))))


def f32(v):
    if isinstance(v, tuple):
        return tuple(float(np.float32(c)) for c in v)
    return float(np.float32(v))


def expand(it):
    out = {}
    for item in it:
        lo, hi = item.min, item.max
        for i in range(lo[0], hi[0] + 1):
            for j in range(lo[1], hi[1] + 1):
                for k in range(lo[2], hi[2] + 1):
                    out[(i, j, k)] = item.value
    return out


def leaf_off(grid):
    out = {}
    for item in grid.citerOffValues():
        if item.count == 1:
            out[item.min] = item.value
    return out


def fail(msg):
    print("MISMATCH: " + msg)
    sys.exit(1)


args = sys.argv[1:]
for p in range(0, len(args), 3):
    ref_path, out_path, mode = args[p:p + 3]
    conv = half if mode == "half" else f32
    ref_grids, _ = vdb.readAll(ref_path)
    out_grids, _ = vdb.readAll(out_path)
    outs = {g.name: g for g in out_grids}
    if len(out_grids) != len(ref_grids):
        fail(f"{out_path}: {len(out_grids)} grids, {ref_path} has {len(ref_grids)}")
    checked = 0
    for r in ref_grids:
        o = outs.get(r.name)
        if o is None:
            fail(f"{out_path}: no grid {r.name!r}")
        where = f"{out_path} grid {r.name!r}"
        if type(o) is not type(r):
            fail(f"{where}: type {type(o).__name__} vs {type(r).__name__}")
        if o.gridClass != r.gridClass:
            fail(f"{where}: class {o.gridClass} vs {r.gridClass}")
        if conv(o.background) != conv(r.background):
            fail(f"{where}: background {o.background} vs {r.background}")
        if o.transform.voxelSize() != r.transform.voxelSize():
            fail(f"{where}: voxel size {o.transform.voxelSize()} vs {r.transform.voxelSize()}")
        for ijk in [(0, 0, 0), (1, -2, 3), (-100, 50, 7)]:
            if o.transform.indexToWorld(ijk) != r.transform.indexToWorld(ijk):
                fail(f"{where}: indexToWorld{ijk} {o.transform.indexToWorld(ijk)} vs "
                     f"{r.transform.indexToWorld(ijk)}")
        if o.activeVoxelCount() != r.activeVoxelCount():
            fail(f"{where}: {o.activeVoxelCount()} active voxels vs {r.activeVoxelCount()}")
        ro, oo = expand(r.citerOnValues()), expand(o.citerOnValues())
        if ro.keys() != oo.keys():
            diff = sorted(set(ro) ^ set(oo))[:5]
            fail(f"{where}: active coordinates differ, e.g. {diff}")
        for ijk, v in ro.items():
            if oo[ijk] != conv(v):
                fail(f"{where}: value at {ijk} is {oo[ijk]!r}, expected {conv(v)!r} ({mode})")
        ra, oa = r.getConstAccessor(), o.getConstAccessor()
        for ijk, v in leaf_off(r).items():
            if conv(oa.getValue(ijk)) != conv(v) or oa.isValueOn(ijk):
                fail(f"{where}: inactive value at {ijk} is {oa.getValue(ijk)!r}, expected {v!r}")
        checked += len(ro)
    print(json.dumps({"ref": ref_path, "out": out_path, "mode": mode, "grids": len(ref_grids),
                      "active_voxels_checked": checked}))
