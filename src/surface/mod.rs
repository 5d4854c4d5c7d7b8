//! The weathered surface: the zero set of the `surface` level set as a
//! triangle mesh ([`extract()`]: marching tetrahedra, closed and manifold by
//! construction), with smooth normals and per-vertex attributes sampled from
//! the stone's fields ([`crate::volume::world::StoneFields`]): linear albedo as
//! the mesh colour, and one attribute per field (each mineral, salt, carbon,
//! moisture, decay, crust).

pub mod decimate;
pub mod extract;

pub use decimate::{decimate, Decimation};
pub use extract::{extract, Extracted};

use crate::mesh::{Mesh, Provenance};
use crate::volume::world::{FieldSample, StoneFields};
use crate::volume::{Grid, GridData};
use glam::{DVec3, Vec3};
use rayon::prelude::*;
use std::collections::BTreeMap;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SurfaceError {
    #[error("grid {0}: a surface needs a float grid")]
    NotFloat(String),
    #[error("grid {0}: its zero set is empty (no voxel on each side of the surface)")]
    Empty(String),
}

/// Area-weighted vertex normals (unit; +Y for a vertex of no area).
pub fn vertex_normals(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut acc = vec![DVec3::ZERO; positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let n = (b - a).cross(c - a);
        for &i in t {
            acc[i as usize] += n;
        }
    }
    acc.par_iter()
        .map(|n| {
            let l = n.length();
            if l > 0.0 && l.is_finite() {
                (*n / l).as_vec3()
            } else {
                Vec3::Y
            }
        })
        .collect()
}

/// The zero set of `grid` (a level set, or a fog volume with `iso` such as
/// 0.5 where values above it are inside: pass `inside_below = false`) as a
/// mesh with normals, in world metres with `provenance`.
pub fn surface_of(
    grid: &Grid,
    iso: f32,
    inside_below: bool,
    provenance: &Provenance,
) -> Result<Mesh, SurfaceError> {
    let GridData::Float(tree) = &grid.data else {
        return Err(SurfaceError::NotFloat(grid.name.clone()));
    };
    let ex = if inside_below {
        extract(tree, &grid.transform, iso)
    } else {
        let mut neg = tree.clone();
        negate(&mut neg);
        extract(&neg, &grid.transform, -iso)
    };
    if ex.triangles.is_empty() {
        return Err(SurfaceError::Empty(grid.name.clone()));
    }
    let normals = vertex_normals(&ex.positions, &ex.triangles);
    let mut mesh = Mesh::from_triangles(ex.positions, ex.triangles);
    mesh.normals = Some(normals);
    mesh.provenance = provenance.clone();
    mesh.source_polygons = mesh.triangles.len();
    Ok(mesh)
}

fn negate(tree: &mut crate::volume::Tree<f32>) {
    use crate::volume::RootEntry;
    tree.background = -tree.background;
    for e in tree.root.values_mut() {
        match e {
            RootEntry::Tile { value, .. } => *value = -*value,
            RootEntry::Child(u) => {
                u.tiles.iter_mut().for_each(|v| *v = -*v);
                for l in u.iter_children_mut() {
                    l.tiles.iter_mut().for_each(|v| *v = -*v);
                    for leaf in l.iter_children_mut() {
                        leaf.values.iter_mut().for_each(|v| *v = -*v);
                    }
                }
            }
        }
    }
}

/// Moves every vertex where nothing eroded (no cut in `fields`) onto the
/// closest point of the input surface (`input`, the BVH of the input mesh),
/// when that lies within `reach` (m). The tetrahedral cut puts vertices on
/// the linear interpolant of the signed distance, which cuts corners across
/// sharp edges; on the input itself the unweathered surface keeps the
/// input's detail at any voxel size. Topology is unchanged, so the mesh
/// stays closed and manifold; no two vertices end on one point. Returns the
/// number of vertices moved.
pub fn snap_unweathered<F: StoneFields>(
    mesh: &mut Mesh,
    input: &crate::mesh::Bvh,
    fields: &F,
    reach: f64,
) -> usize {
    let n = fields.fields().len();
    let moved: Vec<Option<DVec3>> = mesh
        .positions
        .par_iter()
        .map(|&p| {
            let mut s = FieldSample {
                cut: None,
                values: vec![0.0; n],
                albedo: [0.0; 3],
            };
            fields.sample(p, &mut s);
            if s.cut.is_some() {
                return None;
            }
            input.closest_within(p, reach).map(|hit| hit.point)
        })
        .collect();
    // Two vertices whose closest points coincide (near a corner of the
    // input) would make a triangle of no area: the first keeps its snap,
    // the others stay where the extraction put them.
    let mut taken = std::collections::HashSet::new();
    let mut count = 0;
    for (p, m) in mesh.positions.iter_mut().zip(moved) {
        if let Some(q) = m {
            if taken.insert(q.as_vec3().to_array().map(f32::to_bits)) {
                *p = q;
                count += 1;
            }
        }
    }
    mesh.normals = Some(vertex_normals(&mesh.positions, &mesh.triangles));
    count
}

/// Samples `fields` at every vertex of `mesh`: the albedo becomes its
/// colours, each field an attribute of the same name.
pub fn attach_fields<F: StoneFields>(mesh: &mut Mesh, fields: &F) {
    let infos = fields.fields();
    let samples: Vec<FieldSample> = mesh
        .positions
        .par_iter()
        .map(|&p| {
            let mut s = FieldSample {
                cut: None,
                values: vec![0.0; infos.len()],
                albedo: [0.0; 3],
            };
            fields.sample(p, &mut s);
            s
        })
        .collect();
    mesh.colors = Some(samples.iter().map(|s| Vec3::from(s.albedo)).collect());
    let mut attributes = BTreeMap::new();
    for (f, info) in infos.iter().enumerate() {
        attributes.insert(
            info.name.clone(),
            samples.iter().map(|s| s.values[f]).collect(),
        );
    }
    mesh.attributes = attributes;
}
