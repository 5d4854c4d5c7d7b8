//! `stoneweather slabs`: the cage of slabs around a mesh (automatic, or an
//! artist's quad mesh extruded), written so that a person can look at it
//! (outer shell, inner shell and the walls between slabs), with its measures.

use crate::io::cage::{read_quads, write_cage, CageWriteError, Marks, Part};
use crate::io::{read_mesh, ReadError};
use crate::mesh::UpAxis;
use crate::num::Num;
use crate::pipeline::limits::{self, RangeError, VoxelCount};
use crate::slab::cage::covering::{check_goal, covering_with, Try};
use crate::slab::cage::{
    self, Cage, CageError, CageOptions, CoverSamples, Length, QuadMesh, Relaxation, Target,
};
use crate::slab::index::{self, SlabIndex};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeSet;
use std::fmt;
use std::path::PathBuf;
use std::time::Instant;

/// The command's defaults, one definition for the CLI and the library.
pub mod defaults {
    pub use crate::slab::cage::covering::DEFAULT_MAX_SLABS as MAX_SLABS;
    pub use crate::slab::cage::{
        DEFAULT_DEPTH as DEPTH, DEFAULT_MARGIN as MARGIN, DEFAULT_SLABS as SLABS,
    };
    /// Voxels per slab along u and v (and along w unless given).
    pub const RESOLUTION: u32 = 32;
}

/// Most voxels the grids of one cage may have (about 2 GB of f32 fields).
pub const MAX_VOXELS: u64 = 500_000_000;

#[derive(Clone, Debug)]
pub struct Job {
    pub input: PathBuf,
    pub output: PathBuf,
    pub target: Target,
    pub depth: Length,
    pub margin: Length,
    /// Voxels per slab along u and v, and along w.
    pub resolution: [u32; 2],
    pub cage: Option<PathBuf>,
    /// Also fill every slab's grid with density from the signed distance.
    pub density: bool,
    /// Rounds of relaxation of the automatic cage's inner ends
    /// (`crate::slab::cage::inner`; 0 for none; `None`, the default, for
    /// [`crate::slab::cage::Relaxation::Auto`]).
    pub relax_columns: Option<u32>,
    /// Build the automatic cage again with twice the slabs until it covers
    /// at least this fraction of the surface facing air
    /// (`crate::slab::cage::covering`), no cage over `max_slabs` (nor
    /// over [`MAX_VOXELS`] voxels at `resolution`).
    pub coverage: Option<f64>,
    pub max_slabs: u32,
}

#[derive(Debug, thiserror::Error)]
pub enum SlabsJobError {
    #[error(transparent)]
    OutputRefused(#[from] crate::io::paths::OutputRefused),
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error("{}: {source}", path.display())]
    Cage {
        path: PathBuf,
        #[source]
        source: CageError,
    },
    #[error("{}: signed distance field for the density: {source}", path.display())]
    Field {
        path: PathBuf,
        #[source]
        source: crate::voxelize::VoxelizeError,
    },
    /// An option out of its range, or `--max-slabs` below `--slabs`.
    #[error(transparent)]
    Option(#[from] RangeError),
    /// The slabs asked for hold more than [`MAX_VOXELS`] voxels (refused
    /// before the cage is built).
    #[error(transparent)]
    TooManyVoxels(VoxelCount),
    /// The cage built from `path` (the mesh, or the artist's cage) holds
    /// more than [`MAX_VOXELS`] voxels.
    #[error("{}: {count}", path.display())]
    CageTooLarge { path: PathBuf, count: VoxelCount },
    #[error(transparent)]
    Write(#[from] CageWriteError),
}

/// The measures of a cage, as `--json` prints them.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Metrics {
    pub(crate) slab_count: usize,
    /// Voxels in all slab grids.
    pub(crate) voxels: u64,
    /// Smallest scaled Jacobian det J / (|J_u||J_v||J_w|) over all voxel
    /// centres (1 for a box, ≤ 0 inverted).
    pub(crate) min_jacobian: f64,
    /// Largest ratio of the longest to the shortest voxel edge (slab centres).
    pub(crate) max_aspect: f64,
    /// Fraction of the input surface area that bounds the solid, faces the
    /// outside air, and lies inside slabs.
    pub(crate) surface_coverage: f64,
    /// Fraction of the input surface area buried inside (or floating outside)
    /// the solid, which no skin of slabs around it can reach: left out of
    /// `surface_coverage`.
    pub(crate) buried_area: f64,
    /// Fraction of the input surface area that bounds the solid but faces a
    /// sealed pocket of air (the voids between stacked parts), which no
    /// weather reaches: left out of `surface_coverage`.
    pub(crate) sealed_area: f64,
    /// Pairs of slabs that overlap (checked at up to 8³ points per slab).
    pub(crate) overlaps: usize,
    /// Surface samples (four per input triangle, more on triangles over
    /// 4e-5 of the area: each at most 1e-5) that must be covered and lie in
    /// no slab; a .usda cage marks them as the `Points` prim `/Cage/uncovered`.
    pub(crate) uncovered_points: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub(crate) output: PathBuf,
    #[serde(flatten)]
    pub(crate) metrics: Metrics,
    pub(crate) resolution: [u32; 3],
    pub(crate) repair_rounds: u32,
    /// Rounds of relaxation of the inner ends in the cage kept (what
    /// `--relax-columns` asked for, or what [`Relaxation::Auto`] chose; 0 for
    /// an artist's cage, which ignores it).
    pub(crate) relax_columns: u32,
    /// Height of the automatic cage's shell above the surface, meters: for
    /// a coarse cage 0.75, 0.6 or 0.5 of a net cell, whichever covered the
    /// most; for a fine cage the margin, or 0.75 cell under it where that
    /// covered more. `null` for an artist's cage.
    pub(crate) shell_level: Option<f64>,
    /// Slabs the repair could not make valid (no thickness left) and left
    /// out of the cage; 0 on every shared mesh at the default settings.
    pub(crate) removed_slabs: u32,
    /// With `--coverage`: every cage built on the way to the goal, in
    /// order (slabs, surface_coverage); the cage written is the first that
    /// reached it, or the one that covered the most.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub(crate) coverage_tries: Vec<Try>,
    /// With `--density`: mean voxel density and voxels the surface crosses.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) mean_density: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) surface_voxels: Option<u64>,
    pub(crate) seconds: f64,
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let m = &self.metrics;
        write!(
            f,
            "{}: {} slabs of {}x{}x{} ({} voxels), min scaled Jacobian {:.3}, max aspect {:.2}, surface coverage {:.6}, {} overlaps, {:.2} s",
            self.output.display(),
            m.slab_count,
            self.resolution[0],
            self.resolution[1],
            self.resolution[2],
            m.voxels,
            m.min_jacobian,
            m.max_aspect,
            m.surface_coverage,
            m.overlaps,
            self.seconds
        )
    }
}

/// Parses a length: meters (`0.01`) or a percentage of the bounding-box
/// diagonal (`3%`). The error is what the command line's message puts
/// after `FLAG VALUE: `.
pub fn parse_length(s: &str) -> Result<Length, String> {
    let t = s.trim();
    let (num, pct) = match t.strip_suffix('%') {
        Some(n) => (n, true),
        None => (t, false),
    };
    let v: f64 = num
        .trim()
        .parse()
        .map_err(|_| "expected a length: meters, or a percentage of the diagonal like 3%")?;
    if !(v.is_finite() && v > 0.0) {
        return Err(
            "expected a positive length: meters, or a percentage of the diagonal like 3%".into(),
        );
    }
    Ok(if pct {
        Length::Fraction(v / 100.0)
    } else {
        Length::Meters(v)
    })
}

/// Warns, naming `input`, where a cage leaves more than
/// [`cage::COVERAGE_GOAL`] of the surface facing air outside its slabs
/// (`covered`, the fraction inside): nothing weathers there, and a batch
/// run should say so rather than hand back a stone with unweathered
/// patches in silence.
pub fn warn_uncovered(input: &std::path::Path, covered: f64) {
    if covered < 1.0 - cage::COVERAGE_GOAL {
        tracing::warn!(
            "{}: {:.3} % of the surface facing air lies outside every slab of the cage and \
             will not weather; finer slabs (--slabs) cover more on most meshes, `stoneweather \
             slabs --coverage 0.9999` finds how many, and its .usda cage marks where \
             (/Cage/uncovered)",
            input.display(),
            100.0 * (1.0 - covered)
        );
    }
}

/// Warns as [`warn_uncovered`] does, or, where a coverage `goal` was asked
/// for (`crate::slab::cage::covering`, the cages in `tries`), only where
/// the cage kept falls short of it, saying how far the tries went.
pub fn warn_short(input: &std::path::Path, covered: f64, goal: Option<f64>, tries: &[Try]) {
    match goal {
        None => warn_uncovered(input, covered),
        Some(goal) if covered < goal => tracing::warn!(
            "{}: no cage of up to {} slabs covers {} of the surface facing air; kept \
             the one that covers {covered:.6} ({:.3} % left outside its slabs, unweathered)",
            input.display(),
            tries.iter().map(|t| t.slabs).max().unwrap_or(0),
            Num(goal),
            100.0 * (1.0 - covered)
        ),
        Some(_) => {}
    }
}

/// The most slabs the tries towards a coverage goal may reach at `per_slab`
/// voxels each: `max_slabs`, and 90 % of `max_voxels`' worth, since a net
/// comes within 10 % of the count it is sized to.
pub fn covering_cap(max_slabs: u32, max_voxels: u64, per_slab: u64) -> u32 {
    (max_voxels / per_slab.max(1) * 9 / 10).min(max_slabs as u64) as u32
}

/// Measures `cage` around `mesh` at grid resolution `res`; also returns the
/// surface samples (point, area) that no slab covers.
pub fn measure(
    cage: &Cage,
    cover: &CoverSamples,
    res: [u32; 3],
) -> (Metrics, Vec<(glam::DVec3, f64)>) {
    let slabs = cage.slabs();
    let idx = SlabIndex::new(&slabs);
    let samples = cover.measure();
    let (coverage, missed) = index::coverage(&idx, samples);
    let uncovered: Vec<(glam::DVec3, f64)> = missed.iter().map(|&i| samples[i]).collect();
    let min_jacobian = slabs
        .par_iter()
        .map(|s| index::min_scaled_jacobian_res(s, res))
        .reduce(|| f64::INFINITY, f64::min);
    let max_aspect = slabs.iter().map(|s| s.aspect(res)).fold(0.0, f64::max);
    let check = res[0].min(res[2]).min(crate::slab::cage::FINAL_CHECK);
    let overlaps = index::overlapping_pairs(&slabs, &idx, check).len();
    let metrics = Metrics {
        slab_count: slabs.len(),
        voxels: slabs.len() as u64 * res[0] as u64 * res[1] as u64 * res[2] as u64,
        min_jacobian,
        max_aspect,
        surface_coverage: coverage,
        buried_area: cover.buried(),
        sealed_area: cover.sealed(),
        overlaps,
        uncovered_points: uncovered.len(),
    };
    (metrics, uncovered)
}

/// The three parts a person looks at: outer shell, inner shell (facing
/// inward) and the walls on every quad edge.
pub fn cage_parts(cage: &Cage) -> [(&'static str, QuadMesh); 3] {
    let nv = cage.surface.positions.len();
    let outer = QuadMesh {
        positions: (0..nv).map(|v| cage.outer_point(v)).collect(),
        quads: cage.surface.quads.clone(),
    };
    let inner = QuadMesh {
        positions: (0..nv).map(|v| cage.inner_point(v)).collect(),
        quads: cage
            .surface
            .quads
            .iter()
            .map(|q| [q[0], q[3], q[2], q[1]])
            .collect(),
    };
    let mut edges = BTreeSet::new();
    for q in &cage.surface.quads {
        for e in 0..4 {
            let (a, b) = (q[e], q[(e + 1) % 4]);
            edges.insert((a.min(b), a.max(b)));
        }
    }
    let mut sides = QuadMesh {
        positions: inner.positions.clone(),
        quads: Vec::with_capacity(edges.len()),
    };
    sides.positions.extend(outer.positions.iter().copied());
    let n = nv as u32;
    for (a, b) in edges {
        sides.quads.push([a, b, b + n, a + n]);
    }
    [("outer", outer), ("inner", inner), ("sides", sides)]
}

/// Checks the options that need no mesh: the resolutions, the slab count
/// or size, `--max-slabs` (at least `--slabs`, where the tries towards a
/// coverage goal start), and the voxels of the slabs asked for, which the
/// cage comes within 10 % of.
fn check(job: &Job) -> Result<(), SlabsJobError> {
    limits::check_resolutions(job.resolution)?;
    match job.target {
        Target::Count(n) => limits::check_slabs("--slabs", n)?,
        Target::Size(s) if !(s.is_finite() && s > 0.0) => {
            return Err(RangeError {
                option: "--slab-size",
                value: Num(s).to_string(),
                expected: "a positive number of meters".into(),
            }
            .into())
        }
        Target::Size(_) => {}
    }
    if job.coverage.is_some() {
        limits::check_slabs("--max-slabs", job.max_slabs)?;
        if let Target::Count(n) = job.target {
            if job.max_slabs < n {
                return Err(RangeError {
                    option: "--max-slabs",
                    value: job.max_slabs.to_string(),
                    expected: format!(
                        "at least --slabs {n}, where the tries towards --coverage start"
                    ),
                }
                .into());
            }
        }
    }
    if let (Target::Count(n), None) = (job.target, &job.cage) {
        let asked = VoxelCount::asked(n, job.resolution, MAX_VOXELS);
        if asked.total > MAX_VOXELS {
            return Err(SlabsJobError::TooManyVoxels(asked));
        }
    }
    Ok(())
}

pub fn run(job: &Job) -> Result<Summary, SlabsJobError> {
    let start = Instant::now();
    check(job)?;
    let [rt, rn] = job.resolution;
    crate::io::paths::check_output(&job.input, &job.output)?;
    let mesh = read_mesh(&job.input)?;
    // A bad goal fails before the samples are made (seconds on the bunny).
    if let Some(goal) = job.coverage {
        check_goal(goal).map_err(|source| SlabsJobError::Cage {
            path: job.input.clone(),
            source,
        })?;
    }
    let options = CageOptions {
        target: job.target,
        depth: job.depth,
        margin: job.margin,
        inner_relaxation: match job.relax_columns {
            Some(r) => Relaxation::Rounds(r),
            None => Relaxation::Auto,
        },
        ..Default::default()
    };
    // A depth, margin or slab size the mesh refuses fails before the
    // samples are made.
    if job.cage.is_none() {
        cage::check_options(&mesh, &options).map_err(|source| SlabsJobError::Cage {
            path: job.input.clone(),
            source,
        })?;
    }
    // What the cage must cover, made once for the cage (every try of a
    // coverage goal) and its measure.
    let cover = CoverSamples::new(&mesh);
    let mut tries = Vec::new();
    let cage = match &job.cage {
        Some(path) => {
            let quads = read_quads(path)?;
            cage::artist_with(&mesh, quads, &options, &cover).map_err(|source| {
                SlabsJobError::Cage {
                    path: path.clone(),
                    source,
                }
            })?
        }
        None => {
            let cage_error = |source| SlabsJobError::Cage {
                path: job.input.clone(),
                source,
            };
            match job.coverage {
                Some(goal) => {
                    let per_slab = (rt as u64).pow(2) * rn as u64;
                    let cap = covering_cap(job.max_slabs, MAX_VOXELS, per_slab);
                    let (cage, t) =
                        covering_with(&mesh, &options, goal, cap, &cover).map_err(cage_error)?;
                    tries = t;
                    cage
                }
                None => cage::automatic_with(&mesh, &options, &cover).map_err(cage_error)?,
            }
        }
    };
    let res = [rt, rt, rn];
    let voxels = VoxelCount::voxels(cage.surface.quads.len() as u64, job.resolution);
    if voxels > MAX_VOXELS {
        let (path, target) = match &job.cage {
            Some(path) => (path.clone(), None),
            None => (job.input.clone(), Some(job.target)),
        };
        return Err(SlabsJobError::CageTooLarge {
            path,
            count: VoxelCount::built(cage.surface.quads.len(), target, job.resolution, MAX_VOXELS),
        });
    }
    let (metrics, uncovered) = measure(&cage, &cover, res);
    warn_short(&job.input, metrics.surface_coverage, job.coverage, &tries);
    let (mut mean_density, mut surface_voxels) = (None, None);
    if job.density {
        use crate::slab::{density, grid::SlabGrids};
        let grids = SlabGrids::new(cage.slabs(), &cage.surface.quads, rt, rn);
        // The voxelizer's band at half the slabs' voxel edge, wide enough
        // (2 slab voxels) that every voxel the surface passes through has
        // exact corner distances.
        let field = density::SdfField::for_grids(&mesh, &grids, 0.5).map_err(|source| {
            SlabsJobError::Field {
                path: job.input.clone(),
                source,
            }
        })?;
        let d = density::density(&grids, |p| field.at(p));
        let all = d.iter().flatten();
        let sum: f64 = all.clone().map(|&v| v as f64).sum();
        mean_density = Some(sum / voxels.max(1) as f64);
        surface_voxels = Some(all.filter(|&&v| v > 0.0 && v < 1.0).count() as u64);
    }
    let parts = cage_parts(&cage);
    let refs: Vec<Part> = parts
        .iter()
        .map(|(name, mesh)| Part { name, mesh })
        .collect();
    let marks = [Marks {
        name: "uncovered",
        points: &uncovered,
    }];
    write_cage(
        &job.output,
        &refs,
        &marks,
        mesh.provenance.up_axis == UpAxis::Z,
    )?;
    Ok(Summary {
        output: job.output.clone(),
        metrics,
        resolution: res,
        repair_rounds: cage.repair_rounds,
        relax_columns: cage.relax_columns,
        shell_level: cage.shell_level,
        removed_slabs: cage.removed.len() as u32,
        coverage_tries: tries,
        mean_density,
        surface_voxels,
        seconds: start.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tries_stop_short_of_the_voxel_limit() {
        // 32³ voxels a slab: 500 million allow 15,258 slabs, 90 % of it 13,732.
        assert_eq!(covering_cap(20_000, MAX_VOXELS, 32 * 32 * 32), 13_732);
        // Small grids: the slab cap binds.
        assert_eq!(covering_cap(20_000, MAX_VOXELS, 8), 20_000);
        assert_eq!(covering_cap(20_000, MAX_VOXELS, 0), 20_000);
    }

    #[test]
    fn lengths_parse_as_meters_or_percent() {
        assert_eq!(parse_length("0.02"), Ok(Length::Meters(0.02)));
        assert_eq!(parse_length("3%"), Ok(Length::Fraction(0.03)));
        assert!(parse_length("-1").is_err());
        assert!(parse_length("abc%").is_err());
        assert!(parse_length("nan").is_err());
    }
}
