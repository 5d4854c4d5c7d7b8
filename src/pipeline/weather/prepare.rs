//! The stages of a job before the simulation runs: exposure maps, cage,
//! slab grids, density and the simulation's initial state.

use super::{check, Job, WeatherJobError, MAX_VOXELS};
use crate::mesh::{Bvh, Mesh};
use crate::pipeline::exposure::{attribute, maps_for};
use crate::pipeline::limits::VoxelCount;
use crate::pipeline::quarry::load_stone;
use crate::quarry::Stone;
use crate::sim::gains::MAX_GAIN;
use crate::sim::{Inputs, Lattice, Params, Process, Simulation};
use crate::slab::cage::covering::{covering, Try, DEFAULT_MAX_SLABS};
use crate::slab::cage::{self, CageOptions, Target};
use crate::slab::{density, grid::SlabGrids};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// The slab grids and the simulation of a job, before it runs (for the
/// tests and tools that look inside).
pub struct Prepared {
    pub grids: SlabGrids,
    pub sim: Simulation,
    pub(crate) stone: String,
    /// The cage's `cage::Cage::covered`.
    pub cage_coverage: f64,
    /// With `coverage`: the cages tried (`crate::slab::cage::covering`).
    pub coverage_tries: Vec<Try>,
    /// The cage the grids were made from (the demo writes it out).
    pub(crate) cage: cage::Cage,
    pub stages: BTreeMap<&'static str, f64>,
    /// Where wetness, deposit and salt came from: `computed`, or `mesh`
    /// with `use_mesh_maps`.
    pub map_sources: [&'static str; 3],
    /// The process masks the mesh carried, with `use_mesh_maps`.
    pub mask_sources: Vec<&'static str>,
}

/// Builds the exposure maps, cage, grids, density and simulation of `job`
/// for `mesh` (`label` names it in errors). A signal stops it between
/// stages ([`crate::pipeline::interrupt`]).
pub fn prepare(mesh: &Mesh, label: &Path, job: &Job) -> Result<Prepared, WeatherJobError> {
    check(job)?;
    let spec = load_stone(&job.stone)?;
    let stone = Stone::new(&spec, job.seed);
    let mut params = Params::new(job.environment);
    params.intensity = job.intensity;
    params.gains = job.gains;
    params.stepping = job.stepping;
    params.max_substeps = job.substeps_taken();
    let mut stages = BTreeMap::new();
    let mut clock = Instant::now();
    let mut lap = |name: &'static str, stages: &mut BTreeMap<&'static str, f64>| {
        stages.insert(name, clock.elapsed().as_secs_f64());
        clock = Instant::now();
    };
    let options = CageOptions {
        target: Target::Count(job.slabs),
        depth: job.depth,
        ..Default::default()
    };
    let cage_error = |source| WeatherJobError::Cage {
        path: label.to_path_buf(),
        source,
    };
    // A depth the mesh refuses fails before the exposure rays are cast.
    cage::check_options(mesh, &options).map_err(cage_error)?;
    let (maps, map_sources) = maps_for(mesh, job.rain_dir, job.rays, job.use_mesh_maps, label)?;
    let mut with_maps = mesh.clone();
    for (name, values) in maps.named() {
        with_maps
            .attributes
            .insert(name.to_string(), values.clone());
    }
    lap("exposure", &mut stages);
    crate::pipeline::interrupt::check()?;
    let [rt, rn] = job.resolution;
    let (cage, coverage_tries) = match job.coverage {
        Some(goal) => {
            let per_slab = (rt as u64).pow(2) * rn as u64;
            let fits = crate::pipeline::memory::weather_voxels(
                crate::pipeline::memory::limit(job.max_memory),
                job.stepping,
            );
            let cap = crate::pipeline::slabs::covering_cap(
                DEFAULT_MAX_SLABS,
                MAX_VOXELS.min(fits),
                per_slab,
            );
            covering(mesh, &options, goal, cap).map_err(cage_error)?
        }
        None => (
            cage::automatic(mesh, &options).map_err(cage_error)?,
            Vec::new(),
        ),
    };
    crate::pipeline::slabs::warn_short(label, cage.covered, job.coverage, &coverage_tries);
    let slabs = cage.surface.quads.len();
    if VoxelCount::voxels(slabs as u64, job.resolution) > MAX_VOXELS {
        return Err(WeatherJobError::CageTooLarge {
            path: label.to_path_buf(),
            count: VoxelCount::built(slabs, Some(options.target), job.resolution, MAX_VOXELS),
        });
    }
    super::check_memory(job, VoxelCount::voxels(slabs as u64, job.resolution))?;
    let grids = SlabGrids::new(cage.slabs(), &cage.surface.quads, rt, rn);
    lap("cage", &mut stages);
    crate::pipeline::interrupt::check()?;
    let bvh = Bvh::new(&with_maps);
    // The voxelizer's narrow band at half the slabs' voxel edge, sampled at
    // the voxel corners (as `stoneweather slabs --density` does): a few
    // seconds where exact distances and winding numbers at every corner of
    // a sphinx-sized lattice took most of a minute.
    let field = density::SdfField::for_grids(mesh, &grids, 0.5).map_err(|source| {
        WeatherJobError::Field {
            path: label.to_path_buf(),
            source,
        }
    })?;
    let dens = density::density(&grids, |p| field.at(p));
    drop(field);
    let surface = |name| density::surface_map(&grids, &with_maps, &bvh, name, &dens);
    let (wet, dep, salt) = (surface("wetness"), surface("deposit"), surface("salt"));
    let masks = if job.use_mesh_maps {
        mesh_masks(mesh, label, (&grids, &mut with_maps, &bvh), &dens)?
    } else {
        Default::default()
    };
    let mask_sources = Process::ALL
        .iter()
        .zip(&masks)
        .filter(|(_, m)| m.is_some())
        .map(|(p, _)| p.mask_name())
        .collect();
    let inputs = Inputs {
        density: &dens,
        wetness: wet.as_deref(),
        deposit: dep.as_deref(),
        salt: salt.as_deref(),
        masks: std::array::from_fn(|k| masks[k].as_deref()),
        stone: &stone,
        up: mesh.provenance.up_axis.vector(),
    };
    let sim = Simulation::new(
        Lattice::skin_first(&grids, &dens),
        &inputs,
        params,
        job.seed,
    )
    .map_err(|source| WeatherJobError::Sim {
        path: label.to_path_buf(),
        source,
    })?;
    lap("setup", &mut stages);
    crate::pipeline::interrupt::check()?;
    Ok(Prepared {
        grids,
        sim,
        stone: stone.name.clone(),
        cage_coverage: cage.covered,
        coverage_tries,
        cage,
        stages,
        map_sources,
        mask_sources,
    })
}

/// The process masks `mesh` carries, checked, at the surface voxels of
/// the grids (NaN elsewhere); each is also put on `with_maps`, the mesh the
/// BVH was built on, under its lower-case name.
fn mesh_masks(
    mesh: &Mesh,
    label: &Path,
    (grids, with_maps, bvh): (&SlabGrids, &mut Mesh, &Bvh),
    dens: &[Vec<f32>],
) -> Result<[Option<Vec<Vec<f32>>>; 6], WeatherJobError> {
    check_masks(mesh, label)?;
    for p in Process::ALL {
        if let Some(v) = attribute(mesh, p.mask_name()) {
            with_maps
                .attributes
                .insert(p.mask_name().to_string(), v.clone());
        }
    }
    Ok(Process::ALL
        .map(|p| density::surface_map_or(grids, with_maps, bvh, p.mask_name(), dens, f32::NAN)))
}

/// Every process mask the mesh carries ([`crate::sim::masks`]) finite and
/// from 0 to [`MAX_GAIN`], or the error naming the first vertex that is not.
fn check_masks(mesh: &Mesh, label: &Path) -> Result<(), WeatherJobError> {
    for p in Process::ALL {
        let Some(values) = attribute(mesh, p.mask_name()) else {
            continue;
        };
        if let Some((vertex, &value)) = values
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && (0.0..=MAX_GAIN as f32).contains(*v)))
        {
            return Err(WeatherJobError::BadMask {
                path: label.to_path_buf(),
                name: p.mask_name(),
                vertex,
                value,
            });
        }
    }
    Ok(())
}
