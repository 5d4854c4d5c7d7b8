//! Criterion benchmark of the `.vdb` writer: a level-set sphere of about
//! 4 million active voxels (radius 230 voxels, half width 3), encoded with
//! blosc + active mask (the default) and with zip + active mask.
//! `scripts/bench_vdb_write.sh` compares the same write against pyopenvdb.

use criterion::{criterion_group, criterion_main, Criterion};
use stoneweather::io::vdb::{encode, Codec, WriteOptions};
use stoneweather::volume::Grid;

fn bench(c: &mut Criterion) {
    let grid = Grid::level_set_sphere("surface", 23.0, [0.0; 3], 0.1, 3.0);
    let grids = [grid];
    let mut group = c.benchmark_group("vdb_write_level_set_4M");
    group.sample_size(10);
    group.bench_function("blosc_active_mask", |b| {
        b.iter(|| encode(&grids, &WriteOptions::default()).unwrap().len())
    });
    let zip = WriteOptions {
        codec: Codec::Zip,
        ..WriteOptions::default()
    };
    group.bench_function("zip_active_mask", |b| {
        b.iter(|| encode(&grids, &zip).unwrap().len())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
