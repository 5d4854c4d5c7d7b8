//! **Granite** (Worley 1996, "A cellular texture basis function"; power diagrams
//! after Aurenhammer 1987): grid cells of `grain` m, each with a jittered feature
//! point c and a weight `w = size_spread · H⁴` (a few heavy points); the grain
//! of p is the cell that minimizes `|q - c|² - w` over
//! `q = p / grain + warp · N₃(p / 2 grain)`, so
//! heavy points grow large grains and light ones small, interlocking grains.
//! u = H(cell).

use super::noise::{hash_cell, unit, Noise, POINT_X, POINT_Y, POINT_Z, VALUE, WEIGHT};
use glam::DVec3;

/// The compiled granite pattern: grains of `1 / inv_grain` m.
#[derive(Clone, Debug)]
pub(super) struct Granite {
    pub(super) inv_grain: f64,
    pub(super) warp: f64,
    pub(super) spread: f64,
}

impl Granite {
    /// The phase selector u at `p`: the hash of its grain.
    pub(super) fn u(&self, n: &Noise, p: DVec3) -> f64 {
        let mut q = p * self.inv_grain;
        if self.warp > 0.0 {
            let w = q * 0.5;
            q += self.warp * n.noise3(w);
        }
        unit(hash_cell(
            n.seed,
            nearest_cell(n.seed, q, self.spread),
            VALUE,
        ))
    }
}

/// The cell whose feature point is nearest to q (grid units) in the power
/// distance `|q - c|² - w`, w in [0, spread]. Every point outside the cells
/// within r of q's cell is at least `r + margin` away, so the (2r + 1)³ cells
/// settle it when the best power found is below `(r + margin)² - spread`;
/// r = 3 always does for spread ≤ 4 (the own cell's point is within √3, so
/// the best power is below 3, and `3² - 4 > 3`). Ties go to q's own cell,
/// then to the first cell in x, y, z order, so the answer is deterministic.
pub(super) fn nearest_cell(seed: u64, q: DVec3, spread: f64) -> [i64; 3] {
    let base = q.floor();
    let f = q - base;
    let margin = f.min(DVec3::ONE - f).min_element();
    for r in 1..3 {
        let (d2, cell) = nearest_in(seed, q, r, spread);
        let reach = r as f64 + margin;
        if d2 <= reach * reach - spread {
            return cell;
        }
    }
    nearest_in(seed, q, 3, spread).1
}

/// The power of cell c's feature point at q.
fn power(seed: u64, q: DVec3, c: [i64; 3], spread: f64) -> f64 {
    let f = DVec3::new(
        c[0] as f64 + unit(hash_cell(seed, c, POINT_X)),
        c[1] as f64 + unit(hash_cell(seed, c, POINT_Y)),
        c[2] as f64 + unit(hash_cell(seed, c, POINT_Z)),
    );
    let mut d2 = f.distance_squared(q);
    if spread > 0.0 {
        d2 -= spread * unit(hash_cell(seed, c, WEIGHT)).powi(4);
    }
    d2
}

/// The least power over the cells within r of q's cell: q's own cell first,
/// then the others in x, y, z order (ties keep the earlier), skipping a cell
/// when even a point at its nearest corner with the largest weight could not
/// beat the best so far.
pub(super) fn nearest_in(seed: u64, q: DVec3, r: i64, spread: f64) -> (f64, [i64; 3]) {
    let base = q.floor();
    let f = q - base;
    let (bx, by, bz) = (base.x as i64, base.y as i64, base.z as i64);
    let own = [bx, by, bz];
    let mut best = (power(seed, q, own, spread), own);
    // Distance from q to the slab of cells at offset d along one axis.
    let gap = |d: i64, f: f64| match d {
        0 => 0.0,
        d if d > 0 => (d - 1) as f64 + (1.0 - f),
        d => (-d - 1) as f64 + f,
    };
    for dz in -r..=r {
        let gz = gap(dz, f.z);
        for dy in -r..=r {
            let gy = gap(dy, f.y);
            for dx in -r..=r {
                if dx == 0 && dy == 0 && dz == 0 {
                    continue;
                }
                let gx = gap(dx, f.x);
                if gx * gx + gy * gy + gz * gz - spread >= best.0 {
                    continue;
                }
                let c = [
                    bx.wrapping_add(dx),
                    by.wrapping_add(dy),
                    bz.wrapping_add(dz),
                ];
                let d2 = power(seed, q, c, spread);
                if d2 < best.0 {
                    best = (d2, c);
                }
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hash::mix64;

    /// The pruned search finds the same feature point as searching the 729
    /// cells around the point, with and without weights.
    #[test]
    fn cellular_search_is_exact() {
        for spread in [0.0, 0.5, 0.9, 2.5, 4.0] {
            for i in 0..5000 {
                let q = DVec3::new(
                    unit(mix64(i * 3)) * 10.0 - 5.0,
                    unit(mix64(i * 3 + 1)) * 10.0 - 5.0,
                    unit(mix64(i * 3 + 2)) * 10.0 - 5.0,
                );
                assert_eq!(
                    nearest_cell(7, q, spread),
                    nearest_in(7, q, 4, spread).1,
                    "at {q}, spread {spread}"
                );
            }
        }
    }
}
