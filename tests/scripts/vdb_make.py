"""Makes the OpenVDB-written grids the round-trip tests start from.

Run with Debian's /usr/bin/python3 (pyopenvdb, OpenVDB 10.0.1):
    vdb_make.py OUTDIR
Writes (all with pyopenvdb's defaults: blosc + active values, full precision):
    ls.vdb     a level-set sphere, radius 20 voxels, centred at negative
               coordinates, translated transform
    mixed.vdb  a fog volume (varying values, active tiles), a Vec3 "Cd" grid
               spread over several root nodes, a float grid over several root
               nodes at negative coordinates
    half.vdb   the level set and fog volume saved as half floats
"""
import math
import os
import sys

import pyopenvdb as vdb

out = sys.argv[1]
os.makedirs(out, exist_ok=True)

ls = vdb.createLevelSetSphere(radius=2.0, center=(-3.0, 1.5, -2.25), voxelSize=0.1, halfWidth=3.0)
ls.name = "surface"
ls.transform.translate((0.5, -0.25, 1.0))
ls.creator = "vdb_make.py"

fog = vdb.FloatGrid()
fog.name = "density"
fog.gridClass = vdb.GridClass.FOG_VOLUME
fog.transform = vdb.createLinearTransform(voxelSize=0.05)
acc = fog.getAccessor()
for i in range(-20, 12):
    for j in range(-9, 14):
        for k in range(-5, 7):
            v = 0.5 + 0.5 * math.sin(0.3 * i) * math.cos(0.2 * j + k)
            if v > 0.1:
                acc.setValueOn((i, j, k), v)
# Active tiles: a 16^3 block fills whole leaves, which OpenVDB stores as tiles.
fog.fill((32, 32, 32), (47, 47, 47), 0.75, True)

cd = vdb.Vec3SGrid()
cd.name = "Cd"
cd.transform = vdb.createLinearTransform(voxelSize=0.05)
acc = cd.getAccessor()
for n, ijk in enumerate([(0, 0, 0), (1, 2, 3), (-1, -1, -1), (5000, -9000, 3), (-4097, 4096, 12),
                         (100000, 7, -7)]):
    acc.setValueOn(ijk, (0.1 * n, 1.0 - 0.1 * n, 0.5 + n))
for i in range(-6, 6):
    for j in range(-3, 3):
        acc.setValueOn((i, j, 40), (i / 6.0, j / 3.0, 0.25))

roots = vdb.FloatGrid(background=-2.5)
roots.name = "moisture"
acc = roots.getAccessor()
for n, ijk in enumerate([(-1, -1, -1), (-4096, 0, 0), (-4097, -8193, 5), (4095, 4096, -1),
                         (-70000, 12, 12), (0, 0, 0), (8, -8, 8)]):
    acc.setValueOn(ijk, 0.125 * n - 0.3)
acc.setValueOff((9, -8, 8), 3.5)  # an inactive value that is not the background

vdb.write(os.path.join(out, "ls.vdb"), grids=[ls])
vdb.write(os.path.join(out, "mixed.vdb"), grids=[fog, cd, roots])

ls_h = ls.deepCopy()
ls_h.saveFloatAsHalf = True
fog_h = fog.deepCopy()
fog_h.saveFloatAsHalf = True
vdb.write(os.path.join(out, "half.vdb"), grids=[ls_h, fog_h])
