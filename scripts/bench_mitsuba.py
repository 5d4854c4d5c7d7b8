"""Time to a given RMSE, ours against Mitsuba 3 (scalar_rgb, volpath), on the
Mitsuba comparison's scene (a), in one sitting on the same cores.

    python scripts/bench_mitsuba.py OBJ SIZE OUR_BINARY

The reference is Mitsuba at 16384 samples per pixel (16 runs of 1024), whose
own variance (from the runs) is subtracted from each squared error. Then
each renderer renders at a ladder of sample counts, timed (Mitsuba's
`mi.render`, our example's own timing, both without loading); the RMSE of
each image against the reference is measured. Monte Carlo RMSE falls as
t^(-1/2), so each renderer's time to reach Mitsuba's RMSE at 256 spp is read
off its own ladder by fitting RMSE² · t. Prints JSON.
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
obj, size, ours_bin = sys.argv[1], int(sys.argv[2]), sys.argv[3]


def scene(spp, seed):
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
            "film": {"type": "hdrfilm", "width": size, "height": size, "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": spp, "seed": seed},
        },
        "env": {"type": "constant", "radiance": {"type": "rgb", "value": [0.8, 1.0, 1.2]}},
        "stone": {"type": "obj", "filename": obj, "face_normals": True,
                  "bsdf": {"type": "dielectric", "int_ior": 1.5, "ext_ior": 1.0}, "interior": medium},
    })


def mitsuba(spp, seed):
    s = scene(spp, seed)
    t = time.perf_counter()
    img = np.array(mi.render(s, seed=seed, spp=spp), dtype=np.float64)[..., :3]
    return img, time.perf_counter() - t


runs = np.stack([mitsuba(1024, 1000 + r)[0] for r in range(16)])
ref = runs.mean(axis=0)
ref_var = float(np.mean(runs.var(axis=0, ddof=1) / len(runs)))


def rmse(img):
    return float(np.sqrt(max(np.mean((img - ref) ** 2) - ref_var, 0.0)))


def ours(spp, seed, tmp):
    out = f"{tmp}/ours.exr"
    r = subprocess.run([ours_bin, str(size), str(spp), out, str(seed)], check=True, capture_output=True, text=True)
    seconds = json.loads(r.stdout)["seconds"]
    inp = oiio.ImageInput.open(out)
    names = list(inp.spec().channelnames)
    px = np.array(inp.read_image(format="float"), dtype=np.float64)
    inp.close()
    return px[..., [names.index(c) for c in ("R", "G", "B")]], seconds


ladder = [32, 64, 128, 256, 512]
rows = {"mitsuba": [], "ours": []}
with tempfile.TemporaryDirectory() as tmp:
    for spp in ladder:
        img, t = mitsuba(spp, 7)
        rows["mitsuba"].append({"spp": spp, "seconds": t, "rmse": rmse(img)})
        # Ours traces one path per channel per sample: compare at the same
        # sample counts and let the fit account for the time.
        img, t = ours(spp, 7, tmp)
        rows["ours"].append({"spp": spp, "seconds": t, "rmse": rmse(img)})
target = next(r["rmse"] for r in rows["mitsuba"] if r["spp"] == 256)


def time_to(rs):
    # RMSE² · t is constant for an unbiased estimator: the median over the ladder.
    k = float(np.median([r["rmse"] ** 2 * r["seconds"] for r in rs]))
    return k / target**2


tm, to = time_to(rows["mitsuba"]), time_to(rows["ours"])
print(json.dumps({"size": size, "reference_rmse": ref_var**0.5, "target_rmse": target, "mitsuba_seconds": tm, "ours_seconds": to,
                  "ratio_ours_to_mitsuba": to / tm, "ladder": rows}, indent=1))
