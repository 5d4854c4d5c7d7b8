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
//!   evaluation after Barill et al. 2018, [`crate::mesh::winding`]) decides:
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
mod pseudo_normal;

pub use band::{Leaf, LEAF_DIM, LEAF_VOXELS};

use crate::mesh::{Bvh, Mesh, WindingNumber};
use glam::DVec3;

/// Most voxels (summed over triangle bounds) a call may touch: about 16 GB of
/// work, far beyond what a useful voxel size asks.
pub const MAX_WORK_VOXELS: f64 = 4e9;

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
    #[error("voxel size {0} must be a positive finite number of meters")]
    VoxelSize(f64),
    #[error("half-width {0} must be at least 1 voxel")]
    HalfWidth(f64),
    #[error("the mesh has no triangles")]
    Empty,
    #[error("voxel size {voxel_size} m is too small for this mesh: about {work:.3e} voxel evaluations (limit {MAX_WORK_VOXELS:e})")]
    TooFine { voxel_size: f64, work: f64 },
    #[error("the mesh spans voxel indices beyond ±2^30 at voxel size {0} m")]
    IndexRange(f64),
}

/// How the voxels of a level set got their sign (for reports and tests).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SignStats {
    /// Voxels signed by the pseudo-normal, confirmed by their leaf's check.
    pub by_pseudo_normal: u64,
    /// Voxels signed by a winding-number query of their own.
    pub by_winding_number: u64,
    /// Leaves whose pseudo-normal check failed.
    pub leaves_rechecked: u64,
}

/// A narrow-band (optionally filled) signed distance field in 8³ leaves,
/// sorted by origin.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelSet {
    pub voxel_size: f64,
    pub half_width: f64,
    /// Value of inactive voxels outside: half_width · voxel_size.
    pub background: f32,
    pub leaves: Vec<Leaf>,
    pub sign: SignStats,
}

impl LevelSet {
    pub fn active_voxels(&self) -> u64 {
        self.leaves.iter().map(|l| l.active_count() as u64).sum()
    }

    /// Every active voxel as (index, value), leaf by leaf in origin order.
    pub fn active(&self) -> impl Iterator<Item = ([i32; 3], f32)> + '_ {
        self.leaves.iter().flat_map(|l| l.active())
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
                    if l.is_active(n) && d < 0.0 {
                        out.set(n, (-d / bg).clamp(0.0, 1.0));
                    }
                }
                (out.active_count() > 0).then_some(out)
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
            work,
        });
    }

    let bvh = Bvh::new(&tris[..]);
    let winding = WindingNumber::new(&bvh);
    let normals =
        pseudo_normal::PseudoNormals::new(&tris[..], &mesh.triangles, mesh.positions.len());
    let (mut leaves, sign) = band::signed_band(&tris, &mesh.triangles, w, vs, &normals, &winding);
    if options.fill_interior {
        band::fill_interior(&mut leaves, &bvh, &winding, w, vs);
    }
    Ok(LevelSet {
        voxel_size: vs,
        half_width: w,
        background: (w * vs) as f32,
        leaves,
        sign,
    })
}
