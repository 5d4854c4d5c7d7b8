//! Dissolution of minerals and salts (Dorsey et al. 1999, section 4.3.3).
//!
//! The paper prints dC_i/dt = −k_i(m_i − C_i); its text means that the
//! concentration rises toward saturation, so we solve
//!
//!   dC_i/dt = k_i (m_i − C_i),
//!
//! k_i the rate (1/s: the stone file's rate constant, mol m⁻² s⁻¹, times
//! [`super::environment::Params::rate_scale`] and the intensity), m_i the
//! saturation level (kg per m³ of water; carbonates' raised by pollution:
//! m (1 + 4 × pollution), acid rain). Integrated exactly over the time t the
//! water is active: C ← m + (C − m) e^{−k t}, stable for any step. The mass
//! that dissolves leaves the voxel's solid pool (no more than it holds); where
//! the water is supersaturated (it shrank in drying) the excess
//! recrystallizes back into the pores at the same rate, so mass moves
//! between pools and is never made or lost.
//!
//! A voxel's rate is also scaled by the mask of the species' process
//! (`mask_dissolution`, or `mask_iron` for the mineral that releases iron;
//! [`super::masks`]).
//!
//! The paper dissolves "at the front", where water first meets dry minerals;
//! we apply the law in every moist voxel: behind the front the water is
//! already near saturation and dissolves little, so the difference is only
//! where transport has carried saturated water away.

use super::context::StepContext;
use super::masks::Process;
use super::state::{Medium, Zone};
use rayon::prelude::*;

/// The process whose mask scales species `i`'s rate: iron for the mineral
/// that releases iron, dissolution for the other minerals, none for the
/// external species (salt and carbon).
fn process_of(med: &Medium, i: usize) -> Option<Process> {
    if med.iron == Some(i) {
        Some(Process::Iron)
    } else if i < med.minerals() {
        Some(Process::Dissolution)
    } else {
        None
    }
}

/// Dissolves or recrystallizes in every moist and surface voxel of `visit`
/// for `t` seconds; `rates[i]` are the k_i in 1/s.
pub fn step(
    cx: StepContext,
    p: &[f64],
    rates: &[f64],
    t: f64,
    dissolved: &mut [f64],
    solid: &mut [f64],
) {
    let (lat, med, zones, visit) = cx.parts();
    let ns = med.species_count();
    let per = lat.per_slab;
    // e^{−k t} per species, the same for every voxel where the species'
    // process has no mask; the process each species' rate belongs to.
    let decay: Vec<f64> = rates.iter().map(|&k| (-k * t).exp()).collect();
    let decay = &decay;
    let masked: Vec<Option<Process>> = (0..ns)
        .map(|i| process_of(med, i).filter(|&p| med.masks.has(p)))
        .collect();
    let masked = &masked;
    dissolved
        .par_chunks_mut(per * ns)
        .zip(solid.par_chunks_mut(per * ns))
        .enumerate()
        .for_each(|(s, (dis, sol))| {
            visit.each(s, per, |l| {
                let a = s * per + l;
                if !matches!(zones[a], Zone::Moist | Zone::Surface) {
                    return;
                }
                let w = med.storage * lat.volume[a] * p[a].max(0.0);
                if w.is_nan() || w <= 0.0 {
                    return;
                }
                for (i, sp) in med.species.iter().enumerate() {
                    let k = rates[i];
                    if k.is_nan() || k <= 0.0 {
                        continue;
                    }
                    let at = l * ns + i;
                    let c = dis[at] / w;
                    let e = match masked[i] {
                        Some(p) => (-k * med.masks.at(p, a) * t).exp(),
                        None => decay[i],
                    };
                    let target = sp.saturation + (c - sp.saturation) * e;
                    let mut delta = (target - c) * w;
                    if delta > sol[at] {
                        delta = sol[at];
                    }
                    if -delta > dis[at] {
                        delta = -dis[at];
                    }
                    sol[at] -= delta;
                    dis[at] += delta;
                }
            })
        });
}
