//! The volumetric path tracer: camera paths through the stone's boundary and
//! medium, with shadow rays to the lights at every scattering event.
//!
//! A path carries one colour channel (the three channels are traced as three
//! paths from the same camera point), so distance sampling uses that channel's
//! σt exactly. In the medium the distance to the next real collision is drawn
//! by delta tracking against the majorant σ̄ (Woodcock et al. 1965: tentative
//! collisions at rate σ̄, accepted with probability σt/σ̄; unbiased), or by the
//! paper's ray marching (equation 3 of Dorsey et al. 1999: the optical depth
//! summed in steps of `MARCH_STEP / σ̄` until it reaches -ln ξ; biased by the
//! step where the medium varies within it). At a collision the path's weight is
//! multiplied by the single-scattering albedo σs/σt, a shadow ray is sent to
//! each light, and the phase function picks the next direction.
//!
//! Shadow rays go straight to the light: their transmittance is estimated by
//! ratio tracking (Novák et al. 2014) in delta-tracking mode, by marching
//! otherwise, and multiplied by the boundary's transmitted fraction `1 - F^k`
//! where they cross it. With an index-matched boundary that is exact; with a
//! refracting one it is the paper's approximation (a straight ray stands in for
//! the refracted one, which a point light would only reach through a caustic).
//! The environment is reached by paths that leave the scene.
//!
//! `direct` collects light that scattered at most once in the medium (the
//! environment seen through the boundary, single scattering); `indirect` the
//! rest. Paths end by Russian roulette once their weight falls below 1/4.

use super::boundary::Crossing;
use super::medium::Coefficients;
use super::rng::Rng;
use super::Scene;
use glam::DVec3;

/// Ray marching's step, in mean free paths of the majorant.
pub const MARCH_STEP: f64 = 0.25;
/// Boundary crossings and reflections a path may make before it is ended
/// (total internal reflection can trap a path between parallel faces).
const MAX_SURFACE_EVENTS: usize = 256;
/// Collisions a path may make before it is ended; a safeguard far beyond the
/// collisions of any path that carries weight.
const MAX_COLLISIONS: usize = 1_000_000;

/// How the distance to the next collision is found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tracking {
    /// Delta tracking with the majorant (unbiased).
    Delta,
    /// The paper's ray marching (equation 3).
    March,
}

/// What one path brought back, in its channel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PathRadiance {
    pub direct: f64,
    pub indirect: f64,
}

/// The first surface a camera ray meets, for the AOVs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirstHit {
    pub point: DVec3,
    /// Unit geometric normal, facing the camera.
    pub normal: DVec3,
}

enum Flight {
    /// A real collision at distance t with the coefficients there.
    Collision(f64, Coefficients),
    /// No collision before the segment's end.
    Through,
}

impl Scene {
    /// The unit geometric normal of triangle `i`.
    fn normal(&self, i: u32) -> DVec3 {
        let [a, b, c] = self.triangles[i as usize];
        (b - a).cross(c - a).normalize_or(DVec3::Z)
    }

    /// The first surface along a camera ray.
    pub fn first_hit(&self, o: DVec3, d: DVec3) -> Option<FirstHit> {
        let h = self.bvh.closest_hit(o, d, self.epsilon, f64::INFINITY)?;
        let n = self.normal(h.triangle);
        Some(FirstHit {
            point: o + d * h.t,
            normal: if n.dot(d) > 0.0 { -n } else { n },
        })
    }

    /// Radiance in channel `c` arriving at `o` from direction `-d`.
    pub fn trace(&self, mut o: DVec3, mut d: DVec3, c: usize, rng: &mut Rng) -> PathRadiance {
        let mut out = PathRadiance::default();
        let mut inside = false;
        let mut beta = 1.0;
        let mut scatterings = 0usize;
        let mut surface_events = 0usize;
        while scatterings < MAX_COLLISIONS && surface_events < MAX_SURFACE_EVENTS {
            let hit = self.bvh.closest_hit(o, d, self.epsilon, f64::INFINITY);
            let t_hit = hit.map_or(f64::INFINITY, |h| h.t);
            if inside {
                if let Flight::Collision(t, k) = self.fly(o, d, t_hit, c, rng) {
                    let p = o + d * t;
                    let sigma_t = k.sigma_s[c] + k.sigma_a[c];
                    beta *= k.sigma_s[c] / sigma_t;
                    scatterings += 1;
                    let light = beta * self.direct_light(p, d, c, rng);
                    if scatterings == 1 {
                        out.direct += light;
                    } else {
                        out.indirect += light;
                    }
                    if beta < 0.25 {
                        if rng.next() >= beta * 4.0 {
                            break;
                        }
                        beta = 0.25;
                    }
                    d = self.phase.sample(d, [rng.next(), rng.next(), rng.next()]).0;
                    o = p;
                    continue;
                }
            }
            let Some(h) = hit else {
                let l = beta * self.environment.radiance(d)[c];
                if scatterings <= 1 {
                    out.direct += l;
                } else {
                    out.indirect += l;
                }
                break;
            };
            let p = o + d * h.t;
            let n = self.normal(h.triangle);
            match self.boundary.cross(d, n, !inside, rng.next()) {
                Crossing::Reflected(r) => d = r,
                Crossing::Transmitted(t) => {
                    d = t;
                    inside = !inside;
                }
            }
            o = p;
            surface_events += 1;
        }
        out
    }

    /// The light from every light scattered at `p` (inside the medium) into
    /// `-d`, the direction the path came from.
    fn direct_light(&self, p: DVec3, d: DVec3, c: usize, rng: &mut Rng) -> f64 {
        let mut sum = 0.0;
        for light in &self.lights {
            let Some(s) = light.sample(p, rng.next2()) else {
                continue;
            };
            // Light travels along s.wi reversed, then scatters toward -d:
            // the angle between the directions of travel is that of -wi and -d.
            let f = self.phase.eval(s.wi.dot(d));
            if f <= 0.0 || s.weight[c] <= 0.0 {
                continue;
            }
            sum += s.weight[c] * f * self.shadow(p, s.wi, s.distance, c, rng);
        }
        sum
    }

    /// Transmittance from `p` inside the medium to a light at `distance` along
    /// `wi`, through every boundary on the way.
    fn shadow(&self, p: DVec3, wi: DVec3, distance: f64, c: usize, rng: &mut Rng) -> f64 {
        let mut tr = 1.0;
        let mut o = p;
        let mut left = distance;
        let mut inside = true;
        for _ in 0..MAX_SURFACE_EVENTS {
            let hit = self.bvh.closest_hit(o, wi, self.epsilon, left);
            let seg = hit.map_or(left, |h| h.t);
            if inside {
                tr *= self.transmittance(o, wi, seg, c, rng);
            }
            let Some(h) = hit else {
                return tr;
            };
            tr *= 1.0 - self.boundary.reflectance(wi, self.normal(h.triangle), !inside);
            if tr <= 0.0 {
                return 0.0;
            }
            inside = !inside;
            o += wi * h.t;
            left -= h.t;
        }
        0.0
    }

    /// Finds the first real collision along `o + t d` for t < `t_max`.
    fn fly(&self, o: DVec3, d: DVec3, t_max: f64, c: usize, rng: &mut Rng) -> Flight {
        let maj = self.majorant[c];
        if !(maj > 0.0) {
            return Flight::Through;
        }
        match self.tracking {
            Tracking::Delta => {
                let mut t = 0.0;
                loop {
                    t -= (1.0 - rng.next()).ln() / maj;
                    if t >= t_max {
                        return Flight::Through;
                    }
                    let k = self.medium.at(o + d * t);
                    if rng.next() * maj < k.sigma_s[c] + k.sigma_a[c] {
                        return Flight::Collision(t, k);
                    }
                }
            }
            Tracking::March => {
                let target = -(1.0 - rng.next()).ln();
                let step = MARCH_STEP / maj;
                let (mut t, mut tau) = (0.0, 0.0);
                while t < t_max {
                    let dt = step.min(t_max - t);
                    let k = self.medium.at(o + d * (t + 0.5 * dt));
                    let sigma_t = k.sigma_s[c] + k.sigma_a[c];
                    if tau + sigma_t * dt >= target {
                        return Flight::Collision(t + (target - tau) / sigma_t, k);
                    }
                    tau += sigma_t * dt;
                    t += dt;
                }
                Flight::Through
            }
        }
    }

    /// Transmittance along `o + t d` for t in [0, t_max] in channel `c`.
    fn transmittance(&self, o: DVec3, d: DVec3, t_max: f64, c: usize, rng: &mut Rng) -> f64 {
        if let super::Medium::Homogeneous(k) = &self.medium {
            return (-(k.sigma_s[c] + k.sigma_a[c]) * t_max).exp();
        }
        let maj = self.majorant[c];
        if !(maj > 0.0) {
            return 1.0;
        }
        match self.tracking {
            Tracking::Delta => {
                let (mut t, mut tr) = (0.0, 1.0);
                loop {
                    t -= (1.0 - rng.next()).ln() / maj;
                    if t >= t_max {
                        return tr;
                    }
                    let k = self.medium.at(o + d * t);
                    tr *= 1.0 - (k.sigma_s[c] + k.sigma_a[c]) / maj;
                    if tr < 1e-3 {
                        // Russian roulette on a faint shadow ray.
                        if rng.next() >= 0.5 {
                            return 0.0;
                        }
                        tr *= 2.0;
                    }
                }
            }
            Tracking::March => {
                let step = MARCH_STEP / maj;
                let (mut t, mut tau) = (0.0, 0.0);
                while t < t_max {
                    let dt = step.min(t_max - t);
                    let k = self.medium.at(o + d * (t + 0.5 * dt));
                    tau += (k.sigma_s[c] + k.sigma_a[c]) * dt;
                    t += dt;
                }
                (-tau).exp()
            }
        }
    }
}
