"""Checks a weathered asset stage (stoneweather::io::usda::weathered) with
Pixar's usd-core and OpenVDB, and prints a JSON summary:

{"default_prim", "up_axis", "meters_per_unit", "start", "end",
 "time_codes": [every time code authored on the stage, sorted],
 "validation_errors": [{name, type, message}]   (all registered validators),
 "meshes": [{path, points, faces, bound_material, normals_interpolation,
             subdivision, double_sided, primvars: {name: {type, interpolation,
             count}}, sampled: {attr: [times]},
             first_point: {time: [x, y, z]}, visible: {time: bool}}],
 "materials": {path: {surface_id, diffuse_from: {id, varname} or null,
               roughness, metallic}},
 "volumes": [{path, fields: {relationship name: {prim, fieldName,
              fieldDataType, fieldClass, files: [{time, path, resolved,
              exists, grid_found, grid_type, grid_class, type_ok,
              class_ok}]}}}]}

Times are written as strings of the time code ("default" for an unsampled
value). The grids of each .vdb are listed by tests/scripts/vdb_report.py run
with /usr/bin/python3 (the only interpreter that imports pyopenvdb), so the
two interpreters stay apart and talk through JSON.

A .usdz stage also gets "package": [{name, stored, offset, aligned}] for
each file of the zip (stored: no compression; aligned: its data starts at a
multiple of 64 bytes), and a field whose file lies inside the package is
read through USD's asset resolver (Ar) and checked from a copy.

Usage: weathered_stage_check.py STAGE.usda|STAGE.usdz"""
import json
import os
import struct
import subprocess
import sys
import tempfile
import zipfile

from pxr import Ar, Usd, UsdGeom, UsdShade, UsdValidation, UsdVol

HERE = os.path.dirname(os.path.abspath(__file__))
# fieldDataType -> OpenVDB value type name; fieldClass -> OpenVDB class.
VDB_TYPE = {"float": "float", "half": "float", "double": "double", "int": "int32",
            "int64": "int64", "bool": "bool", "mask": "mask", "float3": "vec3s",
            "half3": "vec3s", "double3": "vec3d", "int3": "vec3i"}
VDB_CLASS = {"levelSet": "level set", "fogVolume": "fog volume",
             "staggered": "staggered", "unknown": "unknown"}

_vdb_cache = {}


_scratch = tempfile.mkdtemp()


def asset_exists(resolved):
    """Whether the resolved path names a file, on disk or inside a package."""
    if "[" in resolved:
        return Ar.GetResolver().OpenAsset(Ar.ResolvedPath(resolved)) is not None
    return os.path.exists(resolved)


def local_copy(resolved):
    """A path on disk holding the asset's bytes (a copy for a packaged one)."""
    if "[" not in resolved:
        return resolved
    asset = Ar.GetResolver().OpenAsset(Ar.ResolvedPath(resolved))
    if asset is None:
        return resolved
    copy = os.path.join(_scratch, "%d.vdb" % len(os.listdir(_scratch)))
    with open(copy, "wb") as f:
        f.write(bytes(asset.GetBuffer()))
    return copy


def vdb_grids(resolved):
    """{grid name: {type, class}} of a .vdb, or None when it cannot be read."""
    if resolved not in _vdb_cache:
        grids = None
        path = local_copy(resolved)
        if os.path.exists(path):
            r = subprocess.run(["/usr/bin/python3", os.path.join(HERE, "vdb_report.py"), path],
                               capture_output=True, text=True)
            if r.returncode == 0:
                grids = {g["name"]: g for g in json.loads(r.stdout)["grids"]}
            else:
                sys.stderr.write(r.stderr)
        _vdb_cache[resolved] = grids
    return _vdb_cache[resolved]


def key(t):
    return "default" if t is None else repr(float(t))


stage = Usd.Stage.Open(sys.argv[1])
if stage is None:
    sys.exit("usd-core cannot open " + sys.argv[1])
out = {
    "default_prim": str(stage.GetDefaultPrim().GetPath()) if stage.GetDefaultPrim() else None,
    "up_axis": UsdGeom.GetStageUpAxis(stage),
    "meters_per_unit": UsdGeom.GetStageMetersPerUnit(stage),
    "start": stage.GetStartTimeCode() if stage.HasAuthoredTimeCodeRange() else None,
    "end": stage.GetEndTimeCode() if stage.HasAuthoredTimeCodeRange() else None,
    "meshes": [],
    "materials": {},
    "volumes": [],
}
times = set()
for prim in stage.Traverse():
    for a in prim.GetAttributes():
        times.update(a.GetTimeSamples())
times = sorted(times)
out["time_codes"] = [key(t) for t in times]
query_times = times or [None]


def at(t):
    return Usd.TimeCode.Default() if t is None else Usd.TimeCode(t)


for prim in stage.Traverse():
    if prim.IsA(UsdGeom.Mesh):
        mesh = UsdGeom.Mesh(prim)
        material, _ = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()
        api = UsdGeom.PrimvarsAPI(prim)
        primvars = {}
        for pv in api.GetPrimvars():
            v = pv.Get(at(query_times[0]))
            primvars[pv.GetPrimvarName()] = {
                "type": str(pv.GetTypeName()),
                "interpolation": pv.GetInterpolation(),
                "count": len(v) if v is not None else 0,
            }
        sampled = {a.GetName(): [key(t) for t in a.GetTimeSamples()]
                   for a in prim.GetAttributes() if a.GetNumTimeSamples() > 0}
        first_point = {}
        visible = {}
        for t in query_times:
            pts = mesh.GetPointsAttr().Get(at(t))
            first_point[key(t)] = list(pts[0]) if pts is not None and len(pts) else None
            visible[key(t)] = mesh.ComputeVisibility(at(t)) != UsdGeom.Tokens.invisible
        out["meshes"].append({
            "path": str(prim.GetPath()),
            "points": len(mesh.GetPointsAttr().Get(at(query_times[0])) or []),
            "faces": len(mesh.GetFaceVertexCountsAttr().Get() or []),
            "bound_material": str(material.GetPath()) if material else None,
            "normals_interpolation": mesh.GetNormalsInterpolation(),
            "subdivision": mesh.GetSubdivisionSchemeAttr().Get(),
            "double_sided": bool(mesh.GetDoubleSidedAttr().Get()),
            "primvars": primvars,
            "sampled": sampled,
            "first_point": first_point,
            "visible": visible,
        })
    elif prim.IsA(UsdShade.Material):
        m = UsdShade.Material(prim)
        surface = m.ComputeSurfaceSource()[0]
        entry = {"surface_id": None, "diffuse_from": None, "roughness": None, "metallic": None}
        if surface:
            entry["surface_id"] = surface.GetIdAttr().Get()
            for name in ("roughness", "metallic"):
                i = surface.GetInput(name)
                entry[name] = i.Get() if i else None
            diffuse = surface.GetInput("diffuseColor")
            if diffuse and diffuse.HasConnectedSource():
                src = diffuse.GetConnectedSources()[0][0].source
                reader = UsdShade.Shader(src.GetPrim())
                varname = reader.GetInput("varname")
                entry["diffuse_from"] = {"id": reader.GetIdAttr().Get(),
                                         "varname": varname.Get() if varname else None}
        out["materials"][str(prim.GetPath())] = entry
    elif prim.IsA(UsdVol.Volume):
        vol = UsdVol.Volume(prim)
        fields = {}
        for name, path in vol.GetFieldPaths().items():
            asset = UsdVol.OpenVDBAsset(stage.GetPrimAtPath(path))
            fp = asset.GetFilePathAttr()
            ftimes = fp.GetTimeSamples() or [None]
            data_type = asset.GetFieldDataTypeAttr().Get()
            cls = asset.GetFieldClassAttr().Get() if asset.GetFieldClassAttr().HasAuthoredValue() else None
            grid = asset.GetFieldNameAttr().Get()
            files = []
            for t in ftimes:
                ap = fp.Get(at(t))
                resolved = ap.resolvedPath if ap else ""
                grids = vdb_grids(resolved) if resolved else None
                g = grids.get(grid) if grids else None
                files.append({
                    "time": key(t),
                    "path": ap.path if ap else None,
                    "resolved": bool(resolved),
                    "exists": bool(resolved) and asset_exists(resolved),
                    "grid_found": g is not None,
                    "grid_type": g["type"] if g else None,
                    "grid_class": g["class"] if g else None,
                    "type_ok": g is not None and VDB_TYPE.get(data_type) == g["type"],
                    "class_ok": g is not None and (cls is None or VDB_CLASS.get(cls) == g["class"]),
                })
            fields[str(name)] = {
                "prim": str(path),
                "fieldName": grid,
                "fieldDataType": data_type,
                "fieldClass": cls,
                "files": files,
            }
        out["volumes"].append({"path": str(prim.GetPath()), "fields": fields})
ctx = UsdValidation.ValidationContext(
    UsdValidation.ValidationRegistry().GetOrLoadAllValidators())
out["validation_errors"] = [
    {"name": str(e.GetName()), "type": str(e.GetType()).split(".")[-1], "message": e.GetMessage()}
    for e in ctx.Validate(stage)]
if sys.argv[1].endswith(".usdz"):
    package = []
    with open(sys.argv[1], "rb") as f:
        raw = f.read()
    for info in zipfile.ZipFile(sys.argv[1]).infolist():
        h = info.header_offset
        name_len, extra_len = struct.unpack("<HH", raw[h + 26:h + 30])
        offset = h + 30 + name_len + extra_len
        package.append({"name": info.filename, "stored": info.compress_type == zipfile.ZIP_STORED,
                        "offset": offset, "aligned": offset % 64 == 0})
    out["package"] = package
print(json.dumps(out))
