//! A rough dielectric boundary: the GGX (Trowbridge–Reitz) microfacet model
//! of Walter et al. 2007, "Microfacet models for refraction through rough
//! surfaces", with Smith's separable masking-shadowing and the
//! sampling of visible normals of Heitz 2018, "Sampling the GGX distribution
//! of visible normals".
//!
//! In the frame of the macro-surface with its normal `z` on the side of `wo`
//! (the direction a path arrives from, pointing away from the surface):
//!
//! * `D(m) = 1 / (π α² cos⁴θm (1 + tan²θm / α²)²)`, α the GGX roughness
//!   (the RMS slope; 0 is a mirror);
//! * `Λ(w) = (√(1 + α² tan²θ) − 1) / 2`, `G₁ = 1 / (1 + Λ)`,
//!   `G₂ = G₁(wo) G₁(wi)` (Walter et al.'s separable form, as Mitsuba 3's
//!   `roughdielectric`, so that the two renderers see one surface);
//! * reflection `f_r = F D G₂ / (4 |cos θo| |cos θi|)`, `h = (wo + wi)/|·|`;
//! * transmission, with `η' = n(wi side) / n(wo side)` and
//!   `h ∝ −(η' wi + wo)`: `f_t = (1 − F) D G₂ |wi·h| |wo·h| /
//!   (|cos θo| |cos θi| (η' wi·h + wo·h)²) / η'²` (radiance, pbrt-v4's
//!   `DielectricBxDF`).
//!
//! F is the Fresnel reflectance at the microfacet raised to the paper's
//! exponent k (section 5.1 of Dorsey et al. 1999), so that the two
//! roughness models compose: k thins the reflection at each facet, α spreads
//! it. Sampling draws a visible normal m ∝ G₁(wo) max(wo·m, 0) D(m) / cos θo,
//! then reflects with probability F or refracts; the path's weight is
//! `G₂ / G₁(wo) = G₁(wi) ≤ 1`. A sampled direction on the wrong side of the
//! macro-surface (possible on rough facets) ends the path.

use glam::DVec3;
use std::f64::consts::PI;

/// `D(m)` for the cosine `cos_m` of the microfacet normal to the macro
/// normal.
pub fn ggx_d(cos_m: f64, alpha: f64) -> f64 {
    if cos_m <= 0.0 {
        return 0.0;
    }
    let c2 = cos_m * cos_m;
    let tan2 = (1.0 - c2).max(0.0) / c2;
    let a2 = alpha * alpha;
    1.0 / (PI * a2 * c2 * c2 * (1.0 + tan2 / a2).powi(2))
}

/// Smith's Λ for a direction at cosine `cos` to the macro normal.
pub fn lambda(cos: f64, alpha: f64) -> f64 {
    let c2 = (cos * cos).min(1.0);
    if c2 <= 0.0 {
        return f64::INFINITY;
    }
    let tan2 = (1.0 - c2) / c2;
    0.5 * ((1.0 + alpha * alpha * tan2).sqrt() - 1.0)
}

/// The masking of one direction, `1 / (1 + Λ)`.
pub fn g1(cos: f64, alpha: f64) -> f64 {
    1.0 / (1.0 + lambda(cos, alpha))
}

/// Separable masking-shadowing of a pair of directions.
pub fn g2(cos_o: f64, cos_i: f64, alpha: f64) -> f64 {
    g1(cos_o, alpha) * g1(cos_i, alpha)
}

/// A rough dielectric: relative index `eta` (inside over outside), the
/// paper's exponent `k` on the Fresnel term, GGX roughness `alpha` > 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughDielectric {
    pub eta: f64,
    pub k: f64,
    pub alpha: f64,
}

/// A direction a rough boundary sends a path into.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughSample {
    pub wi: DVec3,
    /// Whether it crossed to the other side.
    pub transmitted: bool,
    /// The path's weight `G₁(wi)`.
    pub weight: f64,
}

impl RoughDielectric {
    /// The reflected share at a facet, `F^k`, for incidence at `cos` with
    /// relative index `eta` across it.
    fn facet_reflectance(&self, cos: f64, eta: f64) -> f64 {
        let f = super::boundary::fresnel_dielectric(cos.abs(), eta);
        if f >= 1.0 {
            1.0
        } else {
            f.powf(self.k)
        }
    }

    /// The index across the surface for light on `outside`'s side.
    fn eta_from(&self, outside: bool) -> f64 {
        if outside {
            self.eta
        } else {
            1.0 / self.eta
        }
    }

    /// Samples where a path travelling along `d` goes on after meeting the
    /// surface of macro normal `n` (either orientation), coming from the
    /// outside or not; `u` uniform. `None` where the sampled direction
    /// falls on the wrong side.
    pub fn sample(&self, d: DVec3, n: DVec3, outside: bool, u: [f64; 3]) -> Option<RoughSample> {
        let nf = if d.dot(n) < 0.0 { n } else { -n };
        let wo = to_local(-d, nf);
        if !(wo.z > 0.0) {
            return None;
        }
        let m = to_world(sample_visible_normal(wo, self.alpha, [u[1], u[2]]), nf);
        let cos_om = (-d).dot(m);
        if !(cos_om > 0.0) {
            return None;
        }
        let eta = self.eta_from(outside);
        let reflect = u[0] < self.facet_reflectance(cos_om, eta);
        let (wi, transmitted) = match super::boundary::refract(d, m, eta) {
            Some(t) if !reflect => (t, true),
            _ => (super::boundary::reflect(d, m), false),
        };
        let cos_i = wi.dot(nf);
        if (transmitted && cos_i >= 0.0) || (!transmitted && cos_i <= 0.0) {
            return None;
        }
        Some(RoughSample {
            wi,
            transmitted,
            weight: g1(cos_i.abs(), self.alpha),
        })
    }

    /// The BSDF `f(wo, wi)` (radiance; per steradian) for a path leaving
    /// along `wo` (unit, away from the surface) and light arriving from
    /// `wi` (unit, away from the surface), at macro normal `n` (either
    /// orientation); `wo_outside` says on which side `wo` lies.
    pub fn eval(&self, wo: DVec3, wi: DVec3, n: DVec3, wo_outside: bool) -> f64 {
        let nf = if wo.dot(n) > 0.0 { n } else { -n };
        let (co, ci) = (wo.dot(nf), wi.dot(nf));
        if !(co > 0.0) || ci == 0.0 || !ci.is_finite() {
            return 0.0;
        }
        let eta = self.eta_from(wo_outside);
        let g = g2(co, ci.abs(), self.alpha);
        if ci > 0.0 {
            let h = (wo + wi).normalize_or_zero();
            let ch = h.dot(nf);
            if !(ch > 0.0) {
                return 0.0;
            }
            let f = self.facet_reflectance(wo.dot(h), eta);
            return f * ggx_d(ch, self.alpha) * g / (4.0 * co * ci);
        }
        // η' = n(wi side) / n(wo side).
        let etap = eta;
        let mut h = (wi * etap + wo).normalize_or_zero();
        if h.dot(nf) < 0.0 {
            h = -h;
        }
        let (hi, ho) = (wi.dot(h), wo.dot(h));
        if !(ho > 0.0 && hi < 0.0) {
            return 0.0;
        }
        let f = self.facet_reflectance(ho, eta);
        let denom = (hi + ho / etap).powi(2) * co * ci.abs();
        if !(denom > 0.0) {
            return 0.0;
        }
        ggx_d(h.dot(nf), self.alpha) * (1.0 - f) * g * (hi * ho / denom).abs() / (etap * etap)
    }
}

/// A visible normal for `wo` (local frame, `wo.z > 0`) from two uniform
/// numbers (Heitz 2018): the hemisphere configuration stretched by α.
pub fn sample_visible_normal(wo: DVec3, alpha: f64, u: [f64; 2]) -> DVec3 {
    let vh = DVec3::new(alpha * wo.x, alpha * wo.y, wo.z).normalize();
    let len2 = vh.x * vh.x + vh.y * vh.y;
    let t1 = if len2 > 0.0 {
        DVec3::new(-vh.y, vh.x, 0.0) / len2.sqrt()
    } else {
        DVec3::X
    };
    let t2 = vh.cross(t1);
    let r = u[0].sqrt();
    let phi = 2.0 * PI * u[1];
    let p1 = r * phi.cos();
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
    let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
    DVec3::new(alpha * nh.x, alpha * nh.y, nh.z.max(1e-9)).normalize()
}

/// The density of [`sample_visible_normal`] over microfacet normals m.
pub fn visible_normal_pdf(wo: DVec3, m: DVec3, alpha: f64) -> f64 {
    let cos_o = wo.z;
    if cos_o <= 0.0 {
        return 0.0;
    }
    g1(cos_o, alpha) * wo.dot(m).max(0.0) * ggx_d(m.z, alpha) / cos_o
}

/// World direction `w` in the frame of `n`.
pub fn to_local(w: DVec3, n: DVec3) -> DVec3 {
    let (t, b) = super::phase::orthonormal(n);
    DVec3::new(w.dot(t), w.dot(b), w.dot(n))
}

/// Local direction `w` back to the world, around `n`.
pub fn to_world(w: DVec3, n: DVec3) -> DVec3 {
    let (t, b) = super::phase::orthonormal(n);
    t * w.x + b * w.y + n * w.z
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::rng::Rng;
    use crate::render::stats::chi_square_p;

    #[test]
    fn ggx_normals_project_to_unit_area() {
        // ∫ D(m) cos θm dω = 1.
        for alpha in [0.05, 0.3, 1.0] {
            let n = 200_000;
            let mut sum = 0.0;
            for i in 0..n {
                let c = (i as f64 + 0.5) / n as f64;
                sum += ggx_d(c, alpha) * c * 2.0 * PI / n as f64;
            }
            assert!((sum - 1.0).abs() < 1e-3, "alpha {alpha}: {sum}");
        }
    }

    #[test]
    fn visible_normals_follow_their_pdf() {
        // χ² over bins of (w, φm) against the pdf integrated over each bin,
        // with s = tan²θm / (α² + tan²θm) (in which D(m) cos θm is uniform)
        // and w = 1 − √(1 − s), which takes away the pdf's integrable
        // singularity in s at grazing normals.
        let mut rng = Rng::new(5, 2);
        for (alpha, theta_o) in [(0.2, 0.3), (0.6, 1.2), (1.0, 0.0)] {
            let wo = DVec3::new(f64::sin(theta_o), 0.0, f64::cos(theta_o));
            let (ns, np) = (10, 12);
            let n = 200_000;
            let a2: f64 = alpha * alpha;
            let mut counts = vec![0.0; ns * np];
            for _ in 0..n {
                let m = sample_visible_normal(wo, alpha, rng.next2());
                let tan2 = (1.0 - m.z * m.z).max(0.0) / (m.z * m.z);
                let w = 1.0 - (1.0 - tan2 / (a2 + tan2)).max(0.0).sqrt();
                let si = ((w * ns as f64) as usize).min(ns - 1);
                let phi = m.y.atan2(m.x).rem_euclid(2.0 * PI);
                let pi = ((phi / (2.0 * PI) * np as f64) as usize).min(np - 1);
                counts[si * np + pi] += 1.0;
            }
            let mut expected = vec![0.0; ns * np];
            let q = 16;
            for (b, e) in expected.iter_mut().enumerate() {
                let (si, pi) = (b / np, b % np);
                for k in 0..q * q {
                    let w = (si as f64 + ((k / q) as f64 + 0.5) / q as f64) / ns as f64;
                    let s = 1.0 - (1.0 - w) * (1.0 - w);
                    let phi =
                        (pi as f64 + ((k % q) as f64 + 0.5) / q as f64) / np as f64 * 2.0 * PI;
                    let t = a2 * s / (1.0 - s);
                    let c = 1.0 / (1.0 + t).sqrt();
                    // dω = |d cos θ / ds| |ds / dw| dw dφ.
                    let dcos =
                        0.5 * (1.0 + t).powf(-1.5) * a2 / (1.0 - s).powi(2) * 2.0 * (1.0 - w);
                    let r = (1.0 - c * c).max(0.0).sqrt();
                    let m = DVec3::new(r * phi.cos(), r * phi.sin(), c);
                    let area = dcos / ns as f64 * 2.0 * PI / np as f64 / (q * q) as f64;
                    *e += visible_normal_pdf(wo, m, alpha) * area * n as f64;
                }
            }
            let total: f64 = expected.iter().sum();
            assert!(
                (total / n as f64 - 1.0).abs() < 0.01,
                "pdf integrates to {}",
                total / n as f64
            );
            let p = chi_square_p(&counts, &expected);
            assert!(p > 1e-3, "alpha {alpha}, θo {theta_o}: p {p}");
        }
    }

    /// The sampler and the BSDF describe one surface: for a fixed `wo`, the
    /// mean sampled weight (times 1/η'² for a crossing, the radiance
    /// scaling the integrator applies) equals `∫ f |cos θi| dωi` by
    /// quadrature, reflection and transmission apart, from either side.
    #[test]
    fn sampled_weights_integrate_the_evaluated_bsdf() {
        let mut rng = Rng::new(9, 4);
        let n = DVec3::Z;
        for (alpha, theta, outside) in [
            (0.3, 0.4, true),
            (0.5, 1.1, true),
            (0.3, 0.3, false),
            (0.15, 0.2, false),
        ] {
            let surf = RoughDielectric {
                eta: 1.5,
                k: 1.0,
                alpha,
            };
            let side = if outside { 1.0 } else { -1.0 };
            let wo = DVec3::new(f64::sin(theta), 0.0, side * f64::cos(theta));
            let etap = if outside { 1.5 } else { 1.0 / 1.5 };
            let samples = 400_000;
            let (mut refl, mut trans) = (0.0, 0.0);
            for _ in 0..samples {
                let u = [rng.uniform(), rng.uniform(), rng.uniform()];
                if let Some(s) = surf.sample(-wo, n, outside, u) {
                    if s.transmitted {
                        trans += s.weight / (etap * etap);
                    } else {
                        refl += s.weight;
                    }
                }
            }
            let (refl, trans) = (refl / samples as f64, trans / samples as f64);
            // Quadrature over the sphere in (cos θ, φ).
            let (nc, np) = (1200, 360);
            let (mut qr, mut qt) = (0.0, 0.0);
            for i in 0..2 * nc {
                let c = -1.0 + (i as f64 + 0.5) / nc as f64;
                let r = (1.0 - c * c).sqrt();
                for j in 0..np {
                    let phi = (j as f64 + 0.5) / np as f64 * 2.0 * PI;
                    let wi = DVec3::new(r * phi.cos(), r * phi.sin(), c);
                    let v =
                        surf.eval(wo, wi, n, outside) * c.abs() / nc as f64 * 2.0 * PI / np as f64;
                    if c * side > 0.0 {
                        qr += v;
                    } else {
                        qt += v;
                    }
                }
            }
            assert!(
                (refl - qr).abs() < 0.01 * qr.max(0.01),
                "α {alpha} θ {theta} outside {outside}: reflection {refl} vs {qr}"
            );
            assert!(
                (trans - qt).abs() < 0.01 * qt.max(0.01),
                "α {alpha} θ {theta} outside {outside}: transmission {trans} vs {qt}"
            );
        }
    }

    #[test]
    fn masking_is_one_at_normal_incidence_and_falls_toward_grazing() {
        assert!((g1(1.0, 0.5) - 1.0).abs() < 1e-12);
        assert!(g1(0.2, 0.5) < g1(0.6, 0.5));
        assert!(g1(0.2, 0.1) > g1(0.2, 0.8));
        assert!(g2(0.5, 0.5, 0.4) <= g1(0.5, 0.4));
    }
}
