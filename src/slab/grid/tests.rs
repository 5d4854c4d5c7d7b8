use super::*;

/// A curved, sheared slab.
fn big() -> Slab {
    let mut c = [DVec3::ZERO; 8];
    for (n, p) in c.iter_mut().enumerate() {
        let (u, v, w) = ((n & 1) as f64, ((n >> 1) & 1) as f64, ((n >> 2) & 1) as f64);
        *p = DVec3::new(
            2.0 * u + 0.5 * v + 0.1 * u * v,
            1.6 * v + 0.2 * u * w,
            0.5 * w + 0.15 * u * v,
        ) + DVec3::new(0.05 * w * v, 0.0, 0.0);
    }
    Slab::new(c)
}

/// `big` cut into m × m slabs over a (m+1)² vertex lattice.
fn split(m: usize) -> (Vec<Slab>, Vec<[u32; 4]>) {
    let s = big();
    let mut slabs = Vec::new();
    let mut quads = Vec::new();
    let id = |a: usize, b: usize| (a * (m + 1) + b) as u32;
    for a in 0..m {
        for b in 0..m {
            let mut c = [DVec3::ZERO; 8];
            for (n, p) in c.iter_mut().enumerate() {
                let u = (a + (n & 1)) as f64 / m as f64;
                let v = (b + ((n >> 1) & 1)) as f64 / m as f64;
                *p = s.point(DVec3::new(u, v, ((n >> 2) & 1) as f64));
            }
            slabs.push(Slab::new(c));
            quads.push([id(a, b), id(a + 1, b), id(a + 1, b + 1), id(a, b + 1)]);
        }
    }
    (slabs, quads)
}

#[test]
fn halo_voxels_map_into_the_neighbours() {
    let n = 6;
    let (slabs, quads) = split(2);
    let g = SlabGrids::new(slabs, &quads, n, 4);
    // Slab 2 is (a, b) = (1, 0), slab 0 is (0, 0), slab 1 is (0, 1), slab 3 is (1, 1).
    assert_eq!(g.resolve(2, [-1, 3, 2]), Some((0, [5, 3, 2])));
    assert_eq!(g.resolve(0, [6, 3, 2]), Some((2, [0, 3, 2])));
    assert_eq!(g.resolve(0, [2, 6, 1]), Some((1, [2, 0, 1])));
    // Across the shared vertex (valence 4) by either route.
    assert_eq!(g.resolve(0, [6, 6, 0]), Some((3, [0, 0, 0])));
    // Beyond the shells and at the open border: nothing.
    assert_eq!(g.resolve(0, [2, 2, 4]), None);
    assert_eq!(g.resolve(0, [-1, 2, 0]), None);
    // A halo voxel sits where the neighbour's voxel does.
    let (b, y) = g.resolve(0, [6, 3, 2]).unwrap();
    let one = SlabGrids::new(vec![big()], &[[0, 1, 2, 3]], 2 * n, 4);
    assert!((g.center(b, y) - one.center(0, [6, 3, 2])).length() < 1e-12);
}

#[test]
fn diffusion_across_slab_boundaries_matches_one_grid() {
    let (n, nn) = (6, 5);
    let (slabs, quads) = split(2);
    let parts = SlabGrids::new(slabs, &quads, n, nn);
    let one = SlabGrids::new(vec![big()], &[[0, 1, 2, 3]], 2 * n, nn);
    let init = |x: DVec3| (-((x - DVec3::new(1.2, 0.8, 0.25)).length_squared()) / 0.1).exp();
    let mut u_one = vec![vec![0.0; one.voxels_per_slab()]];
    for i in 0..2 * n as i32 {
        for j in 0..2 * n as i32 {
            for k in 0..nn as i32 {
                u_one[0][one.linear([i, j, k])] = init(one.center(0, [i, j, k]));
            }
        }
    }
    let mut u_parts = vec![vec![0.0; parts.voxels_per_slab()]; 4];
    for (s, u) in u_parts.iter_mut().enumerate() {
        for i in 0..n as i32 {
            for j in 0..n as i32 {
                for k in 0..nn as i32 {
                    u[parts.linear([i, j, k])] = init(parts.center(s as u32, [i, j, k]));
                }
            }
        }
    }
    let st_one = one.stencils();
    let st_parts = parts.stencils();
    let dt = 2e-4;
    for _ in 0..40 {
        u_one = one.diffuse_step(&st_one, &u_one, dt);
        u_parts = parts.diffuse_step(&st_parts, &u_parts, dt);
    }
    let mut worst: f64 = 0.0;
    let mut changed: f64 = 0.0;
    for a in 0..2 {
        for b in 0..2 {
            let s = a * 2 + b;
            for i in 0..n as i32 {
                for j in 0..n as i32 {
                    for k in 0..nn as i32 {
                        let big_ijk = [a as i32 * n as i32 + i, b as i32 * n as i32 + j, k];
                        let x = u_one[0][one.linear(big_ijk)];
                        let y = u_parts[s][parts.linear([i, j, k])];
                        worst = worst.max((x - y).abs());
                        changed = changed.max((x - init(one.center(0, big_ijk))).abs());
                    }
                }
            }
        }
    }
    eprintln!("seam {worst:e}, largest change {changed:e}");
    assert!(worst < 1e-4, "seam: {worst}");
    assert!(changed > 1e-3, "the field diffused: {changed}");
}
