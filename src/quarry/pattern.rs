//! The solid procedural textures of the quarry (Dorsey et al. 1999, section 4.2),
//! each mapping a point in meters to a number u in [0, 1) that picks the phase by
//! the cumulative phase shares. Because u is uniformly distributed over a large
//! volume, each phase fills its share of the stone.
//!
//! - Granite: cellular texture after Worley 1996, "A cellular texture basis
//!   function": the grain of p is the nearest feature point of a jittered grid
//!   (one point per cell, searched over the 27 neighbouring cells), and u is a hash
//!   of that cell, independent of where the point lies. The grain boundaries are
//!   distorted by a Perlin-noise warp of the domain.
//! - Marble and sandstone: Perlin 1985, "An image synthesizer": u is the fractional
//!   part of `p·n / spacing + A·T(p / scale)` with the turbulence
//!   `T(p) = Σ_{o<octaves} |N(2^o p)| / 2^o`, normalized by `Σ 2^-o`, N Perlin noise.
//! - Limestone: the same planes displaced by ridged noise `Σ (1 - |N|)² / 2^o`,
//!   which gives the toothed profile of stylolite seams.
//!
//! Perlin noise comes from the `noise` crate. Its Worley generator is not used: it
//! takes the cell value from the same hash that places the feature point and
//! searches 8 cells, which biases the phase shares; ours is a few lines.

use super::spec::PatternSpec;
use glam::DVec3;
use noise::{NoiseFn, Perlin};

/// A compiled pattern with its seeded noise.
#[derive(Clone, Debug)]
pub struct Pattern {
    kind: Kind,
    perlin: Perlin,
    seed: u64,
}

#[derive(Clone, Debug)]
enum Kind {
    Cellular {
        inv_grain: f64,
        warp: f64,
    },
    Layered {
        normal: DVec3,
        inv_spacing: f64,
        amplitude: f64,
        inv_scale: f64,
        octaves: u32,
        profile: Profile,
    },
}

/// How the planes are displaced.
#[derive(Clone, Copy, Debug)]
enum Profile {
    Turbulence,
    Ridged,
}

/// splitmix64 finalizer (Steele, Lea and Flood 2014).
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

fn hash_cell(seed: u64, c: [i64; 3], salt: u64) -> u64 {
    let mut h = mix64(seed ^ salt);
    for v in c {
        h = mix64(h ^ (v as u64));
    }
    h
}

/// A hash to [0, 1) with 53 bits.
fn unit(h: u64) -> f64 {
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

const POINT_X: u64 = 0x51;
const POINT_Y: u64 = 0x52;
const POINT_Z: u64 = 0x53;
const VALUE: u64 = 0x56;

impl Pattern {
    pub fn new(spec: &PatternSpec, seed: u64) -> Self {
        let kind = match spec {
            PatternSpec::Granite { grain, warp } => Kind::Cellular {
                inv_grain: 1.0 / grain,
                warp: *warp,
            },
            PatternSpec::Marble(l) | PatternSpec::Sandstone(l) => Kind::Layered {
                normal: DVec3::from(l.normal).normalize(),
                inv_spacing: 1.0 / l.spacing,
                amplitude: l.turbulence,
                inv_scale: 1.0 / l.turbulence_scale,
                octaves: l.octaves,
                profile: Profile::Turbulence,
            },
            PatternSpec::Limestone {
                normal,
                spacing,
                seam_amplitude,
                seam_scale,
            } => Kind::Layered {
                normal: DVec3::from(*normal).normalize(),
                inv_spacing: 1.0 / spacing,
                amplitude: *seam_amplitude,
                inv_scale: 1.0 / seam_scale,
                octaves: 3,
                profile: Profile::Ridged,
            },
        };
        Pattern {
            kind,
            // The noise crate seeds its permutation table with 32 bits.
            perlin: Perlin::new(mix64(seed ^ 0x9e21) as u32),
            seed,
        }
    }

    /// The phase selector u in [0, 1) at `p` (meters, stone frame).
    pub fn u(&self, p: DVec3) -> f64 {
        match &self.kind {
            Kind::Cellular { inv_grain, warp } => {
                let mut q = p * *inv_grain;
                if *warp > 0.0 {
                    let w = q * 0.5;
                    q += *warp
                        * DVec3::new(
                            self.noise(w + DVec3::new(0.31, 0.17, 0.73)),
                            self.noise(w + DVec3::new(5.29, 1.91, 3.37)),
                            self.noise(w + DVec3::new(9.43, 7.61, 2.11)),
                        );
                }
                unit(hash_cell(self.seed, self.nearest_cell(q), VALUE))
            }
            Kind::Layered {
                normal,
                inv_spacing,
                amplitude,
                inv_scale,
                octaves,
                profile,
            } => {
                let q = p * *inv_scale;
                let d = match profile {
                    Profile::Turbulence => self.fractal(q, *octaves, |n| n.abs()),
                    Profile::Ridged => self.fractal(q, *octaves, |n| (1.0 - n.abs()).powi(2)),
                };
                let s = p.dot(*normal) * inv_spacing + amplitude * d;
                let f = s - s.floor();
                // s - floor(s) can round up to 1.0 for tiny negative s.
                if f >= 1.0 {
                    0.0
                } else {
                    f
                }
            }
        }
    }

    fn noise(&self, q: DVec3) -> f64 {
        self.perlin.get(q.to_array())
    }

    /// `Σ_{o<octaves} g(N(2^o q)) / 2^o`, divided by `Σ 2^-o`.
    fn fractal(&self, q: DVec3, octaves: u32, g: impl Fn(f64) -> f64) -> f64 {
        let (mut sum, mut norm, mut f) = (0.0, 0.0, 1.0);
        for _ in 0..octaves {
            sum += g(self.noise(q * f)) / f;
            norm += 1.0 / f;
            f *= 2.0;
        }
        sum / norm
    }

    /// The cell whose feature point is nearest to q (grid units). The 27 cells
    /// around q settle it unless the best point found is farther than any point
    /// outside them can be; then the 125 cells around q are searched. Ties go to
    /// the first cell in x, y, z order, so the answer is deterministic.
    fn nearest_cell(&self, q: DVec3) -> [i64; 3] {
        let base = q.floor();
        let f = q - base;
        let margin = f.min(DVec3::ONE - f).min_element();
        let (d2, cell) = self.nearest_in(q, 1);
        if d2 <= (1.0 + margin) * (1.0 + margin) {
            cell
        } else {
            self.nearest_in(q, 2).1
        }
    }

    fn nearest_in(&self, q: DVec3, r: i64) -> (f64, [i64; 3]) {
        let base = q.floor();
        let (bx, by, bz) = (base.x as i64, base.y as i64, base.z as i64);
        let mut best = (f64::INFINITY, [bx, by, bz]);
        for dz in -r..=r {
            for dy in -r..=r {
                for dx in -r..=r {
                    let c = [bx + dx, by + dy, bz + dz];
                    let f = DVec3::new(
                        c[0] as f64 + unit(hash_cell(self.seed, c, POINT_X)),
                        c[1] as f64 + unit(hash_cell(self.seed, c, POINT_Y)),
                        c[2] as f64 + unit(hash_cell(self.seed, c, POINT_Z)),
                    );
                    let d2 = f.distance_squared(q);
                    if d2 < best.0 {
                        best = (d2, c);
                    }
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pruned search finds the same feature point as searching the 343
    /// cells around the point.
    #[test]
    fn cellular_search_is_exact() {
        let p = Pattern::new(
            &PatternSpec::Granite {
                grain: 1.0,
                warp: 0.0,
            },
            7,
        );
        for i in 0..5000 {
            let q = DVec3::new(
                unit(mix64(i * 3)) * 10.0 - 5.0,
                unit(mix64(i * 3 + 1)) * 10.0 - 5.0,
                unit(mix64(i * 3 + 2)) * 10.0 - 5.0,
            );
            assert_eq!(p.nearest_cell(q), p.nearest_in(q, 3).1, "at {q}");
        }
    }

    #[test]
    fn u_is_in_the_unit_interval() {
        let specs = [
            PatternSpec::Granite {
                grain: 0.01,
                warp: 0.3,
            },
            PatternSpec::Limestone {
                normal: [0.0, 1.0, 0.0],
                spacing: 0.05,
                seam_amplitude: 0.2,
                seam_scale: 0.01,
            },
        ];
        for s in &specs {
            let p = Pattern::new(s, 1);
            for i in 0..1000u64 {
                let x = DVec3::new(unit(mix64(i)), unit(mix64(i + 7)), -unit(mix64(i + 9)));
                let u = p.u(x);
                assert!((0.0..1.0).contains(&u), "{u}");
            }
        }
    }
}
