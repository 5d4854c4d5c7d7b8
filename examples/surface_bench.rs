//! Times the surface extraction on a grid of an existing file (read once,
//! untimed), for `scripts/bench_surface.sh`.
//!
//!     surface_bench IN.vdb GRID [RUNS]
//!
//! Extracts GRID's zero set RUNS times (default 5) with
//! `stoneweather::surface::extract` (vertices and triangles only, as OpenVDB's
//! volumeToMesh gives them; no normals) and prints one JSON line: best and
//! median seconds, vertices and triangles.

use std::path::PathBuf;
use std::time::Instant;
use stoneweather::io::vdb::read_vdb;
use stoneweather::surface::extract;
use stoneweather::volume::GridData;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        return Err("usage: surface_bench IN.vdb GRID [RUNS]".into());
    }
    let input = PathBuf::from(&args[1]);
    let runs: usize = args.get(3).map(|r| r.parse()).transpose()?.unwrap_or(5);
    let grids: Vec<_> = read_vdb(&input)?.into_iter().map(|g| g.grid).collect();
    let grid = grids
        .iter()
        .find(|g| g.name == args[2])
        .ok_or_else(|| format!("no grid {}", args[2]))?;
    let GridData::Float(tree) = &grid.data else {
        return Err("a surface needs a float grid".into());
    };
    let mut times = Vec::new();
    let mut counts = (0, 0);
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        let mesh = extract(tree, &grid.transform, 0.0);
        times.push(t.elapsed().as_secs_f64());
        counts = (mesh.positions.len(), mesh.triangles.len());
    }
    times.sort_by(|a, b| a.total_cmp(b));
    println!(
        "{{\"mesher\": \"stoneweather marching tetrahedra\", \"threads\": {}, \"runs\": {}, \"best_s\": {:.4}, \"median_s\": {:.4}, \"vertices\": {}, \"triangles\": {}}}",
        rayon::current_num_threads(),
        times.len(),
        times[0],
        times[times.len() / 2],
        counts.0,
        counts.1
    );
    Ok(())
}
