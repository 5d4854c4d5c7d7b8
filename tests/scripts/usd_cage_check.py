"""Opens a stage with usd-core and prints, as JSON, every Mesh prim's path,
face count, point count, the set of face sizes and whether the points are
finite; plus the stage's upAxis and metersPerUnit."""
import json
import math
import sys

from pxr import Usd, UsdGeom

stage = Usd.Stage.Open(sys.argv[1])
if stage is None:
    sys.exit("usd-core cannot open " + sys.argv[1])
out = {
    "up_axis": UsdGeom.GetStageUpAxis(stage),
    "meters_per_unit": UsdGeom.GetStageMetersPerUnit(stage),
    "default_prim": str(stage.GetDefaultPrim().GetPath()) if stage.GetDefaultPrim() else None,
    "meshes": [],
}
for prim in stage.Traverse():
    if not prim.IsA(UsdGeom.Mesh):
        continue
    mesh = UsdGeom.Mesh(prim)
    counts = list(mesh.GetFaceVertexCountsAttr().Get() or [])
    indices = list(mesh.GetFaceVertexIndicesAttr().Get() or [])
    points = mesh.GetPointsAttr().Get() or []
    out["meshes"].append({
        "path": str(prim.GetPath()),
        "faces": len(counts),
        "points": len(points),
        "face_sizes": sorted(set(counts)),
        "indices_in_range": all(0 <= i < len(points) for i in indices),
        "finite": all(math.isfinite(c) for p in points for c in p),
    })
print(json.dumps(out))
