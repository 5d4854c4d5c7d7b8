//! Rain that washes: the water that runs off a wetted surface, and what it
//! carries away (Dorsey et al. 1999, section 2: "rain washes the exposed
//! surfaces"; section 4.3.3 leaves the surface's water to the exposure map).
//!
//! The paper's surface is a Dirichlet boundary for the pressure and a sink
//! for nothing: the solute the water brings up stays there. Real marble
//! loses most of its mass where the rain reaches it, by dissolution into the
//! film of rain running over it, and keeps its crusts where it is sheltered.
//! So in every step, a surface voxel of wetness `w` with exposed area `A`
//! (its faces toward air) is run over by
//!
//!   Q = [`RUNOFF`] × intensity × w × (season / mean season) × Δt / year × A   (m³)
//!
//! of clean (acid) rain water (the intensity speeds the washing up as it
//! does every other process, so that the patterns of washed and sheltered
//! faces hold at any intensity), which
//!
//! * **flushes the pore water**: the dissolved load leaves in the share
//!   Q / (Q + W) of it, W the voxel's pore water (the inflowing rain is clean
//!   water, not the surface voxel's saturated solution);
//! * **redissolves soluble crusts**: up to Q × m_i of each species' crust
//!   (salts at once, carbonate crusts slowly; insoluble soot is washed off
//!   mechanically by [`super::crust::deposit`]); the gypsum crust took the
//!   place of the calcite it replaced ([`super::sulfation`]), so the stone
//!   recedes by that calcite's volume as it dissolves (gypsum the
//!   evaporating pore water left is counted so too: a slight excess in
//!   the stones that hold gypsum), and the iron oxide the crust held
//!   ([`super::iron`]) goes with it, in the same share;
//! * **dissolves the exposed grains**: each mineral i gives the film
//!   Q × m_i × (1 − e^{−k_i t_c}) × share_i × gain (the dissolution's
//!   gain and its mask), its saturation m_i
//!   (raised by acid deposition, [`super::state::Medium::new`]) reached as
//!   far as its rate k_i allows in the film's contact time t_c =
//!   [`FILM_CONTACT`], in proportion to its share of the grain volume; the
//!   stone volume dissolved lowers the voxel's density by
//!   ΔV / (V (1 − φ)). Calcite saturates in seconds, dolomite in part,
//!   quartz and feldspars not at all: marble recedes where it is washed,
//!   granite and sandstone barely.
//!
//! Everything the runoff carries is counted as washed off, so each species
//! still balances. The recession this gives is set by the flux through the
//! exposed area, not by the voxels' size: the same at any resolution.
//!
//! Calibration: Meierding (1993) measured upright Vermont-marble tombstones
//! receding 0.4 mm per century in rural Pennsylvania and up to 3 mm in
//! industrial cities. Under the default rain (wind-driven, so an upright
//! face has wetness 0.18) [`RUNOFF`] = 0.87 m a year gives an upright
//! marble face about 0.5 mm per century rural and 1.7 mm industrial
//! (tests/weather.rs); a horizontal top, wetness 1, several times as much.

use super::context::StepContext;
use super::crust::area_of_mask;
use super::environment::{Params, YEAR};
use super::lattice::Lattice;
use super::masks::Process;
use super::shelter::Shelter;
use super::state::{Medium, State, Zone, CARBON};
use rayon::prelude::*;

/// Rain water that runs over a face of wetness 1 in a year, m (m³ per m²):
/// most of about a metre of rain, which wets the stone and runs off it.
pub const RUNOFF: f64 = 0.87;
/// Contact time of the film of runoff with the grains it passes, s.
pub const FILM_CONTACT: f64 = 600.0;
/// Below this fraction of its initial density a voxel the film dissolves
/// (or sulfation turns to crust) is gone: its insoluble residue and crust
/// fall off with it.
const GONE: f64 = 1e-3;

/// Stone that one slab's voxels lost by dissolution or spalling.
#[derive(Default)]
pub(crate) struct Loss {
    /// kg per species left in voxels that are gone.
    pub(crate) removed: Vec<f64>,
    /// Stone volume lost, m³.
    pub(crate) volume: f64,
    /// The voxels whose stone is gone, in increasing order.
    pub(crate) gone: Vec<u32>,
}

impl Loss {
    pub(crate) fn new(species: usize) -> Loss {
        Loss {
            removed: vec![0.0; species],
            ..Loss::default()
        }
    }

    /// Voxel `a` (`l` in its slab, density `den[l]`) loses `stone` m³ of its
    /// solid volume: its density drops by that share, and below [`GONE`] of
    /// its initial density it is gone, its pools (solid, dissolved, crust of
    /// the slab, `[voxel × species]`) emptied into `removed`.
    ///
    /// A voxel that goes with stone still to lose passes the rest to the
    /// voxel beneath it in its slab (up to [`super::sulfation::DEPTH`]
    /// voxels): the calcite a gypsum crust replaced may lie deeper than the
    /// surface voxel, so that the recession per m² does not depend on how
    /// thin the voxels are.
    pub(crate) fn recede(
        &mut self,
        lat: &Lattice,
        med: &Medium,
        (a, l): (usize, usize),
        stone: f64,
        den: &mut [f64],
        pools: [&mut [f64]; 3],
    ) {
        let ns = med.species_count();
        let per = lat.per_slab;
        let s = a / per;
        let [sol, dis, cr] = pools;
        let (mut at, mut left) = (Some(l), stone);
        for _ in 0..=super::sulfation::DEPTH {
            let Some(l) = at.filter(|&v| left > 0.0 && den[v] > 0.0) else {
                return;
            };
            let a = s * per + l;
            let solid_volume = lat.volume[a] * (1.0 - med.porosity[a]).max(1e-9);
            let drop = (left / solid_volume).min(den[l]);
            left -= drop * solid_volume;
            den[l] -= drop;
            self.volume += drop * lat.volume[a];
            if den[l] > GONE * med.density0[a] {
                return;
            }
            self.volume += den[l] * lat.volume[a];
            den[l] = 0.0;
            for pool in [&mut *sol, &mut *dis, &mut *cr] {
                for (r, v) in self.removed.iter_mut().zip(&mut pool[l * ns..(l + 1) * ns]) {
                    *r += *v;
                    *v = 0.0;
                }
            }
            self.gone.push(a as u32);
            at = lat.beneath(s, l);
        }
    }

    /// Adds the slab's loss to the state's totals and its gone voxels to
    /// `gone`, in increasing order.
    pub(crate) fn book(mut self, state: &mut State, gone: &mut Vec<u32>) {
        for (total, r) in state.removed.iter_mut().zip(self.removed) {
            *total += r;
        }
        state.eroded_volume += self.volume;
        self.gone.sort_unstable();
        gone.extend(self.gone);
    }
}

/// What one slab's voxels gave the runoff.
struct Tally {
    /// kg per species.
    washed: Vec<f64>,
    /// The stone dissolved.
    loss: Loss,
}

/// Washes the surface voxels of `visit` for a step of `dt` seconds at
/// season `season`; `masks` are the exposure masks of the current density,
/// `shelter` what erosion's pits keep off the wetness map.
/// With `params.erosion`, the grains the film dissolves lower the density,
/// and the voxels dissolved away are returned in increasing order.
pub fn wash(
    cx: StepContext,
    params: &Params,
    (masks, shelter): (&[u8], &Shelter),
    season: f64,
    dt: f64,
    state: &mut State,
) -> Vec<u32> {
    let (lat, med, zones, visit) = cx.parts();
    if season <= 0.0 {
        return Vec::new();
    }
    let ns = med.species_count();
    let nm = med.minerals();
    let per = lat.per_slab;
    let flow = RUNOFF * params.intensity * season / params.season_mean().max(1e-12) * dt / YEAR;
    let gain = params.gains.dissolution;
    // The share of saturation each species reaches in the film.
    let reach: Vec<f64> = med
        .species
        .iter()
        .map(|s| 1.0 - (-s.rate.max(0.0) * FILM_CONTACT).exp())
        .collect();
    let reach = &reach;
    let p = &state.pressure;
    let tallies: Vec<Tally> = state
        .density
        .par_chunks_mut(per)
        .zip(state.solid.par_chunks_mut(per * ns))
        .zip(state.dissolved.par_chunks_mut(per * ns))
        .zip(state.crust.par_chunks_mut(per * ns))
        .enumerate()
        .map(|(s, (((den, sol), dis), cr))| {
            let mut t = Tally {
                washed: vec![0.0; ns],
                loss: Loss::new(ns),
            };
            visit.each(s, per, |l| {
                let a = s * per + l;
                let w = shelter.wetness(lat, med.wetness[a], a);
                if zones[a] != Zone::Surface || w.is_nan() || w <= 0.0 || den[l] <= 0.0 {
                    return;
                }
                let q = flow * w * area_of_mask(lat, masks[a], a);
                if q.is_nan() || q <= 0.0 {
                    return;
                }
                let pore = med.storage * lat.volume[a] * p[a].max(0.0);
                let flushed = q / (q + pore);
                // Calcite's volume that the gypsum crust dissolved had taken
                // the place of, m³.
                let mut replaced = 0.0;
                // The share of the gypsum crust the runoff dissolved.
                let mut gypsum_share = 0.0;
                for i in 0..ns {
                    let at = l * ns + i;
                    let out = dis[at] * flushed;
                    dis[at] -= out;
                    t.washed[i] += out;
                    if i != nm + CARBON {
                        let m = med.species[i].saturation.max(0.0);
                        let held = cr[at];
                        let out = held.min(q * m);
                        cr[at] -= out;
                        t.washed[i] += out;
                        if Some(i) == med.gypsum && out > 0.0 {
                            replaced += med.replaced_by_gypsum(out);
                            gypsum_share = out / held;
                        }
                    }
                }
                // The iron the dissolved gypsum crust held goes with it.
                if let (Some(fe), true) = (med.iron, gypsum_share > 0.0) {
                    let out = cr[l * ns + fe] * gypsum_share;
                    cr[l * ns + fe] -= out;
                    t.washed[fe] += out;
                }
                if !params.erosion {
                    return;
                }
                let grains = med.grain_volume(&sol[l * ns..(l + 1) * ns]);
                if grains.is_nan() || grains <= 0.0 {
                    return;
                }
                let mut dissolved_volume = replaced;
                let mask = med.masks.at(Process::Dissolution, a);
                for (i, (sp, reach)) in med.species.iter().zip(reach).enumerate().take(nm) {
                    let at = l * ns + i;
                    let share = sol[at] / sp.density / grains;
                    let out =
                        (q * sp.saturation.max(0.0) * reach * share * gain * mask).min(sol[at]);
                    if out > 0.0 {
                        sol[at] -= out;
                        t.washed[i] += out;
                        dissolved_volume += out / sp.density;
                    }
                }
                t.loss.recede(
                    lat,
                    med,
                    (a, l),
                    dissolved_volume,
                    den,
                    [&mut *sol, &mut *dis, &mut *cr],
                );
            });
            t
        })
        .collect();
    let mut gone = Vec::new();
    for t in tallies {
        for (total, w) in state.washed.iter_mut().zip(&t.washed) {
            *total += w;
        }
        t.loss.book(state, &mut gone);
    }
    gone
}
