//! PLY writer: binary little endian, float positions (in the source's units and
//! frame, so the file lines up with the input), optional float normals
//! `nx ny nz`, named float vertex properties and uchar `red green blue`, faces
//! as `list uchar int vertex_indices`, in mesh order and winding. MeshLab and
//! Blender show the colors; the named properties are read by trimesh and
//! plyfile (and by the crate's PLY reader, as attributes).
//!
//! The vertex record is `x y z [nx ny nz] [properties...] [red green blue]`.
//! [`encode`] and [`write()`] take colors already as bytes and write no normals;
//! [`encode_surface`] writes everything a weathered surface mesh holds, its
//! linear colors converted to 8-bit sRGB, the encoding PLY viewers assume.

use crate::io::{encode_and_write, MeshDataError, MeshWriteError};
use crate::mesh::Mesh;
use crate::quarry::optics::linear_to_srgb8;
use glam::Vec3;
use std::path::Path;

/// Vertex property names the PLY reader gives a meaning of its own, which a
/// named property must not take.
const RESERVED: [&str; 12] = [
    "x", "y", "z", "nx", "ny", "nz", "red", "green", "blue", "r", "g", "b",
];

/// The PLY bytes of `mesh` with per-vertex `properties` (each one value per
/// vertex) and optional colors (RGB bytes per vertex). The lengths are the
/// caller's to ensure: a short array panics. [`encode_with`] checks them.
pub fn encode(mesh: &Mesh, properties: &[(&str, &[f32])], colors: Option<&[[u8; 3]]>) -> Vec<u8> {
    encode_unchecked(mesh, None, properties, colors)
}

/// [`encode`] with optional per-vertex `normals` (written as float
/// `nx ny nz` after the position), every array checked: the mesh must pass
/// [`Mesh::validate`], every array must have one entry per vertex, and every
/// property name must be a PLY word (printable ASCII, no spaces), unique and
/// none of the names read as positions, normals or colors.
pub fn encode_with(
    mesh: &Mesh,
    normals: Option<&[Vec3]>,
    properties: &[(&str, &[f32])],
    colors: Option<&[[u8; 3]]>,
) -> Result<Vec<u8>, MeshDataError> {
    mesh.validate()?;
    let n = mesh.positions.len();
    let length = |what: &str, len: usize| {
        if len == n {
            Ok(())
        } else {
            Err(MeshDataError::Length {
                what: what.to_string(),
                len,
                vertices: n,
            })
        }
    };
    if let Some(v) = normals {
        length("normals", v.len())?;
    }
    if let Some(c) = colors {
        length("colors", c.len())?;
    }
    for (k, (name, values)) in properties.iter().enumerate() {
        length(&format!("property {name}"), values.len())?;
        let bad = |message: &str| MeshDataError::AttributeName {
            name: name.to_string(),
            message: message.into(),
        };
        if name.is_empty() || !name.bytes().all(|b| b.is_ascii_graphic()) {
            return Err(bad("a PLY property name is printable ASCII without spaces"));
        }
        if RESERVED.contains(name) {
            return Err(bad(
                "PLY readers take this name for a position, normal or color",
            ));
        }
        if properties[..k].iter().any(|(other, _)| other == name) {
            return Err(bad("the name is given twice"));
        }
    }
    Ok(encode_unchecked(mesh, normals, properties, colors))
}

/// Every attribute of `name` in a form PLY can carry: characters that are not
/// printable ASCII become `_`.
fn ply_name(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_ascii_graphic() { c } else { '_' })
        .collect()
}

/// The PLY bytes of a weathered surface mesh: the mesh's normals when it has
/// them, every entry of [`Mesh::attributes`] as a float property of the same
/// name (in name order; characters other than printable ASCII become `_`),
/// and the colors as uchar `red green blue`, converted from the mesh's linear
/// RGB to 8-bit sRGB ([`linear_to_srgb8`]), which is what PLY viewers
/// (MeshLab, Blender, CloudCompare) show as-is. Checked as [`encode_with`].
pub fn encode_surface(mesh: &Mesh) -> Result<Vec<u8>, MeshDataError> {
    let names: Vec<String> = mesh.attributes.keys().map(|k| ply_name(k)).collect();
    let properties: Vec<(&str, &[f32])> = names
        .iter()
        .zip(mesh.attributes.values())
        .map(|(n, v)| (n.as_str(), v.as_slice()))
        .collect();
    let colors: Option<Vec<[u8; 3]>> = mesh.colors.as_ref().map(|c| {
        c.iter()
            .map(|v| v.to_array().map(|x| linear_to_srgb8(f64::from(x))))
            .collect()
    });
    encode_with(
        mesh,
        mesh.normals.as_deref(),
        &properties,
        colors.as_deref(),
    )
}

/// Writes [`encode_surface`]'s bytes to `path` atomically.
pub fn write_surface(path: &Path, mesh: &Mesh) -> Result<(), MeshWriteError> {
    encode_and_write(path, || encode_surface(mesh))
}

fn encode_unchecked(
    mesh: &Mesh,
    normals: Option<&[Vec3]>,
    properties: &[(&str, &[f32])],
    colors: Option<&[[u8; 3]]>,
) -> Vec<u8> {
    let n = mesh.positions.len();
    let mut head =
        String::from("ply\nformat binary_little_endian 1.0\ncomment written by stoneweather\n");
    head += &format!("element vertex {n}\nproperty float x\nproperty float y\nproperty float z\n");
    if normals.is_some() {
        head += "property float nx\nproperty float ny\nproperty float nz\n";
    }
    for (name, _) in properties {
        head += &format!("property float {name}\n");
    }
    if colors.is_some() {
        head += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    }
    head += &format!(
        "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.triangles.len()
    );
    let scale = 1.0 / mesh.provenance.meters_per_unit;
    let mut out = head.into_bytes();
    out.reserve(
        n * (12 + 12 * usize::from(normals.is_some()) + 4 * properties.len() + 3)
            + 13 * mesh.triangles.len(),
    );
    for i in 0..n {
        for c in (mesh.positions[i] * scale).to_array() {
            out.extend((c as f32).to_le_bytes());
        }
        if let Some(v) = normals {
            for c in v[i].to_array() {
                out.extend(c.to_le_bytes());
            }
        }
        for (_, values) in properties {
            out.extend(values[i].to_le_bytes());
        }
        if let Some(c) = colors {
            out.extend(c[i]);
        }
    }
    for t in &mesh.triangles {
        out.push(3);
        for &i in t {
            out.extend((i as i32).to_le_bytes());
        }
    }
    out
}

/// Writes [`encode`]'s bytes to `path` atomically, after the checks of
/// [`encode_with`]: arrays of the wrong length or bad names give an
/// `InvalidInput` error and no file.
pub fn write(
    path: &Path,
    mesh: &Mesh,
    properties: &[(&str, &[f32])],
    colors: Option<&[[u8; 3]]>,
) -> std::io::Result<()> {
    let bytes = encode_with(mesh, None, properties, colors)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))?;
    super::write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Our own PLY reader reads back what we write.
    #[test]
    fn round_trip_through_our_reader() {
        let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n";
        let m = crate::io::obj::parse(obj, Path::new("t.obj")).unwrap();
        let w = [0.0f32, 0.25, 0.5, 1.0];
        let bytes = encode(&m, &[("wetness", &w)], Some(&[[1, 2, 3]; 4]));
        let back = crate::io::ply::parse(&bytes, Path::new("t.ply")).unwrap();
        assert_eq!(back.positions, m.positions);
        assert_eq!(back.triangles, m.triangles);
        assert_eq!(back.attributes["wetness"], w.to_vec());
        assert!(back.colors.is_some());
    }

    fn tetra() -> Mesh {
        let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
        let mut m = crate::io::obj::parse(obj, Path::new("t.obj")).unwrap();
        m.provenance.meters_per_unit = 0.5;
        m
    }

    #[test]
    fn records_have_the_layout_the_header_declares() {
        let m = tetra();
        let w = [0.0f32, 0.25, 0.5, 1.0];
        let c = [[1u8, 2, 3], [4, 5, 6], [7, 8, 9], [250, 251, 252]];
        for (props, colors) in [
            (vec![], None),
            (vec![("wetness", &w[..])], Some(&c[..])),
            (vec![("p", &w[..]), ("q", &w[..])], None),
        ] {
            let bytes = encode(&m, &props, colors);
            assert_eq!(encode_with(&m, None, &props, colors).unwrap(), bytes);
            let end = b"end_header\n";
            let body = bytes.windows(end.len()).position(|x| x == end).unwrap() + end.len();
            let vertex = 12 + 4 * props.len() + if colors.is_some() { 3 } else { 0 };
            assert_eq!(bytes.len() - body, 4 * vertex + m.triangles.len() * 13);
            // The second vertex's x, in file units (the mesh has 0.5 m a unit).
            let at = body + vertex;
            let x = f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
            assert_eq!(x, (m.positions[1].x * 2.0) as f32);
            let back = crate::io::ply::parse(&bytes, Path::new("t.ply")).unwrap();
            for (name, values) in &props {
                assert_eq!(back.attributes[*name], values.to_vec());
            }
            assert_eq!(back.triangles, m.triangles);
        }
    }

    #[test]
    fn surface_round_trip() {
        let mut m = tetra();
        m.normals = Some(m.area_weighted_normals());
        m.colors = Some(vec![glam::Vec3::new(0.2159, 1.0, 0.0); 4]);
        m.attributes
            .insert("decay".into(), vec![0.0, 0.25, 0.5, 1.0]);
        m.attributes
            .insert("iron oxide".into(), vec![4.0, 3.0, 2.0, 1.0]);
        let bytes = encode_surface(&m).unwrap();
        assert_eq!(bytes, encode_surface(&m).unwrap());
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.contains("property float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty float decay\nproperty float iron_oxide\nproperty uchar red"), "{text}");
        let back = crate::io::ply::parse(&bytes, Path::new("t.ply")).unwrap();
        for (a, b) in m.positions.iter().zip(&back.positions) {
            assert_eq!(*a * 2.0, *b);
        }
        assert_eq!(back.normals, m.normals);
        assert_eq!(back.attributes["decay"], m.attributes["decay"]);
        assert_eq!(back.attributes["iron_oxide"], m.attributes["iron oxide"]);
        // Linear 0.2159 is sRGB 128.
        let c = back.colors.unwrap();
        let want = glam::Vec3::new(128.0 / 255.0, 1.0, 0.0);
        assert!((c[0] - want).abs().max_element() < 1e-6, "{}", c[0]);
    }

    #[test]
    fn bad_arrays_and_names_are_refused() {
        let m = tetra();
        let short = [0.0f32; 3];
        let ok = [0.0f32; 4];
        let err = encode_with(&m, None, &[("wet", &short)], None).unwrap_err();
        assert!(
            err.to_string()
                .contains("property wet has 3 values for 4 vertices"),
            "{err}"
        );
        assert!(encode_with(&m, Some(&[glam::Vec3::Z; 2]), &[], None).is_err());
        assert!(encode_with(&m, None, &[], Some(&[[0u8; 3]; 5])).is_err());
        for name in ["", "a b", "nx", "red"] {
            assert!(
                matches!(
                    encode_with(&m, None, &[(name, &ok)], None),
                    Err(MeshDataError::AttributeName { .. })
                ),
                "{name:?}"
            );
        }
        assert!(encode_with(&m, None, &[("w", &ok), ("w", &ok)], None).is_err());
        let mut m2 = tetra();
        m2.attributes.insert("decay".into(), vec![0.0; 2]);
        assert!(matches!(
            encode_surface(&m2),
            Err(MeshDataError::Invalid(_))
        ));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.ply");
        let err = write(&path, &m, &[("wet", &short)], None).unwrap_err();
        assert_eq!(err.kind(), std::io::ErrorKind::InvalidInput);
        let err = write_surface(&path, &m2).unwrap_err();
        assert!(err.to_string().contains("t.ply"), "{err}");
        assert!(!path.exists());
    }
}
