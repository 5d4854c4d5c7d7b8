//! What weathering did to the stone, as a change of its medium: the world
//! grids a `weather` run writes modulate the quarry's coefficients (section
//! 5.2 of Dorsey et al. 1999: the minerals the simulation moved colour the
//! stone).
//!
//! At a point p, with the fresh stone's coefficients `k₀(p)` (the quarry at
//! full resolution) and the volume fractions `fᵢ(p)` of the weathering
//! products from the grids (trilinear, each clamped to [0, 1], scaled down
//! together where they sum past 1):
//!
//! `k(p) = (1 − Σ fᵢ) k₀(p) + Σ fᵢ kᵢ + k_crack(p)`
//!
//! * `salt` (gypsum, halite, the crust): white scattering,
//!   [`SALT_OPTICS`];
//! * `carbon` (soot, the black crust): black absorption, [`CARBON_OPTICS`];
//! * `iron_stain` (iron oxyhydroxide the water deposited): yellow-brown
//!   absorption, the stone's `iron_oxide` mineral optics, or
//!   [`IRON_STAIN_OPTICS`] when the stone has none;
//! * `decay` (the decay index d, section 4.3.4): microcracks add
//!   interfaces, so reduced scattering `σs'_crack = CRACK_SCATTERING ·
//!   min(d / DECAY_FULL, 1)`: decayed marble turns chalky ("sugaring").
//!   This is our reading; the paper gives no optics for decay.
//!
//! Reduced coefficients per mm become σs = 1000 · σs' / (1 − ḡ) per metre as
//! for the fresh stone ([`super::medium`]). A grid the folder lacks
//! contributes nothing. Fresh stone holds no salt, carbon or stain, so the
//! modulation is exactly zero wherever the simulation changed nothing.

use super::medium::Coefficients;
use super::phase::TwoLobe;
use crate::quarry::optics::diffuse_reflectance;
use crate::quarry::Stone;
pub use crate::sim::fields::{CARBON_OPTICS, IRON_STAIN_OPTICS, SALT_OPTICS};
use crate::volume::sample::sample_world;
use crate::volume::{Grid, Transform, Tree};
use glam::DVec3;

/// Reduced scattering (per mm) that fully decayed stone gains from cracks.
pub const CRACK_SCATTERING: f64 = 2.0;
/// The decay index (years of full wetting) at which cracking saturates.
pub const DECAY_FULL: f64 = 100.0;

/// The most voxels scanned for one cell's bound (see `Field::max_in`).
const MAX_SCAN: usize = 1 << 20;

/// The names of the product grids, in the order of [`Weathering`]'s products.
pub const PRODUCTS: [&str; 3] = ["salt", "carbon", "iron_stain"];

/// One grid sampled in world space.
#[derive(Clone, Debug)]
struct Field {
    tree: Tree<f32>,
    transform: Transform,
    /// The largest active value.
    max: f64,
}

impl Field {
    fn from(grid: &Grid) -> Option<Field> {
        let tree = grid.float_tree()?.clone();
        let max = grid.stats().max.first().copied().unwrap_or(0.0) as f64;
        Some(Field {
            tree,
            transform: grid.transform,
            max: if max.is_finite() { max } else { 0.0 },
        })
    }

    /// The largest value the trilinear field takes in the box `[lo, hi]`
    /// (world): the largest voxel among those whose blend reaches it, or the
    /// field's active maximum where that box is too large to scan.
    fn max_in(&self, lo: DVec3, hi: DVec3) -> f64 {
        let a = self.transform.world_to_index(lo.to_array());
        let b = self.transform.world_to_index(hi.to_array());
        let mut range = [(0i64, 0i64); 3];
        let mut count = 1.0f64;
        for d in 0..3 {
            let (x, y) = (a[d].min(b[d]).floor(), a[d].max(b[d]).floor() + 1.0);
            if !(x.is_finite() && y.is_finite() && x.abs() < 1e9 && y.abs() < 1e9) {
                return self.max.max(self.background());
            }
            range[d] = (x as i64, y as i64);
            count *= y - x + 1.0;
        }
        if count > MAX_SCAN as f64 {
            return self.max.max(self.background());
        }
        let mut m = f64::NEG_INFINITY;
        for i in range[0].0..=range[0].1 {
            for j in range[1].0..=range[1].1 {
                for k in range[2].0..=range[2].1 {
                    let v = self.tree.get([i as i32, j as i32, k as i32]) as f64;
                    if v.is_finite() {
                        m = m.max(v);
                    }
                }
            }
        }
        m
    }

    fn background(&self) -> f64 {
        let v = self.tree.background as f64;
        if v.is_finite() {
            v
        } else {
            0.0
        }
    }

    fn at(&self, p: DVec3) -> f64 {
        let v = sample_world(&self.tree, &self.transform, p.to_array()) as f64;
        if v.is_finite() {
            v
        } else {
            0.0
        }
    }
}

/// The weathering products and the decay of a weathered stone.
#[derive(Clone, Debug)]
pub struct Weathering {
    /// Per product: its grid (if the folder has it) and its coefficients.
    products: Vec<(Option<Field>, Coefficients, [f64; 3])>,
    decay: Option<Field>,
    /// σs per metre of fully cracked stone.
    crack: f64,
}

impl Weathering {
    /// The modulation the `grids` of a weathered stone give `stone` seen
    /// with `phase`.
    pub fn new(grids: &[Grid], stone: &Stone, phase: &TwoLobe) -> Weathering {
        let reduce = 1.0 - phase.mean_cosine();
        let find = |name: &str| grids.iter().find(|g| g.name == name).and_then(Field::from);
        let iron = stone
            .minerals
            .iter()
            .find(|m| m.name == "iron_oxide")
            .map_or(IRON_STAIN_OPTICS, |m| (m.scattering, m.absorption));
        let products = PRODUCTS
            .iter()
            .zip([SALT_OPTICS, CARBON_OPTICS, iron])
            .map(|(name, (s, a))| {
                let k = Coefficients {
                    sigma_s: s.map(|x| 1000.0 * x / reduce),
                    sigma_a: a.map(|x| 1000.0 * x),
                };
                let color = [0, 1, 2].map(|c| diffuse_reflectance(s[c], a[c], stone.ior));
                (find(name), k, color)
            })
            .collect();
        Weathering {
            products,
            decay: find("decay"),
            crack: 1000.0 * CRACK_SCATTERING / reduce,
        }
    }

    /// Whether any grid modulates the stone.
    pub fn is_empty(&self) -> bool {
        self.decay.is_none() && self.products.iter().all(|p| p.0.is_none())
    }

    /// The fractions of the products at `p` (summing to at most 1).
    fn fractions(&self, p: DVec3) -> [f64; 3] {
        let mut f = [0.0; 3];
        for (x, (field, _, _)) in f.iter_mut().zip(&self.products) {
            *x = field.as_ref().map_or(0.0, |g| g.at(p).clamp(0.0, 1.0));
        }
        let total: f64 = f.iter().sum();
        if total > 1.0 {
            f = f.map(|x| x / total);
        }
        f
    }

    fn crack_at(&self, p: DVec3) -> f64 {
        self.decay
            .as_ref()
            .map_or(0.0, |d| self.crack * (d.at(p) / DECAY_FULL).clamp(0.0, 1.0))
    }

    /// The weathered coefficients at `p` of fresh stone `fresh`.
    pub fn apply(&self, p: DVec3, fresh: Coefficients) -> Coefficients {
        let f = self.fractions(p);
        let keep = 1.0 - f.iter().sum::<f64>();
        let crack = self.crack_at(p);
        let mut k = Coefficients::ZERO;
        for c in 0..3 {
            k.sigma_s[c] = keep * fresh.sigma_s[c] + crack;
            k.sigma_a[c] = keep * fresh.sigma_a[c];
            for (x, (_, prod, _)) in f.iter().zip(&self.products) {
                k.sigma_s[c] += x * prod.sigma_s[c];
                k.sigma_a[c] += x * prod.sigma_a[c];
            }
        }
        k
    }

    /// The weathered diffuse colour at `p` of fresh colour `fresh`: the
    /// products' colours mixed in by fraction (cracks left out).
    pub fn color(&self, p: DVec3, fresh: [f64; 3]) -> [f64; 3] {
        let f = self.fractions(p);
        let keep = 1.0 - f.iter().sum::<f64>();
        [0, 1, 2].map(|c| {
            keep * fresh[c]
                + f.iter()
                    .zip(&self.products)
                    .map(|(x, (_, _, col))| x * col[c])
                    .sum::<f64>()
        })
    }

    /// A bound on σt per channel given the fresh stone's bound `fresh`: a
    /// mixture never exceeds its largest part, and cracks add at most their
    /// value at the largest decay.
    pub fn majorant(&self, fresh: [f64; 3]) -> [f64; 3] {
        let crack = self
            .decay
            .as_ref()
            .map_or(0.0, |d| self.crack * (d.max / DECAY_FULL).clamp(0.0, 1.0));
        [0, 1, 2].map(|c| {
            let mut m = fresh[c];
            for (field, k, _) in &self.products {
                if field.as_ref().is_some_and(|g| g.max > 0.0) {
                    m = m.max(k.sigma_s[c] + k.sigma_a[c]);
                }
            }
            m + crack
        })
    }

    /// A bound on σt per channel over the box `[lo, hi]` (m), given the
    /// fresh stone's bound `fresh`. With each product's largest fraction
    /// `f̂ᵢ` there, `σt = (1 − Σ fᵢ) σt₀ + Σ fᵢ σtᵢ + σ_crack` is at most
    /// `σ̄₀ + Σ f̂ᵢ · max(σtᵢ − σ̄₀, 0)` and at most the largest part, plus
    /// the cracks at the box's largest decay.
    pub fn majorant_in(&self, lo: DVec3, hi: DVec3, fresh: [f64; 3]) -> [f64; 3] {
        let f: Vec<f64> = self
            .products
            .iter()
            .map(|(field, _, _)| {
                field
                    .as_ref()
                    .map_or(0.0, |g| g.max_in(lo, hi).clamp(0.0, 1.0))
            })
            .collect();
        let crack = self.decay.as_ref().map_or(0.0, |d| {
            self.crack * (d.max_in(lo, hi) / DECAY_FULL).clamp(0.0, 1.0)
        });
        [0, 1, 2].map(|c| {
            let (mut mix, mut largest) = (fresh[c], fresh[c]);
            for (x, (_, k, _)) in f.iter().zip(&self.products) {
                let t = k.sigma_s[c] + k.sigma_a[c];
                if *x > 0.0 {
                    mix += x * (t - fresh[c]).max(0.0);
                    largest = largest.max(t);
                }
            }
            mix.min(largest) + crack
        })
    }

    /// A lower bound on σt per channel given the fresh stone's bound.
    pub fn minorant(&self, fresh: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|c| {
            let mut m = fresh[c];
            for (field, k, _) in &self.products {
                if field.as_ref().is_some_and(|g| g.max > 0.0) {
                    m = m.min(k.sigma_s[c] + k.sigma_a[c]);
                }
            }
            m
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quarry::StoneSpec;
    use crate::volume::{GridClass, GridData};

    /// A fog grid `name` holding `value` in the voxels of index [0, 10)³,
    /// 1 cm voxels.
    fn grid(name: &str, value: f32) -> Grid {
        let mut g = Grid::new_float(
            name,
            GridClass::FogVolume,
            Transform::new(0.01, [0.0; 3]),
            0.0,
        );
        if let GridData::Float(t) = &mut g.data {
            for i in 0..10 {
                for j in 0..10 {
                    for k in 0..10 {
                        t.set([i, j, k], value);
                    }
                }
            }
        }
        g
    }

    fn marble() -> Stone {
        Stone::new(&StoneSpec::preset("marble").unwrap(), 1)
    }

    const FRESH: Coefficients = Coefficients {
        sigma_s: [4000.0, 5000.0, 6000.0],
        sigma_a: [5.0, 8.0, 12.0],
    };

    #[test]
    fn without_products_the_stone_is_fresh() {
        let w = Weathering::new(&[], &marble(), &TwoLobe::STONE);
        assert!(w.is_empty());
        assert_eq!(w.apply(DVec3::splat(0.05), FRESH), FRESH);
        // Zero-valued grids change nothing either.
        let grids = [grid("carbon", 0.0), grid("salt", 0.0), grid("decay", 0.0)];
        let w = Weathering::new(&grids, &marble(), &TwoLobe::STONE);
        assert_eq!(w.apply(DVec3::splat(0.05), FRESH), FRESH);
    }

    #[test]
    fn soot_blackens_salt_whitens_iron_yellows_cracks_scatter() {
        let stone = marble();
        let phase = TwoLobe::STONE;
        let inside = DVec3::splat(0.045);
        let outside = DVec3::splat(0.5);
        let fresh_color = [0.8, 0.8, 0.8];
        let carbon = Weathering::new(&[grid("carbon", 0.2)], &stone, &phase);
        let k = carbon.apply(inside, FRESH);
        for c in 0..3 {
            assert!(k.sigma_a[c] > 100.0 * FRESH.sigma_a[c], "{k:?}");
        }
        assert_eq!(carbon.apply(outside, FRESH), FRESH);
        let dark = carbon.color(inside, fresh_color);
        assert!(dark.iter().all(|c| *c < 0.7), "{dark:?}");
        let salt = Weathering::new(&[grid("salt", 0.5)], &stone, &phase);
        let k = salt.apply(inside, FRESH);
        assert!(k.sigma_s[0] > FRESH.sigma_s[0] && k.sigma_a[0] < FRESH.sigma_a[0]);
        let iron = Weathering::new(&[grid("iron_stain", 0.05)], &stone, &phase);
        let k = iron.apply(inside, FRESH);
        // Blue is absorbed most: the stain is yellow-brown.
        let gain = [0, 1, 2].map(|c| k.sigma_a[c] - 0.95 * FRESH.sigma_a[c]);
        assert!(
            gain[2] > gain[1] && gain[1] > gain[0] && gain[0] > 0.0,
            "{gain:?}"
        );
        let decay = Weathering::new(&[grid("decay", 50.0)], &stone, &phase);
        let k = decay.apply(inside, FRESH);
        let want = 0.5 * 1000.0 * CRACK_SCATTERING / (1.0 - phase.mean_cosine());
        assert!((k.sigma_s[1] - FRESH.sigma_s[1] - want).abs() < 1e-6 * want);
        assert_eq!(k.sigma_a, FRESH.sigma_a);
    }

    #[test]
    fn fractions_past_one_are_scaled_and_the_majorant_bounds_every_point() {
        let stone = marble();
        let phase = TwoLobe::STONE;
        let grids = [
            grid("salt", 9.0),
            grid("carbon", 0.8),
            grid("iron_stain", 0.3),
            grid("decay", 400.0),
        ];
        let w = Weathering::new(&grids, &stone, &phase);
        let fresh_major = [4000.0f64, 5000.0, 6000.0];
        let major = w.majorant(fresh_major.map(|m| m + 10.0));
        let minor = w.minorant([4005.0, 5008.0, 6012.0]);
        for i in 0..200 {
            let p = DVec3::new(i as f64 * 0.0007, 0.03, 0.1 - i as f64 * 0.0005);
            let f = w.fractions(p);
            assert!(f.iter().sum::<f64>() <= 1.0 + 1e-12);
            let k = w.apply(p, FRESH);
            for c in 0..3 {
                let t = k.sigma_s[c] + k.sigma_a[c];
                assert!(t <= major[c] * (1.0 + 1e-12), "{p}: {t} > {}", major[c]);
                let no_crack = t - w.crack_at(p);
                assert!(no_crack >= minor[c] * (1.0 - 1e-12));
            }
        }
    }

    #[test]
    fn a_boxs_bound_holds_at_every_point_in_it_and_is_tighter_than_the_global_one() {
        let stone = marble();
        let phase = TwoLobe::STONE;
        // Soot rising along x from 0 to 0.09, a little salt, some decay.
        let mut carbon = grid("carbon", 0.0);
        if let GridData::Float(t) = &mut carbon.data {
            for i in 0..10 {
                for j in 0..10 {
                    for k in 0..10 {
                        t.set([i, j, k], 0.01 * i as f32);
                    }
                }
            }
        }
        let grids = [carbon, grid("salt", 0.05), grid("decay", 30.0)];
        let w = Weathering::new(&grids, &stone, &phase);
        let fresh = [4005.0, 5008.0, 6012.0];
        let global = w.majorant(fresh);
        let mut rng = crate::render::rng::Rng::new(3, 1);
        let mut tighter = 0;
        for _ in 0..300 {
            let lo =
                DVec3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 0.14 - DVec3::splat(0.02);
            let hi = lo + DVec3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 0.03;
            let bound = w.majorant_in(lo, hi, fresh);
            for c in 0..3 {
                assert!(bound[c] <= global[c] * (1.0 + 1e-12));
            }
            tighter += usize::from(bound[0] < 0.5 * global[0]);
            for _ in 0..20 {
                let p = lo + (hi - lo) * DVec3::new(rng.uniform(), rng.uniform(), rng.uniform());
                let k = w.apply(p, FRESH);
                for (c, b) in bound.iter().enumerate() {
                    let t = k.sigma_s[c] + k.sigma_a[c];
                    assert!(t <= b * (1.0 + 1e-12), "{p} in {lo}..{hi}: {t} > {b}");
                }
            }
        }
        // Soot's σt is far above the fresh stone's, so most boxes bound much
        // lower than the one global majorant.
        assert!(tighter > 150, "{tighter} of 300");
        // Far from every grid: the fresh bound.
        let far = w.majorant_in(DVec3::splat(1.0), DVec3::splat(1.1), fresh);
        assert_eq!(far, fresh);
    }
}
