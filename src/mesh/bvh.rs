//! Bounding volume hierarchy over triangles, for exact closest-point queries
//! and as the tree of the fast winding number ([`super::winding`]).
//!
//! Built top-down by splitting at the median centroid along the longest axis
//! of the centroid bounds, down to leaves of at most [`LEAF_SIZE`] triangles.
//! Nodes are stored depth first: an interior node's left child follows it and
//! its right child is at `right`. The build is deterministic (ties broken by
//! triangle index), so queries give the same answer on every run.

use super::closest::{closest_on_triangle, Feature};
use glam::DVec3;

/// Most triangles in a leaf.
pub const LEAF_SIZE: usize = 4;

/// What the hierarchy is built over: anything that can list triangles by index.
/// `Mesh` implements it; tests implement it for plain arrays.
pub trait TriangleSource {
    fn triangle_count(&self) -> usize;
    /// Corner positions of triangle `i`, in meters.
    fn triangle(&self, i: usize) -> [DVec3; 3];
}

impl TriangleSource for super::Mesh {
    fn triangle_count(&self) -> usize {
        self.triangles.len()
    }
    fn triangle(&self, i: usize) -> [DVec3; 3] {
        self.triangles[i].map(|v| self.positions[v as usize])
    }
}

impl TriangleSource for [[DVec3; 3]] {
    fn triangle_count(&self) -> usize {
        self.len()
    }
    fn triangle(&self, i: usize) -> [DVec3; 3] {
        self[i]
    }
}

#[derive(Clone, Copy, Debug)]
pub struct Node {
    pub(crate) lo: DVec3,
    pub(crate) hi: DVec3,
    /// Leaf: first triangle (into [`Bvh::triangles`]). Interior: right child.
    pub(crate) index: u32,
    /// Leaf: number of triangles (> 0). Interior: 0.
    pub(crate) count: u32,
}

impl Node {
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }

    /// Squared distance from p to the box (0 inside).
    pub fn distance_squared(&self, p: DVec3) -> f64 {
        let d = (self.lo - p).max(p - self.hi).max(DVec3::ZERO);
        d.length_squared()
    }
}

/// The result of a closest-point query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosestHit {
    pub distance: f64,
    pub(crate) point: DVec3,
    /// Index of the triangle in the source.
    pub triangle: u32,
    pub(crate) bary: [f64; 3],
    pub(crate) feature: Feature,
}

pub struct Bvh {
    pub(crate) nodes: Vec<Node>,
    /// Triangle corners in tree order.
    pub(crate) triangles: Vec<[DVec3; 3]>,
    /// Source index of each entry of `triangles`.
    pub(crate) ids: Vec<u32>,
}

impl Bvh {
    pub fn new<S: TriangleSource + ?Sized>(source: &S) -> Self {
        let n = source.triangle_count();
        let tris: Vec<[DVec3; 3]> = (0..n).map(|i| source.triangle(i)).collect();
        let centroids: Vec<DVec3> = tris.iter().map(|t| (t[0] + t[1] + t[2]) / 3.0).collect();
        let mut ids: Vec<u32> = (0..n as u32).collect();
        let mut nodes = Vec::with_capacity(2 * n / LEAF_SIZE + 1);
        if n > 0 {
            build(&tris, &centroids, &mut ids, 0, &mut nodes);
        }
        let triangles = ids.iter().map(|&i| tris[i as usize]).collect();
        Bvh {
            nodes,
            triangles,
            ids,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The closest point of any triangle to `p`, or `None` for an empty tree.
    pub fn closest(&self, p: DVec3) -> Option<ClosestHit> {
        self.closest_within(p, f64::INFINITY)
    }

    /// As [`Bvh::closest`], but only triangles nearer than `max_distance`.
    pub fn closest_within(&self, p: DVec3, max_distance: f64) -> Option<ClosestHit> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best_d2 = max_distance * max_distance;
        let mut best: Option<(usize, super::closest::ClosestOnTriangle)> = None;
        let mut stack: Vec<(u32, f64)> = Vec::with_capacity(64);
        stack.push((0, self.nodes[0].distance_squared(p)));
        while let Some((ni, d2)) = stack.pop() {
            if d2 > best_d2 {
                continue;
            }
            let node = &self.nodes[ni as usize];
            if node.is_leaf() {
                let first = node.index as usize;
                for k in first..first + node.count as usize {
                    let [a, b, c] = self.triangles[k];
                    let r = closest_on_triangle(p, a, b, c);
                    let d2 = r.point.distance_squared(p);
                    // Ties go to the lower source index, for determinism.
                    let better = d2 < best_d2
                        || (d2 == best_d2
                            && best.is_some_and(|(bk, _)| self.ids[k] < self.ids[bk]));
                    if better {
                        best_d2 = d2;
                        best = Some((k, r));
                    }
                }
            } else {
                let (l, r) = (ni + 1, node.index);
                let dl = self.nodes[l as usize].distance_squared(p);
                let dr = self.nodes[r as usize].distance_squared(p);
                // Visit the nearer child first: push it last.
                if dl <= dr {
                    stack.push((r, dr));
                    stack.push((l, dl));
                } else {
                    stack.push((l, dl));
                    stack.push((r, dr));
                }
            }
        }
        best.map(|(k, r)| ClosestHit {
            distance: r.point.distance(p),
            point: r.point,
            triangle: self.ids[k],
            bary: r.bary,
            feature: r.feature,
        })
    }
}

fn bounds<'a>(points: impl Iterator<Item = &'a DVec3>) -> (DVec3, DVec3) {
    points.fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(*p), hi.max(*p))
    })
}

/// Builds the subtree over `ids[first..]` (a slice), appending nodes depth first.
fn build(
    tris: &[[DVec3; 3]],
    centroids: &[DVec3],
    ids: &mut [u32],
    offset: usize,
    nodes: &mut Vec<Node>,
) {
    let (lo, hi) = bounds(ids.iter().flat_map(|&i| tris[i as usize].iter()));
    let me = nodes.len();
    nodes.push(Node {
        lo,
        hi,
        index: offset as u32,
        count: ids.len() as u32,
    });
    if ids.len() <= LEAF_SIZE {
        return;
    }
    let (clo, chi) = bounds(ids.iter().map(|&i| &centroids[i as usize]));
    let extent = chi - clo;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = ids.len() / 2;
    ids.select_nth_unstable_by(mid, |&a, &b| {
        centroids[a as usize][axis]
            .total_cmp(&centroids[b as usize][axis])
            .then(a.cmp(&b))
    });
    let (left, right) = ids.split_at_mut(mid);
    build(tris, centroids, left, offset, nodes);
    let right_index = nodes.len() as u32;
    build(tris, centroids, right, offset + mid, nodes);
    nodes[me].index = right_index;
    nodes[me].count = 0;
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A bumpy open sheet of 2 * 12 * 12 triangles.
    fn sheet() -> Vec<[DVec3; 3]> {
        let f = |i: usize, j: usize| {
            let (x, y) = (i as f64 / 12.0, j as f64 / 12.0);
            DVec3::new(x, y, 0.2 * (7.0 * x).sin() * (5.0 * y).cos())
        };
        let mut t = Vec::new();
        for i in 0..12 {
            for j in 0..12 {
                t.push([f(i, j), f(i + 1, j), f(i + 1, j + 1)]);
                t.push([f(i, j), f(i + 1, j + 1), f(i, j + 1)]);
            }
        }
        t
    }

    proptest! {
        /// The tree gives the same distance as checking every triangle.
        #[test]
        fn closest_matches_brute_force(x in -0.5..1.5f64, y in -0.5..1.5f64, z in -1.0..1.0f64) {
            let tris = sheet();
            let bvh = Bvh::new(&tris[..]);
            let p = DVec3::new(x, y, z);
            let hit = bvh.closest(p).unwrap();
            let brute = tris
                .iter()
                .map(|t| closest_on_triangle(p, t[0], t[1], t[2]).point.distance(p))
                .fold(f64::INFINITY, f64::min);
            prop_assert!((hit.distance - brute).abs() <= 1e-12);
            let t = tris[hit.triangle as usize];
            let q = t[0] * hit.bary[0] + t[1] * hit.bary[1] + t[2] * hit.bary[2];
            prop_assert!((q - hit.point).length() < 1e-12);
        }
    }

    #[test]
    fn every_triangle_is_in_exactly_one_leaf() {
        let tris = sheet();
        let bvh = Bvh::new(&tris[..]);
        let mut seen = vec![0; tris.len()];
        for n in bvh.nodes.iter().filter(|n| n.is_leaf()) {
            assert!(n.count as usize <= LEAF_SIZE);
            for k in n.index..n.index + n.count {
                seen[bvh.ids[k as usize] as usize] += 1;
            }
        }
        assert!(seen.iter().all(|&s| s == 1));
        assert!(Bvh::new(&[][..]).closest(DVec3::ZERO).is_none());
    }
}
