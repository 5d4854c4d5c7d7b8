//! Small lattices for the unit tests: a flat plate of m × m slabs.

use super::*;
use crate::quarry::{Stone, StoneSpec};
use crate::slab::{grid::SlabGrids, Slab};
use glam::DVec3;

/// m × m slabs over [0, size]² × [0, depth] (z up), t × t × n voxels each.
pub(crate) fn plate_grids(m: usize, size: f64, depth: f64, t: u32, n: u32) -> SlabGrids {
    let mut slabs = Vec::new();
    let mut quads = Vec::new();
    let id = |a: usize, b: usize| (a * (m + 1) + b) as u32;
    let h = size / m as f64;
    for a in 0..m {
        for b in 0..m {
            let c = std::array::from_fn(|k| {
                DVec3::new(
                    (a + (k & 1)) as f64 * h,
                    (b + ((k >> 1) & 1)) as f64 * h,
                    depth * ((k >> 2) & 1) as f64,
                )
            });
            slabs.push(Slab::new(c));
            quads.push([id(a, b), id(a + 1, b), id(a + 1, b + 1), id(a, b + 1)]);
        }
    }
    SlabGrids::new(slabs, &quads, t, n)
}

/// A plate of stone whose top face is at z = `top`, with the maps given as
/// functions of (x, y) at the surface voxels.
pub(crate) struct Plate {
    pub(crate) grids: SlabGrids,
    pub(crate) density: Vec<Vec<f32>>,
    pub(crate) wetness: Vec<Vec<f32>>,
    pub(crate) deposit: Vec<Vec<f32>>,
    pub(crate) salt: Vec<Vec<f32>>,
    /// Per-process masks (none: 1 everywhere), [`Plate::mask`] makes them.
    pub(crate) masks: [Option<Vec<Vec<f32>>>; 6],
    pub(crate) stone: Stone,
}

impl Plate {
    /// A plate of `stone`, m × m slabs of t × t × n voxels, its top at
    /// z = `top`, and the maps `(wetness, deposit, salt)` as functions of the
    /// surface voxels' centres.
    pub(crate) fn new(
        stone: &str,
        (m, t, n): (usize, u32, u32),
        top: f64,
        (wet, dep, salt): (
            impl Fn(DVec3) -> f64,
            impl Fn(DVec3) -> f64,
            impl Fn(DVec3) -> f64,
        ),
    ) -> Plate {
        let grids = plate_grids(m, 0.2, 0.04, t, n);
        let density = crate::slab::density::density(&grids, |p| p.z - top);
        let map = |f: &dyn Fn(DVec3) -> f64| -> Vec<Vec<f32>> {
            (0..grids.slabs.len())
                .map(|s| {
                    let mut out = vec![0.0f32; grids.voxels_per_slab()];
                    for i in 0..t as i32 {
                        for j in 0..t as i32 {
                            for k in 0..n as i32 {
                                let l = grids.linear([i, j, k]);
                                let d = density[s][l];
                                if d > 0.0 && d < 1.0 {
                                    out[l] = f(grids.center(s as u32, [i, j, k])) as f32;
                                }
                            }
                        }
                    }
                    out
                })
                .collect()
        };
        let (wetness, deposit, salt) = (map(&wet), map(&dep), map(&salt));
        let stone = Stone::new(&StoneSpec::preset(stone).unwrap(), 3);
        Plate {
            grids,
            density,
            wetness,
            deposit,
            salt,
            masks: Default::default(),
            stone,
        }
    }

    /// A mask for [`Plate::masks`]: `f` of the surface voxels' centres, NaN
    /// elsewhere (not sampled).
    pub(crate) fn mask(&self, f: impl Fn(DVec3) -> f64) -> Vec<Vec<f32>> {
        let g = &self.grids;
        let (t, n) = (g.tangential as i32, g.normal as i32);
        (0..g.slabs.len())
            .map(|s| {
                let mut out = vec![f32::NAN; g.voxels_per_slab()];
                for i in 0..t {
                    for j in 0..t {
                        for k in 0..n {
                            let l = g.linear([i, j, k]);
                            let d = self.density[s][l];
                            if d > 0.0 && d < 1.0 {
                                out[l] = f(g.center(s as u32, [i, j, k])) as f32;
                            }
                        }
                    }
                }
                out
            })
            .collect()
    }

    pub(crate) fn simulation(&self, params: Params, seed: u64) -> Simulation {
        self.simulation_on(Lattice::new(&self.grids), params, seed)
    }

    /// [`Plate::simulation`] on a given lattice of the plate's grids.
    pub(crate) fn simulation_on(&self, lattice: Lattice, params: Params, seed: u64) -> Simulation {
        let inputs = Inputs {
            density: &self.density,
            wetness: Some(&self.wetness),
            deposit: Some(&self.deposit),
            salt: Some(&self.salt),
            masks: std::array::from_fn(|k| self.masks[k].as_deref()),
            stone: &self.stone,
            up: DVec3::Z,
        };
        Simulation::new(lattice, &inputs, params, seed).unwrap()
    }
}
