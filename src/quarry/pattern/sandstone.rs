//! **Sandstone**: a seeded sequence of 4096 beds of log-normal thickness (mean
//! `spacing`, coefficient of variation `thickness_cv`: σ² = ln(1 + cv²)),
//! repeating after their total; the height `h = p·n + 2 undulation fbm_3(p /
//! undulation_scale)` picks bed k and the position ξ ∈ [0, 1) in it. Bed k has a
//! value `b_k = H(k)` (its iron and clay: the phase), a lamina normal m_k (n, or
//! for a share `cross_bedded` of the beds tilted by a dip up to `foreset_dip` in
//! a random azimuth: cross-bed foresets), a lamina spacing λ_k, a contrast c_k
//! and a grading g_k uniform in ±`grading`:
//! `v = b_k + c_k sin(2π (p·m_k / λ_k + 0.6 N(p / 4λ_k))) / 2 + g_k (ξ - 1/2) +
//! speckle (H(p / grain) - 1/2)`. Laminae 0.6 to 1.6 `lamina` apart; contrast
//! 0.2 to 0.45 in cross-bedded beds, 0.08 to 0.2 in the others.

use super::frame::{Frame, Sequence, SEQUENCE_LEN};
use super::noise::{hash_index, hash_point, Noise, BED, GRAIN, O1, O2};
use crate::quarry::spec::SandstoneSpec;
use glam::DVec3;

#[derive(Clone, Debug)]
struct Bed {
    value: f64,
    lamina_normal: DVec3,
    inv_lamina: f64,
    contrast: f64,
    grading: f64,
}

#[derive(Clone, Debug)]
pub(super) struct Beds {
    frame: Frame,
    pub(super) seq: Sequence,
    beds: Vec<Bed>,
    undulation: f64,
    inv_undulation_scale: f64,
    inv_grain: f64,
    speckle: f64,
}

impl Beds {
    pub(super) fn new(s: &SandstoneSpec, seed: u64) -> Beds {
        let frame = Frame::new(s.normal);
        let seq = Sequence::new(seed, BED, s.spacing, s.thickness_cv);
        let beds = (0..SEQUENCE_LEN as i64)
            .map(|k| {
                let h = |salt: u64| hash_index(seed, k, BED ^ (salt << 8));
                let cross = h(1) < s.cross_bedded;
                let (lamina_normal, contrast) = if cross {
                    let dip = (0.4 + 0.6 * h(2)) * s.foreset_dip.to_radians();
                    let az = std::f64::consts::TAU * h(3);
                    let tilt = frame.e1 * az.cos() + frame.e2 * az.sin();
                    (frame.n * dip.cos() + tilt * dip.sin(), 0.2 + 0.25 * h(4))
                } else {
                    (frame.n, 0.08 + 0.12 * h(4))
                };
                Bed {
                    value: h(0),
                    lamina_normal,
                    inv_lamina: 1.0 / (s.lamina * (0.6 + h(5))),
                    contrast,
                    grading: 2.0 * s.grading * (h(6) - 0.5),
                }
            })
            .collect();
        Beds {
            frame,
            seq,
            beds,
            undulation: s.undulation,
            inv_undulation_scale: 1.0 / s.undulation_scale,
            inv_grain: 1.0 / s.grain,
            speckle: s.speckle,
        }
    }

    /// The field v at `p` (meters, stone frame).
    pub(super) fn field(&self, n: &Noise, p: DVec3) -> f64 {
        let h = p.dot(self.frame.n)
            + 2.0 * self.undulation * n.fbm(p * self.inv_undulation_scale + O1, 3);
        let (k, base, t) = self.seq.locate(h);
        let xi = ((h - base) / t).clamp(0.0, 1.0);
        let bed = &self.beds[k];
        let l = p.dot(bed.lamina_normal) * bed.inv_lamina
            + 0.6 * n.noise(p * (0.25 * bed.inv_lamina) + O2);
        let lamina = 0.5 * (std::f64::consts::TAU * l).sin();
        let speckle = hash_point(n.seed, p, self.inv_grain, GRAIN) - 0.5;
        bed.value + bed.contrast * lamina + bed.grading * (xi - 0.5) + self.speckle * speckle
    }
}
