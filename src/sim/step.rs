//! One step of the simulation, phase by phase: the season's surface
//! pressure, the sub-steps of moisture, transport and the front, the
//! chemistry (dissolution, drying, crust, deposits), then decay and
//! erosion.

use super::active::{self, Active};
use super::context::StepContext;
use super::environment::Stepping;
use super::lattice::{Lattice, NONE};
use super::state::{self, Medium, State, Zone};
use super::{
    crust, dissolution, erosion, front, implicit, runoff, sulfation, transport, Params, Scratch,
    Simulation,
};
use rayon::prelude::*;
use std::time::Instant;

/// What every phase of one step reads and no phase changes.
struct Fixed<'a> {
    lat: &'a Lattice,
    med: &'a Medium,
    params: &'a Params,
    /// The season's wetness, 0 (dry) to 1.
    season: f64,
    /// Length of a sub-step, s.
    sub: f64,
    /// The capped κ and D_i of the sub-steps.
    kappa: f64,
    diffusivity: &'a [f64],
}

impl Simulation {
    /// One step with the visit sets built.
    ///
    /// Runs, in order: the surface pressure of the season; `n` sub-steps of
    /// moisture and transport in one pass ([`transport::coupled_substep`])
    /// each followed by the front; dissolution over the active time; drying
    /// in dry seasons; crust; deposits; sulfation; the runoff; decay;
    /// erosion. The exposure masks do
    /// not change before erosion, which updates them where it made air.
    pub(super) fn advance(&mut self) {
        let clock = Instant::now();
        let (n, sub, kappa, diffusivity) = self.substeps();
        let season = self.season(self.state.step);
        let params = self.params;
        let seed = self.seed;
        let Simulation {
            lattice: lat,
            medium: med,
            state: st,
            scratch,
            ..
        } = self;
        let Scratch {
            active: sets,
            next,
            conc,
            omega,
            local,
        } = scratch;
        let Some(sets) = sets.as_mut() else {
            return;
        };
        let f = Fixed {
            lat,
            med,
            params: &params,
            season,
            sub,
            kappa,
            diffusivity: &diffusivity,
        };
        let shelter_clock = Instant::now();
        sets.shelter.refresh(lat, &st.density);
        let in_shelter = shelter_clock.elapsed().as_secs_f64();
        surface_pressure(&f, sets, st);
        // Seconds in the sub-steps' moisture and transport pass and in the
        // front, for the step's debug log.
        let (mut in_pass, mut in_front) = (0.0, 0.0);
        let mut uptake = Vec::new();
        for _ in 0..n {
            let pass = Instant::now();
            uptake.clear();
            let dry = moisture_pass(&f, sets, st, conc, next, local, &mut uptake);
            in_pass += pass.elapsed().as_secs_f64();
            let front_clock = Instant::now();
            if params.stepping == Stepping::Implicit {
                fill_pass(&f, sets, st, &uptake);
            } else {
                front_pass(&f, sets, st, dry);
            }
            in_front += front_clock.elapsed().as_secs_f64();
        }
        let chemistry_clock = Instant::now();
        chemistry(&f, sets, st);
        let in_chemistry = chemistry_clock.elapsed().as_secs_f64();
        let decay_clock = Instant::now();
        decay_and_erosion(&f, seed, sets, st, omega);
        let in_decay = decay_clock.elapsed().as_secs_f64();
        tracing::debug!(
            step = st.step,
            season,
            substeps = n,
            visited = sets
                .visit
                .iter()
                .map(|w| w.count_ones() as u64)
                .sum::<u64>(),
            moist = sets.moist,
            shelter = in_shelter,
            pass = in_pass,
            front = in_front,
            chemistry = in_chemistry,
            decay = in_decay,
            seconds = clock.elapsed().as_secs_f64(),
            "step"
        );
        st.step += 1;
    }
}

/// Sets the surface voxels' pressure to the season's rain on their
/// wetness, and the air the last erosion left to 0.
fn surface_pressure(f: &Fixed, sets: &mut Active, st: &mut State) {
    let Fixed {
        lat,
        med,
        params,
        season,
        ..
    } = *f;
    let per = lat.per_slab;
    // Surface pressure of the season; air left by the last erosion to 0.
    let rain = params.climate.rain;
    {
        let (zones, visit, shelter) = (&sets.zones, sets.visit(), &sets.shelter);
        st.pressure
            .par_chunks_mut(per)
            .enumerate()
            .for_each(|(s, p)| {
                visit.each(s, per, |l| {
                    let a = s * per + l;
                    if zones[a] == Zone::Surface {
                        p[l] = shelter.wetness(lat, med.wetness[a], a) * rain * season;
                    }
                })
            });
    }
    for a in std::mem::take(&mut sets.to_zero) {
        st.pressure[a as usize] = 0.0;
    }
}

/// One sub-step's moisture and transport pass over the wet voxels (or, in a
/// dry season, over the moist ones and their neighbours); returns whether
/// it ran as a dry season's.
fn moisture_pass(
    f: &Fixed,
    sets: &mut Active,
    st: &mut State,
    conc: &mut Vec<f64>,
    next: &mut Vec<f64>,
    local: &mut Vec<u32>,
    uptake: &mut Vec<(u32, f64)>,
) -> bool {
    let Fixed {
        lat,
        med,
        season,
        sub,
        kappa,
        diffusivity,
        ..
    } = *f;
    let per = lat.per_slab;
    // In a dry season only the moist voxels can hold a pressure:
    // the sub-step changes nothing but them and their neighbours
    // (`busy`), and the rest of the front advances by gravity alone.
    // (Marking them costs a walk of their links: worth it while
    // they are few, as on marble, not in a soaked sandstone.)
    let dry = season == 0.0
        && !sets.sweep
        && sets.moist * 8
            < sets
                .visit
                .iter()
                .map(|w| w.count_ones() as usize)
                .sum::<usize>();
    if dry {
        sets.mark_busy(lat);
    }
    let visit = if dry { sets.busy() } else { sets.visit() };
    // In a dry season with no moist voxel every pressure the
    // sub-step reads is 0: no water or solute moves (only the front,
    // by gravity), so the pass would change nothing.
    let still = dry && sets.moist == 0;
    let implicit = f.params.stepping == Stepping::Implicit;
    let cx = StepContext {
        lat,
        med,
        zones: &sets.zones,
        visit,
    };
    let rates = transport::Substep {
        dt: sub,
        kappa,
        diffusivity,
        mobile: &sets.mobile,
    };
    let w = if still {
        state::WaterBalance::default()
    } else if implicit {
        if local.len() != lat.len() {
            *local = vec![NONE; lat.len()];
        }
        let (w, stats, taken) = implicit::substep(
            cx,
            rates,
            &mut st.pressure,
            local,
            &mut st.dissolved,
            &mut st.solid,
        );
        tracing::trace!(
            unknowns = stats.unknowns,
            iterations = stats.iterations,
            residual = stats.residual,
            solve = stats.seconds[0],
            rest = stats.seconds[1],
            film_iterations = stats.film_iterations,
            "implicit sub-step"
        );
        *uptake = taken;
        w
    } else {
        transport::coupled_substep(
            cx,
            rates,
            &st.pressure,
            conc,
            next,
            &mut st.dissolved,
            &mut st.solid,
        )
    };
    if !still && !implicit {
        let fresh = &next[..];
        st.pressure
            .par_chunks_mut(per)
            .enumerate()
            .for_each(|(s, p)| visit.each(s, per, |l| p[l] = fresh[s * per + l]));
    }
    st.water.inflow += w.inflow;
    st.water.evaporation += w.evaporation;
    st.water.front_uptake += w.front_uptake;
    dry
}

/// The front after an implicit sub-step: the dry voxels fill with the
/// water they took ([`implicit::fill`]).
fn fill_pass(f: &Fixed, sets: &mut Active, st: &mut State, uptake: &[(u32, f64)]) {
    if uptake.is_empty() {
        return;
    }
    let moved = implicit::fill(
        StepContext::every_voxel(f.lat, f.med, &sets.zones),
        uptake,
        st,
    );
    turn_moist(f.lat, sets, moved);
}

/// The front's advance over one sub-step (`dry`: in a dry season, the
/// voxels away from the moist ones move by gravity alone).
fn front_pass(f: &Fixed, sets: &mut Active, st: &mut State, dry: bool) {
    let Fixed {
        lat,
        med,
        params,
        sub,
        ..
    } = *f;
    let words = sets.words;
    let visit = active::Visit::Bits {
        bits: &sets.visit,
        words,
    };
    let moved = front::advance(
        StepContext {
            lat,
            med,
            zones: &sets.zones,
            visit,
        },
        params,
        dry.then_some(front::Still {
            busy_bits: &sets.busy,
            words,
            cache: &mut sets.still_advance,
        }),
        &mut sets.front_factors,
        st,
        sub,
    );
    turn_moist(lat, sets, moved);
}

/// Turns the dry voxels `moved` (the front reached them) moist.
fn turn_moist(lat: &Lattice, sets: &mut Active, moved: Vec<u32>) {
    let changes: Vec<active::Change> = moved
        .into_iter()
        .map(|a| (a, Zone::Dry, Zone::Moist))
        .collect();
    sets.apply(lat, &changes);
}

/// Dissolution over the active time, drying in a dry season, the crust,
/// the environment's deposits and sulfation.
fn chemistry(f: &Fixed, sets: &mut Active, st: &mut State) {
    let Fixed {
        lat,
        med,
        params,
        season,
        ..
    } = *f;
    let dt = params.dt();
    let active = dt * params.active_fraction;
    let rates: Vec<f64> = med.species.iter().map(|s| s.rate).collect();
    let cx = StepContext {
        lat,
        med,
        zones: &sets.zones,
        visit: sets.visit(),
    };
    dissolution::step(
        cx,
        &st.pressure,
        &rates,
        active,
        &mut st.dissolved,
        &mut st.solid,
    );
    if season == 0.0 {
        let dried = dry_out(cx, params, st);
        sets.apply(lat, &dried);
    }
    let cx = StepContext {
        lat,
        med,
        zones: &sets.zones,
        visit: sets.visit(),
    };
    crust::evaporate(cx, st);
    crust::deposit(
        cx,
        (&sets.masks, &sets.shelter),
        params.climate.pollution,
        [
            params.intensity * params.gains.salt,
            params.intensity * params.gains.soot,
            params.intensity,
        ],
        season,
        dt,
        st,
    );
    let spalled = sulfation::sulfate(
        cx,
        &sets.masks,
        params.climate.pollution * params.intensity * params.gains.sulfation,
        dt,
        params.erosion,
        st,
    );
    uncover(lat, med, sets, st, &spalled);
}

/// The decay index and, where erosion is on, the erosion events of the
/// step, seeded by `seed`; `omega` is the decay weights' buffer.
fn decay_and_erosion(
    f: &Fixed,
    seed: u64,
    sets: &mut Active,
    st: &mut State,
    omega: &mut Vec<f64>,
) {
    let Fixed {
        lat,
        med,
        params,
        season,
        ..
    } = *f;
    let dt = params.dt();
    let cx = StepContext {
        lat,
        med,
        zones: &sets.zones,
        visit: sets.visit(),
    };
    let washed_away = runoff::wash(cx, params, (&sets.masks, &sets.shelter), season, dt, st);
    uncover(lat, med, sets, st, &washed_away);
    let cx = StepContext {
        lat,
        med,
        zones: &sets.zones,
        visit: sets.visit(),
    };
    erosion::decay(cx.visiting(sets.ever()), params, &sets.masks, st, dt, omega);
    if params.erosion {
        let gone = erosion::erode(cx, params, &sets.masks, seed, st, dt);
        uncover(lat, med, sets, st, &gone);
    }
}

/// Updates the zones and masks around the voxels of `gone` (in increasing
/// order), whose stone is gone.
fn uncover(lat: &Lattice, med: &Medium, sets: &mut Active, st: &mut State, gone: &[u32]) {
    if gone.is_empty() {
        return;
    }
    sets.shelter.lower(lat, &st.density, gone);
    let changes = sets.eroded(lat, st, gone);
    // Moist voxels that erosion uncovered give their water to the air.
    for &(a, before, after) in &changes {
        if before == Zone::Moist && after != Zone::Moist {
            let a = a as usize;
            st.water.evaporation += med.storage * lat.volume[a] * st.pressure[a];
        }
    }
    sets.apply(lat, &changes);
}

/// In a dry season: moist voxels (of `visit`) whose pressure fell below the
/// threshold dry out; their water evaporates in place and their load
/// recrystallizes. Returns their zone changes, in increasing order.
fn dry_out(cx: StepContext, params: &Params, st: &mut State) -> Vec<active::Change> {
    let (lat, med, zones, visit) = cx.parts();
    let ns = med.species_count();
    let per = lat.per_slab;
    let parts: Vec<(f64, Vec<active::Change>)> = st
        .wet
        .par_chunks_mut(per)
        .zip(st.pressure.par_chunks_mut(per))
        .zip(st.solid.par_chunks_mut(per * ns))
        .zip(st.dissolved.par_chunks_mut(per * ns))
        .enumerate()
        .map(|(s, (((wet, p), sol), dis))| {
            let mut dried = 0.0;
            let mut changes = Vec::new();
            visit.each(s, per, |l| {
                let a = s * per + l;
                if zones[a] == Zone::Moist && p[l] < params.dry_threshold {
                    dried += med.storage * lat.volume[a] * p[l];
                    p[l] = 0.0;
                    wet[l] = 0;
                    for i in 0..ns {
                        sol[l * ns + i] += dis[l * ns + i];
                        dis[l * ns + i] = 0.0;
                    }
                    changes.push((a as u32, Zone::Moist, Zone::Dry));
                }
            });
            (dried, changes)
        })
        .collect();
    st.water.dried += parts.iter().map(|p| p.0).sum::<f64>();
    parts.into_iter().flat_map(|p| p.1).collect()
}
