//! Noise and hashes the stones share: Perlin gradient noise N (the `noise`
//! crate, seeded with 32 bits of the stone's seed), its fractal sums, hashes
//! of cells and indices to [0, 1), a standard normal number per index, the
//! smoothstep and the Gaussian G(x) = exp(-x²). The salts keep each use of
//! the hash apart; the offsets O1 to O8 decorrelate the noise's uses.

use crate::hash::mix64;
use glam::DVec3;
use noise::{NoiseFn, Perlin};

/// 2^52: from here on every f64 is an integer.
pub(super) const NOISE_REACH: f64 = 4_503_599_627_370_496.0;

/// Perlin noise seeded for one stone, with the seed the hashes use.
#[derive(Clone, Debug)]
pub(super) struct Noise {
    perlin: Perlin,
    pub(super) seed: u64,
}

impl Noise {
    pub(super) fn new(seed: u64) -> Noise {
        Noise {
            // The noise crate seeds its permutation table with 32 bits.
            perlin: Perlin::new(mix64(seed ^ 0x9e21) as u32),
            seed,
        }
    }

    /// N(q). Beyond [`NOISE_REACH`] an f64 has no fraction left, so the
    /// gradient noise there is its value at the lattice points, 0; inputs
    /// beyond it, or not finite, give 0 (the noise crate would panic
    /// converting them to integers).
    pub(super) fn noise(&self, q: DVec3) -> f64 {
        if !(q.is_finite() && q.abs().max_element() < NOISE_REACH) {
            return 0.0;
        }
        self.perlin.get(q.to_array())
    }

    pub(super) fn noise3(&self, q: DVec3) -> DVec3 {
        DVec3::new(self.noise(q + O1), self.noise(q + O2), self.noise(q + O3))
    }

    /// `fbm_k(q) = Σ_{o<k} N(2^o q) / 2^o`, divided by `Σ 2^-o`.
    pub(super) fn fbm(&self, q: DVec3, octaves: u32) -> f64 {
        self.fractal(q, octaves, |n| n)
    }

    /// Ridged turbulence `Σ (1 - |N|)² / 2^o / Σ 2^-o`, minus its mean of about
    /// 0.6: the toothed profile of a stylolite.
    pub(super) fn ridged(&self, q: DVec3, octaves: u32) -> f64 {
        self.fractal(q, octaves, |n| (1.0 - 2.0 * n.abs()).powi(2)) - 0.6
    }

    fn fractal(&self, q: DVec3, octaves: u32, g: impl Fn(f64) -> f64) -> f64 {
        let (mut sum, mut norm, mut f) = (0.0, 0.0, 1.0);
        for _ in 0..octaves {
            sum += g(self.noise(q * f)) / f;
            norm += 1.0 / f;
            f *= 2.0;
        }
        sum / norm
    }
}

/// A hash of cell `c` (or an index) under `seed` and `salt`.
pub(super) fn hash_cell(seed: u64, c: [i64; 3], salt: u64) -> u64 {
    let mut h = mix64(seed ^ salt);
    for v in c {
        h = mix64(h ^ (v as u64));
    }
    h
}

/// A hash to [0, 1) with 53 bits.
pub(super) fn unit(h: u64) -> f64 {
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// H(k) for an index.
pub(super) fn hash_index(seed: u64, k: i64, salt: u64) -> f64 {
    unit(hash_cell(seed, [k, 0, 0], salt))
}

/// A standard normal number for index k (Box-Muller).
pub(super) fn gauss(seed: u64, k: i64, salt: u64) -> f64 {
    let u1 = 1.0 - hash_index(seed, k, salt);
    let u2 = hash_index(seed, k, salt ^ 0xa5a5);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// H of the cell of size 1/inv at p.
pub(super) fn hash_point(seed: u64, p: DVec3, inv: f64, salt: u64) -> f64 {
    let c = (p * inv).floor();
    unit(hash_cell(seed, [c.x as i64, c.y as i64, c.z as i64], salt))
}

/// The smoothstep of x from a to b.
pub(super) fn smoothstep(a: f64, b: f64, x: f64) -> f64 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// G(x) = exp(-x²).
pub(super) fn gaussian(x: f64) -> f64 {
    (-x * x).exp()
}

pub(super) const POINT_X: u64 = 0x51;
pub(super) const POINT_Y: u64 = 0x52;
pub(super) const POINT_Z: u64 = 0x53;
pub(super) const VALUE: u64 = 0x56;
pub(super) const WEIGHT: u64 = 0x57;
pub(super) const VEIN: u64 = 0x61;
pub(super) const GRAIN: u64 = 0x62;
pub(super) const BED: u64 = 0x71;
pub(super) const SEAM: u64 = 0x81;
pub(super) const FOSSIL: u64 = 0x91;

pub(super) const O1: DVec3 = DVec3::new(0.31, 0.17, 0.73);
pub(super) const O2: DVec3 = DVec3::new(5.29, 1.91, 3.37);
pub(super) const O3: DVec3 = DVec3::new(9.43, 7.61, 2.11);
pub(super) const O4: DVec3 = DVec3::new(13.7, 4.13, 8.89);
pub(super) const O5: DVec3 = DVec3::new(2.71, 19.3, 6.07);
pub(super) const O6: DVec3 = DVec3::new(23.9, 11.3, 17.1);
pub(super) const O7: DVec3 = DVec3::new(7.77, 29.1, 31.3);
pub(super) const O8: DVec3 = DVec3::new(37.3, 3.33, 41.9);
