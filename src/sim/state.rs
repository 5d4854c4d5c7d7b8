//! The simulation's fields (Dorsey et al. 1999, Table 1), per voxel of the
//! slab lattice, and the fixed material and exposure per voxel.
//!
//! Species: the stone's minerals (in the stone file's order), then two from
//! the environment: [`SALT`] (airborne and rising-damp salts, from the
//! exposure map `salt`) and [`CARBON`] (soot, from the map `deposit`).
//! For each species a voxel holds three pools, in kg: `solid` (in the stone),
//! `dissolved` (in its pore water) and `crust` (recrystallized at the
//! surface). Water: `pressure` p in units of the reference capillary
//! pressure (0 dry, 1 = p_ref); the water volume of a moist voxel is
//! `storage × V × p` with `storage` the stone's mean porosity.

use super::lattice::Lattice;
use crate::quarry::Stone;
use glam::DVec3;
use rayon::prelude::*;

/// The species the environment brings, after the stone's minerals.
pub const EXTERNAL: [&str; 2] = ["salt", "carbon"];
/// Offset of the salt species from the number of minerals.
pub const SALT: usize = 0;
/// Offset of the carbon species from the number of minerals.
pub const CARBON: usize = 1;

/// Where a voxel is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Zone {
    /// No stone (density 0).
    Air,
    /// Stone not reached by water: p = 0 held (the moist/dry front's far side).
    Dry,
    /// Inside the front: p evolves.
    Moist,
    /// Stone touching air: p set by the season (Dirichlet).
    Surface,
}

/// Constants of a species.
#[derive(Clone, Debug, PartialEq)]
pub struct Species {
    pub name: String,
    /// kg/m³ of the solid.
    pub(crate) density: f64,
    /// Rate of dC/dt = k(m − C), 1/s (already converted and scaled).
    pub(crate) rate: f64,
    /// Saturation level m, kg per m³ of water.
    pub(crate) saturation: f64,
    /// Diffusivity in water, m²/s.
    pub(crate) diffusivity: f64,
    /// Whether it comes from outside (salt, carbon).
    pub(crate) external: bool,
}

/// Fixed per-voxel properties.
#[derive(Clone, Debug)]
pub struct Medium {
    pub species: Vec<Species>,
    pub porosity: Vec<f64>,
    /// m².
    pub(crate) permeability: Vec<f64>,
    /// Quarry phase index.
    pub(crate) phase: Vec<u16>,
    /// Exposure maps per voxel, carried down each slab column from the
    /// surface voxel so that erosion finds them where it uncovers stone.
    pub wetness: Vec<f64>,
    pub deposit: Vec<f64>,
    pub salt: Vec<f64>,
    /// The per-process masks ([`super::masks`]).
    pub masks: super::masks::Masks,
    /// Initial density.
    pub density0: Vec<f64>,
    /// Per link of the lattice (same order as `Lattice::link_to`): the
    /// harmonic mean porosity φ_ab of its two voxels
    /// ([`super::moisture::mean_porosity`]), computed once for
    /// [`super::transport::coupled_substep`]; whoever changes `porosity`
    /// calls [`Medium::refresh_link_phi`].
    pub(crate) link_phi: Vec<f64>,
    /// Storage coefficient: the stone's volume-mean porosity.
    pub(crate) storage: f64,
    /// Volume-mean permeability, m².
    pub(crate) mean_permeability: f64,
    /// Unit up vector.
    pub(crate) up: DVec3,
    /// Indices of the minerals sulfation turns into one another
    /// ([`super::sulfation`]), where the stone has them.
    pub(crate) calcite: Option<usize>,
    pub(crate) gypsum: Option<usize>,
    /// Index of the mineral that carries mobile iron
    /// ([`super::iron::IRON_MINERALS`]), where the stone has one.
    pub(crate) iron: Option<usize>,
    /// Indices of the minerals that weather to clay
    /// ([`super::clay::CLAY_FORMING`]).
    pub(crate) clay_forming: Vec<usize>,
    /// Per quarry phase: the volume share of its solid in those minerals.
    pub(crate) clay_share0: Vec<f64>,
}

/// The evolving fields.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    pub(crate) step: u64,
    pub(crate) density: Vec<f64>,
    pub pressure: Vec<f64>,
    /// 1 where the water front has reached (moist or surface), 0 dry.
    pub(crate) wet: Vec<u8>,
    /// Progress of the front into a dry voxel, in [0, 1).
    pub(crate) front: Vec<f64>,
    /// `[voxel × species]`, kg.
    pub solid: Vec<f64>,
    pub dissolved: Vec<f64>,
    pub crust: Vec<f64>,
    /// Exponential time average of p (time constant one year).
    pub mean_water: Vec<f64>,
    /// Decay index d: accumulated decay weight, years of full exposure.
    pub(crate) decay: Vec<f64>,
    /// Erosion events owed (the hazard integrated since the last event).
    pub(crate) owed: Vec<f64>,
    /// Per species: kg removed by erosion, kg brought in (external), kg
    /// washed off (external).
    pub(crate) removed: Vec<f64>,
    pub(crate) brought: Vec<f64>,
    pub(crate) washed: Vec<f64>,
    /// Stone volume removed, m³.
    pub eroded_volume: f64,
    pub(crate) water: WaterBalance,
}

/// Water volumes (m³) through the boundaries since the start.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WaterBalance {
    /// From surface voxels into the stone.
    pub(crate) inflow: f64,
    /// From the stone out through surface voxels (evaporation).
    pub(crate) evaporation: f64,
    /// Taken up by the dry stone at the front.
    pub(crate) front_uptake: f64,
    /// Left in voxels that dried out (evaporated in place).
    pub(crate) dried: f64,
}

/// What the simulation starts from.
pub struct Inputs<'a> {
    /// Density per voxel, `[slab][linear]` (from [`crate::slab::density`]).
    pub density: &'a [Vec<f32>],
    /// Exposure maps at the surface voxels, `[slab][linear]`; `None` = 0.
    pub wetness: Option<&'a [Vec<f32>]>,
    pub deposit: Option<&'a [Vec<f32>]>,
    pub salt: Option<&'a [Vec<f32>]>,
    /// Per-process masks ([`super::masks`]) in [`super::Process::ALL`]
    /// order, `[slab][linear]`, NaN where not sampled; `None`: 1 everywhere.
    pub masks: [Option<&'a [Vec<f32>]>; 6],
    pub stone: &'a Stone,
    pub up: DVec3,
}

fn flatten(maps: Option<&[Vec<f32>]>, lattice: &Lattice) -> Vec<f64> {
    match maps {
        Some(m) => m.iter().flatten().map(|&v| v as f64).collect(),
        None => vec![0.0; lattice.len()],
    }
}

/// Carries each column's outermost non-zero map value down to the voxels
/// below it (towards w = 0), so that stone that erosion uncovers has the
/// exposure of the surface above it. `map` is in grid order (not yet
/// [`Lattice::from_grid_order`]).
fn carry_down(map: &mut [f64], lattice: &Lattice) {
    // Layer k of a slab is the run [k t², (k + 1) t²) (`SlabGrids::linear`).
    let n = lattice.normal as usize;
    let layer = (lattice.tangential as usize).pow(2);
    map.par_chunks_mut(lattice.per_slab).for_each(|slab| {
        for c in 0..layer {
            let mut v = 0.0;
            for k in (0..n).rev() {
                let at = k * layer + c;
                if slab[at] > 0.0 {
                    v = slab[at];
                } else {
                    slab[at] = v;
                }
            }
        }
    });
}

/// φ_ab of every link.
fn link_porosities(lat: &Lattice, porosity: &[f64]) -> Vec<f64> {
    (0..lat.len())
        .into_par_iter()
        .flat_map_iter(|a| {
            lat.links(a).map(move |k| {
                super::moisture::mean_porosity(porosity[a], porosity[lat.link_to[k] as usize])
            })
        })
        .collect()
}

impl Medium {
    /// Samples the stone at every voxel centre and the maps at the surface.
    /// The minerals dissolve at their rate × `rate_scale` × `dissolution`,
    /// iron is released at its rate × `iron` (each the intensity times the
    /// process's gain).
    pub fn new(
        lat: &Lattice,
        inputs: &Inputs,
        rate_scale: f64,
        [dissolution, iron]: [f64; 2],
        pollution: f64,
    ) -> Medium {
        let stone = inputs.stone;
        let mut species: Vec<Species> = stone
            .minerals
            .iter()
            .map(|m| {
                let carbonate = matches!(m.name.as_str(), "calcite" | "dolomite");
                Species {
                    name: m.name.clone(),
                    density: m.density,
                    rate: m.solubility * rate_scale * dissolution,
                    saturation: m.saturation
                        * if carbonate {
                            1.0 + 4.0 * pollution
                        } else {
                            1.0
                        },
                    diffusivity: m.diffusivity,
                    external: false,
                }
            })
            .collect();
        super::iron::adjust(&mut species, iron);
        species.push(Species {
            name: EXTERNAL[SALT].into(),
            density: 2170.0,
            rate: 1.0,
            saturation: 300.0,
            diffusivity: 1.3e-9,
            external: true,
        });
        species.push(Species {
            name: EXTERNAL[CARBON].into(),
            density: 1800.0,
            rate: 0.0,
            saturation: 0.0,
            diffusivity: 0.0,
            external: true,
        });
        let samples: Vec<(f64, f64, u16)> = lat
            .center
            .par_iter()
            .map(|&p| {
                let s = stone.sample(p);
                (s.porosity, s.permeability, s.phase as u16)
            })
            .collect();
        // The maps come in grid order; carried down their columns there,
        // then stored in lattice order.
        let density0 = lat.from_grid_order(&flatten(Some(inputs.density), lat));
        let mut wetness = flatten(inputs.wetness, lat);
        let mut deposit = flatten(inputs.deposit, lat);
        let mut salt = flatten(inputs.salt, lat);
        for m in [&mut wetness, &mut deposit, &mut salt] {
            carry_down(m, lat);
            *m = lat.from_grid_order(m);
        }
        let (mut vol, mut phi, mut k) = (0.0, 0.0, 0.0);
        for (a, s) in samples.iter().enumerate() {
            let v = lat.volume[a] * density0[a];
            vol += v;
            phi += v * s.0;
            k += v * s.1;
        }
        let vol = vol.max(f64::MIN_POSITIVE);
        let porosity: Vec<f64> = samples.iter().map(|s| s.0).collect();
        let minerals = species.len() - EXTERNAL.len();
        let find = |name: &str| species[..minerals].iter().position(|s| s.name == name);
        let (calcite, gypsum) = (find("calcite"), find("gypsum"));
        let iron = species[..minerals]
            .iter()
            .position(|s| super::iron::IRON_MINERALS.contains(&s.name.as_str()));
        let clay_forming: Vec<usize> = (0..minerals)
            .filter(|&i| super::clay::forms_clay(&species[i].name))
            .collect();
        let clay_share0 = stone
            .phases
            .iter()
            .map(|ph| clay_forming.iter().map(|&i| ph.fractions[i]).sum())
            .collect();
        let link_phi = link_porosities(lat, &porosity);
        Medium {
            species,
            porosity,
            permeability: samples.iter().map(|s| s.1).collect(),
            phase: samples.iter().map(|s| s.2).collect(),
            wetness,
            deposit,
            salt,
            masks: super::masks::Masks::new(lat, inputs.masks),
            density0,
            link_phi,
            storage: (phi / vol).max(1e-4),
            mean_permeability: k / vol,
            up: inputs.up.normalize_or(DVec3::Y),
            calcite,
            gypsum,
            iron,
            clay_forming,
            clay_share0,
        }
    }

    /// Recomputes `Medium::link_phi` from `porosity` (after changing it).
    pub fn refresh_link_phi(&mut self, lat: &Lattice) {
        self.link_phi = link_porosities(lat, &self.porosity);
    }

    pub fn species_count(&self) -> usize {
        self.species.len()
    }

    /// Index of the first external species.
    pub fn minerals(&self) -> usize {
        self.species.len() - EXTERNAL.len()
    }

    /// The calcite volume (m³) that `gypsum` kg of gypsum crust took the
    /// place of ([`super::sulfation`]); 0 for a stone without calcite.
    pub(crate) fn replaced_by_gypsum(&self, gypsum: f64) -> f64 {
        self.calcite.map_or(0.0, |c| {
            gypsum * super::sulfation::CALCITE_PER_GYPSUM / self.species[c].density
        })
    }

    /// The share of voxel `a`'s grain volume turned to clay
    /// ([`super::clay::share`]), from its solid `pools` (`[species]`, kg)
    /// and its fresh grain volume `expected` (m³) at its density.
    pub(crate) fn clay_share(&self, pools: &[f64], expected: f64, a: usize) -> f64 {
        if self.clay_forming.is_empty() {
            return 0.0;
        }
        let present: f64 = self
            .clay_forming
            .iter()
            .map(|&i| pools[i] / self.species[i].density)
            .sum();
        super::clay::share(present, expected, self.clay_share0[self.phase[a] as usize])
    }

    /// The volume of a voxel's mineral grains, m³, from its pools of one
    /// kind (`[species]`, kg): Σ over the minerals of mass / density.
    pub(crate) fn grain_volume(&self, pools: &[f64]) -> f64 {
        (0..self.minerals())
            .map(|i| pools[i] / self.species[i].density)
            .sum()
    }
}

impl State {
    /// Fresh stone: every mineral solid, no water, nothing dissolved. The
    /// composition is that of the quarry phase [`Medium::new`] sampled at
    /// each voxel (the stone is not sampled again).
    pub fn new(lattice: &Lattice, medium: &Medium, stone: &Stone) -> State {
        let n = lattice.len();
        let ns = medium.species_count();
        let nm = medium.minerals();
        let mut solid = vec![0.0; n * ns];
        solid.par_chunks_mut(ns).enumerate().for_each(|(a, out)| {
            let ph = &stone.phases[medium.phase[a] as usize];
            let bulk = lattice.volume[a] * medium.density0[a] * (1.0 - ph.porosity);
            for (i, o) in out.iter_mut().enumerate().take(nm) {
                *o = bulk * ph.fractions[i] * medium.species[i].density;
            }
        });
        State {
            step: 0,
            density: medium.density0.clone(),
            pressure: vec![0.0; n],
            wet: vec![0; n],
            front: vec![0.0; n],
            solid,
            dissolved: vec![0.0; n * ns],
            crust: vec![0.0; n * ns],
            mean_water: vec![0.0; n],
            decay: vec![0.0; n],
            owed: vec![0.0; n],
            removed: vec![0.0; ns],
            brought: vec![0.0; ns],
            washed: vec![0.0; ns],
            eroded_volume: 0.0,
            water: WaterBalance::default(),
        }
    }

    /// The zone of every voxel from the density and the wet flags: stone with
    /// an air neighbour (an existing voxel of density 0, or beyond the outer
    /// shell) is surface.
    pub fn zones(&self, lattice: &Lattice) -> Vec<Zone> {
        (0..lattice.len())
            .into_par_iter()
            .map(|a| self.zone_of(lattice, a))
            .collect()
    }

    /// [`State::zones`] into `out`, from the exposure masks of every voxel
    /// (`exposed_masks` of the current density): the same zones, without
    /// reading the neighbours again.
    pub fn zones_from(&self, masks: &[u8], out: &mut Vec<Zone>) {
        out.resize(masks.len(), Zone::Air);
        out.par_iter_mut()
            .with_min_len(4096)
            .enumerate()
            .for_each(|(a, z)| {
                *z = if self.density[a].is_nan() || self.density[a] <= 0.0 {
                    Zone::Air
                } else if masks[a] != 0 {
                    Zone::Surface
                } else if self.wet[a] != 0 {
                    Zone::Moist
                } else {
                    Zone::Dry
                }
            });
    }

    fn zone_of(&self, lattice: &Lattice, a: usize) -> Zone {
        if self.density[a].is_nan() || self.density[a] <= 0.0 {
            return Zone::Air;
        }
        if exposed_faces(lattice, &self.density, a) > 0 {
            Zone::Surface
        } else if self.wet[a] != 0 {
            Zone::Moist
        } else {
            Zone::Dry
        }
    }

    /// Water volume of a voxel, m³, for pressure `p`.
    pub fn water_volume(lattice: &Lattice, medium: &Medium, a: usize, p: f64) -> f64 {
        medium.storage * lattice.volume[a] * p.max(0.0)
    }
}

/// Axis directions of voxel `a` that face air: an existing neighbour of
/// density 0, or beyond the outer shell (+w with no neighbour). Bit d set for
/// direction d (+u, −u, +v, −v, +w, −w).
pub fn exposed_mask(lattice: &Lattice, density: &[f64], a: usize) -> u8 {
    let mut m = 0u8;
    for (d, &b) in lattice.axis[a].iter().enumerate() {
        let air = if b == super::lattice::NONE {
            d == 4
        } else {
            density[b as usize].is_nan() || density[b as usize] <= 0.0
        };
        if air {
            m |= 1 << d;
        }
    }
    m
}

/// [`exposed_mask`] of every voxel, into `out`.
pub fn exposed_masks(lattice: &Lattice, density: &[f64], out: &mut Vec<u8>) {
    out.resize(lattice.len(), 0);
    out.par_iter_mut()
        .with_min_len(4096)
        .enumerate()
        .for_each(|(a, m)| *m = exposed_mask(lattice, density, a));
}

pub fn exposed_faces(lattice: &Lattice, density: &[f64], a: usize) -> u32 {
    exposed_mask(lattice, density, a).count_ones()
}
