//! `stoneweather render INPUT -o FRAME.exr`: a reference frame of the stone
//! by Monte Carlo subsurface scattering ([`crate::render`]), written as a
//! multi-layer EXR ([`crate::io::exr`]) with an sRGB PNG preview beside it
//! (the same path with `.png`).
//!
//! INPUT is a mesh file (OBJ, PLY, glTF, USD), rendered as the quarry's fresh
//! stone, or a `weather` output folder, whose weathered surface
//! (`weathered.ply`, else `.obj` or `.glb`) is rendered in the job's stone
//! with the job's seed. Positions are in metres (the readers apply a USD
//! stage's `metersPerUnit`), so the stone's grains and its translucency come
//! out at their real size.
//!
//! The default view frames the asset from the front right (see
//! [`crate::render::Camera::framing`]); the default light is a sun from
//! above the camera's left with a dim blue sky ([`defaults`]).

use crate::io::exr::{read_lat_long, ExrError};
use crate::io::ReadError;
use crate::mesh::{Mesh, UpAxis};
use crate::num::{Num, Nums3};
use crate::pipeline::quarry::{load_stone, QuarryJobError};
use crate::quarry::Stone;
use crate::render::camera::CameraError;
use crate::render::photon::PhotonMap;
use crate::render::{
    render_with_progress, Boundary, Camera, Environment, Frame, Ground, Light, Medium, Scene,
    StoneMedium, Tracking, TwoLobe, Weathering,
};
use crate::volume::Grid;
use glam::DVec3;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The defaults of `stoneweather render`.
pub mod defaults {
    /// Image size, pixels.
    pub const WIDTH: usize = 320;
    pub const HEIGHT: usize = 240;
    /// Samples per pixel.
    pub const SPP: usize = 16;
    /// Photons stored in the volume photon map (0: pure path tracing).
    pub const PHOTONS: usize = 200_000;
    /// The most photons stored.
    pub const MAX_PHOTONS: usize = 50_000_000;
    pub const SEED: u64 = 1;
    /// The stone of a mesh input.
    pub const STONE: &str = "marble";
    /// The paper's roughness exponent k (1: a polished surface).
    pub const ROUGHNESS: f64 = 1.0;
    /// The sun's irradiance, W/m², its angular radius (degrees) and its
    /// direction in the camera's frame (right, up, back toward the camera).
    pub const SUN_IRRADIANCE: f64 = 3.0;
    pub const SUN_HALF_ANGLE_DEG: f64 = 0.265;
    pub const SUN_IN_VIEW: [f64; 3] = [-0.5, 0.8, 0.45];
    /// The sky's constant radiance, W/(m²·sr).
    pub const SKY: [f64; 3] = [0.10, 0.12, 0.16];
    /// The largest image side, pixels, and samples per pixel.
    pub const MAX_SIDE: usize = 16_384;
    pub const MAX_SPP: usize = 1 << 20;
}

/// A camera given on the command line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraSpec {
    /// Metres, in the scene's frame.
    pub eye: DVec3,
    pub target: DVec3,
    pub up: DVec3,
    /// Vertical field of view, degrees.
    pub fov: f64,
}

/// The light around the scene.
#[derive(Clone, Debug, PartialEq)]
pub enum EnvironmentSpec {
    Constant([f64; 3]),
    /// A lat-long EXR, pole on the scene's up axis.
    File(PathBuf),
}

#[derive(Clone, Debug)]
pub struct Job {
    pub input: PathBuf,
    pub output: PathBuf,
    pub width: usize,
    pub height: usize,
    pub spp: usize,
    pub seed: u64,
    /// Photons stored in the photon map; 0 renders by path tracing alone.
    pub photons: usize,
    /// The default: a USD stage's camera, else a view that frames the
    /// asset.
    pub camera: Option<CameraSpec>,
    /// Which Camera prim of a USD stage input (default: its first).
    pub camera_prim: Option<String>,
    /// Empty: the default sun.
    pub lights: Vec<Light>,
    pub environment: EnvironmentSpec,
    /// Preset or stone file for a mesh input (a weather folder's own stone
    /// wins).
    pub stone: String,
    /// The seed of the stone's pattern for a mesh input (a weather folder's
    /// own seed wins); `seed` is the samples'.
    pub stone_seed: u64,
    pub roughness: f64,
    /// GGX roughness α of a microfacet surface (0: smooth).
    pub alpha: f64,
    /// A diffuse ground under the asset (its albedo), touching its lowest
    /// point along the up axis; `None`: none.
    pub ground: Option<[f64; 3]>,
    pub tracking: Tracking,
    /// Delta tracking's majorant cells along the asset's longest axis (1:
    /// one global majorant).
    pub majorant_cells: usize,
    /// Stops of exposure for the PNG preview.
    pub exposure: f64,
}

impl Job {
    /// A job with the defaults.
    pub fn new(input: PathBuf, output: PathBuf) -> Job {
        Job {
            input,
            output,
            width: defaults::WIDTH,
            height: defaults::HEIGHT,
            spp: defaults::SPP,
            seed: defaults::SEED,
            photons: defaults::PHOTONS,
            camera: None,
            camera_prim: None,
            lights: Vec::new(),
            environment: EnvironmentSpec::Constant(defaults::SKY),
            stone: defaults::STONE.into(),
            stone_seed: crate::pipeline::weather::defaults::SEED,
            roughness: defaults::ROUGHNESS,
            alpha: 0.0,
            ground: None,
            tracking: Tracking::Delta,
            majorant_cells: crate::render::majorant::DEFAULT_CELLS,
            exposure: 0.0,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RenderJobError {
    #[error("{}: the frame must be written as .exr", .0.display())]
    Extension(PathBuf),
    #[error(transparent)]
    OutputRefused(#[from] crate::io::paths::OutputRefused),
    #[error("{name} {value}: expected {min} to {max}")]
    Range {
        name: &'static str,
        value: usize,
        min: usize,
        max: usize,
    },
    #[error("{0}")]
    CameraPrim(String),
    #[error(transparent)]
    Interrupted(#[from] crate::pipeline::interrupt::Interrupted),
    #[error("--ground {}: expected an albedo from 0 to 1 per channel", Nums3(*.0))]
    Ground([f64; 3]),
    #[error("--roughness {}: expected a number from 1 to 1000 (the paper's exponent k)", Num(*.0))]
    Roughness(f64),
    #[error("--ggx-alpha {}: expected a GGX roughness from 0 (smooth) to 1", Num(*.0))]
    Alpha(f64),
    #[error("--exposure {}: expected a finite number of stops", Num(*.0))]
    Exposure(f64),
    #[error("{}: holds no weathered surface (weathered.ply, .obj or .glb)", .0.display())]
    NoSurface(PathBuf),
    #[error("{}: {message}", path.display())]
    Report { path: PathBuf, message: String },
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error(transparent)]
    Stone(#[from] QuarryJobError),
    #[error("--camera: {0}")]
    Camera(#[from] CameraError),
    #[error("{}: the mesh has no triangles to render", .0.display())]
    Empty(PathBuf),
    #[error(transparent)]
    Exr(#[from] ExrError),
    #[error(transparent)]
    Grids(#[from] crate::io::vdb::VdbError),
    #[error("{}: cannot write the preview: {source}", path.display())]
    Preview {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// What `render` made.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub output: PathBuf,
    pub preview: PathBuf,
    pub width: usize,
    pub height: usize,
    pub spp: usize,
    /// Photons stored, and emitted to store them.
    pub photons: usize,
    pub photons_emitted: usize,
    pub stone: String,
    pub triangles: usize,
    /// The beauty's mean per channel.
    pub mean: [f64; 3],
    /// The mean over pixels of each pixel's standard error, per channel.
    pub standard_error: [f64; 3],
    pub seconds: f64,
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "{}: {} x {} pixels, {} samples per pixel, {} ({} triangles), {:.1} s",
            self.output.display(),
            self.width,
            self.height,
            self.spp,
            self.stone,
            self.triangles,
            self.seconds
        )?;
        if self.photons > 0 {
            writeln!(
                f,
                "  photon map: {} photons stored of {} emitted",
                self.photons, self.photons_emitted
            )?;
        }
        let m = self.mean;
        let e = self.standard_error;
        writeln!(
            f,
            "  mean radiance {:.4} {:.4} {:.4}, mean standard error {:.4} {:.4} {:.4}",
            m[0], m[1], m[2], e[0], e[1], e[2]
        )?;
        write!(f, "  preview {}", self.preview.display())
    }
}

/// Renders `job` and writes the frame and its preview.
pub fn run(job: &Job) -> Result<Summary, RenderJobError> {
    check(job)?;
    let mut job = job.clone();
    if job.camera.is_none() {
        job.camera = stage_camera(&job)?;
    } else if job.camera_prim.is_some() {
        return Err(RenderJobError::CameraPrim(
            "--camera-prim with --camera: give one of them".into(),
        ));
    }
    let (mesh, stone_name, seed, grids) = load_input(&job)?;
    render_checked(&mesh, &stone_name, seed, &grids, &job)
}

/// The camera of a USD stage input: the prim `camera_prim` names, else the
/// stage's first camera; `None` for other inputs and stages without one.
fn stage_camera(job: &Job) -> Result<Option<CameraSpec>, RenderJobError> {
    use crate::mesh::MeshFormat;
    let usd = job.input.is_file()
        && matches!(
            crate::io::mesh_format_of(&job.input),
            Ok(MeshFormat::Usda | MeshFormat::Usdc | MeshFormat::Usdz)
        );
    if !usd {
        return match &job.camera_prim {
            Some(_) => Err(RenderJobError::CameraPrim(format!(
                "--camera-prim: {} is not a USD stage",
                job.input.display()
            ))),
            None => Ok(None),
        };
    }
    let cameras = crate::io::usd::read_cameras(&job.input)?;
    let chosen = match &job.camera_prim {
        None => cameras.first(),
        Some(want) => Some(cameras.iter().find(|c| &c.path == want).ok_or_else(|| {
            let found: Vec<&str> = cameras.iter().map(|c| c.path.as_str()).collect();
            RenderJobError::CameraPrim(format!(
                "{}: no Camera prim {want}; the stage has {}",
                job.input.display(),
                if found.is_empty() {
                    "none".to_string()
                } else {
                    found.join(", ")
                }
            ))
        })?),
    };
    Ok(chosen.map(|c| CameraSpec {
        eye: c.eye,
        target: c.eye + c.forward,
        up: c.up,
        fov: c.vertical_fov_deg,
    }))
}

/// Renders `mesh` (metres) in the stone `stone_name` (preset or file) with
/// the pattern seed `stone_seed`, changed by the weathering that the world
/// `grids` of a `weather` run record (none: the fresh stone; see
/// [`crate::render::weathering`]), as `job` says (its input only names the
/// mesh in errors), and writes the frame and its preview.
pub fn render_mesh(
    mesh: &Mesh,
    stone_name: &str,
    stone_seed: u64,
    grids: &[Grid],
    job: &Job,
) -> Result<Summary, RenderJobError> {
    check(job)?;
    render_checked(mesh, stone_name, stone_seed, grids, job)
}

fn render_checked(
    mesh: &Mesh,
    stone_name: &str,
    stone_seed: u64,
    grids: &[Grid],
    job: &Job,
) -> Result<Summary, RenderJobError> {
    let started = Instant::now();
    let preview = job.output.with_extension("png");
    if mesh.triangles.is_empty() {
        return Err(RenderJobError::Empty(job.input.clone()));
    }
    let spec = load_stone(stone_name)?;
    let stone = Stone::new(&spec, stone_seed);
    let aspect = job.width as f64 / job.height as f64;
    let up = up_vector(mesh);
    let (lo, hi) = mesh
        .bounds()
        .ok_or_else(|| RenderJobError::Empty(job.input.clone()))?;
    let camera = match job.camera {
        Some(c) => Camera::look_at(c.eye, c.target, c.up, c.fov, aspect)?,
        None => Camera::framing(lo, hi, up, aspect),
    };
    let lights = if job.lights.is_empty() {
        vec![default_sun(&camera)]
    } else {
        job.lights.clone()
    };
    let environment = match &job.environment {
        EnvironmentSpec::Constant(c) => Environment::Constant(*c),
        EnvironmentSpec::File(path) => {
            let env = read_lat_long(path)?;
            let front = if up.z.abs() > 0.5 {
                -DVec3::Y
            } else {
                DVec3::Z
            };
            Environment::LatLong {
                width: env.width,
                height: env.height,
                texels: env.texels,
                up,
                front,
            }
        }
    };
    let phase = TwoLobe::STONE;
    let boundary = Boundary {
        eta: stone.ior,
        roughness: job.roughness,
        alpha: job.alpha,
    };
    let medium = stone_medium(stone, grids, &phase);
    let mut scene = Scene::new(mesh, boundary, medium, phase, lights, environment);
    scene.tracking = job.tracking;
    if job.majorant_cells != crate::render::majorant::DEFAULT_CELLS {
        scene.set_majorant_cells(job.majorant_cells);
    }
    scene.ground = job.ground.map(|albedo| Ground {
        up,
        height: mesh
            .positions
            .iter()
            .map(|p| p.dot(up))
            .fold(f64::INFINITY, f64::min),
        albedo,
    });
    if job.photons > 0 {
        scene.photons = Some(PhotonMap::build(&scene, job.photons, job.seed));
    }
    let (photons, photons_emitted) = scene.photons.as_ref().map_or((0, 0), |m| {
        (m.len(), m.channels.iter().map(|c| c.emitted).sum())
    });
    let settings = crate::render::Settings {
        width: job.width,
        height: job.height,
        spp: job.spp,
        seed: job.seed,
    };
    let bar = progress_bar(job.height as u64, &job.output);
    crate::pipeline::interrupt::check()?;
    let frame = render_with_progress(
        &scene,
        &camera,
        &settings,
        &|_| bar.inc(1),
        &crate::pipeline::interrupt::requested,
    );
    bar.finish_and_clear();
    let frame = frame.ok_or(crate::pipeline::interrupt::Interrupted)?;
    write_frame(job, &frame, &preview)?;
    let n = frame.variance.len().max(1) as f64;
    let standard_error = [0, 1, 2].map(|c| {
        frame
            .variance
            .iter()
            .map(|v| f64::from(v[c]).sqrt())
            .sum::<f64>()
            / n
    });
    Ok(Summary {
        output: job.output.clone(),
        preview,
        width: job.width,
        height: job.height,
        spp: job.spp,
        photons,
        photons_emitted,
        stone: spec.name,
        triangles: mesh.triangles.len(),
        mean: frame.mean(),
        standard_error,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// The before and after frames of a `weather` job: the input `mesh`
/// (metres; `label` names it) as the folder's fresh stone and the folder
/// `dir`'s weathered stone with its grids, from one view (the default view
/// of the input unless `frame` sets a camera), written as `DIR/before.exr`
/// and `DIR/after.exr` with their previews. `frame` gives the image, its
/// sampling and its lights; the stone and its seed come from the folder's
/// report.
pub fn before_after(
    mesh: &Mesh,
    label: &Path,
    dir: &Path,
    frame: &Job,
) -> Result<[Summary; 2], RenderJobError> {
    let (_, stone, stone_seed) = weather_folder(dir)?;
    let mut job = frame.clone();
    job.input = label.to_path_buf();
    job.output = dir.join("before.exr");
    if job.camera.is_none() {
        job.camera = default_view(mesh, job.width, job.height);
    }
    let before = render_mesh(mesh, &stone, stone_seed, &[], &job)?;
    job.input = dir.to_path_buf();
    job.output = dir.join("after.exr");
    let after = run(&job)?;
    Ok([before, after])
}

/// The default view of `mesh` (see [`Camera::framing`]) as a camera to give
/// a job, so that several frames (before and after weathering) share it.
pub fn default_view(mesh: &Mesh, width: usize, height: usize) -> Option<CameraSpec> {
    let (lo, hi) = mesh.bounds()?;
    let up = up_vector(mesh);
    let camera = Camera::framing(lo, hi, up, width as f64 / height.max(1) as f64);
    let (_, _, back) = camera.frame();
    Some(CameraSpec {
        eye: camera.eye,
        target: camera.eye - back,
        up,
        fov: Camera::FRAMING_FOV,
    })
}

/// A bar of the rows rendered, on stderr when it is a terminal (hidden
/// otherwise, so logs and farm output stay clean).
fn progress_bar(rows: u64, output: &Path) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(rows);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{msg} [{bar:40}] {pos}/{len} rows, {elapsed} (about {eta} left)",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(format!("rendering {}", output.display()));
    bar
}

/// The scene's up direction: the mesh's up axis.
fn up_vector(mesh: &Mesh) -> DVec3 {
    match mesh.provenance.up_axis {
        UpAxis::Z => DVec3::Z,
        _ => DVec3::Y,
    }
}

/// Refuses what the job cannot do before any work.
fn check(job: &Job) -> Result<(), RenderJobError> {
    let exr = job
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    if !exr {
        return Err(RenderJobError::Extension(job.output.clone()));
    }
    crate::io::paths::check_output(&job.input, &job.output)?;
    for (name, value, min, max) in [
        ("--width", job.width, 1, defaults::MAX_SIDE),
        ("--height", job.height, 1, defaults::MAX_SIDE),
        ("--spp", job.spp, 1, defaults::MAX_SPP),
        ("--photons", job.photons, 0, defaults::MAX_PHOTONS),
        ("--majorant-cells", job.majorant_cells, 1, 256),
    ] {
        if !(min..=max).contains(&value) {
            return Err(RenderJobError::Range {
                name,
                value,
                min,
                max,
            });
        }
    }
    if !(job.roughness >= 1.0 && job.roughness <= 1000.0) {
        return Err(RenderJobError::Roughness(job.roughness));
    }
    if !(0.0..=1.0).contains(&job.alpha) {
        return Err(RenderJobError::Alpha(job.alpha));
    }
    if let Some(g) = job.ground {
        if !g.iter().all(|v| (0.0..=1.0).contains(v)) {
            return Err(RenderJobError::Ground(g));
        }
    }
    if !job.exposure.is_finite() {
        return Err(RenderJobError::Exposure(job.exposure));
    }
    Ok(())
}

/// The mesh (in metres, as every reader gives it), the stone's name, the
/// seed of its pattern and, for a weather folder, the world grids of its
/// `weathered.vdb` (when it has one).
fn load_input(job: &Job) -> Result<(Mesh, String, u64, Vec<Grid>), RenderJobError> {
    if job.input.is_dir() {
        let (path, stone, seed) = weather_folder(&job.input)?;
        let vdb = job.input.join("weathered.vdb");
        let grids = if vdb.is_file() {
            crate::io::vdb::read_vdb(&vdb)?
                .into_iter()
                .map(|g| g.grid)
                .collect()
        } else {
            Vec::new()
        };
        Ok((crate::io::read_mesh(&path)?, stone, seed, grids))
    } else {
        Ok((
            crate::io::read_mesh(&job.input)?,
            job.stone.clone(),
            job.stone_seed,
            Vec::new(),
        ))
    }
}

/// The weathered surface of a `weather` folder, and the job's stone and seed
/// from its report.
fn weather_folder(dir: &Path) -> Result<(PathBuf, String, u64), RenderJobError> {
    let report_path = dir.join("report.json");
    let bad = |message: String| RenderJobError::Report {
        path: report_path.clone(),
        message,
    };
    let text = std::fs::read_to_string(&report_path)
        .map_err(|e| bad(format!("cannot read the weather report: {e}")))?;
    let report: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
    let stone = report["stone"]
        .as_str()
        .ok_or_else(|| bad("\"stone\": expected the stone's name".into()))?
        .to_string();
    let seed = report["seed"]
        .as_u64()
        .ok_or_else(|| bad("\"seed\": expected a whole number".into()))?;
    let surface = ["weathered.ply", "weathered.obj", "weathered.glb"]
        .iter()
        .map(|name| dir.join(name))
        .find(|p| p.is_file())
        .ok_or_else(|| RenderJobError::NoSurface(dir.to_path_buf()))?;
    Ok((surface, stone, seed))
}

/// The medium of `stone` seen with `phase`, changed by the weathering the
/// world `grids` record (none: the fresh stone).
pub fn stone_medium(stone: Stone, grids: &[Grid], phase: &TwoLobe) -> Medium {
    let weathering = Weathering::new(grids, &stone, phase);
    let mut medium = StoneMedium::new(stone, phase);
    if !weathering.is_empty() {
        medium = medium.weathered(weathering);
    }
    Medium::Stone(Box::new(medium))
}

/// A `weather` folder's weathered surface (metres), its stone with the
/// folder's pattern seed, and its world grids, as `render DIR` reads them.
pub fn read_weather_folder(dir: &Path) -> Result<(Mesh, Stone, Vec<Grid>), RenderJobError> {
    let job = Job::new(dir.to_path_buf(), dir.join("unused.exr"));
    let (mesh, stone_name, seed, grids) = load_input(&job)?;
    let spec = load_stone(&stone_name)?;
    Ok((mesh, Stone::new(&spec, seed), grids))
}

/// The default sun: from above the camera's left, a little behind it.
fn default_sun(camera: &Camera) -> Light {
    let [r, u, b] = defaults::SUN_IN_VIEW;
    let (right, up, back) = camera.frame();
    Light::Sun {
        direction: (right * r + up * u + back * b).normalize(),
        irradiance: [defaults::SUN_IRRADIANCE; 3],
        half_angle: defaults::SUN_HALF_ANGLE_DEG.to_radians(),
    }
}

/// Writes the EXR, then the preview; a failed preview removes the EXR, so
/// that a job leaves both or neither.
fn write_frame(job: &Job, frame: &Frame, preview: &Path) -> Result<(), RenderJobError> {
    crate::io::exr::write(&job.output, frame)?;
    let rgb = frame.preview_srgb8(job.exposure);
    let png = crate::io::png::write_rgb8(preview, &rgb, frame.width as u32, frame.height as u32);
    if let Err(source) = png {
        let _ = std::fs::remove_file(&job.output);
        return Err(RenderJobError::Preview {
            path: preview.to_path_buf(),
            source,
        });
    }
    Ok(())
}
