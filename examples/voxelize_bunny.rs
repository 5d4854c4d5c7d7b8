//! Times `voxelize::level_set` on a mesh: `cargo run --release --example
//! voxelize_bunny -- MESH DIM`.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = std::path::PathBuf::from(
        args.get(1)
            .map(String::as_str)
            .unwrap_or("../shared/meshes/stanford-bunny.obj"),
    );
    let dim: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(512);
    let mesh = stoneweather::io::read_mesh(&path).expect("mesh");
    let vs = stoneweather::voxelize::Options::voxel_size_for_dim(&mesh, dim).expect("bounds");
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
