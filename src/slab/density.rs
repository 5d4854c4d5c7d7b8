//! Stone density per voxel from the signed distance to the input mesh
//! (Dorsey et al. 1999, section 4.2: the slab's voxels are filled from the
//! mesh by signed distance), and per-vertex maps of the mesh sampled onto the
//! voxels at the surface.
//!
//! Density: the signed distance d (meters, negative inside: the exact
//! distance from the BVH, signed by the generalized winding number > ½, as
//! in [`crate::voxelize`]) is taken at the eight corners of each voxel; the
//! voxel's density is 1 when all are inside, 0 when all are outside, and
//! otherwise the fraction of a 4³ lattice of sub-points, at which d is the
//! trilinear blend of the corners, that lies inside: the covered fraction.
//!
//! Maps: a voxel with 0 < density < 1 takes, from the triangle of the mesh
//! closest to its centre, the barycentric blend of the named attribute's
//! vertex values; other voxels get 0.

use super::grid::SlabGrids;
use crate::mesh::{Bvh, Mesh, WindingNumber};
use crate::volume::{sample::sample_world, GridData, Transform, Tree};
use crate::voxelize::{self, VoxelizeError};
use glam::DVec3;
use rayon::prelude::*;

/// The voxelizer's narrow-band signed distance, sampled trilinearly: the
/// fast way to the corner distances of millions of slab voxels. The band is
/// [`FIELD_HALF_WIDTH`] voxels of the field wide either side of the surface
/// (exact distances, sign from [`crate::voxelize`]); beyond it the field is
/// ± the background (half-width · voxel size) with the right sign, which is
/// all that density needs there (a voxel whose corners are all beyond the
/// band is wholly inside or outside).
pub struct SdfField {
    tree: Tree<f32>,
    transform: Transform,
}

/// Half-width of the field's band, in its voxels.
pub const FIELD_HALF_WIDTH: f64 = 4.0;

impl SdfField {
    /// The field of `mesh` at voxel size `voxel_size` meters.
    pub fn new(mesh: &Mesh, voxel_size: f64) -> Result<SdfField, VoxelizeError> {
        let ls = voxelize::level_set(
            mesh,
            &voxelize::Options {
                voxel_size,
                half_width: FIELD_HALF_WIDTH,
                fill_interior: false,
            },
        )?;
        let grid = ls.to_grid("surface");
        let transform = grid.transform;
        match grid.data {
            GridData::Float(tree) => Ok(SdfField { tree, transform }),
            GridData::Vec3(_) => unreachable!("a level set is a float grid"),
        }
    }

    /// The field at voxel size `fraction` times the smallest median voxel
    /// edge of `grids` (the field's voxels are then finer than the slabs').
    pub fn for_grids(
        mesh: &Mesh,
        grids: &SlabGrids,
        fraction: f64,
    ) -> Result<SdfField, VoxelizeError> {
        Self::new(mesh, fraction * median_voxel_edge(grids))
    }

    /// Signed distance at `p`, meters, negative inside.
    pub fn at(&self, p: DVec3) -> f64 {
        sample_world(&self.tree, &self.transform, p.to_array()) as f64
    }
}

/// The median over slabs of the smaller of a slab's tangential and normal
/// voxel edges at its centre, meters.
pub fn median_voxel_edge(grids: &SlabGrids) -> f64 {
    let (t, n) = (grids.tangential.max(1) as f64, grids.normal.max(1) as f64);
    let e: Vec<f64> = grids
        .slabs
        .iter()
        .map(|s| {
            let j = s.jacobian(DVec3::splat(0.5));
            (j.col(0).length() / t)
                .min(j.col(1).length() / t)
                .min(j.col(2).length() / n)
        })
        .filter(|e| e.is_finite() && *e > 0.0)
        .collect();
    super::median(e)
}

/// Sub-points per axis for the covered fraction.
pub const SUBSAMPLES: usize = 4;

/// The signed distance to the mesh behind `bvh`, negative inside.
pub fn signed_distance(bvh: &Bvh, winding: &WindingNumber, p: DVec3) -> f64 {
    let d = bvh.closest(p).map_or(f64::INFINITY, |h| h.distance);
    if winding.inside(p) {
        -d
    } else {
        d
    }
}

/// Density per voxel, `[slab][linear]`, from the signed distance `sdf`.
pub fn density(grids: &SlabGrids, sdf: impl Fn(DVec3) -> f64 + Sync) -> Vec<Vec<f32>> {
    let (t, n) = (grids.tangential as usize, grids.normal as usize);
    (0..grids.slabs.len())
        .into_par_iter()
        .map(|s| {
            let slab = &grids.slabs[s];
            let cid = |i: usize, j: usize, k: usize| (i * (t + 1) + j) * (n + 1) + k;
            let mut corner = vec![0.0; (t + 1) * (t + 1) * (n + 1)];
            for i in 0..=t {
                for j in 0..=t {
                    for k in 0..=n {
                        let uvw = DVec3::new(
                            i as f64 / t as f64,
                            j as f64 / t as f64,
                            k as f64 / n as f64,
                        );
                        corner[cid(i, j, k)] = sdf(slab.point(uvw));
                    }
                }
            }
            let mut out = vec![0.0f32; t * t * n];
            for i in 0..t {
                for j in 0..t {
                    for k in 0..n {
                        let c: [f64; 8] = std::array::from_fn(|m| {
                            corner[cid(i + (m & 1), j + ((m >> 1) & 1), k + ((m >> 2) & 1))]
                        });
                        out[grids.linear([i as i32, j as i32, k as i32])] = covered(&c);
                    }
                }
            }
            out
        })
        .collect()
}

/// Fraction of the cell inside, from the corner distances (corner m: x = bit
/// 0, y = bit 1, z = bit 2).
pub fn covered(c: &[f64; 8]) -> f32 {
    if c.iter().all(|&d| d <= 0.0) {
        return 1.0;
    }
    if c.iter().all(|&d| d > 0.0) {
        return 0.0;
    }
    let mut inside = 0;
    let m = SUBSAMPLES;
    for a in 0..m {
        for b in 0..m {
            for e in 0..m {
                let (x, y, z) = (
                    (a as f64 + 0.5) / m as f64,
                    (b as f64 + 0.5) / m as f64,
                    (e as f64 + 0.5) / m as f64,
                );
                let l = |p: f64, q: f64, t: f64| p + (q - p) * t;
                let d = l(
                    l(l(c[0], c[1], x), l(c[2], c[3], x), y),
                    l(l(c[4], c[5], x), l(c[6], c[7], x), y),
                    z,
                );
                if d <= 0.0 {
                    inside += 1;
                }
            }
        }
    }
    inside as f32 / (m * m * m) as f32
}

/// The named per-vertex attribute of `mesh` at the surface voxels (0 < density
/// < 1), 0 elsewhere; `None` if the mesh has no such attribute.
pub fn surface_map(
    grids: &SlabGrids,
    mesh: &Mesh,
    bvh: &Bvh,
    name: &str,
    density: &[Vec<f32>],
) -> Option<Vec<Vec<f32>>> {
    surface_map_or(grids, mesh, bvh, name, density, 0.0)
}

/// [`surface_map`] with `fill` (not 0) in the voxels away from the surface.
pub fn surface_map_or(
    grids: &SlabGrids,
    mesh: &Mesh,
    bvh: &Bvh,
    name: &str,
    density: &[Vec<f32>],
    fill: f32,
) -> Option<Vec<Vec<f32>>> {
    let values = mesh.attributes.get(name)?;
    let (t, n) = (grids.tangential as i32, grids.normal as i32);
    Some(
        (0..grids.slabs.len())
            .into_par_iter()
            .map(|s| {
                let mut out = vec![fill; grids.voxels_per_slab()];
                for i in 0..t {
                    for j in 0..t {
                        for k in 0..n {
                            let l = grids.linear([i, j, k]);
                            let d = density[s][l];
                            if !(d > 0.0 && d < 1.0) {
                                continue;
                            }
                            let p = grids.center(s as u32, [i, j, k]);
                            if let Some(h) = bvh.closest(p) {
                                let tri = mesh.triangles[h.triangle as usize];
                                out[l] = (0..3)
                                    .map(|c| h.bary[c] * values[tri[c] as usize] as f64)
                                    .sum::<f64>() as f32;
                            }
                        }
                    }
                }
                out
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slab::geometry::Slab;

    fn cube() -> SlabGrids {
        let c = std::array::from_fn(|n| {
            DVec3::new((n & 1) as f64, ((n >> 1) & 1) as f64, ((n >> 2) & 1) as f64)
        });
        SlabGrids::new(vec![Slab::new(c)], &[[0, 1, 2, 3]], 4, 3)
    }

    #[test]
    fn a_half_space_fills_the_lower_half() {
        let g = cube();
        // Inside below z = 0.5.
        let d = density(&g, |p| p.z - 0.5);
        for i in 0..4 {
            for j in 0..4 {
                let at = |k| d[0][g.linear([i, j, k])];
                assert_eq!((at(0), at(1), at(2)), (1.0, 0.5, 0.0));
            }
        }
        // A slanted plane: the mean density is the volume below it.
        let d = density(&g, |p| p.z - (0.2 + 0.5 * p.x));
        let mean: f32 = d[0].iter().sum::<f32>() / d[0].len() as f32;
        assert!((mean - 0.45).abs() < 0.02, "{mean}");
    }

    #[test]
    fn attributes_are_sampled_at_the_surface() {
        use crate::mesh::{MeshFormat, Provenance, UpAxis};
        // The plane z = 0.5 over the cube as two triangles, wetness = x.
        let positions = vec![
            DVec3::new(-1.0, -1.0, 0.5),
            DVec3::new(2.0, -1.0, 0.5),
            DVec3::new(2.0, 2.0, 0.5),
            DVec3::new(-1.0, 2.0, 0.5),
        ];
        let mut attributes = std::collections::BTreeMap::new();
        attributes.insert(
            "wetness".to_string(),
            positions.iter().map(|p| p.x as f32).collect(),
        );
        let mesh = Mesh {
            positions,
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            normals: None,
            colors: None,
            attributes,
            source_polygons: 2,
            provenance: Provenance {
                source: "plane".into(),
                format: MeshFormat::Obj,
                up_axis: UpAxis::Y,
                meters_per_unit: 1.0,
            },
        };
        let g = cube();
        let bvh = Bvh::new(&mesh);
        let d = density(&g, |p| p.z - 0.5);
        let w = surface_map(&g, &mesh, &bvh, "wetness", &d).unwrap();
        for i in 0..4 {
            let x = (i as f32 + 0.5) / 4.0;
            assert!((w[0][g.linear([i, 2, 1])] - x).abs() < 1e-5);
            assert_eq!(w[0][g.linear([i, 2, 0])], 0.0);
        }
        assert!(surface_map(&g, &mesh, &bvh, "deposits", &d).is_none());
    }
}
