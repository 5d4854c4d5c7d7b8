"""Time to a given RMSE, ours against Mitsuba 3 (scalar_rgb, volpath), on one
scene described to both, in one sitting on the same cores.

    python scripts/bench_mitsuba.py sphere OBJ SIZE OUR_BINARY
    python scripts/bench_mitsuba.py bunny BAKED WIDTH HEIGHT OUR_BINARY

`sphere` is the Mitsuba comparison's scene (a) (OBJ and OUR_BINARY from
examples/render_sphere.rs); `bunny` the weathered bunny's medium baked into a
grid inside its weathered surface under a constant sky (BAKED and
OUR_BINARY from examples/weathered_grid.rs), given to Mitsuba in millimetres
(its ray offsets are a sizeable part of marble's mean free path in metres)
with Russian roulette only beyond the paths' length (its default is unbiased
but heavy-tailed at albedo near 1; docs/benchmarks.md).

The reference is Mitsuba at 16384 samples per pixel (16 runs of 1024; the
bunny 2048, 8 runs of 256), whose
own variance (from the runs) is subtracted from each squared error. Then
each renderer renders at a ladder of sample counts, timed (Mitsuba's
`mi.render`, our example's own timing, both without loading); the RMSE of
each image against the reference is measured. Monte Carlo RMSE falls as
t^(-1/2), so each renderer's time to reach Mitsuba's RMSE at 256 spp is read
off its own ladder by fitting RMSE² · t (the bunny: its RMSE at 64 spp).
Prints JSON.
"""
import json
import subprocess
import sys
import tempfile
import time

import numpy as np
import OpenImageIO as oiio
import mitsuba as mi

mi.set_variant("scalar_rgb")
kind = sys.argv[1]
if kind == "sphere":
    obj, size, ours_bin = sys.argv[2], int(sys.argv[3]), sys.argv[4]
    width = height = size
else:
    baked, width, height, ours_bin = sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
    spec = json.load(open(f"{baked}/scene.json"))
UNITS = 1000.0


def film(spp, seed):
    return {
        "film": {"type": "hdrfilm", "width": width, "height": height, "rfilter": {"type": "box"}, "pixel_format": "rgb"},
        "sampler": {"type": "independent", "sample_count": spp, "seed": seed},
    }


def sphere_scene(spp, seed):
    medium = {
        "type": "homogeneous",
        "sigma_t": {"type": "rgb", "value": [6.5 / 12.0, 9.0 / 12.0, 1.0]},
        "scale": 12.0,
        "albedo": {"type": "rgb", "value": [6 / 6.5, 8 / 9.0, 10 / 12.0]},
        "phase": {"type": "isotropic"},
    }
    return mi.load_dict({
        "type": "scene",
        "integrator": {"type": "volpath", "max_depth": -1},
        "sensor": {
            "type": "perspective", "fov": 24.0, "fov_axis": "y",
            "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 3], target=[0, 0, 0], up=[0, 1, 0]),
            **film(spp, seed),
        },
        "env": {"type": "constant", "radiance": {"type": "rgb", "value": [0.8, 1.0, 1.2]}},
        "stone": {"type": "obj", "filename": obj, "face_normals": True,
                  "bsdf": {"type": "dielectric", "int_ior": 1.5, "ext_ior": 1.0}, "interior": medium},
    })


def bunny_medium():
    nx, ny, nz = spec["dims"]
    sigma_t = np.fromfile(f"{baked}/sigma_t.f32", dtype="<f4").reshape(nz, ny, nx, 3) / UNITS
    albedo = np.fromfile(f"{baked}/albedo.f32", dtype="<f4").reshape(nz, ny, nx, 3)
    scale = float(sigma_t.max())
    lo, hi = [x * UNITS for x in spec["lo"]], [x * UNITS for x in spec["hi"]]
    to_world = mi.ScalarTransform4f().translate(lo).scale([h - l for l, h in zip(lo, hi)])
    volume = lambda a: {"type": "gridvolume", "grid": mi.VolumeGrid(a), "filter_type": "nearest", "to_world": to_world}
    return {
        "type": "heterogeneous",
        "sigma_t": volume((sigma_t / scale).astype(np.float32)),
        "albedo": volume(albedo),
        "scale": scale,
        "phase": {"type": "isotropic"},
    }


if kind == "bunny":
    BUNNY_MEDIUM = bunny_medium()


def bunny_scene(spp, seed):
    return mi.load_dict({
        "type": "scene",
        "integrator": {"type": "volpath", "max_depth": -1, "rr_depth": 1000000},
        "sensor": {
            "type": "perspective", "fov": spec["fov"], "fov_axis": "y",
            "to_world": mi.ScalarTransform4f().look_at(
                origin=[x * UNITS for x in spec["eye"]], target=[x * UNITS for x in spec["target"]], up=spec["up"]),
            **film(spp, seed),
        },
        "env": {"type": "constant", "radiance": {"type": "rgb", "value": spec["sky"]}},
        "stone": {"type": "obj", "filename": f"{baked}/surface.obj", "face_normals": True,
                  "to_world": mi.ScalarTransform4f().scale(UNITS),
                  "bsdf": {"type": "dielectric", "int_ior": spec["eta"], "ext_ior": 1.0}, "interior": BUNNY_MEDIUM},
    })


def scene(spp, seed):
    return sphere_scene(spp, seed) if kind == "sphere" else bunny_scene(spp, seed)


def mitsuba(spp, seed):
    s = scene(spp, seed)
    t = time.perf_counter()
    img = np.array(mi.render(s, seed=seed, spp=spp), dtype=np.float64)[..., :3]
    return img, time.perf_counter() - t


# The reference's runs and samples each, the ladder, and the sample count
# whose Mitsuba RMSE is the target: the bunny's paths are far longer for
# Mitsuba than the sphere's (docs/benchmarks.md), so its reference is 2048
# samples rather than 16384.
REF_RUNS, REF_SPP, LADDER, TARGET_SPP = (
    (16, 1024, [32, 64, 128, 256, 512], 256) if kind == "sphere" else (8, 256, [16, 32, 64, 128], 64)
)
runs = np.stack([mitsuba(REF_SPP, 1000 + r)[0] for r in range(REF_RUNS)])
ref = runs.mean(axis=0)
ref_var = float(np.mean(runs.var(axis=0, ddof=1) / len(runs)))


def rmse(img):
    return float(np.sqrt(max(np.mean((img - ref) ** 2) - ref_var, 0.0)))


def ours(spp, seed, tmp):
    out = f"{tmp}/ours.exr"
    args = [str(width), str(spp), out, str(seed)] if kind == "sphere" else ["render", baked, str(width), str(height), str(spp), out, str(seed)]
    r = subprocess.run([ours_bin, *args], check=True, capture_output=True, text=True)
    seconds = json.loads(r.stdout)["seconds"]
    inp = oiio.ImageInput.open(out)
    names = list(inp.spec().channelnames)
    px = np.array(inp.read_image(format="float"), dtype=np.float64)
    inp.close()
    return px[..., [names.index(c) for c in ("R", "G", "B")]], seconds


ladder = LADDER
rows = {"mitsuba": [], "ours": []}
with tempfile.TemporaryDirectory() as tmp:
    for spp in ladder:
        img, t = mitsuba(spp, 7)
        rows["mitsuba"].append({"spp": spp, "seconds": t, "rmse": rmse(img)})
        # Ours traces one path per channel per sample: compare at the same
        # sample counts and let the fit account for the time.
        img, t = ours(spp, 7, tmp)
        rows["ours"].append({"spp": spp, "seconds": t, "rmse": rmse(img)})
target = next(r["rmse"] for r in rows["mitsuba"] if r["spp"] == TARGET_SPP)


def time_to(rs):
    # RMSE² · t is constant for an unbiased estimator: the median over the ladder.
    k = float(np.median([r["rmse"] ** 2 * r["seconds"] for r in rs]))
    return k / target**2


tm, to = time_to(rows["mitsuba"]), time_to(rows["ours"])
print(json.dumps({"scene": kind, "width": width, "height": height, "reference_rmse": ref_var**0.5, "target_rmse": target, "mitsuba_seconds": tm, "ours_seconds": to,
                  "ratio_ours_to_mitsuba": to / tm, "ladder": rows}, indent=1))
