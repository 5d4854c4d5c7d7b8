//! The part of the lattice a step has to visit.
//!
//! Water reaches only a thin skin of the stone: on the sphinx-sized bunny
//! (288 slabs of 32³) 46 % of the voxels are air, 49 to 51 % dry stone the
//! front never reaches, and 3 to 5 % surface or moist (`examples/sim_reach.rs`).
//! A voxel whose zone is dry and that has no wet neighbour takes part in no
//! flux, no front advance, no dissolution and no crust: visiting it changes
//! nothing, to the bit. So each step visits only
//!
//! * `visit`: the wet voxels W (moist or surface) and the front F (dry voxels
//!   with a wet link neighbour): moisture, transport, front, dissolution,
//!   drying, crust, deposits and the erosion hazard;
//! * `ever`: the voxels whose time-averaged water may be non-zero (every
//!   voxel that has been wet since the sets were built, and those whose
//!   average was non-zero then): the decay index.
//!
//! The sets are bit sets, one run of 64-bit words per slab, so each slab
//! walks its members in increasing order: sums are taken in the same order
//! as a walk over every voxel, and a step gives the same bytes as one that
//! visits everything. They are kept up to date from the zone changes each
//! stage reports ([`Active::apply`]): a voxel that turns wet or dry changes
//! the wet-neighbour count of its link neighbours, which moves them into or
//! out of the front. [`Active::build`] makes them from the state (at the
//! start of every [`super::Simulation::run`], so a state changed from
//! outside, or resumed from a checkpoint, is always seen whole).

use super::lattice::{Lattice, NONE};
use super::shelter::Shelter;
use super::state::{exposed_mask, exposed_masks, Medium, State, Zone, SALT};
use rayon::prelude::*;

/// Which voxels of each slab a pass visits.
#[derive(Clone, Copy, Debug)]
pub enum Visit<'a> {
    /// Every voxel.
    All,
    /// The set bits of a bit set, `words` words per slab.
    Bits { bits: &'a [u64], words: usize },
}

impl Visit<'_> {
    /// Calls `f` with the local index of every visited voxel of slab `s` (of
    /// `per` voxels), in increasing order.
    #[inline]
    pub fn each(&self, s: usize, per: usize, mut f: impl FnMut(usize)) {
        match *self {
            Visit::All => (0..per).for_each(f),
            Visit::Bits { bits, words } => {
                for (w, &word) in bits[s * words..(s + 1) * words].iter().enumerate() {
                    let mut m = word;
                    while m != 0 {
                        f(w * 64 + m.trailing_zeros() as usize);
                        m &= m - 1;
                    }
                }
            }
        }
    }
}

/// How many visited voxels ahead [`Visit::each_ahead`] looks.
pub const AHEAD: usize = 4;

impl Visit<'_> {
    /// [`Visit::each`], also passing the local index of the visited voxel
    /// [`AHEAD`] places later (the last one near the end), so that a pass can
    /// prefetch what it will read there: the visited voxels of a slab are a
    /// thin sheet scattered through its arrays, and each one's links and
    /// pools are cache misses that prefetching overlaps.
    #[inline]
    pub fn each_ahead(&self, s: usize, per: usize, mut f: impl FnMut(usize, usize)) {
        let mut ring = [0usize; AHEAD];
        let mut seen = 0usize;
        self.each(s, per, |l| {
            if seen >= AHEAD {
                f(ring[seen % AHEAD], l);
            }
            ring[seen % AHEAD] = l;
            seen += 1;
        });
        let last = if seen > 0 {
            ring[(seen - 1) % AHEAD]
        } else {
            0
        };
        for i in seen.saturating_sub(AHEAD)..seen {
            f(ring[i % AHEAD], last);
        }
    }
}

/// Asks the processor to bring `v[i]` into cache (a hint: no effect on the
/// result, nothing if `i` is out of range or the target has no such hint).
#[inline(always)]
pub fn prefetch<T>(v: &[T], i: usize) {
    #[cfg(target_arch = "x86_64")]
    if i < v.len() {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        // SAFETY: a prefetch never faults, and the pointer is in bounds.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(v.as_ptr().add(i) as *const i8) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (v, i);
}

/// A zone change of one voxel (global index, before, after).
pub type Change = (u32, Zone, Zone);

/// The visit sets and the zone and exposure caches they come from.
#[derive(Clone, Debug, Default)]
pub struct Active {
    /// Words per slab.
    pub(crate) words: usize,
    per: usize,
    /// W ∪ F.
    pub(crate) visit: Vec<u64>,
    /// Voxels whose time-averaged water may be non-zero.
    pub(crate) ever: Vec<u64>,
    /// Zone of every voxel (as [`State::zones`] would give).
    pub(crate) zones: Vec<Zone>,
    /// Exposure mask of every voxel ([`exposed_mask`] of the density).
    pub(crate) masks: Vec<u8>,
    /// Wet link neighbours of every voxel.
    nwet: Vec<u16>,
    /// Pairs (b, a) with b = axis neighbour of a but a not an axis neighbour
    /// of b, sorted: with `axis[b]` they list every voxel whose exposure mask
    /// reads b's density.
    reverse_extra: Vec<(u32, u32)>,
    /// Voxels eroded to air in the last step: their pressure is set to 0 at
    /// the start of the next, as for every air voxel.
    pub(crate) to_zero: Vec<u32>,
    /// The slab columns' heights and the rain they let in
    /// ([`super::shelter`]).
    pub(crate) shelter: Shelter,
    /// Moist voxels.
    pub(crate) moist: usize,
    /// The species transport moves ([`mobile_species`]).
    pub(crate) mobile: Vec<usize>,
    /// Every voxel and species is visited (the sweep a step would be
    /// without these sets; for the checks that the sets change nothing).
    pub(crate) sweep: bool,
    /// In a dry season: the moist voxels and their visited neighbours, the
    /// only ones whose pressure or load a sub-step can change (every other
    /// pressure is 0). Rebuilt by [`Active::mark_busy`].
    pub(crate) busy: Vec<u64>,
    /// Per voxel: the front's advance per sub-step when every wet neighbour
    /// has p = 0 (gravity alone), or NaN when not known; kept until a
    /// neighbour turns wet or dry ([`super::front::advance`]).
    pub(crate) still_advance: Vec<f64>,
    /// Per slab: the front's fixed link factors ([`super::front::LinkFactors`]).
    pub(crate) front_factors: Vec<super::front::LinkFactors>,
}

/// The species whose dissolved pool may be non-zero: those that dissolve
/// (rate > 0), salt (which the environment brings in solution), and any
/// with dissolved mass now. The others (graphite, soot) stay at +0 in
/// solution, and transport leaves them alone.
pub fn mobile_species(med: &Medium, dissolved: &[f64]) -> Vec<usize> {
    let ns = med.species_count();
    let salt = med.minerals() + SALT;
    (0..ns)
        .filter(|&i| {
            med.species[i].rate > 0.0
                || i == salt
                || dissolved
                    .par_iter()
                    .skip(i)
                    .step_by(ns)
                    .any(|d| d.to_bits() != 0)
        })
        .collect()
}

#[inline]
fn wet(z: Zone) -> bool {
    matches!(z, Zone::Moist | Zone::Surface)
}

#[inline]
fn set(bits: &mut [u64], words: usize, per: usize, a: usize, on: bool) {
    let (s, l) = (a / per, a % per);
    let w = s * words + l / 64;
    let m = 1u64 << (l % 64);
    if on {
        bits[w] |= m;
    } else {
        bits[w] &= !m;
    }
}

#[inline]
fn get(bits: &[u64], words: usize, per: usize, a: usize) -> bool {
    let (s, l) = (a / per, a % per);
    bits[s * words + l / 64] >> (l % 64) & 1 != 0
}

impl Active {
    /// The sets of `state` on `lat`. Also sets the pressure of air and dry
    /// voxels to 0, as every step does first.
    ///
    /// With `sweep`, the sets hold every voxel and every species moves.
    pub fn build(lat: &Lattice, med: &Medium, state: &mut State, sweep: bool) -> Active {
        let per = lat.per_slab;
        let words = per.div_ceil(64);
        let mut masks = Vec::new();
        exposed_masks(lat, &state.density, &mut masks);
        let mut zones = Vec::new();
        state.zones_from(&masks, &mut zones);
        let nwet: Vec<u16> = (0..lat.len())
            .into_par_iter()
            .with_min_len(4096)
            .map(|a| {
                lat.links(a)
                    .filter(|&k| wet(zones[lat.link_to[k] as usize]))
                    .count()
                    .min(u16::MAX as usize) as u16
            })
            .collect();
        let mut visit = vec![0u64; lat.slabs * words];
        let mut ever = vec![0u64; lat.slabs * words];
        let mw = &state.mean_water;
        visit
            .par_chunks_mut(words)
            .zip(ever.par_chunks_mut(words))
            .enumerate()
            .for_each(|(s, (v, e))| {
                for l in 0..per {
                    let a = s * per + l;
                    let z = zones[a];
                    let (w, m) = (l / 64, 1u64 << (l % 64));
                    if sweep || wet(z) || (z == Zone::Dry && nwet[a] > 0) {
                        v[w] |= m;
                    }
                    if sweep || wet(z) || mw[a] != 0.0 {
                        e[w] |= m;
                    }
                }
            });
        state
            .pressure
            .par_iter_mut()
            .with_min_len(4096)
            .zip(zones.par_iter())
            .for_each(|(p, z)| {
                if matches!(z, Zone::Dry | Zone::Air) {
                    *p = 0.0;
                }
            });
        let mut reverse_extra: Vec<(u32, u32)> = (0..lat.len())
            .into_par_iter()
            .with_min_len(4096)
            .flat_map_iter(|a| {
                lat.axis[a].iter().filter_map(move |&b| {
                    (b != NONE && !lat.axis[b as usize].contains(&(a as u32)))
                        .then_some((b, a as u32))
                })
            })
            .collect();
        reverse_extra.sort_unstable();
        let moist = zones.par_iter().filter(|&&z| z == Zone::Moist).count();
        let mobile = if sweep {
            (0..med.species_count()).collect()
        } else {
            mobile_species(med, &state.dissolved)
        };
        Active {
            words,
            per,
            visit,
            ever,
            zones,
            masks,
            nwet,
            reverse_extra,
            to_zero: Vec::new(),
            shelter: Shelter::new(lat, &med.density0, &state.density),
            moist,
            mobile,
            sweep,
            busy: vec![0u64; lat.slabs * words],
            still_advance: vec![f64::NAN; lat.len()],
            front_factors: (0..lat.slabs)
                .map(|_| super::front::LinkFactors::new(per))
                .collect(),
        }
    }

    /// The visit set.
    pub fn visit(&self) -> Visit<'_> {
        Visit::Bits {
            bits: &self.visit,
            words: self.words,
        }
    }

    /// The busy set ([`Active::mark_busy`]).
    pub fn busy(&self) -> Visit<'_> {
        Visit::Bits {
            bits: &self.busy,
            words: self.words,
        }
    }

    /// Marks the moist voxels and their visited link neighbours as busy.
    pub fn mark_busy(&mut self, lat: &Lattice) {
        self.busy.fill(0);
        let (words, per) = (self.words, self.per);
        let mut moist = Vec::new();
        for s in 0..lat.slabs {
            moist.clear();
            self.visit().each(s, per, |l| {
                if self.zones[s * per + l] == Zone::Moist {
                    moist.push(s * per + l);
                }
            });
            for &a in &moist {
                set(&mut self.busy, words, per, a, true);
                for k in lat.links(a) {
                    let b = lat.link_to[k] as usize;
                    if get(&self.visit, words, per, b) {
                        set(&mut self.busy, words, per, b, true);
                    }
                }
            }
        }
    }

    /// The decay set.
    pub fn ever(&self) -> Visit<'_> {
        Visit::Bits {
            bits: &self.ever,
            words: self.words,
        }
    }

    /// Records zone changes (in any order; each voxel at most once): the
    /// zones, the wet-neighbour counts and the sets.
    pub fn apply(&mut self, lat: &Lattice, changes: &[Change]) {
        let (words, per) = (self.words, self.per);
        for &(a, before, after) in changes {
            let a = a as usize;
            self.zones[a] = after;
            self.moist =
                self.moist + (after == Zone::Moist) as usize - (before == Zone::Moist) as usize;
            if wet(after) {
                set(&mut self.ever, words, per, a, true);
            }
            self.still_advance[a] = f64::NAN;
            if wet(before) != wet(after) {
                for k in lat.links(a) {
                    let b = lat.link_to[k] as usize;
                    self.still_advance[b] = f64::NAN;
                    if wet(after) {
                        self.nwet[b] = self.nwet[b].saturating_add(1);
                    } else {
                        self.nwet[b] = self.nwet[b].saturating_sub(1);
                    }
                    self.refresh(b);
                }
            }
            self.refresh(a);
        }
    }

    fn refresh(&mut self, a: usize) {
        let z = self.zones[a];
        let on = self.sweep || wet(z) || (z == Zone::Dry && self.nwet[a] > 0);
        set(&mut self.visit, self.words, self.per, a, on);
    }

    /// After erosion: `gone` are the voxels (sorted) whose density fell to
    /// 0 this step. Recomputes the exposure masks and zones of the voxels
    /// that read their density and returns the zone changes, sorted by voxel.
    pub fn eroded(&mut self, lat: &Lattice, state: &State, gone: &[u32]) -> Vec<Change> {
        let mut touched: Vec<u32> = Vec::with_capacity(gone.len() * 7);
        for &b in gone {
            touched.push(b);
            touched.extend(lat.axis[b as usize].iter().copied().filter(|&a| a != NONE));
            let from = self.reverse_extra.partition_point(|&(x, _)| x < b);
            touched.extend(
                self.reverse_extra[from..]
                    .iter()
                    .take_while(|&&(x, _)| x == b)
                    .map(|&(_, a)| a),
            );
        }
        touched.sort_unstable();
        touched.dedup();
        let mut changes = Vec::new();
        for &a in &touched {
            let i = a as usize;
            self.masks[i] = exposed_mask(lat, &state.density, i);
            let d = state.density[i];
            let z = if d.is_nan() || d <= 0.0 {
                Zone::Air
            } else if self.masks[i] != 0 {
                Zone::Surface
            } else if state.wet[i] != 0 {
                Zone::Moist
            } else {
                Zone::Dry
            };
            if z != self.zones[i] {
                changes.push((a, self.zones[i], z));
            }
        }
        self.to_zero.extend_from_slice(gone);
        changes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn visit_walks_set_bits_in_order_per_slab() {
        // Two slabs of 70 voxels: two words each.
        let per: usize = 70;
        let words = per.div_ceil(64);
        let mut bits = vec![0u64; 2 * words];
        for a in [0usize, 5, 63, 64, 69, 70, 71, 139] {
            set(&mut bits, words, per, a, true);
        }
        set(&mut bits, words, per, 5, false);
        let v = Visit::Bits { bits: &bits, words };
        let mut got = Vec::new();
        for s in 0..2 {
            v.each(s, per, |l| got.push(s * per + l));
        }
        assert_eq!(got, vec![0, 63, 64, 69, 70, 71, 139]);
        // The look-ahead sees the same voxels, each with the one AHEAD places
        // on (or the slab's last).
        for extra in [1usize, 2, 3, 10, 20, 40] {
            set(&mut bits, words, per, extra, true);
        }
        let v = Visit::Bits { bits: &bits, words };
        for s in 0..2 {
            let mut list = Vec::new();
            v.each(s, per, |l| list.push(l));
            let want: Vec<(usize, usize)> = (0..list.len())
                .map(|i| (list[i], list[(i + AHEAD).min(list.len() - 1)]))
                .collect();
            let mut pairs = Vec::new();
            v.each_ahead(s, per, |l, next| pairs.push((l, next)));
            assert_eq!(pairs, want, "slab {s}");
        }
        let mut all = 0;
        Visit::All.each(1, per, |_| all += 1);
        assert_eq!(all, per);
    }
}
