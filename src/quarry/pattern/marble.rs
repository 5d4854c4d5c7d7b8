//! **Marble**: domain warp `p' = p + 0.8 warp L N₃(p / 2L)` (L = turbulence_scale),
//! vein coordinate `s = p'·n / spacing + 2 turbulence fbm(p' / L)`. The level
//! set s = k (integer) is vein k, with its own strength `a_k = H(k)^1.5` (many are
//! faint or absent, so the visible veins are irregularly spaced), a fading
//! `f_k(p) = smoothstep(-0.2, 0.3, N(1.3 p'/L + k φ))` along the vein, and a
//! half-width `w(p) = vein_width · exp(1.2 N(2 p'/L))` (spacings), giving
//! `V = a_k f_k G(|s - k| / w)`. Thin veinlets branch and wander as the zero set
//! of an anisotropic turbulence (3× faster along n, so they lean to the main
//! veins): `W = veinlets f' G(fbm_2(a) / 0.02)` with
//! `a = (p'·e₁, p'·e₂, 3 p'·n) 2/L` and `f' = smoothstep(0, 0.3, N(0.9 p'/L))`.
//! Grey clouds stretched along the veins:
//! `C = 0.5 + fbm_4((p'·e₁, p'·e₂, 3 p'·n) / L)`.
//! `v = max(V, W) + cloud · C + 0.015 H(p / 0.7 mm)` (the last term is the
//! sugary calcite grain).

use super::frame::Frame;
use super::noise::{
    gaussian, hash_index, hash_point, smoothstep, Noise, GRAIN, O4, O5, O6, O7, O8, VEIN,
};
use crate::quarry::spec::MarbleSpec;
use glam::DVec3;

#[derive(Clone, Debug)]
pub(super) struct Marble {
    frame: Frame,
    pub(super) inv_spacing: f64,
    turbulence: f64,
    pub(super) scale: f64,
    octaves: u32,
    warp: f64,
    width: f64,
    veinlets: f64,
    cloud: f64,
}

impl Marble {
    pub(super) fn new(m: &MarbleSpec) -> Marble {
        Marble {
            frame: Frame::new(m.normal),
            inv_spacing: 1.0 / m.spacing,
            turbulence: m.turbulence,
            scale: m.turbulence_scale,
            octaves: m.octaves,
            warp: m.warp,
            width: m.vein_width,
            veinlets: m.veinlets,
            cloud: m.cloud,
        }
    }

    /// The field v at `p` (meters, stone frame).
    pub(super) fn field(&self, n: &Noise, p: DVec3) -> f64 {
        let inv_l = 1.0 / self.scale;
        let pw = p + (0.8 * self.warp * self.scale) * n.noise3(p * (0.5 * inv_l));
        let qw = pw * inv_l;
        let s = pw.dot(self.frame.n) * self.inv_spacing
            + 2.0 * self.turbulence * n.fbm(qw + O4, self.octaves);
        let k = s.round();
        let d = (s - k).abs();
        let ki = k as i64;
        let strength = hash_index(n.seed, ki, VEIN).powf(1.5);
        let fade = smoothstep(
            -0.2,
            0.3,
            n.noise(qw * 1.3 + DVec3::splat(k * 1.618_034) + O5),
        );
        let width = self.width * (1.2 * n.noise(qw * 2.0 + O6)).exp();
        let vein = strength * fade * gaussian(d / width);
        let a = self.frame.local(pw, 3.0) * (2.0 * inv_l);
        let veinlet_fade = smoothstep(0.0, 0.3, n.noise(qw * 0.9 + O7));
        let veinlet = self.veinlets * veinlet_fade * gaussian(n.fbm(a + O7, 2) / 0.02);
        let c = 0.5 + n.fbm(self.frame.local(pw, 3.0) * inv_l + O8, 4);
        vein.max(veinlet) + self.cloud * c + 0.015 * hash_point(n.seed, p, 1.0 / 0.0007, GRAIN)
    }
}
