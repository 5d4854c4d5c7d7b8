//! `report.json`, the record of a job.

use crate::pipeline::outputs::Written;
use crate::sim::Environment;
use crate::slab::cage::covering::Try;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub input: PathBuf,
    pub stone: String,
    pub environment: Environment,
    pub intensity: f64,
    /// With `--gain`: every process's gain.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gains: Option<crate::sim::Gains>,
    /// With `--use-mesh-maps` and a mesh that carries some: where each map
    /// came from (`mesh` or `computed`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub maps: Option<BTreeMap<&'static str, &'static str>>,
    /// With `--use-mesh-maps` and a mesh that carries some: the process
    /// masks it carried (`mask_erosion`, ...).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub masks: Option<Vec<&'static str>>,
    pub years: f64,
    pub steps: u64,
    pub seed: u64,
    pub slabs: usize,
    /// The cage's `Cage::covered`: the fraction of the surface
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
    /// How the sub-steps were taken (`explicit`, `implicit`), and how many
    /// a step took at most (explicit) or exactly (implicit).
    pub stepping: crate::sim::Stepping,
    pub substeps: u32,
    pub stage_seconds: BTreeMap<&'static str, f64>,
    pub mass_balance: BTreeMap<String, f64>,
    pub eroded_volume: f64,
    pub surface_area: f64,
    pub mean_recession_mm: f64,
    /// The cage's inner depth below the surface, m.
    pub cage_depth: f64,
    /// The share of the stone columns eroded through to the cage's inner
    /// shell (`crate::sim::Simulation::eroded_through`), 0 to 1.
    pub eroded_through: f64,
    /// The share of the stone columns eroded through where the inner shell
    /// lies less than half `cage_depth` below the surface (the cage
    /// narrowed around a thinner part), 0 to `eroded_through`.
    pub eroded_through_shallow: f64,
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
