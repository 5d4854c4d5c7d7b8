//! The volume photon map (Jensen and Christensen 1998): light's multiply
//! scattered flux inside the stone, stored where photons scatter and looked
//! up by the camera paths instead of following them on.
//!
//! Photons leave the lights and the environment toward the scene's bounding
//! sphere, refract through the boundary (reflected or transmitted with the
//! Fresnel probabilities), and random-walk through the medium by delta
//! tracking, surviving each collision with probability σs/σt. A collision is
//! stored when the photon has scattered before, or when it came from the
//! environment: single scattering from the lights is what the camera paths'
//! shadow rays already estimate (see `integrator`). Each stored photon keeps
//! its position, direction of travel and flux ΔΦ (W), per colour channel.
//!
//! Photons are stored at every collision, before absorption is decided, so
//! their flux per volume and solid angle is σt L: the density estimate over
//! the k nearest photons, r the k-th's distance, is
//!
//! `σt ∫ p L dω' ≈ Σ p(d_p, -d) ΔΦ_p / (4/3 π r³)`,
//!
//! and a camera path at a collision, its weight already multiplied by the
//! albedo σs/σt, adds that divided by σt, then ends. Where the k nearest
//! reach beyond [`DIFFUSION_RADII`] diffusion lengths the map is too sparse to
//! resolve the light's fall with depth; the path walks on by path tracing and
//! tries again later. Near the surface the
//! sphere reaches out of the stone, where no photon can be; the volume is
//! that of the sphere less the cap beyond the surface, taken flat at the
//! collision's depth below the last boundary the path crossed (without it the
//! estimate falls short by up to half at the surface, and converges only as
//! fast as r shrinks, N^-1/3).
//!
//! Long random walks would store hundreds of correlated photons each, so a
//! collision is kept with probability `q` (its flux divided by q): a pilot
//! pass measures the stored collisions per photon and `q` keeps about
//! [`STORED_PER_PATH`] of them, with enough photons emitted to store the
//! requested count. Photon `i` of channel `c` draws from its own stream, so
//! the map is the same whatever the number of threads.

use super::integrator::Flight;
use super::light::{sample_cone, Environment, Light};
use super::phase::orthonormal;
use super::rng::Rng;
use super::Scene;
use glam::DVec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;
use std::f64::consts::PI;
use std::num::NonZero;

/// The collisions a camera path makes before it looks up the map: the walk
/// carries its lookup a few gathering radii from where it entered, so that the
/// samples of a pixel average over many photons' neighbourhoods instead of
/// all meeting the same few (the blotches of a lookup at the first
/// collision, whose spread is a mean free path, far less than the radius).
pub const GATHER: usize = 32;
/// The largest gathering radius in diffusion lengths `1/σtr`, with
/// `σtr = √(3 σa (σa + σs (1 - ḡ)))` of the medium's mean coefficients: the
/// fluence near a lit surface falls by e over a diffusion length, so a wider
/// sphere would average light from depths that do not see it.
pub const DIFFUSION_RADII: f64 = 2.0;
/// Photons the density estimate gathers.
pub const NEAREST: usize = 64;
/// The stored collisions kept per photon path, on average.
pub const STORED_PER_PATH: f64 = 2.0;
/// Photons per channel of the pilot pass.
const PILOT: usize = 64;
/// The most photons emitted per stored photon asked for.
const MAX_EMITTED_PER_STORED: usize = 64;
/// Boundary events and collisions a photon may make.
const MAX_EVENTS: usize = 1_000_000;
/// Salt of the photons' random streams (apart from the camera paths').
const SEED_SALT: u64 = 0x5048_4f54_4f4e_5321;

/// One stored photon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Photon {
    pub position: [f32; 3],
    /// Unit direction of travel when it scattered.
    pub direction: [f32; 3],
    /// Flux, W.
    pub power: f32,
}

/// The photons of one colour channel and their kd-tree.
pub struct ChannelMap {
    pub photons: Vec<Photon>,
    tree: Option<ImmutableKdTree<f32, 3>>,
    /// Photons emitted for this channel.
    pub emitted: usize,
}

/// The volume photon map, per channel.
pub struct PhotonMap {
    pub channels: [ChannelMap; 3],
    /// The largest gathering radius per channel, m.
    pub max_radius: [f64; 3],
    /// Whether a sparse neighbourhood sends the path on (the default), or is
    /// estimated over the largest sphere all the same (the map alone, as the
    /// convergence test measures it).
    pub fallback: bool,
}

/// Where a photon comes from.
#[derive(Clone, Copy, Debug)]
enum Emitter {
    Light(usize),
    Environment,
}

impl PhotonMap {
    /// Traces photons through `scene` until about `stored` are stored over
    /// the three channels, drawing from `seed`.
    pub fn build(scene: &Scene, stored: usize, seed: u64) -> PhotonMap {
        let g = scene.phase.mean_cosine();
        let max_radius = [0, 1, 2].map(|c| {
            let k = scene.medium.mean();
            let a = k.sigma_a[c];
            let sigma_tr = (3.0 * a * (a + k.sigma_s[c] * (1.0 - g))).sqrt();
            let diffusion = if sigma_tr > 0.0 {
                DIFFUSION_RADII / sigma_tr
            } else {
                f64::INFINITY
            };
            (scene.radius * 0.1).min(diffusion)
        });
        let channels = [0, 1, 2].map(|c| {
            let emitters = emitters(scene, c);
            let target = stored.div_ceil(3);
            if emitters.is_empty() || target == 0 {
                return ChannelMap {
                    photons: Vec::new(),
                    tree: None,
                    emitted: 0,
                };
            }
            let pilot: usize = (0..PILOT)
                .into_par_iter()
                .map(|i| trace(scene, &emitters, c, i, seed, 1.0, 1.0).len())
                .sum();
            let per_path = pilot as f64 / PILOT as f64;
            let q = if per_path > STORED_PER_PATH {
                STORED_PER_PATH / per_path
            } else {
                1.0
            };
            let emitted = if per_path > 0.0 {
                ((target as f64 / (per_path * q)).ceil() as usize)
                    .clamp(PILOT, target.saturating_mul(MAX_EMITTED_PER_STORED))
            } else {
                PILOT
            };
            let scale = 1.0 / emitted as f64;
            let photons: Vec<Photon> = (0..emitted)
                .into_par_iter()
                .flat_map_iter(|i| trace(scene, &emitters, c, i, seed, q, scale))
                .collect();
            let points: Vec<[f32; 3]> = photons.iter().map(|p| p.position).collect();
            let tree = ImmutableKdTree::new_from_slice(&points).ok();
            ChannelMap {
                photons,
                tree,
                emitted,
            }
        });
        PhotonMap {
            channels,
            max_radius,
            fallback: true,
        }
    }

    /// Photons stored over all channels.
    pub fn len(&self) -> usize {
        self.channels.iter().map(|c| c.photons.len()).sum()
    }

    /// Whether no photon was stored.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `σt ∫ p L dω'` at `x` toward `-d` in channel `c` (W/m³/sr), `x` at
    /// `depth` below the surface: see the module doc. `None` where fewer than
    /// [`NEAREST`] photons lie within the largest radius: the map is too
    /// sparse here, and the path walks on.
    pub fn collision_density(
        &self,
        scene: &Scene,
        x: DVec3,
        d: DVec3,
        c: usize,
        depth: f64,
    ) -> Option<f64> {
        let map = &self.channels[c];
        let Some(tree) = &map.tree else {
            // No photon at all: this channel's light is dark.
            return map.photons.is_empty().then_some(0.0);
        };
        let k = NonZero::new(NEAREST)?;
        let q = [x.x as f32, x.y as f32, x.z as f32];
        let r2_max = (self.max_radius[c] * self.max_radius[c]) as f32;
        let found = tree
            .query(&q)
            .nearest_n::<SquaredEuclidean<f32>>(k)
            .within(r2_max)
            .execute();
        let sparse = found.len() < NEAREST;
        if sparse && (self.fallback || found.is_empty()) {
            return if self.fallback { None } else { Some(0.0) };
        }
        let r2 = if sparse {
            f64::from(r2_max)
        } else {
            found
                .iter()
                .map(|f| f64::from(f.distance))
                .fold(0.0, f64::max)
        };
        // Over the k nearest, the k-th on the sphere's edge is left out: the
        // mean of (k - 1)/V(r_k) is the density, that of k/V(r_k) is not.
        let inner = if sparse {
            &found[..]
        } else {
            &found[..found.len() - 1]
        };
        let mut sum = 0.0;
        for f in inner {
            let p = &map.photons[f.item as usize];
            let dp = DVec3::new(
                f64::from(p.direction[0]),
                f64::from(p.direction[1]),
                f64::from(p.direction[2]),
            );
            sum += scene.phase.eval(-dp.dot(d)) * f64::from(p.power);
        }
        let r = r2.sqrt().max(1e-12);
        // The part of the gathering sphere beyond a flat surface at `depth`
        // holds no photons.
        let h = depth.clamp(0.0, r);
        let cap = PI * (r - h) * (r - h) * (2.0 * r + h) / 3.0;
        Some(sum / (4.0 / 3.0 * PI * r * r * r - cap))
    }
}

/// The emitters of channel `c` with their selection probabilities, in
/// proportion to the flux each sends toward the bounding sphere.
fn emitters(scene: &Scene, c: usize) -> Vec<(Emitter, f64)> {
    let disc = PI * scene.radius * scene.radius;
    let mut list = Vec::new();
    for (i, light) in scene.lights.iter().enumerate() {
        let flux = match *light {
            Light::Sun { irradiance, .. } => irradiance[c] * disc,
            Light::Point {
                position,
                intensity,
            } => intensity[c] * point_cone(scene, position).1,
        };
        list.push((Emitter::Light(i), flux));
    }
    let mean = match &scene.environment {
        Environment::Constant(l) => l[c],
        Environment::LatLong { texels, .. } => {
            texels.iter().map(|t| f64::from(t[c])).sum::<f64>() / texels.len().max(1) as f64
        }
    };
    list.push((Emitter::Environment, mean * 4.0 * PI * disc));
    let total: f64 = list.iter().map(|e| e.1).sum();
    if !(total > 0.0) {
        return Vec::new();
    }
    list.into_iter()
        .filter(|e| e.1 > 0.0)
        .map(|(e, f)| (e, f / total))
        .collect()
}

/// The cone from a point light toward the bounding sphere: its half-angle's
/// cosine and its solid angle (the whole sphere from inside).
fn point_cone(scene: &Scene, position: DVec3) -> (f64, f64) {
    let dist = (scene.center - position).length();
    if dist > scene.radius * 1.001 {
        let cos_max = (1.0 - (scene.radius / dist).powi(2)).max(0.0).sqrt();
        (cos_max, 2.0 * PI * (1.0 - cos_max))
    } else {
        (-1.0, 4.0 * PI)
    }
}

/// A uniform point on the disc of the bounding sphere facing `toward`, a
/// sphere diameter out along it.
fn disc_origin(scene: &Scene, toward: DVec3, u: [f64; 2]) -> DVec3 {
    let (t, b) = orthonormal(toward);
    let r = scene.radius * u[0].sqrt();
    let phi = 2.0 * PI * u[1];
    scene.center + toward * (2.0 * scene.radius) + (t * phi.cos() + b * phi.sin()) * r
}

/// A photon of channel `c` from `emitter`: its origin, direction of travel,
/// flux before the selection probability (W), and whether it came from the
/// environment.
fn emit(scene: &Scene, emitter: Emitter, c: usize, rng: &mut Rng) -> (DVec3, DVec3, f64, bool) {
    let disc = PI * scene.radius * scene.radius;
    match emitter {
        Emitter::Light(l) => match scene.lights[l] {
            Light::Sun {
                direction,
                irradiance,
                half_angle,
            } => {
                let toward = sample_cone(direction, half_angle, rng.next2());
                (
                    disc_origin(scene, toward, rng.next2()),
                    -toward,
                    irradiance[c] * disc,
                    false,
                )
            }
            Light::Point {
                position,
                intensity,
            } => {
                let (cos_max, omega) = point_cone(scene, position);
                let axis = (scene.center - position).normalize_or(DVec3::Z);
                let half = cos_max.clamp(-1.0, 1.0).acos();
                (
                    position,
                    sample_cone(axis, half, rng.next2()),
                    intensity[c] * omega,
                    false,
                )
            }
        },
        Emitter::Environment => {
            let [u, v] = rng.next2();
            let z = 1.0 - 2.0 * u;
            let s = (1.0 - z * z).max(0.0).sqrt();
            let toward = DVec3::new(s * (2.0 * PI * v).cos(), s * (2.0 * PI * v).sin(), z);
            // The ground hides the sky below the horizon.
            let below = scene.ground.is_some_and(|g| toward.dot(g.up) < 0.0);
            let l = if below {
                0.0
            } else {
                scene.environment.radiance(toward)[c]
            };
            (
                disc_origin(scene, toward, rng.next2()),
                -toward,
                l * 4.0 * PI * disc,
                true,
            )
        }
    }
}

/// Emits photon `i` of channel `c` and follows it, returning the collisions
/// it stores (each kept with probability `q`); `scale` is 1 / the photons
/// emitted.
fn trace(
    scene: &Scene,
    emitters: &[(Emitter, f64)],
    c: usize,
    i: usize,
    seed: u64,
    q: f64,
    scale: f64,
) -> Vec<Photon> {
    let mut rng = Rng::new(seed ^ SEED_SALT, (i as u64) * 3 + c as u64);
    let pick = rng.uniform();
    let mut acc = 0.0;
    let mut chosen = emitters[emitters.len() - 1];
    for e in emitters {
        acc += e.1;
        if pick < acc {
            chosen = *e;
            break;
        }
    }
    let (emitter, prob) = chosen;
    let (mut o, mut d, flux, from_env) = emit(scene, emitter, c, &mut rng);
    let power = (flux / prob * scale / q) as f32;
    let mut stored = Vec::new();
    if !(power > 0.0) {
        return stored;
    }
    let mut inside = false;
    let mut collisions = 0usize;
    // Light off the ground is indirect from its first collision on.
    let mut bounced = from_env;
    // Behind a rough boundary no shadow ray reaches a collision, so the map
    // holds first collisions too.
    let rough = scene.boundary.rough().is_some();
    for _ in 0..MAX_EVENTS {
        let (flight, hit) = if inside {
            scene.fly_inside(o, d, c, &mut rng)
        } else {
            let hit = scene.bvh.closest_hit(o, d, scene.epsilon, f64::INFINITY);
            (Flight::Through, hit)
        };
        let t_hit = hit.map_or(f64::INFINITY, |h| h.t);
        if let Flight::Collision(t, k) = flight {
            let p = o + d * t;
            collisions += 1;
            if (collisions >= 2 || bounced || rough) && rng.uniform() < q {
                stored.push(Photon {
                    position: [p.x as f32, p.y as f32, p.z as f32],
                    direction: [d.x as f32, d.y as f32, d.z as f32],
                    power,
                });
            }
            let sigma_t = k.sigma_s[c] + k.sigma_a[c];
            if rng.uniform() * sigma_t >= k.sigma_s[c] {
                break;
            }
            d = scene
                .phase
                .sample(d, [rng.uniform(), rng.uniform(), rng.uniform()])
                .0;
            o = p;
            continue;
        }
        if !inside {
            if let Some(g) = &scene.ground {
                if let Some((t_g, n)) = g.hit(o, d, scene.epsilon).filter(|h| h.0 < t_hit) {
                    // Reflected with probability ρ, keeping its power.
                    if n.dot(g.up) < 0.0 || rng.uniform() >= g.albedo[c] {
                        break;
                    }
                    o += d * t_g + n * scene.epsilon;
                    d = super::ground::Ground::bounce(n, rng.next2());
                    bounced = true;
                    continue;
                }
            }
        }
        let Some(h) = hit else {
            break;
        };
        o += d * h.t;
        let n = scene.normal(h.triangle);
        let Some((next, crossed, weight)) = scene.meet_boundary(d, n, inside, &mut rng) else {
            break;
        };
        // A rough surface's masking: the photon goes on with probability
        // `weight` ≤ 1, keeping its power.
        if weight < 1.0 && rng.uniform() >= weight {
            break;
        }
        d = next;
        // Photons carry flux: no η² scaling.
        inside ^= crossed;
    }
    stored
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::stats::chi_square_p;
    use crate::render::tests::sphere;
    use crate::render::{Boundary, Coefficients, Medium, TwoLobe};

    fn scene(lights: Vec<Light>, environment: Environment) -> Scene {
        let medium = Medium::Homogeneous(Coefficients {
            sigma_s: [1.0; 3],
            sigma_a: [0.1; 3],
        });
        let mesh = sphere(1.0, 8, 16);
        Scene::new(
            &mesh,
            Boundary::MATCHED,
            medium,
            TwoLobe::STONE,
            lights,
            environment,
        )
    }

    fn uniform_p(counts: &[f64]) -> f64 {
        let n: f64 = counts.iter().sum();
        chi_square_p(counts, &vec![n / counts.len() as f64; counts.len()])
    }

    /// The sun's photons start uniformly over the bounding sphere's disc
    /// facing it (χ² over rings of equal area and over sectors), a sphere
    /// diameter out, travelling away from the sun.
    #[test]
    fn sun_photons_cover_the_disc_uniformly() {
        let dir = DVec3::new(0.3, 0.8, 0.2).normalize();
        let s = scene(
            vec![Light::Sun {
                direction: dir,
                irradiance: [2.0; 3],
                half_angle: 0.0,
            }],
            Environment::Constant([0.0; 3]),
        );
        let (t, b) = orthonormal(dir);
        let (mut rings, mut sectors) = (vec![0.0; 16], vec![0.0; 16]);
        let mut rng = Rng::new(3, 0);
        for _ in 0..32_000 {
            let (o, d, flux, env) = emit(&s, Emitter::Light(0), 1, &mut rng);
            assert!(!env && (d + dir).length() < 1e-12);
            assert!((flux - 2.0 * PI * s.radius * s.radius).abs() < 1e-9);
            let v = o - s.center;
            assert!((v.dot(dir) - 2.0 * s.radius).abs() < 1e-9);
            let (x, y) = (v.dot(t) / s.radius, v.dot(b) / s.radius);
            let r2 = x * x + y * y;
            assert!(r2 <= 1.0 + 1e-12);
            rings[((r2 * 16.0) as usize).min(15)] += 1.0;
            let phi = y.atan2(x).rem_euclid(2.0 * PI);
            sectors[((phi / (2.0 * PI) * 16.0) as usize).min(15)] += 1.0;
        }
        assert!(uniform_p(&rings) > 1e-3 && uniform_p(&sectors) > 1e-3);
    }

    /// A point light's photons fill the cone toward the bounding sphere
    /// uniformly in solid angle (equal steps of cos θ), and carry I·Ω.
    #[test]
    fn point_photons_fill_the_cone_uniformly() {
        let at = DVec3::new(0.0, 4.0, 0.0);
        let s = scene(
            vec![Light::Point {
                position: at,
                intensity: [3.0; 3],
            }],
            Environment::Constant([0.0; 3]),
        );
        let axis = (s.center - at).normalize();
        let (cos_max, omega) = point_cone(&s, at);
        let mut bins = vec![0.0; 16];
        let mut rng = Rng::new(4, 0);
        for _ in 0..32_000 {
            let (o, d, flux, _) = emit(&s, Emitter::Light(0), 0, &mut rng);
            assert_eq!(o, at);
            assert!((flux - 3.0 * omega).abs() < 1e-9);
            let c = d.dot(axis);
            assert!(c >= cos_max - 1e-12);
            bins[(((1.0 - c) / (1.0 - cos_max) * 16.0) as usize).min(15)] += 1.0;
        }
        assert!(uniform_p(&bins) > 1e-3);
    }

    /// Environment photons arrive from directions uniform over the sphere
    /// (χ² in z bands and azimuth sectors).
    #[test]
    fn environment_photons_come_from_every_direction_alike() {
        let s = scene(Vec::new(), Environment::Constant([0.5; 3]));
        let (mut bands, mut sectors) = (vec![0.0; 16], vec![0.0; 16]);
        let mut rng = Rng::new(5, 0);
        for _ in 0..32_000 {
            let (_, d, flux, env) = emit(&s, Emitter::Environment, 2, &mut rng);
            assert!(env);
            let disc = PI * s.radius * s.radius;
            assert!((flux - 0.5 * 4.0 * PI * disc).abs() < 1e-9);
            let w = -d;
            bands[(((w.z + 1.0) / 2.0 * 16.0) as usize).min(15)] += 1.0;
            let phi = w.y.atan2(w.x).rem_euclid(2.0 * PI);
            sectors[((phi / (2.0 * PI) * 16.0) as usize).min(15)] += 1.0;
        }
        assert!(uniform_p(&bands) > 1e-3 && uniform_p(&sectors) > 1e-3);
    }

    /// The map is the same whatever the number of threads, and holds about
    /// the photons asked for.
    #[test]
    fn map_is_deterministic_and_sized() {
        let s = scene(Vec::new(), Environment::Constant([1.0; 3]));
        let build = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| PhotonMap::build(&s, 6000, 9))
        };
        let (a, b) = (build(1), build(3));
        assert!(a.len() > 4000 && a.len() < 9000, "{}", a.len());
        for c in 0..3 {
            assert_eq!(a.channels[c].photons, b.channels[c].photons);
        }
    }
}

#[cfg(test)]
mod tree_tests {
    use super::*;

    /// The kd-tree's items index the photons they were built from.
    #[test]
    fn tree_items_are_photon_indices() {
        let points: Vec<[f32; 3]> = (0..5000)
            .map(|i| {
                let mut r = Rng::new(1, i);
                let [a, b] = r.next2();
                [a as f32, b as f32, r.uniform() as f32]
            })
            .collect();
        let tree = ImmutableKdTree::new_from_slice(&points).unwrap();
        for (i, p) in points.iter().enumerate().step_by(97) {
            let k = NonZero::new(3).unwrap();
            let found = tree
                .query(p)
                .nearest_n::<SquaredEuclidean<f32>>(k)
                .within(1.0)
                .execute();
            assert_eq!(points[found[0].item as usize], *p, "photon {i}");
            assert!(found.windows(2).all(|w| w[0].distance <= w[1].distance));
        }
    }
}
