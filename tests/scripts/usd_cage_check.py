"""Opens a stage with usd-core and prints, as JSON, every Mesh prim's path,
face count, point count, the set of face sizes and whether the points are
finite; every Points prim's path, point count, width count, smallest width
and whether its points are finite; the stage's upAxis and metersPerUnit;
and what pxr.UsdValidation (every registered validator) reports."""
import json
import math
import sys

from pxr import Usd, UsdGeom, UsdValidation

stage = Usd.Stage.Open(sys.argv[1])
if stage is None:
    sys.exit("usd-core cannot open " + sys.argv[1])
out = {
    "up_axis": UsdGeom.GetStageUpAxis(stage),
    "meters_per_unit": UsdGeom.GetStageMetersPerUnit(stage),
    "default_prim": str(stage.GetDefaultPrim().GetPath()) if stage.GetDefaultPrim() else None,
    "meshes": [],
    "points": [],
}
for prim in stage.Traverse():
    if prim.IsA(UsdGeom.Points):
        pts = UsdGeom.Points(prim)
        points = pts.GetPointsAttr().Get() or []
        widths = pts.GetWidthsAttr().Get() or []
        out["points"].append({
            "path": str(prim.GetPath()),
            "points": len(points),
            "widths": len(widths),
            "widths_interpolation": pts.GetWidthsInterpolation(),
            "min_width": min(widths) if len(widths) else None,
            "finite": all(math.isfinite(c) for p in points for c in p),
        })
        continue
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
ctx = UsdValidation.ValidationContext(
    UsdValidation.ValidationRegistry().GetOrLoadAllValidators())
out["validation_errors"] = [
    "%s: %s" % (e.GetName(), e.GetMessage()) for e in ctx.Validate(stage)]
print(json.dumps(out))
