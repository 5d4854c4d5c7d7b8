//! How far a weathering run's erosion reaches through its cage's depth: per
//! layer of the slabs (k = 0 the innermost, on the cage's inner shell), the
//! stone voxels left below half their density, and the columns eroded
//! through to the inner shell, where the weathered surface meets the fresh
//! stone beyond the cage; and how many stone voxel centres lie inside a
//! second slab as well (where two slabs would weather the same stone).
//!
//!     cargo run --release --example cage_depth -- MESH SLABS RES INTENSITY YEARS [DEPTH]
//!
//! Marble in industrial air, the job's other defaults; `GAINS=erosion=0`
//! sets the job's `--gain`, DEPTH its `--depth`.

use glam::DVec3;
use std::path::PathBuf;
use stoneweather::pipeline::weather::{prepare, Job};
use stoneweather::slab::index::{SlabIndex, INSIDE_EPS};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if !(5..=6).contains(&args.len()) {
        eprintln!("usage: cage_depth MESH SLABS RES INTENSITY YEARS [DEPTH]");
        std::process::exit(2);
    }
    let path = PathBuf::from(&args[0]);
    let mesh = stoneweather::io::read_mesh(&path).expect("mesh");
    let res: u32 = args[2].parse().expect("resolution");
    let mut job = Job::new(path.clone(), "/tmp/cage_depth".into());
    job.slabs = args[1].parse().expect("slabs");
    job.resolution = [res, res];
    job.environment = stoneweather::sim::Environment::Industrial;
    job.intensity = args[3].parse().expect("intensity");
    let years: f64 = args[4].parse().expect("years");
    if let Ok(g) = std::env::var("GAINS") {
        job.gains = stoneweather::sim::Gains::parse(&g).expect("GAINS");
    }
    if let Some(d) = args.get(5) {
        job.depth = stoneweather::pipeline::slabs::parse_length(d).expect("depth");
    }
    let mut p = prepare(&mesh, &path, &job).expect("prepare");
    let steps = p.sim.steps_for(years);
    p.sim.run(steps);
    let (g, lat) = (&p.grids, &p.sim.lattice);
    let eroded = p.sim.eroded();
    let n = res as i32;
    // Density over the fresh stone's, NaN for voxels that held none.
    let ratio = |s: usize, ijk: [i32; 3]| -> f64 {
        let a = lat.index(s, g.linear(ijk));
        let d0 = p.sim.medium.density0[a];
        if d0 <= 0.0 {
            return f64::NAN;
        }
        1.0 - eroded[a] / (d0 * lat.volume[a])
    };
    let mut layers = vec![[0u64; 2]; n as usize];
    for s in 0..g.slabs.len() {
        for j in 0..n {
            for i in 0..n {
                for k in 0..n {
                    let r = ratio(s, [i, j, k]);
                    if r.is_nan() {
                        continue;
                    }
                    layers[k as usize][0] += 1;
                    layers[k as usize][1] += (r < 0.5) as u64;
                }
            }
        }
    }
    for (k, [stone, gone]) in layers.iter().enumerate() {
        println!(
            "layer {k}: {stone} stone voxels, {gone} below half their density ({:.1} %)",
            100.0 * *gone as f64 / (*stone).max(1) as f64
        );
    }
    let index = SlabIndex::new(&g.slabs);
    let (mut centres, mut shared) = (0u64, 0u64);
    for (s, slab) in g.slabs.iter().enumerate() {
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    if ratio(s, [i, j, k]).is_nan() {
                        continue;
                    }
                    centres += 1;
                    let uvw = (DVec3::new(i as f64, j as f64, k as f64) + 0.5) / n as f64;
                    let p = slab.point(uvw);
                    let elsewhere = index.candidates(p).any(|c| {
                        let other = &g.slabs[c as usize];
                        let inv = other.inverse(p);
                        c as usize != s
                            && inv.residual <= 1e-5 * other.size()
                            && inv.inside(INSIDE_EPS)
                    });
                    shared += elsewhere as u64;
                }
            }
        }
    }
    println!("{centres} stone voxel centres, {shared} of them inside a second slab too");
    let t = p.sim.eroded_through();
    println!(
        "{} columns whose inner voxel held stone; {} ({:.1} %) eroded through to the inner shell",
        t.columns,
        t.through.len(),
        100.0 * t.share()
    );
    // The depth below the mesh of the inner voxel of each column eroded
    // through, against the cage's nominal depth: a column whose inner end
    // lies shallower than the depth crosses a feature thinner than it.
    let bvh = stoneweather::mesh::Bvh::new(&mesh);
    let (lo, hi) = mesh.bounds().expect("bounds");
    let nominal = job.depth.meters((hi - lo).length());
    let mut shallow = [0u64; 4];
    for &a in &t.through {
        let d = bvh
            .closest(lat.center[a as usize])
            .map_or(0.0, |h| h.distance);
        shallow[((d / nominal) * 4.0).floor().clamp(0.0, 3.0) as usize] += 1;
    }
    println!(
        "inner voxels eroded through, by depth below the mesh over the cage's {:.1} mm: \
         under 1/4 {}, 1/4-1/2 {}, 1/2-3/4 {}, over 3/4 {}",
        1e3 * nominal,
        shallow[0],
        shallow[1],
        shallow[2],
        shallow[3]
    );
    let area = mesh.surface_area();
    println!(
        "mean recession {:.3} mm",
        1e3 * eroded.iter().sum::<f64>() / area
    );
}
