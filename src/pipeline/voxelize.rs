//! `stoneweather voxelize`: a mesh to an OpenVDB level set or fog volume.

use crate::io::vdb::{write_vdb, VdbError, WriteOptions};
use crate::io::{read_mesh, ReadError};
use crate::num::Num;
use crate::pipeline::limits::{self, RangeError};
use crate::voxelize::{level_set, Options, VoxelizeError};
use serde::Serialize;
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The command's defaults, one definition for the CLI and the library.
pub mod defaults {
    /// Voxels along the longest side of the bounds when no size is given.
    pub const DIM: u32 = 256;
    pub use crate::voxelize::DEFAULT_HALF_WIDTH as HALF_WIDTH;
}

/// How the voxel size is given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Resolution {
    /// Edge of a voxel, meters.
    VoxelSize(f64),
    /// Voxels along the longest side of the mesh bounds.
    Dim(u32),
}

#[derive(Clone, Debug)]
pub struct Job {
    pub input: PathBuf,
    pub output: PathBuf,
    pub resolution: Resolution,
    pub half_width: f64,
    pub fill_interior: bool,
    /// Write a fog volume (grid `density`) instead of a level set (grid `surface`).
    pub fog: bool,
    pub write: WriteOptions,
}

#[derive(Debug, thiserror::Error)]
pub enum VoxelizeJobError {
    #[error(transparent)]
    OutputRefused(#[from] crate::io::paths::OutputRefused),
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error("{}: {source}", path.display())]
    Voxelize {
        path: PathBuf,
        #[source]
        source: VoxelizeError,
    },
    #[error(transparent)]
    Write(#[from] VdbError),
    /// `--half-width` or `--voxel-size` out of its range.
    #[error(transparent)]
    Option(#[from] RangeError),
}

/// What was written, as `--json` prints it.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub(crate) output: PathBuf,
    pub(crate) grid: String,
    pub(crate) class: &'static str,
    pub(crate) voxel_size: f64,
    pub(crate) half_width: f64,
    pub(crate) active_voxels: u64,
    pub(crate) interior_tiles: usize,
    pub(crate) voxels_signed_by_winding_number: u64,
    pub(crate) seconds: f64,
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: grid {:?} ({}), voxel size {} m, {} active voxels, {:.3} s",
            self.output.display(),
            self.grid,
            self.class,
            self.voxel_size,
            self.active_voxels,
            self.seconds
        )
    }
}

/// Checks the options that need no mesh: `--half-width` in
/// [`limits::HALF_WIDTHS`], `--voxel-size` positive and finite.
fn check(job: &Job) -> Result<(), RangeError> {
    limits::check_half_width(job.half_width)?;
    if let Resolution::VoxelSize(s) = job.resolution {
        if !(s.is_finite() && s > 0.0) {
            return Err(RangeError {
                option: "--voxel-size",
                value: Num(s).to_string(),
                expected: "a positive number of meters".into(),
            });
        }
    }
    Ok(())
}

pub fn run(job: &Job) -> Result<Summary, VoxelizeJobError> {
    let start = Instant::now();
    check(job)?;
    crate::io::paths::check_output(&job.input, &job.output)?;
    let mesh = read_mesh(&job.input)?;
    let bad = |source| VoxelizeJobError::Voxelize {
        path: job.input.clone(),
        source,
    };
    let voxel_size = match job.resolution {
        Resolution::VoxelSize(s) => s,
        Resolution::Dim(n) => {
            Options::voxel_size_for_dim(&mesh, n).ok_or(bad(VoxelizeError::Dim(n)))?
        }
    };
    let options = Options {
        voxel_size,
        half_width: job.half_width,
        fill_interior: job.fill_interior,
    };
    let ls = level_set(&mesh, &options).map_err(bad)?;
    let (grid, class) = if job.fog {
        (ls.to_fog_grid("density"), "fog volume")
    } else {
        (ls.to_grid("surface"), "level set")
    };
    let active = grid.stats().active_voxels;
    write_vdb(&job.output, std::slice::from_ref(&grid), &job.write)?;
    Ok(Summary {
        output: job.output.clone(),
        grid: grid.name.clone(),
        class,
        voxel_size,
        half_width: job.half_width,
        active_voxels: active,
        interior_tiles: ls.interior_tiles.len(),
        voxels_signed_by_winding_number: ls.sign.by_winding_number,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Writes the level set of an in-memory mesh (for the demo).
pub fn write_level_set(
    mesh: &crate::mesh::Mesh,
    options: &Options,
    output: &Path,
) -> Result<u64, VoxelizeJobError> {
    let ls = level_set(mesh, options).map_err(|source| VoxelizeJobError::Voxelize {
        path: mesh.provenance.source.clone(),
        source,
    })?;
    let grid = ls.to_grid("surface");
    write_vdb(
        output,
        std::slice::from_ref(&grid),
        &WriteOptions::default(),
    )?;
    Ok(ls.active_voxels())
}
