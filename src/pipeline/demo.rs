//! `stoneweather demo`: the whole pipeline, as far as it exists, on an embedded
//! default mesh (fixtures/demo/column.obj: a fluted column on a plinth).
//!
//! Stages today: read the embedded mesh through the OBJ reader, inspect it
//! (`inspect.json`), and voxelize it into an OpenVDB level set
//! (`column.vdb`, grid `surface`, 5 mm voxels), wrap it in a cage of
//! about 60 slabs (`column-cage.usda`), and compute its rain wetness,
//! deposit and salt maps (`maps.ply`), and weather it for twenty years of
//! industrial air in marble at fifty times the calibrated rates
//! (`report.json` and the weathered asset: `weathered.vdb`, `.usda`,
//! `.glb`, `.obj`, `.ply`, see [`crate::pipeline::weather`]), and render the
//! column before and after as stone (`before.exr`, `after.exr` and their PNG
//! previews, [`crate::pipeline::render`]). The cage written is the one the weather
//! job prepared and runs on, built once ([`crate::pipeline::weather::prepare`],
//! then `crate::pipeline::weather::run_prepared`). Each later stage appends itself here, so
//! `stoneweather demo` always runs the full pipeline.

use crate::io::{self, ReadError};
use crate::pipeline::inspect::MeshReport;
use std::fmt;
use std::path::{Path, PathBuf};

/// The embedded default mesh, as OBJ text.
pub const DEMO_OBJ: &[u8] = include_bytes!("../../fixtures/demo/column.obj");

/// The demo's rate scale: ten times the calibrated rates, so that twenty
/// years show on the column as two centuries would (the demo says so when
/// it runs).
pub const DEMO_INTENSITY: f64 = 10.0;
/// Equal spans of the demo's years written as epochs (0, 5, 10, 15, 20).
pub const DEMO_EPOCHS: u32 = 4;
/// The demo's frames: width, height, samples per pixel, photons.
pub const DEMO_FRAME: [usize; 4] = [100, 200, 4, 0];

/// What the demo did, for the person who ran it.
#[derive(Debug)]
pub struct DemoSummary {
    pub out: PathBuf,
    pub(crate) report: MeshReport,
    pub(crate) files: Vec<PathBuf>,
}

impl fmt::Display for DemoSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "stoneweather demo: fluted column on a plinth (embedded)")?;
        writeln!(f, "{}", self.report)?;
        writeln!(
            f,
            "weathered 20 years of industrial air at --intensity {DEMO_INTENSITY} ({DEMO_INTENSITY}x the calibrated rates, to show in seconds)"
        )?;
        write!(f, "wrote:")?;
        for file in &self.files {
            write!(f, "\n  {}", file.display())?;
        }
        Ok(())
    }
}

#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error(transparent)]
    Voxelize(#[from] crate::pipeline::voxelize::VoxelizeJobError),
    #[error(transparent)]
    CageWrite(#[from] crate::io::cage::CageWriteError),
    #[error(transparent)]
    Exposure(#[from] crate::pipeline::exposure::ExposureJobError),
    #[error(transparent)]
    Weather(#[from] crate::pipeline::weather::WeatherJobError),
    #[error(transparent)]
    Render(#[from] crate::pipeline::render::RenderJobError),
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// The folder the demo writes into unless told otherwise.
pub const DEFAULT_OUT: &str = "stoneweather-demo";

/// Runs the demo, writing into `out` (created if missing).
pub fn run(out: &Path) -> Result<DemoSummary, DemoError> {
    let label = Path::new("<embedded demo>/column.obj");
    let mesh = io::check(io::obj::parse(DEMO_OBJ, label)?, label)?;
    let report = MeshReport::new(&mesh);
    std::fs::create_dir_all(out).map_err(|source| DemoError::Write {
        path: out.to_path_buf(),
        source,
    })?;
    let inspect_path = out.join("inspect.json");
    let json = serde_json::to_vec_pretty(&report).map_err(|e| DemoError::Write {
        path: inspect_path.clone(),
        source: e.into(),
    })?;
    io::write_atomic(&inspect_path, &json).map_err(|source| DemoError::Write {
        path: inspect_path.clone(),
        source,
    })?;
    let vdb_path = out.join("column.vdb");
    let options = crate::voxelize::Options {
        voxel_size: 0.005,
        half_width: crate::voxelize::DEFAULT_HALF_WIDTH,
        fill_interior: false,
    };
    crate::pipeline::voxelize::write_level_set(&mesh, &options, &vdb_path)?;
    // Twenty years of industrial air on marble at ten times the calibrated
    // rates (DEMO_INTENSITY: visible weathering in seconds), at a coarse 6³
    // per slab, on a cage of about 60 slabs: built once, written out, and
    // weathered on; every asset output is written, with the states after
    // 5, 10 and 15 years as epochs, so the stage plays the weathering.
    let mut job = crate::pipeline::weather::Job::new(label.to_path_buf(), out.to_path_buf());
    job.slabs = 60;
    job.resolution = [6, 6];
    job.years = 20.0;
    job.environment = crate::sim::Environment::Industrial;
    job.intensity = DEMO_INTENSITY;
    job.epochs = DEMO_EPOCHS;
    let prepared = crate::pipeline::weather::prepare(&mesh, label, &job)?;
    let cage_path = out.join("column-cage.usda");
    let parts = crate::pipeline::slabs::cage_parts(&prepared.cage);
    let refs: Vec<crate::io::cage::Part> = parts
        .iter()
        .map(|(name, mesh)| crate::io::cage::Part { name, mesh })
        .collect();
    crate::io::cage::write_cage(&cage_path, &refs, &[], false)?;
    let maps_path = out.join("maps.ply");
    let (maps, _) = crate::pipeline::exposure::maps_for(&mesh, None, 32, false, label)?;
    crate::pipeline::exposure::write_maps(
        &mesh,
        &maps,
        &maps_path,
        crate::pipeline::exposure::OutputFormat::Ply,
    )?;
    let weather = crate::pipeline::weather::run_prepared(&mesh, label, &job, prepared, None)?;
    let mut files = vec![inspect_path, vdb_path, cage_path, maps_path];
    files.extend(weather.outputs.into_iter().map(|w| w.path));
    files.push(out.join("report.json"));
    // The column before and after, rendered as stone from one view.
    let [width, height, spp, photons] = DEMO_FRAME;
    let mut frame = crate::pipeline::render::Job::new(label.to_path_buf(), out.join("before.exr"));
    frame.width = width;
    frame.height = height;
    frame.spp = spp;
    frame.photons = photons;
    let [before, after] = crate::pipeline::render::before_after(&mesh, label, out, &frame)?;
    files.extend([before.output, before.preview, after.output, after.preview]);
    Ok(DemoSummary {
        out: out.to_path_buf(),
        report,
        files,
    })
}
