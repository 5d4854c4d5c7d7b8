"""Independent reader for the tests: loads a mesh with trimesh (process=False,
so faces keep file order) and writes, per triangle, its 3 corner positions as 9
little-endian float64 to OUT. Usage: trimesh_corners.py MESH OUT"""
import sys

import numpy as np
import trimesh

mesh = trimesh.load(sys.argv[1], process=False, force="mesh", skip_materials=True)
corners = np.asarray(mesh.vertices, dtype="<f8")[np.asarray(mesh.faces)]
corners.reshape(-1).tofile(sys.argv[2])
print(len(mesh.faces))
