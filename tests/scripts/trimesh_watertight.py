"""Loads each mesh file with trimesh (process=False) and prints JSON, per file:
{"vertices", "faces", "watertight", "winding_consistent", "volume"}."""
import json
import sys

import trimesh

out = {}
for path in sys.argv[1:]:
    m = trimesh.load(path, process=False, force="mesh")
    out[path] = {
        "vertices": int(len(m.vertices)),
        "faces": int(len(m.faces)),
        "watertight": bool(m.is_watertight),
        "winding_consistent": bool(m.is_winding_consistent),
        "volume": float(m.volume),
    }
print(json.dumps(out))
