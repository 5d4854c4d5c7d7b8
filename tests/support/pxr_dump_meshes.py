"""Independent reference for tests/readers_usd.rs: dumps every UsdGeomMesh of
a stage in world space (meters) using Pixar's USD (usd-core, `pxr`).

usage: pxr_dump_meshes.py [--earliest] IN OUT [IN OUT ...]

For each stage IN, writes OUT with lines
    meta <metersPerUnit> <upAxis>
    prim <path> <points> <faces> <holes> <triangles> <orientation>
    p <x> <y> <z>            (one per point, repr precision)
Prims are those of the default traversal (Usd.Stage.Traverse) that are
UsdGeom.Mesh. World points are XformCache(time).GetLocalToWorldTransform
applied to the points, times UsdGeom.GetStageMetersPerUnit. The triangle count
is sum(count - 2) over faces not in holeIndices. Time is Usd.TimeCode.Default(),
or EarliestTime with --earliest.
"""
import sys
from pxr import Usd, UsdGeom, Gf

args = sys.argv[1:]
time = Usd.TimeCode.Default()
if args and args[0] == "--earliest":
    time = Usd.TimeCode.EarliestTime()
    args = args[1:]
for src, dst in zip(args[0::2], args[1::2]):
    stage = Usd.Stage.Open(src)
    mpu = UsdGeom.GetStageMetersPerUnit(stage)
    cache = UsdGeom.XformCache(time)
    out = [f"meta {mpu!r} {UsdGeom.GetStageUpAxis(stage)}"]
    for prim in stage.Traverse():
        if not prim.IsA(UsdGeom.Mesh):
            continue
        mesh = UsdGeom.Mesh(prim)
        pts = mesh.GetPointsAttr().Get(time) or []
        counts = list(mesh.GetFaceVertexCountsAttr().Get(time) or [])
        holes = set(mesh.GetHoleIndicesAttr().Get(time) or [])
        tris = sum(c - 2 for f, c in enumerate(counts) if f not in holes)
        m = cache.GetLocalToWorldTransform(prim)
        orient = mesh.GetOrientationAttr().Get(time)
        out.append(f"prim {prim.GetPath()} {len(pts)} {len(counts)} {len(holes)} {tris} {orient}")
        for p in pts:
            w = m.Transform(Gf.Vec3d(p)) * mpu
            out.append(f"p {w[0]!r} {w[1]!r} {w[2]!r}")
    with open(dst, "w") as f:
        f.write("\n".join(out) + "\n")
