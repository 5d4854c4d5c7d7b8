use super::context::StepContext;
use super::testutil::*;
use super::*;
use glam::DVec3;

fn wet_plate(stone: &str) -> Plate {
    // Top at z = 0.0295 (inside the third-to-last voxel layer of 12).
    Plate::new(
        stone,
        (2, 6, 12),
        0.0315,
        (
            |p: DVec3| 0.3 + 3.0 * p.x,
            |p: DVec3| p.y * 4.0,
            |p: DVec3| if p.x < 0.1 { 0.8 } else { 0.0 },
        ),
    )
}

#[test]
fn mass_is_conserved_without_erosion() {
    let plate = wet_plate("marble");
    let mut params = Params::new(Environment::Industrial);
    params.erosion = false;
    params.intensity = 50.0;
    let mut sim = plate.simulation(params, 1);
    sim.run(48);
    let t = sim.totals();
    // Something moved: dissolved and crust pools are in use.
    let calcite = &t[0];
    assert!(calcite.crust > 0.0 && calcite.dissolved + calcite.crust > 1e-9 * calcite.solid);
    let salt = t.iter().find(|s| s.name == "salt").unwrap();
    assert!(salt.crust > 0.0, "{salt:?}");
    for (name, err) in sim.mass_balance() {
        eprintln!("conservation {name}: {err:.2e}");
        assert!(err < 1e-6, "{name}: {err}");
    }
}

#[test]
fn storing_the_skin_first_changes_only_the_order_of_sums() {
    let plate = wet_plate("sandstone");
    let mut params = Params::new(Environment::Industrial);
    params.erosion = false;
    params.intensity = 50.0;
    let skin = Lattice::skin_first(&plate.grids, &plate.density);
    // A permutation of each slab's voxels, and not the grid order.
    let per = skin.per_slab;
    for (s, run) in skin.order.chunks(per).enumerate() {
        let mut run: Vec<u32> = run.to_vec();
        run.sort_unstable();
        assert!(run
            .iter()
            .enumerate()
            .all(|(l, &a)| a as usize == s * per + l));
    }
    let moved = skin
        .order
        .iter()
        .enumerate()
        .filter(|&(g, &a)| g != a as usize)
        .count();
    assert!(moved > per, "{moved} voxels moved");
    let mut by_grid = plate.simulation(params, 1);
    let mut by_depth = plate.simulation_on(skin, params, 1);
    // The medium is the same, voxel for voxel.
    let (m, n) = (&by_grid.medium, &by_depth.medium);
    for (g, &at) in by_depth.lattice.order.iter().enumerate() {
        let at = at as usize;
        for (what, x, y) in [
            ("density", &m.density0, &n.density0),
            ("wetness", &m.wetness, &n.wetness),
            ("deposit", &m.deposit, &n.deposit),
            ("salt", &m.salt, &n.salt),
            ("porosity", &m.porosity, &n.porosity),
        ] {
            assert_eq!(x[g].to_bits(), y[at].to_bits(), "{what} of voxel {g}");
        }
        assert_eq!(
            by_grid.lattice.volume[g].to_bits(),
            by_depth.lattice.volume[at].to_bits()
        );
    }
    by_grid.run(24);
    by_depth.run(24);
    let (a, b) = (&by_grid.state, &by_depth.state);
    let order = &by_depth.lattice.order;
    let ns = by_grid.medium.species_count();
    assert!(by_grid.moist_water() > 0.0 && by_grid.totals()[0].crust > 0.0);
    let close = |what: &str, x: &[f64], y: &[f64], width: usize| {
        let scale = x
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(f64::MIN_POSITIVE);
        for (g, &at) in order.iter().enumerate() {
            for i in 0..width {
                let (u, v) = (x[g * width + i], y[at as usize * width + i]);
                assert!(
                    (u - v).abs() <= 1e-9 * scale,
                    "{what} of voxel {g}: {u} vs {v}"
                );
            }
        }
    };
    close("pressure", &a.pressure, &b.pressure, 1);
    close("front", &a.front, &b.front, 1);
    close("dissolved", &a.dissolved, &b.dissolved, ns);
    close("solid", &a.solid, &b.solid, ns);
    close("crust", &a.crust, &b.crust, ns);
    close("mean water", &a.mean_water, &b.mean_water, 1);
    for (g, &at) in order.iter().enumerate() {
        assert_eq!(a.wet[g], b.wet[at as usize], "wet flag of voxel {g}");
        assert_eq!(by_depth.lattice.grid_index(at as usize), g);
    }
    // With erosion, the draws are keyed by grid position: the same events
    // fall on the same voxels in either order.
    params.erosion = true;
    let mut by_grid = plate.simulation(params, 7);
    let mut by_depth =
        plate.simulation_on(Lattice::skin_first(&plate.grids, &plate.density), params, 7);
    by_grid.run(48);
    by_depth.run(48);
    let (e, f) = (by_grid.eroded(), by_depth.eroded());
    let total: f64 = e.iter().sum();
    assert!(total > 0.0, "nothing eroded");
    for (g, &at) in by_depth.lattice.order.iter().enumerate() {
        assert!(
            (e[g] - f[at as usize]).abs() <= 1e-9 * total,
            "eroded at voxel {g}"
        );
    }
}

#[test]
fn water_balances_inflow_evaporation_and_front() {
    let plate = wet_plate("sandstone");
    let mut params = Params::new(Environment::Rural);
    params.erosion = false;
    let mut sim = plate.simulation(params, 1);
    let w0 = sim.moist_water();
    sim.run(11);
    let w = sim.state.water;
    let stored = sim.moist_water() - w0;
    let net = w.inflow - w.evaporation - w.front_uptake - w.dried;
    assert!(w.inflow > 0.0 && w.evaporation > 0.0);
    let err = (stored - net).abs() / w.inflow;
    eprintln!("water: {w:?}, stored {stored:.3e}, balance error {err:.2e}");
    assert!(err < 1e-9, "stored {stored}, net {net}, err {err}");
}

#[test]
fn pure_diffusion_obeys_the_maximum_principle() {
    let plate = wet_plate("granite");
    let mut params = Params::new(Environment::Rural);
    params.erosion = false;
    let sim = plate.simulation(params, 1);
    let lat = &sim.lattice;
    let zones: Vec<Zone> = (0..lat.len())
        .map(|a| match a % 7 {
            0 => Zone::Surface,
            _ => Zone::Moist,
        })
        .collect();
    let mut p: Vec<f64> = (0..lat.len())
        .map(|a| erosion::uniform(9, a as u64, 0) * 0.8 + 0.1)
        .collect();
    let (_, dt, kappa, _) = sim.substeps();
    for _ in 0..50 {
        p = reference::moisture_substep(
            StepContext::every_voxel(lat, &sim.medium, &zones),
            &p,
            kappa,
            dt,
        )
        .0;
    }
    let (lo, hi) = p
        .iter()
        .fold((1.0f64, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
    eprintln!("maximum principle: range [{lo}, {hi}] within [0.1, 0.9]");
    assert!(lo >= 0.1 - 1e-12 && hi <= 0.9 + 1e-12, "{lo} {hi}");
    // And it did smooth: the spread of the moist values shrank.
    let moist: Vec<f64> = (0..lat.len())
        .filter(|&a| zones[a] == Zone::Moist)
        .map(|a| p[a])
        .collect();
    let mean = moist.iter().sum::<f64>() / moist.len() as f64;
    let var = moist.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / moist.len() as f64;
    assert!(var < 0.8 * 0.8 / 12.0 * 0.5, "{var}");
}

/// erfc by Abramowitz and Stegun 7.1.26 (|error| < 1.5e-7).
fn erfc(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.3275911 * x);
    let y = t
        * (0.254829592
            + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))));
    y * (-x * x).exp()
}

#[test]
fn diffusion_into_a_half_space_follows_erfc() {
    // One column of slabs, 40 voxels deep; the top layer held at p = 1.
    let grids = plate_grids(1, 0.02, 0.1, 3, 40);
    let lat = Lattice::new(&grids);
    let density: Vec<Vec<f32>> = vec![vec![1.0; grids.voxels_per_slab()]];
    let stone = crate::quarry::Stone::new(&crate::quarry::StoneSpec::preset("marble").unwrap(), 1);
    let inputs = Inputs {
        density: &density,
        wetness: None,
        deposit: None,
        salt: None,
        masks: [None; 6],
        stone: &stone,
        up: DVec3::Z,
    };
    let mut sim = Simulation::new(lat, &inputs, Params::new(Environment::Rural), 1).unwrap();
    // Uniform porosity so the analytic diffusivity is κφ.
    sim.medium.porosity.iter_mut().for_each(|p| *p = 0.01);
    let lat = &sim.lattice;
    let n: i32 = 40;
    let zones: Vec<Zone> = (0..lat.len())
        .map(|a| {
            if grids.ijk(a % lat.per_slab)[2] == n - 1 {
                Zone::Surface
            } else {
                Zone::Moist
            }
        })
        .collect();
    let mut p: Vec<f64> = zones
        .iter()
        .map(|z| if *z == Zone::Surface { 1.0 } else { 0.0 })
        .collect();
    let h = 0.1 / n as f64;
    let kappa = 1e-6;
    let d = kappa * 0.01;
    let dt = 0.2 * h * h / d;
    let steps = 400;
    for _ in 0..steps {
        p = reference::moisture_substep(
            StepContext::every_voxel(lat, &sim.medium, &zones),
            &p,
            kappa,
            dt,
        )
        .0;
    }
    let t = dt * steps as f64;
    let mut worst = 0.0f64;
    for k in 0..n - 1 {
        let x = (n - 1 - k) as f64 * h;
        let exact = erfc(x / (2.0 * (d * t).sqrt()));
        worst = worst.max((p[grids.linear([1, 1, k])] - exact).abs());
    }
    eprintln!("erfc: max |p - erfc| = {worst:.2e}");
    // The profile reaches well into the column and follows erfc closely.
    let deep = grids.linear([1, 1, n - 10]);
    assert!(p[deep] > 0.2, "{}", p[deep]);
    assert!(worst < 0.01, "max |p - erfc| = {worst}");
}

#[test]
fn the_front_advances_as_the_square_root_of_time() {
    let plate = Plate::new("marble", (1, 3, 40), 0.0395, (|_| 1.0, |_| 0.0, |_| 0.0));
    let mut params = Params::new(Environment::Rural);
    params.erosion = false;
    let mut sim = plate.simulation(params, 1);
    sim.wetting = Wetting::Constant;
    let depth = |sim: &Simulation| {
        let z = sim.state.zones(&sim.lattice);
        (0..40)
            .filter(|&k| z[plate.grids.linear([1, 1, k])] == Zone::Moist)
            .count() as f64
    };
    let mut samples = Vec::new();
    for steps in [10u64, 40, 160] {
        let done = sim.state.step;
        sim.run(steps - done);
        samples.push((steps as f64, depth(&sim)));
    }
    let slope = (samples[2].1 / samples[0].1).ln() / (samples[2].0 / samples[0].0).ln();
    eprintln!("front: {samples:?}, exponent {slope:.3}");
    assert!(samples[0].1 >= 3.0 && samples[2].1 < 39.0, "{samples:?}");
    assert!((slope - 0.5).abs() < 0.12, "depth ~ t^{slope}: {samples:?}");
}

#[test]
fn the_same_seed_gives_the_same_state_on_one_and_two_threads() {
    let plate = wet_plate("limestone");
    let mut params = Params::new(Environment::Urban);
    params.intensity = 300.0;
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim = plate.simulation(params, 5);
            sim.run(20);
            sim.state
        })
    };
    let (a, b) = (run(1), run(2));
    assert!(a.eroded_volume > 0.0);
    assert_eq!(a, b);
}

#[test]
fn visiting_the_wet_skin_equals_sweeping_every_voxel() {
    // Sandstone and marble, with erosion strong enough to make air and move
    // the surface inward, over wet and dry seasons: the visit sets give the
    // same state, to the bit, as sweeps over every voxel and species.
    for (stone, steps) in [("marble", 40), ("sandstone", 24)] {
        let plate = wet_plate(stone);
        let mut params = Params::new(Environment::Industrial);
        params.intensity = 400.0;
        let mut skin = plate.simulation(params, 5);
        let mut sweep = plate.simulation(params, 5);
        skin.run(steps);
        sweep.run_sweeping(steps);
        let air = |s: &Simulation| s.state.density.iter().filter(|&&d| d == 0.0).count();
        assert!(
            air(&skin) > air(&plate.simulation(params, 5)),
            "{stone}: nothing eroded to air"
        );
        assert!(
            skin.state.water.front_uptake > 0.0,
            "{stone}: the front did not move"
        );
        assert_eq!(skin.state, sweep.state, "{stone}");
    }
}

#[test]
fn resuming_a_checkpoint_equals_running_through() {
    let plate = wet_plate("marble");
    let mut params = Params::new(Environment::Industrial);
    params.intensity = 300.0;
    let mut through = plate.simulation(params, 7);
    through.run(12);
    let mut first = plate.simulation(params, 7);
    first.run(5);
    let bytes = first.checkpoint();
    let mut resumed = plate.simulation(params, 7);
    resumed.resume(&bytes).unwrap();
    resumed.run(7);
    assert!(through.state.eroded_volume > 0.0);
    assert_eq!(through.state, resumed.state);
    // Damaged or foreign checkpoints are refused.
    let mut bad = bytes.clone();
    bad[200] ^= 1;
    assert!(resumed.resume(&bad).is_err());
    assert!(resumed.resume(&bytes[..bytes.len() - 1]).is_err());
    let mut newer = bytes.clone();
    newer[8..12].copy_from_slice(&3u32.to_le_bytes());
    assert_eq!(
        checkpoint::decode(
            &newer,
            resumed.lattice.len(),
            resumed.medium.species_count(),
            resumed.key()
        ),
        Err(checkpoint::CheckpointError::Version(3))
    );
    assert_eq!(
        checkpoint::decode(b"not a checkpoint at all, no", 1, 1, 0),
        Err(checkpoint::CheckpointError::Magic)
    );
    // A voxel count that does not match is refused before anything is read.
    let mut huge = bytes.clone();
    huge[16..24].copy_from_slice(&u64::MAX.to_le_bytes());
    assert!(matches!(
        resumed.resume(&huge),
        Err(SimError::Checkpoint(
            checkpoint::CheckpointError::Shape { .. }
        ))
    ));
    let other = plate.simulation(params, 8);
    assert!(matches!(
        other.clone().resume(&bytes),
        Err(SimError::Checkpoint(checkpoint::CheckpointError::Key))
    ));
    // The job text comes back from the header alone, and the state with it.
    let job = "--seed 7\n--intensity 300";
    let with_job = first.checkpoint_of(job);
    assert_eq!(checkpoint::job_text(&with_job).unwrap(), job);
    let mut again = plate.simulation(params, 7);
    again.resume(&with_job).unwrap();
    assert_eq!(again.state, first.state);
    // A version 1 file (no job text: the 4 bytes of its length left out)
    // resumes the same.
    let mut v1 = bytes[..32].to_vec();
    v1.extend_from_slice(&bytes[36..bytes.len() - 8]);
    v1[8..12].copy_from_slice(&1u32.to_le_bytes());
    let sum = checkpoint::fnv1a(&v1);
    v1.extend_from_slice(&sum.to_le_bytes());
    assert_eq!(checkpoint::job_text(&v1).unwrap(), "");
    let mut old = plate.simulation(params, 7);
    old.resume(&v1).unwrap();
    assert_eq!(old.state, first.state);
    // A job text longer than the file is refused, not read past the end.
    let mut long = with_job.clone();
    long[32..36].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(matches!(
        checkpoint::job_text(&long),
        Err(checkpoint::CheckpointError::JobText(_))
    ));
}

#[test]
fn erosion_draws_are_uniform() {
    let n = 20000;
    let mut hi = 0;
    let mut sum = 0.0;
    for a in 0..n {
        let u = erosion::uniform(1, a, 37);
        sum += u;
        if u > 0.99 {
            hi += 1;
        }
    }
    let mean = sum / n as f64;
    assert!((mean - 0.5).abs() < 0.01, "{mean}");
    assert!((100..300).contains(&hi), "{hi}");
}

#[test]
fn wet_voxels_book_the_loads_the_dry_voxels_used_to_compute() {
    // One sub-step of the coupled pass, in which only wet voxels walk their
    // links, against the separate moisture and transport sub-steps, in which
    // every dry voxel at the front walks its own: the pressure, the water
    // balance and the dissolved pools to the bit, and the load left in the
    // dry voxels' solid to round-off, in their own slab and across slabs.
    let plate = wet_plate("marble");
    let mut params = Params::new(Environment::Rural);
    params.erosion = false;
    let mut sim = plate.simulation(params, 1);
    sim.run(2);
    let (lat, med) = (&sim.lattice, &sim.medium);
    let zones = sim.state.zones(lat);
    let (_, dt, kappa, diffusivity) = sim.substeps();
    let p = &sim.state.pressure;
    let cx = StepContext::every_voxel(lat, med, &zones);
    let (p_ref, w_ref) = reference::moisture_substep(cx, p, kappa, dt);
    let (mut dis_ref, mut sol_ref) = (sim.state.dissolved.clone(), sim.state.solid.clone());
    reference::transport_substep(cx, p, kappa, &diffusivity, dt, &mut dis_ref, &mut sol_ref);
    let (mut dis, mut sol) = (sim.state.dissolved.clone(), sim.state.solid.clone());
    let (mut conc, mut next) = (Vec::new(), Vec::new());
    let every: Vec<usize> = (0..med.species_count()).collect();
    let w = transport::coupled_substep(
        cx,
        transport::Substep {
            dt,
            kappa,
            diffusivity: &diffusivity,
            mobile: &every,
        },
        p,
        &mut conc,
        &mut next,
        &mut dis,
        &mut sol,
    );
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&next), bits(&p_ref), "pressure");
    assert_eq!(bits(&dis), bits(&dis_ref), "dissolved");
    assert_eq!(
        [w.inflow, w.evaporation, w.front_uptake].map(f64::to_bits),
        [w_ref.inflow, w_ref.evaporation, w_ref.front_uptake].map(f64::to_bits)
    );
    let ns = med.species_count();
    let per = lat.per_slab;
    let (mut here, mut across) = (0, 0);
    for a in 0..lat.len() {
        for i in 0..ns {
            let (got, want, before) = (
                sol[a * ns + i],
                sol_ref[a * ns + i],
                sim.state.solid[a * ns + i],
            );
            let ulp = f64::EPSILON * before.abs().max(want.abs());
            assert!(
                (got - want).abs() <= 4.0 * ulp,
                "voxel {a} species {i}: {got} against {want}"
            );
            // A load well above round-off, so that a missing one would show.
            if zones[a] == Zone::Dry && (want - before).abs() > 1e3 * ulp {
                let other = lat.links(a).any(|k| {
                    let b = lat.link_to[k] as usize;
                    b / per != a / per && matches!(zones[b], Zone::Moist | Zone::Surface)
                });
                if other {
                    across += 1;
                } else {
                    here += 1;
                }
            }
        }
    }
    assert!(
        here > 0 && across > 0,
        "loads in dry voxels: {here} in-slab, {across} across slabs"
    );
}

/// A column counts as eroded through when the voxel on the cage's inner
/// shell has lost half its density, whatever happened above it; fresh
/// stone counts none.
#[test]
fn eroded_through_counts_the_columns_whose_inner_voxel_lost_half_its_density() {
    let plate = wet_plate("marble");
    let mut sim = plate.simulation(Params::new(Environment::Rural), 1);
    let fresh = sim.eroded_through();
    // 2 × 2 slabs of 6 × 6 columns, every inner voxel in stone.
    assert_eq!(
        fresh,
        ErodedThrough {
            columns: 144,
            through: Vec::new()
        }
    );
    let lat = &sim.lattice;
    let (inner, above) = (lat.index(1, 7), lat.index(1, 7 + 36));
    let fresh_density = sim.medium.density0[inner];
    sim.state.density[above] = 0.0;
    sim.state.density[inner] = 0.51 * fresh_density;
    assert!(sim.eroded_through().through.is_empty());
    sim.state.density[inner] = 0.49 * fresh_density;
    let t = sim.eroded_through();
    assert_eq!((t.columns, &t.through[..]), (144, &[inner as u32][..]));
    assert!((t.share() - 1.0 / 144.0).abs() < 1e-15);
}

/// A run in spans keeps its visit sets from span to span and ends, to the
/// bit, where runs of each span (each building its sets) do; `between` sees
/// every span's end, and its error stops the run there.
#[test]
fn a_run_in_spans_ends_where_runs_of_each_span_do() {
    let plate = wet_plate("marble");
    let mut params = Params::new(Environment::Industrial);
    params.intensity = 50.0;
    let mut each = plate.simulation(params, 1);
    for n in [5, 5, 2] {
        each.run(n);
    }
    let mut spans = plate.simulation(params, 1);
    let mut seen = Vec::new();
    spans
        .run_spans(12, 5, |s| {
            seen.push(s.state.step);
            Ok::<(), ()>(())
        })
        .unwrap();
    assert_eq!(seen, [0, 5, 10, 12]);
    assert!(spans.eroded().iter().sum::<f64>() > 0.0);
    assert!(each.checkpoint() == spans.checkpoint());
    let mut stopped = plate.simulation(params, 1);
    let r = stopped.run_spans(12, 5, |s| match s.state.step {
        0 => Ok(()),
        n => Err(n),
    });
    assert_eq!(r, Err(5));
    assert_eq!(stopped.state.step, 5);
}
