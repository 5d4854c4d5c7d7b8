//! The volumetric path tracer: camera paths through the stone's boundary and
//! medium, with shadow rays to the lights at every scattering event.
//!
//! A path carries one colour channel (the three channels are traced as three
//! paths from the same camera point), so distance sampling uses that channel's
//! σt exactly. In the medium the distance to the next real collision is drawn
//! by delta tracking against the majorant σ̄ (Woodcock et al. 1965: tentative
//! collisions at rate σ̄, accepted with probability σt/σ̄; unbiased), the
//! bound taken cell by cell from the majorant grid ([`super::majorant`]), or by the
//! paper's ray marching (equation 3 of Dorsey et al. 1999: the optical depth
//! summed in steps of `MARCH_STEP / σ̄` until it reaches -ln ξ; biased by the
//! step where the medium varies within it). At a collision the path's weight is
//! multiplied by the single-scattering albedo σs/σt, a shadow ray is sent to
//! each light, and the phase function picks the next direction.
//!
//! Direct light reaches a collision through the boundary. With an
//! index-matched boundary the shadow ray goes straight to the light, its
//! transmittance estimated by residual ratio tracking (Novák et al. 2014:
//! the medium's minorant as the control, attenuated in closed form) in
//! delta-tracking mode, by marching otherwise. With a refracting boundary a
//! straight ray would miss the light that refracts in (and be totally
//! reflected beyond the critical angle), so the light is found along its
//! refracted path, the boundary taken as locally flat (the single-scattering
//! term of Hanrahan and Krueger 1993 and of Jensen et al. 2001): the straight
//! ray toward the light finds the surface and its normal, the light refracted
//! there (travelling along `wt` inside) is followed back from the collision to
//! the point `x` where it enters, and from `x` a straight ray to the light
//! checks what shadows it outside. The beam delivers
//! `E · (1 - F^k) · cos θ_i / cos θ_t` (its irradiance outside, less the
//! reflected part, concentrated by the narrower beam inside), attenuated from
//! `x` to the collision. On a plane this is exact.
//!
//! Radiance crossing into the stone is divided by η² and multiplied by η²
//! leaving it (the radiance of a beam scales with the square of the index;
//! pbrt-v4's dielectric BTDF in radiance mode); a camera path's weight carries
//! the factor, so that light brought in by a refracted shadow ray, which
//! crosses the boundary once, is counted right.
//!
//! `direct` collects light that scattered at most once in the medium (the
//! environment seen through the boundary, single scattering); `indirect` the
//! rest. Paths end by Russian roulette once their weight falls below 1/4.

use super::medium::Coefficients;
use super::rng::Rng;
use super::Scene;
use glam::DVec3;
use std::ops::ControlFlow;

/// Ray marching's step, in mean free paths of the majorant.
pub const MARCH_STEP: f64 = 0.25;
/// The optical depth beyond which a marched shadow ray is taken as dark
/// (transmittance below 1e-17), so that it stops there instead of marching
/// through the rest of the stone.
const MAX_OPTICAL_DEPTH: f64 = 40.0;
/// The optical depth (in mean free paths of the medium's thinnest point)
/// below the surface beyond which direct light is taken as dark: its
/// transmittance is below e^-30, 1e-13.
const DARK_DEPTH: f64 = 30.0;
/// How far ahead, in mean free paths, a flight inside the stone first looks
/// for the surface (see `Scene::fly_inside`).
const LOOKAHEAD_MFP: f64 = 8.0;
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

pub(super) enum Flight {
    /// A real collision at distance t with the coefficients there.
    Collision(f64, Coefficients),
    /// No collision before the segment's end.
    Through,
}

impl Scene {
    /// The unit geometric normal of triangle `i`.
    pub(super) fn normal(&self, i: u32) -> DVec3 {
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
        // Bounces off the ground.
        let mut bounces = 0usize;
        let mut surface_events = 0usize;
        // The last boundary point met and its normal toward the path's side.
        let mut surface = (o, DVec3::ZERO);
        while scatterings < MAX_COLLISIONS && surface_events < MAX_SURFACE_EVENTS {
            let (flight, hit) = if inside {
                self.fly_inside(o, d, c, rng)
            } else {
                let hit = self.bvh.closest_hit(o, d, self.epsilon, f64::INFINITY);
                (Flight::Through, hit)
            };
            let t_hit = hit.map_or(f64::INFINITY, |h| h.t);
            if let Flight::Collision(t, k) = flight {
                let p = o + d * t;
                let sigma_t = k.sigma_s[c] + k.sigma_a[c];
                beta *= k.sigma_s[c] / sigma_t;
                scatterings += 1;
                let light = beta * self.direct_light(p, d, c, rng);
                if scatterings + bounces == 1 {
                    out.direct += light;
                } else {
                    out.indirect += light;
                }
                let look = scatterings >= self.gather
                    && (scatterings - self.gather).is_multiple_of(self.gather.max(1));
                if let Some(map) = self.photons.as_ref().filter(|_| look) {
                    // The map holds the rest of the light arriving here:
                    // σt ∫ p L dω', of which the path, its weight already
                    // multiplied by σs/σt, takes ∫ p L dω'.
                    let depth = (p - surface.0).dot(surface.1);
                    if let Some(density) = map.collision_density(self, p, d, c, depth) {
                        out.indirect += beta * density / sigma_t;
                        break;
                    }
                }
                if beta < 0.25 {
                    if rng.uniform() >= beta * 4.0 {
                        break;
                    }
                    beta = 0.25;
                }
                d = self
                    .phase
                    .sample(d, [rng.uniform(), rng.uniform(), rng.uniform()])
                    .0;
                o = p;
                continue;
            }
            if !inside {
                if let Some(g) = &self.ground {
                    if let Some((t_g, n)) = g.hit(o, d, self.epsilon).filter(|h| h.0 < t_hit) {
                        if n.dot(g.up) < 0.0 {
                            // Under the ground: nothing comes from there.
                            break;
                        }
                        let p = o + d * t_g + n * self.epsilon;
                        let rho = g.albedo[c];
                        let light = beta * rho * self.ground_direct(p, n, c, rng);
                        if scatterings + bounces == 0 {
                            out.direct += light;
                        } else {
                            out.indirect += light;
                        }
                        bounces += 1;
                        surface_events += 1;
                        beta *= rho;
                        if beta < 0.25 {
                            if rng.uniform() >= beta * 4.0 {
                                break;
                            }
                            beta = 0.25;
                        }
                        d = super::ground::Ground::bounce(n, rng.next2());
                        o = p;
                        continue;
                    }
                }
            }
            let Some(h) = hit else {
                let l = beta * self.environment.radiance(d)[c];
                if scatterings + bounces <= 1 {
                    out.direct += l;
                } else {
                    out.indirect += l;
                }
                break;
            };
            let p = o + d * h.t;
            let n = self.normal(h.triangle);
            if self.boundary.rough().is_some() {
                let light = beta * self.boundary_light(p, d, n, inside, c, rng);
                if scatterings + bounces <= 1 {
                    out.direct += light;
                } else {
                    out.indirect += light;
                }
            }
            let Some((next, crossed, weight)) = self.meet_boundary(d, n, inside, rng) else {
                break;
            };
            d = next;
            beta *= weight;
            if crossed {
                // Radiance scales with η² across the boundary.
                let eta2 = self.boundary.eta * self.boundary.eta;
                beta *= if inside { eta2 } else { 1.0 / eta2 };
                inside = !inside;
            }
            o = p;
            // Oriented toward the side the path goes on into.
            surface = (p, if n.dot(d) > 0.0 { n } else { -n });
            surface_events += 1;
        }
        out
    }

    /// The irradiance from every light at ground point `p` of normal `n`,
    /// over π: the ground's direct radiance per unit albedo. The stone
    /// shadows it by straight shadow rays (Fresnel at each crossing and the
    /// medium's transmittance; refraction's caustics are not followed).
    fn ground_direct(&self, p: DVec3, n: DVec3, c: usize, rng: &mut Rng) -> f64 {
        let mut sum = 0.0;
        for light in &self.lights {
            let Some(s) = light.sample(p, rng.next2()) else {
                continue;
            };
            let cos = n.dot(s.wi);
            if cos > 0.0 && s.weight[c] > 0.0 {
                sum += s.weight[c] * cos / std::f64::consts::PI
                    * self.shadow(p, s.wi, s.distance, false, c, rng);
            }
        }
        sum
    }

    /// The light from every light scattered at `p` (inside the medium) into
    /// `-d`, the direction the path came from.
    fn direct_light(&self, p: DVec3, d: DVec3, c: usize, rng: &mut Rng) -> f64 {
        let mut sum = 0.0;
        for light in &self.lights {
            let u = rng.next2();
            let Some(s) = light.sample(p, u) else {
                continue;
            };
            if s.weight[c] <= 0.0 {
                continue;
            }
            if self.boundary.rough().is_some() {
                // A rough boundary spreads the light it lets in; the path
                // finds it where it meets the boundary (`boundary_light`).
                continue;
            }
            if self.boundary.eta == 1.0 {
                // Light travels along s.wi reversed, then scatters toward -d:
                // the angle between the directions of travel is that of -wi
                // and -d.
                let f = self.phase.eval(s.wi.dot(d));
                if f > 0.0 {
                    sum += s.weight[c] * f * self.shadow(p, s.wi, s.distance, true, c, rng);
                }
            } else {
                sum += self.refracted_light(p, d, light, u, c, rng);
            }
        }
        sum
    }

    /// The light of every light that a rough boundary at `p` (geometric
    /// normal `n`) sends along `-d` to a path arriving along `d` from
    /// inside the stone or not: transmitted in from outside for a path
    /// inside, reflected off the surface for a path outside, each `f ·
    /// |cos θi| · E` by a shadow ray outside. Light from inside the stone is
    /// left to the path itself.
    fn boundary_light(
        &self,
        p: DVec3,
        d: DVec3,
        n: DVec3,
        inside: bool,
        c: usize,
        rng: &mut Rng,
    ) -> f64 {
        // The outward normal: toward the side the path travels to from
        // inside, or came from outside.
        let Some(rough) = self.boundary.rough() else {
            return 0.0;
        };
        let toward = if inside { d } else { -d };
        let n_out = if n.dot(toward) > 0.0 { n } else { -n };
        let mut sum = 0.0;
        for light in &self.lights {
            let Some(s) = light.sample(p, rng.next2()) else {
                continue;
            };
            let cos_i = s.wi.dot(n_out);
            if !(cos_i > 0.0) || s.weight[c] <= 0.0 {
                continue;
            }
            let f = rough.eval(-d, s.wi, n, !inside);
            if f > 0.0 {
                sum += s.weight[c] * f * cos_i * self.shadow(p, s.wi, s.distance, false, c, rng);
            }
        }
        sum
    }

    /// The light of `light` refracted into the stone and scattered at `p`
    /// into `-d` (see the module doc); `u` are the numbers that sample the
    /// light.
    fn refracted_light(
        &self,
        p: DVec3,
        d: DVec3,
        light: &super::Light,
        u: [f64; 2],
        c: usize,
        rng: &mut Rng,
    ) -> f64 {
        let eta = self.boundary.eta;
        let Some(straight) = light.sample(p, u) else {
            return 0.0;
        };
        let wi = straight.wi;
        // The surface toward the light, and the refracted beam there.
        let Some(h1) = self.bvh.closest_hit(p, wi, self.epsilon, f64::INFINITY) else {
            return 0.0;
        };
        let n1 = self.outward(h1.triangle, wi);
        let depth = h1.t * n1.dot(wi);
        if self.minorant[c] * depth > DARK_DEPTH {
            return 0.0;
        }
        let Some(wt1) = super::boundary::refract(-wi, n1, eta) else {
            return 0.0;
        };
        // Back along the beam to where it enters.
        // No farther than the optical depth at which it is dark.
        let reach = DARK_DEPTH / self.minorant[c];
        let Some(h2) = self.bvh.closest_hit(p, -wt1, self.epsilon, reach) else {
            return 0.0;
        };
        let x = p - wt1 * h2.t;
        let n = self.outward(h2.triangle, -wt1);
        let Some(s) = light.sample(x, u) else {
            return 0.0;
        };
        let cos_i = n.dot(s.wi);
        if !(cos_i > 0.0) || s.weight[c] <= 0.0 {
            return 0.0;
        }
        let Some(wt) = super::boundary::refract(-s.wi, n, eta) else {
            return 0.0;
        };
        let cos_t = -wt.dot(n);
        let f = self.phase.eval(-wt.dot(d));
        if !(f > 0.0 && cos_t > 0.0) {
            return 0.0;
        }
        let beam = s.weight[c] * (1.0 - self.boundary.reflectance(s.wi, n, true)) * cos_i / cos_t;
        let inside = self.transmittance(p, -wt1, h2.t, c, rng);
        if inside <= 0.0 {
            return 0.0;
        }
        beam * f * inside * self.shadow(x, s.wi, s.distance, false, c, rng)
    }

    /// A path going along `d` meets the boundary of normal `n` from inside
    /// the stone or not: its new direction, reflected or refracted by
    /// Fresnel's odds (on a microfacet when the boundary is rough), whether
    /// it crossed, and the factor on its weight; `None` where the path ends.
    pub(super) fn meet_boundary(
        &self,
        d: DVec3,
        n: DVec3,
        inside: bool,
        rng: &mut Rng,
    ) -> Option<(DVec3, bool, f64)> {
        let u = [rng.uniform(), rng.uniform(), rng.uniform()];
        self.boundary.scatter(d, n, !inside, u)
    }

    /// The normal of triangle `i` on the side `w` leaves through.
    fn outward(&self, i: u32, w: DVec3) -> DVec3 {
        let n = self.normal(i);
        if n.dot(w) >= 0.0 {
            n
        } else {
            -n
        }
    }

    /// Transmittance from `p` (inside the medium or not) to a light at
    /// `distance` along `wi`, through every boundary on the way.
    fn shadow(
        &self,
        p: DVec3,
        wi: DVec3,
        distance: f64,
        mut inside: bool,
        c: usize,
        rng: &mut Rng,
    ) -> f64 {
        if let Some(g) = &self.ground {
            if g.hit(p, wi, self.epsilon).is_some_and(|h| h.0 < distance) {
                return 0.0;
            }
        }
        let mut tr = 1.0;
        let mut o = p;
        let mut left = distance;
        for _ in 0..MAX_SURFACE_EVENTS {
            let hit = self.bvh.closest_hit(o, wi, self.epsilon, left);
            let seg = hit.map_or(left, |h| h.t);
            if inside {
                tr *= self.transmittance(o, wi, seg, c, rng);
            }
            let Some(h) = hit else {
                return tr;
            };
            tr *= 1.0
                - self
                    .boundary
                    .reflectance(wi, self.normal(h.triangle), !inside);
            if tr <= 0.0 {
                return 0.0;
            }
            inside = !inside;
            o += wi * h.t;
            left -= h.t;
        }
        0.0
    }

    /// From `o` inside the stone along `d`: the first real collision before
    /// the surface, and the surface ahead (if any; not needed after a
    /// collision). The surface is first looked for within
    /// [`LOOKAHEAD_MFP`] mean free paths of the medium's thinnest point, a
    /// short ray that visits few BVH nodes, since most flights in stone end
    /// long before its surface; only a flight that passes that far without a
    /// collision looks further and flies on from there (free flights are
    /// memoryless, so this is the same distribution).
    pub(super) fn fly_inside(
        &self,
        o: DVec3,
        d: DVec3,
        c: usize,
        rng: &mut Rng,
    ) -> (Flight, Option<crate::mesh::RayHit>) {
        let sigma = self.minorant[c].max(1e-3 * self.majorant[c]);
        let ahead = LOOKAHEAD_MFP / sigma;
        if !(ahead.is_finite() && ahead > 0.0) {
            let hit = self.bvh.closest_hit(o, d, self.epsilon, f64::INFINITY);
            let t_hit = hit.map_or(f64::INFINITY, |h| h.t);
            return (self.fly(o, d, t_hit, c, rng), hit);
        }
        if let Some(near) = self.bvh.closest_hit(o, d, self.epsilon, ahead) {
            return (self.fly(o, d, near.t, c, rng), Some(near));
        }
        if let Flight::Collision(t, k) = self.fly(o, d, ahead, c, rng) {
            return (Flight::Collision(t, k), None);
        }
        let far = self.bvh.closest_hit(o, d, self.epsilon, f64::INFINITY);
        let t_hit = far.map_or(f64::INFINITY, |h| h.t);
        match self.fly(o + d * ahead, d, t_hit - ahead, c, rng) {
            Flight::Collision(t, k) => (Flight::Collision(ahead + t, k), far),
            Flight::Through => (Flight::Through, far),
        }
    }

    /// Finds the first real collision along `o + t d` for t < `t_max`.
    ///
    /// An unbounded flight (a path inside that finds no surface ahead, as
    /// where a ray slips between two triangles of a closed mesh) goes
    /// through: the path leaves the stone there instead of tracking through
    /// empty space for ever.
    pub(super) fn fly(&self, o: DVec3, d: DVec3, t_max: f64, c: usize, rng: &mut Rng) -> Flight {
        let maj = self.majorant[c];
        if !(maj > 0.0) || !t_max.is_finite() {
            return Flight::Through;
        }
        match self.tracking {
            Tracking::Delta => {
                let ray = (o, d, t_max, c);
                self.track(ray, 0.0, rng, |t, k, maj, rng| {
                    if rng.uniform() * maj < k.sigma_s[c] + k.sigma_a[c] {
                        ControlFlow::Break(Flight::Collision(t, k))
                    } else {
                        ControlFlow::Continue(())
                    }
                })
                .unwrap_or(Flight::Through)
            }
            Tracking::March => {
                let target = -(1.0 - rng.uniform()).ln();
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

    /// The tentative collisions of delta and ratio tracking along the ray
    /// `(o, d, t_max, c)`: exponential steps at each majorant cell's rate
    /// less `control`, restarted at each cell's edge (the steps are
    /// memoryless). `visit(t, coefficients at t, rate, rng)` decides at each
    /// one; its `Break` value ends the walk and is returned.
    fn track<R>(
        &self,
        (o, d, t_max, c): (DVec3, DVec3, f64, usize),
        control: f64,
        rng: &mut Rng,
        mut visit: impl FnMut(f64, Coefficients, f64, &mut Rng) -> ControlFlow<R>,
    ) -> Option<R> {
        for seg in self.majorants.segments(o, d, t_max) {
            let maj = seg.sigma[c] - control;
            if !(maj > 0.0) {
                continue;
            }
            let mut t = seg.t0;
            loop {
                t -= (1.0 - rng.uniform()).ln() / maj;
                if t >= seg.t1 {
                    break;
                }
                let k = self.medium.at(o + d * t);
                if let ControlFlow::Break(r) = visit(t, k, maj, rng) {
                    return Some(r);
                }
            }
        }
        None
    }

    /// Transmittance along `o + t d` for t in [0, t_max] in channel `c`.
    fn transmittance(&self, o: DVec3, d: DVec3, t_max: f64, c: usize, rng: &mut Rng) -> f64 {
        if let super::Medium::Homogeneous(k) = &self.medium {
            return (-(k.sigma_s[c] + k.sigma_a[c]) * t_max).exp();
        }
        if !t_max.is_finite() {
            // A shadow ray inside that finds no surface ahead slipped
            // between triangles: no light is counted along it.
            return 0.0;
        }
        let maj = self.majorant[c];
        if !(maj > 0.0) {
            return 1.0;
        }
        match self.tracking {
            Tracking::Delta => {
                // Residual ratio tracking: the control σc (the medium's
                // minorant) is attenuated in closed form, and only the
                // residual σt − σc is tracked, at the rate σ̄ − σc.
                let control = self.minorant[c].clamp(0.0, maj);
                let mut tr = (-control * t_max).exp();
                if !(tr > 0.0) {
                    return 0.0;
                }
                let ray = (o, d, t_max, c);
                let dark = self.track(ray, control, rng, |_, k, maj, rng| {
                    tr *= (1.0 - (k.sigma_s[c] + k.sigma_a[c] - control) / maj).max(0.0);
                    if tr < 1e-3 {
                        // Russian roulette on a faint shadow ray.
                        if rng.uniform() >= 0.5 {
                            return ControlFlow::Break(());
                        }
                        tr *= 2.0;
                    }
                    ControlFlow::Continue(())
                });
                if dark.is_some() {
                    0.0
                } else {
                    tr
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
                    if tau > MAX_OPTICAL_DEPTH {
                        return 0.0;
                    }
                }
                (-tau).exp()
            }
        }
    }
}
