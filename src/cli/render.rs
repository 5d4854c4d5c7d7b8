//! `stoneweather render`: its arguments and their parsing.

use anyhow::{bail, Result};
use clap::Args;
use glam::DVec3;
use std::path::PathBuf;
use stoneweather::num::Num;
use stoneweather::pipeline::render::{defaults, CameraSpec, EnvironmentSpec, Job};
use stoneweather::render::{Light, Tracking};

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// A mesh (OBJ, PLY, glTF, USD), rendered as fresh stone, or a `weather`
    /// output folder, whose weathered surface is rendered in its stone.
    input: PathBuf,
    /// The frame to write (atomically), .exr; the PNG preview goes beside it.
    #[arg(short, long)]
    output: PathBuf,
    #[arg(long, default_value_t = defaults::WIDTH)]
    width: usize,
    #[arg(long, default_value_t = defaults::HEIGHT)]
    height: usize,
    /// Samples per pixel.
    #[arg(long, default_value_t = defaults::SPP)]
    spp: usize,
    /// The seed of the samples and photons.
    #[arg(long, default_value_t = defaults::SEED)]
    seed: u64,
    /// Photons stored in the volume photon map; 0 renders by path tracing
    /// alone (unbiased, slower).
    #[arg(long, default_value_t = defaults::PHOTONS)]
    photons: usize,
    /// EYE_X,EYE_Y,EYE_Z,TARGET_X,TARGET_Y,TARGET_Z,UP_X,UP_Y,UP_Z,FOV in
    /// metres and degrees (default: a USD stage's camera, else a view that
    /// frames the asset).
    #[arg(long, allow_hyphen_values = true)]
    camera: Option<String>,
    /// The Camera prim of a USD stage input to render through (default: the
    /// stage's first camera, if it has one).
    #[arg(long)]
    camera_prim: Option<String>,
    /// A light, repeatable: `point:X,Y,Z,INTENSITY` (m, W/sr) or
    /// `sun:X,Y,Z,IRRADIANCE[,RADIUS_DEG]` (toward the sun, W/m²). Default: a
    /// sun above the camera's left.
    #[arg(long, allow_hyphen_values = true)]
    light: Vec<String>,
    /// The environment: `R,G,B` radiance, or a lat-long .exr.
    #[arg(long)]
    env: Option<String>,
    /// Preset or stone file (.toml) for a mesh input.
    #[arg(long, default_value = defaults::STONE)]
    stone: String,
    /// The seed of the stone's pattern for a mesh input (as `weather --seed`).
    #[arg(long, default_value_t = stoneweather::pipeline::weather::defaults::SEED)]
    stone_seed: u64,
    /// The paper's surface roughness exponent k (1: polished).
    #[arg(long, default_value_t = defaults::ROUGHNESS)]
    roughness: f64,
    /// GGX roughness α of a microfacet surface, 0 (smooth, the default) to
    /// 1: spreads the glints and the light let in.
    #[arg(long, default_value_t = 0.0)]
    ggx_alpha: f64,
    /// A diffuse ground under the asset, touching its lowest point: its
    /// albedo, `A` or `R,G,B` from 0 to 1.
    #[arg(long)]
    ground: Option<String>,
    /// Distance sampling: delta (unbiased) or march (the paper's).
    #[arg(long, default_value = "delta", value_parser = ["delta", "march"])]
    tracking: String,
    /// Delta tracking's majorant grid: cells along the asset's longest axis,
    /// each with its own bound on the medium (1: one global bound).
    #[arg(long, default_value_t = stoneweather::render::majorant::DEFAULT_CELLS)]
    majorant_cells: usize,
    /// Stops of exposure for the PNG preview.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    exposure: f64,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

impl RenderArgs {
    pub fn run(self) -> Result<()> {
        let mut job = Job::new(self.input, self.output);
        job.width = self.width;
        job.height = self.height;
        job.spp = self.spp;
        job.seed = self.seed;
        job.photons = self.photons;
        job.camera = self.camera.as_deref().map(parse_camera).transpose()?;
        job.camera_prim = self.camera_prim;
        job.lights = self
            .light
            .iter()
            .map(|s| parse_light(s))
            .collect::<Result<_>>()?;
        if let Some(env) = self.env {
            job.environment = parse_env(&env)?;
        }
        job.stone = self.stone;
        job.stone_seed = self.stone_seed;
        job.roughness = self.roughness;
        job.alpha = self.ggx_alpha;
        job.ground = self.ground.as_deref().map(parse_ground).transpose()?;
        job.tracking = if self.tracking == "march" {
            Tracking::March
        } else {
            Tracking::Delta
        };
        job.majorant_cells = self.majorant_cells;
        job.exposure = self.exposure;
        let summary = stoneweather::pipeline::render::run(&job)?;
        crate::print_summary(&summary, self.json)
    }
}

/// Comma-separated finite numbers.
fn numbers(flag: &str, s: &str) -> Result<Vec<f64>> {
    s.split(',')
        .map(|c| match c.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => bail!("{flag} {s:?}: {c:?} is not a finite number"),
        })
        .collect()
}

fn parse_camera(s: &str) -> Result<CameraSpec> {
    let v = numbers("--camera", s)?;
    let [ex, ey, ez, tx, ty, tz, ux, uy, uz, fov] = v[..] else {
        bail!("--camera {s:?}: expected EYE,TARGET,UP (three numbers each) and FOV: 10 numbers");
    };
    Ok(CameraSpec {
        eye: DVec3::new(ex, ey, ez),
        target: DVec3::new(tx, ty, tz),
        up: DVec3::new(ux, uy, uz),
        fov,
    })
}

fn parse_light(s: &str) -> Result<Light> {
    let Some((kind, rest)) = s.split_once(':') else {
        bail!("--light {s:?}: expected point:X,Y,Z,INTENSITY or sun:X,Y,Z,IRRADIANCE[,RADIUS_DEG]");
    };
    let v = numbers("--light", rest)?;
    match (kind, &v[..]) {
        ("point", &[x, y, z, i]) if i >= 0.0 => Ok(Light::Point {
            position: DVec3::new(x, y, z),
            intensity: [i; 3],
        }),
        ("sun", &[x, y, z, e, ref radius @ ..]) if e >= 0.0 && radius.len() <= 1 => {
            let deg = radius
                .first()
                .copied()
                .unwrap_or(defaults::SUN_HALF_ANGLE_DEG);
            if !(0.0..=45.0).contains(&deg) {
                bail!(
                    "--light {s:?}: the sun's angular radius {}°: expected 0 to 45 degrees",
                    Num(deg)
                );
            }
            let Some(direction) = DVec3::new(x, y, z).try_normalize() else {
                bail!("--light {s:?}: the direction toward the sun is zero");
            };
            Ok(Light::Sun {
                direction,
                irradiance: [e; 3],
                half_angle: deg.to_radians(),
            })
        }
        _ => bail!(
            "--light {s:?}: expected point:X,Y,Z,INTENSITY or sun:X,Y,Z,IRRADIANCE[,RADIUS_DEG] \
             with a power of 0 or more"
        ),
    }
}

fn parse_env(s: &str) -> Result<EnvironmentSpec> {
    if s.to_ascii_lowercase().ends_with(".exr") {
        return Ok(EnvironmentSpec::File(PathBuf::from(s)));
    }
    let v = numbers("--env", s)?;
    match v[..] {
        [r, g, b] if r >= 0.0 && g >= 0.0 && b >= 0.0 => Ok(EnvironmentSpec::Constant([r, g, b])),
        _ => bail!("--env {s:?}: expected R,G,B (radiance 0 or more) or a lat-long .exr file"),
    }
}

fn parse_ground(s: &str) -> Result<[f64; 3]> {
    let v = numbers("--ground", s)?;
    let rgb = match v[..] {
        [a] => [a; 3],
        [r, g, b] => [r, g, b],
        _ => bail!("--ground {s:?}: expected an albedo A or R,G,B"),
    };
    if !rgb.iter().all(|x| (0.0..=1.0).contains(x)) {
        bail!("--ground {s:?}: expected an albedo from 0 to 1 per channel");
    }
    Ok(rgb)
}
