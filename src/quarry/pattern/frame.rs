//! The stone's frame (an orthonormal frame around its normal) and the
//! sequence of log-normal layers the bedded stones are built on.

use super::noise::gauss;
use glam::DVec3;

/// Beds or seam intervals in a sequence before it repeats.
pub(super) const SEQUENCE_LEN: usize = 4096;

/// An orthonormal frame whose third axis is the stone's normal.
#[derive(Clone, Copy, Debug)]
pub(super) struct Frame {
    pub(super) e1: DVec3,
    pub(super) e2: DVec3,
    pub(super) n: DVec3,
}

impl Frame {
    pub(super) fn new(normal: [f64; 3]) -> Frame {
        let n = DVec3::from(normal).normalize();
        let a = if n.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
        let e1 = (a - n * n.dot(a)).normalize();
        Frame {
            e1,
            e2: n.cross(e1),
            n,
        }
    }

    /// p in the frame, with the normal component scaled by `k`.
    pub(super) fn local(&self, p: DVec3, k: f64) -> DVec3 {
        DVec3::new(p.dot(self.e1), p.dot(self.e2), k * p.dot(self.n))
    }
}

/// Layers of log-normal thickness along the normal, repeating after `period`.
#[derive(Clone, Debug)]
pub(super) struct Sequence {
    /// Top of each layer, from 0 (the base of layer 0) to `period`.
    pub(super) tops: Vec<f64>,
    pub(super) period: f64,
}

impl Sequence {
    pub(super) fn new(seed: u64, salt: u64, mean: f64, cv: f64) -> Sequence {
        let sigma2 = (1.0 + cv * cv).ln();
        let (sigma, mu) = (sigma2.sqrt(), mean.ln() - 0.5 * sigma2);
        let mut top = 0.0;
        let tops = (0..SEQUENCE_LEN as i64)
            .map(|k| {
                top += (mu + sigma * gauss(seed, k, salt)).exp();
                top
            })
            .collect();
        Sequence { tops, period: top }
    }

    /// The layer holding height h: its index, base and thickness.
    pub(super) fn locate(&self, h: f64) -> (usize, f64, f64) {
        let hm = h.rem_euclid(self.period);
        let k = self
            .tops
            .partition_point(|&t| t <= hm)
            .min(self.tops.len() - 1);
        let base = if k == 0 { 0.0 } else { self.tops[k - 1] };
        // The base in h's own period, so that h - base is the position in the layer.
        (k, h - (hm - base), self.tops[k] - base)
    }
}

#[cfg(test)]
mod tests {
    use super::super::noise::{unit, BED};
    use super::*;
    use crate::hash::mix64;

    /// Layers of the sequence are found where their tops say, in any period.
    #[test]
    fn sequence_locates_layers() {
        let s = Sequence::new(3, BED, 0.1, 0.6);
        for i in 0..2000 {
            let h = (unit(mix64(i)) - 0.5) * 3.0 * s.period;
            let (k, base, t) = s.locate(h);
            assert!(
                h >= base - 1e-9 && h < base + t + 1e-9,
                "{h} in {k}: {base} + {t}"
            );
            assert!((t - (s.tops[k] - if k == 0 { 0.0 } else { s.tops[k - 1] })).abs() < 1e-12);
        }
        let mean = s.period / SEQUENCE_LEN as f64;
        assert!((mean - 0.1).abs() < 0.01, "mean thickness {mean}");
    }
}
