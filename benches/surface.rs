//! Criterion benchmark of the surface extraction (marching tetrahedra) and
//! of the decimation: OpenVDB's level-set sphere of radius 100 voxels (about
//! 750 thousand active voxels, half width 3), and its surface decimated to
//! 10,000 triangles. The comparison against OpenVDB's volumeToMesh on the
//! same grid is scripts/bench_surface.sh.
use criterion::{criterion_group, criterion_main, Criterion};
use stoneweather::mesh::Provenance;
use stoneweather::surface::{decimate, surface_of};
use stoneweather::volume::Grid;

fn bench(c: &mut Criterion) {
    let grid = Grid::level_set_sphere("surface", 10.0, [0.0; 3], 0.1, 3.0);
    let provenance: Provenance =
        stoneweather::mesh::Mesh::from_triangles(Vec::new(), Vec::new()).provenance;
    let mut group = c.benchmark_group("surface_sphere_r100");
    group.sample_size(10);
    group.bench_function("extract", |b| {
        b.iter(|| surface_of(&grid, 0.0, true, &provenance).expect("a surface"))
    });
    let mesh = surface_of(&grid, 0.0, true, &provenance).expect("a surface");
    group.bench_function("decimate_to_10k", |b| b.iter(|| decimate(&mesh, 10_000)));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
