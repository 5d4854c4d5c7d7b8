//! The weathered surface: the zero set of the `surface` level set as a
//! triangle mesh ([`extract()`]: marching tetrahedra, closed and manifold by
//! construction), with smooth normals and per-vertex attributes sampled from
//! the stone's fields (`crate::volume::world::StoneFields`): linear albedo as
//! the mesh colour, and one attribute per field (each mineral, salt, carbon,
//! moisture, decay, crust).

pub mod decimate;
pub(crate) mod extract;

pub use decimate::{decimate, Decimation};
pub use extract::{extract, Extracted};

use crate::mesh::{Mesh, Provenance};
use crate::volume::world::{FieldInfo, FieldSample, StoneFields};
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

/// Area-weighted unit vertex normals, +Y for a vertex of no area.
pub fn vertex_normals(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    crate::mesh::vertex_normals(positions, triangles, Vec3::Y)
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

/// `fields` at `p`.
fn sample_at<F: StoneFields>(fields: &F, n: usize, p: DVec3) -> FieldSample {
    let mut s = FieldSample {
        cut: None,
        values: vec![0.0; n],
        albedo: [0.0; 3],
    };
    fields.sample(p, &mut s);
    s
}

/// Moves every vertex where nothing eroded (no cut in `fields`) onto the
/// closest point of the input surface (`input`, the BVH of the input mesh),
/// when that lies within `reach` (m). The tetrahedral cut puts vertices on
/// the linear interpolant of the signed distance, which cuts corners across
/// sharp edges; on the input itself the unweathered surface keeps the
/// input's detail at any voxel size. Topology is unchanged, so the mesh
/// stays closed and manifold; no two vertices end on one point. Returns the
/// fields sampled at every vertex where it ends (for [`attach_samples`]):
/// the vertices that stay keep the sample that decided it, only those that
/// moved are sampled again.
pub fn snap_unweathered<F: StoneFields>(
    mesh: &mut Mesh,
    input: &crate::mesh::Bvh,
    fields: &F,
    reach: f64,
) -> Vec<FieldSample> {
    let n = fields.fields().len();
    let (mut samples, moved): (Vec<FieldSample>, Vec<Option<DVec3>>) = mesh
        .positions
        .par_iter()
        .map(|&p| {
            let s = sample_at(fields, n, p);
            let q = match s.cut {
                Some(_) => None,
                None => input.closest_within(p, reach).map(|hit| hit.point),
            };
            (s, q)
        })
        .unzip();
    // Two vertices whose closest points coincide (near a corner of the
    // input) would make a triangle of no area: the first keeps its snap,
    // the others stay where the extraction put them.
    let mut taken = std::collections::HashSet::new();
    let mut again = Vec::new();
    for (i, (p, m)) in mesh.positions.iter_mut().zip(moved).enumerate() {
        if let Some(q) = m {
            if taken.insert(q.as_vec3().to_array().map(f32::to_bits)) {
                *p = q;
                again.push(i);
            }
        }
    }
    let resampled: Vec<FieldSample> = again
        .par_iter()
        .map(|&i| sample_at(fields, n, mesh.positions[i]))
        .collect();
    for (i, s) in again.into_iter().zip(resampled) {
        samples[i] = s;
    }
    mesh.normals = Some(vertex_normals(&mesh.positions, &mesh.triangles));
    samples
}

/// Gives `mesh` the fields' `samples`, one per vertex: the albedo becomes
/// its colours, each field of `infos` an attribute of the same name.
pub fn attach_samples(mesh: &mut Mesh, infos: &[FieldInfo], samples: &[FieldSample]) {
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
