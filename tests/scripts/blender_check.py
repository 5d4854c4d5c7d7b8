"""Checks a weathered surface (.glb) and its volume (.vdb) in Blender 3.4, headless.

usage: blender -b --factory-startup --python-exit-code 1 \
           --python tests/scripts/blender_check.py -- WEATHERED.glb WEATHERED.vdb OUT.png

1. Imports the glTF (Blender's importer turns its Y up into Z up) and the .vdb
   (bpy.ops.object.volume_import), turns the volume +90 degrees about X (the
   .vdb is Y up too), and checks that its grids include density, surface and
   Cd and that the volume lines up with the mesh: the bounding boxes of the
   `surface` zero level and of the `density` 0.5 level (both extracted by
   Blender's own Volume to Mesh modifier) must each lie within BBOX_TOL of the
   mesh's size, or one voxel if that is more, of the mesh's world bounding box
   on every side. (Blender's Object.bound_box of a volume is the union of the
   grids' 8^3 leaf nodes, too coarse to prove anything, so it is only reported;
   Volume to Mesh adds half a voxel to every vertex, "to align with the volume"
   (blender #85312), which is taken off again here.)
2. Renders a small frame with Cycles on the CPU: Principled BSDF whose base
   colour is the mesh's COLOR_0, Principled Volume reading `density` (and `Cd`
   as its colour), a sun, a camera framing the mesh from the front, transparent
   film. Saves OUT.png.
3. Loads OUT.png back and compares its alpha > 0.5 mask with the mesh's
   silhouette, rasterized here in numpy from the triangles projected with
   bpy_extras.object_utils.world_to_camera_view (independent of the render):
   coverage > MIN_COVERAGE, IoU > MIN_IOU, mean RGB over covered pixels
   > MIN_RGB (in linear light, the PNG's sRGB values decoded; mean_srgb in the
   JSON is the raw PNG mean).

Prints one JSON line on stdout, starting with {"check": "blender_check", ...},
with the figures; every failed check goes to stderr and the exit status is 1
(2 for a usage error)."""
import json
import math
import os
import sys
import time

import bpy
import numpy as np
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

# Blender 3.4's glTF importer still uses the numpy aliases that Debian's
# numpy 1.24 removed.
for _alias, _real in (("bool", np.bool_), ("int", np.int_), ("float", np.float64),
                      ("object", np.object_)):
    if _alias not in np.__dict__:
        setattr(np, _alias, _real)

WIDTH, HEIGHT, SAMPLES = 160, 240, 16
REQUIRED_GRIDS = ("density", "surface", "Cd")
BBOX_TOL = 0.03      # of the mesh's largest extent
MIN_COVERAGE = 0.01  # fraction of the frame
MIN_IOU = 0.9
MIN_RGB = 0.02

T0 = time.monotonic()


def die(msg, code=1):
    sys.stderr.write("blender_check: FAIL: %s\n" % msg)
    sys.stderr.flush()
    sys.stdout.flush()
    raise SystemExit(code)  # Blender exits with this status


def new_material(name):
    """A material whose node tree holds only an output node, named "out"."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    for n in list(nodes):
        nodes.remove(n)
    out = nodes.new("ShaderNodeOutputMaterial")
    out.name = "out"
    out.target = "ALL"
    return mat


def world_vertices(obj):
    """(N, 3) world positions and (T, 3) vertex indices of a mesh object."""
    me = obj.data
    n = len(me.vertices)
    co = np.empty(n * 3, np.float64)
    me.vertices.foreach_get("co", co)
    co = co.reshape(n, 3)
    m = np.array(obj.matrix_world, np.float64)
    co = co @ m[:3, :3].T + m[:3, 3]
    me.calc_loop_triangles()
    tris = np.empty(len(me.loop_triangles) * 3, np.int64)
    me.loop_triangles.foreach_get("vertices", tris)
    return co, tris.reshape(-1, 3)


def iso_bbox(vol, grid, threshold, half_voxel):
    """World bounding box of a grid's iso-surface, by Blender's Volume to Mesh.

    Returns (lo, hi, vertex count) or None when the iso-surface is empty."""
    me = bpy.data.meshes.new("iso_" + grid)
    helper = bpy.data.objects.new("iso_" + grid, me)  # at the origin: its space is world space
    bpy.context.scene.collection.objects.link(helper)
    mod = helper.modifiers.new("v2m", "VOLUME_TO_MESH")
    mod.object = vol
    mod.grid_name = grid
    mod.threshold = threshold
    mod.resolution_mode = "GRID"
    mod.adaptivity = 0.0
    try:
        dg = bpy.context.evaluated_depsgraph_get()
        ev = helper.evaluated_get(dg)
        em = ev.to_mesh()
        n = len(em.vertices)
        co = np.empty(n * 3, np.float64)
        em.vertices.foreach_get("co", co)
        ev.to_mesh_clear()
    finally:
        bpy.data.objects.remove(helper)
        bpy.data.meshes.remove(me)
    if n == 0:
        return None
    co = co.reshape(n, 3) - half_voxel
    return co.min(0), co.max(0), n


def rasterize(px, py, tris, width, height, chunk=1 << 22):
    """Boolean (height, width) mask of the pixels whose centre lies in any of the
    triangles; px, py in pixels, y up (row 0 is the bottom row, as image.pixels)."""
    mask = np.zeros(height * width, bool)
    x = px[tris]
    y = py[tris]
    area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    # pixel centres (i + 0.5, j + 0.5) inside each triangle's bounding box
    i0 = np.ceil(x.min(1) - 0.5).astype(np.int64)
    i1 = np.floor(x.max(1) - 0.5).astype(np.int64)
    j0 = np.ceil(y.min(1) - 0.5).astype(np.int64)
    j1 = np.floor(y.max(1) - 0.5).astype(np.int64)
    keep = (np.abs(area) > 1e-12) & (i1 >= 0) & (i0 <= width - 1) & (j1 >= 0) & (j0 <= height - 1)
    i0 = np.clip(i0, 0, width - 1)
    i1 = np.clip(i1, 0, width - 1)
    j0 = np.clip(j0, 0, height - 1)
    j1 = np.clip(j1, 0, height - 1)
    keep &= (i1 >= i0) & (j1 >= j0)
    idx = np.nonzero(keep)[0]
    if idx.size == 0:
        return mask.reshape(height, width)
    nx = (i1 - i0 + 1)[idx]
    count = nx * (j1 - j0 + 1)[idx]
    ends = np.cumsum(count)
    start = 0
    while start < idx.size:
        # triangles [start, stop) with at most `chunk` candidate pixels (at least one triangle)
        base = ends[start - 1] if start else 0
        stop = max(start + 1, int(np.searchsorted(ends, base + chunk, side="right")))
        t = np.repeat(np.arange(start, stop), count[start:stop])
        k = np.arange(t.size) - np.repeat(np.cumsum(count[start:stop]) - count[start:stop], count[start:stop])
        tri = idx[t]
        ii = i0[tri] + k % nx[t]
        jj = j0[tri] + k // nx[t]
        cx = ii + 0.5
        cy = jj + 0.5
        s = np.sign(area[tri])
        xt, yt = x[tri], y[tri]
        inside = np.ones(t.size, bool)
        for a, b in ((0, 1), (1, 2), (2, 0)):
            e = (xt[:, b] - xt[:, a]) * (cy - yt[:, a]) - (yt[:, b] - yt[:, a]) * (cx - xt[:, a])
            inside &= s * e >= -1e-9
        mask[jj[inside] * width + ii[inside]] = True
        start = stop
    return mask.reshape(height, width)


def main():
    if "--" not in sys.argv or len(sys.argv) - sys.argv.index("--") - 1 != 3:
        die("usage: blender -b --factory-startup --python-exit-code 1 --python "
            "blender_check.py -- WEATHERED.glb WEATHERED.vdb OUT.png", 2)
    glb, vdb, out = (os.path.abspath(a) for a in sys.argv[sys.argv.index("--") + 1:])
    for p in (glb, vdb):
        if not os.path.isfile(p):
            die("no such file: %s" % p)
    failures = []
    figures = {"check": "blender_check", "glb": glb, "vdb": vdb, "png": out}

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene

    # --- 1. import -----------------------------------------------------------
    try:
        r = bpy.ops.import_scene.gltf(filepath=glb)
    except Exception as e:  # the importer raises on a broken file
        die("glTF import of %s failed: %s" % (glb, e))
    meshes = [o for o in scene.objects if o.type == "MESH"]
    if "FINISHED" not in r or not meshes:
        die("glTF import of %s gave no mesh (%s)" % (glb, r))
    before = set(scene.objects)
    try:
        r = bpy.ops.object.volume_import(filepath=vdb, relative_path=False,
                                         use_sequence_detection=False, align="WORLD")
    except Exception as e:
        die("volume import of %s failed: %s" % (vdb, e))
    vols = [o for o in scene.objects if o.type == "VOLUME" and o not in before]
    if "FINISHED" not in r or len(vols) != 1:
        die("volume import of %s gave %d volume objects (%s)" % (vdb, len(vols), r))
    vol = vols[0]
    # the .vdb is Y up, Blender Z up: the same turn the glTF importer makes
    vol.location = (0.0, 0.0, 0.0)
    vol.rotation_mode = "XYZ"
    vol.rotation_euler = (math.pi / 2, 0.0, 0.0)
    vol.scale = (1.0, 1.0, 1.0)
    bpy.context.view_layer.update()

    if not vol.data.grids.load():
        die("Blender cannot load the grids of %s: %s" % (vdb, vol.data.grids.error_message))
    grids = {g.name: g for g in vol.data.grids}
    figures["grids"] = sorted(grids)
    figures["grid_types"] = {n: g.data_type for n, g in grids.items()}
    missing = [g for g in REQUIRED_GRIDS if g not in grids]
    if missing:
        failures.append("grids %s missing from %s (has %s)" % (missing, vdb, sorted(grids)))

    # mesh geometry, world space
    parts = [world_vertices(o) for o in meshes]
    offs = np.cumsum([0] + [len(p[0]) for p in parts])
    verts = np.concatenate([p[0] for p in parts])
    tris = np.concatenate([p[1] + o for p, o in zip(parts, offs)])
    figures["mesh_vertices"] = int(len(verts))
    figures["mesh_triangles"] = int(len(tris))
    if len(tris) == 0:
        die("the glTF mesh has no triangles")
    mlo, mhi = verts.min(0), verts.max(0)
    size = float((mhi - mlo).max())
    figures["mesh_bbox"] = [mlo.round(5).tolist(), mhi.round(5).tolist()]

    # voxel edge in world space (per world axis, as Blender's Volume to Mesh adds it)
    ref = grids.get("surface") or grids.get("density") or next(iter(grids.values()), None)
    if ref is not None:
        m = np.array(vol.matrix_world @ ref.matrix_object, np.float64)[:3, :3]
        voxel = np.linalg.norm(m, axis=0)
    else:
        voxel = np.zeros(3)
    figures["voxel_size"] = round(float(voxel.max()), 6)
    tol = max(BBOX_TOL * size, float(voxel.max()))
    figures["bbox_tol"] = round(tol / size, 5) if size > 0 else None

    corners = [vol.matrix_world @ Vector(c) for c in vol.bound_box]
    figures["volume_bound_box"] = [[round(min(c[i] for c in corners), 5) for i in range(3)],
                                   [round(max(c[i] for c in corners), 5) for i in range(3)]]
    bbox_err = {}
    for grid, thr in (("surface", 0.0), ("density", 0.5)):
        if grid not in grids:
            continue
        got = iso_bbox(vol, grid, thr, voxel / 2.0)
        if got is None:
            failures.append("the %s grid has no iso-surface at %g" % (grid, thr))
            continue
        lo, hi, _ = got
        err = float(max(np.abs(lo - mlo).max(), np.abs(hi - mhi).max()))
        bbox_err[grid] = {"bbox": [lo.round(5).tolist(), hi.round(5).tolist()],
                          "error": round(err / size, 5) if size > 0 else None}
        if not err <= tol:
            failures.append(
                "volume does not line up with the mesh: the %s grid's iso-surface spans %s..%s, "
                "the mesh %s..%s; worst side off by %.4g (%.2f%% of the mesh's size %.4g, allowed %.2f%%)"
                % (grid, lo.round(4).tolist(), hi.round(4).tolist(), mlo.round(4).tolist(),
                   mhi.round(4).tolist(), err, 100 * err / size, size, 100 * tol / size))
    if not bbox_err:
        failures.append("neither a surface nor a density grid to measure the volume's bounds by")
    figures["bbox_error"] = max((v["error"] for v in bbox_err.values()), default=None)
    figures["bbox"] = bbox_err

    # --- 2. render -----------------------------------------------------------
    # node trees built from scratch: the default one of a new material depends on
    # the active object (a Principled Volume once a volume is active)
    stone = new_material("stone")
    nodes = stone.node_tree.nodes
    bsdf = nodes.new("ShaderNodeBsdfPrincipled")
    stone.node_tree.links.new(bsdf.outputs["BSDF"], nodes["out"].inputs["Surface"])
    bsdf.inputs["Roughness"].default_value = 0.8
    colors = [o.data.color_attributes[0].name for o in meshes if o.data.color_attributes]
    figures["color_attribute"] = colors[0] if colors else None
    if not colors:
        failures.append("the glTF mesh has no vertex colours (COLOR_0)")
    else:
        vc = nodes.new("ShaderNodeVertexColor")
        vc.layer_name = colors[0]
        stone.node_tree.links.new(vc.outputs["Color"], bsdf.inputs["Base Color"])
    for o in meshes:
        o.data.materials.clear()
        o.data.materials.append(stone)
        for slot in o.material_slots:
            slot.link = "DATA"

    fog = new_material("fog")
    fn = fog.node_tree.nodes
    pv = fn.new("ShaderNodeVolumePrincipled")
    pv.inputs["Density Attribute"].default_value = "density"
    pv.inputs["Color Attribute"].default_value = "Cd"
    fog.node_tree.links.new(pv.outputs["Volume"], fn["out"].inputs["Volume"])
    vol.data.materials.clear()
    vol.data.materials.append(fog)

    center = Vector(((mlo + mhi) / 2).tolist())
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    scene.collection.objects.link(cam)
    scene.camera = cam
    # from the front (glTF +Z is Blender -Y), a little from the right and above
    view = Vector((0.25, -1.0, 0.15)).normalized()
    cam.rotation_euler = (-view).to_track_quat("-Z", "Y").to_euler()
    scene.render.resolution_x = WIDTH
    scene.render.resolution_y = HEIGHT
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0
    cam.location = center + view * (3.0 * size)
    bpy.context.view_layer.update()
    box = [Vector((a, b, c)) for a in (mlo[0], mhi[0]) for b in (mlo[1], mhi[1]) for c in (mlo[2], mhi[2])]
    fit, _ = cam.camera_fit_coords(bpy.context.evaluated_depsgraph_get(),
                                   [f for v in box for f in v])
    cam.location = fit + view * (0.12 * (fit - center).length)  # a margin around the box
    cam.data.clip_start = 0.01 * size
    cam.data.clip_end = 100.0 * size

    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    sun.data.energy = 4.0
    sun.rotation_euler = (0.8, -0.5, -0.6)
    scene.collection.objects.link(sun)
    world = bpy.data.worlds.new("w")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.4
    scene.world = world

    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = SAMPLES
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.use_denoising = False  # this build has no OpenImageDenoise
    scene.render.film_transparent = True
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"
    scene.render.image_settings.color_depth = "8"
    scene.render.use_file_extension = False
    scene.render.filepath = out
    bpy.context.view_layer.update()
    t = time.monotonic()
    bpy.ops.render.render(write_still=True)
    figures["render_seconds"] = round(time.monotonic() - t, 2)
    if not os.path.isfile(out):
        die("Cycles wrote no %s" % out)

    # --- 3. the frame against the projected mesh -----------------------------
    img = bpy.data.images.load(out, check_existing=False)
    w, h = img.size
    if (w, h) != (WIDTH, HEIGHT):
        die("%s is %dx%d, not %dx%d" % (out, w, h, WIDTH, HEIGHT))
    pix = np.empty(w * h * 4, np.float32)
    img.pixels.foreach_get(pix)
    pix = pix.reshape(h, w, 4)  # row 0 is the bottom row
    covered = pix[:, :, 3] > 0.5

    depsgraph = bpy.context.evaluated_depsgraph_get()
    cam_eval = cam.evaluated_get(depsgraph)
    ndc = np.array([tuple(world_to_camera_view(scene, cam_eval, Vector(v))) for v in verts.tolist()])
    behind = int((ndc[:, 2] <= cam.data.clip_start).sum())
    if behind:
        failures.append("%d mesh vertices lie behind the camera's near plane" % behind)
    expected = rasterize(ndc[:, 0] * w, ndc[:, 1] * h, tris, w, h)

    coverage = float(covered.mean())
    union = int((covered | expected).sum())
    iou = float((covered & expected).sum()) / union if union else 0.0
    # the PNG holds display (sRGB-encoded) values: judge the colour in linear
    # light, where black stays black (sRGB 0.02 is only linear 0.0015)
    rgb = pix[covered][:, :3] if covered.any() else np.zeros((1, 3), np.float32)
    if not img.is_float and img.colorspace_settings.name == "sRGB":
        lin = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    else:
        lin = rgb
    mean_rgb = lin.mean(0)
    figures["mean_srgb"] = [round(float(c), 5) for c in rgb.mean(0)]
    figures.update({
        "width": w, "height": h, "samples": SAMPLES,
        "coverage": round(coverage, 5),
        "expected_coverage": round(float(expected.mean()), 5),
        "iou": round(iou, 5),
        "mean_rgb": [round(float(c), 5) for c in mean_rgb],
    })
    if not coverage > MIN_COVERAGE:
        failures.append("the frame is (nearly) empty: %.3f%% of it covered, want > %.1f%%"
                        % (100 * coverage, 100 * MIN_COVERAGE))
    if not iou > MIN_IOU:
        failures.append("the rendered stone is not where the mesh projects: IoU %.4f, want > %.2f "
                        "(covered %.2f%%, projected %.2f%% of the frame)"
                        % (iou, MIN_IOU, 100 * coverage, 100 * float(expected.mean())))
    if not float(mean_rgb.mean()) > MIN_RGB:
        failures.append("the covered pixels are black: mean linear RGB %s, want > %g"
                        % ([round(float(c), 4) for c in mean_rgb], MIN_RGB))

    figures["failures"] = failures
    figures["ok"] = not failures
    figures["seconds"] = round(time.monotonic() - T0, 2)
    sys.stdout.write(json.dumps(figures) + "\n")
    sys.stdout.flush()
    if failures:
        for f in failures:
            sys.stderr.write("blender_check: FAIL: %s\n" % f)
        die("%d check(s) failed" % len(failures))


try:
    main()
except SystemExit:
    raise
except BaseException as e:  # anything unexpected is a failure, never a pass
    import traceback
    traceback.print_exc()
    die("%s: %s" % (type(e).__name__, e))
sys.stdout.flush()
