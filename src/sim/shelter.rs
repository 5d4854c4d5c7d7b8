//! Exposure after erosion: the rain a surface voxel receives follows the
//! shape erosion has made, so that pits shelter (Dorsey et al. 1999, section
//! 4.3: the exposure maps are "input and modified" as the stone weathers).
//!
//! The exposure maps ([`crate::exposure`]) are computed on the mesh, once.
//! As the stone recedes, each slab column is treated as a height field (a
//! slab's w axis follows the surface normal): the height of column c is
//! H_c = (k + ρ) h_w, k the outermost layer that holds stone, ρ its density
//! and h_w the layer thickness (m). The sky-view factor of the column is the
//! mean over eight azimuths d of 1 − sin θ_d, θ_d the horizon angle:
//!
//!   tan θ_d = max(0, max_{s ≤ S} (H_{c + s d} − H_c) / (s |d|_h)),
//!
//! |d|_h the lateral distance of one step along d (m), over the columns of
//! the same slab within the reach S = ⌈[`REACH`] / h⌉ steps, sampled at
//! every step near the column and at steps about 1.4 times apart beyond
//! (Zakšek et al. 2011's sky-view factor of a terrain). The wetness map of every voxel of
//! the column is scaled by Ψ_c / Ψ⁰_c, the sky-view factor of the current
//! heights over that of the original ones (clamped to wetness ≤ 1): a pit
//! that erosion deepens sees less sky and takes less rain; a ridge eroded
//! away opens its neighbours again. At the start the factor is 1 to the bit.
//!
//! The factor is recomputed at the start of every step from the density
//! alone, so it needs no state of its own: a resumed run computes what an
//! uninterrupted one had. Where this departs from the paper's full
//! recomputation of the maps: the horizon stops at the slab's edges (the
//! columns of a neighbouring slab are not searched), the deposit and salt
//! maps keep their values (a pit sees less sky but is less accessible, and
//! the two move deposits in opposite directions), and the surface voxels
//! of a pit's walls take the factor of their own column.

use super::lattice::Lattice;
use rayon::prelude::*;

/// How far a column looks for its horizon, m: pits and flutes of a few
/// centimetres shelter their floors.
pub const REACH: f64 = 0.05;

/// The steps along an azimuth at which the horizon is sampled: every one
/// near the column, then spaced by about half their distance.
const SAMPLES: [i32; 16] = [1, 2, 3, 4, 6, 8, 11, 15, 20, 27, 36, 48, 64, 86, 115, 154];

/// The eight azimuths, as (Δi, Δj) steps of the slab grid.
const AZIMUTHS: [(i32, i32); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];

/// The columns' heights and the rain factor they give.
#[derive(Clone, Debug, Default)]
pub struct Shelter {
    /// Per column (`slab × t² + i t + j`): 1 + the outermost layer that
    /// holds stone, 0 for a column with none.
    top: Vec<u16>,
    /// The sky-view factor of the original density, per column.
    open0: Vec<f32>,
    /// Ψ / Ψ⁰ per column, as of the last [`Shelter::refresh`].
    pub(crate) factor: Vec<f32>,
}

impl Shelter {
    /// The columns of `density` against those of `density0`, the original.
    pub fn new(lat: &Lattice, density0: &[f64], density: &[f64]) -> Shelter {
        let top0 = tops(lat, density0);
        let open0 = sky_views(lat, &top0, density0);
        let mut s = Shelter {
            top: tops(lat, density),
            open0,
            factor: Vec::new(),
        };
        s.refresh(lat, density);
        s
    }

    /// Lowers the tops of the columns whose outermost stone is among `gone`
    /// (voxels whose density fell to 0).
    pub fn lower(&mut self, lat: &Lattice, density: &[f64], gone: &[u32]) {
        let layer = (lat.tangential as usize).pow(2);
        for &a in gone {
            let g = lat.grid_index(a as usize);
            let (s, l) = (g / lat.per_slab, g % lat.per_slab);
            let (k, c) = (l / layer, l % layer);
            let col = s * layer + c;
            if self.top[col] as usize != k + 1 {
                continue;
            }
            let mut t = k;
            while t > 0 && !holds(density[lat.index(s, (t - 1) * layer + c)]) {
                t -= 1;
            }
            self.top[col] = t as u16;
        }
    }

    /// Recomputes the factor of every column from `density`.
    pub fn refresh(&mut self, lat: &Lattice, density: &[f64]) {
        let now = sky_views(lat, &self.top, density);
        self.factor = now
            .iter()
            .zip(&self.open0)
            .map(|(&n, &o)| if o > 0.0 { n / o } else { 1.0 })
            .collect();
    }

    /// The wetness map of voxel `a` scaled by its column's factor, at most 1.
    #[inline]
    pub fn wetness(&self, lat: &Lattice, map: f64, a: usize) -> f64 {
        let layer = (lat.tangential as usize).pow(2);
        let g = lat.grid_index(a);
        let col = g / lat.per_slab * layer + g % lat.per_slab % layer;
        (map * self.factor[col] as f64).min(1.0)
    }
}

#[inline]
fn holds(d: f64) -> bool {
    d > 0.0
}

/// 1 + the outermost layer holding stone, per column.
fn tops(lat: &Lattice, density: &[f64]) -> Vec<u16> {
    let layer = (lat.tangential as usize).pow(2);
    let n = lat.normal as usize;
    (0..lat.slabs * layer)
        .into_par_iter()
        .with_min_len(1024)
        .map(|col| {
            let (s, c) = (col / layer, col % layer);
            (0..n)
                .rev()
                .find(|&k| holds(density[lat.index(s, k * layer + c)]))
                .map_or(0, |k| (k + 1) as u16)
        })
        .collect()
}

/// The sky-view factor of every column from its top and density.
fn sky_views(lat: &Lattice, top: &[u16], density: &[f64]) -> Vec<f32> {
    let t = lat.tangential as i32;
    let layer = (t * t) as usize;
    // Height of every column, m (NaN: no stone), and the lateral edges of
    // its top voxel.
    let columns: Vec<(f64, f64, f64)> = (0..lat.slabs * layer)
        .into_par_iter()
        .with_min_len(1024)
        .map(|col| {
            let (s, c) = (col / layer, col % layer);
            let k = top[col] as usize;
            if k == 0 {
                return (f64::NAN, 0.0, 0.0);
            }
            let a = lat.index(s, (k - 1) * layer + c);
            let e = lat.edge[a];
            (
                ((k - 1) as f64 + density[a].clamp(0.0, 1.0)) * e[2],
                e[0],
                e[1],
            )
        })
        .collect();
    columns
        .par_chunks(layer)
        .flat_map_iter(|slab| {
            (0..layer as i32).map(move |c| {
                let (h, e0, e1) = slab[c as usize];
                if h.is_nan() {
                    return 1.0;
                }
                let (i, j) = (c / t, c % t);
                let reach = (REACH / e0.min(e1).max(1e-9)).ceil().clamp(1.0, t as f64) as i32;
                let mut open = 0.0;
                for (di, dj) in AZIMUTHS {
                    let step = ((di as f64 * e0).powi(2) + (dj as f64 * e1).powi(2)).sqrt();
                    let mut tan: f64 = 0.0;
                    for n in SAMPLES.iter().copied().take_while(|&n| n <= reach) {
                        let (i2, j2) = (i + n * di, j + n * dj);
                        if !(0..t).contains(&i2) || !(0..t).contains(&j2) {
                            break;
                        }
                        let h2 = slab[(i2 * t + j2) as usize].0;
                        if !h2.is_nan() {
                            tan = tan.max((h2 - h) / (n as f64 * step));
                        }
                    }
                    open += 1.0 - tan / (1.0 + tan * tan).sqrt();
                }
                (open / AZIMUTHS.len() as f64) as f32
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::testutil::Plate;
    use crate::sim::{Environment, Params};

    /// A plate of 10 × 10 columns of 2 cm, layers of 0.33 cm, its top inside
    /// layer 9 of 12.
    fn plate() -> Plate {
        Plate::new("marble", (1, 10, 12), 0.0315, (|_| 0.8, |_| 0.0, |_| 0.0))
    }

    /// `density` with the stone of columns i, j in 4..6 gone above layer 3:
    /// a pit about 2 cm deep and 4 cm wide. Returns the voxels gone.
    fn carve(lat: &Lattice, density: &mut [f64]) -> Vec<u32> {
        let t = lat.tangential as usize;
        let mut gone = Vec::new();
        for i in 4..6 {
            for j in 4..6 {
                for k in 3..lat.normal as usize {
                    let a = lat.index(0, (k * t + i) * t + j);
                    if density[a] > 0.0 {
                        density[a] = 0.0;
                        gone.push(a as u32);
                    }
                }
            }
        }
        gone.sort_unstable();
        gone
    }

    #[test]
    fn a_pit_shelters_its_floor_and_the_flat_stays_open() {
        let plate = plate();
        let sim = plate.simulation(Params::new(Environment::Rural), 1);
        let (lat, d0) = (&sim.lattice, &sim.medium.density0);
        let mut s = Shelter::new(lat, d0, d0);
        assert!(
            s.factor.iter().all(|&f| f == 1.0),
            "untouched: 1 to the bit"
        );
        let mut d = d0.clone();
        let gone = carve(lat, &mut d);
        s.lower(lat, &d, &gone);
        assert_eq!(s.top, tops(lat, &d), "lowered tops = tops computed again");
        s.refresh(lat, &d);
        let t = lat.tangential as usize;
        let col = |i: usize, j: usize| s.factor[i * t + j];
        eprintln!(
            "factor: pit floor {:.3}, rim {:.3}, far corner {:.3}",
            col(4, 4),
            col(3, 4),
            col(0, 9)
        );
        assert!(col(4, 4) < 0.75, "the pit's floor sees less sky");
        assert!(col(3, 4) <= 1.0 && col(0, 9) == 1.0);
        // The rain on the floor, through the step's wetness.
        let a = lat.index(0, (2 * t + 4) * t + 4);
        let w = s.wetness(lat, sim.medium.wetness[a].max(0.8), a);
        assert!(w < 0.75 * 0.8, "{w}");
    }
}
