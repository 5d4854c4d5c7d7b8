"""Renders a weathered surface (.glb) with Blender's Cycles, headless.

usage: blender -b --factory-startup --python scripts/blender_render.py -- IN.glb OUT.png [WIDTH HEIGHT [SIDE]]

SIDE is front (default: the camera on the glTF +Z side) or back (on the -Z side).

Imports the glTF, shades it with a Principled BSDF whose base colour is the
mesh's COLOR_0 (the simulated albedo), frames it with a camera from the front
and a sun from the upper left, and renders a few dozen samples (this
Blender has no OpenImageDenoise, so denoising is off)."""
import sys

import bpy
import numpy
from mathutils import Vector

# Blender 3.4's glTF importer still uses the numpy aliases that Debian's
# numpy 1.24 removed.
for alias, real in (("bool", numpy.bool_), ("int", numpy.int_), ("float", numpy.float64), ("object", numpy.object_)):
    if alias not in numpy.__dict__:
        setattr(numpy, alias, real)

argv = sys.argv[sys.argv.index("--") + 1:]
src, out = argv[0], argv[1]
width = int(argv[2]) if len(argv) > 2 else 360
height = int(argv[3]) if len(argv) > 3 else 540
side = argv[4] if len(argv) > 4 else "front"
if side not in ("front", "back"):
    sys.exit(f"blender_render.py: side {side!r}: expected front or back")

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=src)
objs = [o for o in bpy.context.scene.objects if o.type == "MESH"]
obj = objs[0]
mat = bpy.data.materials.new("stone")
mat.use_nodes = True
nodes = mat.node_tree.nodes
bsdf = nodes["Principled BSDF"]
bsdf.inputs["Roughness"].default_value = 0.8
attr = nodes.new("ShaderNodeVertexColor")
if obj.data.color_attributes:
    attr.layer_name = obj.data.color_attributes[0].name
mat.node_tree.links.new(attr.outputs["Color"], bsdf.inputs["Base Color"])
obj.data.materials.clear()
obj.data.materials.append(mat)

corners = [obj.matrix_world @ Vector(c) for c in obj.bound_box]
lo = Vector([min(c[i] for c in corners) for i in range(3)])
hi = Vector([max(c[i] for c in corners) for i in range(3)])
center = (lo + hi) / 2
size = max(hi - lo)

scene = bpy.context.scene
cam_data = bpy.data.cameras.new("cam")
cam = bpy.data.objects.new("cam", cam_data)
scene.collection.objects.link(cam)
# glTF is Y up; Blender's importer turns it to Z up.
facing = -1.0 if side == "front" else 1.0
cam.location = center + Vector((0.35 * size, 1.9 * facing * size, 0.25 * size))
cam.rotation_euler = (center - cam.location).to_track_quat("-Z", "Y").to_euler()
scene.camera = cam
sun_data = bpy.data.lights.new("sun", "SUN")
sun_data.energy = 4.0
sun = bpy.data.objects.new("sun", sun_data)
# The same light on the side the camera sees: turned half round for the back.
sun.rotation_euler = (0.8, -0.5, -0.6 if side == "front" else -0.6 + 3.14159265)
scene.collection.objects.link(sun)
world = bpy.data.worlds.new("w")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.4
scene.world = world

scene.render.engine = "CYCLES"
scene.cycles.samples = 48
scene.cycles.use_denoising = False
scene.render.resolution_x = width
scene.render.resolution_y = height
scene.render.filepath = out
bpy.ops.render.render(write_still=True)
