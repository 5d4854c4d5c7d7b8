//! Recrystallization at the surface and the environment's deposits (Dorsey
//! et al. 1999, section 4.3.3: "minerals and salts form a crust on the
//! surface"; section 2: efflorescence, case hardening, black scabs).
//!
//! * Evaporation: in a surface voxel, dissolved mass above what its water
//!   can hold at saturation, M − m W (all of it once the surface has dried,
//!   W = 0), moves to the voxel's crust pool. Mass is conserved: the paper's
//!   "Green's theorem preserves conservation of mass". A clay crust is case
//!   hardening, a salt crust efflorescence.
//! * Salts: the exposure map `salt` (rising damp, unwashed airborne salts)
//!   brings [`SALT_FLUX`] × salt × intensity kg per m² of exposed surface and
//!   year into the surface voxel's water (into its crust when dry); it then
//!   moves like any dissolved species and crusts where water evaporates:
//!   efflorescence where the map deposits salts.
//! * Carbon: soot settles at [`SOOT_FLUX`] × (f + (1 − f) deposit) ×
//!   pollution × intensity kg m⁻² yr⁻¹ into the crust: its coarse part as
//!   the deposit map directs, its fine part, the share f = [`FINE_SOOT`]
//!   of particles under a micrometre, on every surface open to the air
//!   like a gas (under cornices too). Rain washes the crust's carbon off at
//!   the rate [`WASH_RATE`] × intensity × wetness × season per year. Sheltered (low
//!   wetness) places keep their carbon: black scabs.
//!
//! Each is also scaled by its process's mask at the voxel (`mask_salt`,
//! `mask_soot`; [`super::masks`]).
//!
//! Brought and washed masses are counted, so the external species balance
//! too.

use super::context::StepContext;
use super::environment::YEAR;
use super::lattice::Lattice;
use super::masks::Process;
use super::shelter::Shelter;
use super::state::{State, Zone, CARBON, SALT};
use rayon::prelude::*;

/// Salt brought at salt = 1, kg m⁻² yr⁻¹.
pub const SALT_FLUX: f64 = 0.01;
/// Soot settling at deposit = 1 and pollution = 1, kg m⁻² yr⁻¹.
pub const SOOT_FLUX: f64 = 0.005;
/// Share of soot fine enough to reach every surface open to the air by
/// diffusion, not only those the deposit map reaches.
pub const FINE_SOOT: f64 = 0.3;
/// Carbon washed off at wetness 1 in a wet season, fraction per year.
pub const WASH_RATE: f64 = 2.0;

/// Exposed area of a surface voxel, m²: the areas of its faces towards air,
/// those of the exposure mask `m` ([`super::state::exposed_mask`]).
#[inline]
pub fn area_of_mask(lat: &Lattice, m: u8, a: usize) -> f64 {
    let e = lat.edge[a];
    let face = [e[1] * e[2], e[0] * e[2], e[0] * e[1]];
    (0..6)
        .filter(|d| m & (1 << d) != 0)
        .map(|d| face[d / 2])
        .sum()
}

/// Moves supersaturated dissolved mass to the crust in the surface voxels
/// of `visit`.
pub fn evaporate(cx: StepContext, state: &mut State) {
    let (lat, med, zones, visit) = cx.parts();
    let p = &state.pressure;
    let ns = med.species_count();
    let per = lat.per_slab;
    state
        .dissolved
        .par_chunks_mut(per * ns)
        .zip(state.crust.par_chunks_mut(per * ns))
        .enumerate()
        .for_each(|(s, (dis, cr))| {
            visit.each(s, per, |l| {
                let a = s * per + l;
                if zones[a] != Zone::Surface {
                    return;
                }
                let w = med.storage * lat.volume[a] * p[a].max(0.0);
                for (i, sp) in med.species.iter().enumerate() {
                    let at = l * ns + i;
                    let excess = dis[at] - sp.saturation * w;
                    if excess > 0.0 {
                        dis[at] -= excess;
                        cr[at] += excess;
                    }
                }
            })
        });
}

/// Salt and soot from the environment on the surface voxels of `visit` for
/// `dt` seconds at season `season`, scaled by `salt_scale` and `soot_scale`
/// (the intensity times each one's gain) and the washing by `wash_scale`
/// (the intensity); `masks` are the exposure masks of
/// the current density ([`super::state::exposed_masks`]), `shelter` what
/// erosion's pits keep off the wetness map ([`super::shelter`]).
pub fn deposit(
    cx: StepContext,
    (masks, shelter): (&[u8], &Shelter),
    pollution: f64,
    [salt_scale, soot_scale, wash_scale]: [f64; 3],
    season: f64,
    dt: f64,
    state: &mut State,
) {
    let (lat, med, zones, visit) = cx.parts();
    let ns = med.species_count();
    let nm = med.minerals();
    let (salt, carbon) = (nm + SALT, nm + CARBON);
    let per = lat.per_slab;
    let years = dt / YEAR;
    let tallies: Vec<[f64; 3]> = state
        .dissolved
        .par_chunks_mut(per * ns)
        .zip(state.crust.par_chunks_mut(per * ns))
        .enumerate()
        .map(|(s, (dis, cr))| {
            let mut t = [0.0; 3];
            visit.each(s, per, |l| {
                let a = s * per + l;
                if zones[a] != Zone::Surface {
                    return;
                }
                let area = area_of_mask(lat, masks[a], a);
                let ms = SALT_FLUX
                    * med.salt[a]
                    * salt_scale
                    * years
                    * area
                    * med.masks.at(Process::Salt, a);
                if ms > 0.0 {
                    dis[l * ns + salt] += ms;
                    t[0] += ms;
                }
                let reach = FINE_SOOT + (1.0 - FINE_SOOT) * med.deposit[a];
                let mc = SOOT_FLUX
                    * reach
                    * pollution
                    * soot_scale
                    * years
                    * area
                    * med.masks.at(Process::Soot, a);
                cr[l * ns + carbon] += mc;
                t[1] += mc;
                let wash = (1.0
                    - (-WASH_RATE
                        * wash_scale
                        * shelter.wetness(lat, med.wetness[a], a)
                        * season
                        * years)
                        .exp())
                    * cr[l * ns + carbon];
                cr[l * ns + carbon] -= wash;
                t[2] += wash;
            });
            t
        })
        .collect();
    for t in tallies {
        state.brought[salt] += t[0];
        state.brought[carbon] += t[1];
        state.washed[carbon] += t[2];
    }
}
