"""Inside/outside by libigl's fast winding number (an independent check of our
sign). Usage: winding_sign.py MESH POINTS OUT
POINTS: little-endian float64 xyz triples (meters). OUT: one uint8 per point,
1 where igl.fast_winding_number > 0.5."""
import sys

import igl
import numpy as np
import trimesh

mesh = trimesh.load(sys.argv[1], process=False, force="mesh", skip_materials=True)
V = np.asarray(mesh.vertices, dtype=np.float64)
F = np.asarray(mesh.faces, dtype=np.int64)
P = np.fromfile(sys.argv[2], dtype="<f8").reshape(-1, 3)
w = igl.fast_winding_number(V, F, P)
(w > 0.5).astype(np.uint8).tofile(sys.argv[3])
