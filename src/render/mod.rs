//! The reference renderer: Monte Carlo subsurface scattering through the
//! stone as a participating medium (section 5 of Dorsey et al. 1999).
//!
//! A scene is the stone's surface as a dielectric [`boundary`], the
//! [`medium`] inside it (the quarry's stone, sampled at full resolution), the
//! stone's two-lobed [`phase`] function, [`light`]s and an environment, seen
//! by a pinhole [`camera`]. The [`integrator`] traces paths through it; the
//! [`film`] keeps each pixel's mean and variance and the AOVs (albedo, normal,
//! depth, direct and indirect light).
//!
//! The module is pure and deterministic: a pixel's samples draw from streams
//! keyed by the seed and the pixel, so an image is the same whatever the
//! number of threads. Files are read and written by `io::exr` and
//! `pipeline::render`.

pub mod boundary;
pub mod camera;
pub mod film;
pub mod grid_medium;
pub mod ground;
pub mod integrator;
pub mod light;
pub mod majorant;
pub mod medium;
pub mod microfacet;
pub mod phase;
pub mod photon;
pub mod rng;
#[cfg(test)]
pub(crate) mod stats;
#[cfg(test)]
mod tests;
pub mod weathering;

pub use boundary::Boundary;
pub use camera::Camera;
pub use film::Frame;
pub use grid_medium::GridMedium;
pub use ground::Ground;
pub use integrator::Tracking;
pub use light::{Environment, Light};
pub use medium::{Coefficients, Medium, StoneMedium};
pub use phase::TwoLobe;
pub use weathering::Weathering;

use crate::mesh::{Bvh, Mesh};
use glam::DVec3;
use rayon::prelude::*;
use rng::Rng;

/// Everything a path can meet.
pub struct Scene {
    bvh: Bvh,
    /// Triangle corners in the mesh's order (the BVH's hit indices).
    triangles: Vec<[DVec3; 3]>,
    /// Offset along a ray below which its own start surface is ignored (m).
    epsilon: f64,
    pub boundary: Boundary,
    pub medium: Medium,
    majorant: [f64; 3],
    minorant: [f64; 3],
    /// Per-cell bounds on σt over the surface's box, for delta tracking.
    majorants: majorant::MajorantGrid,
    pub phase: TwoLobe,
    pub lights: Vec<Light>,
    pub environment: Environment,
    pub tracking: Tracking,
    /// The volume photon map; without one, paths random-walk to the end.
    pub photons: Option<photon::PhotonMap>,
    /// With a photon map: the collisions a camera path makes (gathering
    /// direct light at each) before it looks the rest up in the map.
    pub gather: usize,
    /// An optional diffuse ground plane.
    pub ground: Option<Ground>,
    /// The bounding sphere of the surface, m.
    center: DVec3,
    radius: f64,
}

impl Scene {
    /// The stone's surface `mesh` (metres) holding `medium`.
    pub fn new(
        mesh: &Mesh,
        boundary: Boundary,
        medium: Medium,
        phase: TwoLobe,
        lights: Vec<Light>,
        environment: Environment,
    ) -> Scene {
        let triangles: Vec<[DVec3; 3]> = mesh
            .triangles
            .iter()
            .map(|t| t.map(|v| mesh.positions[v as usize]))
            .collect();
        let (lo, hi) = mesh.bounds().unwrap_or((DVec3::ZERO, DVec3::ZERO));
        let size = (hi - lo).abs().max_element().max(1e-9);
        let majorant = medium.majorant();
        let minorant = medium.minorant();
        let majorants = majorant_grid(&medium, lo, hi, majorant::DEFAULT_CELLS);
        Scene {
            bvh: Bvh::new(triangles.as_slice()),
            triangles,
            epsilon: size * 1e-7,
            boundary,
            medium,
            majorant,
            minorant,
            majorants,
            phase,
            lights,
            environment,
            tracking: Tracking::Delta,
            photons: None,
            gather: photon::GATHER,
            ground: None,
            center: (lo + hi) / 2.0,
            radius: ((hi - lo).length() / 2.0).max(1e-9),
        }
    }
}

impl Scene {
    /// Delta tracking with `cells` majorant cells along the surface box's
    /// longest axis (1: one global majorant).
    pub fn set_majorant_cells(&mut self, cells: usize) {
        let (lo, hi) = self.bounds();
        self.majorants = majorant_grid(&self.medium, lo, hi, cells);
    }

    /// The majorant grid's cells along x, y, z.
    pub fn majorant_dims(&self) -> [usize; 3] {
        self.majorants.dims()
    }

    /// The surface's bounding box, m.
    fn bounds(&self) -> (DVec3, DVec3) {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for p in self.triangles.iter().flatten() {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        if lo.is_finite() && hi.is_finite() {
            (lo, hi)
        } else {
            (DVec3::ZERO, DVec3::ZERO)
        }
    }
}

/// The majorant grid of `medium` over the box `[lo, hi]`, padded a little so
/// that points on the surface fall inside it.
fn majorant_grid(medium: &Medium, lo: DVec3, hi: DVec3, cells: usize) -> majorant::MajorantGrid {
    let pad = DVec3::splat((hi - lo).max_element().max(1e-9) * 1e-6);
    let global = medium.majorant();
    if cells <= 1 {
        return majorant::MajorantGrid::uniform(lo - pad, hi + pad, global);
    }
    let grid = majorant::MajorantGrid::new(lo - pad, hi + pad, cells, global, |a, b| {
        medium.majorant_in(a, b)
    });
    if grid.is_uniform() {
        // Every cell holds the global bound (fresh stone): skip the walk.
        return majorant::MajorantGrid::uniform(lo - pad, hi + pad, global);
    }
    grid
}

/// The image and its sampling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    pub width: usize,
    pub height: usize,
    /// Samples per pixel; each traces one path per colour channel.
    pub spp: usize,
    pub seed: u64,
}

/// Renders `scene` through `camera`.
pub fn render(scene: &Scene, camera: &Camera, settings: &Settings) -> Frame {
    render_with_progress(scene, camera, settings, &|_| {}, &|| false)
        .unwrap_or_else(|| unreachable!("a render never cancelled returns its frame"))
}

/// Renders `scene` through `camera`, calling `row_done(y)` as each row of
/// pixels is finished (from any thread, in any order); the pixels do not
/// depend on it. Rows not yet begun when `cancelled()` turns true are
/// skipped and no frame is returned.
pub fn render_with_progress(
    scene: &Scene,
    camera: &Camera,
    settings: &Settings,
    row_done: &(dyn Fn(usize) + Sync),
    cancelled: &(dyn Fn() -> bool + Sync),
) -> Option<Frame> {
    let Settings {
        width,
        height,
        spp,
        seed,
    } = *settings;
    let rows: Vec<Option<Vec<film::Pixel>>> = (0..height)
        .into_par_iter()
        .map(|y| {
            if cancelled() {
                return None;
            }
            let row = (0..width)
                .map(|x| render_pixel(scene, camera, settings, x, y, seed, spp))
                .collect();
            row_done(y);
            Some(row)
        })
        .collect();
    let rows: Vec<Vec<film::Pixel>> = rows.into_iter().collect::<Option<_>>()?;
    if cancelled() {
        return None;
    }
    Some(Frame::from_pixels(
        width,
        height,
        spp,
        seed,
        rows.into_iter().flatten().collect(),
    ))
}

fn render_pixel(
    scene: &Scene,
    camera: &Camera,
    settings: &Settings,
    x: usize,
    y: usize,
    seed: u64,
    spp: usize,
) -> film::Pixel {
    let mut px = film::Pixel::default();
    let pixel = (y * settings.width + x) as u64;
    for s in 0..spp {
        let mut rng = Rng::new(seed, pixel * spp as u64 + s as u64);
        let [jx, jy] = rng.next2();
        let u = (x as f64 + jx) / settings.width as f64;
        let v = (y as f64 + jy) / settings.height as f64;
        let d = camera.ray(u, v);
        let hit = scene.first_hit(camera.eye, d);
        let mut radiance = [integrator::PathRadiance::default(); 3];
        for (c, r) in radiance.iter_mut().enumerate() {
            *r = scene.trace(camera.eye, d, c, &mut rng);
        }
        px.add(
            &radiance,
            hit.map(|h| film::Surface {
                albedo: scene.medium.color(h.point),
                normal: h.normal,
                depth: camera.depth(h.point),
            }),
        );
    }
    px
}
