//! `stoneweather weather`: the main job, from a mesh to weathered slabs.
//!
//! Stages: read the mesh; exposure maps (wetness, deposit, salt per vertex,
//! [`crate::exposure`]); the automatic cage and its slab grids; density from
//! the signed distance and the maps at the surface voxels; the simulation
//! ([`crate::sim`]) over the years asked; the fields resampled to world
//! space. Writes, each atomically:
//!
//! * `DIR/report.json`: `input`, `stone`, `environment`, `intensity`,
//!   `years`, `steps`, `seed`, `slabs`, `voxels`, `resolution`,
//!   `stage_seconds` per stage, `mass_balance` (relative conservation error
//!   per mineral and external species: solid + dissolved + crust + removed
//!   by erosion, against the initial total plus what the environment brought
//!   and washed off), `eroded_volume` (m³), `surface_area` (m², the area of
//!   the mesh), `mean_recession_mm` (eroded volume over that area) and the
//!   `outputs` (schema: `schemas/weather-report.schema.json`);
//! * the weathered asset ([`crate::pipeline::outputs`], chosen by `outputs`):
//!   `DIR/weathered.vdb` (the world grids of [`crate::volume::world`]),
//!   `weathered.usda` (mesh, material and volume), `weathered.glb`, `.obj`
//!   and `.ply` (the weathered surface with its attributes);
//! * with `checkpoint`, `DIR/checkpoint.swck` ([`crate::sim::checkpoint`]);
//!   `resume` continues from such a file to the total of `years`.

use crate::io::vdb::{write_vdb, VdbError, WriteOptions};
use crate::io::{read_mesh, ReadError};
use crate::mesh::{Bvh, Mesh};
use crate::pipeline::exposure::{maps_for, ExposureJobError};
use crate::pipeline::outputs::{Output, OutputError, Resampler, Weathered, Written};
use crate::pipeline::quarry::{load_stone, QuarryJobError};
use crate::quarry::Stone;
use crate::sim::{Environment, Inputs, Lattice, Params, SimError, Simulation};
use crate::slab::cage::covering::{covering, Try, DEFAULT_MAX_SLABS};
use crate::slab::cage::{self, CageError, CageOptions, Target};
use crate::slab::{density, grid::SlabGrids};
use crate::volume::Grid;
use glam::DVec3;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Most voxels a run may simulate.
pub const MAX_VOXELS: u64 = 50_000_000;
/// Most years a run may simulate.
pub const MAX_YEARS: f64 = 100_000.0;
/// Most epochs a run may write (each is a full set of world grids).
pub const MAX_EPOCHS: u32 = 1000;

/// The defaults of a job, used by [`Job::new`] and by the command line.
pub mod defaults {
    use crate::sim::Environment;
    pub const STONE: &str = "marble";
    pub const ENVIRONMENT: Environment = Environment::Urban;
    pub const YEARS: f64 = 100.0;
    pub const SEED: u64 = 1;
    pub const SLABS: u32 = 300;
    /// Voxels per slab along u and v (and along w unless given).
    pub const RESOLUTION: u32 = 16;
    pub const INTENSITY: f64 = 1.0;
    /// Rays per vertex of the exposure maps.
    pub const RAYS: usize = 32;
}

#[derive(Clone, Debug)]
pub struct Job {
    pub input: PathBuf,
    pub output: PathBuf,
    /// Preset name or stone file.
    pub stone: String,
    pub environment: Environment,
    pub years: f64,
    pub rain_dir: Option<DVec3>,
    pub seed: u64,
    pub slabs: u32,
    /// Grow the cage from `slabs` until it covers at least this fraction of
    /// the surface facing air ([`crate::slab::cage::covering`]; up to
    /// [`DEFAULT_MAX_SLABS`] slabs and [`MAX_VOXELS`] voxels).
    pub coverage: Option<f64>,
    /// Voxels per slab along u and v, and along w.
    pub resolution: [u32; 2],
    pub intensity: f64,
    /// Rays per vertex for the exposure maps.
    pub rays: usize,
    /// Write `DIR/checkpoint.swck` at the end.
    pub checkpoint: bool,
    /// Resume from this checkpoint.
    pub resume: Option<PathBuf>,
    /// Edge of the world grids' voxels, m (`None`: the median slab voxel).
    pub voxel_size: Option<f64>,
    /// Store the world grids as 16-bit halves.
    pub half: bool,
    /// The files to write beside `report.json`.
    pub outputs: Vec<Output>,
    /// Decimate the weathered surface to at most this many triangles.
    pub target_triangles: Option<usize>,
    /// With N > 0, also the states after each of N equal spans of `years`:
    /// `weathered.NNNN.vdb` and time samples in `weathered.usda`.
    pub epochs: u32,
    /// Also pack `weathered.usdz` (the stage and its .vdb files).
    pub usdz: bool,
}

impl Job {
    /// The defaults for a mesh and output directory.
    pub fn new(input: PathBuf, output: PathBuf) -> Job {
        Job {
            input,
            output,
            stone: defaults::STONE.into(),
            environment: defaults::ENVIRONMENT,
            years: defaults::YEARS,
            rain_dir: None,
            seed: defaults::SEED,
            slabs: defaults::SLABS,
            coverage: None,
            resolution: [defaults::RESOLUTION; 2],
            intensity: defaults::INTENSITY,
            rays: defaults::RAYS,
            checkpoint: false,
            resume: None,
            voxel_size: None,
            half: false,
            outputs: Output::ALL.to_vec(),
            target_triangles: None,
            epochs: 0,
            usdz: false,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum WeatherJobError {
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error(transparent)]
    Stone(#[from] QuarryJobError),
    #[error(transparent)]
    Exposure(#[from] ExposureJobError),
    #[error("{}: {source}", path.display())]
    Cage {
        path: PathBuf,
        #[source]
        source: CageError,
    },
    #[error("{0}")]
    Option(String),
    #[error("{}: signed distance field: {source}", path.display())]
    Field {
        path: PathBuf,
        #[source]
        source: crate::voxelize::VoxelizeError,
    },
    #[error("{}: {source}", path.display())]
    Sim {
        path: PathBuf,
        #[source]
        source: SimError,
    },
    #[error("{}: cannot read: {source}", path.display())]
    ReadFile {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Vdb(#[from] VdbError),
    #[error(transparent)]
    MeshWrite(#[from] crate::io::MeshWriteError),
    #[error(transparent)]
    Usdz(#[from] crate::io::usdz::UsdzError),
    #[error("{}: {source}", path.display())]
    Usd {
        path: PathBuf,
        #[source]
        source: crate::io::usda::UsdWriteError,
    },
    #[error("{}: {source}", path.display())]
    Outputs {
        path: PathBuf,
        #[source]
        source: OutputError,
    },
}

/// `report.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub input: PathBuf,
    pub stone: String,
    pub environment: Environment,
    pub intensity: f64,
    pub years: f64,
    pub steps: u64,
    pub seed: u64,
    pub slabs: usize,
    /// The cage's [`cage::Cage::covered`]: the fraction of the surface
    /// facing air inside the slabs, on the samples `stoneweather slabs`
    /// measures its `surface_coverage` on.
    pub cage_coverage: f64,
    /// With `coverage`: every cage built on the way to the goal (slabs,
    /// surface_coverage), the one kept the first that reached it or the one
    /// that covered the most.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub coverage_tries: Vec<Try>,
    pub voxels: u64,
    pub resolution: [u32; 3],
    pub stage_seconds: BTreeMap<&'static str, f64>,
    pub mass_balance: BTreeMap<String, f64>,
    pub eroded_volume: f64,
    pub surface_area: f64,
    pub mean_recession_mm: f64,
    /// Voxel edge of the world grids and the surface, m.
    pub voxel_size: f64,
    /// Vertices and triangles of the weathered surface.
    pub surface_vertices: usize,
    pub surface_triangles: usize,
    /// With `target_triangles`: the triangles before, and the decimation's
    /// geometric error (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decimated_from: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decimation_error: Option<f64>,
    /// With `epochs`: the years of each state written.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub epoch_years: Vec<f64>,
    pub outputs: Vec<Written>,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let worst = self.mass_balance.values().fold(0.0f64, |m, &v| m.max(v));
        write!(
            f,
            "{}: {} years ({}, intensity {}), {} slabs, {} voxels, eroded {:.3e} m³ (mean recession {:.4} mm), worst mass balance {:.1e}, {:.2} s",
            self.input.display(),
            self.years,
            self.environment.name(),
            self.intensity,
            self.slabs,
            self.voxels,
            self.eroded_volume,
            self.mean_recession_mm,
            worst,
            self.stage_seconds.values().sum::<f64>()
        )
    }
}

fn check(job: &Job) -> Result<(), WeatherJobError> {
    let bad = |m: String| Err(WeatherJobError::Option(m));
    if !(job.years.is_finite() && (0.0..=MAX_YEARS).contains(&job.years)) {
        return bad(format!(
            "--years {}: expected a number of years from 0 to {MAX_YEARS}",
            job.years
        ));
    }
    if !(job.intensity.is_finite() && job.intensity > 0.0 && job.intensity <= 1e6) {
        return bad(format!(
            "--intensity {}: expected a positive number up to 1e6 (1 is calibrated)",
            job.intensity
        ));
    }
    let [t, n] = job.resolution;
    if !(2..=256).contains(&t) || !(2..=256).contains(&n) {
        return bad(format!(
            "--resolution {t} (normal {n}): expected 2 to 256 voxels per slab axis"
        ));
    }
    if job.slabs == 0 || job.slabs > cage::MAX_SLABS {
        return bad(format!(
            "--slabs {}: expected 1 to {}",
            job.slabs,
            cage::MAX_SLABS
        ));
    }
    if let Some(g) = job.coverage {
        if !(g > 0.0 && g <= 1.0) {
            return bad(format!(
                "--coverage {g}: expected a fraction of the surface above 0, at most 1"
            ));
        }
    }
    if let Some(h) = job.voxel_size {
        if !(h.is_finite() && h > 0.0) {
            return bad(format!(
                "--voxel-size {h}: expected a positive number of metres"
            ));
        }
    }
    if job.epochs > MAX_EPOCHS {
        return bad(format!(
            "--epochs {}: expected 1 to {MAX_EPOCHS}",
            job.epochs
        ));
    }
    if job.epochs > 0 && job.resume.is_some() {
        return bad(
            "--epochs with --resume: the states before the checkpoint are gone; run the epochs from 0 years"
                .to_string(),
        );
    }
    if job.target_triangles == Some(0) {
        return bad("--target-triangles 0: expected at least 1 triangle".to_string());
    }
    if job.usdz && !job.outputs.contains(&Output::Usd) {
        return bad("--usdz packs weathered.usda: add usd to --outputs".to_string());
    }
    if !(1..=4096).contains(&job.rays) {
        return bad(format!("rays {}: expected 1 to 4096", job.rays));
    }
    Ok(())
}

/// Reads the mesh and runs the job.
pub fn run(job: &Job) -> Result<Report, WeatherJobError> {
    check(job)?;
    let start = Instant::now();
    let mesh = read_mesh(&job.input)?;
    let read = start.elapsed().as_secs_f64();
    let mut report = run_mesh(&mesh, &job.input, job)?;
    report.stage_seconds.insert("read", read);
    Ok(report)
}

/// The slab grids and the simulation of a job, before it runs (for the
/// tests and tools that look inside).
pub struct Prepared {
    pub grids: SlabGrids,
    pub sim: Simulation,
    pub stone: String,
    /// The cage's [`cage::Cage::covered`].
    pub cage_coverage: f64,
    /// With `coverage`: the cages tried ([`crate::slab::cage::covering`]).
    pub coverage_tries: Vec<Try>,
    /// The cage the grids were made from (the demo writes it out).
    pub cage: cage::Cage,
    pub stages: BTreeMap<&'static str, f64>,
}

/// Builds the exposure maps, cage, grids, density and simulation of `job`
/// for `mesh` (`label` names it in errors).
pub fn prepare(mesh: &Mesh, label: &Path, job: &Job) -> Result<Prepared, WeatherJobError> {
    check(job)?;
    let spec = load_stone(&job.stone)?;
    let stone = Stone::new(&spec, job.seed);
    let mut params = Params::new(job.environment);
    params.intensity = job.intensity;
    let mut stages = BTreeMap::new();
    let mut clock = Instant::now();
    let mut lap = |name: &'static str, stages: &mut BTreeMap<&'static str, f64>| {
        stages.insert(name, clock.elapsed().as_secs_f64());
        clock = Instant::now();
    };
    let (maps, _) = maps_for(mesh, job.rain_dir, job.rays, false, label)?;
    let mut with_maps = mesh.clone();
    for (name, values) in maps.named() {
        with_maps
            .attributes
            .insert(name.to_string(), values.clone());
    }
    lap("exposure", &mut stages);
    let options = CageOptions {
        target: Target::Count(job.slabs),
        ..Default::default()
    };
    let cage_error = |source| WeatherJobError::Cage {
        path: label.to_path_buf(),
        source,
    };
    let [rt, rn] = job.resolution;
    let (cage, coverage_tries) = match job.coverage {
        Some(goal) => {
            let per_slab = (rt as u64).pow(2) * rn as u64;
            let cap = crate::pipeline::slabs::covering_cap(DEFAULT_MAX_SLABS, MAX_VOXELS, per_slab);
            covering(mesh, &options, goal, cap).map_err(cage_error)?
        }
        None => (
            cage::automatic(mesh, &options).map_err(cage_error)?,
            Vec::new(),
        ),
    };
    crate::pipeline::slabs::warn_short(label, cage.covered, job.coverage, &coverage_tries);
    let voxels = cage.surface.quads.len() as u64 * (rt as u64).pow(2) * rn as u64;
    if voxels > MAX_VOXELS {
        return Err(WeatherJobError::Option(format!(
            "--slabs {} at --resolution {rt}: {voxels} voxels, more than {MAX_VOXELS}",
            job.slabs
        )));
    }
    let grids = SlabGrids::new(cage.slabs(), &cage.surface.quads, rt, rn);
    lap("cage", &mut stages);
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
    let inputs = Inputs {
        density: &dens,
        wetness: wet.as_deref(),
        deposit: dep.as_deref(),
        salt: salt.as_deref(),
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
    Ok(Prepared {
        grids,
        sim,
        stone: stone.name.clone(),
        cage_coverage: cage.covered,
        coverage_tries,
        cage,
        stages,
    })
}

/// Runs the job on a mesh in memory (`label` names it in errors and the
/// report).
pub fn run_mesh(mesh: &Mesh, label: &Path, job: &Job) -> Result<Report, WeatherJobError> {
    check(job)?;
    // The checkpoint is read first: a missing one fails before the setup.
    let resume = match &job.resume {
        Some(path) => Some(
            std::fs::read(path).map_err(|source| WeatherJobError::ReadFile {
                path: path.clone(),
                source,
            })?,
        ),
        None => None,
    };
    let prepared = prepare(mesh, label, job)?;
    run_prepared(mesh, label, job, prepared, resume.as_deref())
}

/// Runs `job` on `mesh` from what [`prepare`] made of them (the demo writes
/// the cage out first), going on from `resume`, the bytes of `job.resume`'s
/// checkpoint where it has one.
pub fn run_prepared(
    mesh: &Mesh,
    label: &Path,
    job: &Job,
    prepared: Prepared,
    resume: Option<&[u8]>,
) -> Result<Report, WeatherJobError> {
    let Prepared {
        grids,
        mut sim,
        stone,
        cage_coverage,
        coverage_tries,
        cage: _,
        mut stages,
    } = prepared;
    let total = sim.steps_for(job.years);
    if let (Some(bytes), Some(path)) = (resume, &job.resume) {
        sim.resume(bytes).map_err(|source| WeatherJobError::Sim {
            path: path.clone(),
            source,
        })?;
        if sim.state.step > total {
            return Err(WeatherJobError::Option(format!(
                "--resume {}: the checkpoint is at step {}, past the {total} steps of --years {}",
                path.display(),
                sim.state.step,
                job.years
            )));
        }
    }
    std::fs::create_dir_all(&job.output).map_err(|source| WeatherJobError::Write {
        path: job.output.clone(),
        source,
    })?;
    let spec = load_stone(&job.stone)?;
    let stone_model = Stone::new(&spec, job.seed);
    let out_error = |source| WeatherJobError::Outputs {
        path: label.to_path_buf(),
        source,
    };
    let mut seconds = [0.0f64; 3]; // simulate, resample, write
    let mut timed = |k: usize, t: Instant| seconds[k] += t.elapsed().as_secs_f64();
    let t = Instant::now();
    let resampler = Resampler::new(mesh, &grids, &sim, job.voxel_size).map_err(out_error)?;
    timed(1, t);
    let with_vdb = job.outputs.contains(&Output::Vdb);
    let mut outputs = Vec::new();
    let mut history: Vec<Epoch> = Vec::new();
    for k in 0..job.epochs {
        let t = Instant::now();
        let step = total * k as u64 / job.epochs as u64;
        sim.run(step.saturating_sub(sim.state.step));
        timed(0, t);
        let t = Instant::now();
        let state = resampler
            .weathered(&grids, &sim, &stone_model, job.target_triangles)
            .map_err(out_error)?;
        timed(1, t);
        let t = Instant::now();
        let vdb = with_vdb.then(|| epoch_vdb(k));
        if let Some(name) = &vdb {
            outputs.push(write_world(&job.output.join(name), job.half, &state)?);
        }
        timed(2, t);
        history.push(Epoch {
            years: job.years * k as f64 / job.epochs as f64,
            surface: state.surface,
            vdb,
        });
    }
    let t = Instant::now();
    sim.run(total - sim.state.step);
    timed(0, t);
    let t = Instant::now();
    let assets = resampler
        .weathered(&grids, &sim, &stone_model, job.target_triangles)
        .map_err(out_error)?;
    drop(resampler);
    timed(1, t);
    let t = Instant::now();
    if job.epochs > 0 && with_vdb {
        outputs.push(write_world(
            &job.output.join(epoch_vdb(job.epochs)),
            job.half,
            &assets,
        )?);
    }
    let last_vdb = if job.epochs > 0 {
        epoch_vdb(job.epochs)
    } else {
        Output::Vdb.file_name().to_string()
    };
    outputs.extend(write_assets(
        &job.output,
        &job.outputs,
        job.half,
        &assets,
        &history,
        (job.years, &last_vdb),
    )?);
    if job.usdz {
        let package = job.output.join("weathered.usdz");
        let mut files = vec![job.output.join(Output::Usd.file_name())];
        if with_vdb {
            files.extend(
                history
                    .iter()
                    .filter_map(|e| e.vdb.as_ref())
                    .chain(std::iter::once(&last_vdb))
                    .map(|n| job.output.join(n)),
            );
        }
        crate::io::usdz::pack(&package, &job.output, &files)?;
        outputs.push(package);
    }
    if job.checkpoint {
        let path = job.output.join("checkpoint.swck");
        crate::io::write_atomic(&path, &sim.checkpoint()).map_err(|source| {
            WeatherJobError::Write {
                path: path.clone(),
                source,
            }
        })?;
        outputs.push(path);
    }
    timed(2, t);
    for (name, v) in ["simulate", "resample", "write"].into_iter().zip(seconds) {
        stages.insert(name, v);
    }
    let area = mesh.surface_area();
    let report_path = job.output.join("report.json");
    let [rt, rn] = job.resolution;
    let report = Report {
        input: label.to_path_buf(),
        stone,
        environment: job.environment,
        intensity: job.intensity,
        years: job.years,
        steps: total,
        seed: job.seed,
        slabs: grids.slabs.len(),
        cage_coverage,
        coverage_tries,
        voxels: sim.lattice.len() as u64,
        resolution: [rt, rt, rn],
        stage_seconds: stages,
        mass_balance: sim.mass_balance().into_iter().collect(),
        eroded_volume: sim.state.eroded_volume,
        surface_area: area,
        mean_recession_mm: 1e3 * sim.state.eroded_volume / area.max(f64::MIN_POSITIVE),
        voxel_size: assets.world.voxel_size,
        surface_vertices: assets.surface.positions.len(),
        surface_triangles: assets.surface.triangles.len(),
        decimated_from: assets
            .decimation
            .filter(|d| d.after < d.before)
            .map(|d| d.before),
        decimation_error: assets
            .decimation
            .filter(|d| d.after < d.before)
            .map(|d| d.error),
        epoch_years: if job.epochs > 0 {
            history
                .iter()
                .map(|e| e.years)
                .chain(std::iter::once(job.years))
                .collect()
        } else {
            Vec::new()
        },
        outputs: outputs
            .into_iter()
            .map(|path| Written {
                bytes: std::fs::metadata(&path).map_or(0, |m| m.len()),
                path,
            })
            .collect(),
    };
    let json = serde_json::to_vec_pretty(&report).map_err(|e| WeatherJobError::Write {
        path: report_path.clone(),
        source: std::io::Error::other(e),
    })?;
    crate::io::write_atomic(&report_path, &json).map_err(|source| WeatherJobError::Write {
        path: report_path,
        source,
    })?;
    Ok(report)
}

/// An earlier state of a job with epochs: its time, surface and `.vdb`.
pub struct Epoch {
    pub years: f64,
    pub surface: Mesh,
    /// The file name of its grids beside the stage, where written.
    pub vdb: Option<String>,
}

/// `weathered.NNNN.vdb`, the grids of epoch `k`.
pub fn epoch_vdb(k: u32) -> String {
    format!("weathered.{k:04}.vdb")
}

/// Writes the world grids of `assets` to `path` atomically.
fn write_world(path: &Path, half: bool, assets: &Weathered) -> Result<PathBuf, WeatherJobError> {
    let grids: Vec<Grid> = assets.world.grids().into_iter().cloned().collect();
    let options = WriteOptions {
        half,
        ..WriteOptions::default()
    };
    write_vdb(path, &grids, &options)?;
    Ok(path.to_path_buf())
}

/// Writes the `outputs` of `assets` into `dir`, each atomically; returns
/// their paths. `history` are the earlier states of a job with epochs, and
/// `last` the time of `assets` and the `.vdb` the stage names for it.
pub fn write_assets(
    dir: &Path,
    outputs: &[Output],
    half: bool,
    assets: &Weathered,
    history: &[Epoch],
    last: (f64, &str),
) -> Result<Vec<PathBuf>, WeatherJobError> {
    let mut written = Vec::new();
    let mut list = outputs.to_vec();
    list.sort();
    list.dedup();
    for o in list {
        let path = dir.join(o.file_name());
        match o {
            Output::Vdb => {
                write_world(&path, half, assets)?;
            }
            Output::Ply => crate::io::ply_write::write_surface(&path, &assets.surface)?,
            Output::Glb => crate::io::gltf_write::write(&path, &assets.surface)?,
            Output::Obj => crate::io::obj_write::write(&path, &assets.surface)?,
            Output::Usd => {
                let stage = weathered_stage(assets, outputs.contains(&Output::Vdb), history, last);
                crate::io::usda::weathered::write_stage(&path, &stage).map_err(|source| {
                    WeatherJobError::Usd {
                        path: path.clone(),
                        source,
                    }
                })?;
            }
        }
        written.push(path);
    }
    Ok(written)
}

/// The USD stage of `assets`: the surface, and with `with_volume` a Volume
/// whose fields are every grid of `weathered.vdb` (`density` and `Cd` also
/// as `field:color`, the name Cycles' Hydra delegate binds). With a
/// `history` of earlier epochs, the surfaces and `.vdb` paths are time
/// samples in years, `last` giving the time and `.vdb` of `assets`.
pub fn weathered_stage<'a>(
    assets: &'a Weathered,
    with_volume: bool,
    history: &'a [Epoch],
    last: (f64, &str),
) -> crate::io::usda::weathered::WeatheredStage<'a> {
    use crate::io::usda::weathered::{SurfaceEpoch, VolumeField, WeatheredStage};
    use crate::volume::{GridClass, GridData};
    let mut fields = Vec::new();
    if with_volume {
        for g in assets.world.grids() {
            let data_type = match g.data {
                GridData::Float(_) => "float",
                GridData::Vec3(_) => "float3",
            };
            let class = match g.class {
                GridClass::LevelSet => Some("levelSet".to_string()),
                GridClass::FogVolume => Some("fogVolume".to_string()),
                _ => None,
            };
            fields.push(VolumeField {
                name: g.name.clone(),
                grid: g.name.clone(),
                data_type: data_type.into(),
                class: class.clone(),
            });
            if g.name == "Cd" {
                fields.push(VolumeField {
                    name: "color".into(),
                    grid: g.name.clone(),
                    data_type: data_type.into(),
                    class,
                });
            }
        }
    }
    let mut epochs: Vec<SurfaceEpoch> = history
        .iter()
        .map(|e| SurfaceEpoch {
            time: e.years,
            mesh: &e.surface,
        })
        .collect();
    epochs.push(SurfaceEpoch {
        time: if history.is_empty() { 0.0 } else { last.0 },
        mesh: &assets.surface,
    });
    let vdb_files = if !with_volume {
        Vec::new()
    } else if history.is_empty() {
        vec![(0.0, last.1.to_string())]
    } else {
        history
            .iter()
            .filter_map(|e| e.vdb.clone().map(|v| (e.years, v)))
            .chain(std::iter::once((last.0, last.1.to_string())))
            .collect()
    };
    WeatheredStage {
        epochs,
        vdb_files,
        fields,
        up_axis: assets.surface.provenance.up_axis,
        meters_per_unit: assets.surface.provenance.meters_per_unit,
    }
}
