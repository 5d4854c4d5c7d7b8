//! Trilinear sampling of a tree, in index or world space.
//!
//! Voxel values sit at integer index coordinates; a point between them gets
//! the trilinear blend of its eight neighbours (OpenVDB's `BoxSampler`).

use super::transform::Transform;
use super::tree::Tree;
use super::value::VoxelValue;

/// Trilinear interpolation at a continuous index-space position. Voxels that
/// store nothing contribute the background value.
pub fn sample_index<T: VoxelValue>(tree: &Tree<T>, p: [f64; 3]) -> T {
    let base = [p[0].floor(), p[1].floor(), p[2].floor()];
    let f = [
        (p[0] - base[0]) as f32,
        (p[1] - base[1]) as f32,
        (p[2] - base[2]) as f32,
    ];
    let b = [base[0] as i32, base[1] as i32, base[2] as i32];
    let v = |di: i32, dj: i32, dk: i32| tree.get([b[0] + di, b[1] + dj, b[2] + dk]);
    let x00 = T::lerp(v(0, 0, 0), v(1, 0, 0), f[0]);
    let x10 = T::lerp(v(0, 1, 0), v(1, 1, 0), f[0]);
    let x01 = T::lerp(v(0, 0, 1), v(1, 0, 1), f[0]);
    let x11 = T::lerp(v(0, 1, 1), v(1, 1, 1), f[0]);
    let y0 = T::lerp(x00, x10, f[1]);
    let y1 = T::lerp(x01, x11, f[1]);
    T::lerp(y0, y1, f[2])
}

/// Trilinear interpolation at a world-space position.
pub fn sample_world<T: VoxelValue>(tree: &Tree<T>, transform: &Transform, p: [f64; 3]) -> T {
    sample_index(tree, transform.world_to_index(p))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trilinear_reproduces_a_linear_field() {
        // f(i, j, k) = 1 + 2i - 3j + 0.5k is reproduced exactly by trilinear blending.
        let mut t = Tree::new(0.0f32);
        for i in -2..3 {
            for j in -2..3 {
                for k in -2..3 {
                    t.set(
                        [i, j, k],
                        1.0 + 2.0 * i as f32 - 3.0 * j as f32 + 0.5 * k as f32,
                    );
                }
            }
        }
        for p in [[0.25, -0.5, 0.75], [-1.5, 1.25, -0.125], [1.0, 1.0, 1.0]] {
            let want = 1.0 + 2.0 * p[0] - 3.0 * p[1] + 0.5 * p[2];
            let got = sample_index(&t, p) as f64;
            assert!((got - want).abs() < 1e-5, "{p:?}: {got} vs {want}");
        }
    }

    #[test]
    fn background_blends_at_the_edge_and_world_space_maps() {
        let mut t = Tree::new(10.0f32);
        t.set([0, 0, 0], 0.0);
        assert_eq!(sample_index(&t, [0.5, 0.0, 0.0]), 5.0);
        let xf = Transform::new(0.5, [1.0, 0.0, 0.0]);
        // World x = 1.25 is index 0.5.
        assert_eq!(sample_world(&t, &xf, [1.25, 0.0, 0.0]), 5.0);
        let mut v = Tree::new([0.0f32; 3]);
        v.set([0, 0, 0], [2.0, 4.0, 6.0]);
        assert_eq!(sample_index(&v, [0.0, 0.0, 0.5]), [1.0, 2.0, 3.0]);
    }
}
