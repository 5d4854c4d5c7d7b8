//! Implicit sub-steps of moisture and transport: κ at its physical value,
//! whatever the lattice's spacing (Dorsey et al. 1999, sections 4.3.2 and
//! 4.3.3, stepped as the paper does not say).
//!
//! The explicit sub-step of [`super::transport::coupled_substep`] is stable
//! only for dt κ max_a R_a ≤ 0.9 ([`super::moisture`]); with a few sub-steps
//! a step that bound caps κ, and since R_a grows as 1/h² the cap, and with
//! it the water that reaches the surface, changes with the resolution. Here
//! the sub-step is backward Euler on the moist voxels,
//!
//!   V_a (p_a − p_a⁰) + Σ_b c_ab (p_a − p_b) = 0,   c_ab = κ dt G_ab φ_ab,
//!
//! the surface voxels' pressure (the season's rain) and the dry voxels'
//! (0, the front) held fixed. The matrix is symmetric positive definite;
//! it is solved by conjugate gradients preconditioned by its diagonal
//! (Saad 2003, algorithm 9.1) to a residual of [`TOLERANCE`] of the
//! right-hand side, every sum taken in fixed chunks and then in order, so
//! the result does not depend on the thread count. The water moved through
//! each link is then q_ab = s c_ab (p_a − p_b), exactly −q_ba, and each moist
//! voxel's pressure is p_a⁰ − Σ_b q_ab / (s V_a): water is conserved to
//! round-off whatever the solver's residual.
//!
//! The dissolved load moves by the same q_ab, upwind and implicit: a voxel's
//! load is M_a⁰ plus what flows in, and it leaves with the water at the
//! voxel's new concentration, so what crosses link ab is
//!
//!   F_ab = (M_a⁰ + Σ_in F_ba) q_ab / (W_a + Σ_out q_ab),
//!
//! W_a the voxel's new water volume. Water flows from high pressure to low,
//! so the voxels taken in order of decreasing pressure meet every inflow
//! before they send theirs on: one sweep solves the implicit system
//! exactly, every load stays positive at any Courant number, and each
//! transfer is booked on both sides. Loads that reach a dry voxel stay in
//! its solid, as in the explicit step. Diffusion through the water film
//! follows, implicit too and at the species' physical D_i, on the water
//! the sub-step leaves ([`super::film`]).
//!
//! Departures: the surface voxels are reservoirs at the rain's pressure, so
//! no water is exchanged between two of them (the rain's film along the
//! surface is [`super::runoff`]'s). The front moves by the water the dry
//! voxels take ([`fill`]), not by [`super::front`]'s one voxel per sub-step.

use super::context::StepContext;
use super::lattice::NONE;
use super::state::{WaterBalance, Zone};
use super::transport::{book_water, Substep};
use rayon::prelude::*;

/// Relative residual at which conjugate gradients stop.
pub const TOLERANCE: f64 = 1e-7;
/// Most conjugate-gradient iterations a sub-step takes.
pub const MAX_ITERATIONS: usize = 2000;

/// What a solve did, for the step's debug log and the benchmarks.
#[derive(Clone, Copy, Debug, Default)]
pub struct SolveStats {
    /// Moist voxels solved for.
    pub unknowns: usize,
    /// Conjugate-gradient iterations.
    pub iterations: usize,
    /// Final residual over the right-hand side's norm.
    pub residual: f64,
    /// Seconds building and solving the system, and the rest of the sub-step.
    pub seconds: [f64; 2],
    /// Conjugate-gradient iterations of the film's diffusion
    /// ([`super::film`]).
    pub film_iterations: usize,
}

/// The moist voxels' system: rows in increasing voxel order, each with its
/// diagonal, right-hand side and links to other moist voxels.
struct System {
    voxels: Vec<u32>,
    diag: Vec<f64>,
    rhs: Vec<f64>,
    start: Vec<u32>,
    to: Vec<u32>,
    c: Vec<f64>,
}

/// A row of [`System`] as built: diagonal, right-hand side, links.
type Row = (f64, f64, Vec<(u32, f64)>);

/// Σ x_i y_i, in [`super::film::dots`]' fixed chunks.
fn dot(x: &[f64], y: &[f64]) -> f64 {
    super::film::dots(1, x, y)[0]
}

impl System {
    fn build(cx: StepContext, kc: f64, p: &[f64], local: &mut [u32]) -> System {
        let (lat, med, zones, _) = cx.parts();
        let voxels = visited(cx, |z| z == Zone::Moist);
        for (i, &a) in voxels.iter().enumerate() {
            local[a as usize] = i as u32;
        }
        let rows: Vec<Row> = voxels
            .par_iter()
            .map(|&a| {
                let a = a as usize;
                let (mut diag, mut rhs) = (lat.volume[a], lat.volume[a] * p[a]);
                let mut links = Vec::new();
                for k in lat.links(a) {
                    let b = lat.link_to[k] as usize;
                    let c = kc * lat.link_g[k] * med.link_phi[k];
                    match zones[b] {
                        Zone::Air => continue,
                        Zone::Moist => links.push((local[b], c)),
                        Zone::Surface | Zone::Dry => rhs += c * p[b],
                    }
                    diag += c;
                }
                (diag, rhs, links)
            })
            .collect();
        let mut sys = System {
            voxels,
            diag: Vec::with_capacity(rows.len()),
            rhs: Vec::with_capacity(rows.len()),
            start: vec![0],
            to: Vec::new(),
            c: Vec::new(),
        };
        for (d, r, links) in rows {
            sys.diag.push(d);
            sys.rhs.push(r);
            for (j, c) in links {
                sys.to.push(j);
                sys.c.push(c);
            }
            sys.start.push(sys.to.len() as u32);
        }
        sys
    }

    /// y = A x.
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        y.par_iter_mut().enumerate().for_each(|(i, y)| {
            let (s, e) = (self.start[i] as usize, self.start[i + 1] as usize);
            let off: f64 = (s..e).map(|k| self.c[k] * x[self.to[k] as usize]).sum();
            *y = self.diag[i] * x[i] - off;
        });
    }

    /// Solves A x = rhs from x's values, by Jacobi-preconditioned
    /// conjugate gradients.
    fn solve(&self, x: &mut [f64]) -> SolveStats {
        let n = x.len();
        let mut r = vec![0.0; n];
        self.apply(x, &mut r);
        r.par_iter_mut()
            .zip(&self.rhs)
            .for_each(|(r, &b)| *r = b - *r);
        let norm_b = dot(&self.rhs, &self.rhs).sqrt().max(f64::MIN_POSITIVE);
        let mut z: Vec<f64> = r.iter().zip(&self.diag).map(|(r, d)| r / d).collect();
        let mut d = z.clone();
        let mut rz = dot(&r, &z);
        let mut q = vec![0.0; n];
        let mut stats = SolveStats {
            unknowns: n,
            iterations: 0,
            residual: dot(&r, &r).sqrt() / norm_b,
            seconds: [0.0; 2],
            film_iterations: 0,
        };
        while stats.residual > TOLERANCE && stats.iterations < MAX_ITERATIONS {
            self.apply(&d, &mut q);
            let dq = dot(&d, &q);
            if dq <= 0.0 {
                break;
            }
            let alpha = rz / dq;
            x.par_iter_mut().zip(&d).for_each(|(x, &d)| *x += alpha * d);
            r.par_iter_mut().zip(&q).for_each(|(r, &q)| *r -= alpha * q);
            z.par_iter_mut()
                .zip(r.par_iter().zip(&self.diag))
                .for_each(|(z, (&r, &d))| *z = r / d);
            let rz_new = dot(&r, &z);
            let beta = rz_new / rz;
            rz = rz_new;
            d.par_iter_mut()
                .zip(&z)
                .for_each(|(d, &z)| *d = z + beta * *d);
            stats.iterations += 1;
            stats.residual = dot(&r, &r).sqrt() / norm_b;
        }
        stats
    }
}

/// One implicit sub-step of moisture and transport over the wet voxels of
/// `cx.visit`: the moist voxels' new pressure into `p`, the loads moved in
/// `dissolved` (the wet voxels') and `solid` (the dry voxels'). `local` is
/// scratch of one entry per voxel, all [`NONE`], and left so. Returns the
/// water balance, what the solver did, and the water each dry voxel took
/// (m³, in increasing voxel order) for [`fill`].
pub fn substep(
    cx: StepContext,
    sub: Substep,
    p: &mut [f64],
    local: &mut [u32],
    dissolved: &mut [f64],
    solid: &mut [f64],
) -> (WaterBalance, SolveStats, Vec<(u32, f64)>) {
    let clock = std::time::Instant::now();
    let sys = System::build(cx, sub.kappa * sub.dt, p, local);
    let mut x: Vec<f64> = sys.voxels.iter().map(|&a| p[a as usize]).collect();
    let mut stats = sys.solve(&mut x);
    stats.seconds[0] = clock.elapsed().as_secs_f64();
    let wet = visited(cx, |z| matches!(z, Zone::Moist | Zone::Surface));
    // The solved pressure of the wet voxels: x for the moist ones, the
    // rain's for the surface.
    let zones = cx.zones;
    let wet_x: Vec<f64> = wet
        .iter()
        .map(|&a| match zones[a as usize] {
            Zone::Moist => x[local[a as usize] as usize],
            _ => p[a as usize],
        })
        .collect();
    for (i, &a) in wet.iter().enumerate() {
        local[a as usize] = i as u32;
    }
    let sweep = Sweep {
        cx,
        sub,
        wet: &wet,
        wet_x: &wet_x,
        local,
    };
    let (balance, new_p, mut uptake) = sweep.run(p, dissolved, solid);
    for (a, pn) in new_p {
        p[a as usize] = pn;
    }
    stats.film_iterations = super::film::diffuse(cx, sub, p, &wet, local, dissolved);
    for &a in &wet {
        local[a as usize] = NONE;
    }
    // Each dry voxel's uptake, summed in the sweep's order.
    uptake.sort_by_key(|u| u.0);
    let mut merged: Vec<(u32, f64)> = Vec::with_capacity(uptake.len());
    for (b, q) in uptake {
        match merged.last_mut() {
            Some(last) if last.0 == b => last.1 += q,
            _ => merged.push((b, q)),
        }
    }
    stats.seconds[1] = clock.elapsed().as_secs_f64() - stats.seconds[0];
    (balance, stats, merged)
}

/// The voxels of `cx.visit` whose zone `keep` holds, in increasing order.
fn visited(cx: StepContext, keep: impl Fn(Zone) -> bool) -> Vec<u32> {
    let (lat, _, zones, visit) = cx.parts();
    let per = lat.per_slab;
    let mut out = Vec::new();
    for s in 0..lat.slabs {
        visit.each(s, per, |l| {
            let a = s * per + l;
            if keep(zones[a]) {
                out.push(a as u32);
            }
        });
    }
    out
}

/// The water volume of wet voxel a at pressure p_a, m³.
#[inline]
fn water_at(cx: StepContext, p: &[f64], a: usize) -> f64 {
    cx.med.storage * cx.lat.volume[a] * p[a].max(0.0)
}

/// The sweep over the wet voxels in order of decreasing solved pressure.
struct Sweep<'a> {
    cx: StepContext<'a>,
    sub: Substep<'a>,
    wet: &'a [u32],
    /// The wet voxels' solved pressure.
    wet_x: &'a [f64],
    /// Every wet voxel's index in `wet`.
    local: &'a [u32],
}

/// The water balance, the moist voxels' new pressure, and the water each
/// dry voxel took (m³, in the sweep's order).
type Swept = (WaterBalance, Vec<(u32, f64)>, Vec<(u32, f64)>);

impl Sweep<'_> {
    /// The solved pressure of any voxel a link reaches (dry: 0).
    #[inline]
    fn solved(&self, p: &[f64], b: usize) -> f64 {
        match self.cx.zones[b] {
            Zone::Moist | Zone::Surface => self.wet_x[self.local[b] as usize],
            _ => p[b],
        }
    }

    /// Water through the links, each moist voxel's new pressure, and the
    /// loads upwind: each voxel's load, with what flowed in, leaves with
    /// its water at the new concentration.
    fn run(&self, p: &[f64], dissolved: &mut [f64], solid: &mut [f64]) -> Swept {
        let (lat, med, zones, _) = self.cx.parts();
        let (dt, kappa, mobile) = (self.sub.dt, self.sub.kappa, self.sub.mobile);
        let (ns, nm) = (med.species_count(), mobile.len());
        let s_coef = med.storage;
        let mut order: Vec<(f64, u32)> = self
            .wet
            .iter()
            .zip(self.wet_x)
            .map(|(&a, &x)| (x, a))
            .collect();
        order.sort_unstable_by(|u, v| v.0.total_cmp(&u.0).then(u.1.cmp(&v.1)));
        let mut balance = WaterBalance::default();
        let mut inflow = vec![0.0; self.wet.len() * nm];
        let mut new_p = Vec::new();
        let mut out_links: Vec<(usize, f64)> = Vec::new();
        let mut uptake = Vec::new();
        for &(pa, a) in &order {
            let a = a as usize;
            let za = zones[a];
            let i = self.local[a] as usize;
            // Water through every link of a (out positive), booked once per
            // link: by the moist side, or by a surface voxel toward dry stone.
            out_links.clear();
            let (mut q_out, mut sum) = (0.0, 0.0);
            for k in lat.links(a) {
                let b = lat.link_to[k] as usize;
                let zb = zones[b];
                if zb == Zone::Air || (za == Zone::Surface && zb == Zone::Surface) {
                    continue;
                }
                let q = s_coef
                    * kappa
                    * dt
                    * lat.link_g[k]
                    * med.link_phi[k]
                    * (pa - self.solved(p, b));
                if za == Zone::Moist {
                    sum += q;
                }
                book_water(&mut balance, za, zb, q);
                if q > 0.0 {
                    q_out += q;
                    out_links.push((b, q));
                    if zb == Zone::Dry {
                        uptake.push((b as u32, q));
                    }
                }
            }
            let w_new = if za == Zone::Moist {
                let v = s_coef * lat.volume[a];
                let pn = p[a] - sum / v;
                new_p.push((a as u32, pn));
                v * pn.max(0.0)
            } else {
                water_at(self.cx, p, a)
            };
            let pool = &mut dissolved[a * ns..(a + 1) * ns];
            let held = w_new + q_out;
            for (m, &sp) in mobile.iter().enumerate() {
                let total = pool[sp] + inflow[i * nm + m];
                if held <= 0.0 || total <= 0.0 {
                    pool[sp] = total;
                    continue;
                }
                for &(b, q) in &out_links {
                    let f = total * q / held;
                    if zones[b] == Zone::Dry {
                        solid[b * ns + sp] += f;
                    } else {
                        inflow[self.local[b] as usize * nm + m] += f;
                    }
                }
                pool[sp] = total * w_new / held;
            }
        }
        (balance, new_p, uptake)
    }
}

/// The front after an implicit sub-step, by volume (Green and Ampt 1911:
/// the wetted depth is the water taken in over the porosity): each dry
/// voxel b fills its pores, φ_b ρ_b V_b, with the water `uptake` gave it
/// (m³, by voxel), its progress `front` the share filled. A voxel that
/// fills turns moist at p = 0, and what it took beyond its pores goes on to
/// its dry neighbours in proportion to G φ of the links, and so on until
/// the water is placed. Water that reaches no dry stone (a saturated cage)
/// found no room: it did not go in, and is taken off both the inflow and
/// the front's uptake of the water balance (it runs off), rather than
/// raising the pressure of the last voxel it reached above the rain's.
/// The front's speed is thus the water's, from the same
/// Darcy fluxes as the moisture, however many voxels it crosses in a
/// sub-step. Gravity's part of Darcy's law is left out here. Returns the
/// voxels that turned moist, in increasing order.
pub fn fill(cx: StepContext, uptake: &[(u32, f64)], state: &mut super::state::State) -> Vec<u32> {
    let (lat, med, zones, _) = cx.parts();
    let mut queue: std::collections::BTreeMap<u32, f64> = uptake.iter().copied().collect();
    let mut moved: std::collections::BTreeSet<u32> = std::collections::BTreeSet::new();
    let reject = |w: f64, state: &mut super::state::State| {
        state.water.inflow -= w;
        state.water.front_uptake -= w;
    };
    while let Some((b, w)) = queue.pop_first() {
        let bu = b as usize;
        if moved.contains(&b) {
            reject(w, state);
            continue;
        }
        let pores = med.porosity[bu].max(1e-4) * lat.volume[bu] * state.density[bu].max(0.0);
        let progress = state.front[bu] + w / pores.max(f64::MIN_POSITIVE);
        if progress < 1.0 {
            state.front[bu] = progress;
            continue;
        }
        let excess = (progress - 1.0) * pores;
        state.front[bu] = 0.0;
        state.wet[bu] = 1;
        moved.insert(b);
        if excess <= 0.0 {
            continue;
        }
        let beyond: Vec<(u32, f64)> = lat
            .links(bu)
            .filter_map(|k| {
                let t = lat.link_to[k];
                (zones[t as usize] == Zone::Dry && !moved.contains(&t))
                    .then(|| (t, lat.link_g[k] * med.link_phi[k]))
            })
            .collect();
        let total: f64 = beyond.iter().map(|t| t.1).sum();
        if total <= 0.0 {
            reject(excess, state);
            continue;
        }
        for (t, g) in beyond {
            *queue.entry(t).or_insert(0.0) += excess * g / total;
        }
    }
    moved.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use crate::sim::testutil::Plate;
    use crate::sim::{Environment, Params, Stepping};
    use glam::DVec3;

    /// A plate of `stone`, one slab of t × t columns and n layers over 4 cm,
    /// its top 3.15 cm up, wetter toward +x.
    fn plate(stone: &str, t: u32, n: u32) -> Plate {
        Plate::new(
            stone,
            (1, t, n),
            0.0315,
            (|p: DVec3| 0.3 + 3.0 * p.x, |p: DVec3| p.y * 4.0, |_| 0.0),
        )
    }

    fn params(stepping: Stepping) -> Params {
        let mut p = Params::new(Environment::Industrial);
        p.erosion = false;
        p.stepping = stepping;
        p
    }

    #[test]
    fn water_and_load_are_conserved_and_stay_positive() {
        let plate = plate("sandstone", 6, 12);
        let mut sim = plate.simulation(params(Stepping::Implicit), 1);
        let w0 = sim.moist_water();
        sim.run(11);
        let w = sim.state.water;
        let stored = sim.moist_water() - w0;
        let net = w.inflow - w.evaporation - w.front_uptake - w.dried;
        let err = (stored - net).abs() / w.inflow;
        eprintln!("water: {w:?}, stored {stored:.3e}, balance error {err:.2e}");
        assert!(w.inflow > 0.0 && w.evaporation > 0.0);
        assert!(err < 1e-9, "stored {stored}, net {net}");
        for (name, e) in sim.mass_balance() {
            assert!(e < 1e-9, "{name}: {e:.2e}");
        }
        let low = sim.state.dissolved.iter().fold(0.0f64, |m, &v| m.min(v));
        let high = sim.state.pressure.iter().fold(0.0f64, |m, &v| m.max(v));
        eprintln!("lowest load {low:.2e} kg, highest pressure {high:.4}");
        assert!(low > -1e-18 && high <= 1.0 + 1e-9);
    }

    #[test]
    fn the_same_bytes_on_one_thread_and_two() {
        let plate = plate("limestone", 6, 12);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut sim = plate.simulation(params(Stepping::Implicit), 3);
                sim.run(12);
                sim.state
            })
        };
        assert!(run(1) == run(2));
    }

    /// The water a limestone plate with `n` layers keeps over one wet
    /// season (taken in less evaporated, m³), and what wetted its dry
    /// stone (m³).
    fn intake(stepping: Stepping, n: u32) -> [f64; 2] {
        let plate = plate("limestone", 6, n);
        let mut sim = plate.simulation(params(stepping), 1);
        sim.run(4);
        let w = sim.state.water;
        [w.inflow - w.evaporation, w.front_uptake]
    }

    #[test]
    fn the_implicit_sub_steps_take_kappa_and_d_uncapped() {
        // On 48 layers of 0.8 mm the explicit step's bound caps both;
        // the implicit one takes the medium's values, max_substeps of them.
        let plate = plate("limestone", 6, 48);
        let mut sim = plate.simulation(params(Stepping::Explicit), 1);
        let (_, _, kappa, d) = sim.substeps();
        let physical: Vec<f64> = sim.medium.species.iter().map(|s| s.diffusivity).collect();
        assert!(kappa < 1e-2 * sim.physical_kappa());
        assert!(d.iter().zip(&physical).any(|(d, p)| *d < 0.1 * p), "{d:?}");
        sim.set_stepping(Stepping::Implicit);
        sim.set_max_substeps(2).unwrap();
        let (n, _, kappa, d) = sim.substeps();
        assert_eq!((n, kappa, d), (2, sim.physical_kappa(), physical));
        assert!(sim.set_max_substeps(0).is_err() && sim.set_max_substeps(65).is_err());
    }

    #[test]
    fn the_water_kept_and_the_front_do_not_change_with_the_layers() {
        let [i12, i48] = [12, 48].map(|n| intake(Stepping::Implicit, n));
        let [e12, e48] = [12, 48].map(|n| intake(Stepping::Explicit, n));
        eprintln!(
            "kept, front uptake (m³), 12 and 48 layers: implicit {i12:?}, {i48:?}; \
             explicit {e12:?}, {e48:?}"
        );
        for k in 0..2 {
            assert!((i48[k] / i12[k] - 1.0).abs() < 0.1, "{k}");
            // The explicit step's κ, capped as h², takes in less the finer
            // the layers.
            assert!(e48[k] < 0.5 * e12[k], "{k}");
        }
    }
}
