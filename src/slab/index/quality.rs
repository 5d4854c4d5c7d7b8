//! The quality of a cage: the scaled Jacobian of its slabs (inversion) and
//! the pairs of slabs that overlap.

use super::{SlabIndex, OVERLAP_EPS};
use crate::slab::geometry::Slab;
use glam::DVec3;
use rayon::prelude::*;

/// The scaled Jacobian det J / (|J_u| |J_v| |J_w|) of `slab` at `uvw`: 1 for
/// a box, ≤ 0 where the slab is inverted (0 where a column vanishes).
pub fn scaled_jacobian(slab: &Slab, uvw: DVec3) -> f64 {
    let jm = slab.jacobian(uvw);
    let l = jm.col(0).length() * jm.col(1).length() * jm.col(2).length();
    if l > 0.0 {
        jm.determinant() / l
    } else {
        0.0
    }
}

/// The smallest [`scaled_jacobian`] at the voxel centres of a grid of `res`
/// cells per axis.
pub fn min_scaled_jacobian_res(slab: &Slab, res: [u32; 3]) -> f64 {
    let r = res.map(|n| n.max(1));
    let mut m = f64::INFINITY;
    for i in 0..r[0] {
        for j in 0..r[1] {
            for k in 0..r[2] {
                let c = (DVec3::new(i as f64, j as f64, k as f64) + 0.5)
                    / DVec3::new(r[0] as f64, r[1] as f64, r[2] as f64);
                m = m.min(scaled_jacobian(slab, c));
            }
        }
    }
    m
}

/// The smallest [`scaled_jacobian`] over the points (u, v, w) with every
/// coordinate in `coords`, on the lower (w < ½) and the upper half.
pub fn scaled_jacobian_halves(slab: &Slab, coords: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::INFINITY);
    for &u in coords {
        for &v in coords {
            for &w in coords {
                let s = scaled_jacobian(slab, DVec3::new(u, v, w));
                if w < 0.5 {
                    lo = lo.min(s);
                } else {
                    hi = hi.min(s);
                }
            }
        }
    }
    (lo, hi)
}

/// Pairs (a, b), a < b, of slabs where a cell centre of an n³ lattice of one
/// lies inside the other by more than [`OVERLAP_EPS`].
pub fn overlapping_pairs(slabs: &[Slab], index: &SlabIndex, n: u32) -> Vec<(u32, u32)> {
    lattice_overlaps(slabs, index, n, None, None)
}

/// The pairs of [`overlapping_pairs`] that hold a slab with `changed[s]`.
/// The lattice points of the changed slabs are tested against every slab,
/// and those of every other slab whose bounding box meets a changed one's
/// against the changed slabs: a slab that grew can swallow a neighbour's
/// lattice points while none of its own lies in that neighbour, so the
/// changed slabs' lattices alone miss such overlaps.
pub fn overlapping_pairs_around(
    slabs: &[Slab],
    index: &SlabIndex,
    n: u32,
    changed: &[bool],
) -> Vec<(u32, u32)> {
    let mut near = changed.to_vec();
    for (s, _) in changed.iter().enumerate().filter(|&(_, &c)| c) {
        let (lo, hi) = index.boxes[s];
        for b in index.meeting(lo, hi) {
            near[b as usize] = true;
        }
    }
    lattice_overlaps(slabs, index, n, Some(&near), Some(changed))
}

/// Pairs (a, b), a < b, where a cell centre of the n³ lattice of a slab
/// with `from[a]` lies deep inside another b; b is any slab, or when
/// `from` marks a slab without `changed[a]`, only those with `changed[b]`.
fn lattice_overlaps(
    slabs: &[Slab],
    index: &SlabIndex,
    n: u32,
    from: Option<&[bool]>,
    changed: Option<&[bool]>,
) -> Vec<(u32, u32)> {
    let n = n.max(1);
    let mut pairs: Vec<(u32, u32)> = (0..slabs.len())
        .into_par_iter()
        .flat_map_iter(|a| {
            let mut found = Vec::new();
            let rows = if from.is_some_and(|o| !o[a]) { 0 } else { n };
            // A neighbour of the changed slabs is tested against them only:
            // those whose bounding boxes meet its own, since its lattice
            // lies in its box. The same slabs `candidates` would give, less
            // the unchanged ones, without testing every slab of the cell.
            let against: Option<Vec<u32>> = match changed.filter(|c| !c[a]) {
                Some(c) if rows > 0 => {
                    let (lo, hi) = index.boxes[a];
                    Some(
                        index
                            .meeting(lo, hi)
                            .into_iter()
                            .filter(|&b| c[b as usize])
                            .collect(),
                    )
                }
                _ => None,
            };
            for i in 0..rows {
                for j in 0..n {
                    for k in 0..n {
                        let c = (DVec3::new(i as f64, j as f64, k as f64) + 0.5) / n as f64;
                        let p = slabs[a].point(c);
                        let mut test = |b: u32| {
                            if b as usize == a || found.contains(&b) {
                                return;
                            }
                            let sb = &slabs[b as usize];
                            let inv = sb.inverse(p);
                            let deep = inv.uvw.min_element() > OVERLAP_EPS
                                && inv.uvw.max_element() < 1.0 - OVERLAP_EPS;
                            if deep && inv.residual <= 1e-5 * sb.size() {
                                found.push(b);
                            }
                        };
                        match &against {
                            Some(list) => list
                                .iter()
                                .filter(|&&b| index.may_hold(b, p))
                                .for_each(|&b| test(b)),
                            None => index.candidates(p).for_each(test),
                        }
                    }
                }
            }
            found
                .into_iter()
                .map(move |b| ((a as u32).min(b), (a as u32).max(b)))
        })
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

#[cfg(test)]
mod tests {
    use super::super::tests::unit;
    use super::*;

    #[test]
    fn a_grown_slab_that_swallows_a_neighbour_overlaps_it() {
        // A slab grown to [0, 10]³ around a unit slab at its centre: its 2³
        // lattice points (2.5 and 7.5 on each axis) all miss the small one,
        // whose lattice points all lie inside it.
        let big = {
            let inner =
                [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y].map(|p| p * 10.0);
            Slab::from_shells(inner, inner.map(|p| p + DVec3::Z * 10.0))
        };
        let slabs = vec![unit(DVec3::splat(4.5)), big, unit(DVec3::splat(20.0))];
        let index = SlabIndex::new(&slabs);
        assert_eq!(overlapping_pairs(&slabs, &index, 2), vec![(0, 1)]);
        // Only the big one changed: its own lattice misses the overlap, the
        // neighbours' lattices find it; the far slab is not tested.
        let changed = [false, true, false];
        let own = lattice_overlaps(&slabs, &index, 2, Some(&changed), None);
        assert!(own.is_empty(), "{own:?}");
        assert_eq!(
            overlapping_pairs_around(&slabs, &index, 2, &changed),
            vec![(0, 1)]
        );
        // An overlap between two unchanged slabs is not reported.
        let twins = vec![
            unit(DVec3::ZERO),
            unit(DVec3::new(0.5, 0.0, 0.0)),
            unit(DVec3::X * 5.0),
        ];
        let index = SlabIndex::new(&twins);
        assert_eq!(overlapping_pairs(&twins, &index, 4), vec![(0, 1)]);
        assert!(overlapping_pairs_around(&twins, &index, 4, &[false, false, true]).is_empty());
        assert_eq!(
            overlapping_pairs_around(&twins, &index, 4, &[true, false, false]),
            vec![(0, 1)]
        );
    }

    proptest::proptest! {
        /// Around the changed slabs, the overlaps are those of the whole
        /// cage that hold a changed slab: none missed, none invented.
        #[test]
        fn the_overlaps_around_changed_slabs_are_the_whole_cages_that_hold_one(
            at in proptest::collection::vec((0.0..3.0f64, 0.0..3.0f64, 0.0..1.5f64), 2..9),
            mask in proptest::collection::vec(proptest::bool::ANY, 9),
        ) {
            let slabs: Vec<Slab> = at.iter().map(|&(x, y, z)| unit(DVec3::new(x, y, z))).collect();
            let changed = &mask[..slabs.len()];
            let index = SlabIndex::new(&slabs);
            let want: Vec<(u32, u32)> = overlapping_pairs(&slabs, &index, 3)
                .into_iter()
                .filter(|&(a, b)| changed[a as usize] || changed[b as usize])
                .collect();
            proptest::prop_assert_eq!(overlapping_pairs_around(&slabs, &index, 3, changed), want);
        }
    }
}
