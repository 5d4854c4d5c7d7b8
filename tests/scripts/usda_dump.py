"""Opens a .usda stage with Pixar's usd-core and prints, as JSON, everything
authored in it, so a test can compare it with what it meant to write:

{"opened": true, "layer": {defaultPrim, upAxis, metersPerUnit, startTimeCode,
 endTimeCode, timeCodesPerSecond (authored ones only), doc},
 "prims": {path: {type, specifier, api_schemas, kind,
   "attributes": {name: {type, uniform, default, samples: [[time, value]],
                         connections, interpolation, elementSize}},
   "relationships": {name: [targets]}}},
 "validation_errors": [{name, type (Error, Warn, Info), message}, ...]}

Values are encoded exactly: float-based values as the bits of each 32-bit
float (struct '<f' -> '<I'), doubles and time codes as the bits of the double
(as a decimal string, since JSON readers may round large integers), ints,
bools and strings as themselves, asset paths as their authored path; vectors
and arrays as (nested) lists."""
import json
import struct
import sys

from pxr import Sdf, Usd, UsdValidation

F32 = {"float", "float2", "float3", "color3f", "vector3f", "normal3f", "point3f", "texCoord2f"}


def f32_bits(x):
    return struct.unpack("<I", struct.pack("<f", x))[0]


def f64_bits(x):
    return str(struct.unpack("<Q", struct.pack("<d", x))[0])


def encode(value, type_name):
    base = str(type_name.scalarType)
    is_array = type_name.isArray

    def one(v):
        if base in F32:
            if isinstance(v, float):
                return f32_bits(v)
            return [f32_bits(c) for c in v]
        if base == "double":
            return f64_bits(v)
        if base == "asset":
            return v.path
        if base == "bool":
            return bool(v)
        if base == "int":
            return int(v)
        return str(v)

    if is_array:
        return [one(v) for v in value]
    return one(value)


stage = Usd.Stage.Open(sys.argv[1])
if stage is None:
    sys.exit("usd-core cannot open " + sys.argv[1])
layer = stage.GetRootLayer()
meta = {}
for key in ("defaultPrim", "upAxis", "metersPerUnit", "startTimeCode", "endTimeCode",
            "timeCodesPerSecond", "documentation"):
    if layer.pseudoRoot.HasInfo(key):
        v = layer.pseudoRoot.GetInfo(key)
        meta[key] = f64_bits(v) if isinstance(v, float) else str(v)
spec_names = {Sdf.SpecifierDef: "def", Sdf.SpecifierOver: "over", Sdf.SpecifierClass: "class"}
prims = {}
for prim in stage.TraverseAll():
    attrs = {}
    for a in prim.GetAuthoredAttributes():
        tn = a.GetTypeName()
        entry = {
            "type": str(tn),
            "uniform": a.GetVariability() == Sdf.VariabilityUniform,
            "default": None,
            "samples": [],
            "connections": [str(p) for p in a.GetConnections()],
        }
        spec = layer.GetAttributeAtPath(a.GetPath())
        if spec is not None and spec.HasDefaultValue():
            entry["default"] = encode(spec.default, tn)
        for t in a.GetTimeSamples():
            entry["samples"].append([f64_bits(t), encode(a.Get(t), tn)])
        for key in ("interpolation", "elementSize"):
            if a.HasMetadata(key):
                entry[key] = a.GetMetadata(key)
        attrs[a.GetName()] = entry
    rels = {r.GetName(): [str(t) for t in r.GetTargets()]
            for r in prim.GetAuthoredRelationships()}
    prims[str(prim.GetPath())] = {
        "type": str(prim.GetTypeName()),
        "specifier": spec_names.get(prim.GetSpecifier(), str(prim.GetSpecifier())),
        "api_schemas": list(prim.GetAppliedSchemas()),
        "kind": Usd.ModelAPI(prim).GetKind(),
        "attributes": attrs,
        "relationships": rels,
    }
ctx = UsdValidation.ValidationContext(
    UsdValidation.ValidationRegistry().GetOrLoadAllValidators())
errors = [{"name": str(e.GetName()), "type": str(e.GetType()).split(".")[-1],
           "message": e.GetMessage()} for e in ctx.Validate(stage)]
print(json.dumps({"opened": True, "layer": meta, "prims": prims, "validation_errors": errors}))
