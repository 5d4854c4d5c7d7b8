"""OpenVDB's own mesher on one of our grids (Debian's /usr/bin/python3, which
has pyopenvdb).

usage: vdb_ls2mesh.py FILE.vdb GRID OUT.npz

Meshes grid GRID with pyopenvdb's volumeToMesh (convertToPolygons, isovalue
0, adaptivity 0: what `vdb_tool -ls2mesh` runs) and saves its points,
triangles (quads split) and the voxel size to OUT.npz for
mesh_hausdorff.py, since the venv's numpy cannot load pyopenvdb."""
import sys

import numpy as np
import pyopenvdb as vdb

grid = vdb.read(sys.argv[1], sys.argv[2])
pts, tris, quads = grid.convertToPolygons(isovalue=0.0, adaptivity=0.0)
tris = np.asarray(tris, dtype=np.int64).reshape(-1, 3)
quads = np.asarray(quads, dtype=np.int64).reshape(-1, 4)
faces = np.vstack([tris, quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
np.savez(sys.argv[3], points=np.asarray(pts, dtype=np.float64), faces=faces,
         voxel_size=np.float64(grid.transform.voxelSize()[0]))
