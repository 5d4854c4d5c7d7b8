"""Renders a scene described in JSON with Mitsuba 3 (scalar_rgb, volpath) and
compares it with our frame of the same scene.

    python mitsuba_compare.py scene.json ours.exr

The scene: `mesh` (an OBJ both renderers load), `eye`, `target`, `up`, `fov`
(vertical, degrees), `width`, `height`, `eta` (1 for an index-matched, null
boundary), an isotropic phase, `env` (constant RGB radiance), optionally
`point` = {position, intensity}, and `spp`, `runs`: Mitsuba renders `runs`
independent images of `spp` samples, so that each pixel's mean has a variance
estimated from the runs.

The medium: `sigma_s`, `sigma_a` (per unit length, RGB) for a homogeneous one
(with `per_channel`, rendered as three grey media, one per channel),
or `grid` = {`dims` [nx, ny, nz], `lo`, `hi` (the box's corners), `sigma_t`
and `albedo` (raw little-endian float32 files, x fastest: one value and
three per cell), `scale`}: a heterogeneous medium of σt = scale · sigma_t and
the albedo per cell, looked up in the nearest cell (`gridvolume`,
`filter_type` nearest).

With `units` = s, Mitsuba is given the scene in units 1/s of ours (lengths
times s, coefficients over s, point intensities times s²): its rays leave a
surface offset by about 1e-4 scene units, which in metres is a sizeable part
of marble's mean free path and loses light near the surface; in millimetres
it does not (figures in docs/benchmarks.md).

Our frame is read with OpenImageIO's Python module: the beauty `R G B` and the
variance of each pixel's mean `variance.R G B`, with the half float's
rounding added. Prints JSON: both images'
means per channel with their standard errors, their relative difference, and
the Bonferroni-corrected p-value of the worst pixel's two-sided z-test
(difference over the square root of both variances).
"""
import json
import math
import sys

import numpy as np
import OpenImageIO as oiio
import mitsuba as mi

mi.set_variant("scalar_rgb")

spec = json.load(open(sys.argv[1]))
UNITS = spec.get("units", 1.0)


def homogeneous(channel=None):
    sigma_t = [(s + a) / UNITS for s, a in zip(spec["sigma_s"], spec["sigma_a"])]
    if channel is not None:
        # One channel as a grey medium (see `per_channel`).
        t = sigma_t[channel]
        return {
            "type": "homogeneous",
            "sigma_t": t,
            "albedo": spec["sigma_s"][channel] / UNITS / t if t > 0 else 0.0,
            "phase": {"type": "isotropic"},
        }
    scale = max(sigma_t)
    return {
        "type": "homogeneous",
        # RGB values are taken as reflectances in [0, 1]: σt is given relative
        # to its largest channel, times `scale`.
        "sigma_t": {"type": "rgb", "value": [t / scale for t in sigma_t]},
        "scale": scale,
        "albedo": {
            "type": "rgb",
            "value": [s / UNITS / t if t > 0 else 0 for s, t in zip(spec["sigma_s"], sigma_t)],
        },
        "phase": {"type": "isotropic"},
    }


def grid():
    g = spec["grid"]
    nx, ny, nz = g["dims"]
    sigma_t = np.fromfile(g["sigma_t"], dtype="<f4").reshape(nz, ny, nx, 1)
    albedo = np.fromfile(g["albedo"], dtype="<f4").reshape(nz, ny, nx, 3)
    lo, hi = [x * UNITS for x in g["lo"]], [x * UNITS for x in g["hi"]]
    to_world = mi.ScalarTransform4f().translate(lo).scale([h - l for l, h in zip(lo, hi)])
    volume = lambda a: {
        "type": "gridvolume",
        "grid": mi.VolumeGrid(a),
        "filter_type": "nearest",
        "to_world": to_world,
    }
    return {
        "type": "heterogeneous",
        "sigma_t": volume(sigma_t),
        "albedo": volume(albedo),
        "scale": g["scale"] / UNITS,
        "phase": {"type": "isotropic"},
    }


def scene_dict(seed, channel=None):
    medium = grid() if "grid" in spec else homogeneous(channel)
    if spec["eta"] == 1.0:
        bsdf = {"type": "null"}
    elif spec.get("alpha", 0.0) > 0.0:
        # GGX with visible-normal sampling and Smith's separable masking,
        # the microfacet surface our boundary uses.
        bsdf = {
            "type": "roughdielectric",
            "distribution": "ggx",
            "alpha": spec["alpha"],
            "sample_visible": True,
            "int_ior": spec["eta"],
            "ext_ior": 1.0,
        }
    else:
        bsdf = {"type": "dielectric", "int_ior": spec["eta"], "ext_ior": 1.0}
    d = {
        "type": "scene",
        # Mitsuba's Russian roulette (from depth `rr_depth`, default 5) keeps a
        # path with probability at most 0.95 and divides by it: in a medium
        # of albedo near 1 a path of n collisions weighs 0.95^-n, so the
        # estimate is unbiased but heavy-tailed and reads low at any
        # practical sample count (figures in docs/benchmarks.md).
        # Such scenes set a depth beyond their paths' length.
        "integrator": {"type": "volpath", "max_depth": -1, "rr_depth": spec.get("rr_depth", 5)},
        "sensor": {
            "type": "perspective",
            "fov": spec["fov"],
            "fov_axis": "y",
            "to_world": mi.ScalarTransform4f().look_at(
                origin=[x * UNITS for x in spec["eye"]],
                target=[x * UNITS for x in spec["target"]],
                up=spec["up"],
            ),
            "film": {
                "type": "hdrfilm",
                "width": spec["width"],
                "height": spec["height"],
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
            },
            "sampler": {"type": "independent", "sample_count": spec["spp"], "seed": seed},
        },
        "env": {"type": "constant", "radiance": {"type": "rgb", "value": spec["env"]}},
        "stone": {
            "type": "obj",
            "filename": spec["mesh"],
            "face_normals": True,
            "to_world": mi.ScalarTransform4f().scale(UNITS),
            "bsdf": bsdf,
            "interior": medium,
        },
    }
    if "point" in spec:
        d["lamp"] = {
            "type": "point",
            "position": [x * UNITS for x in spec["point"]["position"]],
            "intensity": {
                "type": "rgb",
                "value": [i * UNITS**2 for i in spec["point"]["intensity"]],
            },
        }
    return d


def render(seed):
    if not spec.get("per_channel"):
        scene = mi.load_dict(scene_dict(seed))
        return np.array(mi.render(scene, seed=seed, spp=spec["spp"]), dtype=np.float64)[..., :3]
    # A chromatic medium of albedo near 1 makes Mitsuba's spectral MIS (one
    # channel's σt samples the distance for all three) multiply per-channel
    # ratios over hundreds of collisions; rendered one channel at a time as a
    # grey medium, each channel is an ordinary estimate.
    out = []
    for c in range(3):
        scene = mi.load_dict(scene_dict(seed, c))
        img = np.array(mi.render(scene, seed=seed, spp=spec["spp"]), dtype=np.float64)
        out.append(img[..., c])
    return np.stack(out, axis=-1)


runs = [render(r) for r in range(spec["runs"])]
runs = np.stack(runs)
mit_mean = runs.mean(axis=0)
mit_var = runs.var(axis=0, ddof=1) / len(runs)

inp = oiio.ImageInput.open(sys.argv[2])
names = list(inp.spec().channelnames)
pixels = np.array(inp.read_image(format="float"), dtype=np.float64)
inp.close()
ours = pixels[..., [names.index(c) for c in ("R", "G", "B")]]
our_var = pixels[..., [names.index(c) for c in ("variance.R", "variance.G", "variance.B")]]

diff = ours - mit_mean
# Our beauty is stored as half: its rounding (at most half an ulp, 2^-11 of
# the value) is part of the difference allowed.
var = our_var + mit_var + (np.abs(ours) * 2.0**-11) ** 2
n = diff.size
with np.errstate(divide="ignore", invalid="ignore"):
    z = np.where(var > 0, np.abs(diff) / np.sqrt(var), np.where(np.abs(diff) < 1e-6, 0.0, np.inf))
worst_z = float(z.max())
worst = np.unravel_index(int(np.argmax(z)), z.shape)
p_worst = min(1.0, math.erfc(worst_z / math.sqrt(2.0)) * n) if math.isfinite(worst_z) else 0.0
m_ours = ours.reshape(-1, 3).mean(axis=0)
m_mit = mit_mean.reshape(-1, 3).mean(axis=0)
print(
    json.dumps(
        {
            "ours_mean": m_ours.tolist(),
            "mitsuba_mean": m_mit.tolist(),
            "ours_se": (np.sqrt(our_var.reshape(-1, 3).sum(axis=0)) / (n // 3)).tolist(),
            "mitsuba_se": (np.sqrt(mit_var.reshape(-1, 3).sum(axis=0)) / (n // 3)).tolist(),
            "relative": ((m_ours - m_mit) / m_mit).tolist(),
            "worst_z": worst_z,
            "worst_p": p_worst,
            "pixels": int(n // 3),
            "worst_pixel": [int(i) for i in worst],
            "worst_values": [float(ours[worst]), float(mit_mean[worst]), float(our_var[worst]), float(mit_var[worst])],
        }
    )
)
