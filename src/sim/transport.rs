//! Transport of the dissolved minerals and salts to the surface (Dorsey et
//! al. 1999, section 4.3.3) by the convection-diffusion equation
//!
//!   ∂(φC_i)/∂t + v·∇(φC_i) = ∇·(φ D_i ∇C_i),
//!
//! C_i in kg per m³ of water, D_i the diffusivity (m²/s), v the water
//! velocity from the pressure gradient. Finite volumes on the symmetric
//! 13-point links (`super::lattice`): the pools are dissolved masses M_i
//! (kg) with C_i = M_i / W, W the voxel's water volume, and across each link
//!
//!   F_ab = q_ab C_up + dt G_ab φ_ab D_i s min(p_a, p_b) (C_a − C_b)   (kg)
//!
//! with q_ab the water the moisture step moved from a to b
//! (`super::moisture::water_flux`, so v is exactly the water's velocity),
//! C_up the concentration upwind, and diffusion through the water-filled
//! fraction of the pores. F_ba = −F_ab to the bit, so the dissolved mass is
//! conserved to round-off. Water that runs into dry stone at the front
//! leaves its load there (it recrystallizes into the dry voxel's solid).
//! Within the sub-step bound of `super::moisture` no voxel loses more than
//! it holds.

use super::active::prefetch;
use super::context::StepContext;
use super::lattice::Lattice;
use super::state::{Medium, WaterBalance, Zone};
use rayon::prelude::*;

/// The rates and length of one sub-step of moisture and transport.
#[derive(Clone, Copy, Debug)]
pub struct Substep<'a> {
    /// Length of the sub-step, s.
    pub dt: f64,
    /// The moisture equation's diffusivity scale κ (capped to the sub-step's
    /// stability bound, [`super::Simulation::substeps`]).
    pub kappa: f64,
    /// D_i per species, m²/s (capped likewise for the explicit sub-step;
    /// physical for the implicit one).
    pub diffusivity: &'a [f64],
    /// The species transported (those that can hold dissolved mass).
    pub mobile: &'a [usize],
}

/// Water volume of voxel a (m³) at pressure p (0 for dry and air voxels).
#[inline]
pub(super) fn water(lat: &Lattice, med: &Medium, zones: &[Zone], p: &[f64], a: usize) -> f64 {
    match zones[a] {
        Zone::Moist | Zone::Surface => med.storage * lat.volume[a] * p[a].max(0.0),
        Zone::Air | Zone::Dry => 0.0,
    }
}

/// Concentrations C = M / W (kg/m³ of water) of the visited voxels and the
/// species `mobile` at pressure `p`, into `conc` as `[voxel × mobile]` (0
/// where there is no water; entries of voxels not visited are left as they
/// are).
fn concentrations(
    cx: StepContext,
    p: &[f64],
    dissolved: &[f64],
    mobile: &[usize],
    conc: &mut Vec<f64>,
) {
    let (lat, med, zones, visit) = cx.parts();
    let ns = med.species_count();
    let nm = mobile.len();
    let per = lat.per_slab;
    conc.resize(lat.len() * nm, 0.0);
    if nm == 0 {
        return;
    }
    conc.par_chunks_mut(per * nm)
        .zip(dissolved.par_chunks(per * ns))
        .enumerate()
        .for_each(|(s, (c, d))| {
            visit.each_ahead(s, per, |l, ahead| {
                prefetch(d, ahead * ns);
                let w = water(lat, med, zones, p, s * per + l);
                let (c, d) = (&mut c[l * nm..(l + 1) * nm], &d[l * ns..(l + 1) * ns]);
                if w > 0.0 {
                    for (c, &i) in c.iter_mut().zip(mobile) {
                        *c = d[i] / w;
                    }
                } else {
                    c.fill(0.0);
                }
            })
        });
}

/// One sub-step of moisture and transport in one pass over the links: the
/// same results as [`super::reference::moisture_substep`] (into `next`, its water
/// balance returned) followed by [`super::reference::transport_substep`] (on `dissolved` and `solid`),
/// both from the pressure `p` the sub-step starts from: the pressure, the
/// balance and the dissolved pools to the bit, the solid of the dry voxels
/// at the front up to the order of its sum. Only wet voxels walk their
/// links: each exchange between a wet voxel and a dry one is the wet
/// side's, negated to the bit, so the wet side adds it to the dry voxel's
/// solid (directly in its own slab, after the pass across slabs, in slab
/// order, so the sum's order does not depend on the threads), and the dry
/// voxels (about 40 % of those a wet step visits) are skipped. Each link's
/// water flux q_ab is computed once and serves both equations; `conc` is
/// scratch space for the concentrations (kept between calls so that the
/// step loop does not allocate). φ_ab comes from `Medium::link_phi`, which
/// must match `med.porosity` (see [`Medium::refresh_link_phi`]).
///
/// Only the voxels of `visit` are updated, and only their entries of `next`
/// are written: with `Visit::All` `next` is the whole new pressure; with
/// the step's visit set (`super::active`: the wet voxels and the front,
/// the only ones a sub-step changes) the caller copies those entries back.
/// Only the species `mobile` are transported: the others must have no
/// dissolved mass anywhere (to the bit: +0), which transport keeps
/// (`super::active::mobile_species` finds them).
pub fn coupled_substep(
    cx: StepContext,
    sub: Substep,
    p: &[f64],
    conc: &mut Vec<f64>,
    next: &mut Vec<f64>,
    dissolved: &mut [f64],
    solid: &mut [f64],
) -> WaterBalance {
    let (lat, med, zones, visit) = cx.parts();
    let Substep {
        dt,
        kappa,
        diffusivity,
        mobile,
    } = sub;
    let ns = med.species_count();
    let per = lat.per_slab;
    concentrations(cx, p, dissolved, mobile, conc);
    let conc = &conc[..];
    let nm = mobile.len();
    let dm: Vec<f64> = mobile.iter().map(|&i| diffusivity[i]).collect();
    next.resize(p.len(), 0.0);
    let sk = med.storage * kappa;
    // Per slab: the water balance, and the loads its wet voxels left in dry
    // voxels of other slabs (voxel, species, kg), added after the pass.
    type Tally = (WaterBalance, Vec<(u32, u32, f64)>);
    let tallies: Vec<Tally> = next
        .par_chunks_mut(per)
        .zip(dissolved.par_chunks_mut(per * ns))
        .zip(solid.par_chunks_mut(per * ns))
        .enumerate()
        .map(|(s, ((out, dis), sol))| {
            let mut w = WaterBalance::default();
            let mut loads = DryLoads {
                here: s * per..(s + 1) * per,
                sol,
                elsewhere: Vec::new(),
            };
            let mut flux = vec![0.0; nm];
            let mut fd = vec![0.0; nm];
            visit.each_ahead(s, per, |l, ahead| {
                let c = s * per + ahead;
                // Only a wet voxel walks its links (see below): fetch those
                // of the wet voxel ahead.
                if matches!(zones[c], Zone::Moist | Zone::Surface) {
                    prefetch_links(cx, c);
                    prefetch(dis, ahead * ns);
                }
                let a = s * per + l;
                let za = zones[a];
                let pa = p[a];
                out[l] = pa;
                // A dry voxel (p = 0) exchanges only with its wet neighbours,
                // and every such exchange is the wet side's, negated to the
                // bit: the wet side books it into the dry voxel's solid.
                if matches!(za, Zone::Air | Zone::Dry) {
                    return;
                }
                flux.iter_mut().for_each(|f| *f = 0.0);
                let mut any = false;
                let mut sum = 0.0;
                let ca = &conc[a * nm..(a + 1) * nm];
                for k in lat.links(a) {
                    let b = lat.link_to[k] as usize;
                    let zb = zones[b];
                    if zb == Zone::Air {
                        continue;
                    }
                    any = true;
                    let pb = p[b];
                    if pa == 0.0 && pb == 0.0 {
                        // No pressure either side: no water moves and no
                        // film joins them (q = 0, film = 0), so every term
                        // below is 0 and would change no sum.
                        continue;
                    }
                    let g = lat.link_g[k];
                    let phi = med.link_phi[k];
                    // moisture::water_flux, term by term.
                    let q = sk * g * phi * (pa - pb) * dt;
                    if za == Zone::Moist {
                        sum += q;
                    }
                    book_water(&mut w, za, zb, q);
                    let wet_b = matches!(zb, Zone::Moist | Zone::Surface);
                    let film = if wet_b {
                        dt * g * phi * med.storage * pa.min(pb).max(0.0)
                    } else {
                        0.0
                    };
                    // Upwind advection, and diffusion through the water
                    // film (a term of exactly 0 changes no sum: skipped).
                    let cb = &conc[b * nm..(b + 1) * nm];
                    let up = if q > 0.0 { ca } else { cb };
                    if film == 0.0 {
                        for (f, &c) in flux.iter_mut().zip(up) {
                            *f += q * c;
                        }
                    } else {
                        for (d, &dj) in fd.iter_mut().zip(&dm) {
                            *d = film * dj;
                        }
                        for j in 0..nm {
                            flux[j] += q * up[j] + fd[j] * (ca[j] - cb[j]);
                        }
                    }
                    if zb == Zone::Dry {
                        // Water that runs into dry stone leaves its load in
                        // the dry voxel's solid (C = 0 there, so up = C_a
                        // whenever anything moves).
                        loads.leave(b, ns, mobile, up, q);
                    }
                }
                if za == Zone::Moist {
                    let v = med.storage * lat.volume[a];
                    out[l] = pa - sum / v;
                }
                if !any {
                    return;
                }
                let pool = &mut dis[l * ns..(l + 1) * ns];
                for (&i, f) in mobile.iter().zip(&flux) {
                    pool[i] -= f;
                }
            });
            (w, loads.elsewhere)
        })
        .collect();
    let mut total = WaterBalance::default();
    for (t, elsewhere) in tallies {
        total.inflow += t.inflow;
        total.evaporation += t.evaporation;
        total.front_uptake += t.front_uptake;
        for (b, i, m) in elsewhere {
            solid[b as usize * ns + i as usize] += m;
        }
    }
    total
}

/// Where the loads that water carries into dry voxels go: the solid `sol`
/// of the voxels `here` (one slab's, in the pass over that slab), and the
/// others' (voxel, species, kg) in `elsewhere`, added after the pass.
struct DryLoads<'a> {
    here: std::ops::Range<usize>,
    sol: &'a mut [f64],
    elsewhere: Vec<(u32, u32, f64)>,
}

impl DryLoads<'_> {
    /// Leaves `q` m³ of water at concentrations `up` (of the species
    /// `mobile`, of `ns`) in dry voxel `b`.
    #[inline(always)]
    fn leave(&mut self, b: usize, ns: usize, mobile: &[usize], up: &[f64], q: f64) {
        if self.here.contains(&b) {
            let l = b - self.here.start;
            let pool = &mut self.sol[l * ns..(l + 1) * ns];
            for (&i, &c) in mobile.iter().zip(up) {
                pool[i] += q * c;
            }
        } else {
            for (&i, &c) in mobile.iter().zip(up) {
                self.elsewhere.push((b as u32, i as u32, q * c));
            }
        }
    }
}

/// Fetches the links of wet voxel `c` ahead of their walk.
#[inline(always)]
fn prefetch_links(cx: StepContext, c: usize) {
    let (lat, med) = (cx.lat, cx.med);
    let kc = lat.link_start[c] as usize;
    prefetch(&lat.link_to, kc);
    prefetch(&lat.link_g, kc);
    prefetch(&lat.link_g, kc + 8);
    prefetch(&med.link_phi, kc);
    prefetch(&med.link_phi, kc + 8);
}

/// Books the water `q` (m³) that crossed from a wet voxel of zone `za` to
/// its neighbour of zone `zb` into the boundary tallies: rain taken in and
/// evaporation at the surface, uptake by the front.
#[inline(always)]
pub(crate) fn book_water(w: &mut WaterBalance, za: Zone, zb: Zone, q: f64) {
    match za {
        Zone::Moist => match zb {
            Zone::Surface if q < 0.0 => w.inflow -= q,
            Zone::Surface => w.evaporation += q,
            Zone::Dry => w.front_uptake += q,
            _ => {}
        },
        Zone::Surface if zb == Zone::Dry => {
            w.inflow += q;
            w.front_uptake += q;
        }
        _ => {}
    }
}
