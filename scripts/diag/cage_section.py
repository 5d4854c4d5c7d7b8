"""A cross-section of a cage and its mesh, as a PNG: the mesh in black, the
cage's outer shell blue, inner shell green, sides grey, and the uncovered
samples within 0.4 % of the diagonal of the plane in red.

    .tools/venv/bin/python scripts/diag/cage_section.py cage.usda MESH.obj AXIS OFFSET out.png [x0,x1,y0,y1]

AXIS is 0, 1 or 2 (the plane is x, y or z = OFFSET); the optional box limits
the plot. Needs usd-core, trimesh and matplotlib in the venv (`pip install
matplotlib`). Mesh formats are trimesh's (not .usda: write an OBJ first).
"""
import sys

import matplotlib
import numpy as np
import trimesh
from pxr import Usd, UsdGeom

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

usda, mesh_path, axis, offset, png = sys.argv[1:6]
axis, offset = int(axis), float(offset)
stage = Usd.Stage.Open(usda)


def part(name):
    geom = UsdGeom.Mesh(stage.GetPrimAtPath("/Cage/" + name))
    points = np.array(geom.GetPointsAttr().Get())
    counts = np.array(geom.GetFaceVertexCountsAttr().Get())
    indices = np.array(geom.GetFaceVertexIndicesAttr().Get())
    faces, k = [], 0
    for c in counts:
        q = indices[k : k + c]
        k += c
        faces.extend([q[0], q[j], q[j + 1]] for j in range(1, c - 1))
    return trimesh.Trimesh(points, np.array(faces), process=False)


normal = np.zeros(3)
normal[axis] = 1.0
origin = normal * offset
plane = [a for a in range(3) if a != axis]
fig, ax = plt.subplots(figsize=(10, 10))


def draw(section, **style):
    if section is None:
        return
    for entity in section.entities:
        p = section.vertices[entity.points]
        ax.plot(p[:, plane[0]], p[:, plane[1]], **style)


for name, colour, width in [("outer", "b", 1), ("inner", "g", 1), ("sides", "0.6", 0.4)]:
    draw(part(name).section(normal, origin), color=colour, lw=width)
mesh = trimesh.load(mesh_path, force="mesh")
draw(mesh.section(normal, origin), color="k", lw=1.5)
missed = np.array(UsdGeom.Points(stage.GetPrimAtPath("/Cage/uncovered")).GetPointsAttr().Get())
diagonal = np.linalg.norm(mesh.bounds[1] - mesh.bounds[0])
if len(missed):
    near = missed[np.abs(missed[:, axis] - offset) < 0.004 * diagonal]
    ax.plot(near[:, plane[0]], near[:, plane[1]], "r.", ms=4)
if len(sys.argv) > 6:
    x0, x1, y0, y1 = map(float, sys.argv[6].split(","))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
ax.set_aspect("equal")
fig.savefig(png, dpi=80)
