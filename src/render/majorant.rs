//! The majorant grid: a coarse uniform grid over the stone's bounding box
//! holding, per cell and per channel, a bound `σ̄` on `σt = σs + σa`
//! everywhere in the cell, for delta and ratio tracking.
//!
//! One global majorant makes tracking pay for the densest point of the
//! medium everywhere: a weathered stone whose soot absorbs 10 times more than
//! its fresh matrix makes 10 null collisions per real one in fresh stone.
//! With a bound per cell, a ray walks the cells it crosses (the 3D DDA of
//! Amanatides and Woo 1987) and samples tentative collisions at each cell's
//! own rate; since exponential flights are memoryless, restarting at a cell's
//! edge keeps delta tracking unbiased (pbrt-v4's `DDAMajorantIterator`; Novák
//! et al. 2018, "Monte Carlo methods for volumetric light transport").
//!
//! Points outside the grid's box (a ray that starts a hair outside the
//! surface) get the medium's global majorant, so the bound holds everywhere.

use glam::DVec3;

/// Cells along the box's longest axis by default.
pub const DEFAULT_CELLS: usize = 32;

/// Per-cell bounds on σt (per metre).
#[derive(Clone, Debug)]
pub struct MajorantGrid {
    lo: DVec3,
    hi: DVec3,
    cell: DVec3,
    dims: [usize; 3],
    /// x fastest.
    sigma: Vec<[f64; 3]>,
    /// The bound beyond the box.
    global: [f64; 3],
}

/// One stretch `[t0, t1)` of a ray with its bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub t0: f64,
    pub t1: f64,
    pub sigma: [f64; 3],
}

impl MajorantGrid {
    /// A grid over `[lo, hi]` with `cells` cells along its longest axis
    /// (fewer along the others, at least one), each bounded by
    /// `bound(cell_lo, cell_hi)`; `global` bounds the medium everywhere.
    pub fn new(
        lo: DVec3,
        hi: DVec3,
        cells: usize,
        global: [f64; 3],
        bound: impl Fn(DVec3, DVec3) -> [f64; 3] + Sync,
    ) -> MajorantGrid {
        use rayon::prelude::*;
        let size = (hi - lo).max(DVec3::splat(1e-12));
        let longest = size.max_element();
        let cells = cells.clamp(1, 256);
        let dims = size
            .to_array()
            .map(|s| ((s / longest * cells as f64).ceil() as usize).clamp(1, cells));
        let cell = size / DVec3::new(dims[0] as f64, dims[1] as f64, dims[2] as f64);
        let count = dims[0] * dims[1] * dims[2];
        let sigma = (0..count)
            .into_par_iter()
            .map(|n| {
                let i = n % dims[0];
                let j = (n / dims[0]) % dims[1];
                let k = n / (dims[0] * dims[1]);
                let c_lo = lo + cell * DVec3::new(i as f64, j as f64, k as f64);
                let b = bound(c_lo, c_lo + cell);
                // A cell's bound never exceeds the global one.
                [0, 1, 2].map(|c| b[c].min(global[c]).max(0.0))
            })
            .collect();
        MajorantGrid {
            lo,
            hi: lo + size,
            cell,
            dims,
            sigma,
            global,
        }
    }

    /// One cell holding the global bound: plain delta tracking.
    pub fn uniform(lo: DVec3, hi: DVec3, global: [f64; 3]) -> MajorantGrid {
        MajorantGrid::new(lo, hi, 1, global, |_, _| global)
    }

    /// Whether every cell holds the global bound.
    pub fn is_uniform(&self) -> bool {
        self.sigma.iter().all(|s| *s == self.global)
    }

    /// The cells along x, y, z.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The bound of the cell holding `p`, or the global one outside.
    pub fn at(&self, p: DVec3) -> [f64; 3] {
        let q = (p - self.lo) / self.cell;
        let mut n = 0;
        for (d, x) in q.to_array().into_iter().enumerate().rev() {
            let f = x.floor();
            if !(f >= 0.0 && f < self.dims[d] as f64) {
                return self.global;
            }
            n = n * self.dims[d] + f as usize;
        }
        self.sigma[n]
    }

    /// The stretches of `o + t d` for t in `[0, t_max)`, in order, each with
    /// the bound that holds along it.
    pub fn segments(&self, o: DVec3, d: DVec3, t_max: f64) -> Segments<'_> {
        // The ray's span inside the box (slab test).
        let (mut t_in, mut t_out) = (0.0f64, t_max);
        for a in 0..3 {
            let inv = 1.0 / d[a];
            let (mut t0, mut t1) = ((self.lo[a] - o[a]) * inv, (self.hi[a] - o[a]) * inv);
            if t0 > t1 {
                std::mem::swap(&mut t0, &mut t1);
            }
            // NaN (a ray along a face) leaves the span as it is.
            t_in = if t0 > t_in { t0 } else { t_in };
            t_out = if t1 < t_out { t1 } else { t_out };
        }
        let mut s = Segments {
            grid: self,
            t_max,
            t: 0.0,
            t_out,
            ijk: [0; 3],
            step: [0; 3],
            t_next: [f64::INFINITY; 3],
            delta: [f64::INFINITY; 3],
            stage: Stage::After,
        };
        if !(t_in < t_out) {
            return s;
        }
        // The cell where the ray enters, found at a point just inside.
        let p = o + d * (t_in + 1e-9 * (t_out - t_in));
        for a in 0..3 {
            let x = ((p[a] - self.lo[a]) / self.cell[a]).floor();
            let i = x.clamp(0.0, (self.dims[a] - 1) as f64) as i64;
            s.ijk[a] = i;
            if d[a] > 0.0 {
                s.step[a] = 1;
                s.delta[a] = self.cell[a] / d[a];
                s.t_next[a] = (self.lo[a] + (i + 1) as f64 * self.cell[a] - o[a]) / d[a];
            } else if d[a] < 0.0 {
                s.step[a] = -1;
                s.delta[a] = -self.cell[a] / d[a];
                s.t_next[a] = (self.lo[a] + i as f64 * self.cell[a] - o[a]) / d[a];
            }
        }
        s.stage = if t_in > 0.0 {
            Stage::Before(t_in)
        } else {
            Stage::Cells
        };
        s
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Stage {
    /// A stretch before the box, which is entered at this t.
    Before(f64),
    /// Walking the cells.
    Cells,
    /// The rest of the ray, beyond the box.
    After,
    Done,
}

/// The iterator of [`MajorantGrid::segments`].
#[derive(Clone, Debug)]
pub struct Segments<'a> {
    grid: &'a MajorantGrid,
    t_max: f64,
    /// Where the next segment starts.
    t: f64,
    /// Where the ray leaves the box.
    t_out: f64,
    ijk: [i64; 3],
    step: [i64; 3],
    t_next: [f64; 3],
    delta: [f64; 3],
    stage: Stage,
}

impl Iterator for Segments<'_> {
    type Item = Segment;

    fn next(&mut self) -> Option<Segment> {
        loop {
            match self.stage {
                Stage::Done => return None,
                Stage::Before(t_in) => {
                    self.stage = Stage::Cells;
                    self.t = t_in;
                    return Some(Segment {
                        t0: 0.0,
                        t1: t_in,
                        sigma: self.grid.global,
                    });
                }
                Stage::After => {
                    self.stage = Stage::Done;
                    if self.t < self.t_max {
                        return Some(Segment {
                            t0: self.t,
                            t1: self.t_max,
                            sigma: self.grid.global,
                        });
                    }
                    return None;
                }
                Stage::Cells => {
                    if !(self.t < self.t_out) {
                        self.stage = Stage::After;
                        continue;
                    }
                    let a = (0..3)
                        .min_by(|&x, &y| self.t_next[x].total_cmp(&self.t_next[y]))
                        .unwrap_or(0);
                    let end = self.t_next[a].min(self.t_out);
                    let dims = self.grid.dims;
                    let n = (self.ijk[2] as usize * dims[1] + self.ijk[1] as usize) * dims[0]
                        + self.ijk[0] as usize;
                    let seg = Segment {
                        t0: self.t,
                        t1: end,
                        sigma: self.grid.sigma[n],
                    };
                    self.t = self.t.max(end);
                    self.ijk[a] += self.step[a];
                    self.t_next[a] += self.delta[a];
                    if self.step[a] == 0 || self.ijk[a] < 0 || self.ijk[a] >= dims[a] as i64 {
                        self.stage = Stage::After;
                    }
                    if seg.t1 > seg.t0 {
                        return Some(seg);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> MajorantGrid {
        // 4 x 2 x 1 cells over [0, 4] x [0, 2] x [0, 1]; the bound is the
        // cell's x index plus 1.
        MajorantGrid::new(
            DVec3::ZERO,
            DVec3::new(4.0, 2.0, 1.0),
            4,
            [9.0; 3],
            |lo, _| [lo.x + 1.0; 3],
        )
    }

    #[test]
    fn segments_tile_the_ray_in_order_with_each_cells_bound() {
        let g = grid();
        assert_eq!(g.dims(), [4, 2, 1]);
        let o = DVec3::new(-1.0, 0.5, 0.5);
        let segs: Vec<Segment> = g.segments(o, DVec3::X, 10.0).collect();
        let want = [
            (0.0, 1.0, 9.0),
            (1.0, 2.0, 1.0),
            (2.0, 3.0, 2.0),
            (3.0, 4.0, 3.0),
            (4.0, 5.0, 4.0),
            (5.0, 10.0, 9.0),
        ];
        assert_eq!(segs.len(), want.len(), "{segs:?}");
        for (s, w) in segs.iter().zip(want) {
            assert!(
                (s.t0 - w.0).abs() < 1e-12 && (s.t1 - w.1).abs() < 1e-12,
                "{s:?} vs {w:?}"
            );
            assert_eq!(s.sigma[0], w.2);
        }
    }

    #[test]
    fn a_random_ray_gets_the_bound_of_every_point_it_passes() {
        let g = grid();
        let mut rng = crate::render::rng::Rng::new(7, 0);
        for _ in 0..2000 {
            let o = DVec3::new(
                rng.uniform() * 6.0 - 1.0,
                rng.uniform() * 4.0 - 1.0,
                rng.uniform() * 3.0 - 1.0,
            );
            let [u, v] = rng.next2();
            let z = 1.0 - 2.0 * u;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = std::f64::consts::TAU * v;
            let d = DVec3::new(r * phi.cos(), r * phi.sin(), z);
            let t_max = rng.uniform() * 8.0;
            let mut t = 0.0;
            for s in g.segments(o, d, t_max) {
                assert!((s.t0 - t).abs() < 1e-9, "gap at {t}: {s:?}");
                assert!(s.t1 >= s.t0);
                if s.t1 - s.t0 < 1e-6 {
                    t = s.t1;
                    continue;
                }
                for f in [0.01, 0.5, 0.99] {
                    let p = o + d * (s.t0 + f * (s.t1 - s.t0));
                    assert_eq!(s.sigma, g.at(p), "at {p:?} in {s:?}");
                }
                t = s.t1;
            }
            assert!((t - t_max).abs() < 1e-9, "ends at {t}, not {t_max}");
        }
    }

    #[test]
    fn rays_that_miss_the_box_get_the_global_bound() {
        let g = grid();
        let segs: Vec<Segment> = g
            .segments(DVec3::new(0.5, 5.0, 0.5), DVec3::X, 3.0)
            .collect();
        assert_eq!(
            segs,
            vec![Segment {
                t0: 0.0,
                t1: 3.0,
                sigma: [9.0; 3]
            }]
        );
    }
}
