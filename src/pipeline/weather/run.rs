//! The simulation of a prepared job over its years and epochs, then its
//! outputs and report.

use super::assets::{epoch_vdb, write_assets, write_world, Epoch};
use super::{Job, Prepared, Report, WeatherJobError};
use crate::mesh::Mesh;
use crate::pipeline::outputs::{Output, OutputError, Resampler, Weathered, Written};
use crate::pipeline::quarry::load_stone;
use crate::quarry::Stone;
use crate::sim::Simulation;
use crate::slab::grid::SlabGrids;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Runs `job` on `mesh` from what [`super::prepare`] made of them (the demo
/// writes the cage out first), going on from `resume`, the bytes of
/// `job.resume`'s checkpoint where it has one.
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
        map_sources,
        mask_sources,
    } = prepared;
    let total = sim.steps_for(job.years);
    resume_from(&mut sim, job, resume, total)?;
    std::fs::create_dir_all(&job.output).map_err(|source| WeatherJobError::Write {
        path: job.output.clone(),
        source,
    })?;
    let spec = load_stone(&job.stone)?;
    let stone_model = Stone::new(&spec, job.seed);
    let out_error = |source: OutputError| WeatherJobError::Outputs {
        path: label.to_path_buf(),
        source,
    };
    let mut clock = Clock::default();
    let t = Instant::now();
    let resampler = Resampler::new(mesh, &grids, &sim, job.voxel_size).map_err(out_error)?;
    clock.add(Clock::RESAMPLE, t);
    let run = Run {
        job,
        grids: &grids,
        stone: &stone_model,
        resampler: &resampler,
        label,
    };
    let (history, mut outputs) = run.epochs(&mut sim, total, &mut clock)?;
    let t = Instant::now();
    advance(&mut sim, total, total, job)?;
    clock.add(Clock::SIMULATE, t);
    let t = Instant::now();
    let assets = run.weathered(&sim)?;
    drop(resampler);
    clock.add(Clock::RESAMPLE, t);
    let t = Instant::now();
    outputs.extend(write_final(job, &sim, &assets, &history)?);
    clock.add(Clock::WRITE, t);
    for (name, v) in ["simulate", "resample", "write"]
        .into_iter()
        .zip(clock.seconds)
    {
        stages.insert(name, v);
    }
    let area = mesh.surface_area();
    let [rt, rn] = job.resolution;
    let diagonal = mesh.bounds().map_or(0.0, |(lo, hi)| (hi - lo).length());
    let cage_depth = job.depth.meters(diagonal);
    let [through, shallow] = eroded_through(label, mesh, &sim, cage_depth, job);
    let report = Report {
        input: label.to_path_buf(),
        stone,
        environment: job.environment,
        intensity: job.intensity,
        gains: (job.gains != crate::sim::Gains::default()).then_some(job.gains),
        maps: map_sources.iter().any(|&s| s != "computed").then(|| {
            crate::exposure::MAP_NAMES
                .into_iter()
                .zip(map_sources)
                .collect()
        }),
        masks: (!mask_sources.is_empty()).then_some(mask_sources),
        years: job.years,
        steps: total,
        seed: job.seed,
        slabs: grids.slabs.len(),
        cage_coverage,
        coverage_tries,
        voxels: sim.lattice.len() as u64,
        resolution: [rt, rt, rn],
        stepping: job.stepping,
        substeps: job.substeps_taken(),
        stage_seconds: stages,
        mass_balance: sim.mass_balance().into_iter().collect(),
        eroded_volume: sim.state.eroded_volume,
        surface_area: area,
        mean_recession_mm: 1e3 * sim.state.eroded_volume / area.max(f64::MIN_POSITIVE),
        cage_depth,
        eroded_through: through,
        eroded_through_shallow: shallow,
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
    write_report(&job.output.join("report.json"), &report)?;
    Ok(report)
}

/// The share of stone columns eroded through to the cage's inner shell
/// above which a run warns: there the weathered surface takes the cage's
/// shape.
pub const THROUGH_WARNING: f64 = 0.01;

/// How far the erosion reached through the cage of `depth` m around
/// `mesh`: the share of the stone columns eroded through to its inner
/// shell, and the share (of all the stone columns) eroded through where
/// that shell lies less than half `depth` below the surface, where the cage
/// narrows around a part thinner than it (an ear, a crease) and a deeper
/// `--depth` does not reach. Warns, naming `label`, above
/// [`THROUGH_WARNING`].
fn eroded_through(label: &Path, mesh: &Mesh, sim: &Simulation, depth: f64, job: &Job) -> [f64; 2] {
    let through = sim.eroded_through();
    if through.through.is_empty() {
        return [0.0; 2];
    }
    let bvh = crate::mesh::Bvh::new(mesh);
    let shallow = through
        .through
        .iter()
        .filter(|&&a| {
            bvh.closest(sim.lattice.center[a as usize])
                .is_some_and(|h| h.distance < 0.5 * depth)
        })
        .count();
    let share = through.share();
    let shallow_share = shallow as f64 / through.columns.max(1) as f64;
    if share > THROUGH_WARNING {
        tracing::warn!(
            "{}: the erosion reached the cage's inner shell in {:.1} % of the stone columns \
             ({} of {}), where the weathered surface takes the cage's shape: a deeper --depth \
             than {} keeps it inside where the cage is that deep; in {shallow} of them the \
             shell lies less than half as deep, the cage narrowed around a thinner part",
            label.display(),
            100.0 * share,
            through.through.len(),
            through.columns,
            job.depth
        );
    }
    [share, shallow_share]
}

/// Runs `sim` on to step `to` (of the job's `total`) in spans of at most a
/// simulated year: after each it writes the periodic checkpoint when one is
/// due (`--checkpoint-every`), logs the progress at info level at least
/// every [`PROGRESS_SECONDS`], and stops when a signal asks it to, writing a
/// final checkpoint first when the job keeps one. A run in spans gives the
/// same state, to the bit, as one run of all the steps.
fn advance(sim: &mut Simulation, to: u64, total: u64, job: &Job) -> Result<(), WeatherJobError> {
    let year = sim.steps_for(1.0).clamp(1, 64);
    let every = job.checkpoint_every.map(|y| sim.steps_for(y).max(1));
    let span = every.map_or(year, |e| e.min(year));
    let mut logged = Instant::now();
    let from = sim.state.step;
    sim.run_spans(to.saturating_sub(from), span, |sim| {
        let step = sim.state.step;
        if step > from {
            if every.is_some_and(|e| step.is_multiple_of(e) && step < total) {
                write_checkpoint(job, sim)?;
            }
            if logged.elapsed().as_secs_f64() >= PROGRESS_SECONDS {
                logged = Instant::now();
                tracing::info!(
                    "simulated {:.1} of {} years (step {step} of {total})",
                    job.years * step as f64 / total.max(1) as f64,
                    crate::num::Num(job.years),
                );
            }
        }
        if step < to {
            crate::pipeline::interrupt::check().or_else(|e| {
                if job.checkpoint || job.checkpoint_every.is_some() {
                    write_checkpoint(job, sim)?;
                }
                Err(WeatherJobError::from(e))
            })?;
        }
        Ok(())
    })
}

/// The most seconds between two progress lines of a run.
pub const PROGRESS_SECONDS: f64 = 5.0;

/// Writes `DIR/checkpoint.swck` of `sim`'s state, atomically.
fn write_checkpoint(job: &Job, sim: &Simulation) -> Result<PathBuf, WeatherJobError> {
    let path = job.output.join("checkpoint.swck");
    let bytes = sim.checkpoint_of(&super::resume::job_text(job));
    crate::io::write_atomic(&path, &bytes).map_err(|source| WeatherJobError::Write {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

/// Seconds spent simulating, resampling and writing.
#[derive(Default)]
struct Clock {
    seconds: [f64; 3],
}

impl Clock {
    const SIMULATE: usize = 0;
    const RESAMPLE: usize = 1;
    const WRITE: usize = 2;

    fn add(&mut self, stage: usize, since: Instant) {
        self.seconds[stage] += since.elapsed().as_secs_f64();
    }
}

/// What the epochs and the final state are resampled with.
struct Run<'a> {
    job: &'a Job,
    grids: &'a SlabGrids,
    stone: &'a Stone,
    resampler: &'a Resampler<'a>,
    label: &'a Path,
}

impl Run<'_> {
    /// The weathered asset of `sim`'s current state.
    fn weathered(&self, sim: &Simulation) -> Result<Weathered, WeatherJobError> {
        self.resampler
            .weathered(self.grids, sim, self.stone, self.job.target_triangles)
            .map_err(|source| WeatherJobError::Outputs {
                path: self.label.to_path_buf(),
                source,
            })
    }

    /// Runs `sim` through the job's epochs (none without `epochs`), writing
    /// each epoch's grids as it goes; returns the epochs and the files.
    fn epochs(
        &self,
        sim: &mut Simulation,
        total: u64,
        clock: &mut Clock,
    ) -> Result<(Vec<Epoch>, Vec<PathBuf>), WeatherJobError> {
        let job = self.job;
        let with_vdb = job.outputs.contains(&Output::Vdb);
        let mut outputs = Vec::new();
        let mut history: Vec<Epoch> = Vec::new();
        for k in 0..job.epochs {
            let t = Instant::now();
            let step = total * k as u64 / job.epochs as u64;
            advance(sim, step, total, job)?;
            clock.add(Clock::SIMULATE, t);
            let t = Instant::now();
            let state = self.weathered(sim)?;
            clock.add(Clock::RESAMPLE, t);
            let t = Instant::now();
            let vdb = with_vdb.then(|| epoch_vdb(k));
            if let Some(name) = &vdb {
                outputs.push(write_world(&job.output.join(name), job.half, &state)?);
            }
            clock.add(Clock::WRITE, t);
            history.push(Epoch {
                years: job.years * k as f64 / job.epochs as f64,
                surface: state.surface,
                vdb,
            });
        }
        Ok((history, outputs))
    }
}

/// Restores `sim` from the checkpoint bytes `resume` (of `job.resume`),
/// where the job resumes ([`super::resume::resume`]).
fn resume_from(
    sim: &mut Simulation,
    job: &Job,
    resume: Option<&[u8]>,
    total: u64,
) -> Result<(), WeatherJobError> {
    match (resume, &job.resume) {
        (Some(bytes), Some(path)) => super::resume::resume(sim, job, path, bytes, total),
        _ => Ok(()),
    }
}

/// Writes the final state: its grids as the last epoch, the asset files,
/// the `.usdz` package and the checkpoint, as the job asks.
fn write_final(
    job: &Job,
    sim: &Simulation,
    assets: &Weathered,
    history: &[Epoch],
) -> Result<Vec<PathBuf>, WeatherJobError> {
    let with_vdb = job.outputs.contains(&Output::Vdb);
    let mut outputs = Vec::new();
    if job.epochs > 0 && with_vdb {
        outputs.push(write_world(
            &job.output.join(epoch_vdb(job.epochs)),
            job.half,
            assets,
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
        assets,
        history,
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
    if job.checkpoint || job.checkpoint_every.is_some() {
        outputs.push(write_checkpoint(job, sim)?);
    } else {
        remove_stale_checkpoint(job)?;
    }
    Ok(outputs)
}

/// Removes a `DIR/checkpoint.swck` left by an earlier run (the one a
/// resumed run started from, say) when this job keeps none: beside the new
/// report it would pass for this run's final state.
fn remove_stale_checkpoint(job: &Job) -> Result<(), WeatherJobError> {
    let path = job.output.join("checkpoint.swck");
    match std::fs::symlink_metadata(&path) {
        Ok(m) if m.is_file() => {
            std::fs::remove_file(&path).map_err(|source| WeatherJobError::Write {
                path: path.clone(),
                source,
            })?;
            tracing::info!(
                "{}: removed the earlier checkpoint (this run keeps none; --checkpoint keeps one)",
                path.display()
            );
            Ok(())
        }
        _ => Ok(()),
    }
}

/// Writes `report` as pretty JSON to `path`, atomically.
fn write_report(path: &Path, report: &Report) -> Result<(), WeatherJobError> {
    let json = serde_json::to_vec_pretty(report).map_err(|e| WeatherJobError::Write {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    })?;
    crate::io::write_atomic(path, &json).map_err(|source| WeatherJobError::Write {
        path: path.to_path_buf(),
        source,
    })
}
