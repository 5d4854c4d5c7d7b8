//! How a weathering run's results change with the slab resolution: the
//! same cage at several resolutions, the same years, and per square metre of
//! the mesh's surface the recession, the gypsum, carbon and iron crusts.
//!
//!     cargo run --release --example sim_resolution -- MESH STONE ENV INTENSITY YEARS SLABS RES...
//!
//! MESH `column` is the demo's embedded column. ENV is rural, urban or
//! industrial; `GAINS=sulfation=0` sets the job's `--gain`,
//! `STEPPING=implicit` the implicit sub-steps, `MAX_SUBSTEPS=n` the most
//! sub-steps a step takes (the implicit ones take n), `SUBSTEPS=1` prints the
//! sub-steps and the κ and D they take, `TOP_IRON=1` the iron oxide in the
//! stone at the start and the voxels with the most iron crust at the end. Prints one line per resolution and, last, each quantity's
//! change from the first resolution to each other.

use std::path::PathBuf;
use std::time::Instant;
use stoneweather::pipeline::weather::{prepare, Job};

fn main() {
    if let Ok(filter) = std::env::var("RUST_LOG") {
        tracing_subscriber::fmt()
            .with_env_filter(tracing_subscriber::EnvFilter::new(filter))
            .with_writer(std::io::stderr)
            .init();
    }
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 7 {
        eprintln!("usage: sim_resolution MESH STONE ENV INTENSITY YEARS SLABS RES...");
        std::process::exit(2);
    }
    let (mesh, label) = if args[0] == "column" {
        let label = PathBuf::from("<embedded demo>/column.obj");
        let m = stoneweather::io::obj::parse(stoneweather::pipeline::demo::DEMO_OBJ, &label)
            .expect("the demo column");
        (m, label)
    } else {
        let path = PathBuf::from(&args[0]);
        (stoneweather::io::read_mesh(&path).expect("mesh"), path)
    };
    let env = match args[2].as_str() {
        "rural" => stoneweather::sim::Environment::Rural,
        "urban" => stoneweather::sim::Environment::Urban,
        _ => stoneweather::sim::Environment::Industrial,
    };
    let intensity: f64 = args[3].parse().expect("intensity");
    let years: f64 = args[4].parse().expect("years");
    let slabs: u32 = args[5].parse().expect("slabs");
    let area = mesh.surface_area();
    let mut rows: Vec<(u32, [f64; 4])> = Vec::new();
    for r in &args[6..] {
        let res: u32 = r.parse().expect("resolution");
        let mut job = Job::new(label.clone(), "/tmp/sim_resolution".into());
        job.stone = args[1].clone();
        job.environment = env;
        job.intensity = intensity;
        job.slabs = slabs;
        job.resolution = [res, res];
        if let Ok(g) = std::env::var("GAINS") {
            job.gains = stoneweather::sim::Gains::parse(&g).expect("GAINS");
        }
        let t = Instant::now();
        let mut p = prepare(&mesh, &label, &job).expect("prepare");
        if std::env::var("STEPPING").as_deref() == Ok("implicit") {
            p.sim.set_stepping(stoneweather::sim::Stepping::Implicit);
        }
        if let Ok(n) = std::env::var("MAX_SUBSTEPS") {
            let n = n.parse().expect("MAX_SUBSTEPS");
            p.sim.set_max_substeps(n).expect("MAX_SUBSTEPS");
        }
        let steps = p.sim.steps_for(years);
        if std::env::var("TOP_IRON").is_ok() {
            let sim = &p.sim;
            let ns = sim.medium.species_count();
            if let Some(i) = sim
                .medium
                .species
                .iter()
                .position(|s| s.name == "iron_oxide")
            {
                let solid: f64 = sim.state.solid.iter().skip(i).step_by(ns).sum();
                eprintln!("res {res}: iron oxide in the stone at the start {solid:.4e} kg");
            }
        }
        if std::env::var("SUBSTEPS").is_ok() {
            let (n, dt, kappa, d) = p.sim.substeps();
            eprintln!(
                "res {res}: substeps {n} of {dt:.3e} s, kappa {:.3e} -> {kappa:.3e}, D {d:?}",
                p.sim.physical_kappa()
            );
        }
        p.sim.run(steps);
        let sim = &p.sim;
        let ns = sim.medium.species_count();
        let crust = |name: &str| -> f64 {
            sim.medium
                .species
                .iter()
                .position(|s| s.name == name)
                .map_or(0.0, |i| sim.state.crust.iter().skip(i).step_by(ns).sum())
        };
        let eroded: f64 = sim.eroded().iter().sum();
        if std::env::var("TOP_IRON").is_ok() {
            if let Some(i) = sim
                .medium
                .species
                .iter()
                .position(|s| s.name == "iron_oxide")
            {
                let mut v: Vec<(f64, usize)> = (0..sim.lattice.len())
                    .map(|a| (sim.state.crust[a * ns + i], a))
                    .collect();
                v.sort_by(|x, y| y.0.total_cmp(&x.0));
                let total: f64 = v.iter().map(|x| x.0).sum();
                for (m, a) in &v[..8] {
                    eprintln!(
                        "iron crust {m:.3e} kg ({:.1} %) at voxel {a}, volume {:.2e} m³",
                        100.0 * m / total,
                        sim.lattice.volume[*a]
                    );
                }
            }
        }
        let worst = sim
            .mass_balance()
            .into_iter()
            .fold(
                (String::new(), 0.0f64),
                |w, (n, e)| if e > w.1 { (n, e) } else { w },
            );
        eprintln!(
            "res {res}: worst mass balance {:.1e} ({})",
            worst.1, worst.0
        );
        let row = [
            1e3 * eroded / area,
            crust("gypsum") / area,
            crust("carbon") / area,
            crust("iron_oxide") / area,
        ];
        println!(
            "res {res:>3}: {:>9} voxels, {:6.1} s: recession {:.4e} mm, gypsum {:.4e}, carbon {:.4e}, iron {:.4e} kg/m²",
            sim.lattice.len(),
            t.elapsed().as_secs_f64(),
            row[0],
            row[1],
            row[2],
            row[3]
        );
        rows.push((res, row));
    }
    let (r0, first) = rows[0];
    for (res, row) in &rows[1..] {
        let change: Vec<String> = row
            .iter()
            .zip(first)
            .map(|(v, f)| format!("{:+.1} %", 100.0 * (v / f - 1.0)))
            .collect();
        println!(
            "{r0} -> {res}: recession, gypsum, carbon, iron {}",
            change.join(", ")
        );
    }
}
