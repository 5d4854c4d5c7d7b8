//! Mesh to volume: an exact narrow-band signed distance field around a
//! triangle mesh, signed robustly on open and non-manifold meshes (section
//! 4.2 of Dorsey et al. 1999 voxelizes by signed distance; the paper assumes a
//! closed mesh, we do not).
//!
//! * Distance: exact point-to-triangle distance (Ericson 2005) to every
//!   triangle whose expanded bounds reach a voxel, kept where it is below the
//!   half-width. Work is binned by 8³ leaf and run in parallel per leaf, in a
//!   fixed order, so results are bit-identical whatever the thread count.
//! * Sign: the generalized winding number w (Jacobson et al. 2013; fast
//!   evaluation after Barill et al. 2018, `crate::mesh::winding`) decides:
//!   inside where w > 0.5. To avoid one winding query per voxel, each voxel
//!   first takes the local sign of the angle-weighted pseudo-normal of its
//!   closest feature (Bærentzen and Aanæs 2005), then every leaf checks that
//!   sign against the winding number at the deepest inside and outside voxel of
//!   each of its eight 4³ octants (overlapping or self-intersecting parts,
//!   such as the teapot's lid in its body, make the nearest sheet's side wrong);
//!   a leaf where they disagree, and every voxel whose closest feature is on a
//!   boundary, non-manifold or inconsistently oriented edge, is signed by the
//!   winding number voxel by voxel. On a closed manifold mesh the two agree
//!   everywhere; on an open scan the winding number wins.
//!
//! Conventions follow OpenVDB's level sets: index (i, j, k) is the voxel
//! centred at world (i, j, k) · voxel_size; values are world-space distances,
//! negative inside; the background is half_width · voxel_size; voxels with
//! |d| < background are active.

mod band;
mod edges;
mod pseudo_normal;
mod sign_check;

pub(crate) use band::{Leaf, LEAF_DIM, LEAF_VOXELS};

use crate::mesh::{Bvh, Mesh, WindingNumber};
use crate::num::Num;
use crate::volume::{Grid, GridClass, GridData, Transform};
use glam::DVec3;
use rayon::prelude::*;

/// Most voxels (summed over triangle bounds) a call may touch: about 16 GB of
/// work, far beyond what a useful voxel size asks.
pub const MAX_WORK_VOXELS: f64 = 4e9;

/// Half-width of the narrow band in voxels, OpenVDB's default.
pub const DEFAULT_HALF_WIDTH: f64 = 3.0;

/// How to voxelize.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Edge of a voxel in meters. > 0.
    pub voxel_size: f64,
    /// Half-width of the narrow band in voxels (OpenVDB's default is 3). >= 1.
    pub half_width: f64,
    /// Also activate every voxel inside the mesh, with its exact distance.
    pub fill_interior: bool,
}

impl Options {
    /// Voxel size for `dim` voxels along the longest side of the bounds, as
    /// `vdb_tool -mesh2ls dim=N` does.
    pub fn voxel_size_for_dim(mesh: &Mesh, dim: u32) -> Option<f64> {
        let (lo, hi) = mesh.bounds()?;
        let longest = (hi - lo).max_element();
        (dim > 0 && longest > 0.0).then(|| longest / dim as f64)
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum VoxelizeError {
    #[error("voxel size {}: expected a positive finite number of meters", Num(*.0))]
    VoxelSize(f64),
    #[error("--dim {0}: need at least 1 voxel along a bounding box of non-zero size")]
    Dim(u32),
    #[error("half-width {}: expected at least 1 voxel", Num(*.0))]
    HalfWidth(f64),
    #[error("the mesh has no triangles")]
    Empty,
    /// The band of `half_width` voxels at `voxel_size` asks for more
    /// distance evaluations than [`MAX_WORK_VOXELS`].
    #[error("voxel size {} m with a band of {} voxels each side is too fine for this mesh: about {:.3} voxel evaluations, at most {}", Num(*voxel_size), Num(*half_width), Num(*work), Num(MAX_WORK_VOXELS))]
    TooFine {
        voxel_size: f64,
        half_width: f64,
        work: f64,
    },
    #[error("the mesh spans voxel indices beyond ±2^30 at voxel size {} m", Num(*.0))]
    IndexRange(f64),
}

/// How the voxels of a level set got their sign (for reports and tests).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SignStats {
    /// Voxels signed by the pseudo-normal, confirmed by their leaf's check.
    pub(crate) by_pseudo_normal: u64,
    /// Voxels signed by a winding-number query of their own.
    pub(crate) by_winding_number: u64,
    /// Leaves whose pseudo-normal check failed.
    pub(crate) leaves_rechecked: u64,
}

/// A narrow-band (optionally filled) signed distance field in 8³ leaves,
/// sorted by origin.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelSet {
    pub voxel_size: f64,
    pub(crate) half_width: f64,
    /// Value of inactive voxels outside: half_width · voxel_size.
    pub(crate) background: f32,
    pub(crate) leaves: Vec<Leaf>,
    /// Origins of the 8³ blocks wholly inside the mesh and beyond the band:
    /// inactive tiles of value -background in the grid (empty when the
    /// interior is filled, since those blocks are then leaves).
    pub(crate) interior_tiles: Vec<[i32; 3]>,
    pub sign: SignStats,
}

impl LevelSet {
    pub fn active_voxels(&self) -> u64 {
        self.leaves.iter().map(|l| l.active_voxels() as u64).sum()
    }

    /// Every active voxel as (index, value), leaf by leaf in origin order.
    pub fn active(&self) -> impl Iterator<Item = ([i32; 3], f32)> + '_ {
        self.leaves.iter().flat_map(|l| l.active())
    }

    /// The level set as an OpenVDB grid of class `level set`: the band as
    /// leaves (inactive voxels ±background by sign), the interior blocks as
    /// inactive tiles of -background, index (0,0,0) at the world origin.
    pub fn to_grid(&self, name: &str) -> Grid {
        let transform = Transform::new(self.voxel_size, [0.0; 3]);
        let mut grid = Grid::new_float(name, GridClass::LevelSet, transform, self.background);
        if let GridData::Float(tree) = &mut grid.data {
            for leaf in &self.leaves {
                tree.insert_leaf(leaf.clone());
            }
            for &o in &self.interior_tiles {
                tree.set_leaf_tile(o, -self.background, false);
            }
        }
        grid
    }

    /// The fog volume ([`LevelSet::to_fog`]) as an OpenVDB grid of class
    /// `fog volume`, background 0, interior blocks as active tiles of 1.
    pub fn to_fog_grid(&self, name: &str) -> Grid {
        let transform = Transform::new(self.voxel_size, [0.0; 3]);
        let mut grid = Grid::new_float(name, GridClass::FogVolume, transform, 0.0);
        if let GridData::Float(tree) = &mut grid.data {
            for leaf in self.to_fog() {
                tree.insert_leaf(leaf);
            }
            for &o in &self.interior_tiles {
                tree.set_leaf_tile(o, 1.0, true);
            }
        }
        grid
    }

    /// Fog volume by OpenVDB's `sdfToFogVolume` rule: density
    /// clamp(-d / background, 0, 1), so 1 deep inside, ramping to 0 across the
    /// interior half of the band, and nothing outside. Voxels of density 0 are
    /// deactivated.
    pub fn to_fog(&self) -> Vec<Leaf> {
        let bg = self.background;
        self.leaves
            .iter()
            .filter_map(|l| {
                let mut out = Leaf::new(l.origin, 0.0);
                for (n, &d) in l.values.iter().enumerate() {
                    if l.is_on(n) && d < 0.0 {
                        out.set_on(n, (-d / bg).clamp(0.0, 1.0));
                    }
                }
                (out.active_voxels() > 0).then_some(out)
            })
            .collect()
    }
}

/// The signed distance field of `mesh`.
pub fn level_set(mesh: &Mesh, options: &Options) -> Result<LevelSet, VoxelizeError> {
    let vs = options.voxel_size;
    if !(vs.is_finite() && vs > 0.0) {
        return Err(VoxelizeError::VoxelSize(vs));
    }
    if !(options.half_width.is_finite() && options.half_width >= 1.0) {
        return Err(VoxelizeError::HalfWidth(options.half_width));
    }
    if mesh.triangles.is_empty() {
        return Err(VoxelizeError::Empty);
    }
    let w = options.half_width;
    // Index-space triangles (voxel units).
    let tris: Vec<[DVec3; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|v| mesh.positions[v as usize] / vs))
        .collect();
    let limit = (1u64 << 30) as f64;
    if tris
        .iter()
        .flatten()
        .any(|p| p.abs().max_element() + w + 16.0 > limit)
    {
        return Err(VoxelizeError::IndexRange(vs));
    }
    let work: f64 = tris
        .iter()
        .map(|t| {
            let (lo, hi) = (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]));
            let e = hi - lo + DVec3::splat(2.0 * w + 1.0);
            e.x * e.y * e.z
        })
        .sum();
    if work > MAX_WORK_VOXELS {
        return Err(VoxelizeError::TooFine {
            voxel_size: vs,
            half_width: w,
            work,
        });
    }

    // The serial set-up steps run side by side: the tree (and its winding
    // expansions) on one side, the edge table, pseudo-normals, sign checks and
    // leaf bins on the other.
    let nv = mesh.positions.len();
    let (bvh, (normals, sign_check, bins)) = rayon::join(
        || Bvh::new(&tris[..]),
        || {
            let edges = edges::Edges::new(&mesh.triangles);
            let normals = pseudo_normal::PseudoNormals::new(&tris[..], &mesh.triangles, nv, &edges);
            let sign_check = sign_check::SignCheck::new(&tris, &mesh.triangles, nv, w, &edges);
            (normals, sign_check, band::bin(&tris, w))
        },
    );
    let winding = WindingNumber::new(&bvh);
    let (mut leaves, sign) = band::signed_band(
        &bins,
        &band::Band {
            tris: &tris,
            indices: &mesh.triangles,
            w,
            voxel_size: vs,
            normals: &normals,
            winding: &winding,
            sign_check: &sign_check,
        },
    );
    let repaired = band::repair_signs(&mut leaves, &winding, vs);
    let mut interior_tiles = band::interior_blocks(&leaves, &bvh, &winding, w);
    if options.fill_interior {
        band::fill_interior(&mut leaves, &interior_tiles, &bvh, vs);
        interior_tiles.clear();
    }
    Ok(LevelSet {
        voxel_size: vs,
        half_width: w,
        background: (w * vs) as f32,
        leaves,
        interior_tiles,
        sign: SignStats {
            by_winding_number: sign.by_winding_number + repaired,
            by_pseudo_normal: sign.by_pseudo_normal.saturating_sub(repaired),
            ..sign
        },
    })
}

/// Extends the band of `level` inward to `depth` (m): every voxel inside the
/// mesh within `depth` of its surface becomes active with its exact distance
/// (the BVH's closest point, `bvh` over the mesh in world coordinates).
///
/// The voxelizer's cost grows with the band's width times the triangles each
/// voxel may be near; a wide band (the world grids reach as deep as the
/// slabs, tens of voxels) would cost more than the rest of a job. Here the
/// sign is already known (band leaves carry it beyond the band, interior
/// blocks are inside), so each deeper voxel needs one closest-point query.
/// Interior blocks that gain active voxels become leaves. Leaves stay sorted
/// by origin; the result does not depend on the thread count.
pub fn deepen(level: &mut LevelSet, bvh: &Bvh, depth: f64) {
    use std::collections::BTreeSet;
    let h = level.voxel_size;
    if !(depth > 0.0) || depth <= level.half_width * h {
        return;
    }
    let steps = (depth / h / LEAF_DIM as f64).ceil() as i32;
    let interior: BTreeSet<[i32; 3]> = level.interior_tiles.iter().copied().collect();
    let mut touched = BTreeSet::new();
    for leaf in &level.leaves {
        let o = leaf.origin;
        for dx in -steps..=steps {
            for dy in -steps..=steps {
                for dz in -steps..=steps {
                    let q = [o[0] + 8 * dx, o[1] + 8 * dy, o[2] + 8 * dz];
                    if interior.contains(&q) {
                        touched.insert(q);
                    }
                }
            }
        }
    }
    let deep = |leaf: &mut Leaf| {
        for n in 0..LEAF_VOXELS {
            if leaf.is_on(n) || leaf.values[n] >= 0.0 {
                continue;
            }
            let c = leaf.coord(n);
            let p = DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) * h;
            if let Some(hit) = bvh.closest_within(p, depth) {
                leaf.set_on(n, -(hit.distance as f32));
            }
        }
    };
    level.leaves.par_iter_mut().for_each(deep);
    let bg = level.background;
    let grown: Vec<Leaf> = touched
        .iter()
        .collect::<Vec<_>>()
        .par_iter()
        .filter_map(|&&o| {
            let mut leaf = Leaf::new(o, -bg);
            deep(&mut leaf);
            (leaf.active_voxels() > 0).then_some(leaf)
        })
        .collect();
    let gone: BTreeSet<[i32; 3]> = grown.iter().map(|l| l.origin).collect();
    level.interior_tiles.retain(|o| !gone.contains(o));
    level.leaves.extend(grown);
    level.leaves.sort_by_key(|l| l.origin);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Mesh {
        Mesh::from_triangles(positions, triangles)
    }

    /// A closed unit cube (12 outward triangles) at `offset`.
    fn cube(offset: DVec3) -> Mesh {
        let p: Vec<DVec3> = (0..8)
            .map(|i| {
                DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64) + offset
            })
            .collect();
        let mut t = Vec::new();
        for q in crate::slab::cage::nets::tests_support::BOX_FACES.map(|f| f.map(|i| i as u32)) {
            t.push([q[0], q[1], q[2]]);
            t.push([q[0], q[2], q[3]]);
        }
        mesh(p, t)
    }

    fn opts(vs: f64) -> Options {
        Options {
            voxel_size: vs,
            half_width: 3.0,
            fill_interior: false,
        }
    }

    /// Exact distance to the unit cube [o, o+1]³, signed.
    fn cube_sdf(p: DVec3, o: DVec3) -> f64 {
        let q = (p - o - DVec3::splat(0.5)).abs() - DVec3::splat(0.5);
        q.max(DVec3::ZERO).length() + q.max_element().min(0.0)
    }

    #[test]
    fn cube_band_is_exact_and_signed() {
        // Offset so that no voxel centre lies on a face (where the sign is moot).
        let o = DVec3::new(0.013, 0.027, 0.041);
        let m = cube(o);
        let ls = level_set(&m, &opts(0.1)).unwrap();
        assert_eq!(ls.sign.leaves_rechecked, 0);
        assert_eq!(
            ls.sign.by_winding_number, 0,
            "a closed cube needs no winding query of its own"
        );
        for (ijk, v) in ls.active() {
            let p = DVec3::new(ijk[0] as f64, ijk[1] as f64, ijk[2] as f64) * 0.1;
            let e = cube_sdf(p, o);
            assert!((v as f64 - e).abs() < 1e-6, "{ijk:?}: {v} vs {e}");
            assert!(e.abs() < 0.3);
        }
        // Every voxel strictly within the band is active.
        let n_expected = (-5..16)
            .flat_map(|x| (-5..16).flat_map(move |y| (-5..16).map(move |z| (x, y, z))))
            .filter(|&(x, y, z)| {
                cube_sdf(DVec3::new(x as f64, y as f64, z as f64) * 0.1, o).abs() < 0.3
            })
            .count() as u64;
        assert_eq!(ls.active_voxels(), n_expected);
    }

    #[test]
    fn degenerate_triangles_and_duplicate_vertices_do_not_change_the_field() {
        let clean = level_set(&cube(DVec3::ZERO), &opts(0.125)).unwrap();
        let mut m = cube(DVec3::ZERO);
        // Zero-area slivers and a triangle on a duplicated vertex.
        m.positions.push(m.positions[0]);
        let dup = (m.positions.len() - 1) as u32;
        m.triangles.push([0, 0, 1]);
        m.triangles.push([0, 1, dup]);
        let dirty = level_set(&m, &opts(0.125)).unwrap();
        let a: Vec<_> = clean.active().collect();
        let b: Vec<_> = dirty.active().collect();
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.0, y.0);
            assert!((x.1 - y.1).abs() < 1e-6);
        }
    }

    #[test]
    fn an_inside_out_cube_has_no_inside() {
        // w = -1 inside a cube whose triangles all face inwards: by the
        // winding-number rule nothing is inside, and the pseudo-normals
        // (which would say the opposite) must not win.
        let mut m = cube(DVec3::new(0.013, 0.027, 0.041));
        for t in &mut m.triangles {
            t.swap(1, 2);
        }
        let ls = level_set(&m, &opts(0.1)).unwrap();
        assert!(ls.active().all(|(_, v)| v >= 0.0));
        assert!(ls.interior_tiles.is_empty());
    }

    #[test]
    fn single_triangle_gives_an_unsigned_sheet() {
        let m = mesh(vec![DVec3::ZERO, DVec3::X, DVec3::Y], vec![[0, 1, 2]]);
        let ls = level_set(&m, &opts(0.05)).unwrap();
        assert!(ls.active_voxels() > 1000);
        // An open sheet has winding number at most 0.5 in magnitude off its
        // plane: nothing is inside.
        assert!(ls.active().all(|(_, v)| v >= 0.0));
    }

    #[test]
    fn far_from_the_origin_keeps_precision() {
        let o = DVec3::new(1.0e6, -1.0e6, 1.0e6);
        let ls = level_set(&cube(o), &opts(0.1)).unwrap();
        let near = level_set(&cube(DVec3::ZERO), &opts(0.1)).unwrap();
        assert_eq!(ls.active_voxels(), near.active_voxels());
        for (ijk, v) in ls.active() {
            let p = DVec3::new(ijk[0] as f64, ijk[1] as f64, ijk[2] as f64) * 0.1;
            assert!((v as f64 - cube_sdf(p, o)).abs() < 1e-5, "{ijk:?}");
        }
    }

    #[test]
    fn bad_options_are_refused() {
        let m = cube(DVec3::ZERO);
        assert_eq!(
            level_set(&m, &opts(0.0)),
            Err(VoxelizeError::VoxelSize(0.0))
        );
        assert!(matches!(
            level_set(&m, &opts(f64::NAN)),
            Err(VoxelizeError::VoxelSize(_))
        ));
        assert!(matches!(
            level_set(&m, &opts(1e-5)),
            Err(VoxelizeError::TooFine { .. })
        ));
        let far = cube(DVec3::splat(1e9));
        assert!(matches!(
            level_set(&far, &opts(0.1)),
            Err(VoxelizeError::IndexRange(_))
        ));
        let hw = Options {
            half_width: 0.5,
            ..opts(0.1)
        };
        assert_eq!(level_set(&m, &hw), Err(VoxelizeError::HalfWidth(0.5)));
    }

    #[test]
    fn fill_interior_activates_every_inside_voxel_with_exact_distance() {
        let o = DVec3::new(0.013, 0.027, 0.041);
        let m = cube(o);
        let ls = level_set(
            &m,
            &Options {
                fill_interior: true,
                ..opts(0.05)
            },
        )
        .unwrap();
        let inside = ls.active().filter(|(_, v)| *v < 0.0).count();
        // Voxel centres inside [o, o+1]³ at 0.05: 20 along each axis.
        assert_eq!(inside, 20 * 20 * 20, "{:?}", ls.sign);
        for (ijk, v) in ls.active() {
            let p = DVec3::new(ijk[0] as f64, ijk[1] as f64, ijk[2] as f64) * 0.05;
            assert!((v as f64 - cube_sdf(p, o)).abs() < 1e-6);
        }
        let fog = ls.to_fog();
        let ones = fog
            .iter()
            .flat_map(|l| l.active())
            .filter(|(_, d)| *d == 1.0)
            .count();
        assert!(
            ones > 0
                && fog
                    .iter()
                    .flat_map(|l| l.active())
                    .all(|(_, d)| d > 0.0 && d <= 1.0)
        );
    }

    #[test]
    fn same_bytes_whatever_the_thread_count() {
        let m = cube(DVec3::new(0.3, 0.1, -0.2));
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let a = one.install(|| level_set(&m, &opts(0.04)).unwrap());
        let b = two.install(|| level_set(&m, &opts(0.04)).unwrap());
        assert_eq!(a, b);
    }
}
