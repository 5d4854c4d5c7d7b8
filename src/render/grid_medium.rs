//! A heterogeneous medium on a dense voxel grid: σs and σa per metre and per
//! linear RGB channel, constant within each cell.
//!
//! Cell (i, j, k) covers `lo + h · [i, i+1) × [j, j+1) × [k, k+1)` and is
//! stored at `(k · ny + j) · nx + i` (x fastest), the layout and the
//! nearest-cell lookup of Mitsuba 3's `gridvolume` with `filter_type =
//! "nearest"` over the same box, so both renderers see the same medium.
//! Points outside the box are vacuum.

use super::medium::Coefficients;
use glam::DVec3;

/// A dense grid of coefficients.
#[derive(Clone, Debug)]
pub struct GridMedium {
    lo: DVec3,
    voxel: f64,
    dims: [usize; 3],
    cells: Vec<Coefficients>,
    majorant: [f64; 3],
    minorant: [f64; 3],
}

/// Why a grid medium cannot be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GridMediumError {
    #[error("the grid's voxel size {} m is not a positive finite length", crate::num::Num(*.0))]
    Voxel(f64),
    #[error("the grid has {cells} cells for dimensions {dims:?}")]
    Count { cells: usize, dims: [usize; 3] },
    #[error("cell {0} has a negative or non-finite coefficient")]
    Value(usize),
}

impl GridMedium {
    /// The grid with its low corner at `lo` (m), cubic cells of edge `voxel`
    /// (m), `dims` cells along x, y, z, and `cells` in x-fastest order.
    pub fn new(
        lo: DVec3,
        voxel: f64,
        dims: [usize; 3],
        cells: Vec<Coefficients>,
    ) -> Result<GridMedium, GridMediumError> {
        if !(voxel.is_finite() && voxel > 0.0 && lo.is_finite()) {
            return Err(GridMediumError::Voxel(voxel));
        }
        let count = dims
            .iter()
            .try_fold(1usize, |n, &d| n.checked_mul(d))
            .filter(|&n| n == cells.len() && n > 0);
        if count.is_none() {
            return Err(GridMediumError::Count {
                cells: cells.len(),
                dims,
            });
        }
        let mut majorant = [0.0f64; 3];
        let mut minorant = [f64::INFINITY; 3];
        for (n, c) in cells.iter().enumerate() {
            let ok = c
                .sigma_s
                .iter()
                .chain(&c.sigma_a)
                .all(|v| v.is_finite() && *v >= 0.0);
            if !ok {
                return Err(GridMediumError::Value(n));
            }
            for k in 0..3 {
                let t = c.sigma_s[k] + c.sigma_a[k];
                majorant[k] = majorant[k].max(t);
                minorant[k] = minorant[k].min(t);
            }
        }
        Ok(GridMedium {
            lo,
            voxel,
            dims,
            cells,
            majorant,
            minorant,
        })
    }

    /// The box the grid covers (low and high corners, m).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let n = DVec3::new(
            self.dims[0] as f64,
            self.dims[1] as f64,
            self.dims[2] as f64,
        );
        (self.lo, self.lo + n * self.voxel)
    }

    /// The coefficients of the cell holding `p`; zero outside the box.
    pub fn at(&self, p: DVec3) -> Coefficients {
        let q = (p - self.lo) / self.voxel;
        let mut ijk = [0usize; 3];
        for (d, x) in q.to_array().into_iter().enumerate() {
            let f = x.floor();
            if !(f >= 0.0 && f < self.dims[d] as f64) {
                return Coefficients::ZERO;
            }
            ijk[d] = f as usize;
        }
        self.cells[(ijk[2] * self.dims[1] + ijk[1]) * self.dims[0] + ijk[0]]
    }

    /// The largest σt per channel.
    pub fn majorant(&self) -> [f64; 3] {
        self.majorant
    }

    /// The largest σt per channel over the cells that meet the box
    /// `[lo, hi]` (0 where it meets none).
    pub fn majorant_in(&self, lo: DVec3, hi: DVec3) -> [f64; 3] {
        let mut range = [(0usize, 0usize); 3];
        for d in 0..3 {
            let a = ((lo[d] - self.lo[d]) / self.voxel).floor().max(0.0);
            let b = ((hi[d] - self.lo[d]) / self.voxel).floor();
            let b = b.min(self.dims[d] as f64 - 1.0);
            if !(a <= b) {
                return [0.0; 3];
            }
            range[d] = (a as usize, b as usize);
        }
        let mut m = [0.0f64; 3];
        for k in range[2].0..=range[2].1 {
            for j in range[1].0..=range[1].1 {
                for i in range[0].0..=range[0].1 {
                    let c = &self.cells[(k * self.dims[1] + j) * self.dims[0] + i];
                    for (ch, x) in m.iter_mut().enumerate() {
                        *x = x.max(c.sigma_s[ch] + c.sigma_a[ch]);
                    }
                }
            }
        }
        m
    }

    /// The smallest σt per channel.
    pub fn minorant(&self) -> [f64; 3] {
        self.minorant
    }

    /// The coefficients averaged over the cells.
    pub fn mean(&self) -> Coefficients {
        let n = self.cells.len() as f64;
        let mut m = Coefficients::ZERO;
        for c in &self.cells {
            for k in 0..3 {
                m.sigma_s[k] += c.sigma_s[k] / n;
                m.sigma_a[k] += c.sigma_a[k] / n;
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(s: f64) -> Coefficients {
        Coefficients {
            sigma_s: [s; 3],
            sigma_a: [0.5 * s; 3],
        }
    }

    #[test]
    fn cells_are_found_x_fastest_and_vacuum_lies_outside() {
        let dims = [4, 3, 2];
        let cells = (0..24).map(|n| cell(n as f64)).collect();
        let g = GridMedium::new(DVec3::new(-1.0, 0.0, 2.0), 0.5, dims, cells).unwrap();
        let (lo, hi) = g.bounds();
        assert_eq!(
            (lo, hi),
            (DVec3::new(-1.0, 0.0, 2.0), DVec3::new(1.0, 1.5, 3.0))
        );
        // Cell (3, 1, 1) holds n = (1·3 + 1)·4 + 3 = 19.
        let p = lo + DVec3::new(3.2, 1.9, 1.01) * 0.5;
        assert_eq!(g.at(p), cell(19.0));
        assert_eq!(g.at(lo + DVec3::splat(0.01)), cell(0.0));
        assert_eq!(g.at(hi + DVec3::new(0.01, -0.1, -0.1)), Coefficients::ZERO);
        assert_eq!(g.at(lo - DVec3::new(0.0, 0.01, 0.0)), Coefficients::ZERO);
        assert_eq!(g.majorant(), [34.5; 3]);
        assert_eq!(g.minorant(), [0.0; 3]);
        // The box over cells (0..=1, 0..=0, 0..=0) holds n = 0, 1: σt 1.5.
        let m = g.majorant_in(lo + DVec3::splat(0.1), lo + DVec3::new(0.6, 0.2, 0.2));
        assert_eq!(m, [1.5; 3]);
        assert_eq!(g.majorant_in(lo, hi), g.majorant());
        assert_eq!(
            g.majorant_in(hi + DVec3::ONE, hi + DVec3::splat(2.0)),
            [0.0; 3]
        );
        assert!((g.mean().sigma_s[0] - 11.5).abs() < 1e-12);
    }

    #[test]
    fn bad_grids_are_refused() {
        let one = vec![cell(1.0)];
        assert!(GridMedium::new(DVec3::ZERO, 0.0, [1, 1, 1], one.clone()).is_err());
        assert!(GridMedium::new(DVec3::ZERO, 1.0, [1, 2, 1], one.clone()).is_err());
        assert!(GridMedium::new(DVec3::ZERO, 1.0, [usize::MAX, 2, 1], one).is_err());
        assert!(GridMedium::new(DVec3::ZERO, 1.0, [1, 1, 1], vec![cell(-1.0)]).is_err());
        assert!(GridMedium::new(DVec3::ZERO, 1.0, [1, 1, 1], vec![cell(f64::NAN)]).is_err());
    }
}
