//! How much of the slab lattice the water reaches, and how long each stage of
//! a `weather` run takes, on a real mesh.
//!
//!     cargo run --release --example sim_reach -- MESH SLABS RES STEPS [EVERY]
//!
//! Prepares the job as `stoneweather weather` does (exposure, cage, density,
//! lattice), then runs STEPS steps and prints, every EVERY steps, the zone
//! counts (air, dry, moist, surface), the voxels ever wetted (time-averaged
//! water > 0) and the seconds per step, and at the end a hash of the state
//! (equal hashes before and after a change to the kernels: the same bytes).
//!
//! With `REPEAT=N` it instead runs the STEPS steps N times from the same
//! prepared state (a checkpoint resumed), printing seconds and hash each time:
//! alternate two builds this way on a noisy machine. With `LAYOUT=1` it runs
//! 2 steps (a wet one) and prints how the visited voxels lie in memory (the
//! share of touched 8-voxel lines they fill) and how many front voxels touch
//! a moist one. `HUGE=0` turns off the huge-page advice ([`stoneweather::alloc`]).
//! `RUST_LOG=stoneweather::sim=debug` logs every step: visited
//! and moist voxels, and the seconds of the moisture-transport pass, of the
//! front, and of the whole step.

use std::path::PathBuf;
use std::time::Instant;
use stoneweather::pipeline::weather::{prepare, Job};
use stoneweather::sim::Zone;

#[global_allocator]
static ALLOC: stoneweather::alloc::HugePages = stoneweather::alloc::HugePages;

fn main() {
    // HUGE=0: ordinary pages (to compare with the huge-page advice).
    if std::env::var("HUGE").is_ok_and(|v| v == "0") {
        stoneweather::alloc::set_huge_pages(false);
    }
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .init();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mesh_path = PathBuf::from(
        args.first()
            .cloned()
            .unwrap_or_else(|| "fixtures/meshes/stanford-bunny.obj".into()),
    );
    let num = |i: usize, d: u64| args.get(i).and_then(|a| a.parse().ok()).unwrap_or(d);
    let slabs = num(1, 281) as u32;
    let res = num(2, 32) as u32;
    let steps = num(3, 16);
    let every = num(4, 4).max(1);
    let mesh = stoneweather::io::read_mesh(&mesh_path).expect("mesh");
    let mut job = Job::new(mesh_path.clone(), "/tmp/sim_reach".into());
    job.slabs = slabs;
    job.resolution = [res, res];
    let t = Instant::now();
    let mut prepared = prepare(&mesh, &mesh_path, &job).expect("prepare");
    println!(
        "prepared in {:.1} s: {:?}",
        t.elapsed().as_secs_f64(),
        prepared.stages
    );
    if std::env::var("LAYOUT").is_ok() {
        prepared.sim.run(2);
        let sim = &prepared.sim;
        let zones = sim.state.zones(&sim.lattice);
        let per = sim.lattice.per_slab;
        let (t, n) = (sim.lattice.tangential as usize, sim.lattice.normal as usize);
        let wet = |z: Zone| matches!(z, Zone::Surface | Zone::Moist);
        let (mut visited, mut lines8, mut spread) = (0usize, 0usize, Vec::new());
        for s in 0..sim.lattice.slabs {
            let base = s * per;
            let vis: Vec<bool> = (0..per)
                .map(|l| {
                    let a = base + l;
                    wet(zones[a])
                        || (zones[a] == Zone::Dry
                            && sim
                                .lattice
                                .links(a)
                                .any(|k| wet(zones[sim.lattice.link_to[k] as usize])))
                })
                .collect();
            visited += vis.iter().filter(|&&v| v).count();
            lines8 += vis.chunks(8).filter(|c| c.iter().any(|&v| v)).count();
            // Layers (k) holding surface voxels, per slab.
            let mut ks: Vec<usize> = (0..per)
                .filter(|&l| zones[base + l] == Zone::Surface)
                .map(|l| l / (t * t))
                .collect();
            ks.sort();
            if let (Some(a), Some(b)) = (ks.first(), ks.last()) {
                spread.push(b - a + 1);
            }
        }
        spread.sort();
        let lat = &sim.lattice;
        let (mut front, mut near_moist) = (0usize, 0usize);
        for a in 0..lat.len() {
            if zones[a] == Zone::Dry && lat.links(a).any(|k| wet(zones[lat.link_to[k] as usize])) {
                front += 1;
                if lat
                    .links(a)
                    .any(|k| zones[lat.link_to[k] as usize] == Zone::Moist)
                {
                    near_moist += 1;
                }
            }
        }
        println!("front {front}, of them next to a moist voxel {near_moist}");
        println!("visited {visited}, 8-voxel lines touched {lines8} (occupancy {:.2}), surface layers per slab: median {} p90 {} of {n}",
            visited as f64 / (8 * lines8) as f64, spread[spread.len() / 2], spread[spread.len() * 9 / 10]);
        return;
    }
    // REPEAT=N: run the STEPS steps N times from the same prepared state
    // (resumed from a checkpoint), for timings on a noisy machine.
    if let Some(times) = std::env::var("REPEAT")
        .ok()
        .and_then(|r| r.parse::<u32>().ok())
    {
        let start = prepared.sim.checkpoint();
        for _ in 0..times {
            prepared.sim.resume(&start).expect("resume");
            let run = Instant::now();
            prepared.sim.run(steps);
            println!(
                "{steps} steps: {:.2} s, state fnv1a {:016x}",
                run.elapsed().as_secs_f64(),
                stoneweather::sim::checkpoint::fnv1a(&prepared.sim.checkpoint())
            );
        }
        return;
    }
    let sim = &mut prepared.sim;
    let n = sim.lattice.len();
    println!("{} slabs, {n} voxels", sim.lattice.slabs);
    let t = Instant::now();
    let mut last = Instant::now();
    let mut stepping = 0.0;
    let mut s = 0;
    while s < steps {
        let chunk = every.min(steps - s);
        let run = Instant::now();
        sim.run(chunk);
        stepping += run.elapsed().as_secs_f64();
        s += chunk;
        {
            let zones = sim.state.zones(&sim.lattice);
            let mut count = [0usize; 4];
            for z in &zones {
                count[match z {
                    Zone::Air => 0,
                    Zone::Dry => 1,
                    Zone::Moist => 2,
                    Zone::Surface => 3,
                }] += 1;
            }
            let ever = sim.state.mean_water.iter().filter(|&&m| m != 0.0).count();
            let pct = |c: usize| 100.0 * c as f64 / n as f64;
            println!(
                "step {s}: air {:.1}% dry {:.1}% moist {:.1}% surface {:.1}% ever-wet {:.1}%; {:.2} s/step",
                pct(count[0]),
                pct(count[1]),
                pct(count[2]),
                pct(count[3]),
                pct(ever),
                last.elapsed().as_secs_f64() / chunk as f64
            );
            last = Instant::now();
        }
    }
    println!(
        "{steps} steps in {:.1} s ({stepping:.2} s stepping), eroded {:.4e} m3",
        t.elapsed().as_secs_f64(),
        sim.state.eroded_volume
    );
    // The state's hash: equal hashes before and after a change to the
    // kernels show that it gives the same bytes.
    println!(
        "state fnv1a {:016x}",
        stoneweather::sim::checkpoint::fnv1a(&sim.checkpoint())
    );
}
