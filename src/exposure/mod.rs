//! Exposure (Dorsey et al. 1999, section 6): where the environment acts on the
//! stone, as per-vertex maps in [0, 1] that the slabs will sample.
//!
//! - `wetness`, from visibility to a directional rain source ([`rain`]);
//! - `deposit`, from accessibility (Miller 1994, `access`) combined with
//!   visibility to area deposit sources: the sky, the wind's side when the
//!   rain comes from one (`--rain-dir`: the wind that drives it brings
//!   airborne particles too), and the ground, whose splashed soil reaches
//!   the lower [`SPLASH_HEIGHT`] of the stone wherever it sees the ground;
//! - `salt`, an exposure map for salts: rising damp from the ground and airborne
//!   salts that rain does not wash off.
//!
//! Everything is computed over the mesh BVH by ray casts and closest-point
//! queries, per vertex in parallel; each vertex's value depends only on the mesh
//! and the options, so the maps are the same whatever the thread count.

pub(crate) mod access;
pub mod directions;
pub mod rain;

use crate::mesh::{Bvh, Mesh};
use crate::num::{Num, Nums3};
use glam::DVec3;
use rayon::prelude::*;

/// The names of the maps, as vertex attributes and USD primvars.
pub const MAP_NAMES: [&str; 3] = ["wetness", "deposit", "salt"];

/// An area source of airborne deposits: a cone of directions toward it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepositSource {
    /// Unit vector from the stone toward the source.
    pub(crate) direction: DVec3,
    /// Half-angle of the cone the source fills, radians (π/2: a whole hemisphere).
    pub(crate) half_angle: f64,
    /// Relative weight among the sources.
    pub(crate) weight: f64,
    /// For a source at the ground: the height above the mesh's lowest point
    /// over which it fades by 1/e, m. Such a source adds to the deposit
    /// the others give (which are averaged by weight) instead of sharing it.
    pub(crate) fade: Option<f64>,
}

/// Weight of the soil that rain splashes from the ground onto the stone's
/// base, against the sky's 1.
pub const SPLASH_WEIGHT: f64 = 0.5;
/// Height over which the ground's splash fades by 1/e, m (splash and
/// soiling reach some 0.3 m up a wall).
pub const SPLASH_HEIGHT: f64 = 0.3;
/// Weight of the airborne deposits a directed rain's wind brings from its
/// side, against the sky's 1.
pub const WIND_WEIGHT: f64 = 0.5;
/// Half-angle of the wind's cone of deposits, radians (30°).
pub const WIND_SPREAD: f64 = std::f64::consts::FRAC_PI_6;

/// The default rain's cone around the vertical, radians (45°): rain driven
/// by winds from every side, so that an upright face open to the sky is
/// wetted 0.18 as much as a horizontal top (the mean of max(0, n·ω) over
/// the cone against that of the vertical). The driving-rain relation
/// R_wdr ≈ 0.22 U R_h (ISO 15927-3) gives a fifth of the horizontal catch
/// for a 3 m/s wind averaged over every side; with still, vertical rain an
/// upright face would stay dry.
pub const WIND_DRIVEN_SPREAD: f64 = std::f64::consts::FRAC_PI_4;
/// The cone around a rain direction given (`--rain-dir`), radians (15°:
/// drops do not all fall parallel).
pub const DIRECTED_SPREAD: f64 = 15.0 * std::f64::consts::PI / 180.0;

/// What the maps are computed from. [`Options::for_mesh`] gives the defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Unit direction the rain falls in (0, -1, 0 for a Y-up mesh in still air).
    pub(crate) rain_dir: DVec3,
    /// Half-angle of the cone of rain directions around `rain_dir`, radians:
    /// [`WIND_DRIVEN_SPREAD`] for the default rain, [`DIRECTED_SPREAD`]
    /// for a direction given.
    pub(crate) rain_spread: f64,
    /// Rays per vertex toward the rain and toward each deposit source (default 64).
    pub(crate) rays: usize,
    /// Deposit sources (default: the sky, the hemisphere above the up axis).
    pub(crate) sources: Vec<DepositSource>,
    /// Accessibility is the tangent-sphere radius divided by this, clamped to 1,
    /// meters (default a tenth of the bounding-box diagonal).
    pub max_radius: f64,
    /// How much accessibility keeps deposits away, in [0, 1] (default 0.8):
    /// `deposit = visibility × (1 - k · accessibility)`.
    pub(crate) accessibility_weight: f64,
    /// Unit up vector (the mesh's up axis).
    pub(crate) up: DVec3,
    /// Height over which rising damp fades by 1/e, meters (default 15 % of the
    /// mesh's height).
    pub(crate) damp_height: f64,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ExposureError {
    #[error("rain direction {} has no direction (expected a finite, non-zero vector)", Nums3::from(*.0))]
    RainDir(DVec3),
    #[error("{0}")]
    Option(String),
}

impl Options {
    /// Rays per vertex toward the rain and toward the sky.
    pub const DEFAULT_RAYS: usize = 64;

    /// The defaults for a mesh: wind-driven rain around its up axis
    /// ([`WIND_DRIVEN_SPREAD`]), the sky as the deposit source.
    pub fn for_mesh(mesh: &Mesh) -> Options {
        let up = mesh.provenance.up_axis.vector();
        let (lo, hi) = mesh.bounds().unwrap_or((DVec3::ZERO, DVec3::ONE));
        let diag = (hi - lo).length().max(1e-9);
        let height = (hi - lo).dot(up).abs().max(1e-3 * diag);
        Options {
            rain_dir: -up,
            rain_spread: WIND_DRIVEN_SPREAD,
            rays: Self::DEFAULT_RAYS,
            sources: vec![
                DepositSource {
                    direction: up,
                    half_angle: std::f64::consts::FRAC_PI_2,
                    weight: 1.0,
                    fade: None,
                },
                DepositSource {
                    direction: -up,
                    half_angle: std::f64::consts::FRAC_PI_2,
                    weight: SPLASH_WEIGHT,
                    fade: Some(SPLASH_HEIGHT),
                },
            ],
            max_radius: 0.1 * diag,
            accessibility_weight: 0.8,
            up,
            damp_height: 0.15 * height,
        }
    }

    /// Sets the rain direction (with the cone of [`DIRECTED_SPREAD`] around
    /// it), refusing zero or non-finite vectors.
    pub fn with_rain_dir(mut self, d: DVec3) -> Result<Options, ExposureError> {
        if !d.is_finite() || d.length() < 1e-12 {
            return Err(ExposureError::RainDir(d));
        }
        self.rain_dir = d.normalize();
        self.rain_spread = DIRECTED_SPREAD;
        self.sources.push(DepositSource {
            direction: -self.rain_dir,
            half_angle: WIND_SPREAD,
            weight: WIND_WEIGHT,
            fade: None,
        });
        Ok(self)
    }

    fn check(&self) -> Result<(), ExposureError> {
        let bad = |m: String| Err(ExposureError::Option(m));
        if !(1..=4096).contains(&self.rays) {
            return bad(format!("rays {} (expected 1 to 4096)", self.rays));
        }
        if !(self.rain_spread.is_finite()
            && (0.0..=std::f64::consts::FRAC_PI_2).contains(&self.rain_spread))
        {
            return bad(format!(
                "rain spread {} rad (expected 0 to π/2)",
                Num(self.rain_spread)
            ));
        }
        if !(self.max_radius.is_finite() && self.max_radius > 0.0) {
            return bad(format!(
                "max radius {} (expected > 0)",
                Num(self.max_radius)
            ));
        }
        if !(self.damp_height.is_finite() && self.damp_height > 0.0) {
            return bad(format!(
                "damp height {} (expected > 0)",
                Num(self.damp_height)
            ));
        }
        Ok(())
    }
}

/// The three maps, one value per vertex, each in [0, 1].
#[derive(Clone, Debug, PartialEq)]
pub struct Maps {
    pub wetness: Vec<f32>,
    pub deposit: Vec<f32>,
    pub salt: Vec<f32>,
    /// Accessibility in [0, 1] (the tangent-sphere radius over the maximum).
    pub accessibility: Vec<f32>,
}

impl Maps {
    /// The maps by name, in [`MAP_NAMES`] order.
    pub fn named(&self) -> [(&'static str, &Vec<f32>); 3] {
        [
            ("wetness", &self.wetness),
            ("deposit", &self.deposit),
            ("salt", &self.salt),
        ]
    }

    /// A vertex color for viewers: red = deposit, green = salt, blue = wetness.
    pub fn color(&self, i: usize) -> [f32; 3] {
        [self.deposit[i], self.salt[i], self.wetness[i]]
    }
}

/// Computes the maps for every vertex of `mesh`.
pub fn compute(mesh: &Mesh, options: &Options) -> Result<Maps, ExposureError> {
    options.check()?;
    let bvh = Bvh::new(mesh);
    let normals = directions::vertex_normals(mesh);
    let (lo, hi) = mesh.bounds().unwrap_or((DVec3::ZERO, DVec3::ZERO));
    let eps = 1e-6 * (hi - lo).length().max(1e-9);
    let rain = rain::Directional::new(options.rain_dir, options.rain_spread, options.rays);
    let sources: Vec<(rain::Directional, f64, Option<f64>)> = options
        .sources
        .iter()
        .map(|s| {
            (
                rain::Directional::new(-s.direction, s.half_angle, options.rays),
                s.weight,
                s.fade,
            )
        })
        .collect();
    let total_weight: f64 = sources
        .iter()
        .filter(|s| s.2.is_none())
        .map(|s| s.1)
        .sum::<f64>()
        .max(1e-300);
    let ground = mesh
        .positions
        .iter()
        .map(|p| p.dot(options.up))
        .fold(f64::INFINITY, f64::min);
    let per_vertex: Vec<[f32; 4]> = (0..mesh.positions.len())
        .into_par_iter()
        .map(|i| {
            let (p, n) = (mesh.positions[i], normals[i]);
            if n == DVec3::ZERO {
                return [0.0; 4];
            }
            let wet = rain.exposure(&bvh, p, n, eps);
            let height = (p.dot(options.up) - ground).max(0.0);
            let (mut vis, mut splash) = (0.0, 0.0);
            for (s, w, fade) in &sources {
                match fade {
                    None => vis += w * s.exposure(&bvh, p, n, eps) / total_weight,
                    Some(h) => {
                        let f = w * (-height / h).exp();
                        if f > 1e-4 {
                            splash += f * s.exposure(&bvh, p, n, eps);
                        }
                    }
                }
            }
            let a = access::accessibility(&bvh, p, n, options.max_radius, eps);
            let deposit = vis * (1.0 - options.accessibility_weight * a) + splash;
            let damp = (-height / options.damp_height).exp();
            let salt = damp.max(deposit * (1.0 - wet));
            [wet, deposit, salt, a].map(|v| v.clamp(0.0, 1.0) as f32)
        })
        .collect();
    Ok(Maps {
        wetness: per_vertex.iter().map(|v| v[0]).collect(),
        deposit: per_vertex.iter().map(|v| v[1]).collect(),
        salt: per_vertex.iter().map(|v| v[2]).collect(),
        accessibility: per_vertex.iter().map(|v| v[3]).collect(),
    })
}
