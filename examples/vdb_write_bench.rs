//! Times our `.vdb` writer on the grids of an existing file (read once,
//! untimed), for `scripts/bench_vdb_write.sh`.
//!
//!     vdb_write_bench IN.vdb OUT.vdb [RUNS]
//!
//! Writes OUT.vdb RUNS times (default 7) with blosc + active mask at full
//! precision and prints one JSON line: best and median seconds, file bytes.

use std::path::PathBuf;
use std::time::Instant;
use stoneweather::io::vdb::{read_vdb, write_vdb, WriteOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        return Err("usage: vdb_write_bench IN.vdb OUT.vdb [RUNS]".into());
    }
    let input = PathBuf::from(&args[1]);
    let output = PathBuf::from(&args[2]);
    let runs: usize = args.get(3).map(|r| r.parse()).transpose()?.unwrap_or(7);
    let grids: Vec<_> = read_vdb(&input)?.into_iter().map(|g| g.grid).collect();
    let voxels: u64 = grids.iter().map(|g| g.stats().active_voxels).sum();
    let mut times = Vec::new();
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        write_vdb(&output, &grids, &WriteOptions::default())?;
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(|a, b| a.total_cmp(b));
    // Encoding alone (no file system), to tell codec time from IO time.
    let mut enc = Vec::new();
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        let bytes =
            stoneweather::io::vdb::encode(&grids, &WriteOptions::default()).map_err(|e| e.1)?;
        std::hint::black_box(bytes);
        enc.push(t.elapsed().as_secs_f64());
    }
    enc.sort_by(|a, b| a.total_cmp(b));
    let bytes = std::fs::metadata(&output)?.len();
    println!(
        "{{\"writer\": \"stoneweather\", \"active_voxels\": {voxels}, \"runs\": {}, \"best_s\": {:.4}, \"median_s\": {:.4}, \"encode_best_s\": {:.4}, \"bytes\": {bytes}, \"threads\": {}}}",
        times.len(),
        times[0],
        times[times.len() / 2],
        enc[0],
        rayon::current_num_threads()
    );
    Ok(())
}
