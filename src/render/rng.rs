//! The renderer's random numbers: one SplitMix64 stream (Steele, Lea and Flood
//! 2014) per (seed, stream) pair, where a stream is a pixel sample or a photon.
//! Every path draws only from its own stream, so an image depends on the seed
//! and not on how many threads rendered it or in which order.

use crate::hash::{mix64, GOLDEN};

/// A SplitMix64 stream.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
}

impl Rng {
    /// The stream `stream` of seed `seed`.
    pub fn new(seed: u64, stream: u64) -> Rng {
        Rng {
            state: mix64(mix64(seed) ^ stream.wrapping_mul(GOLDEN)),
        }
    }

    fn next_u64(&mut self) -> u64 {
        let z = mix64(self.state);
        self.state = self.state.wrapping_add(GOLDEN);
        z
    }

    /// A uniform number in [0, 1), with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Two uniform numbers.
    pub fn next2(&mut self) -> [f64; 2] {
        [self.uniform(), self.uniform()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::stats::chi_square_p;

    #[test]
    fn streams_are_uniform_and_distinct() {
        let mut counts = vec![0.0; 64];
        let n = 64_000;
        for s in 0..64u64 {
            let mut r = Rng::new(1, s);
            for _ in 0..n / 64 {
                let x = r.uniform();
                assert!((0.0..1.0).contains(&x));
                counts[(x * 64.0) as usize] += 1.0;
            }
        }
        assert!(chi_square_p(&counts, &vec![n as f64 / 64.0; 64]) > 1e-3);
        let a: Vec<f64> = (0..8).map(|_| Rng::new(1, 2).uniform()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
        assert_ne!(Rng::new(1, 2).uniform(), Rng::new(1, 3).uniform());
        assert_ne!(Rng::new(1, 2).uniform(), Rng::new(2, 2).uniform());
    }
}
