//! Visibility to a directional source through a cone of directions: rain
//! (Dorsey et al. 1999, section 6: "wetness maps were computed with visibility to
//! a directional rain source") and the area deposit sources.
//!
//! For a vertex at p with normal n, with directions ωₖ spread over the cone around
//! the direction toward the source a (the reverse of the direction the rain falls):
//!
//! `E(p) = Σₖ V(p, ωₖ) max(0, n·ωₖ) / Σₖ a·ωₖ`, clamped to [0, 1],
//!
//! V the visibility of the ray from p (offset along n) toward ωₖ. It is the flux of
//! rain through the surface relative to an unsheltered surface facing the rain:
//! 1 for an open horizontal top under vertical rain, less for inclined and
//! vertical surfaces, 0 for undersides and sheltered parts.

use super::directions::cap_directions;
use crate::mesh::Bvh;
use glam::DVec3;

/// A source seen through a cone of directions.
#[derive(Clone, Debug)]
pub struct Directional {
    /// Unit directions toward the source.
    toward: Vec<DVec3>,
    /// Σ a·ωₖ, the exposure of an open surface facing the source.
    norm: f64,
}

impl Directional {
    /// `falling`: the direction the rain (or the deposit) travels in, unit length;
    /// `half_angle`: the cone's half-angle, radians; `rays`: directions.
    pub fn new(falling: DVec3, half_angle: f64, rays: usize) -> Self {
        let axis = -falling.normalize();
        let toward = cap_directions(axis, half_angle, rays.max(1));
        let norm = toward.iter().map(|w| w.dot(axis)).sum::<f64>().max(1e-300);
        Directional { toward, norm }
    }

    /// E(p) for a vertex at `p` with unit normal `n`; rays start `eps` off the
    /// surface.
    pub fn exposure(&self, bvh: &Bvh, p: DVec3, n: DVec3, eps: f64) -> f64 {
        let origin = p + n * eps;
        let flux: f64 = self
            .toward
            .iter()
            .map(|&w| {
                let c = n.dot(w);
                if c <= 0.0 || bvh.any_hit(origin, w, eps, f64::INFINITY) {
                    0.0
                } else {
                    c
                }
            })
            .sum();
        (flux / self.norm).clamp(0.0, 1.0)
    }
}
