//! Decay and erosion (Dorsey et al. 1999, section 4.3.4).
//!
//! * Time average of water: ⟨p⟩ relaxes toward p with a time constant of one
//!   year, in every stone voxel.
//! * Decay weight Ω_a = (⟨p⟩_a / (rain × mean season)) × (φ_a / φ̄) ×
//!   (1 + ½ min(1, salt crust / 0.1 kg m⁻²)): water (1 on a face that the
//!   rain reaches fully), porosity (porous beds weather faster) and salts
//!   (crystallization pressure). The decay index grows as dd/dt = Ω / year.
//! * Hazard: a surface voxel gets erosion events at the rate
//!   λ_a = intensity × R × Ω_a × Σ_faces 1 / (δ h_f), summed over its faces
//!   toward air, h_f the voxel's edge across that face, δ = core + 5 × halo the
//!   density one event removes, R the environment's calibrated recession rate
//!   ([`super::environment`]). In expectation a face recedes at intensity × R
//!   × Ω, and corners and edges (more faces toward air) lose volume faster:
//!   corestones round off.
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

use super::environment::{Params, YEAR};
use super::lattice::{Lattice, NONE};
use super::state::{exposed_mask, Medium, State, Zone};
use rayon::prelude::*;

/// Uniform in [0, 1) from (seed, voxel, step): SplitMix64 of their mix.
pub fn uniform(seed: u64, voxel: u64, step: u64) -> f64 {
    let mut z = seed
        ^ voxel.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ step.wrapping_mul(0xD1B5_4A32_D192_ED69).rotate_left(17);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// The decay weight Ω of a stone voxel.
pub fn weight(lat: &Lattice, med: &Medium, params: &Params, state: &State, a: usize) -> f64 {
    weight_with_mask(
        lat,
        med,
        params,
        state,
        a,
        exposed_mask(lat, &state.density, a),
    )
}

/// [`weight`] with the voxel's exposure mask `mask` of the current density.
pub fn weight_with_mask(
    lat: &Lattice,
    med: &Medium,
    params: &Params,
    state: &State,
    a: usize,
    mask: u8,
) -> f64 {
    let reference = (params.climate.rain * params.season_mean()).max(1e-9);
    let water = state.mean_water[a] / reference;
    let pores = med.porosity[a] / med.storage;
    let salt_at = (med.minerals() + super::state::SALT) + a * med.species_count();
    let area = super::crust::area_of_mask(lat, mask, a).max(1e-12);
    let salt = (state.crust[salt_at] / area / 0.1).min(1.0);
    water * pores * (1.0 + 0.5 * salt)
}

/// Updates the averages and the decay index for `dt` seconds; returns the
/// decay weight Ω of every voxel (0 where there is no stone). `masks` are
/// the exposure masks of the current density
/// ([`super::state::exposed_masks`]).
pub fn decay(
    lat: &Lattice,
    med: &Medium,
    params: &Params,
    masks: &[u8],
    state: &mut State,
    dt: f64,
) -> Vec<f64> {
    let relax = 1.0 - (-dt / YEAR).exp();
    let p = &state.pressure;
    let density = &state.density;
    state
        .mean_water
        .par_iter_mut()
        .enumerate()
        .for_each(|(a, m)| {
            if density[a] > 0.0 {
                *m += (p[a] - *m) * relax;
            }
        });
    let omega: Vec<f64> = (0..lat.len())
        .into_par_iter()
        .map(|a| {
            if state.density[a] > 0.0 {
                weight_with_mask(lat, med, params, state, a, masks[a])
            } else {
                0.0
            }
        })
        .collect();
    for (d, w) in state.decay.iter_mut().zip(&omega) {
        *d += w * dt / YEAR;
    }
    omega
}

/// Draws the step's erosion events and lowers the density; `omega` are the
/// decay weights [`decay`] returned this step, `masks` the exposure masks of
/// the density before erosion ([`super::state::exposed_masks`]).
#[allow(clippy::too_many_arguments)]
pub fn erode(
    lat: &Lattice,
    med: &Medium,
    params: &Params,
    zones: &[Zone],
    masks: &[u8],
    omega: &[f64],
    seed: u64,
    state: &mut State,
    dt: f64,
) {
    let delta = params.event_core + 5.0 * params.event_halo;
    let rate = params.intensity * params.climate.recession / delta.max(1e-12);
    let step = state.step;
    // Phase 1: hazard and events per voxel.
    let drawn: Vec<(f64, u32)> = (0..lat.len())
        .into_par_iter()
        .map(|a| {
            if zones[a] != Zone::Surface {
                return (0.0, 0);
            }
            let m = masks[a];
            let e = lat.edge[a];
            let inv: f64 = (0..6)
                .filter(|d| m & (1 << d) != 0)
                .map(|d| 1.0 / e[d / 2].max(1e-12))
                .sum();
            let hazard = rate * omega[a] * inv * dt;
            let n = (hazard + uniform(seed, a as u64, step)).floor().max(0.0) as u32;
            (hazard, n)
        })
        .collect();
    for (o, &(h, n)) in state.owed.iter_mut().zip(&drawn) {
        *o += h - n as f64;
    }
    let events: Vec<u32> = drawn.iter().map(|d| d.1).collect();
    // Phase 2: every voxel gathers the events of itself and its neighbours.
    let ns = med.species_count();
    let per = lat.per_slab;
    let removed_density: Vec<f64> = (0..lat.len())
        .into_par_iter()
        .map(|a| {
            let s = state.density[a];
            if s.is_nan() || s <= 0.0 {
                return 0.0;
            }
            let mut hit = events[a] as f64 * params.event_core;
            for &b in &lat.axis[a] {
                if b != NONE {
                    hit += events[b as usize] as f64 * params.event_halo;
                }
            }
            hit.min(s)
        })
        .collect();
    let density = &mut state.density;
    let parts: Vec<(f64, Vec<f64>)> = density
        .par_chunks_mut(per)
        .zip(state.solid.par_chunks_mut(per * ns))
        .zip(state.dissolved.par_chunks_mut(per * ns))
        .zip(state.crust.par_chunks_mut(per * ns))
        .enumerate()
        .map(|(s, (((den, sol), dis), cr))| {
            let mut vol = 0.0;
            let mut removed = vec![0.0; ns];
            for l in 0..per {
                let a = s * per + l;
                let r = removed_density[a];
                if r.is_nan() || r <= 0.0 {
                    continue;
                }
                let keep = if r >= den[l] {
                    0.0
                } else {
                    (den[l] - r) / den[l]
                };
                vol += r * lat.volume[a];
                den[l] = if keep == 0.0 { 0.0 } else { den[l] - r };
                for i in 0..ns {
                    for pool in [&mut *sol, &mut *dis, &mut *cr] {
                        let v = pool[l * ns + i];
                        let k = v * keep;
                        removed[i] += v - k;
                        pool[l * ns + i] = k;
                    }
                }
            }
            (vol, removed)
        })
        .collect();
    for (vol, removed) in parts {
        state.eroded_volume += vol;
        for (t, r) in state.removed.iter_mut().zip(removed) {
            *t += r;
        }
    }
}
