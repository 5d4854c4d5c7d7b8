"""Loads a mesh with trimesh (process=False) and prints JSON: {"vertices",
"faces", "watertight", "winding_consistent", "volume", "min_radius",
"max_radius"}, the radii being the vertices' distances from the centre.

usage: sphere_fit.py MESH CX CY CZ"""
import json
import sys

import numpy as np
import trimesh

m = trimesh.load(sys.argv[1], process=False, force="mesh")
c = np.array([float(x) for x in sys.argv[2:5]])
r = np.linalg.norm(np.asarray(m.vertices) - c, axis=1)
print(json.dumps({
    "vertices": int(len(m.vertices)),
    "faces": int(len(m.faces)),
    "watertight": bool(m.is_watertight),
    "winding_consistent": bool(m.is_winding_consistent),
    "volume": float(m.volume),
    "min_radius": float(r.min()),
    "max_radius": float(r.max()),
}))
