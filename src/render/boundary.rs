//! The stone's surface: a dielectric boundary between air and stone, smooth
//! or, with a GGX roughness α > 0, a microfacet surface
//! ([`super::microfacet`]).
//!
//! Reflection follows Fresnel's equations for unpolarized light (Born and Wolf,
//! "Principles of Optics", §1.5): with `η = n_t / n_i`, `cos θ_t` from Snell's
//! law `sin θ_t = sin θ_i / η`,
//!
//! `r_s = (cos θ_i - η cos θ_t) / (cos θ_i + η cos θ_t)`,
//! `r_p = (η cos θ_i - cos θ_t) / (η cos θ_i + cos θ_t)`,
//! `F = (r_s² + r_p²) / 2`, and F = 1 past the critical angle.
//!
//! Section 5.1 of Dorsey et al. 1999 reflects `F^k` and transmits the rest,
//! where the exponent k ≥ 1 stands in for surface roughness: a rougher surface
//! reflects less, most of all near normal incidence, and sends more light into
//! the stone. k = 1 is the smooth surface. The stone's index is the stone
//! file's `ior` (1.5 for the presets; Jensen et al. 2001 measured marble at 1.5).

use glam::DVec3;

/// Fresnel reflectance of unpolarized light meeting a boundary of relative
/// index `eta = n_t / n_i` at `cos_i` (cosine of the incidence angle, ≥ 0).
pub fn fresnel_dielectric(cos_i: f64, eta: f64) -> f64 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// The direction `d` (unit, travelling toward the surface) refracted through a
/// surface of unit normal `n` facing against `d`, for relative index `eta`;
/// `None` on total internal reflection.
pub fn refract(d: DVec3, n: DVec3, eta: f64) -> Option<DVec3> {
    let cos_i = -d.dot(n);
    let sin2_t = (1.0 - cos_i * cos_i).max(0.0) / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some((d / eta + n * (cos_i / eta - cos_t)).normalize())
}

/// The mirror direction of `d` about the unit normal `n`.
pub fn reflect(d: DVec3, n: DVec3) -> DVec3 {
    d - n * (2.0 * d.dot(n))
}

/// The air–stone boundary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Boundary {
    /// Index of refraction of the stone relative to the air around it.
    pub eta: f64,
    /// The paper's roughness exponent k ≥ 1 (1: smooth).
    pub roughness: f64,
    /// GGX roughness α of a microfacet surface ([`super::microfacet`]);
    /// 0 is the smooth surface.
    pub alpha: f64,
}

/// What happens to light that meets the boundary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Crossing {
    /// Reflected into this direction; the light stays on its side.
    Reflected(DVec3),
    /// Transmitted into this direction; the light changes sides.
    Transmitted(DVec3),
}

impl Boundary {
    /// An index-matched boundary: everything is transmitted unbent.
    pub const MATCHED: Boundary = Boundary {
        eta: 1.0,
        roughness: 1.0,
        alpha: 0.0,
    };

    /// The reflected fraction `F^k` for light travelling along `d` meeting the
    /// surface with geometric normal `n` (either orientation); `entering` says
    /// whether it comes from the air.
    pub fn reflectance(&self, d: DVec3, n: DVec3, entering: bool) -> f64 {
        if self.eta == 1.0 {
            return 0.0;
        }
        let eta = if entering { self.eta } else { 1.0 / self.eta };
        let f = fresnel_dielectric(d.dot(n).abs(), eta);
        if f >= 1.0 {
            1.0
        } else {
            f.powf(self.roughness)
        }
    }

    /// The microfacet surface, where the boundary has one (α > 0 and an
    /// index that differs from the air's).
    pub fn rough(&self) -> Option<super::microfacet::RoughDielectric> {
        (self.alpha > 0.0 && self.eta != 1.0).then_some(super::microfacet::RoughDielectric {
            eta: self.eta,
            k: self.roughness,
            alpha: self.alpha,
        })
    }

    /// Where a path travelling along `d` goes on after meeting the surface
    /// of geometric normal `n`, from the air (`entering`) or not: its
    /// direction, whether it crossed, and the factor on its weight; `None`
    /// where a rough surface absorbs it (a sampled direction on the wrong
    /// side). `u` uniform.
    pub fn scatter(
        &self,
        d: DVec3,
        n: DVec3,
        entering: bool,
        u: [f64; 3],
    ) -> Option<(DVec3, bool, f64)> {
        match self.rough() {
            Some(r) => r
                .sample(d, n, entering, u)
                .map(|s| (s.wi, s.transmitted, s.weight)),
            None => Some(match self.cross(d, n, entering, u[0]) {
                Crossing::Reflected(r) => (r, false, 1.0),
                Crossing::Transmitted(t) => (t, true, 1.0),
            }),
        }
    }

    /// Picks reflection with probability `F^k`, else refraction, with the
    /// uniform number `u`. Since the choice is made with the probabilities
    /// themselves, a path's weight is unchanged.
    pub fn cross(&self, d: DVec3, n: DVec3, entering: bool, u: f64) -> Crossing {
        let n_facing = if d.dot(n) < 0.0 { n } else { -n };
        if self.eta == 1.0 {
            return Crossing::Transmitted(d);
        }
        let r = self.reflectance(d, n, entering);
        if u < r {
            return Crossing::Reflected(reflect(d, n_facing));
        }
        let eta = if entering { self.eta } else { 1.0 / self.eta };
        match refract(d, n_facing, eta) {
            Some(t) => Crossing::Transmitted(t),
            None => Crossing::Reflected(reflect(d, n_facing)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_known_values() {
        // Normal incidence: ((η - 1)/(η + 1))² = 0.04 for glass.
        assert!((fresnel_dielectric(1.0, 1.5) - 0.04).abs() < 1e-12);
        // Brewster's angle tan θ = η: r_p = 0, F = r_s²/2.
        let theta = 1.5f64.atan();
        let f = fresnel_dielectric(theta.cos(), 1.5);
        let cos_t = (1.0 - theta.sin().powi(2) / 2.25).sqrt();
        let rs = (theta.cos() - 1.5 * cos_t) / (theta.cos() + 1.5 * cos_t);
        assert!((f - rs * rs / 2.0).abs() < 1e-12);
        // Total internal reflection beyond the critical angle from inside.
        let critical = (1.0f64 / 1.5).asin();
        assert_eq!(fresnel_dielectric((critical + 0.01).cos(), 1.0 / 1.5), 1.0);
        assert!(fresnel_dielectric((critical - 0.01).cos(), 1.0 / 1.5) < 1.0);
        // Grazing incidence reflects everything.
        assert!((fresnel_dielectric(0.0, 1.5) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn refraction_obeys_snell() {
        let n = DVec3::Z;
        let d = DVec3::new(0.6, 0.0, -0.8);
        let t = refract(d, n, 1.5).unwrap();
        let sin_i = 0.6;
        let sin_t = t.x.hypot(t.y);
        assert!((sin_i - 1.5 * sin_t).abs() < 1e-12);
        assert!(t.z < 0.0 && (t.length() - 1.0).abs() < 1e-12);
        // And back out: the original direction.
        let back = refract(-t, -n, 1.0 / 1.5).unwrap();
        assert!((back + d).length() < 1e-12);
    }

    /// Roughness lowers reflection, most at normal incidence.
    #[test]
    fn roughness_exponent_lowers_reflection() {
        let smooth = Boundary {
            eta: 1.5,
            roughness: 1.0,
            alpha: 0.0,
        };
        let rough = Boundary {
            eta: 1.5,
            roughness: 2.0,
            alpha: 0.0,
        };
        let n = DVec3::Z;
        let normal = -DVec3::Z;
        let grazing = DVec3::new(0.99, 0.0, -(1.0f64 - 0.99 * 0.99).sqrt());
        let r0 = smooth.reflectance(normal, n, true);
        let r1 = rough.reflectance(normal, n, true);
        assert!((r1 - r0 * r0).abs() < 1e-15 && r1 < r0);
        let g0 = smooth.reflectance(grazing, n, true);
        let g1 = rough.reflectance(grazing, n, true);
        assert!(g1 / g0 > r1 / r0);
        // Transmission picks the refracted side; reflection keeps the side.
        assert!(
            matches!(smooth.cross(normal, n, true, 0.5), Crossing::Transmitted(t) if t.z < 0.0)
        );
        assert!(matches!(smooth.cross(normal, n, true, 0.01), Crossing::Reflected(r) if r.z > 0.0));
    }
}
