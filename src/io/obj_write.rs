//! Wavefront OBJ writer for the weathered surface mesh.
//!
//! What the file holds, in this order:
//! - a header of `#` comments: the generator, the source, its units and up
//!   axis, the counts, and what each line kind carries;
//! - one `v x y z` per vertex, every vertex in mesh order, in the source's
//!   units (position ÷ meters per unit) and frame, so the file lines up with
//!   the input; `v x y z r g b` where the mesh has colors, the colors
//!   sRGB-encoded in [0, 1] (the convention of MeshLab, ZBrush and Blender's
//!   importer, which treat OBJ vertex colors as display colors), not
//!   quantized;
//! - one `vn` per vertex where the mesh has normals, as stored;
//! - one `f a//a b//b c//c` per triangle (1-based, the normal index equal to
//!   the vertex index), or `f a b c` without normals, in mesh order and
//!   winding.
//!
//! OBJ has no per-vertex scalar channels: named attributes are listed in the
//! header as not stored (PLY and glTF carry them).
//!
//! Numbers are the shortest decimal that reads back to the same value
//! (`f64` positions, `f32` normals and colors), so nothing is lost; they are
//! formatted straight into one preallocated buffer, a few million vertices
//! in a second or two. The bytes depend only on the mesh.

use crate::io::{encode_and_write, MeshDataError, MeshWriteError};
use crate::mesh::Mesh;
use crate::quarry::optics::linear_to_srgb;
use std::path::Path;

/// Appends `v`'s shortest round-trip decimal form.
fn push_f64(out: &mut String, buf: &mut zmij::Buffer, v: f64) {
    out.push_str(buf.format_finite(v));
}

fn push_f32(out: &mut String, buf: &mut zmij::Buffer, v: f32) {
    out.push_str(buf.format_finite(v));
}

/// The OBJ text of `mesh` (see the module documentation). Refuses a mesh that
/// fails [`Mesh::validate`] and non-finite normals or colors.
pub fn encode(mesh: &Mesh) -> Result<Vec<u8>, MeshDataError> {
    mesh.validate()?;
    let n = mesh.positions.len();
    let mpu = mesh.provenance.meters_per_unit;
    if !(mpu.is_finite() && mpu > 0.0) {
        return Err(MeshDataError::MetersPerUnit(mpu));
    }
    if let Some(normals) = &mesh.normals {
        if let Some(i) = normals.iter().position(|v| !v.is_finite()) {
            return Err(MeshDataError::NonFinite {
                what: "normal".into(),
                index: i,
            });
        }
    }
    if let Some(colors) = &mesh.colors {
        if let Some(i) = colors.iter().position(|v| !v.is_finite()) {
            return Err(MeshDataError::NonFinite {
                what: "color".into(),
                index: i,
            });
        }
    }
    let mut scaled = Vec::with_capacity(n);
    for (i, p) in mesh.positions.iter().enumerate() {
        let q = *p / mpu;
        if !q.is_finite() {
            return Err(MeshDataError::NonFinite {
                what: "position (in source units)".into(),
                index: i,
            });
        }
        scaled.push(q);
    }

    let mut header = String::from("# written by stoneweather\n");
    header += &format!(
        "# source: {}, {} meters per unit, {} up\n",
        mesh.provenance.source.display(),
        mpu,
        mesh.provenance.up_axis.as_str()
    );
    header += &format!("# {n} vertices, {} triangles\n", mesh.triangles.len());
    if mesh.colors.is_some() {
        header += "# v x y z r g b: position in source units, color sRGB-encoded in [0, 1]\n";
    } else {
        header += "# v x y z: position in source units\n";
    }
    if mesh.normals.is_some() {
        header += "# vn: one normal per vertex; f a//a b//b c//c\n";
    } else {
        header += "# f a b c: 1-based vertex indices, counter-clockwise from outside\n";
    }
    if !mesh.attributes.is_empty() {
        let names: Vec<&str> = mesh.attributes.keys().map(String::as_str).collect();
        header += &format!(
            "# not stored (OBJ has no vertex scalars): {}\n",
            names.join(", ")
        );
    }

    // Generous per-line estimates so that the buffer rarely grows.
    let per_vertex = 3 * 25 + if mesh.colors.is_some() { 3 * 14 } else { 0 } + 6;
    let per_normal = if mesh.normals.is_some() {
        3 * 16 + 6
    } else {
        0
    };
    let per_face = 3 * 2 * 11 + 6;
    let mut out = String::with_capacity(
        header.len() + n * (per_vertex + per_normal) + mesh.triangles.len() * per_face,
    );
    out.push_str(&header);
    let mut fbuf = zmij::Buffer::new();
    let mut ibuf = itoa::Buffer::new();
    for (i, q) in scaled.iter().enumerate() {
        out.push('v');
        for c in q.to_array() {
            out.push(' ');
            push_f64(&mut out, &mut fbuf, c);
        }
        if let Some(colors) = &mesh.colors {
            for c in colors[i].to_array() {
                out.push(' ');
                push_f32(&mut out, &mut fbuf, linear_to_srgb(c as f64) as f32);
            }
        }
        out.push('\n');
    }
    if let Some(normals) = &mesh.normals {
        for v in normals {
            out.push_str("vn");
            for c in v.to_array() {
                out.push(' ');
                push_f32(&mut out, &mut fbuf, c);
            }
            out.push('\n');
        }
    }
    let with_normals = mesh.normals.is_some();
    for t in &mesh.triangles {
        out.push('f');
        for &i in t {
            let s = ibuf.format(u64::from(i) + 1);
            out.push(' ');
            out.push_str(s);
            if with_normals {
                out.push_str("//");
                out.push_str(s);
            }
        }
        out.push('\n');
    }
    Ok(out.into_bytes())
}

/// Writes [`encode`]'s bytes to `path` atomically.
pub fn write(path: &Path, mesh: &Mesh) -> Result<(), MeshWriteError> {
    encode_and_write(path, || encode(mesh))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::UpAxis;
    use glam::{DVec3, Vec3};

    fn quad() -> Mesh {
        let mut m = Mesh::from_triangles(
            vec![
                DVec3::new(0.0, 0.0, 0.0),
                DVec3::new(0.5, 0.0, 0.0),
                DVec3::new(0.5, 0.25, 0.0),
                DVec3::new(0.1, 0.2, 1e-7),
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        );
        m.normals = Some(vec![Vec3::Z; 4]);
        m.colors = Some(vec![
            Vec3::new(0.0, 0.5, 1.0),
            Vec3::ONE,
            Vec3::ZERO,
            Vec3::splat(0.2159),
        ]);
        m.attributes.insert("decay".into(), vec![0.0; 4]);
        m
    }

    #[test]
    fn layout_and_round_trip() {
        let m = quad();
        let bytes = encode(&m).unwrap();
        assert_eq!(bytes, encode(&m).unwrap(), "bytes are deterministic");
        let text = std::str::from_utf8(&bytes).unwrap();
        assert!(text.starts_with("# written by stoneweather\n"));
        assert!(text.contains("# not stored (OBJ has no vertex scalars): decay\n"));
        assert!(
            text.contains("\nv 0.5 0.0 0.0 1.0 1.0 1.0\n") || text.contains("\nv 0.5 0 0 1 1 1\n"),
            "{text}"
        );
        assert!(text.contains("\nf 1//1 3//3 4//4\n"), "{text}");
        assert_eq!(text.lines().filter(|l| l.starts_with("vn ")).count(), 4);
        let back = crate::io::obj::parse(&bytes, Path::new("t.obj")).unwrap();
        assert_eq!(back.positions, m.positions);
        assert_eq!(back.triangles, m.triangles);
        assert_eq!(back.normals, m.normals);
        let c = back.colors.unwrap();
        // sRGB-encoded: linear 0.5 → 0.7354, linear 0.2159 → 0.5020.
        assert!((c[0].y - 0.735_357).abs() < 1e-5, "{}", c[0].y);
        assert!((c[3].x - 128.0 / 255.0).abs() < 2e-3, "{}", c[3].x);
        assert_eq!(c[1], Vec3::ONE);
    }

    #[test]
    fn positions_in_source_units() {
        let mut m = quad();
        m.provenance.meters_per_unit = 0.01;
        m.provenance.up_axis = UpAxis::Z;
        m.normals = None;
        let text = String::from_utf8(encode(&m).unwrap()).unwrap();
        assert!(text.contains("0.01 meters per unit, Z up"), "{text}");
        assert!(text.contains("\nf 1 3 4\n"), "{text}");
        let back = crate::io::obj::parse(text.as_bytes(), Path::new("t.obj")).unwrap();
        for (a, b) in m.positions.iter().zip(&back.positions) {
            assert!((*a * 100.0 - *b).length() < 1e-12, "{a} {b}");
        }
    }

    #[test]
    fn bad_input_is_refused() {
        let mut m = quad();
        m.colors.as_mut().unwrap().pop();
        assert!(matches!(encode(&m), Err(MeshDataError::Invalid(_))));
        let mut m = quad();
        m.normals.as_mut().unwrap()[3] = Vec3::NAN;
        assert!(matches!(
            encode(&m),
            Err(MeshDataError::NonFinite { index: 3, .. })
        ));
    }
}
