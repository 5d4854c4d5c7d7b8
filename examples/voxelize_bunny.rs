//! Times `voxelize::level_set` on a mesh (used by scripts/bench_voxelize.sh):
//!   voxelize_bunny MESH DIM                 prints "N voxels in S s, sign stats"
//!   voxelize_bunny MESH DIM --dump P T      writes positions (f64) and indices
//!                                           (u32) for OpenVDB, prints the voxel size
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = std::path::PathBuf::from(
        args.get(1)
            .map(String::as_str)
            .unwrap_or("fixtures/meshes/stanford-bunny.obj"),
    );
    let dim: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(512);
    let mesh = stoneweather::io::read_mesh(&path).unwrap_or_else(|e| panic!("{e}"));
    let vs = stoneweather::voxelize::Options::voxel_size_for_dim(&mesh, dim).expect("bounds");
    if args.get(3).map(String::as_str) == Some("--dump") {
        let p: Vec<u8> = mesh
            .positions
            .iter()
            .flat_map(|v| v.to_array())
            .flat_map(f64::to_le_bytes)
            .collect();
        let t: Vec<u8> = mesh
            .triangles
            .iter()
            .flatten()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        std::fs::write(&args[4], p).expect("write positions");
        std::fs::write(&args[5], t).expect("write triangles");
        println!("{vs}");
        return;
    }
    let t = std::time::Instant::now();
    let ls = stoneweather::voxelize::level_set(
        &mesh,
        &stoneweather::voxelize::Options {
            voxel_size: vs,
            half_width: 3.0,
            fill_interior: false,
        },
    )
    .expect("voxelize");
    println!(
        "{} voxels in {:.3} s, {:?}",
        ls.active_voxels(),
        t.elapsed().as_secs_f64(),
        ls.sign
    );
}
