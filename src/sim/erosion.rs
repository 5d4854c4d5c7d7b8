//! Decay and erosion (Dorsey et al. 1999, section 4.3.4: "a weighted
//! average of [the time-averaged water] and various minerals present
//! 'weakens' the stone by adding to the decay index d ... erosion events
//! ... with a probability based on the decay index").
//!
//! * Time average of water: ⟨p⟩ relaxes toward p with a time constant of one
//!   year, in every stone voxel.
//! * Decay weight Ω_a = (⟨p⟩_a / (rain × mean season)) × (φ_a / φ̄) ×
//!   (1 + ½ salt_a) × ([`SOUND`] + L_a / [`LOSS_SCALE`] + C_a / [`CLAY_SCALE`]): water (1 on a face
//!   the rain reaches fully), porosity (porous beds weather faster), salts
//!   (crystallization pressure: the crust's salt and gypsum per area
//!   against 0.1 kg/m², or the pores filled with crystallized salt,
//!   whichever is more, at most 1), and the minerals'
//!   state: L_a the share of the voxel's grain volume that dissolution has
//!   taken out of it (1 − grains / (V s (1 − φ)), the calcite a gypsum
//!   crust replaced counted as grains still there), which leaves the grains
//!   loose (marble's sugaring); sound stone weathers only by the water
//!   (frost, wetting and drying) at [`SOUND`]; C_a the share of the grains
//!   that weathered feldspar and mica turned to clay, which swells when wet
//!   ([`super::clay`]).
//! * Decay index: d relaxes toward Ω with the time constant
//!   [`DECAY_TIME`], so d is the time-averaged decay weight of the voxel,
//!   and it is what sets the events.
//! * Hazard: a surface voxel gets erosion events at the rate
//!   λ_a = intensity × gain × [`GRANULAR_RECESSION`] × d_a × Σ_faces 1 / (δ h_f),
//!   summed over its faces toward air, h_f the voxel's edge across that
//!   face, δ = core + 5 × halo the density one event removes. In
//!   expectation a face recedes at intensity × B × d, whatever the voxel
//!   size, and corners and edges (more faces toward air) lose volume
//!   faster: corestones round off. The environment enters only through the
//!   processes (acid rain's dissolution, salts): the constants are the same
//!   for every preset. Where the rain washes, the film's dissolution
//!   ([`super::runoff`]) recedes the surface besides.
//! * Events: a voxel with hazard h = λ dt in a step has ⌊h + u⌋ events, u
//!   uniform in [0, 1) from a hash of (seed, voxel, step) (expectation h), so
//!   the same seed gives the same events whatever the thread count. `owed`
//!   keeps the hazard minus the events drawn (its mean stays near 0: a check
//!   of the draws).
//! * Zone of influence: an event lowers the voxel's density by `event_core`
//!   and each stone axis neighbour's by `event_halo`. Minerals, dissolved
//!   load and crust go with the density removed (counted as removed by
//!   erosion); where the density reaches 0 the stone is gone and its
//!   neighbours become surface: the surface moves inward.

use super::clay::CLAY_SCALE;
use super::context::StepContext;
use super::environment::{Params, YEAR};
use super::lattice::{Lattice, NONE};
use super::masks::Process;
use super::state::{Medium, State, Zone};
use rayon::prelude::*;

/// Uniform in [0, 1) from (seed, voxel, step): SplitMix64 of their mix.
pub fn uniform(seed: u64, voxel: u64, step: u64) -> f64 {
    let z = seed
        ^ voxel.wrapping_mul(crate::hash::GOLDEN)
        ^ step.wrapping_mul(0xD1B5_4A32_D192_ED69).rotate_left(17);
    (crate::hash::mix64(z) >> 11) as f64 / (1u64 << 53) as f64
}

/// Decay weight of sound, wet stone, against that of stone whose grains
/// dissolution has loosened by [`LOSS_SCALE`] (1 more).
pub const SOUND: f64 = 0.1;
/// The share of a voxel's grain volume dissolved that adds 1 to Ω.
pub const LOSS_SCALE: f64 = 1e-3;
/// Time constant of the decay index's average, s (one year).
pub const DECAY_TIME: f64 = YEAR;
/// Granular recession of a face at decay index 1, m/s (1 mm per century):
/// with the default rain, about 0.03 mm per century on an upright face of
/// sound granite or marble, the rest of marble's recession coming from
/// dissolution.
pub const GRANULAR_RECESSION: f64 = 1e-3 / (100.0 * YEAR);

/// The water level at which Ω's water factor is 1: rain × mean season.
fn water_reference(params: &Params) -> f64 {
    (params.climate.rain * params.season_mean()).max(1e-9)
}

/// The decay weight Ω of a stone voxel with exposure mask `mask`, against
/// the water level `reference` ([`water_reference`]).
fn weight_from(
    lat: &Lattice,
    med: &Medium,
    reference: f64,
    state: &State,
    a: usize,
    mask: u8,
) -> f64 {
    let water = state.mean_water[a] / reference;
    let pores = med.porosity[a] / med.storage;
    let (ns, nm) = (med.species_count(), med.minerals());
    let salt_at = (nm + super::state::SALT) + a * ns;
    let area = super::crust::area_of_mask(lat, mask, a).max(1e-12);
    let stone = lat.volume[a] * state.density[a];
    let pore_volume = (stone * med.porosity[a]).max(1e-30);
    let in_pores =
        state.solid[salt_at] / med.species[nm + super::state::SALT].density / pore_volume;
    let gypsum = med.gypsum.map_or(0.0, |g| state.crust[a * ns + g]);
    let salt = ((state.crust[salt_at] + gypsum) / area / 0.1)
        .max(in_pores)
        .min(1.0);
    // The gypsum crust holds the place of the calcite it replaced.
    let replaced = med
        .gypsum
        .map_or(0.0, |g| med.replaced_by_gypsum(state.crust[a * ns + g]));
    let pools = &state.solid[a * ns..(a + 1) * ns];
    let grains = med.grain_volume(pools) + replaced;
    let expected = stone * (1.0 - med.porosity[a]);
    let lost = if expected > 0.0 {
        (1.0 - grains / expected).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let clay = med.clay_share(pools, expected, a);
    water * pores * (1.0 + 0.5 * salt) * (SOUND + lost / LOSS_SCALE + clay / CLAY_SCALE)
}

/// Updates the averages and the decay index of the voxels of `ever` (those
/// whose time-averaged water may be non-zero: elsewhere Ω = 0 and nothing
/// changes) for `dt` seconds, and writes their decay weight Ω into `omega`
/// (0 where there is no stone; other entries are left as they are). `masks`
/// are the exposure masks of the current density
/// ([`super::state::exposed_masks`]).
pub fn decay(
    cx: StepContext,
    params: &Params,
    masks: &[u8],
    state: &mut State,
    dt: f64,
    omega: &mut Vec<f64>,
) {
    let StepContext {
        lat,
        med,
        visit: ever,
        ..
    } = cx;
    let relax = 1.0 - (-dt / YEAR).exp();
    let per = lat.per_slab;
    let p = &state.pressure;
    let density = &state.density;
    state
        .mean_water
        .par_chunks_mut(per)
        .enumerate()
        .for_each(|(s, m)| {
            ever.each(s, per, |l| {
                if density[s * per + l] > 0.0 {
                    m[l] += (p[s * per + l] - m[l]) * relax;
                }
            })
        });
    omega.resize(lat.len(), 0.0);
    let st = &*state;
    let reference = water_reference(params);
    omega.par_chunks_mut(per).enumerate().for_each(|(s, o)| {
        ever.each(s, per, |l| {
            let a = s * per + l;
            o[l] = if st.density[a] > 0.0 {
                weight_from(lat, med, reference, st, a, masks[a])
            } else {
                0.0
            };
        })
    });
    let omega = &omega[..];
    let toward = 1.0 - (-dt / DECAY_TIME).exp();
    state
        .decay
        .par_chunks_mut(per)
        .enumerate()
        .for_each(|(s, d)| ever.each(s, per, |l| d[l] += (omega[s * per + l] - d[l]) * toward));
}

/// Draws the step's erosion events on the surface voxels of `visit` from
/// their decay index (after [`decay`] updated it this step) and lowers the
/// density; `masks` are the exposure masks of the density before erosion
/// ([`super::state::exposed_masks`]). Returns the voxels whose density fell
/// to 0, in increasing order.
pub fn erode(
    cx: StepContext,
    params: &Params,
    masks: &[u8],
    seed: u64,
    state: &mut State,
    dt: f64,
) -> Vec<u32> {
    let (lat, med, zones, visit) = cx.parts();
    let delta = params.event_core + 5.0 * params.event_halo;
    let rate = params.intensity * params.gains.erosion * GRANULAR_RECESSION / delta.max(1e-12);
    let decay_index = &state.decay;
    let step = state.step;
    let per = lat.per_slab;
    // Phase 1: hazard and events per surface voxel.
    let drawn: Vec<Vec<(u32, u32)>> = state
        .owed
        .par_chunks_mut(per)
        .enumerate()
        .map(|(s, owed)| {
            let mut events = Vec::new();
            visit.each(s, per, |l| {
                let a = s * per + l;
                if zones[a] != Zone::Surface {
                    return;
                }
                let m = masks[a];
                let e = lat.edge[a];
                let inv: f64 = (0..6)
                    .filter(|d| m & (1 << d) != 0)
                    .map(|d| 1.0 / e[d / 2].max(1e-12))
                    .sum();
                let hazard = rate * decay_index[a] * inv * dt * med.masks.at(Process::Erosion, a);
                // Keyed by the voxel's place in its slab grid, not by where
                // the lattice stores it: the draws do not depend on the order.
                let key = lat.grid_index(a) as u64;
                let n = (hazard + uniform(seed, key, step)).floor().max(0.0) as u32;
                owed[l] += hazard - n as f64;
                if n > 0 {
                    events.push((a as u32, n));
                }
            });
            events
        })
        .collect();
    let events: Vec<(u32, u32)> = drawn.concat();
    if events.is_empty() {
        return Vec::new();
    }
    let count = |b: u32| -> u32 {
        events
            .binary_search_by_key(&b, |e| e.0)
            .map_or(0, |i| events[i].1)
    };
    // Phase 2: the voxels of the events and their zones of influence gather
    // the events of themselves and their axis neighbours.
    let mut hit: Vec<u32> = Vec::with_capacity(events.len() * 7);
    for &(a, _) in &events {
        hit.push(a);
        hit.extend(lat.axis[a as usize].iter().copied().filter(|&b| b != NONE));
    }
    hit.sort_unstable();
    hit.dedup();
    let mut by_slab: Vec<Vec<(usize, f64)>> = vec![Vec::new(); lat.slabs];
    for &a in &hit {
        let s = state.density[a as usize];
        if s.is_nan() || s <= 0.0 {
            continue;
        }
        let mut h = count(a) as f64 * params.event_core;
        for &b in &lat.axis[a as usize] {
            if b != NONE {
                h += count(b) as f64 * params.event_halo;
            }
        }
        let r = h.min(s);
        if r.is_nan() || r <= 0.0 {
            continue;
        }
        by_slab[a as usize / per].push((a as usize % per, r));
    }
    let ns = med.species_count();
    let density = &mut state.density;
    let parts: Vec<(f64, Vec<f64>, Vec<u32>)> = density
        .par_chunks_mut(per)
        .zip(state.solid.par_chunks_mut(per * ns))
        .zip(state.dissolved.par_chunks_mut(per * ns))
        .zip(state.crust.par_chunks_mut(per * ns))
        .zip(by_slab.par_iter())
        .enumerate()
        .map(|(s, ((((den, sol), dis), cr), list))| {
            let mut vol = 0.0;
            let mut removed = vec![0.0; ns];
            let mut gone = Vec::new();
            for &(l, r) in list {
                let a = s * per + l;
                let keep = if r >= den[l] {
                    0.0
                } else {
                    (den[l] - r) / den[l]
                };
                vol += r * lat.volume[a];
                den[l] = if keep == 0.0 { 0.0 } else { den[l] - r };
                if den[l] == 0.0 {
                    gone.push(a as u32);
                }
                for i in 0..ns {
                    for pool in [&mut *sol, &mut *dis, &mut *cr] {
                        let v = pool[l * ns + i];
                        let k = v * keep;
                        removed[i] += v - k;
                        pool[l * ns + i] = k;
                    }
                }
            }
            (vol, removed, gone)
        })
        .collect();
    let mut gone = Vec::new();
    for (vol, removed, g) in parts {
        state.eroded_volume += vol;
        for (t, r) in state.removed.iter_mut().zip(removed) {
            *t += r;
        }
        gone.extend(g);
    }
    gone
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::testutil::Plate;
    use crate::sim::{Environment, Params};

    /// The decay weight of a wet granite voxel rises by twice as much when
    /// a share of its grains goes from a feldspar (loosened and turned to
    /// clay) as when the same share goes from quartz (loosened only).
    #[test]
    fn weathered_feldspar_weakens_granite_through_its_clay() {
        let plate = Plate::new("granite", (1, 10, 12), 0.0315, (|_| 1.0, |_| 0.0, |_| 0.0));
        let params = Params::new(Environment::Rural);
        let mut sim = plate.simulation(params, 1);
        let reference = water_reference(&params);
        let (lat, med) = (&sim.lattice, &sim.medium);
        let ns = med.species_count();
        let find = |n: &str| med.species.iter().position(|s| s.name == n).unwrap();
        let (quartz, feldspar) = (find("quartz"), find("k_feldspar"));
        // A full voxel of each grain type, wet at the reference level.
        let full = |i: usize| {
            (0..lat.len())
                .find(|&a| sim.state.density[a] == 1.0 && sim.state.solid[a * ns + i] > 0.0)
                .unwrap()
        };
        let (q, f) = (full(quartz), full(feldspar));
        assert!(med.clay_share0[med.phase[f] as usize] > 0.0);
        assert_eq!(med.clay_share0[med.phase[q] as usize], 0.0);
        let share = 5e-4;
        let mut rise = [0.0; 2];
        for (r, (a, i)) in rise.iter_mut().zip([(q, quartz), (f, feldspar)]) {
            sim.state.mean_water[a] = reference;
            let before = weight_from(&sim.lattice, &sim.medium, reference, &sim.state, a, 0);
            let grains = sim.lattice.volume[a] * (1.0 - sim.medium.porosity[a]);
            sim.state.solid[a * ns + i] -= share * grains * sim.medium.species[i].density;
            let after = weight_from(&sim.lattice, &sim.medium, reference, &sim.state, a, 0);
            *r = after - before;
        }
        eprintln!(
            "decay weight rise: quartz {:.4}, feldspar {:.4}",
            rise[0], rise[1]
        );
        let pores = |a: usize| sim.medium.porosity[a] / sim.medium.storage;
        let loosened = share / LOSS_SCALE;
        assert!((rise[0] / pores(q) - loosened).abs() < 1e-6 * loosened);
        let clay = share / CLAY_SCALE;
        assert!((rise[1] / pores(f) - (loosened + clay)).abs() < 1e-6 * (loosened + clay));
    }
}
