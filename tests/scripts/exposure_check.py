"""Opens an exposure output with an independent reader and prints what it holds
as JSON: trimesh for .ply, Pixar's USD (pxr) with UsdValidation for .usda."""
import json, sys
import numpy as np

path = sys.argv[1]
out = {}
if path.endswith(".ply"):
    import trimesh
    m = trimesh.load(path, process=False)
    data = m.metadata["_ply_raw"]["vertex"]["data"]
    out["vertices"] = int(len(m.vertices))
    out["faces"] = int(len(m.faces))
    out["properties"] = list(data.dtype.names)
    for name in ("wetness", "deposit", "salt"):
        v = np.asarray(data[name], dtype=float)
        out[name] = {"min": float(v.min()), "max": float(v.max()), "dtype": str(data.dtype[name]),
                     "values": v.tolist()}
    out["colors"] = int(len(m.visual.vertex_colors))
    c = np.asarray(m.visual.vertex_colors)[:, :3].astype(float) / 255.0
    out["color_matches_maps"] = bool(np.allclose(c[:, 2], np.asarray(data["wetness"]), atol=1 / 255 + 1e-6))
else:
    from pxr import Usd, UsdGeom, UsdValidation
    stage = Usd.Stage.Open(path)
    ctx = UsdValidation.ValidationContext(UsdValidation.ValidationRegistry().GetOrLoadAllValidators())
    errors = ctx.Validate(stage)
    out["validation"] = [f"{e.GetName()}: {e.GetMessage()}" for e in errors]
    mesh = UsdGeom.Mesh(stage.GetDefaultPrim().GetChildren()[0])
    out["vertices"] = len(mesh.GetPointsAttr().Get())
    out["faces"] = len(mesh.GetFaceVertexCountsAttr().Get())
    out["up_axis"] = UsdGeom.GetStageUpAxis(stage)
    out["meters_per_unit"] = UsdGeom.GetStageMetersPerUnit(stage)
    api = UsdGeom.PrimvarsAPI(mesh.GetPrim())
    for name in ("wetness", "deposit", "salt", "displayColor"):
        pv = api.GetPrimvar(name)
        v = np.asarray(pv.Get(), dtype=float)
        out[name] = {"min": float(v.min()), "max": float(v.max()), "count": int(len(v)),
                     "interpolation": pv.GetInterpolation(), "type": str(pv.GetTypeName()),
                     "values": v.tolist() if v.ndim == 1 else []}
print(json.dumps(out))
