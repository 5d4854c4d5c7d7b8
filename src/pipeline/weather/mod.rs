//! `stoneweather weather`: the main job, from a mesh to weathered slabs.
//!
//! Stages: read the mesh; exposure maps (wetness, deposit, salt per vertex,
//! [`crate::exposure`], or the mesh's own with `use_mesh_maps`); the automatic cage and its slab grids; density from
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
//!   the mesh), `mean_recession_mm` (eroded volume over that area),
//!   `cage_depth` (m, the cage's inner depth, `depth`), `eroded_through`
//!   (the share of stone columns eroded through to the cage's inner shell,
//!   [`crate::sim::Simulation::eroded_through`]; over
//!   1 % the run warns), `eroded_through_shallow` (the
//!   share eroded through where the cage narrowed around a thinner part)
//!   and the `outputs`; with `gains` other than 1, the `gains`, and with
//!   `use_mesh_maps` on a mesh that carries maps, where each map came from
//!   as `maps` (schema: `schemas/weather-report.schema.json`);
//! * the weathered asset ([`crate::pipeline::outputs`], chosen by `outputs`):
//!   `DIR/weathered.vdb` (the world grids of `crate::volume::world`),
//!   `weathered.usda` (mesh, material and volume), `weathered.glb`, `.obj`
//!   and `.ply` (the weathered surface with its attributes);
//! * with `checkpoint`, `DIR/checkpoint.swck` ([`crate::sim::checkpoint`]);
//!   `resume` continues from such a file to the total of `years`.

mod assets;
mod prepare;
mod report;
mod resume;
mod run;

pub use assets::{epoch_vdb, weathered_stage, write_assets, Epoch};
pub use prepare::{prepare, Prepared};
pub use report::Report;
pub(crate) use run::run_prepared;

use crate::io::vdb::VdbError;
use crate::io::{read_mesh, ReadError};
use crate::mesh::Mesh;
use crate::num::{Count, Num};
use crate::pipeline::exposure::ExposureJobError;
use crate::pipeline::limits::{self, VoxelCount};
use crate::pipeline::outputs::{Output, OutputError};
use crate::pipeline::quarry::QuarryJobError;
use crate::sim::Gains;
use crate::sim::{Environment, SimError, Stepping};
use crate::slab::cage::CageError;
use glam::DVec3;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Most voxels a run may simulate.
pub const MAX_VOXELS: u64 = 50_000_000;
/// Most years a run may simulate.
pub const MAX_YEARS: f64 = 100_000.0;
/// Most epochs a run may write (each is a full set of world grids).
pub const MAX_EPOCHS: u32 = 1000;
/// Most sub-steps a step may take (`--substeps`).
pub const MAX_SUBSTEPS: u32 = 64;

/// The defaults of a job, used by [`Job::new`] and by the command line.
pub mod defaults {
    use crate::sim::{Environment, Stepping};
    pub const STONE: &str = "marble";
    pub const ENVIRONMENT: Environment = Environment::Urban;
    pub const YEARS: f64 = 100.0;
    pub const SEED: u64 = 1;
    pub use crate::slab::cage::DEFAULT_DEPTH as DEPTH;
    pub use crate::slab::cage::DEFAULT_SLABS as SLABS;
    /// Voxels per slab along u and v (and along w unless given).
    pub const RESOLUTION: u32 = 16;
    pub const INTENSITY: f64 = 1.0;
    /// How the sub-steps are taken (their count: [`Stepping::default_substeps`]).
    pub const STEPPING: Stepping = Stepping::Explicit;
    /// Rays per vertex of the exposure maps.
    pub const RAYS: usize = 32;
    /// The files written beside report.json, as `--outputs` lists them.
    pub const OUTPUTS: &str = "vdb,usd,glb,obj,ply";

    /// [`OUTPUTS`] parsed.
    pub fn outputs() -> Vec<crate::pipeline::outputs::Output> {
        OUTPUTS
            .split(',')
            .filter_map(crate::pipeline::outputs::Output::parse)
            .collect()
    }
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
    /// the surface facing air (`crate::slab::cage::covering`; up to
    /// [`DEFAULT_MAX_SLABS`](crate::slab::cage::covering::DEFAULT_MAX_SLABS) slabs and [`MAX_VOXELS`] voxels).
    pub coverage: Option<f64>,
    /// Voxels per slab along u and v, and along w.
    pub resolution: [u32; 2],
    /// The cage's inner depth below the surface
    /// ([`CageOptions::depth`](crate::slab::cage::CageOptions::depth)): the
    /// deepest the erosion can reach.
    pub depth: crate::slab::cage::Length,
    pub intensity: f64,
    /// Per-process gains on top of the intensity.
    pub gains: Gains,
    /// How the sub-steps of moisture and transport are taken.
    pub stepping: Stepping,
    /// Sub-steps a step takes (explicit: at most; implicit: exactly), 1 to
    /// [`MAX_SUBSTEPS`]; `None`: [`Stepping::default_substeps`].
    pub substeps: Option<u32>,
    /// Rays per vertex for the exposure maps.
    pub rays: usize,
    /// Take wetness, deposit and salt from the mesh's vertex attributes
    /// (PLY properties, USD primvars, glTF `_NAME` attributes) where it has
    /// them, as `stoneweather exposure --use-mesh-maps` does.
    pub use_mesh_maps: bool,
    /// Write `DIR/checkpoint.swck` at the end (and when a signal stops the
    /// run).
    pub checkpoint: bool,
    /// Also write it every this many simulated years, atomically (implies
    /// `checkpoint`).
    pub checkpoint_every: Option<f64>,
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
    /// The most memory the run may take, GiB (`None`: the machine's
    /// physical memory); see [`crate::pipeline::memory`].
    pub max_memory: Option<f64>,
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
            depth: defaults::DEPTH,
            intensity: defaults::INTENSITY,
            gains: Gains::default(),
            stepping: defaults::STEPPING,
            substeps: None,
            use_mesh_maps: false,
            rays: defaults::RAYS,
            checkpoint: false,
            checkpoint_every: None,
            resume: None,
            voxel_size: None,
            half: false,
            outputs: defaults::outputs(),
            target_triangles: None,
            epochs: 0,
            usdz: false,
            max_memory: None,
        }
    }

    /// The sub-steps a step takes: [`Job::substeps`], or the stepping's
    /// default.
    pub fn substeps_taken(&self) -> u32 {
        self.substeps
            .unwrap_or_else(|| self.stepping.default_substeps())
    }
}

#[derive(Debug, thiserror::Error)]
pub enum WeatherJobError {
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error(transparent)]
    Interrupted(#[from] crate::pipeline::interrupt::Interrupted),
    #[error(transparent)]
    OutputRefused(#[from] crate::io::paths::OutputRefused),
    #[error(transparent)]
    Stone(#[from] QuarryJobError),
    #[error(transparent)]
    Exposure(#[from] ExposureJobError),
    /// A process mask ([`crate::sim::masks`]) out of its range.
    #[error("{}: vertex attribute {name:?}: vertex {vertex} has {}, expected a value from 0 to {}", path.display(), crate::num::Num(f64::from(*value)), crate::num::Num(crate::sim::gains::MAX_GAIN))]
    BadMask {
        path: PathBuf,
        name: &'static str,
        vertex: usize,
        value: f32,
    },
    #[error("{}: {source}", path.display())]
    Cage {
        path: PathBuf,
        #[source]
        source: CageError,
    },
    /// The cage built for the mesh at `path` holds more than [`MAX_VOXELS`].
    #[error("{}: {count}", path.display())]
    CageTooLarge { path: PathBuf, count: VoxelCount },
    #[error(transparent)]
    Option(#[from] OptionError),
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

/// A job option out of its range, or options that do not go together.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OptionError {
    /// `option` was given `value`; `expected` says what it takes.
    #[error("{option} {value}: expected {expected}")]
    Range {
        option: &'static str,
        value: String,
        expected: String,
    },
    /// Options that do not go together, or one that needs another.
    #[error("{0}")]
    Conflict(&'static str),
    /// A `--gain` out of its range.
    #[error("--gain {0}")]
    Gain(#[source] crate::sim::GainError),
    /// The cage and resolution ask for more voxels than a run may hold.
    #[error(transparent)]
    TooManyVoxels(VoxelCount),
    /// The run's estimated peak memory is over the limit.
    #[error("--slabs {slabs} at --resolution {resolution}: {} voxels need about {needed} of memory{under}, more than the {limit} {of}", Count(*voxels))]
    TooMuchMemory {
        slabs: u32,
        resolution: u32,
        voxels: u64,
        needed: String,
        /// `""`, or the stepping that needs more than the default's memory.
        under: &'static str,
        limit: String,
        of: &'static str,
    },
    /// A checkpoint from further into the run than the job goes: it is at
    /// `at` simulated years.
    #[error("--resume {}: the checkpoint is at {} simulated years, past --years {}", path.display(), Num(*at), Num(*years))]
    ResumePastEnd { path: PathBuf, at: f64, years: f64 },
    /// A checkpoint made by another job: the options that differ, each as
    /// the checkpoint had it and as this run has it (none where only the
    /// mesh or the stone file's contents differ).
    #[error("--resume {}: {}", path.display(), resume::mismatch(differences))]
    ResumeMismatch {
        path: PathBuf,
        differences: Vec<(String, String)>,
    },
}

impl From<limits::RangeError> for OptionError {
    fn from(e: limits::RangeError) -> OptionError {
        OptionError::Range {
            option: e.option,
            value: e.value,
            expected: e.expected,
        }
    }
}

impl From<limits::RangeError> for WeatherJobError {
    fn from(e: limits::RangeError) -> WeatherJobError {
        WeatherJobError::Option(e.into())
    }
}

fn check(job: &Job) -> Result<(), WeatherJobError> {
    let range = |option: &'static str, value: String, expected: String| {
        Err(OptionError::Range {
            option,
            value,
            expected,
        }
        .into())
    };
    if !(job.years.is_finite() && (0.0..=MAX_YEARS).contains(&job.years)) {
        return range(
            "--years",
            Num(job.years).to_string(),
            format!("a number of years from 0 to {}", Num(MAX_YEARS)),
        );
    }
    if let Some(every) = job.checkpoint_every {
        if !(every.is_finite() && every > 0.0 && every <= MAX_YEARS) {
            return range(
                "--checkpoint-every",
                Num(every).to_string(),
                format!("a positive number of years up to {}", Num(MAX_YEARS)),
            );
        }
    }
    if !(job.intensity.is_finite() && job.intensity > 0.0 && job.intensity <= 1e6) {
        return range(
            "--intensity",
            Num(job.intensity).to_string(),
            "a positive number up to 1e6 (1 is calibrated)".into(),
        );
    }
    limits::check_resolutions(job.resolution)?;
    limits::check_slabs("--slabs", job.slabs)?;
    // The cage builds at least about the slabs asked for: refuse a job
    // whose asked-for slabs alone hold too many voxels before building it.
    let voxels = VoxelCount::asked(job.slabs, job.resolution, MAX_VOXELS);
    if voxels.total > MAX_VOXELS {
        return Err(OptionError::TooManyVoxels(voxels).into());
    }
    if let Some(g) = job.max_memory {
        if !(g.is_finite() && g > 0.0 && g <= 1e6) {
            return range(
                "--max-memory",
                Num(g).to_string(),
                "a positive number of GiB up to 1e6".into(),
            );
        }
    }
    check_memory(job, voxels.total)?;
    if let Some(g) = job.coverage {
        if !(g > 0.0 && g <= 1.0) {
            return range(
                "--coverage",
                Num(g).to_string(),
                "a fraction of the surface above 0, at most 1".into(),
            );
        }
    }
    if let Some(h) = job.voxel_size {
        if !(h.is_finite() && h > 0.0) {
            return range(
                "--voxel-size",
                Num(h).to_string(),
                "a positive number of meters".into(),
            );
        }
    }
    if job.epochs > MAX_EPOCHS {
        return range(
            "--epochs",
            job.epochs.to_string(),
            format!("1 to {MAX_EPOCHS}"),
        );
    }
    if job.target_triangles == Some(0) {
        return range(
            "--target-triangles",
            "0".into(),
            "at least 1 triangle".into(),
        );
    }
    if let Err(e) = job.gains.check() {
        return Err(OptionError::Gain(e).into());
    }
    if let Some(n) = job.substeps {
        if !(1..=MAX_SUBSTEPS).contains(&n) {
            return range("--substeps", n.to_string(), format!("1 to {MAX_SUBSTEPS}"));
        }
    }
    if !(1..=4096).contains(&job.rays) {
        return range("rays", job.rays.to_string(), "1 to 4096".into());
    }
    let conflict = |why: &'static str| Err(OptionError::Conflict(why).into());
    if job.epochs > 0 && job.resume.is_some() {
        return conflict(
            "--epochs with --resume: the states before the checkpoint are gone; run the epochs from 0 years",
        );
    }
    if job.usdz && !job.outputs.contains(&Output::Usd) {
        return conflict("--usdz packs weathered.usda: add usd to --outputs");
    }
    Ok(())
}

/// Refuses a job whose `voxels` slab voxels would take more memory than
/// its limit ([`crate::pipeline::memory`]).
pub(super) fn check_memory(job: &Job, voxels: u64) -> Result<(), OptionError> {
    let limit = crate::pipeline::memory::limit(job.max_memory);
    if voxels <= crate::pipeline::memory::weather_voxels(limit, job.stepping) {
        return Ok(());
    }
    let bytes = voxels.saturating_mul(crate::pipeline::memory::weather_bytes_per_voxel(
        job.stepping,
    ));
    Err(OptionError::TooMuchMemory {
        slabs: job.slabs,
        resolution: job.resolution[0],
        voxels,
        needed: crate::pipeline::memory::gib(bytes),
        under: match job.stepping {
            Stepping::Explicit => "",
            Stepping::Implicit => " with --stepping implicit",
        },
        limit: crate::pipeline::memory::gib(limit),
        of: if job.max_memory.is_some() {
            "--max-memory"
        } else {
            "machine's physical memory (--max-memory sets another limit)"
        },
    })
}

/// The files of `DIR` a job may replace: the outputs, `report.json` and
/// the checkpoint.
fn written_names(job: &Job) -> impl Iterator<Item = &'static str> + '_ {
    job.outputs.iter().map(|o| o.file_name()).chain([
        "report.json",
        "checkpoint.swck",
        "weathered.usdz",
    ])
}

/// Reads the mesh and runs the job.
pub fn run(job: &Job) -> Result<Report, WeatherJobError> {
    check(job)?;
    for name in written_names(job) {
        crate::io::paths::check_output_in(&job.input, &job.output, name)?;
    }
    let start = Instant::now();
    let mesh = read_mesh(&job.input)?;
    let read = start.elapsed().as_secs_f64();
    let mut report = run_mesh(&mesh, &job.input, job)?;
    report.stage_seconds.insert("read", read);
    Ok(report)
}

/// Runs the job on a mesh in memory (`label` names it in errors and the
/// report).
pub fn run_mesh(mesh: &Mesh, label: &Path, job: &Job) -> Result<Report, WeatherJobError> {
    check(job)?;
    // -o is a folder: a file there is refused before any work.
    if std::fs::metadata(&job.output).is_ok_and(|m| !m.is_dir()) {
        return Err(WeatherJobError::Write {
            path: job.output.clone(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "not a folder: -o names the folder the job writes into",
            ),
        });
    }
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
    if let (Some(bytes), Some(path)) = (&resume, &job.resume) {
        resume::check_early(job, path, bytes)?;
    }
    let prepared = prepare(mesh, label, job)?;
    run_prepared(mesh, label, job, prepared, resume.as_deref())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_outputs_are_every_output_once() {
        assert_eq!(defaults::outputs(), Output::ALL.to_vec());
    }
}
