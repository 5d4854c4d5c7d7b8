//! Criterion benchmark of the voxelizer: the Stanford bunny (open scan) at
//! 128 and 256 voxels across, half-width 3. The comparison against OpenVDB at
//! 512 is scripts/bench_voxelize.sh.
use criterion::{criterion_group, criterion_main, Criterion};
use stoneweather::voxelize::{level_set, Options};

fn bunny(c: &mut Criterion) {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/meshes/stanford-bunny.obj");
    let mesh = stoneweather::io::read_mesh(&path).expect("the shared bunny");
    let mut group = c.benchmark_group("voxelize_bunny");
    group.sample_size(10);
    for dim in [128u32, 256] {
        let vs = Options::voxel_size_for_dim(&mesh, dim).expect("bounds");
        let opts = Options {
            voxel_size: vs,
            half_width: 3.0,
            fill_interior: false,
        };
        group.bench_function(format!("dim{dim}"), |b| {
            b.iter(|| level_set(&mesh, &opts).expect("voxelize"))
        });
    }
    group.finish();
}

criterion_group!(benches, bunny);
criterion_main!(benches);
