//! An optional ground: an infinite diffuse plane (Lambertian, albedo ρ per
//! linear RGB channel) at height `height` along the unit `up` axis, so that
//! the stone stands on something and casts its shadow.
//!
//! At a ground point of normal n the outgoing radiance is
//! `L = ρ/π ∫ L_in cos θ dω`: direct light by a shadow ray to each light
//! (through the stone, which shadows it), the rest by one cosine-sampled
//! bounce, whose pdf `cos θ / π` leaves the weight ρ. The plane is two-sided:
//! its normal faces the side the ray comes from.

use glam::DVec3;

/// A diffuse plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ground {
    /// The plane's normal toward the sky (unit).
    pub up: DVec3,
    /// The plane is where `p · up = height` (m).
    pub height: f64,
    /// Lambertian albedo, linear RGB, in [0, 1].
    pub albedo: [f64; 3],
}

impl Ground {
    /// The distance along `o + t d` (t > `epsilon`) to the plane, and the
    /// plane's normal on the ray's side.
    pub fn hit(&self, o: DVec3, d: DVec3, epsilon: f64) -> Option<(f64, DVec3)> {
        let above = o.dot(self.up) - self.height;
        let toward = d.dot(self.up);
        if toward == 0.0 {
            return None;
        }
        let t = -above / toward;
        if !(t > epsilon && t.is_finite()) {
            return None;
        }
        Some((t, if above >= 0.0 { self.up } else { -self.up }))
    }

    /// A cosine-distributed direction about `n` from two uniform numbers.
    pub fn bounce(n: DVec3, u: [f64; 2]) -> DVec3 {
        let r = u[0].sqrt();
        let phi = 2.0 * std::f64::consts::PI * u[1];
        let (t, b) = n.any_orthonormal_pair();
        let z = (1.0 - u[0]).max(0.0).sqrt();
        (t * (r * phi.cos()) + b * (r * phi.sin()) + n * z).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::rng::Rng;
    use crate::render::stats::chi_square_p;

    #[test]
    fn the_plane_is_hit_from_either_side() {
        let g = Ground {
            up: DVec3::Y,
            height: -1.0,
            albedo: [0.5; 3],
        };
        let (t, n) = g.hit(DVec3::ZERO, -DVec3::Y, 1e-9).unwrap();
        assert!((t - 1.0).abs() < 1e-12 && n == DVec3::Y);
        let (t, n) = g.hit(DVec3::new(0.0, -3.0, 0.0), DVec3::Y, 1e-9).unwrap();
        assert!((t - 2.0).abs() < 1e-12 && n == -DVec3::Y);
        assert!(g.hit(DVec3::ZERO, DVec3::Y, 1e-9).is_none());
        assert!(g.hit(DVec3::ZERO, DVec3::X, 1e-9).is_none());
    }

    #[test]
    fn bounces_are_cosine_distributed() {
        // χ² of cos θ in 10 bins of equal probability: P(cos θ ≤ x) = x².
        let n = DVec3::new(0.3, 0.9, -0.2).normalize();
        let mut rng = Rng::new(5, 0);
        let bins = 10;
        let mut counts = vec![0.0f64; bins];
        let samples = 200_000;
        for _ in 0..samples {
            let w = Ground::bounce(n, rng.next2());
            let c = w.dot(n);
            assert!(c >= 0.0 && (w.length() - 1.0).abs() < 1e-9);
            let bin = ((c * c) * bins as f64).min(bins as f64 - 1.0) as usize;
            counts[bin] += 1.0;
        }
        let expected = vec![samples as f64 / bins as f64; bins];
        let p = chi_square_p(&counts, &expected);
        assert!(p > 1e-3, "p = {p}, {counts:?}");
    }
}
