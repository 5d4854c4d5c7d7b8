//! Quad meshes in and out: an artist's cage read from any mesh file, and the
//! extruded cage written as OBJ groups or a text USD stage through
//! [`super::usda`] (one `Mesh` prim per part).

use super::usda::{Attribute, Prim, Stage, UsdWriteError, Value};
use super::{read_mesh, write_atomic, Location, ReadError};
use crate::mesh::UpAxis;
use crate::slab::cage::QuadMesh;
use std::fmt::Write as _;
use std::path::Path;

/// A named part of an output: vertices (meters) and quads.
pub struct Part<'a> {
    pub(crate) name: &'a str,
    pub(crate) mesh: &'a QuadMesh,
}

/// Points to mark in a written cage (USD only), such as the surface samples
/// no slab covers: each a position (meters) and the area it stands for
/// (square meters), drawn as a red disc of width √area.
pub struct Marks<'a> {
    pub(crate) name: &'a str,
    pub(crate) points: &'a [(glam::DVec3, f64)],
}

/// Reads an all-quad mesh. The readers split each quad into two consecutive
/// triangles sharing a diagonal; this pairs them again and refuses files
/// whose polygons are not all quads.
pub fn read_quads(path: &Path) -> Result<QuadMesh, ReadError> {
    let mesh = read_mesh(path)?;
    let t = &mesh.triangles;
    if t.len() != 2 * mesh.source_polygons {
        return Err(ReadError::malformed(
            path,
            Location::File,
            format!(
                "a cage must be all quads: {} polygons became {} triangles",
                mesh.source_polygons,
                t.len()
            ),
        ));
    }
    let mut quads = Vec::with_capacity(mesh.source_polygons);
    for (n, pair) in t.chunks_exact(2).enumerate() {
        let (a, b) = (pair[0], pair[1]);
        let only_a: Vec<u32> = a.iter().copied().filter(|v| !b.contains(v)).collect();
        let only_b: Vec<u32> = b.iter().copied().filter(|v| !a.contains(v)).collect();
        let (&[u0], &[u1]) = (only_a.as_slice(), only_b.as_slice()) else {
            return Err(ReadError::malformed(
                path,
                Location::Element(format!("polygon {n}")),
                "a cage must be all quads, and this polygon is not one",
            ));
        };
        let r = a.iter().position(|&v| v == u0).unwrap_or(0);
        quads.push([u0, a[(r + 1) % 3], u1, a[(r + 2) % 3]]);
    }
    Ok(QuadMesh {
        positions: mesh.positions,
        quads,
    })
}

/// The parts as OBJ text, one group (`g`) per part.
pub fn obj_text(parts: &[Part]) -> String {
    let mut s = String::from("# stoneweather slab cage\n");
    let mut base = 1usize;
    for part in parts {
        let _ = writeln!(s, "g {}", part.name);
        for p in &part.mesh.positions {
            let _ = writeln!(s, "v {:.9} {:.9} {:.9}", p.x, p.y, p.z);
        }
        for q in &part.mesh.quads {
            let _ = writeln!(
                s,
                "f {} {} {} {}",
                q[0] as usize + base,
                q[1] as usize + base,
                q[2] as usize + base,
                q[3] as usize + base
            );
        }
        base += part.mesh.positions.len();
    }
    s
}

/// The parts as a text USD layer: `/Cage` (an Xform, the default prim) with
/// one `Mesh` per part (quads, double-sided, no subdivision) and one
/// `Points` per set of marks (vertex `widths`, constant red
/// `displayColor`), in meters, Y up unless `z_up`. Part and mark names must
/// be USD identifiers.
pub fn usda_text(parts: &[Part], marks: &[Marks], z_up: bool) -> Result<String, UsdWriteError> {
    let f32s = |p: &glam::DVec3| p.as_vec3().to_array();
    let mut cage = Prim::def("Xform", "Cage");
    for part in parts {
        let m = part.mesh;
        cage = cage.child(
            Prim::def("Mesh", part.name)
                .attr(Attribute::new(
                    "faceVertexCounts",
                    Value::IntArray(vec![4; m.quads.len()]),
                ))
                .attr(Attribute::new(
                    "faceVertexIndices",
                    Value::IntArray(m.quads.iter().flatten().map(|&i| i as i32).collect()),
                ))
                .attr(Attribute::new(
                    "points",
                    Value::Point3fArray(m.positions.iter().map(f32s).collect()),
                ))
                .attr(Attribute::new("subdivisionScheme", Value::Token("none".into())).uniform())
                .attr(Attribute::new("doubleSided", Value::Bool(true)).uniform()),
        );
    }
    for mark in marks {
        cage = cage.child(
            Prim::def("Points", mark.name)
                .attr(Attribute::new(
                    "points",
                    Value::Point3fArray(mark.points.iter().map(|(p, _)| f32s(p)).collect()),
                ))
                .attr(
                    Attribute::new(
                        "widths",
                        Value::FloatArray(
                            mark.points
                                .iter()
                                .map(|(_, a)| a.max(0.0).sqrt() as f32)
                                .collect(),
                        ),
                    )
                    .interpolation("vertex"),
                )
                .attr(
                    Attribute::new(
                        "primvars:displayColor",
                        Value::Color3fArray(vec![[1.0, 0.0, 0.0]]),
                    )
                    .interpolation("constant"),
                ),
        );
    }
    let mut stage = Stage::new(if z_up { UpAxis::Z } else { UpAxis::Y }, 1.0);
    stage.default_prim = Some("Cage".into());
    stage.root_prims.push(cage);
    stage.to_usda()
}

/// Writes the parts to `path` (.obj or .usda by extension), atomically. The
/// marks go into a .usda only: OBJ has no point primitive that the tools
/// our users open it in (Blender, Houdini, trimesh) read.
pub fn write_cage(
    path: &Path,
    parts: &[Part],
    marks: &[Marks],
    z_up: bool,
) -> Result<(), CageWriteError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    let text = match ext.as_str() {
        "obj" => obj_text(parts),
        "usda" => usda_text(parts, marks, z_up).map_err(|source| CageWriteError::Usd {
            path: path.to_path_buf(),
            source,
        })?,
        _ => {
            return Err(CageWriteError::Extension {
                path: path.to_path_buf(),
                ext,
            })
        }
    };
    write_atomic(path, text.as_bytes()).map_err(|source| CageWriteError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[derive(Debug, thiserror::Error)]
pub enum CageWriteError {
    #[error("{}: cannot write a cage as {ext:?} (expected .obj or .usda)", path.display())]
    Extension {
        path: std::path::PathBuf,
        ext: String,
    },
    #[error("{}: {source}", path.display())]
    Usd {
        path: std::path::PathBuf,
        #[source]
        source: UsdWriteError,
    },
    #[error("{}: cannot write: {source}", path.display())]
    Io {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn square() -> QuadMesh {
        QuadMesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y],
            quads: vec![[0, 1, 2, 3]],
        }
    }

    #[test]
    fn obj_round_trips_quads() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("q.obj");
        let sq = square();
        write_cage(
            &p,
            &[
                Part {
                    name: "a",
                    mesh: &sq,
                },
                Part {
                    name: "b",
                    mesh: &sq,
                },
            ],
            &[],
            false,
        )
        .unwrap();
        let back = read_quads(&p).unwrap();
        assert_eq!(back.quads.len(), 2);
        // The same cyclic order (up to rotation) as written.
        for (n, q) in back.quads.iter().enumerate() {
            let want: Vec<u32> = (0..4).map(|i| i + 4 * n as u32).collect();
            let r = q.iter().position(|&v| v == want[0]).unwrap();
            let rot: Vec<u32> = (0..4).map(|i| q[(r + i) % 4]).collect();
            assert_eq!(rot, want);
        }
        assert!(write_cage(&dir.path().join("q.stl"), &[], &[], false).is_err());
        assert!(!dir.path().join("q.stl").exists());
    }

    #[test]
    fn usda_has_a_mesh_per_part_and_refuses_bad_names() {
        let sq = square();
        let marks = [(DVec3::new(0.5, 0.5, 0.0), 0.04)];
        let text = usda_text(
            &[Part {
                name: "outer",
                mesh: &sq,
            }],
            &[Marks {
                name: "uncovered",
                points: &marks,
            }],
            true,
        )
        .unwrap();
        assert!(text.contains("def Mesh \"outer\""), "{text}");
        assert!(text.contains("int[] faceVertexCounts = [4]"), "{text}");
        assert!(text.contains("float[] widths = [0.2]"), "{text}");
        assert!(text.contains("upAxis = \"Z\""), "{text}");
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.usda");
        let bad = [Part {
            name: "not valid",
            mesh: &sq,
        }];
        let e = write_cage(&p, &bad, &[], false).unwrap_err().to_string();
        assert!(e.contains("bad.usda") && e.contains("not valid"), "{e}");
        assert!(!p.exists());
    }

    #[test]
    fn triangles_are_refused_as_a_cage() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.obj");
        std::fs::write(&p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        let e = read_quads(&p).unwrap_err().to_string();
        assert!(e.contains("t.obj") && e.contains("all quads"), "{e}");
    }
}
