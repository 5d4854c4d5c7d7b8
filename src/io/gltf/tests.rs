//! Unit tests of the glTF reader, on small files whose JSON and bytes are
//! written here by hand.

use super::*;
use base64::Engine;
use serde_json::{json, Value};

/// Accessors and buffer views over one binary buffer.
#[derive(Default)]
struct Bin {
    bytes: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Bin {
    /// Adds a view holding `data` and an accessor over all of it.
    fn add(&mut self, data: &[u8], component: u32, ty: &str, count: usize, extra: Value) -> usize {
        while !self.bytes.len().is_multiple_of(4) {
            self.bytes.push(0);
        }
        self.views.push(json!({
            "buffer": 0, "byteOffset": self.bytes.len(), "byteLength": data.len()
        }));
        self.bytes.extend_from_slice(data);
        let mut acc = json!({
            "bufferView": self.views.len() - 1,
            "componentType": component,
            "count": count,
            "type": ty,
        });
        if let (Value::Object(a), Value::Object(e)) = (&mut acc, extra) {
            a.extend(e);
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }

    fn vec3(&mut self, points: &[[f32; 3]]) -> usize {
        let data: Vec<u8> = points
            .iter()
            .flatten()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let lo = (0..3).map(|k| points.iter().map(|p| p[k]).fold(f32::MAX, f32::min));
        let hi = (0..3).map(|k| points.iter().map(|p| p[k]).fold(f32::MIN, f32::max));
        let extra = json!({"min": lo.collect::<Vec<_>>(), "max": hi.collect::<Vec<_>>()});
        self.add(&data, 5126, "VEC3", points.len(), extra)
    }

    fn scalars(&mut self, values: &[f32]) -> usize {
        let data: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.add(&data, 5126, "SCALAR", values.len(), json!({}))
    }

    fn indices(&mut self, values: &[u16]) -> usize {
        let data: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.add(&data, 5123, "SCALAR", values.len(), json!({}))
    }

    /// The glTF JSON with the given meshes and nodes, scene 0 holding
    /// `roots`, and the buffer at `uri` (`None`: the GLB binary chunk).
    fn json(&self, meshes: Value, nodes: Value, roots: &[usize], uri: Option<&str>) -> Value {
        let mut buffer = json!({"byteLength": self.bytes.len()});
        if let Some(uri) = uri {
            buffer["uri"] = json!(uri);
        }
        json!({
            "asset": {"version": "2.0"},
            "scene": 0,
            "scenes": [{"nodes": roots}],
            "nodes": nodes,
            "meshes": meshes,
            "accessors": self.accessors,
            "bufferViews": self.views,
            "buffers": [buffer],
        })
    }

    fn data_uri(&self) -> String {
        format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&self.bytes)
        )
    }

    /// A GLB container (section 4 of the specification) of `json` and these bytes.
    fn glb(&self, json: &Value) -> Vec<u8> {
        let mut j = serde_json::to_vec(json).unwrap();
        while !j.len().is_multiple_of(4) {
            j.push(b' ');
        }
        let mut b = self.bytes.clone();
        while !b.len().is_multiple_of(4) {
            b.push(0);
        }
        let total = 12 + 8 + j.len() + 8 + b.len();
        let mut out = Vec::new();
        out.extend(b"glTF");
        out.extend(2u32.to_le_bytes());
        out.extend((total as u32).to_le_bytes());
        out.extend((j.len() as u32).to_le_bytes());
        out.extend(0x4E4F534Au32.to_le_bytes());
        out.extend(j);
        out.extend((b.len() as u32).to_le_bytes());
        out.extend(0x004E4942u32.to_le_bytes());
        out.extend(b);
        out
    }
}

fn parse_json(json: &Value, path: &Path) -> Result<Mesh, ReadError> {
    parse(&serde_json::to_vec(json).unwrap(), path).and_then(|m| crate::io::check(m, path))
}

fn err_of(r: Result<Mesh, ReadError>) -> String {
    r.unwrap_err().to_string()
}

const TRI: [[f32; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// One indexed triangle with normals, under a TRS root and a matrix child.
fn hierarchy() -> (Bin, Value) {
    let mut bin = Bin::default();
    let pos = bin.vec3(&TRI);
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let nrm = bin.vec3(&[[h, h, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]);
    let idx = bin.indices(&[0, 1, 2]);
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let meshes = json!([{"primitives": [{
        "attributes": {"POSITION": pos, "NORMAL": nrm}, "indices": idx
    }]}]);
    let nodes = json!([
        {"children": [1], "translation": [10.0, 0.0, 0.0],
         "rotation": [0.0, 0.0, s, s], "scale": [2.0, 1.0, 1.0]},
        {"mesh": 0, "matrix": [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0,
                               0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 1.0]}
    ]);
    (bin, json!({"meshes": meshes, "nodes": nodes}))
}

fn check_hierarchy(m: &Mesh) {
    // (1,0,0) moved by the child to (1,1,0), scaled to (2,1,0), turned 90
    // degrees about z to (-1,2,0) and moved to (9,2,0).
    assert!(
        (m.positions[0] - DVec3::new(9.0, 2.0, 0.0)).length() < 1e-6,
        "{}",
        m.positions[0]
    );
    assert!(
        (m.positions[2] - DVec3::new(9.0, 0.0, 1.0)).length() < 1e-6,
        "{}",
        m.positions[2]
    );
    // The normal (1,1,0)/sqrt 2 under scale (2,1,1) goes by the inverse
    // transpose to (0.5,1,0), then turns to (-1,0.5,0).
    let n = m.normals.as_ref().unwrap()[0];
    let want = Vec3::new(-1.0, 0.5, 0.0).normalize();
    assert!((n - want).length() < 1e-6, "{n}");
    assert_eq!(m.triangles, [[0, 1, 2]]);
    assert_eq!(m.source_polygons, 1);
    assert_eq!(m.provenance.up_axis, UpAxis::Y);
}

#[test]
fn external_buffer_with_trs_and_matrix_nodes() {
    let dir = tempfile::tempdir().unwrap();
    let (bin, parts) = hierarchy();
    std::fs::write(dir.path().join("tri data.bin"), &bin.bytes).unwrap();
    let json = bin.json(
        parts["meshes"].clone(),
        parts["nodes"].clone(),
        &[0],
        Some("tri%20data.bin"),
    );
    let path = dir.path().join("tri.gltf");
    std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
    let m = read(&path).unwrap();
    check_hierarchy(&m);
    assert_eq!(m.provenance.format, MeshFormat::Gltf);
}

#[test]
fn base64_buffer_and_glb_read_from_memory_alike() {
    let (bin, parts) = hierarchy();
    let (meshes, nodes) = (parts["meshes"].clone(), parts["nodes"].clone());
    let nowhere = Path::new("/nonexistent/in-memory.gltf");
    let a = parse_json(
        &bin.json(meshes.clone(), nodes.clone(), &[0], Some(&bin.data_uri())),
        nowhere,
    )
    .unwrap();
    check_hierarchy(&a);
    let glb = bin.glb(&bin.json(meshes, nodes, &[0], None));
    let b = parse(&glb, Path::new("/nonexistent/in-memory.glb")).unwrap();
    assert_eq!(b.provenance.format, MeshFormat::Glb);
    assert_eq!(
        (a.positions, a.normals, a.triangles),
        (b.positions, b.normals, b.triangles)
    );
}

#[test]
fn strip_fan_and_skipped_points() {
    let mut bin = Bin::default();
    let row: Vec<[f32; 3]> = (0..5).map(|i| [i as f32, (i % 2) as f32, 0.0]).collect();
    let strip = bin.vec3(&row);
    let fan_pts = bin.vec3(&[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
    ]);
    let fan_idx = bin.indices(&[0, 1, 2, 3, 4]);
    let meshes = json!([{"primitives": [
        {"attributes": {"POSITION": strip}, "mode": 5},
        {"attributes": {"POSITION": strip}, "mode": 0},
        {"attributes": {"POSITION": fan_pts}, "indices": fan_idx, "mode": 6},
    ]}]);
    let json = bin.json(meshes, json!([{"mesh": 0}]), &[0], Some(&bin.data_uri()));
    let m = parse_json(&json, Path::new("s.gltf")).unwrap();
    // The point primitive gives nothing; the fan's vertices start at 5.
    assert_eq!(m.positions.len(), 10);
    assert_eq!(
        m.triangles,
        [
            [0, 1, 2],
            [1, 3, 2],
            [2, 3, 4],
            [6, 7, 5],
            [7, 8, 5],
            [8, 9, 5]
        ]
    );
    assert_eq!(m.source_polygons, 6);
    for t in &m.triangles {
        let p = t.map(|i| m.positions[i as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]);
        assert!(n.z.abs() > 0.0, "non-degenerate");
    }
}

#[test]
fn colors_and_custom_attributes() {
    let mut bin = Bin::default();
    let pos = bin.vec3(&TRI);
    let rgba: [u8; 12] = [255, 0, 51, 255, 0, 255, 0, 128, 0, 0, 255, 0];
    let c8 = bin.add(&rgba, 5121, "VEC4", 3, json!({"normalized": true}));
    let c16: Vec<u8> = [65535u16, 0, 0, 0, 32768, 0, 0, 0, 65535]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let c16 = bin.add(&c16, 5123, "VEC3", 3, json!({"normalized": true}));
    let wet = bin.scalars(&[0.25, 0.5, 1.0]);
    let meshes = json!([{"primitives": [
        {"attributes": {"POSITION": pos, "COLOR_0": c8, "_WETNESS": wet}},
        {"attributes": {"POSITION": pos, "COLOR_0": c16}},
        {"attributes": {"POSITION": pos}},
    ]}]);
    let json = bin.json(meshes, json!([{"mesh": 0}]), &[0], Some(&bin.data_uri()));
    let m = parse_json(&json, Path::new("c.gltf")).unwrap();
    let c = m.colors.unwrap();
    assert_eq!(c.len(), 9);
    assert!(
        (c[0] - Vec3::new(1.0, 0.0, 0.2)).length() < 1e-6,
        "{}",
        c[0]
    );
    assert_eq!(c[2], Vec3::Z);
    assert_eq!(c[3], Vec3::X);
    assert!((c[4].y - 32768.0 / 65535.0).abs() < 1e-6);
    assert_eq!(c[8], Vec3::ONE, "no COLOR_0: white");
    assert_eq!(
        m.attributes["WETNESS"],
        [0.25, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    );
    assert_eq!(m.attributes.len(), 1);
}

#[test]
fn root_nodes_without_scenes_and_mirrors() {
    let mut bin = Bin::default();
    let pos = bin.vec3(&TRI);
    let meshes = json!([{"primitives": [{"attributes": {"POSITION": pos}}]}]);
    let nodes = json!([
        {"mesh": 0, "scale": [-1.0, 1.0, 1.0], "children": [1]},
        {"mesh": 0, "translation": [0.0, 0.0, 5.0]},
        {"mesh": 0, "translation": [0.0, 3.0, 0.0]}
    ]);
    let mut json = bin.json(meshes, nodes, &[], Some(&bin.data_uri()));
    json.as_object_mut().unwrap().remove("scene");
    json.as_object_mut().unwrap().remove("scenes");
    let m = parse_json(&json, Path::new("r.gltf")).unwrap();
    // Roots 0 and 2, with node 1 under 0: three copies, in that order.
    assert_eq!(m.positions.len(), 9);
    assert_eq!(m.positions[0], DVec3::new(-1.0, 0.0, 0.0));
    assert_eq!(m.positions[5], DVec3::new(0.0, 0.0, 6.0));
    assert_eq!(m.positions[7], DVec3::new(0.0, 4.0, 0.0));
    // The mirrored copies are flipped back to counter-clockwise.
    assert_eq!(m.triangles, [[0, 2, 1], [3, 5, 4], [6, 7, 8]]);
}

#[test]
fn errors_name_the_buffer_or_accessor() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.gltf");
    let (bin, parts) = hierarchy();
    let (meshes, nodes) = (parts["meshes"].clone(), parts["nodes"].clone());
    let good = bin.json(meshes.clone(), nodes.clone(), &[0], Some(&bin.data_uri()));
    assert!(parse_json(&good, &path).is_ok());

    let missing = bin.json(meshes.clone(), nodes.clone(), &[0], Some("missing.bin"));
    let e = err_of(parse_json(&missing, &path));
    assert!(
        e.contains("buffer 0 (\"missing.bin\")") && e.contains("cannot read the buffer file"),
        "{e}"
    );
    assert!(e.contains("bad.gltf"), "{e}");

    let mut cases: Vec<(Value, &str, &str)> = Vec::new();
    let mut j = good.clone();
    j["accessors"][0]["count"] = json!(4);
    cases.push((j, "accessor 0", "run past the end of buffer view 0"));
    let mut j = good.clone();
    j["accessors"][1]["byteOffset"] = json!(8);
    cases.push((j, "accessor 1", "run past the end"));
    let mut j = good.clone();
    j["bufferViews"][2]["byteLength"] = json!(4000);
    cases.push((j, "accessor 2", "runs past the end of buffer 0"));
    let mut j = good.clone();
    j["buffers"][0]["byteLength"] = json!(4000);
    cases.push((j, "buffer 0 (data URI)", "byteLength is 4000"));
    let mut j = good.clone();
    j["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,@@@");
    cases.push((j, "buffer 0 (data URI)", "bad base64"));
    let mut j = good.clone();
    j["buffers"][0]["uri"] = json!("https://example.com/x.bin");
    cases.push((j, "buffer 0", "unsupported"));
    let mut j = good.clone();
    j["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(2);
    cases.push((j, "accessor 2", "NORMAL has 1 components"));
    let mut j = good.clone();
    j["meshes"][0]["primitives"][0]["attributes"]
        .as_object_mut()
        .unwrap()
        .remove("POSITION");
    cases.push((j, "meshes[0].primitives[0]", "[\"POSITION\"]: Missing data"));
    let mut j = good.clone();
    j["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    j["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
    cases.push((j, "file", "KHR_draco_mesh_compression"));
    let mut j = good.clone();
    j["accessors"][1]["sparse"] = json!({
        "count": 1,
        "indices": {"bufferView": 2, "componentType": 5123},
        "values": {"bufferView": 1}
    });
    cases.push((j, "accessor 1", "sparse accessors are not read"));
    let mut j = good.clone();
    j["nodes"][1]["children"] = json!([0]);
    cases.push((j, "node", "cycle"));
    for (j, place, what) in cases {
        let e = err_of(parse_json(&j, &path));
        assert!(
            e.contains(place) && e.contains(what),
            "want {place} / {what}: {e}"
        );
    }

    // Indices out of range, and a TRIANGLES count not a multiple of 3.
    let mut bin = Bin::default();
    let pos = bin.vec3(&TRI);
    let bad_idx = bin.indices(&[0, 1, 3]);
    let short_idx = bin.indices(&[0, 1, 2, 0]);
    for (idx, what) in [
        (bad_idx, "index 2 is 3, out of range"),
        (short_idx, "not a multiple of 3"),
    ] {
        let meshes = json!([{"primitives": [{"attributes": {"POSITION": pos}, "indices": idx}]}]);
        let j = bin.json(meshes, json!([{"mesh": 0}]), &[0], Some(&bin.data_uri()));
        let e = err_of(parse_json(&j, &path));
        assert!(
            e.contains(&format!("accessor {idx}")) && e.contains(what),
            "{e}"
        );
    }

    let e = err_of(parse(b"{\"asset\": 3", &path));
    assert!(e.contains("not a valid glTF 2.0 file"), "{e}");
    let e = err_of(parse(b"glTF\x02\x00\x00\x00\xff\xff\xff\xff", &path));
    assert!(e.contains("not a valid glTF 2.0 file"), "{e}");
}
