//! PLY writer: binary little endian, float positions (in the source's units, so
//! the file lines up with the input), named float vertex properties and uchar
//! `red green blue`, faces as `list uchar int vertex_indices`. MeshLab and Blender
//! show the colors; the named properties are read by trimesh and plyfile.

use crate::mesh::Mesh;
use std::path::Path;

/// The PLY bytes of `mesh` with per-vertex `properties` (each one value per
/// vertex) and optional colors (RGB bytes per vertex).
pub fn encode(mesh: &Mesh, properties: &[(&str, &[f32])], colors: Option<&[[u8; 3]]>) -> Vec<u8> {
    let n = mesh.positions.len();
    let mut head =
        String::from("ply\nformat binary_little_endian 1.0\ncomment written by stoneweather\n");
    head += &format!("element vertex {n}\nproperty float x\nproperty float y\nproperty float z\n");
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
    out.reserve(n * (12 + 4 * properties.len() + 3) + 13 * mesh.triangles.len());
    for i in 0..n {
        for c in (mesh.positions[i] * scale).to_array() {
            out.extend((c as f32).to_le_bytes());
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

/// Writes [`encode`]'s bytes to `path` atomically.
pub fn write(
    path: &Path,
    mesh: &Mesh,
    properties: &[(&str, &[f32])],
    colors: Option<&[[u8; 3]]>,
) -> std::io::Result<()> {
    super::write_atomic(path, &encode(mesh, properties, colors))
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
}
