"""How the albedo grid follows the minerals (Debian's /usr/bin/python3, with
pyopenvdb).

usage: surface_albedo.py WEATHERED.vdb FRESH.vdb

Over the surface voxels of WEATHERED.vdb (0 < density < 1) that FRESH.vdb
(the same job at 0 years) also holds as stone: darkening = luminance of the
fresh Cd minus the weathered Cd, yellowing = the change of (R + G)/2 - B.
Prints JSON with the Spearman rank correlations of darkening with carbon and
of yellowing with the change of iron_oxide, and the mean colour change in
the tenth of voxels with the most of each."""
import json
import sys

import numpy as np
import pyopenvdb as vdb


def grids(path):
    gs, _ = vdb.readAll(path)
    return {g.name: g for g in gs}


def values(grid, ijks):
    acc = grid.getConstAccessor()
    return np.array([acc.getValue(tuple(int(c) for c in ijk)) for ijk in ijks])


def rank(x):
    order = np.argsort(x, kind="mergesort")
    r = np.empty(len(x))
    r[order] = np.arange(len(x))
    # Average ranks of ties.
    xs = x[order]
    i = 0
    while i < len(xs):
        j = i
        while j + 1 < len(xs) and xs[j + 1] == xs[i]:
            j += 1
        r[order[i:j + 1]] = (i + j) / 2.0
        i = j + 1
    return r


def spearman(a, b):
    ra, rb = rank(a), rank(b)
    ra -= ra.mean()
    rb -= rb.mean()
    return float((ra * rb).sum() / np.sqrt((ra * ra).sum() * (rb * rb).sum()))


w, f = grids(sys.argv[1]), grids(sys.argv[2])
ijks = []
for item in w["density"].citerOnValues():
    if item.count == 1 and 0.0 < item.value < 1.0:
        ijks.append(item.min)
ijks = np.array(ijks)
fresh_density = values(f["density"], ijks)
ijks = ijks[fresh_density > 0.0]
cd_w = values(w["Cd"], ijks).reshape(-1, 3)
cd_f = values(f["Cd"], ijks).reshape(-1, 3)
lum = lambda c: 0.2126 * c[:, 0] + 0.7152 * c[:, 1] + 0.0722 * c[:, 2]
yel = lambda c: 0.5 * (c[:, 0] + c[:, 1]) - c[:, 2]
dark = lum(cd_f) - lum(cd_w)
yellow = yel(cd_w) - yel(cd_f)
carbon = values(w["carbon"], ijks)
iron = values(w["iron_oxide"], ijks) - values(f["iron_oxide"], ijks)
top = lambda x: x >= np.quantile(x, 0.9)
print(json.dumps({
    "voxels": int(len(ijks)),
    "carbon_max": float(carbon.max()),
    "iron_change_max": float(iron.max()),
    "spearman_dark_carbon": spearman(dark, carbon),
    "spearman_yellow_iron": spearman(yellow, iron),
    "darkening_top_carbon": float(dark[top(carbon)].mean()),
    "yellowing_top_iron": float(yellow[top(iron)].mean()),
}))
