//! The weathered asset a job hands to other tools: world-space grids
//! (`crate::volume::world`) resampled from the simulation
//! (`crate::sim::fields`), the weathered surface ([`crate::surface`]) with
//! its attributes, and the files they go to.

use crate::mesh::Bvh;
use crate::mesh::Mesh;
use crate::quarry::Stone;
use crate::sim::fields::SimFields;
use crate::sim::Simulation;
use crate::slab::grid::SlabGrids;
use crate::surface::{
    attach_samples, decimate, snap_unweathered, surface_of, Decimation, SurfaceError,
};
use crate::volume::world::{build, StoneFields, WorldGrids};
use crate::voxelize::{deepen, level_set, LevelSet, Options, VoxelizeError};
use glam::DVec3;
use serde::Serialize;
use std::path::PathBuf;

/// The files a job can write beside `report.json`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Output {
    /// `weathered.vdb`: every world grid.
    Vdb,
    /// `weathered.usda`: the stage of mesh, material and volume.
    Usd,
    /// `weathered.glb`.
    Glb,
    /// `weathered.obj`.
    Obj,
    /// `weathered.ply`.
    Ply,
}

impl Output {
    pub const ALL: [Output; 5] = [
        Output::Vdb,
        Output::Usd,
        Output::Glb,
        Output::Obj,
        Output::Ply,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Output::Vdb => "vdb",
            Output::Usd => "usd",
            Output::Glb => "glb",
            Output::Obj => "obj",
            Output::Ply => "ply",
        }
    }

    /// The file name it is written to.
    pub fn file_name(self) -> &'static str {
        match self {
            Output::Vdb => "weathered.vdb",
            Output::Usd => "weathered.usda",
            Output::Glb => "weathered.glb",
            Output::Obj => "weathered.obj",
            Output::Ply => "weathered.ply",
        }
    }

    /// Parses one name of `--outputs` ([`Output::name`]).
    pub fn parse(s: &str) -> Option<Output> {
        Output::ALL.into_iter().find(|o| o.name() == s)
    }
}

/// A file written, as `report.json` lists it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Written {
    pub(crate) path: PathBuf,
    pub(crate) bytes: u64,
}

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("world grids: {0}")]
    Field(#[from] VoxelizeError),
    #[error("weathered surface: {0}")]
    Surface(#[from] SurfaceError),
    #[error("--voxel-size {}: expected a positive number of meters", crate::num::Num(*.0))]
    VoxelSize(f64),
}

/// The median slab voxel size (cube root of the median voxel volume), m.
pub fn slab_voxel_size(sim: &Simulation) -> f64 {
    let mut vols: Vec<f64> = sim.lattice.volume.clone();
    vols.sort_by(f64::total_cmp);
    vols.get(vols.len() / 2)
        .copied()
        .unwrap_or(1e-3)
        .cbrt()
        .max(1e-6)
}

/// The thickest slab, m (the depth the world grids must reach).
pub fn slab_depth(grids: &SlabGrids) -> f64 {
    grids
        .slabs
        .iter()
        .map(|s| {
            (0..4)
                .map(|c| {
                    let uv = DVec3::new((c & 1) as f64, (c >> 1) as f64, 0.0);
                    (s.point(uv + DVec3::Z) - s.point(uv)).length()
                })
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// The weathered stone in world space and its surface.
pub struct Weathered {
    pub world: WorldGrids,
    pub(crate) surface: Mesh,
    /// What `target_triangles` did to the surface.
    pub(crate) decimation: Option<Decimation>,
}

/// What resampling needs of the input, made once per job: the input's
/// narrow-band signed distance at the output voxel size, deepened to the
/// slabs' depth, and its BVH.
pub struct Resampler<'a> {
    mesh: &'a Mesh,
    level: LevelSet,
    bvh: Bvh,
    /// Output voxel edge and median slab voxel edge, m.
    h: f64,
    slab_h: f64,
}

impl<'a> Resampler<'a> {
    /// For world grids of voxel size `voxel_size` (the median slab voxel
    /// where `None`) around `mesh`.
    pub fn new(
        mesh: &'a Mesh,
        grids: &SlabGrids,
        sim: &Simulation,
        voxel_size: Option<f64>,
    ) -> Result<Self, OutputError> {
        let slab_h = slab_voxel_size(sim);
        let h = voxel_size.unwrap_or(slab_h);
        if !(h.is_finite() && h > 0.0) {
            return Err(OutputError::VoxelSize(h));
        }
        let depth = slab_depth(grids);
        let mut level = level_set(
            mesh,
            &Options {
                voxel_size: h,
                half_width: crate::voxelize::DEFAULT_HALF_WIDTH,
                fill_interior: false,
            },
        )?;
        let bvh = Bvh::new(mesh);
        deepen(&mut level, &bvh, depth + h);
        Ok(Resampler {
            mesh,
            level,
            bvh,
            h,
            slab_h,
        })
    }

    /// The world grids of the simulation's present state and the weathered
    /// surface with its attributes, decimated to `target_triangles`.
    pub fn weathered(
        &self,
        grids: &SlabGrids,
        sim: &Simulation,
        stone: &Stone,
        target_triangles: Option<usize>,
    ) -> Result<Weathered, OutputError> {
        let fields = SimFields::new(grids, sim, stone, self.slab_h);
        let world = build(&self.level, &fields);
        let mut surface = surface_of(&world.surface, 0.0, true, &self.mesh.provenance)?;
        let samples = snap_unweathered(&mut surface, &self.bvh, &fields, self.h);
        attach_samples(&mut surface, &fields.fields(), &samples);
        let mut decimation = None;
        if let Some(n) = target_triangles {
            let (m, d) = decimate(&surface, n);
            surface = m;
            decimation = Some(d);
        }
        Ok(Weathered {
            world,
            surface,
            decimation,
        })
    }
}

/// Resamples the simulation to world grids of voxel size `voxel_size` (the
/// median slab voxel where `None`) and extracts the weathered surface of
/// `mesh` with its attributes (one state; a job of several epochs keeps a
/// [`Resampler`]).
pub fn weathered(
    mesh: &Mesh,
    grids: &SlabGrids,
    sim: &Simulation,
    stone: &Stone,
    voxel_size: Option<f64>,
) -> Result<Weathered, OutputError> {
    Resampler::new(mesh, grids, sim, voxel_size)?.weathered(grids, sim, stone, None)
}
