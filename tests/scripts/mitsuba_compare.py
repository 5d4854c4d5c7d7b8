"""Renders a scene described in JSON with Mitsuba 3 (scalar_rgb, volpath) and
compares it with our frame of the same scene.

    python mitsuba_compare.py scene.json ours.exr

The scene: `mesh` (an OBJ both renderers load), `eye`, `target`, `up`, `fov`
(vertical, degrees), `width`, `height`, `eta` (1 for an index-matched, null
boundary), `sigma_s`, `sigma_a` (per unit length, RGB), an isotropic phase,
`env` (constant RGB radiance), optionally `point` = {position, intensity}, and
`spp`, `runs`: Mitsuba renders `runs` independent images of `spp` samples, so
that each pixel's mean has a variance estimated from the runs.

Our frame is read with OpenImageIO's Python module: the beauty `R G B` and the
variance of each pixel's mean `variance.R G B`, with the half float's
rounding added. Prints JSON: both images'
means per channel, their relative difference, and the Bonferroni-corrected
p-value of the worst pixel's two-sided z-test (difference over the square root
of both variances).
"""
import json
import math
import sys

import numpy as np
import OpenImageIO as oiio
import mitsuba as mi

mi.set_variant("scalar_rgb")

spec = json.load(open(sys.argv[1]))


def scene_dict(seed):
    sigma_t = [s + a for s, a in zip(spec["sigma_s"], spec["sigma_a"])]
    scale = max(sigma_t)
    medium = {
        "type": "homogeneous",
        # RGB values are taken as reflectances in [0, 1]: σt is given relative
        # to its largest channel, times `scale`.
        "sigma_t": {"type": "rgb", "value": [t / scale for t in sigma_t]},
        "scale": scale,
        "albedo": {
            "type": "rgb",
            "value": [s / t if t > 0 else 0 for s, t in zip(spec["sigma_s"], sigma_t)],
        },
        "phase": {"type": "isotropic"},
    }
    bsdf = (
        {"type": "null"}
        if spec["eta"] == 1.0
        else {"type": "dielectric", "int_ior": spec["eta"], "ext_ior": 1.0}
    )
    d = {
        "type": "scene",
        "integrator": {"type": "volpath", "max_depth": -1},
        "sensor": {
            "type": "perspective",
            "fov": spec["fov"],
            "fov_axis": "y",
            "to_world": mi.ScalarTransform4f().look_at(
                origin=spec["eye"], target=spec["target"], up=spec["up"]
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
            "bsdf": bsdf,
            "interior": medium,
        },
    }
    if "point" in spec:
        d["lamp"] = {
            "type": "point",
            "position": spec["point"]["position"],
            "intensity": {"type": "rgb", "value": spec["point"]["intensity"]},
        }
    return d


runs = []
for r in range(spec["runs"]):
    scene = mi.load_dict(scene_dict(r))
    runs.append(np.array(mi.render(scene, seed=r, spp=spec["spp"]), dtype=np.float64)[..., :3])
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
            "relative": ((m_ours - m_mit) / m_mit).tolist(),
            "worst_z": worst_z,
            "worst_p": p_worst,
            "pixels": int(n // 3),
            "worst_pixel": [int(i) for i in worst],
            "worst_values": [float(ours[worst]), float(mit_mean[worst]), float(our_var[worst]), float(mit_var[worst])],
        }
    )
)
