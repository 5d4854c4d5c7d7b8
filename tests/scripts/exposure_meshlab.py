"""Opens an exposure PLY with MeshLab's own reader (pymeshlab) and prints as JSON
what MeshLab sees: vertex and face counts, the vertex colors (red = deposit,
green = salt, blue = wetness), and whether the `wetness`, `deposit` and `salt`
float properties came in as MeshLab custom attributes (MeshLab's PLY importer
keeps only the properties it knows, such as `quality`; see PyMeshLab issues 368
and 385)."""
import json, sys
import pymeshlab

ms = pymeshlab.MeshSet()
ms.load_new_mesh(sys.argv[1])
m = ms.current_mesh()
out = {
    "vertices": int(m.vertex_number()),
    "faces": int(m.face_number()),
    "has_vertex_color": bool(m.has_vertex_color()),
    # RGBA in [0, 1], one row per vertex, in the file's order.
    "colors": m.vertex_color_matrix()[:, :3].tolist() if m.has_vertex_color() else [],
    "bbox_diagonal": float(m.bounding_box().diagonal()),
    "custom_attributes": {},
}
for name in ("wetness", "deposit", "salt"):
    try:
        a = m.vertex_custom_scalar_attribute_array(name)
        out["custom_attributes"][name] = [float(a.min()), float(a.max())]
    except Exception:
        out["custom_attributes"][name] = None
print(json.dumps(out))
