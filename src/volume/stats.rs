//! Statistics of a tree's active values: count, index-space bounding box,
//! per-component minimum and maximum.

use super::tree::Tree;
use super::value::VoxelValue;
use super::Coord;

/// Figures over the active voxels and tiles of a tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Stats {
    /// Active voxels, tiles counted by the voxels they cover.
    pub active_voxels: u64,
    /// Inclusive index-space bounds of the active voxels; `None` when empty.
    pub bbox: Option<(Coord, Coord)>,
    /// Per-component minimum of active values (1 or 3 numbers; empty when
    /// there are none). For Vec3 grids these are component-wise, so the
    /// minimum need not be any one voxel's value.
    pub(crate) min: Vec<f32>,
    /// Per-component maximum, as `min`.
    pub(crate) max: Vec<f32>,
}

impl Stats {
    /// Walks the active voxels and tiles of `tree` once.
    pub fn of<T: VoxelValue>(tree: &Tree<T>) -> Self {
        let mut count = 0u64;
        let mut lo = [i32::MAX; 3];
        let mut hi = [i32::MIN; 3];
        let mut min: Vec<f32> = Vec::new();
        let mut max: Vec<f32> = Vec::new();
        tree.for_each_active(|o, side, v| {
            count += (side as u64).pow(3);
            for a in 0..3 {
                lo[a] = lo[a].min(o[a]);
                hi[a] = hi[a].max(o[a] + (side as i32 - 1));
            }
            let c = v.components();
            if min.is_empty() {
                min = c.to_vec();
                max = c.to_vec();
            } else {
                for (i, x) in c.iter().enumerate() {
                    min[i] = min[i].min(*x);
                    max[i] = max[i].max(*x);
                }
            }
        });
        Stats {
            active_voxels: count,
            bbox: (count > 0).then_some((lo, hi)),
            min,
            max,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_scattered_voxels() {
        let mut t = Tree::new(0.0f32);
        t.set([-5, 2, 9], 3.0);
        t.set([40, -7, 0], -1.5);
        t.set([0, 0, 0], 0.25);
        t.set_value([100, 100, 100], -50.0, false);
        let s = Stats::of(&t);
        assert_eq!(s.active_voxels, 3);
        assert_eq!(s.bbox, Some(([-5, -7, 0], [40, 2, 9])));
        assert_eq!(s.min, vec![-1.5]);
        assert_eq!(s.max, vec![3.0]);
        let e = Stats::of(&Tree::new([0.0f32; 3]));
        assert_eq!((e.active_voxels, e.bbox, e.min.len()), (0, None, 0));
    }
}
