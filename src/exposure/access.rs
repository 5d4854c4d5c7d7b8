//! Tangent-sphere accessibility (Miller 1994, "Efficient algorithms for local and
//! global accessibility shading"): the radius of the largest sphere that touches
//! the surface at p from outside without cutting into it.
//!
//! The sphere of radius r tangent at p has its centre at `c = p + r n`. It is free
//! when the closest point of the mesh to c is at least r away (p itself is at r).
//! Spheres tangent at one point nest as r grows, so the largest free r is found by
//! bisection on exact closest-point queries over the BVH. The accessibility is
//! `r / r_max` clamped to [0, 1].

use crate::mesh::Bvh;
use glam::DVec3;

/// Bisection steps: r is found to r_max / 2^STEPS.
const STEPS: u32 = 18;

/// Relative slack of "at least r away": a sphere may cut into the surface by 1 %
/// of its radius. A mesh approximates a smooth concave surface by facets that make
/// a cone at each vertex, and every sphere tangent at a cone's apex cuts into it,
/// by r (1 - cos θ) for facets tilted by θ; 1 % lets them tilt by 8°, so that a
/// faceted bowl keeps the accessibility of the smooth one.
const SLACK: f64 = 1e-2;

/// Accessibility in [0, 1] of the vertex at `p` with unit normal `n`.
pub fn accessibility(bvh: &Bvh, p: DVec3, n: DVec3, r_max: f64, eps: f64) -> f64 {
    let free = |r: f64| {
        let c = p + n * r;
        bvh.closest(c)
            .is_none_or(|h| h.distance >= r * (1.0 - SLACK) - eps)
    };
    if free(r_max) {
        return 1.0;
    }
    let (mut lo, mut hi) = (0.0, r_max);
    for _ in 0..STEPS {
        let mid = 0.5 * (lo + hi);
        if free(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo / r_max
}
