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
//! * **dissolves the exposed grains**: each mineral i, of share s_i of the
//!   voxel's grain volume, gives the film the volume
//!   Q × s_i × max(v_i, v_f) × gain (the dissolution's gain and its mask),
//!   v_i = m_i (1 − e^{−k_i t_c}) / ρ_i its pace: its saturation m_i
//!   (raised by acid deposition, [`super::state::Medium::new`]) reached as
//!   far as its rate k_i allows in the film's contact time t_c =
//!   [`FILM_CONTACT`]. v_f is the pace of the stone's framework, the fastest
//!   that grains holding at least [`FRAMEWORK`] of the grain volume reach:
//!   grains slower than the framework around them (limestone's quartz and
//!   clay, a marble vein's graphite) are undercut and washed off with it,
//!   in their share, as the insoluble residue of a dissolving limestone is
//!   (Ford and Williams 2007, *Karst Hydrogeology and Geomorphology*: a
//!   limestone surface lowers by the carbonate dissolved over its share of
//!   the rock); faster grains in a slower framework (sandstone's calcite
//!   cement) dissolve at their own pace and out of the framework, which
//!   stays standing, loosened: its density stays and the grains it lost
//!   raise its decay weight ([`super::erosion`]), so a leached sandstone
//!   face recedes by granular erosion. So a surface voxel keeps its
//!   composition as it recedes and never stalls on a residue it cannot
//!   dissolve. The framework's volume washed, with what it held, lowers the
//!   voxel's density by ΔV / (V (1 − φ)). Calcite saturates in seconds,
//!   dolomite in part, quartz and feldspars not at all: marble and
//!   limestone recede where they are washed, a calcite-cemented sandstone
//!   loosens there, granite barely changes.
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
/// The share of a voxel's grain volume that makes the framework holding the
/// other grains (the grains of at least half its volume).
pub const FRAMEWORK: f64 = 0.5;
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

    /// Voxel `a` (`l` in its slab, density `den[l]`) loses `replaced + washed`
    /// m³ of its solid volume (`stone = [replaced, washed]`): its density
    /// drops by that share, and below [`GONE`] of its initial density it is
    /// gone, its pools (solid, dissolved, crust of the slab,
    /// `[voxel × species]`) emptied into `removed`.
    ///
    /// A voxel that goes with stone still to lose passes the rest to the
    /// voxel beneath it in its slab (up to [`super::sulfation::DEPTH`]
    /// voxels), so that the recession per m² does not depend on how thin
    /// the voxels are. `replaced` is calcite a gypsum crust took, from this
    /// voxel or from those beneath it, whose grains have already left their
    /// pools: beneath, only the density follows. `washed` is stone a step's
    /// washing takes beyond what the voxel holds: beneath, it goes with its
    /// pools, in the share of the density lost.
    pub(crate) fn recede(
        &mut self,
        lat: &Lattice,
        med: &Medium,
        (a, l): (usize, usize),
        stone: [f64; 2],
        den: &mut [f64],
        pools: [&mut [f64]; 3],
    ) {
        let ns = med.species_count();
        let per = lat.per_slab;
        let s = a / per;
        let [sol, dis, cr] = pools;
        let total = stone[0] + stone[1];
        if total.is_nan() || total <= 0.0 {
            return;
        }
        let with_pools = stone[1].max(0.0) / total;
        let (mut at, mut left) = (Some(l), total);
        for depth in 0..=super::sulfation::DEPTH {
            let Some(l) = at.filter(|&v| left > 0.0 && den[v] > 0.0) else {
                return;
            };
            let a = s * per + l;
            let solid_volume = lat.volume[a] * (1.0 - med.porosity[a]).max(1e-9);
            let drop = (left / solid_volume).min(den[l]);
            left -= drop * solid_volume;
            if depth > 0 && with_pools > 0.0 {
                // Beneath the voxel the loss began in, washed stone goes
                // with all it holds, in the share of the density lost.
                let share = drop / den[l] * with_pools;
                for pool in [&mut *sol, &mut *dis, &mut *cr] {
                    for (r, v) in self.removed.iter_mut().zip(&mut pool[l * ns..(l + 1) * ns]) {
                        let out = *v * share;
                        *r += out;
                        *v -= out;
                    }
                }
            }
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

/// The film's dissolution of one surface voxel's grains, `pools` its solid
/// minerals (kg), `film` the runoff over it times the dissolution's gain and
/// mask (m³): takes each mineral's share (the module's doc) from `pools`
/// into `washed` and returns the stone volume dissolved or undercut, m³,
/// which is more than the pools held where a step's washing reaches beneath
/// the voxel.
fn wash_grains(
    med: &Medium,
    speed: &[f64],
    film: f64,
    pools: &mut [f64],
    washed: &mut [f64],
) -> f64 {
    let grains = med.grain_volume(pools);
    if grains.is_nan() || grains <= 0.0 || film.is_nan() || film <= 0.0 {
        return 0.0;
    }
    let frame = framework_speed(med, speed, pools, grains);
    let mut volume = 0.0;
    for (i, held) in pools.iter_mut().enumerate() {
        let sp = &med.species[i];
        let share = *held / sp.density / grains;
        let want = film * share * speed[i].max(frame) * sp.density;
        let out = want.min(*held);
        if out > 0.0 {
            *held -= out;
            washed[i] += out;
        }
        // Grains faster than the framework dissolve out of it and leave it
        // standing, loosened (the decay's lost share); the framework and
        // what it holds go as stone.
        if speed[i] <= frame {
            volume += want.max(0.0) / sp.density;
        }
    }
    volume
}

/// The pace of a voxel's framework in the film, v_f (m³ of grains per m³ of
/// runoff): the fastest pace that grains holding at least [`FRAMEWORK`] of
/// the voxel's grain volume reach (each mineral's pace `speed[i]`, its share
/// of the grain volume `pools[i] / ρ_i / grains`).
fn framework_speed(med: &Medium, speed: &[f64], pools: &[f64], grains: f64) -> f64 {
    let share = |i: usize| pools[i] / med.species[i].density / grains;
    let mut frame = 0.0f64;
    for (j, &v) in speed.iter().enumerate().take(pools.len()) {
        if pools[j] <= 0.0 || v <= frame {
            continue;
        }
        let faster: f64 = (0..pools.len())
            .filter(|&i| pools[i] > 0.0 && speed[i] >= v)
            .map(share)
            .sum();
        if faster >= FRAMEWORK {
            frame = v;
        }
    }
    frame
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
    // Each mineral's pace in the film, v_i = m_i (1 − e^{−k_i t_c}) / ρ_i (m³
    // of grains per m³ of runoff).
    let speed: Vec<f64> = med
        .species
        .iter()
        .map(|s| {
            let reach = 1.0 - (-s.rate.max(0.0) * FILM_CONTACT).exp();
            s.saturation.max(0.0) * reach / s.density.max(1e-12)
        })
        .collect();
    let speed = &speed[..];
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
            let mut recede: Vec<(usize, usize, usize, [f64; 2])> = Vec::new();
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
                let mask = med.masks.at(Process::Dissolution, a);
                let pools = &mut sol[l * ns..l * ns + nm];
                let washed = wash_grains(med, speed, q * gain * mask, pools, &mut t.washed);
                if replaced + washed > 0.0 {
                    recede.push((lat.grid_index(a), a, l, [replaced, washed]));
                }
            });
            // The density falls after every voxel is washed, in the grid's
            // order: what a voxel passes to the one beneath it does not
            // depend on which the lattice stores first.
            recede.sort_unstable_by_key(|r| r.0);
            for (_, a, l, volume) in recede {
                t.loss.recede(
                    lat,
                    med,
                    (a, l),
                    volume,
                    den,
                    [&mut *sol, &mut *dis, &mut *cr],
                );
            }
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

#[cfg(test)]
mod tests {
    use crate::sim::testutil::Plate;
    use crate::sim::{Environment, Gains, Params};

    /// What the film alone does to a limestone plate (one slab of 6 × 6
    /// columns, its top at z = 3.05 cm of 4, wetness 1) in two years at
    /// intensity 40, industrial, `layers` voxel layers, the dissolution's
    /// gain `dissolution`, no granular erosion, no sulfation: the recession
    /// (m), the insoluble grains' (quartz, clay) share of the surface
    /// voxels' grain volume at the start and at the end, and the quartz
    /// against the calcite the runoff carried off.
    fn washed(layers: u32, dissolution: f64) -> (f64, [f64; 2], f64) {
        let plate = Plate::new(
            "limestone",
            (1, 6, layers),
            0.0305,
            (|_| 1.0, |_| 0.0, |_| 0.0),
        );
        let mut params = Params::new(Environment::Industrial);
        params.intensity = 40.0;
        params.gains = Gains {
            erosion: 0.0,
            sulfation: 0.0,
            dissolution,
            ..Gains::default()
        };
        let mut sim = plate.simulation(params, 7);
        let find = |n: &str| sim.medium.species.iter().position(|s| s.name == n).unwrap();
        let (calcite, quartz, clay) = (find("calcite"), find("quartz"), find("clay"));
        let insoluble = |sim: &crate::sim::Simulation| {
            let (lat, med, st) = (&sim.lattice, &sim.medium, &sim.state);
            let ns = med.species_count();
            let (mut bad, mut all) = (0.0, 0.0);
            for a in 0..lat.len() {
                if st.density[a] <= 0.0
                    || super::super::state::exposed_faces(lat, &st.density, a) == 0
                {
                    continue;
                }
                let pools = &st.solid[a * ns..(a + 1) * ns];
                all += med.grain_volume(pools);
                bad += pools[quartz] / med.species[quartz].density
                    + pools[clay] / med.species[clay].density;
            }
            bad / all.max(1e-30)
        };
        let start = insoluble(&sim);
        let steps = sim.steps_for(2.0);
        sim.run(steps);
        let recession = sim.eroded().iter().sum::<f64>() / 0.04;
        let ratio = sim.state.washed[quartz] / sim.state.washed[calcite].max(1e-30);
        (recession, [start, insoluble(&sim)], ratio)
    }

    /// The film washes the insoluble grains off with the calcite framework
    /// that held them: the surface keeps its composition, the recession is
    /// the same at 12 and 24 layers, and without the dissolution nothing
    /// recedes.
    #[test]
    fn the_residue_leaves_with_its_framework_at_any_layer_thickness() {
        let (coarse, share, ratio) = washed(12, 1.0);
        let (fine, fine_share, _) = washed(24, 1.0);
        let (none, _, _) = washed(12, 0.0);
        eprintln!(
            "recession {:.3} mm (12 layers), {:.3} mm (24), {none:.1e} without dissolution; \
             insoluble share {:.4} -> {:.4} (12), {:.4} -> {:.4} (24); quartz/calcite washed {ratio:.4}",
            coarse * 1e3,
            fine * 1e3,
            share[0],
            share[1],
            fine_share[0],
            fine_share[1]
        );
        assert!(coarse > 3.4e-3, "more than a 12-layer voxel: {coarse}");
        assert!((fine - coarse).abs() < 0.02 * coarse, "{coarse} vs {fine}");
        assert_eq!(none, 0.0);
        for s in [share, fine_share] {
            assert!(s[1] < 1.5 * s[0], "the residue piles up: {s:?}");
        }
        // The micrite's 2 % quartz against its 93 % calcite, by mass.
        assert!(ratio > 0.01 && ratio < 0.04, "{ratio}");
    }
}
