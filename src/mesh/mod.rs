//! The in-memory triangle mesh every stage of the pipeline starts from.
//!
//! Positions are in meters (the reader applies the file's meters-per-unit) and
//! stored as `f64`, so that assets placed far from the origin (1e6 m) keep
//! sub-millimeter precision. Topology is by vertex index, exactly as the file
//! stores it: vertices are never merged or dropped, so unreferenced vertices stay
//! and are counted.

mod assembly;
pub(crate) mod bvh;
pub mod closest;
pub(crate) mod exterior;
pub(crate) mod ray;
pub mod shapes;
mod topology;
mod triangulate;
pub(crate) mod winding;

pub(crate) use assembly::{Assembly, MeshPart};
pub use bvh::{Bvh, ClosestHit, TriangleSource};
pub use ray::RayHit;
pub use triangulate::{fan_triangles, newell_normal, strip_triangles, triangulate_polygon};
pub use winding::WindingNumber;

pub use topology::{edge_uses, sorted_sides, DisjointSets, Side, Topology, TopologyStats};

use glam::DVec3;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// A broken invariant of [`Mesh`], the first one [`Mesh::validate`] finds.
/// The largest coordinate a mesh may have, in its file's units: beyond it
/// the bounding box's diagonal, and every size derived from it, would lose
/// the precision the voxel grids need (and overflow near 1e154).
pub const MAX_COORDINATE: f64 = 1e12;

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InvalidMesh {
    #[error("the mesh has no triangles")]
    NoTriangles,
    #[error("vertex {vertex} has a non-finite position {}", crate::num::Nums3::from(*position))]
    NonFinite { vertex: usize, position: DVec3 },
    /// A coordinate so large that the extent, the diagonal and the voxel
    /// sizes derived from them would overflow or lose all precision.
    #[error("vertex {vertex} has a coordinate {coordinate:e}: coordinates too large (at most ±{MAX_COORDINATE:e} in magnitude)")]
    TooLarge { vertex: usize, coordinate: f64 },
    #[error("triangle {triangle} has index out of range {indices:?} (vertices: {vertices})")]
    IndexOutOfRange {
        triangle: usize,
        indices: [u32; 3],
        vertices: usize,
    },
    /// Normals or colours, not one per vertex.
    #[error("{len} {what} for {vertices} vertices")]
    Length {
        what: &'static str,
        len: usize,
        vertices: usize,
    },
    /// A named attribute, not one value per vertex.
    #[error("attribute {name} has {len} values for {vertices} vertices")]
    AttributeLength {
        name: String,
        len: usize,
        vertices: usize,
    },
}

/// The axis that points up in the source file's convention.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum UpAxis {
    #[serde(rename = "Y")]
    Y,
    #[serde(rename = "Z")]
    Z,
}

impl UpAxis {
    /// The unit vector of the axis, in the file's own frame.
    pub fn vector(self) -> DVec3 {
        match self {
            UpAxis::Y => DVec3::Y,
            UpAxis::Z => DVec3::Z,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            UpAxis::Y => "Y",
            UpAxis::Z => "Z",
        }
    }
}

/// The file formats the readers understand.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MeshFormat {
    Obj,
    Ply,
    Gltf,
    Glb,
    Usda,
    Usdc,
    Usdz,
    /// A mesh extracted from an OpenVDB level set or fog volume.
    Vdb,
}

impl MeshFormat {
    pub fn as_str(self) -> &'static str {
        match self {
            MeshFormat::Obj => "obj",
            MeshFormat::Ply => "ply",
            MeshFormat::Gltf => "gltf",
            MeshFormat::Glb => "glb",
            MeshFormat::Usda => "usda",
            MeshFormat::Usdc => "usdc",
            MeshFormat::Usdz => "usdz",
            MeshFormat::Vdb => "vdb",
        }
    }
}

/// Where a mesh came from and in which convention, so that outputs can be
/// written back in the same one.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Provenance {
    /// The file the mesh was read from (or a label such as `<embedded demo>`).
    pub source: PathBuf,
    pub format: MeshFormat,
    /// Up axis of the source. OBJ, PLY and glTF have no such metadata: glTF is
    /// Y-up by specification, OBJ and PLY are taken as Y-up by convention.
    pub up_axis: UpAxis,
    /// Meters per file unit, already applied to [`Mesh::positions`].
    pub meters_per_unit: f64,
}

/// Per vertex, the sum of the cross products (twice the area times the unit
/// normal) of the triangles around it, in triangle order. Triangles with an
/// index out of range are skipped.
pub fn area_weighted_sums(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<DVec3> {
    let n = positions.len();
    let mut acc = vec![DVec3::ZERO; n];
    for t in triangles {
        if t.iter().any(|&i| i as usize >= n) {
            continue;
        }
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let f = (b - a).cross(c - a);
        for &i in t {
            acc[i as usize] += f;
        }
    }
    acc
}

/// Area-weighted vertex normals of `triangles` over `positions`, unit
/// length: the normalized [`area_weighted_sums`]; `fallback` for a vertex
/// with no area around it (or that no triangle uses).
pub fn vertex_normals(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    fallback: glam::Vec3,
) -> Vec<glam::Vec3> {
    use rayon::prelude::*;
    area_weighted_sums(positions, triangles)
        .par_iter()
        .map(|v| {
            let l = v.length();
            if l > 0.0 && l.is_finite() {
                (*v / l).as_vec3()
            } else {
                fallback
            }
        })
        .collect()
}

/// A triangle mesh with optional per-vertex data.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// Vertex positions in meters, every vertex the file stores.
    pub positions: Vec<DVec3>,
    /// Triangles as indices into `positions`, counter-clockwise seen from outside
    /// where the file is consistently oriented.
    pub triangles: Vec<[u32; 3]>,
    /// Optional per-vertex normals (unit length where the file gives them so).
    pub normals: Option<Vec<glam::Vec3>>,
    /// Optional per-vertex colors, RGB in [0, 1] as stored (no color-space change).
    pub colors: Option<Vec<glam::Vec3>>,
    /// Named per-vertex scalar attributes (wetness, deposits, anything the file
    /// carries). Each has one value per entry of `positions`.
    pub attributes: BTreeMap<String, Vec<f32>>,
    /// Number of polygons in the source before triangulation.
    pub source_polygons: usize,
    pub provenance: Provenance,
}

impl Mesh {
    /// A mesh with only positions and triangles, made in memory (provenance
    /// `<memory>`, meters, Y up). For generated geometry and tests.
    pub fn from_triangles(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Self {
        Mesh {
            positions,
            triangles,
            normals: None,
            colors: None,
            attributes: BTreeMap::new(),
            source_polygons: 0,
            provenance: Provenance {
                source: PathBuf::from("<memory>"),
                format: MeshFormat::Obj,
                up_axis: UpAxis::Y,
                meters_per_unit: 1.0,
            },
        }
    }

    /// Axis-aligned bounds of the referenced vertices, `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let mut used = vec![false; self.positions.len()];
        for t in &self.triangles {
            for &i in t {
                used[i as usize] = true;
            }
        }
        let mut it = self
            .positions
            .iter()
            .zip(&used)
            .filter(|(_, &u)| u)
            .map(|(p, _)| *p);
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }

    /// Area-weighted vertex normals: each vertex gets the sum of the
    /// (unnormalized, so area-weighted) cross products of the triangles that
    /// use it, normalized. With counter-clockwise triangles they point
    /// outward. A vertex no triangle uses, or whose triangles are all
    /// degenerate, gets a zero vector, so callers can tell it apart; indices out
    /// of range are skipped (see [`Mesh::validate`]).
    pub fn area_weighted_normals(&self) -> Vec<glam::Vec3> {
        vertex_normals(&self.positions, &self.triangles, glam::Vec3::ZERO)
    }

    /// Total area of the triangles, square meters.
    pub fn surface_area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let p = t.map(|i| self.positions[i as usize]);
                0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length()
            })
            .sum()
    }

    /// Checks the invariants every reader guarantees: indices in range, finite
    /// positions, per-vertex arrays of the right length. Returns the first
    /// violation.
    pub fn validate(&self) -> Result<(), InvalidMesh> {
        let n = self.positions.len();
        if self.triangles.is_empty() {
            return Err(InvalidMesh::NoTriangles);
        }
        if let Some((vertex, p)) = self
            .positions
            .iter()
            .enumerate()
            .find(|(_, p)| !p.is_finite())
        {
            return Err(InvalidMesh::NonFinite {
                vertex,
                position: *p,
            });
        }
        if let Some((vertex, p)) = self
            .positions
            .iter()
            .enumerate()
            .find(|(_, p)| p.abs().max_element() > MAX_COORDINATE)
        {
            return Err(InvalidMesh::TooLarge {
                vertex,
                coordinate: p.abs().max_element(),
            });
        }
        if let Some((triangle, tri)) = self
            .triangles
            .iter()
            .enumerate()
            .find(|(_, t)| t.iter().any(|&i| i as usize >= n))
        {
            return Err(InvalidMesh::IndexOutOfRange {
                triangle,
                indices: *tri,
                vertices: n,
            });
        }
        let length = |what: &'static str, len: usize| {
            if len == n {
                Ok(())
            } else {
                Err(InvalidMesh::Length {
                    what,
                    len,
                    vertices: n,
                })
            }
        };
        if let Some(nrm) = &self.normals {
            length("normals", nrm.len())?;
        }
        if let Some(c) = &self.colors {
            length("colors", c.len())?;
        }
        if let Some((name, a)) = self.attributes.iter().find(|(_, a)| a.len() != n) {
            return Err(InvalidMesh::AttributeLength {
                name: name.clone(),
                len: a.len(),
                vertices: n,
            });
        }
        Ok(())
    }

    /// Topology figures: boundary and non-manifold edges, components, and more.
    pub fn topology(&self) -> TopologyStats {
        Topology::new(self).stats(self)
    }
}
