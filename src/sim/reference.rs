//! The unfused reference kernels of a sub-step: moisture, then transport,
//! each walking every voxel. The step runs them fused in one pass over the
//! wet voxels ([`super::transport::coupled_substep`]); these stay to check
//! that pass against, in the tests and the kernel benchmark, and are not
//! part of the library's API.

use super::context::StepContext;
use super::moisture::{mean_porosity, water_flux};
use super::state::{WaterBalance, Zone};
use super::transport::water;
use rayon::prelude::*;

/// One explicit sub-step: the new pressure of the moist voxels (others
/// unchanged) and the water that crossed the boundaries.
pub fn moisture_substep(
    cx: StepContext,
    p: &[f64],
    kappa: f64,
    dt: f64,
) -> (Vec<f64>, WaterBalance) {
    let StepContext {
        lat, med, zones, ..
    } = cx;
    let per = lat.per_slab;
    let mut next = p.to_vec();
    let tallies: Vec<WaterBalance> = next
        .par_chunks_mut(per)
        .enumerate()
        .map(|(s, out)| {
            let mut w = WaterBalance::default();
            for (l, slot) in out.iter_mut().enumerate() {
                let a = s * per + l;
                match zones[a] {
                    Zone::Moist => {
                        let mut sum = 0.0;
                        for k in lat.links(a) {
                            let b = lat.link_to[k] as usize;
                            let zb = zones[b];
                            if zb == Zone::Air {
                                continue;
                            }
                            let q = water_flux(lat, med, p, a, k, kappa, dt);
                            sum += q;
                            match zb {
                                Zone::Surface if q < 0.0 => w.inflow -= q,
                                Zone::Surface => w.evaporation += q,
                                Zone::Dry => w.front_uptake += q,
                                _ => {}
                            }
                        }
                        let v = med.storage * lat.volume[a];
                        *slot = p[a] - sum / v;
                    }
                    Zone::Surface => {
                        for k in lat.links(a) {
                            let b = lat.link_to[k] as usize;
                            if zones[b] == Zone::Dry {
                                let q = water_flux(lat, med, p, a, k, kappa, dt);
                                w.inflow += q;
                                w.front_uptake += q;
                            }
                        }
                    }
                    Zone::Air | Zone::Dry => {}
                }
            }
            w
        })
        .collect();
    let mut total = WaterBalance::default();
    for t in tallies {
        total.inflow += t.inflow;
        total.evaporation += t.evaporation;
        total.front_uptake += t.front_uptake;
    }
    (next, total)
}

/// One sub-step of transport with the pressure `p` the moisture step
/// started from. Updates `dissolved` (and `solid` of dry voxels at the
/// front). `diffusivity[i]` are the capped D_i.
pub fn transport_substep(
    cx: StepContext,
    p: &[f64],
    kappa: f64,
    diffusivity: &[f64],
    dt: f64,
    dissolved: &mut [f64],
    solid: &mut [f64],
) {
    let StepContext {
        lat, med, zones, ..
    } = cx;
    let ns = med.species_count();
    let per = lat.per_slab;
    // Concentrations at the start of the sub-step, kg/m³ of water.
    let mut conc = vec![0.0; dissolved.len()];
    conc.par_chunks_mut(per * ns)
        .zip(dissolved.par_chunks(per * ns))
        .enumerate()
        .for_each(|(s, (c, d))| {
            for l in 0..per {
                let w = water(lat, med, zones, p, s * per + l);
                if w > 0.0 {
                    for i in 0..ns {
                        c[l * ns + i] = d[l * ns + i] / w;
                    }
                }
            }
        });
    dissolved
        .par_chunks_mut(per * ns)
        .zip(solid.par_chunks_mut(per * ns))
        .enumerate()
        .for_each(|(s, (dis, sol))| {
            let mut flux = vec![0.0; ns];
            for l in 0..per {
                let a = s * per + l;
                let za = zones[a];
                if za == Zone::Air {
                    continue;
                }
                flux.iter_mut().for_each(|f| *f = 0.0);
                let mut any = false;
                for k in lat.links(a) {
                    let b = lat.link_to[k] as usize;
                    let zb = zones[b];
                    let wet_a = matches!(za, Zone::Moist | Zone::Surface);
                    let wet_b = matches!(zb, Zone::Moist | Zone::Surface);
                    if zb == Zone::Air || !(wet_a || wet_b) {
                        continue;
                    }
                    any = true;
                    let q = water_flux(lat, med, p, a, k, kappa, dt);
                    let both = wet_a && wet_b;
                    let phi = mean_porosity(med.porosity[a], med.porosity[b]);
                    let film = if both {
                        dt * lat.link_g[k] * phi * med.storage * p[a].min(p[b]).max(0.0)
                    } else {
                        0.0
                    };
                    for i in 0..ns {
                        let (ca, cb) = (conc[a * ns + i], conc[b * ns + i]);
                        let adv = if q > 0.0 { q * ca } else { q * cb };
                        let diff = film * diffusivity[i] * (ca - cb);
                        flux[i] += adv + diff;
                    }
                }
                if !any {
                    continue;
                }
                for i in 0..ns {
                    if za == Zone::Dry {
                        sol[l * ns + i] -= flux[i];
                    } else {
                        dis[l * ns + i] -= flux[i];
                    }
                }
            }
        });
}
