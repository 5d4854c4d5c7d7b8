#!/usr/bin/env python3
"""The fuzz targets' regression corpus: small seed files, one set per reader,
and deterministic mutations of them.

    scripts/fuzz_corpus.py seeds    # writes fuzz/seeds/<target>/ (needs usd-core,
                                    # OpenImageIO, trimesh and /usr/bin/python3's
                                    # pyopenvdb: .tools/venv after
                                    # scripts/install-test-tools.sh)
    scripts/fuzz_corpus.py mutate   # writes fuzz/corpus/<target>/ from the seeds
                                    # (standard library only)

The corpus is committed: tests/fuzz_corpus.rs reads every file of it through
the same harness as the cargo-fuzz targets (fuzz/harness.rs) and requires an
answer without a panic, and a refusal that names the file. Inputs a fuzzing
run finds are added to fuzz/corpus/<target>/ by hand (`cargo fuzz run` writes
there) and stay as regressions.
"""
import base64
import json
import os
import random
import re
import struct
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SEEDS = ROOT / "fuzz" / "seeds"
CORPUS = ROOT / "fuzz" / "corpus"
MUTANTS_PER_SEED = 40
# Large seeds (a .vdb's internal nodes make it 80 KB) get fewer mutants, to
# keep the committed corpus near a megabyte per reader.
BYTES_PER_SEED = 400_000

TETRA = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
TRIS = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def write(target, name, data):
    d = SEEDS / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data if isinstance(data, bytes) else data.encode())


def obj_seeds():
    v = "".join(f"v {x} {y} {z}\n" for x, y, z in TETRA)
    f = "".join(f"f {a+1} {b+1} {c+1}\n" for a, b, c in TRIS)
    write("obj", "tetra.obj", "# tetrahedron\no tetra\n" + v + f)
    rich = (
        "mtllib none.mtl\n" + v
        + "vt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 -1\nvn 0 -1 0\nvn -1 0 0\nvn 0.577 0.577 0.577\n"
        + "g a\nusemtl m\nf 1/1/1 3/3/1 2/2/1\nf -4//2 -3//2 -1//2\ns 1\n"
        + "f 1/1 4/2 3/3\nf 2 3 4 2\n"
    )
    write("obj", "rich.obj", rich)
    quads = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    quads += "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n"
    write("obj", "cube-quads.obj", quads)


def ply_header(fmt, extra=""):
    return (
        f"ply\nformat {fmt} 1.0\ncomment seed\nelement vertex 4\n"
        "property float x\nproperty float y\nproperty float z\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        "property float wetness\n" + extra
        + "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
    )


def ply_seeds():
    body = "".join(f"{x} {y} {z} 200 180 160 {0.25 * i}\n" for i, (x, y, z) in enumerate(TETRA))
    body += "".join(f"3 {a} {b} {c}\n" for a, b, c in TRIS)
    write("ply", "ascii.ply", ply_header("ascii") + body)
    for fmt, e in (("binary_little_endian", "<"), ("binary_big_endian", ">")):
        data = ply_header(fmt).encode()
        for i, (x, y, z) in enumerate(TETRA):
            data += struct.pack(e + "fffBBBf", x, y, z, 200, 180, 160, 0.25 * i)
        for a, b, c in TRIS:
            data += struct.pack(e + "Biii", 3, a, b, c)
        write("ply", fmt + ".ply", data)


def gltf_seeds():
    pos = b"".join(struct.pack("<fff", *p) for p in TETRA)
    idx = b"".join(struct.pack("<HHH", *t) for t in TRIS)
    col = b"".join(struct.pack("<ffff", 0.8, 0.7, 0.6, 1.0) for _ in TETRA)
    blob = pos + idx + col
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "translation": [0.5, 0, 0], "scale": [2, 2, 2]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "COLOR_0": 2}, "indices": 1}]}],
        "buffers": [{"byteLength": len(blob)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(pos)},
            {"buffer": 0, "byteOffset": len(pos), "byteLength": len(idx)},
            {"buffer": 0, "byteOffset": len(pos) + len(idx), "byteLength": len(col)},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 1]},
            {"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"},
            {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC4"},
        ],
    }
    embedded = json.loads(json.dumps(doc))
    embedded["buffers"][0]["uri"] = (
        "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
    )
    write("gltf", "embedded.gltf", json.dumps(embedded, indent=1))
    outside = json.loads(json.dumps(doc))
    outside["buffers"][0]["uri"] = "../../../../etc/passwd"
    write("gltf", "outside.gltf", json.dumps(outside))
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    blob_p = blob + b"\0" * (-len(blob) % 4)
    glb = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + 8 + len(blob_p))
    glb += struct.pack("<II", len(text), 0x4E4F534A) + text
    glb += struct.pack("<II", len(blob_p), 0x004E4942) + blob_p
    write("gltf", "tetra.glb", glb)


def usd_seeds():
    from pxr import Gf, Sdf, Usd, UsdGeom, UsdUtils, Vt

    tmp = SEEDS / "usd"
    tmp.mkdir(parents=True, exist_ok=True)
    for ext in ("usda", "usdc"):
        path = tmp / f"tetra.{ext}"
        stage = Usd.Stage.CreateNew(str(path))
        UsdGeom.SetStageMetersPerUnit(stage, 0.01)
        UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
        xf = UsdGeom.Xform.Define(stage, "/root")
        xf.AddTranslateOp().Set(Gf.Vec3d(1, 2, 3))
        mesh = UsdGeom.Mesh.Define(stage, "/root/tetra")
        mesh.GetPointsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(*p) for p in TETRA]))
        mesh.GetFaceVertexCountsAttr().Set([3] * 4)
        mesh.GetFaceVertexIndicesAttr().Set([i for t in TRIS for i in t])
        pv = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar(
            "wetness", Sdf.ValueTypeNames.FloatArray, UsdGeom.Tokens.vertex)
        pv.Set([0.0, 0.25, 0.5, 1.0])
        stage.SetDefaultPrim(xf.GetPrim())
        stage.GetRootLayer().Save()
    UsdUtils.CreateNewUsdzPackage(str(tmp / "tetra.usdc"), str(tmp / "tetra.usdz"))


def vdb_seeds():
    code = f"""
import pyopenvdb as vdb
ls = vdb.createLevelSetSphere(radius=1.5, center=(0, 0, 0), voxelSize=1.0, halfWidth=1.5)
ls.name = "surface"
d = vdb.FloatGrid()
d.name = "density"
d.transform = vdb.createLinearTransform(voxelSize=0.25)
acc = d.getAccessor()
for i in range(6):
    acc.setValueOn((i, i % 3, 0), 0.1 * i)
vdb.write("{SEEDS / 'vdb' / 'sphere.vdb'}", grids=[ls, d])
"""
    (SEEDS / "vdb").mkdir(parents=True, exist_ok=True)
    subprocess.run(["/usr/bin/python3", "-c", code], check=True)


def exr_seeds():
    import numpy as np
    import OpenImageIO as oiio

    (SEEDS / "exr").mkdir(parents=True, exist_ok=True)
    for name, fmt in (("sky-half.exr", "half"), ("sky-float.exr", "float")):
        img = np.linspace(0.0, 2.0, 8 * 4 * 3, dtype=np.float32).reshape(4, 8, 3)
        out = oiio.ImageOutput.create(str(SEEDS / "exr" / name))
        out.open(str(SEEDS / "exr" / name), oiio.ImageSpec(8, 4, 3, fmt))
        out.write_image(img)
        out.close()


def stone_seeds():
    for p in sorted((ROOT / "fixtures" / "stones").glob("*.toml")):
        write("stone", p.name, p.read_bytes())


EXTREMES = [b"0", b"-1", b"1e308", b"-1e308", b"1e-308", b"nan", b"inf", b"-inf",
            b"4294967295", b"2147483648", b"-2147483649", b"18446744073709551616",
            b"0.0000001", b"999999999999"]
WORDS = [0, 0xFFFFFFFF, 0x7FFFFFFF, 0x80000000, 0x7FC00000, 0x7F800000, 0x00010000]


def mutate_text(rng, data):
    lines = data.split(b"\n")
    op = rng.randrange(6)
    if op == 0:  # a number becomes an extreme
        spans = [m.span() for m in re.finditer(rb"-?\d+(\.\d+)?(e-?\d+)?", data)]
        if spans:
            a, b = rng.choice(spans)
            return data[:a] + rng.choice(EXTREMES) + data[b:]
    if op == 1 and len(lines) > 1:  # a line dropped
        del lines[rng.randrange(len(lines))]
    elif op == 2:  # a line repeated
        i = rng.randrange(len(lines))
        lines.insert(i, lines[i])
    elif op == 3:  # truncated
        return data[: rng.randrange(len(data) + 1)]
    elif op == 4:  # a token swapped for another line's
        i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
        ti, tj = lines[i].split(b" "), lines[j].split(b" ")
        ti[rng.randrange(len(ti))] = tj[rng.randrange(len(tj))]
        lines[i] = b" ".join(ti)
    else:
        return mutate_binary(rng, data)
    return b"\n".join(lines)


def mutate_binary(rng, data):
    data = bytearray(data)
    op = rng.randrange(5)
    if not data:
        return bytes([rng.randrange(256)])
    if op == 0:  # bits flipped
        for _ in range(rng.randrange(1, 5)):
            i = rng.randrange(len(data))
            data[i] ^= 1 << rng.randrange(8)
    elif op == 1 and len(data) >= 4:  # a word overwritten with an extreme
        i = rng.randrange(len(data) - 3)
        data[i:i + 4] = struct.pack("<I", rng.choice(WORDS))
    elif op == 2:  # truncated
        del data[rng.randrange(len(data)):]
    elif op == 3:  # a range deleted
        i = rng.randrange(len(data))
        del data[i:i + rng.randrange(1, 64)]
    else:  # a range repeated
        i = rng.randrange(len(data))
        data[i:i] = data[i:i + rng.randrange(1, 64)]
    return bytes(data)


def is_text(data):
    return data[:4] not in (b"PXR-", b"PK\x03\x04", b"glTF", b"v\x2f1\x01") and all(
        c in b"\t\n\r" or 32 <= c < 127 for c in data[:256]) and b"binary" not in data[:64]


def mutate():
    for seed_dir in sorted(SEEDS.iterdir()):
        out = CORPUS / seed_dir.name
        out.mkdir(parents=True, exist_ok=True)
        for old in out.glob("m-*"):
            old.unlink()
        for seed in sorted(seed_dir.iterdir()):
            data = seed.read_bytes()
            (out / f"s-{seed.name}").write_bytes(data)
            rng = random.Random(f"{seed_dir.name}/{seed.name}")
            count = max(8, min(MUTANTS_PER_SEED, BYTES_PER_SEED // max(len(data), 1)))
            for k in range(count):
                m = data
                for _ in range(rng.randrange(1, 4)):
                    m = mutate_text(rng, m) if is_text(data) else mutate_binary(rng, m)
                (out / f"m-{seed.stem}-{k:03}{seed.suffix}").write_bytes(m)


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else ""
    if what == "seeds":
        obj_seeds(); ply_seeds(); gltf_seeds(); usd_seeds(); vdb_seeds(); exr_seeds(); stone_seeds()
    elif what == "mutate":
        mutate()
    else:
        sys.exit(__doc__)
