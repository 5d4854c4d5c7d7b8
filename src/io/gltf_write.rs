//! Binary glTF 2.0 (`.glb`) writer for the weathered surface mesh.
//!
//! The JSON is built with `gltf-json` (the `gltf` crate's re-export, whose
//! `extras` feature lets it write application-specific attribute semantics)
//! and the GLB container with `gltf::binary::Glb`. The file holds one scene
//! with one node, one mesh and one `TRIANGLES` primitive:
//!
//! - `POSITION`: `FLOAT VEC3` with `min`/`max` (required by the specification,
//!   computed from the written `f32` values so that they match exactly).
//! - `NORMAL`, where the mesh has normals: `FLOAT VEC3`, unit length (the
//!   validator rejects others). A normal that is zero or not finite is
//!   replaced by the vertex's area-weighted normal, and where that is zero
//!   too (an unreferenced vertex, degenerate triangles) by +Y; the rest are
//!   renormalized.
//! - `COLOR_0`, where the mesh has colors: `FLOAT VEC3`, linear RGB as glTF
//!   specifies (3.7.2.1), clamped to [0, 1]. No color-space conversion.
//! - one `FLOAT SCALAR` attribute per entry of [`Mesh::attributes`], named
//!   `_` + the name in upper case with every character outside `[A-Z0-9_]`
//!   turned into `_` ([`attribute_semantic`]): application-specific semantics
//!   must start with `_` and must not be `UNSIGNED_INT`. Two names that give
//!   the same semantic are refused. The crate's glTF reader gives `_DECAY`
//!   back as the attribute `DECAY`.
//! - indices as `UNSIGNED_SHORT` when the mesh has at most 65 535 vertices (so
//!   the restart value 65 535 never occurs), else `UNSIGNED_INT`.
//!
//! Every attribute has its own tightly packed buffer view (target
//! `ARRAY_BUFFER`), the indices one with target `ELEMENT_ARRAY_BUFFER`; every
//! view starts on a 4-byte boundary. The material is `pbrMetallicRoughness`
//! with a white `baseColorFactor` (so viewers show `COLOR_0`), metallic 0 and
//! roughness 0.8, single-sided: a rough dielectric.
//!
//! glTF is meters and +Y up (3.4). Positions are already meters; a Z-up
//! source is rotated a quarter turn about +X, `(x, y, z) → (x, z, −y)`
//! ([`to_y_up`]), positions and normals alike, so the asset stands upright in
//! viewers. A rotation keeps the triangles' winding, so they stay
//! counter-clockwise seen from outside. Positions are stored as `f32`, the
//! only float type glTF has.
//!
//! The bytes depend only on the mesh: attributes in name order, no time
//! stamps, `asset.generator` = `"stoneweather"`.

use crate::io::{encode_and_write, MeshDataError, MeshWriteError};
use crate::mesh::{Mesh, UpAxis};
use glam::{DVec3, Vec3};
use gltf::json;
use json::validation::{Checked::Valid, USize64};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::Path;

/// `asset.generator` of every file written here.
pub const GENERATOR: &str = "stoneweather";

/// The roughness of the material (a matte stone surface).
pub const ROUGHNESS: f32 = 0.8;

/// A point or direction of the source frame in glTF's +Y-up frame: unchanged
/// for a Y-up source, `(x, y, z) → (x, z, −y)` for a Z-up one (a right-handed
/// rotation of −90° about +X, which takes +Z to +Y).
pub fn to_y_up(v: DVec3, up: UpAxis) -> DVec3 {
    match up {
        UpAxis::Y => v,
        UpAxis::Z => DVec3::new(v.x, v.z, -v.y),
    }
}

/// The glTF attribute semantic of the attribute `name`: `_` followed by the
/// name in upper case, with every character outside `[A-Z0-9_]` replaced by
/// `_` (`iron oxide` → `_IRON_OXIDE`). An empty name is refused.
pub fn attribute_semantic(name: &str) -> Result<String, MeshDataError> {
    if name.is_empty() {
        return Err(MeshDataError::AttributeName {
            name: name.into(),
            message: "an empty name has no glTF semantic".into(),
        });
    }
    let mut s = String::with_capacity(name.len() + 1);
    s.push('_');
    s.extend(name.chars().map(|c| {
        let c = c.to_ascii_uppercase();
        if c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_' {
            c
        } else {
            '_'
        }
    }));
    Ok(s)
}

/// The semantics of every attribute of `mesh`, in name order, or the first
/// name that is empty or gives the same semantic as another.
fn semantics(mesh: &Mesh) -> Result<Vec<(String, &[f32])>, MeshDataError> {
    let mut seen: BTreeMap<String, &str> = BTreeMap::new();
    let mut out = Vec::with_capacity(mesh.attributes.len());
    for (name, values) in &mesh.attributes {
        let sem = attribute_semantic(name)?;
        if let Some(other) = seen.insert(sem.clone(), name) {
            return Err(MeshDataError::AttributeName {
                name: name.clone(),
                message: format!("gives the glTF semantic {sem}, as {other:?} does"),
            });
        }
        out.push((sem, values.as_slice()));
    }
    Ok(out)
}

/// The binary chunk being filled, and its buffer views.
struct Bin {
    data: Vec<u8>,
}

impl Bin {
    /// Appends `bytes` as a new buffer view with `target`, starting on a
    /// 4-byte boundary.
    fn view(
        &mut self,
        root: &mut json::Root,
        bytes: impl FnOnce(&mut Vec<u8>),
        target: json::buffer::Target,
    ) -> json::Index<json::buffer::View> {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        let start = self.data.len();
        bytes(&mut self.data);
        root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(self.data.len() - start),
            byte_offset: Some(USize64::from(start)),
            byte_stride: None,
            extensions: Default::default(),
            extras: Default::default(),
            name: None,
            target: Some(Valid(target)),
        })
    }
}

/// An accessor over the whole of `view`.
fn accessor(
    root: &mut json::Root,
    view: json::Index<json::buffer::View>,
    count: usize,
    component: json::accessor::ComponentType,
    type_: json::accessor::Type,
    bounds: Option<([f32; 3], [f32; 3])>,
) -> json::Index<json::Accessor> {
    root.push(json::Accessor {
        buffer_view: Some(view),
        byte_offset: None,
        count: USize64::from(count),
        component_type: Valid(json::accessor::GenericComponentType(component)),
        extensions: Default::default(),
        extras: Default::default(),
        type_: Valid(type_),
        min: bounds.map(|(lo, _)| json::Value::from(lo.to_vec())),
        max: bounds.map(|(_, hi)| json::Value::from(hi.to_vec())),
        name: None,
        normalized: false,
        sparse: None,
    })
}

fn push_vec3(out: &mut Vec<u8>, v: Vec3) {
    for c in v.to_array() {
        out.extend(c.to_le_bytes());
    }
}

/// The unit normals to write, in the source frame: the mesh's normals with
/// zero or non-finite ones replaced (see the module documentation).
fn fixed_normals(mesh: &Mesh, normals: &[Vec3]) -> Vec<Vec3> {
    let mut fallback: Option<Vec<Vec3>> = None;
    let up = mesh.provenance.up_axis.vector().as_vec3();
    normals
        .iter()
        .enumerate()
        .map(|(i, &n)| {
            let len = n.as_dvec3().length();
            if len.is_finite() && len > 1e-20 {
                (n.as_dvec3() / len).as_vec3()
            } else {
                let f = fallback.get_or_insert_with(|| mesh.area_weighted_normals())[i];
                if f == Vec3::ZERO {
                    up
                } else {
                    f
                }
            }
        })
        .collect()
}

/// The `.glb` bytes of `mesh` (see the module documentation for what they
/// hold). Refuses a mesh that fails [`Mesh::validate`], a position too large
/// for `f32`, a non-finite color or attribute value, attribute names that
/// collide, and a file over the 4 GiB that GLB can address.
pub fn encode(mesh: &Mesh) -> Result<Vec<u8>, MeshDataError> {
    mesh.validate()?;
    let n = mesh.positions.len();
    let attrs = semantics(mesh)?;
    if n >= u32::MAX as usize {
        return Err(MeshDataError::TooLarge(format!(
            "{n} vertices; glTF indices hold at most {}",
            u32::MAX - 1
        )));
    }
    let (positions, lo, hi) = checked_positions(mesh, &attrs)?;
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some(GENERATOR.into()),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut bin = Bin {
        data: Vec::with_capacity(
            n * (12
                + 12 * usize::from(mesh.normals.is_some())
                + 12 * usize::from(mesh.colors.is_some())
                + 4 * attrs.len())
                + 12 * mesh.triangles.len()
                + 16,
        ),
    };
    let attributes = vertex_attributes(&mut root, &mut bin, mesh, (&positions, lo, hi), &attrs);
    let indices = index_accessor(&mut root, &mut bin, mesh);
    while !bin.data.len().is_multiple_of(4) {
        bin.data.push(0);
    }
    root.push(json::Buffer {
        byte_length: USize64::from(bin.data.len()),
        extensions: Default::default(),
        extras: Default::default(),
        name: None,
        uri: None,
    });
    add_scene(&mut root, mesh, attributes, indices);
    to_glb(&root, bin)
}

/// The positions of `mesh` turned to Y up as `f32`, with their bounds;
/// refuses a position too large for `f32` and a non-finite colour or
/// attribute value (`attrs`: the attributes by glTF semantic).
fn checked_positions(
    mesh: &Mesh,
    attrs: &[(String, &[f32])],
) -> Result<(Vec<Vec3>, Vec3, Vec3), MeshDataError> {
    let n = mesh.positions.len();
    let up = mesh.provenance.up_axis;
    let mut positions = Vec::with_capacity(n);
    for (i, p) in mesh.positions.iter().enumerate() {
        let q = to_y_up(*p, up).as_vec3();
        if !q.is_finite() {
            return Err(MeshDataError::NonFinite {
                what: "position (as f32)".into(),
                index: i,
            });
        }
        positions.push(q);
    }
    let (lo, hi) = positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    if let Some(colors) = &mesh.colors {
        if let Some(i) = colors.iter().position(|c| !c.is_finite()) {
            return Err(MeshDataError::NonFinite {
                what: "color".into(),
                index: i,
            });
        }
    }
    for (sem, values) in attrs {
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(MeshDataError::NonFinite {
                what: format!("attribute {sem} value"),
                index: i,
            });
        }
    }

    Ok((positions, lo, hi))
}

/// Writes the vertex arrays (positions with their bounds `lo`, `hi`;
/// normals, colours and `attrs` where the mesh has them) into `bin` and
/// their accessors into `root`; returns the primitive's attributes.
fn vertex_attributes(
    root: &mut json::Root,
    bin: &mut Bin,
    mesh: &Mesh,
    (positions, lo, hi): (&[Vec3], Vec3, Vec3),
    attrs: &[(String, &[f32])],
) -> BTreeMap<json::validation::Checked<json::mesh::Semantic>, json::Index<json::Accessor>> {
    use json::accessor::{ComponentType, Type};
    use json::buffer::Target;
    let n = mesh.positions.len();
    let up = mesh.provenance.up_axis;
    let mut attributes = BTreeMap::new();

    let view = bin.view(
        root,
        |out| positions.iter().for_each(|&p| push_vec3(out, p)),
        Target::ArrayBuffer,
    );
    let acc = accessor(
        root,
        view,
        n,
        ComponentType::F32,
        Type::Vec3,
        Some((lo.to_array(), hi.to_array())),
    );
    attributes.insert(Valid(json::mesh::Semantic::Positions), acc);

    if let Some(normals) = &mesh.normals {
        let fixed = fixed_normals(mesh, normals);
        let view = bin.view(
            root,
            |out| {
                for &v in &fixed {
                    let r = to_y_up(v.as_dvec3(), up).as_vec3();
                    push_vec3(out, r);
                }
            },
            Target::ArrayBuffer,
        );
        let acc = accessor(root, view, n, ComponentType::F32, Type::Vec3, None);
        attributes.insert(Valid(json::mesh::Semantic::Normals), acc);
    }

    if let Some(colors) = &mesh.colors {
        let view = bin.view(
            root,
            |out| {
                for c in colors {
                    push_vec3(out, c.clamp(Vec3::ZERO, Vec3::ONE));
                }
            },
            Target::ArrayBuffer,
        );
        let acc = accessor(root, view, n, ComponentType::F32, Type::Vec3, None);
        attributes.insert(Valid(json::mesh::Semantic::Colors(0)), acc);
    }

    for (sem, values) in attrs {
        let view = bin.view(
            root,
            |out| values.iter().for_each(|v| out.extend(v.to_le_bytes())),
            Target::ArrayBuffer,
        );
        let acc = accessor(root, view, n, ComponentType::F32, Type::Scalar, None);
        // The semantic without its leading `_`, which `Extras` adds back.
        let name = sem[1..].to_string();
        attributes.insert(Valid(json::mesh::Semantic::Extras(name)), acc);
    }

    attributes
}

/// Writes the triangles' indices (16-bit where every index fits) into
/// `bin` and returns their accessor.
fn index_accessor(
    root: &mut json::Root,
    bin: &mut Bin,
    mesh: &Mesh,
) -> json::Index<json::Accessor> {
    use json::accessor::{ComponentType, Type};
    use json::buffer::Target;
    let n = mesh.positions.len();
    let short = n <= u16::MAX as usize;
    let view = bin.view(
        root,
        |out| {
            for t in &mesh.triangles {
                for &i in t {
                    if short {
                        out.extend((i as u16).to_le_bytes());
                    } else {
                        out.extend(i.to_le_bytes());
                    }
                }
            }
        },
        Target::ElementArrayBuffer,
    );
    let component = if short {
        ComponentType::U16
    } else {
        ComponentType::U32
    };
    accessor(
        root,
        view,
        3 * mesh.triangles.len(),
        component,
        Type::Scalar,
        None,
    )
}

/// Adds the material, the mesh of one primitive, its node and the scene.
fn add_scene(
    root: &mut json::Root,
    mesh: &Mesh,
    attributes: BTreeMap<
        json::validation::Checked<json::mesh::Semantic>,
        json::Index<json::Accessor>,
    >,
    indices: json::Index<json::Accessor>,
) {
    let material = root.push(json::Material {
        name: Some("weathered_stone".into()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor([1.0; 4]),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(ROUGHNESS),
            ..Default::default()
        },
        ..Default::default()
    });
    let name = mesh
        .provenance
        .source
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.starts_with('<'));
    let gmesh = root.push(json::Mesh {
        extensions: Default::default(),
        extras: Default::default(),
        name: name.clone(),
        primitives: vec![json::mesh::Primitive {
            attributes,
            extensions: Default::default(),
            extras: Default::default(),
            indices: Some(indices),
            material: Some(material),
            mode: Valid(json::mesh::Mode::Triangles),
            targets: None,
        }],
        weights: None,
    });
    let node = root.push(json::Node {
        mesh: Some(gmesh),
        name,
        ..Default::default()
    });
    let scene = root.push(json::Scene {
        extensions: Default::default(),
        extras: Default::default(),
        name: None,
        nodes: vec![node],
    });
    root.scene = Some(scene);
}

/// The GLB container of `root` and `bin`; refuses one over 4 GiB.
fn to_glb(root: &json::Root, bin: Bin) -> Result<Vec<u8>, MeshDataError> {
    let text = json::serialize::to_string(root)
        .map_err(|e| MeshDataError::Encoding(format!("cannot serialize the glTF JSON: {e}")))?;
    // 12-byte header, two 8-byte chunk headers, both chunks padded to 4.
    let total = 28 + text.len().next_multiple_of(4) + bin.data.len();
    if total > u32::MAX as usize {
        return Err(MeshDataError::TooLarge(format!(
            "the GLB would take {total} bytes; the format holds at most {}",
            u32::MAX
        )));
    }
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            length: total as u32,
        },
        json: Cow::Owned(text.into_bytes()),
        bin: Some(Cow::Owned(bin.data)),
    };
    glb.to_vec()
        .map_err(|e| MeshDataError::Encoding(format!("cannot assemble the GLB: {e}")))
}

/// Writes [`encode`]'s bytes to `path` atomically.
pub fn write(path: &Path, mesh: &Mesh) -> Result<(), MeshWriteError> {
    encode_and_write(path, || encode(mesh))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::gltf as reader;

    /// A tetrahedron with normals, colors and two attributes.
    fn tetra() -> Mesh {
        let mut m = Mesh::from_triangles(
            vec![
                DVec3::new(0.0, 0.0, 0.0),
                DVec3::new(1.0, 0.0, 0.0),
                DVec3::new(0.0, 1.0, 0.0),
                DVec3::new(0.0, 0.0, 1.0),
            ],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        );
        m.normals = Some(m.area_weighted_normals());
        m.colors = Some(vec![Vec3::new(0.5, 0.25, 0.125); 4]);
        m.attributes
            .insert("decay".into(), vec![0.0, 0.25, 0.5, 1.0]);
        m.attributes
            .insert("iron-oxide".into(), vec![1.0, 2.0, 3.0, 4.0]);
        m
    }

    fn json_of(glb: &[u8]) -> serde_json::Value {
        let g = gltf::binary::Glb::from_slice(glb).unwrap();
        serde_json::from_slice(&g.json).unwrap()
    }

    #[test]
    fn names_are_sanitized() {
        assert_eq!(attribute_semantic("decay").unwrap(), "_DECAY");
        assert_eq!(attribute_semantic("iron oxide").unwrap(), "_IRON_OXIDE");
        assert_eq!(attribute_semantic("crust.µm-2").unwrap(), "_CRUST__M_2");
        assert!(attribute_semantic("").is_err());
    }

    #[test]
    fn colliding_names_are_refused() {
        let mut m = tetra();
        m.attributes.insert("iron_oxide".into(), vec![0.0; 4]);
        let err = encode(&m).unwrap_err();
        assert!(
            matches!(&err, MeshDataError::AttributeName { message, .. } if message.contains("_IRON_OXIDE")),
            "{err}"
        );
    }

    #[test]
    fn wrong_length_attribute_is_refused() {
        let mut m = tetra();
        m.attributes.insert("short".into(), vec![0.0; 3]);
        let err = encode(&m).unwrap_err();
        assert!(matches!(
            err,
            MeshDataError::Invalid(crate::mesh::InvalidMesh::AttributeLength { ref name, .. }) if name == "short"
        ));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.glb");
        let err = write(&path, &m).unwrap_err();
        assert!(err.to_string().contains("t.glb"), "{err}");
        assert!(!path.exists());
    }

    #[test]
    fn non_finite_attribute_is_refused() {
        let mut m = tetra();
        m.attributes.get_mut("decay").unwrap()[2] = f32::NAN;
        assert!(matches!(
            encode(&m),
            Err(MeshDataError::NonFinite { index: 2, .. })
        ));
    }

    #[test]
    fn round_trip_and_layout() {
        let m = tetra();
        let bytes = encode(&m).unwrap();
        assert_eq!(bytes, encode(&m).unwrap(), "bytes are deterministic");
        let j = json_of(&bytes);
        assert_eq!(j["asset"]["generator"], "stoneweather");
        let attrs = &j["meshes"][0]["primitives"][0]["attributes"];
        for k in ["POSITION", "NORMAL", "COLOR_0", "_DECAY", "_IRON_OXIDE"] {
            assert!(attrs.get(k).is_some(), "{k} missing in {attrs}");
        }
        for v in j["bufferViews"].as_array().unwrap() {
            assert_eq!(v["byteOffset"].as_u64().unwrap() % 4, 0);
        }
        let idx = j["meshes"][0]["primitives"][0]["indices"].as_u64().unwrap() as usize;
        assert_eq!(j["accessors"][idx]["componentType"], 5123); // UNSIGNED_SHORT
        let back = reader::parse(&bytes, Path::new("t.glb")).unwrap();
        assert_eq!(back.positions, m.positions);
        assert_eq!(back.triangles, m.triangles);
        assert_eq!(back.attributes["DECAY"], m.attributes["decay"]);
        assert_eq!(back.attributes["IRON_OXIDE"], m.attributes["iron-oxide"]);
        assert_eq!(back.colors, m.colors);
    }

    #[test]
    fn z_up_is_rotated_to_y_up() {
        assert_eq!(
            to_y_up(DVec3::new(1.0, 2.0, 3.0), UpAxis::Z),
            DVec3::new(1.0, 3.0, -2.0)
        );
        assert_eq!(to_y_up(DVec3::Z, UpAxis::Z), DVec3::Y);
        let mut m = tetra();
        m.provenance.up_axis = UpAxis::Z;
        let back = reader::parse(&encode(&m).unwrap(), Path::new("t.glb")).unwrap();
        for (a, b) in m.positions.iter().zip(&back.positions) {
            assert_eq!(to_y_up(*a, UpAxis::Z), *b);
        }
        let (na, nb) = (m.normals.unwrap(), back.normals.unwrap());
        for (a, b) in na.iter().zip(&nb) {
            let r = to_y_up(a.as_dvec3(), UpAxis::Z).as_vec3();
            assert!((r - *b).length() < 1e-6, "{r} {b}");
        }
        // The rotation keeps the outward orientation: the signed volume stays positive.
        let vol: f64 = back
            .triangles
            .iter()
            .map(|t| {
                let p = t.map(|i| back.positions[i as usize]);
                p[0].dot(p[1].cross(p[2]))
            })
            .sum();
        assert!(vol > 0.0);
    }

    #[test]
    fn zero_normals_are_fixed() {
        let mut m = tetra();
        let mut n = m.normals.clone().unwrap();
        n[1] = Vec3::ZERO;
        n[2] = Vec3::new(0.0, 3.0, 0.0);
        m.normals = Some(n);
        let back = reader::parse(&encode(&m).unwrap(), Path::new("t.glb")).unwrap();
        let nb = back.normals.unwrap();
        assert!(nb.iter().all(|v| (v.length() - 1.0).abs() < 1e-6), "{nb:?}");
        assert_eq!(nb[2], Vec3::Y);
        let expect = m.area_weighted_normals()[1];
        assert!((nb[1] - expect).length() < 1e-6);
    }

    #[test]
    fn large_meshes_use_u32_indices() {
        let n = 70_000u32;
        let positions = (0..n)
            .map(|i| DVec3::new(i as f64, (i % 7) as f64, 0.0))
            .collect();
        let triangles = (0..n - 2).step_by(3).map(|i| [i, i + 1, i + 2]).collect();
        let m = Mesh::from_triangles(positions, triangles);
        let bytes = encode(&m).unwrap();
        let j = json_of(&bytes);
        let idx = j["meshes"][0]["primitives"][0]["indices"].as_u64().unwrap() as usize;
        assert_eq!(j["accessors"][idx]["componentType"], 5125); // UNSIGNED_INT
        let back = reader::parse(&bytes, Path::new("t.glb")).unwrap();
        assert_eq!(back.triangles, m.triangles);
    }
}
