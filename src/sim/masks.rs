//! Masks that scale one process per voxel, for art direction.
//!
//! Dorsey et al. 1999 (section 6) directed their results by painting the
//! input maps: the column's protected top "was achieved by modulating the
//! input wetness map". A mask does the same for one process's rate: the
//! process runs at its calibrated rate × intensity × gain
//! (`gains`) × the mask's value at the voxel, 0 (off) to
//! `gains::MAX_GAIN` (1000). A mesh carries a mask as a vertex attribute
//! `mask_<process>` (a PLY property, a USD primvar, a glTF attribute
//! `_MASK_<PROCESS>`), read with `weather --use-mesh-maps`, mapped to the
//! surface voxels as the exposure maps are, and carried down each slab
//! column so that stone that erosion uncovers keeps the mask of the surface
//! above it.
//!
//! | mask | what it scales at the voxel |
//! |---|---|
//! | `mask_erosion` | the granular erosion hazard (`erosion`) |
//! | `mask_dissolution` | the minerals' dissolution rates, iron apart (`dissolution`), and the rain film's dissolution (`runoff`) |
//! | `mask_iron` | the release rate of ferrous iron |
//! | `mask_salt` | the salt the exposure map brings (`crust`) |
//! | `mask_soot` | the soot that settles (`crust`) |
//! | `mask_sulfation` | the SO₂ that turns calcite into gypsum (`sulfation`) |
//!
//! A process whose mask the mesh does not carry runs at 1 everywhere, and
//! its results are the same to the bit as without masks.

use super::gains::PROCESSES;
use super::lattice::Lattice;
use rayon::prelude::*;

/// A process a mask (or a gain) scales, in the order `--gain` lists them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Process {
    Erosion,
    Dissolution,
    Iron,
    Salt,
    Soot,
    Sulfation,
}

impl Process {
    pub const ALL: [Process; 6] = [
        Process::Erosion,
        Process::Dissolution,
        Process::Iron,
        Process::Salt,
        Process::Soot,
        Process::Sulfation,
    ];

    /// The name `--gain` takes.
    pub fn name(self) -> &'static str {
        PROCESSES[self as usize]
    }

    /// The vertex attribute that carries its mask: `mask_<name>`.
    pub fn mask_name(self) -> &'static str {
        [
            "mask_erosion",
            "mask_dissolution",
            "mask_iron",
            "mask_salt",
            "mask_soot",
            "mask_sulfation",
        ][self as usize]
    }
}

/// The per-voxel masks a simulation was given, in lattice order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Masks {
    maps: [Option<Vec<f32>>; 6],
}

impl Masks {
    /// From maps in grid order, `[slab][linear]`, NaN where the map was not
    /// sampled (away from the surface): each column's outermost sampled
    /// value is carried down it, and a column with none takes 1.
    pub fn new(lat: &Lattice, maps: [Option<&[Vec<f32>]>; 6]) -> Masks {
        Masks {
            maps: maps.map(|m| {
                m.map(|m| {
                    let mut flat: Vec<f64> = m.iter().flatten().map(|&v| v as f64).collect();
                    carry_down_sampled(&mut flat, lat);
                    lat.from_grid_order(&flat)
                        .into_iter()
                        .map(|v| v as f32)
                        .collect()
                })
            }),
        }
    }

    /// The mask of process `p` at voxel `a` (1 where there is none).
    #[inline]
    pub fn at(&self, p: Process, a: usize) -> f64 {
        match &self.maps[p as usize] {
            Some(m) => m[a] as f64,
            None => 1.0,
        }
    }

    /// Whether process `p` has a mask.
    pub fn has(&self, p: Process) -> bool {
        self.maps[p as usize].is_some()
    }
}

/// Carries each column's outermost sampled (not NaN) value down to the
/// voxels below it, towards w = 0; voxels above a column's first sample,
/// and columns with none, take 1. `map` is in grid order.
fn carry_down_sampled(map: &mut [f64], lattice: &Lattice) {
    // Layer k of a slab is the run [k t², (k + 1) t²) (`SlabGrids::linear`).
    let n = lattice.normal as usize;
    let layer = (lattice.tangential as usize).pow(2);
    map.par_chunks_mut(lattice.per_slab).for_each(|slab| {
        for c in 0..layer {
            let mut v = f64::NAN;
            for k in (0..n).rev() {
                let at = k * layer + c;
                if slab[at].is_nan() {
                    slab[at] = v;
                } else {
                    v = slab[at];
                }
            }
            for k in 0..n {
                let at = k * layer + c;
                if slab[at].is_nan() {
                    slab[at] = 1.0;
                }
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::state::{CARBON, SALT};
    use crate::sim::testutil::Plate;
    use crate::sim::{Environment, Params, Simulation};
    use glam::DVec3;

    #[test]
    fn process_names_follow_the_gains() {
        for (p, name) in Process::ALL.iter().zip(PROCESSES) {
            assert_eq!(p.name(), name);
            assert_eq!(p.mask_name(), format!("mask_{name}"));
        }
    }

    #[test]
    fn a_column_takes_its_outermost_sample_and_an_unsampled_one_takes_one() {
        let lat = Lattice::new(&crate::sim::testutil::plate_grids(1, 0.2, 0.04, 2, 4));
        let (n, layer) = (lat.normal as usize, (lat.tangential as usize).pow(2));
        let mut map = vec![f64::NAN; lat.per_slab * lat.slabs];
        // Column 0: painted 0 at the second layer from the top.
        map[(n - 2) * layer] = 0.0;
        carry_down_sampled(&mut map, &lat);
        for k in 0..n {
            let expect = if k == n - 1 { 1.0 } else { 0.0 };
            assert_eq!(map[k * layer], expect, "layer {k}");
            if layer > 1 {
                assert_eq!(map[k * layer + 1], 1.0);
            }
        }
    }

    /// A marble plate, industrial, wetted and sooted, with `masks(plate)`,
    /// after two years at intensity 50 (with only granular erosion removing
    /// stone where `granular`).
    fn run_with(
        granular: bool,
        masks: impl Fn(&Plate) -> [Option<Vec<Vec<f32>>>; 6],
    ) -> Simulation {
        let mut plate = Plate::new(
            "marble",
            (2, 6, 12),
            0.0315,
            (|_| 0.8, |_| 0.5, |p: DVec3| p.y * 4.0),
        );
        plate.masks = masks(&plate);
        let mut params = Params::new(Environment::Industrial);
        params.intensity = 50.0;
        if granular {
            params.gains.dissolution = 0.0;
            params.gains.sulfation = 0.0;
        }
        let mut sim = plate.simulation(params, 1);
        sim.run(32);
        sim
    }

    fn run(masks: impl Fn(&Plate) -> [Option<Vec<Vec<f32>>>; 6]) -> Simulation {
        run_with(false, masks)
    }

    /// Sums of `f(sim, voxel)` over the voxels with x < 0.1 and the others.
    fn halves(sim: &Simulation, f: impl Fn(&Simulation, usize) -> f64) -> [f64; 2] {
        let mut h = [0.0; 2];
        for a in 0..sim.lattice.len() {
            h[usize::from(sim.lattice.center[a].x >= 0.1)] += f(sim, a);
        }
        h
    }

    #[test]
    fn a_mask_scales_its_process_where_painted_and_ones_change_nothing() {
        let plain = run(|_| Default::default());
        let ones = run(|p| std::array::from_fn(|_| Some(p.mask(|_| 1.0))));
        assert_eq!(plain.state, ones.state, "masks of 1 change nothing");
        let left = |v: f64| move |x: DVec3| if x.x < 0.1 { v } else { 1.0 };
        let gypsum = |sim: &Simulation, a: usize| {
            let ns = sim.medium.species_count();
            sim.state.crust[a * ns + sim.medium.gypsum.unwrap()]
        };
        let eroded = |sim: &Simulation, a: usize| sim.eroded()[a];
        let base_gypsum = halves(&plain, gypsum);
        let base_eroded = halves(&plain, eroded);
        eprintln!("plain: gypsum {base_gypsum:?} kg, eroded {base_eroded:?} m³");
        assert!(base_gypsum[0] > 0.0 && base_eroded[0] > 0.0);

        // Sulfation off on the left: no gypsum crust there, the right as it was.
        let no_so2 = run(|p| {
            let mut m: [Option<Vec<Vec<f32>>>; 6] = Default::default();
            m[Process::Sulfation as usize] = Some(p.mask(left(0.0)));
            m
        });
        let g = halves(&no_so2, gypsum);
        eprintln!("mask_sulfation 0 on the left: gypsum {g:?} kg");
        assert!(g[0] < 1e-9 * base_gypsum[0], "{g:?}");
        assert!((g[1] / base_gypsum[1] - 1.0).abs() < 0.02, "{g:?}");

        // Soot, salt and iron off on the left: their pools there go (salt and
        // iron up to what the water carries across from the right).
        let ns = plain.medium.species_count();
        let nm = plain.medium.minerals();
        let pools = [
            (Process::Soot, nm + CARBON, 0.0),
            (Process::Salt, nm + SALT, 0.05),
            (Process::Iron, plain.medium.iron.unwrap(), 0.05),
        ];
        for (q, i, left_over) in pools {
            let held = |sim: &Simulation, a: usize| {
                let st = &sim.state;
                if q == Process::Iron {
                    st.dissolved[a * ns + i]
                } else {
                    st.dissolved[a * ns + i] + st.crust[a * ns + i]
                }
            };
            let base = halves(&plain, held);
            let masked = halves(
                &run(|p| {
                    let mut m: [Option<Vec<Vec<f32>>>; 6] = Default::default();
                    m[q as usize] = Some(p.mask(left(0.0)));
                    m
                }),
                held,
            );
            eprintln!(
                "{}: {base:?} kg, masked off on the left {masked:?}",
                q.mask_name()
            );
            assert!(
                base[0] > 0.0 && masked[0] <= left_over * base[0],
                "{masked:?}"
            );
        }

        // Granular erosion tripled on the left (dissolution and sulfation
        // off everywhere): more stone gone there, the right as it was.
        let granular = halves(&run_with(true, |_| Default::default()), eroded);
        let tripled = run_with(true, |p| {
            let mut m: [Option<Vec<Vec<f32>>>; 6] = Default::default();
            m[Process::Erosion as usize] = Some(p.mask(left(3.0)));
            m
        });
        let e3 = halves(&tripled, eroded);
        eprintln!("granular erosion {granular:?}, with mask_erosion 3 on the left {e3:?} m³");
        // (Not 3×: the events lower the density of partly filled surface
        // voxels, and an event takes no more than a voxel holds.)
        assert!(granular[0] > 0.0 && e3[0] > 1.3 * granular[0], "{e3:?}");
        assert!((e3[1] / granular[1] - 1.0).abs() < 0.1, "{e3:?}");

        // Every process that removes stone off on the left: none gone there.
        let off = run(|p| {
            let mut m: [Option<Vec<Vec<f32>>>; 6] = Default::default();
            for q in [Process::Erosion, Process::Dissolution, Process::Sulfation] {
                m[q as usize] = Some(p.mask(left(0.0)));
            }
            m
        });
        let e0 = halves(&off, eroded);
        eprintln!("erosion, dissolution and sulfation masked off on the left: eroded {e0:?} m³");
        // (Up to the halos of the events on the right at the boundary.)
        assert!(e0[0] < 1e-3 * e0[1], "{e0:?}");
        assert!(e0[1] > 0.5 * base_eroded[1], "{e0:?}");
    }
}
