//! Optical properties of a mixture of minerals and the color they show.
//!
//! The extinction coefficients of a mixture are the volume-fraction weighted sums
//! of its minerals' coefficients (each mineral fills its share of the path). The
//! color of a point is the total diffuse reflectance of a semi-infinite medium with
//! those coefficients in the dipole model of Jensen, Marschner, Levoy and Hanrahan
//! 2001, "A Practical Model for Subsurface Light Transport":
//!
//! `Rd = α'/2 · (1 + exp(-4/3 · A · √(3(1-α')))) · exp(-√(3(1-α')))`, with the
//! reduced albedo `α' = σs' / (σs' + σa)`, `A = (1 + Fdr) / (1 - Fdr)` and the
//! diffuse Fresnel reflectance `Fdr = -1.440/η² + 0.710/η + 0.668 + 0.0636 η`.
//!
//! `fixtures/stones/optics.py` inverts the same formula to derive the presets'
//! absorption from a target color.

/// Diffuse Fresnel reflectance for relative index of refraction `eta`
/// (Jensen et al. 2001, after Egan and Hilgeman 1979).
pub fn fresnel_diffuse(eta: f64) -> f64 {
    -1.440 / (eta * eta) + 0.710 / eta + 0.668 + 0.0636 * eta
}

/// Total diffuse reflectance Rd of a medium with reduced scattering `sigma_s`
/// and absorption `sigma_a` (any one unit, per length) and index `eta`.
pub fn diffuse_reflectance(sigma_s: f64, sigma_a: f64, eta: f64) -> f64 {
    let ext = sigma_s + sigma_a;
    if ext <= 0.0 {
        return 0.0;
    }
    let alpha = sigma_s / ext;
    let fdr = fresnel_diffuse(eta);
    let a = (1.0 + fdr) / (1.0 - fdr);
    let s = (3.0 * (1.0 - alpha)).max(0.0).sqrt();
    0.5 * alpha * (1.0 + (-4.0 / 3.0 * a * s).exp()) * (-s).exp()
}

/// Linear RGB in [0, 1] to 8-bit sRGB (IEC 61966-2-1 transfer function).
pub fn linear_to_srgb8(c: f64) -> u8 {
    (linear_to_srgb(c) * 255.0 + 0.5).floor().clamp(0.0, 255.0) as u8
}

/// Linear RGB to sRGB-encoded in [0, 1] (IEC 61966-2-1 transfer function),
/// without quantizing. The input is clamped to [0, 1].
pub fn linear_to_srgb(c: f64) -> f64 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflectance_limits() {
        // No absorption: α' = 1, Rd = (1 + 1) / 2 = 1.
        assert!((diffuse_reflectance(1.0, 0.0, 1.5) - 1.0).abs() < 1e-12);
        // Rd falls as absorption rises.
        let r: Vec<f64> = [0.001, 0.01, 0.1, 1.0]
            .iter()
            .map(|&a| diffuse_reflectance(2.0, a, 1.5))
            .collect();
        assert!(r.windows(2).all(|w| w[1] < w[0]), "{r:?}");
        // Jensen's marble comes out a warm white: red above blue, all above 0.7.
        let m: Vec<f64> = [(2.19, 0.0021), (2.62, 0.0041), (3.00, 0.0071)]
            .iter()
            .map(|&(s, a)| diffuse_reflectance(s, a, 1.5))
            .collect();
        assert!(m[0] > m[2] && m[2] > 0.7, "{m:?}");
        assert_eq!(linear_to_srgb8(1.0), 255);
        assert_eq!(linear_to_srgb8(0.0), 0);
        assert_eq!(linear_to_srgb8(0.2159), 128);
    }
}
