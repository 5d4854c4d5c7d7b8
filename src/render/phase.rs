//! The two-lobed Schlick phase function of section 5.1 of Dorsey et al. 1999.
//!
//! One Schlick lobe (Blasi, Le Saëc and Schlick 1993) with parameter k in
//! (-1, 1) is
//!
//! `p_k(cos θ) = (1 - k²) / (4π (1 - k cos θ)²)`,
//!
//! where θ is the angle between the direction the light travelled before the
//! event and the one after it (so k > 0 scatters forward). It is a fast
//! approximation of Henyey–Greenstein with `k ≈ 1.55 g - 0.55 g³`. The stone's
//! phase function mixes a forward and a backward lobe,
//!
//! `p(cos θ) = w · p_{k₁}(cos θ) + (1 - w) · p_{k₂}(cos θ)`,
//!
//! which the paper uses for the combined forward scattering of grains and back
//! scattering of cracks and bubbles. Sampling is exact: a lobe is picked with
//! probability w (or 1 - w) and its cos θ drawn by inverting its CDF,
//! `cos θ = (2ξ - 1 + k) / (2kξ + 1 - k)`; the pdf, per steradian, is `p` itself.

use glam::DVec3;
use std::f64::consts::PI;

/// One Schlick lobe, parameter `k` in (-1, 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schlick {
    pub k: f64,
}

impl Schlick {
    /// The lobe that approximates Henyey–Greenstein with asymmetry `g`
    /// (`k = 1.55 g - 0.55 g³`, Blasi et al. 1993).
    pub fn from_hg(g: f64) -> Schlick {
        Schlick {
            k: (1.55 * g - 0.55 * g * g * g).clamp(-0.999, 0.999),
        }
    }

    /// The phase function per steradian at `cos_theta`.
    pub fn eval(&self, cos_theta: f64) -> f64 {
        let k = self.k;
        let d = 1.0 - k * cos_theta;
        (1.0 - k * k) / (4.0 * PI * d * d)
    }

    /// cos θ drawn from the lobe with the uniform number `xi` in [0, 1).
    pub fn sample_cos(&self, xi: f64) -> f64 {
        let k = self.k;
        let c = (2.0 * xi - 1.0 + k) / (2.0 * k * xi + 1.0 - k);
        c.clamp(-1.0, 1.0)
    }

    /// The mean cosine, `1/k + (1 - k²)/(2k²) · ln((1 - k)/(1 + k))`.
    pub fn mean_cosine(&self) -> f64 {
        let k = self.k;
        if k.abs() < 1e-4 {
            return 2.0 * k / 3.0;
        }
        1.0 / k + (1.0 - k * k) / (2.0 * k * k) * ((1.0 - k) / (1.0 + k)).ln()
    }
}

/// The stone's two-lobed phase function.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoLobe {
    pub forward: Schlick,
    pub backward: Schlick,
    /// Weight w of the forward lobe, in [0, 1].
    pub weight: f64,
}

impl TwoLobe {
    /// The default for stone: a forward lobe of g = 0.6 with weight 0.8 and a
    /// backward lobe of g = -0.3 (mean cosine 0.45). The paper gives no
    /// values; these follow its description of forward-scattering grains with
    /// some back scattering from cracks.
    pub const STONE: TwoLobe = TwoLobe {
        forward: Schlick { k: 0.811_2 },
        backward: Schlick { k: -0.450_15 },
        weight: 0.8,
    };

    /// An isotropic phase function (both lobes k = 0).
    pub const ISOTROPIC: TwoLobe = TwoLobe {
        forward: Schlick { k: 0.0 },
        backward: Schlick { k: 0.0 },
        weight: 1.0,
    };

    pub fn eval(&self, cos_theta: f64) -> f64 {
        self.weight * self.forward.eval(cos_theta)
            + (1.0 - self.weight) * self.backward.eval(cos_theta)
    }

    /// The mean cosine ḡ of the mixture; σs = σs' / (1 - ḡ).
    pub fn mean_cosine(&self) -> f64 {
        self.weight * self.forward.mean_cosine() + (1.0 - self.weight) * self.backward.mean_cosine()
    }

    /// A new direction of travel after scattering light travelling along `d`
    /// (unit), from three uniform numbers, with its pdf per steradian.
    pub fn sample(&self, d: DVec3, u: [f64; 3]) -> (DVec3, f64) {
        let lobe = if u[0] < self.weight {
            self.forward
        } else {
            self.backward
        };
        let cos_t = lobe.sample_cos(u[1]);
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        let phi = 2.0 * PI * u[2];
        let (t, b) = orthonormal(d);
        let wi = (t * (sin_t * phi.cos()) + b * (sin_t * phi.sin()) + d * cos_t).normalize();
        (wi, self.eval(cos_t))
    }
}

/// Two unit vectors that make a right-handed frame with unit `n` (Duff et al.
/// 2017, "Building an orthonormal basis, revisited").
pub fn orthonormal(n: DVec3) -> (DVec3, DVec3) {
    let s = 1.0_f64.copysign(n.z);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    (
        DVec3::new(1.0 + s * n.x * n.x * a, s * b, -s * n.x),
        DVec3::new(b, s + n.y * n.y * a, -n.y),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::rng::Rng;
    use crate::render::stats::chi_square_p;

    /// Integrates `f(cos θ)` over the sphere by the midpoint rule in cos θ.
    fn sphere_integral(f: impl Fn(f64) -> f64) -> f64 {
        let n = 200_000;
        (0..n)
            .map(|i| {
                let c = -1.0 + (i as f64 + 0.5) * 2.0 / n as f64;
                f(c) * 2.0 * PI * 2.0 / n as f64
            })
            .sum()
    }

    #[test]
    fn lobes_integrate_to_one_and_have_their_mean_cosine() {
        for k in [-0.9, -0.45, 0.0, 0.3, 0.81, 0.95] {
            let s = Schlick { k };
            let total = sphere_integral(|c| s.eval(c));
            assert!((total - 1.0).abs() < 1e-6, "k {k}: {total}");
            let mean = sphere_integral(|c| c * s.eval(c));
            assert!((mean - s.mean_cosine()).abs() < 1e-5, "k {k}: {mean}");
        }
        assert!((TwoLobe::STONE.mean_cosine() - 0.453).abs() < 0.005);
        // from_hg gives the defaults' lobes.
        assert!((Schlick::from_hg(0.6).k - TwoLobe::STONE.forward.k).abs() < 1e-3);
        assert!((Schlick::from_hg(-0.3).k - TwoLobe::STONE.backward.k).abs() < 1e-3);
    }

    /// χ² test of the sampled directions against the pdf, over a grid of cos θ
    /// and φ around the incoming direction.
    #[test]
    fn sampler_matches_its_pdf() {
        let d = DVec3::new(0.3, -0.5, 0.8).normalize();
        let (t, b) = orthonormal(d);
        for phase in [TwoLobe::STONE, TwoLobe::ISOTROPIC] {
            let (nc, np) = (20, 8);
            let n = 200_000;
            let mut counts = vec![0.0; nc * np];
            let mut rng = Rng::new(7, 0);
            for _ in 0..n {
                let (wi, pdf) = phase.sample(d, [rng.uniform(), rng.uniform(), rng.uniform()]);
                let c = wi.dot(d);
                assert!((pdf - phase.eval(c)).abs() <= 1e-9 * pdf);
                let phi = wi.dot(b).atan2(wi.dot(t)).rem_euclid(2.0 * PI);
                let ic = (((c + 1.0) / 2.0 * nc as f64) as usize).min(nc - 1);
                let ip = ((phi / (2.0 * PI) * np as f64) as usize).min(np - 1);
                counts[ic * np + ip] += 1.0;
            }
            // Expected counts: the pdf integrated over each cell.
            let sub = 200;
            let expected: Vec<f64> = (0..nc * np)
                .map(|cell| {
                    let ic = cell / np;
                    let lo = -1.0 + 2.0 * ic as f64 / nc as f64;
                    let w = 2.0 / nc as f64;
                    let mass: f64 = (0..sub)
                        .map(|s| {
                            let c = lo + (s as f64 + 0.5) * w / sub as f64;
                            phase.eval(c) * w / sub as f64 * 2.0 * PI / np as f64
                        })
                        .sum();
                    mass * n as f64
                })
                .collect();
            let p = chi_square_p(&counts, &expected);
            assert!(p > 1e-3, "{phase:?}: χ² p-value {p}");
        }
    }

    /// The test has power: a sampler with the wrong parameter fails it.
    #[test]
    fn chi_square_rejects_a_wrong_sampler() {
        let truth = Schlick { k: 0.5 };
        let wrong = Schlick { k: 0.45 };
        let nc = 20;
        let n = 200_000;
        let mut counts = vec![0.0; nc];
        let mut rng = Rng::new(3, 0);
        for _ in 0..n {
            let c = wrong.sample_cos(rng.uniform());
            counts[(((c + 1.0) / 2.0 * nc as f64) as usize).min(nc - 1)] += 1.0;
        }
        let expected: Vec<f64> = (0..nc)
            .map(|i| {
                let lo = -1.0 + 2.0 * i as f64 / nc as f64;
                let hi = lo + 2.0 / nc as f64;
                let cdf = |c: f64| {
                    let k = truth.k;
                    (1.0 - k * k) / (2.0 * k) * (1.0 / (1.0 - k * c) - 1.0 / (1.0 + k))
                };
                (cdf(hi) - cdf(lo)) * n as f64
            })
            .collect();
        assert!(chi_square_p(&counts, &expected) < 1e-6);
    }
}
