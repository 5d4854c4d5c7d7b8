//! The moist/dry front moves by Darcy's law (Dorsey et al. 1999, section
//! 4.3.2):
//!
//!   v = −(K/η)(∇P − ρ g),
//!
//! K the permeability (m², harmonic mean of the two voxels), η the viscosity
//! of water (Pa s), P = p · p_ref the pressure (Pa), ρ the density of water
//! and g = −9.81 m/s² along the mesh's up axis. Across the link from a moist
//! (or surface) voxel a to a dry voxel b, with e the unit vector from a to b
//! and L the distance, ∇P · e ≈ −P_a / L (P = 0 at the front), so
//!
//!   v · e = (K/η)(p_ref p_a / L − ρ |g| (up · e)).
//!
//! The front advances into b at the pore velocity v · e / φ_b: b keeps the
//! fraction of the link the front has crossed, and turns moist (p = 0 at
//! first) when it reaches 1. The advance is at most one voxel per sub-step
//! (the front's CFL condition). Water thus reaches further in permeable
//! stone (sandstone deeper than granite, granite deeper than marble).
//!
//! The paper's weathered volume "gets smaller during dry cycles": in a dry
//! season a moist voxel whose pressure has fallen below `dry_threshold`
//! dries out (its water counts as evaporated in place, its dissolved load
//! recrystallizes in its pores).

use super::active::prefetch;
use super::context::StepContext;
use super::environment::Params;
use super::lattice::{Lattice, NONE};
use super::state::{Medium, State, Zone};
use rayon::prelude::*;

/// Where the front may reuse what it found in an earlier sub-step: in a
/// dry season, every wet neighbour of a dry voxel outside `busy_bits` has
/// p = 0, so its advance per sub-step is gravity's alone and depends only on
/// which neighbours are wet; `cache` keeps it (NaN: not known), and whoever
/// changes a voxel's wetness sets its neighbours' entries to NaN
/// ([`super::active::Active::apply`]).
pub struct Still<'a> {
    pub(crate) busy_bits: &'a [u64],
    pub(crate) words: usize,
    pub(crate) cache: &'a mut [f64],
}

/// The fixed factors of the front's speed across the links of the dry
/// voxels of one slab that the front has visited, filled on a voxel's first
/// visit. For link k from dry b to a, of length L, with K_ab the harmonic
/// mean permeability:
///
///   α_k = (K_ab/η) p_ref / L²   (1/s),   β_k = (K_ab/η) ρ |g| (up · e) / L   (1/s),
///
/// so that the front's speed across the link, in links per second times the
/// porosity, is α_k p_a − β_k = (v · e) / L. The walk then reads one pair per
/// link, in the order it visits them, instead of the neighbours' centres and
/// permeabilities and the link's length. A cache: built empty with every
/// run, it holds nothing a checkpoint needs.
#[derive(Clone, Debug, Default)]
pub struct LinkFactors {
    /// Per local voxel: where its links start in `factors` ([`NONE`]: not
    /// filled yet).
    slot: Vec<u32>,
    /// (α_k, β_k) per link, a voxel's links in CSR order.
    factors: Vec<(f64, f64)>,
}

impl LinkFactors {
    /// Empty, for a slab of `per` voxels.
    pub fn new(per: usize) -> LinkFactors {
        LinkFactors {
            slot: vec![NONE; per],
            factors: Vec::new(),
        }
    }

    /// Where the links of dry voxel b (local index l) start in `factors`,
    /// filling them on first use.
    fn of(&mut self, lat: &Lattice, med: &Medium, params: &Params, l: usize, b: usize) -> usize {
        if self.slot[l] == NONE {
            // A slab's links number below u32::MAX (the lattice's CSR is u32).
            self.slot[l] = self.factors.len() as u32;
            for k in lat.links(b) {
                let a = lat.link_to[k] as usize;
                let len = lat.link_len[k].max(f64::MIN_POSITIVE);
                let e = (lat.center[b] - lat.center[a]) / len;
                let (ka, kb) = (med.permeability[a], med.permeability[b]);
                let perm = if ka + kb > 0.0 {
                    2.0 * ka * kb / (ka + kb)
                } else {
                    0.0
                };
                let k_eta = perm / params.viscosity;
                self.factors.push((
                    k_eta * params.reference_pressure / len / len,
                    k_eta * params.water_density * params.gravity * med.up.dot(e) / len,
                ));
            }
        }
        self.slot[l] as usize
    }
}

/// Advances the front for `dt` seconds: new progress and wet flags of the
/// dry voxels `visit` holds (a dry voxel with no wet neighbour does not
/// move). Returns the voxels that turned moist, in increasing order.
pub fn advance(
    cx: StepContext,
    params: &Params,
    still: Option<Still>,
    factors: &mut [LinkFactors],
    state: &mut State,
    dt: f64,
) -> Vec<u32> {
    let (lat, med, zones, visit) = cx.parts();
    let p: &[f64] = &state.pressure;
    let front: &mut [f64] = &mut state.front;
    let wet: &mut [u8] = &mut state.wet;
    let per = lat.per_slab;
    let (busy, words, cache): (&[u64], usize, &mut [f64]) = match still {
        Some(st) => (st.busy_bits, st.words, st.cache),
        None => (&[], 0, &mut []),
    };
    let cached = words > 0;
    let mut none: Vec<&mut [f64]> = Vec::new();
    let caches: Vec<&mut [f64]> = if cached {
        cache.chunks_mut(per).collect()
    } else {
        none.resize_with(lat.slabs, || &mut []);
        none
    };
    let parts: Vec<Vec<u32>> = front
        .par_chunks_mut(per)
        .zip(wet.par_chunks_mut(per))
        .zip(caches.into_par_iter())
        .zip(factors.par_iter_mut())
        .enumerate()
        .map(|(s, (((fr, we), cache), fac))| {
            let mut moved = Vec::new();
            visit.each_ahead(s, per, |l, ahead| {
                // Only a dry voxel walks its links: fetch those of the dry
                // voxel ahead, and its factors if it has them.
                let c = s * per + ahead;
                if zones[c] == Zone::Dry {
                    prefetch(&lat.link_to, lat.link_start[c] as usize);
                    if let Some(&slot) = fac.slot.get(ahead).filter(|&&f| f != NONE) {
                        let f = slot as usize;
                        prefetch(&fac.factors, f);
                        prefetch(&fac.factors, f + 4);
                        prefetch(&fac.factors, f + 8);
                    }
                }
                let b = s * per + l;
                if zones[b] != Zone::Dry {
                    return;
                }
                let reuse = cached && busy[s * words + l / 64] >> (l % 64) & 1 == 0;
                if reuse && !cache[l].is_nan() {
                    let best = cache[l];
                    fr[l] += best.min(1.0);
                    if fr[l] >= 1.0 {
                        fr[l] = 0.0;
                        we[l] = 1;
                        moved.push(b as u32);
                    }
                    return;
                }
                let mut best = 0.0f64;
                let start = fac.of(lat, med, params, l, b);
                // Links crossed per second times φ_b, to links per sub-step.
                let per_phi = dt / med.porosity[b].max(1e-4);
                let links = lat.links(b);
                for (k, &(alpha, beta)) in links.zip(&fac.factors[start..]) {
                    let a = lat.link_to[k] as usize;
                    if !matches!(zones[a], Zone::Moist | Zone::Surface) {
                        continue;
                    }
                    // (v · e) / L = (K/η)(p_ref p_a / L − ρ |g| up · e) / L.
                    best = best.max((alpha * p[a] - beta) * per_phi);
                }
                if reuse {
                    cache[l] = best;
                }
                fr[l] += best.min(1.0);
                if fr[l] >= 1.0 {
                    fr[l] = 0.0;
                    we[l] = 1;
                    moved.push(b as u32);
                }
            });
            moved
        })
        .collect();
    parts.concat()
}
