//! The solid procedural textures of the quarry (Dorsey et al. 1999, section 4.2),
//! each mapping a point p (meters, stone frame) to a number u in [0, 1) that picks
//! the phase by the cumulative phase shares: phase i holds the points whose u lies
//! in `[Σ_{j<i} share_j, Σ_{j≤i} share_j)`. Because u is uniformly distributed
//! over a large volume, each phase fills its share of the stone.
//!
//! Granite's u is a hash of the grain, uniform by construction. The other stones
//! compute a scalar field v(p) whose larger values mean "more vein", "more iron",
//! "more seam", and take u = F(v), F the distribution function of v estimated
//! from 32768 samples spread over a block of stone many features across (histogram
//! equalization). So the phases, listed in a stone file from low v to high v, nest:
//! a vein's core is the last phase and its halo the one before.
//!
//! Notation, used in each stone's file: N(x) is Perlin gradient noise (Perlin 1985, "An image synthesizer";
//! the `noise` crate, about ±0.5), `fbm_k(x) = Σ_{o<k} N(2^o x) / 2^o / Σ 2^-o`,
//! `(e₁, e₂, n)` an orthonormal frame with n the stone's normal, `H(c)` a hash of
//! a cell or an index to [0, 1), `G(x) = exp(-x²)`.
//!
//! Each stone computes its field in its own file (`granite.rs`, `marble.rs`,
//! `sandstone.rs`, `limestone.rs`, with its equations); the noise and hashes
//! they share are in `noise.rs`, the stone's frame and the log-normal layer
//! sequence in `frame.rs`.
//!
//! Where each model comes from (Worley, Aurenhammer, Perlin, domain warping,
//! log-normal bed thicknesses, stylolites): `fixtures/stones/minerals.md`, "The
//! patterns", references 10 to 19.
//!
//! Perlin noise comes from the `noise` crate. Its Worley generator is not used: it
//! takes the cell value from the same hash that places the feature point and
//! searches 8 cells, which biases the phase shares; ours is a few lines.

mod frame;
mod granite;
mod limestone;
mod marble;
mod noise;
mod sandstone;

use super::spec::PatternSpec;
use glam::DVec3;
use granite::Granite;
use limestone::Seams;
use marble::Marble;
use noise::{unit, Noise};
use sandstone::Beds;

use crate::hash::mix64;

/// Samples of the field used to estimate its distribution function.
const CALIBRATION_SAMPLES: u64 = 1 << 15;

/// A compiled pattern with its seeded noise.
#[derive(Clone, Debug)]
pub struct Pattern {
    kind: Kind,
    noise: Noise,
    /// The field at the calibration samples, sorted (empty for granite).
    table: Vec<f64>,
}

#[derive(Clone, Debug)]
enum Kind {
    Granite(Granite),
    Marble(Marble),
    Beds(Beds),
    Seams(Seams),
}

impl Pattern {
    pub fn new(spec: &PatternSpec, seed: u64) -> Self {
        let kind = match spec {
            PatternSpec::Granite {
                grain,
                warp,
                size_spread,
            } => Kind::Granite(Granite {
                inv_grain: 1.0 / grain,
                warp: *warp,
                spread: *size_spread,
            }),
            PatternSpec::Marble(m) => Kind::Marble(Marble::new(m)),
            PatternSpec::Sandstone(s) => Kind::Beds(Beds::new(s, seed)),
            PatternSpec::Limestone(l) => Kind::Seams(Seams::new(l, seed)),
        };
        let mut pattern = Pattern {
            kind,
            noise: Noise::new(seed),
            table: Vec::new(),
        };
        if let Some(side) = pattern.calibration_side() {
            let s = seed ^ 0xca1;
            let mut table: Vec<f64> = (0..CALIBRATION_SAMPLES)
                .map(|i| {
                    let p = DVec3::new(
                        unit(mix64(s ^ (3 * i))),
                        unit(mix64(s ^ (3 * i + 1))),
                        unit(mix64(s ^ (3 * i + 2))),
                    );
                    pattern.field((p - 0.5) * side)
                })
                .collect();
            table.sort_by(f64::total_cmp);
            pattern.table = table;
        }
        pattern
    }

    /// The side (m) of the block sampled for the distribution of the field: many
    /// veins, beds or seams across. None for granite.
    fn calibration_side(&self) -> Option<f64> {
        match &self.kind {
            Kind::Granite(_) => None,
            Kind::Marble(m) => Some(30.0 * m.scale.max(1.0 / m.inv_spacing)),
            Kind::Beds(b) => Some(400.0 * b.seq.period / frame::SEQUENCE_LEN as f64),
            Kind::Seams(s) => Some(300.0 * s.seq.period / frame::SEQUENCE_LEN as f64),
        }
    }

    /// The phase selector u in [0, 1) at `p` (meters, stone frame).
    pub fn u(&self, p: DVec3) -> f64 {
        match &self.kind {
            Kind::Granite(g) => g.u(&self.noise, p),
            _ => self.equalize(self.field(p)),
        }
    }

    /// F(v): the share of the calibration samples below v, interpolated
    /// linearly between them, in (0, 1).
    fn equalize(&self, v: f64) -> f64 {
        let t = &self.table;
        let n = t.len() as f64;
        let i = t.partition_point(|&x| x < v);
        if i == 0 {
            return 0.25 / n;
        }
        if i == t.len() {
            return 1.0 - 0.25 / n;
        }
        let (a, b) = (t[i - 1], t[i]);
        let f = if b > a { (v - a) / (b - a) } else { 0.5 };
        (i as f64 - 0.5 + f) / n
    }

    /// The field v at p (see the module documentation).
    fn field(&self, p: DVec3) -> f64 {
        match &self.kind {
            Kind::Granite(_) => 0.0,
            Kind::Marble(m) => m.field(&self.noise, p),
            Kind::Beds(b) => b.field(&self.noise, p),
            Kind::Seams(s) => s.field(&self.noise, p),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn u_is_in_the_unit_interval() {
        for (name, _) in super::super::PRESETS {
            let spec = super::super::StoneSpec::preset(name).unwrap();
            let p = Pattern::new(&spec.pattern, 1);
            for i in 0..1000u64 {
                let x = DVec3::new(unit(mix64(i)), unit(mix64(i + 7)), -unit(mix64(i + 9)));
                let u = p.u(x);
                assert!((0.0..1.0).contains(&u), "{name}: {u}");
            }
        }
    }

    /// In limestone the percentile cuts between the phases fall inside the
    /// features that carry them: more of the stone is seam (v ≥ 2) than the seam
    /// phase's share, and more is seam or shell (v ≥ 1) than both shares, so a
    /// shell is never drawn in seam color nor a mottle in shell color.
    #[test]
    fn limestone_features_hold_their_phases() {
        let spec = super::super::StoneSpec::preset("limestone").unwrap();
        let share = |name: &str| {
            spec.phases
                .iter()
                .find(|p| p.name == name)
                .map(|p| p.share)
                .unwrap()
        };
        let (seam, shell) = (share("stylolite_seam"), share("shell"));
        for seed in [1, 2, 3] {
            let p = Pattern::new(&spec.pattern, seed);
            let above =
                |v: f64| p.table.iter().filter(|&&x| x >= v).count() as f64 / p.table.len() as f64;
            let (s2, s1) = (above(2.0), above(1.0));
            println!(
                "seed {seed}: seams {s2:.4} (share {seam}), seams and shells {s1:.4} (shares {})",
                seam + shell
            );
            assert!(s2 > seam, "seams fill {s2}, less than their share {seam}");
            assert!(
                s1 > seam + shell,
                "seams and shells fill {s1}, less than {}",
                seam + shell
            );
        }
    }
}
