//! Throughput of the simulation's moisture and transport kernels, and of a
//! whole step, on a flat plate of m × m slabs of n³ voxels of marble.
//!
//!     cargo run --release --example weather_kernels -- [m] [n] [steps]
//!
//! Prints voxel updates per second of one moisture sub-step, one transport
//! sub-step (all species), the two fused in one pass as a step runs them
//! (`transport::coupled_substep`), and one whole step (4 sub-steps and the
//! rest), and the bytes each kernel streams per voxel (links: 4-byte index +
//! 8-byte conductance + 8-byte porosity per link read; fields 8 bytes each).

use glam::DVec3;
use std::time::Instant;
use stoneweather::quarry::{Stone, StoneSpec};
use stoneweather::sim::context::StepContext;
use stoneweather::sim::{reference, transport, Environment, Inputs, Lattice, Params, Simulation};
use stoneweather::slab::{grid::SlabGrids, Slab};

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let m = args.first().copied().unwrap_or(8);
    let n = args.get(1).copied().unwrap_or(16) as u32;
    let steps = args.get(2).copied().unwrap_or(16);
    let size = 0.1 * m as f64;
    let h = size / m as f64;
    let mut slabs = Vec::new();
    let mut quads = Vec::new();
    let id = |a: usize, b: usize| (a * (m + 1) + b) as u32;
    for a in 0..m {
        for b in 0..m {
            slabs.push(Slab::new(std::array::from_fn(|k| {
                DVec3::new(
                    (a + (k & 1)) as f64 * h,
                    (b + ((k >> 1) & 1)) as f64 * h,
                    0.03 * ((k >> 2) & 1) as f64,
                )
            })));
            quads.push([id(a, b), id(a + 1, b), id(a + 1, b + 1), id(a, b + 1)]);
        }
    }
    let grids = SlabGrids::new(slabs, &quads, n, n);
    let t0 = Instant::now();
    let lattice = Lattice::new(&grids);
    let setup = t0.elapsed().as_secs_f64();
    let density = stoneweather::slab::density::density(&grids, |p| p.z - 0.02);
    let wet: Vec<Vec<f32>> = density
        .iter()
        .map(|d| {
            d.iter()
                .map(|&v| if v > 0.0 && v < 1.0 { 1.0 } else { 0.0 })
                .collect()
        })
        .collect();
    let stone = Stone::new(&StoneSpec::preset("marble").expect("preset"), 1);
    let inputs = Inputs {
        density: &density,
        wetness: Some(&wet),
        deposit: Some(&wet),
        salt: None,
        masks: [None; 6],
        stone: &stone,
        up: DVec3::Z,
    };
    let mut sim =
        Simulation::new(lattice, &inputs, Params::new(Environment::Urban), 1).expect("simulation");
    let voxels = sim.lattice.len() as f64;
    let links = sim.lattice.link_to.len() as f64 / voxels;
    // Warm up so the front has moved and voxels are moist.
    sim.run(4);
    let zones = sim.state.zones(&sim.lattice);
    let (_, dt, kappa, diffusivity) = sim.substeps();
    let every: Vec<usize> = (0..sim.medium.species_count()).collect();
    let cx = StepContext::every_voxel(&sim.lattice, &sim.medium, &zones);
    let reps = 10;
    let t = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(reference::moisture_substep(
            cx,
            &sim.state.pressure,
            kappa,
            dt,
        ));
    }
    let moist = reps as f64 * voxels / t.elapsed().as_secs_f64();
    let (mut dis, mut sol) = (sim.state.dissolved.clone(), sim.state.solid.clone());
    let t = Instant::now();
    for _ in 0..reps {
        reference::transport_substep(
            cx,
            &sim.state.pressure,
            kappa,
            &diffusivity,
            dt,
            &mut dis,
            &mut sol,
        );
    }
    let trans = reps as f64 * voxels / t.elapsed().as_secs_f64();
    let (mut dis, mut sol) = (sim.state.dissolved.clone(), sim.state.solid.clone());
    let (mut conc, mut next) = (Vec::new(), Vec::new());
    let t = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(transport::coupled_substep(
            cx,
            transport::Substep {
                dt,
                kappa,
                diffusivity: &diffusivity,
                mobile: &every,
            },
            &sim.state.pressure,
            &mut conc,
            &mut next,
            &mut dis,
            &mut sol,
        ));
    }
    let coupled = reps as f64 * voxels / t.elapsed().as_secs_f64();
    let t = Instant::now();
    sim.run(steps as u64);
    let step = steps as f64 * voxels / t.elapsed().as_secs_f64();
    let ns = sim.medium.species_count() as f64;
    let moist_bytes = links * 20.0 + 8.0 * 4.0;
    let trans_bytes = links * 20.0 + 8.0 * (4.0 + 3.0 * ns);
    // Links read once (index, conductance, porosity), p in/out, zones,
    // volume, and per species dissolved in/out, concentration written and read.
    let coupled_bytes = links * 20.0 + 8.0 * 4.0 + 8.0 * 4.0 * ns;
    println!(
        "{} slabs of {n}^3 = {voxels} voxels, {links:.1} links/voxel, {ns} species, lattice setup {setup:.2} s",
        m * m
    );
    println!(
        "moisture sub-step: {:.3e} voxel updates/s (~{:.0} B/voxel, {:.2} GB/s)",
        moist,
        moist_bytes,
        moist * moist_bytes / 1e9
    );
    println!(
        "transport sub-step: {:.3e} voxel updates/s (~{:.0} B/voxel, {:.2} GB/s)",
        trans,
        trans_bytes,
        trans * trans_bytes / 1e9
    );
    println!(
        "moisture + transport in one pass (coupled_substep): {:.3e} voxel updates/s (~{:.0} B/voxel, {:.2} GB/s)",
        coupled,
        coupled_bytes,
        coupled * coupled_bytes / 1e9
    );
    println!("whole step: {step:.3e} voxel steps/s");
}
