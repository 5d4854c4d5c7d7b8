//! Ray queries over the [`Bvh`]: closest hit and any hit.
//!
//! Triangles are hit from both sides, with the Möller–Trumbore test (Möller and
//! Trumbore 1997, "Fast, minimum storage ray/triangle intersection"); boxes with
//! the slab test (Kay and Kajiya 1986). A ray is `origin + t · dir` for t in
//! `[t_min, t_max]`; `dir` need not be unit length and t is in its units.

use super::bvh::Bvh;
use glam::DVec3;

/// Where a ray meets the mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayHit {
    /// Ray parameter of the hit.
    pub t: f64,
    /// Index of the triangle in the source.
    pub(crate) triangle: u32,
    /// Barycentric coordinates of the hit on the triangle's corners.
    pub(crate) bary: [f64; 3],
}

/// The hit of a ray with triangle (a, b, c) as (t, u, v), the point being
/// `(1-u-v) a + u b + v c`, or `None` when it misses or runs parallel.
pub fn intersect_triangle(
    origin: DVec3,
    dir: DVec3,
    [a, b, c]: [DVec3; 3],
) -> Option<(f64, f64, f64)> {
    let e1 = b - a;
    let e2 = c - a;
    let pv = dir.cross(e2);
    let det = e1.dot(pv);
    // Relative threshold: parallel to the plane within rounding.
    if det.abs() <= 1e-14 * e1.length() * e2.length() * dir.length() {
        return None;
    }
    let inv = 1.0 / det;
    let tv = origin - a;
    let u = tv.dot(pv) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let qv = tv.cross(e1);
    let v = dir.dot(qv) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some((e2.dot(qv) * inv, u, v))
}

/// The entry parameter of the ray into box [lo, hi] within [t_min, t_max], or
/// `None` when it misses.
fn enter_box(
    lo: DVec3,
    hi: DVec3,
    origin: DVec3,
    inv_dir: DVec3,
    t_min: f64,
    t_max: f64,
) -> Option<f64> {
    let mut t0 = t_min;
    let mut t1 = t_max;
    for k in 0..3 {
        let (mut a, mut b) = (
            (lo[k] - origin[k]) * inv_dir[k],
            (hi[k] - origin[k]) * inv_dir[k],
        );
        if a > b {
            std::mem::swap(&mut a, &mut b);
        }
        // NaN (0 · ∞, a ray in the slab's plane) leaves the interval unchanged.
        if a > t0 {
            t0 = a;
        }
        if b < t1 {
            t1 = b;
        }
        if t0 > t1 {
            return None;
        }
    }
    Some(t0)
}

impl Bvh {
    /// The nearest hit with t in [t_min, t_max]; ties go to the lower triangle index.
    pub fn closest_hit(&self, origin: DVec3, dir: DVec3, t_min: f64, t_max: f64) -> Option<RayHit> {
        self.traverse(origin, dir, t_min, t_max, false)
    }

    /// Whether any triangle is hit with t in [t_min, t_max].
    pub fn any_hit(&self, origin: DVec3, dir: DVec3, t_min: f64, t_max: f64) -> bool {
        self.traverse(origin, dir, t_min, t_max, true).is_some()
    }

    fn traverse(
        &self,
        origin: DVec3,
        dir: DVec3,
        t_min: f64,
        t_max: f64,
        any: bool,
    ) -> Option<RayHit> {
        if self.nodes.is_empty() || t_min.is_nan() || t_max.is_nan() || t_min > t_max {
            return None;
        }
        let inv_dir = dir.recip();
        let mut best: Option<(usize, RayHit)> = None;
        let mut limit = t_max;
        let mut stack = NodeStack::new();
        stack.push(0);
        while let Some(ni) = stack.pop() {
            let node = &self.nodes[ni as usize];
            if enter_box(node.lo, node.hi, origin, inv_dir, t_min, limit).is_none() {
                continue;
            }
            if node.is_leaf() {
                let first = node.index as usize;
                for k in first..first + node.count as usize {
                    let Some((t, u, v)) = intersect_triangle(origin, dir, self.triangles[k]) else {
                        continue;
                    };
                    if t < t_min || t > limit {
                        continue;
                    }
                    let better = match &best {
                        None => true,
                        Some((bk, b)) => t < b.t || (t == b.t && self.ids[k] < self.ids[*bk]),
                    };
                    if better {
                        let hit = RayHit {
                            t,
                            triangle: self.ids[k],
                            bary: [1.0 - u - v, u, v],
                        };
                        if any {
                            return Some(hit);
                        }
                        limit = t;
                        best = Some((k, hit));
                    }
                }
            } else {
                let (l, r) = (ni + 1, node.index);
                let enter = |n: u32| {
                    let node = &self.nodes[n as usize];
                    enter_box(node.lo, node.hi, origin, inv_dir, t_min, limit)
                };
                let (tl, tr) = (enter(l), enter(r));
                // Visit the nearer child first: push it last.
                match (tl, tr) {
                    (Some(a), Some(b)) if a <= b => {
                        stack.push(r);
                        stack.push(l);
                    }
                    (Some(_), Some(_)) => {
                        stack.push(l);
                        stack.push(r);
                    }
                    (Some(_), None) => stack.push(l),
                    (None, Some(_)) => stack.push(r),
                    (None, None) => {}
                }
            }
        }
        best.map(|(_, h)| h)
    }
}

/// The traversal's stack of node indices: on the call's own stack for the
/// depths a BVH of median splits reaches, spilling to the heap beyond.
struct NodeStack {
    inline: [u32; 64],
    len: usize,
    spill: Vec<u32>,
}

impl NodeStack {
    fn new() -> NodeStack {
        NodeStack {
            inline: [0; 64],
            len: 0,
            spill: Vec::new(),
        }
    }

    fn push(&mut self, n: u32) {
        if self.len < self.inline.len() {
            self.inline[self.len] = n;
            self.len += 1;
        } else {
            self.spill.push(n);
        }
    }

    fn pop(&mut self) -> Option<u32> {
        if let Some(n) = self.spill.pop() {
            return Some(n);
        }
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        Some(self.inline[self.len])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A closed bumpy sphere-like blob of 2 * 16 * 12 triangles plus a sheet.
    fn scene() -> Vec<[DVec3; 3]> {
        let f = |i: usize, j: usize| {
            let th = std::f64::consts::PI * j as f64 / 12.0;
            let ph = 2.0 * std::f64::consts::PI * i as f64 / 16.0;
            let r = 1.0 + 0.2 * (3.0 * ph).sin() * th.sin();
            DVec3::new(
                r * th.sin() * ph.cos(),
                r * th.cos(),
                r * th.sin() * ph.sin(),
            )
        };
        let mut t = Vec::new();
        for i in 0..16 {
            for j in 0..12 {
                t.push([f(i, j), f(i + 1, j), f(i + 1, j + 1)]);
                t.push([f(i, j), f(i + 1, j + 1), f(i, j + 1)]);
            }
        }
        for i in 0..6 {
            let x = i as f64 - 3.0;
            t.push([
                DVec3::new(x, -1.5, -3.0),
                DVec3::new(x + 1.0, -1.5, -3.0),
                DVec3::new(x, -1.5, 3.0),
            ]);
        }
        t
    }

    fn brute(
        tris: &[[DVec3; 3]],
        o: DVec3,
        d: DVec3,
        t_min: f64,
        t_max: f64,
    ) -> Option<(f64, u32)> {
        let mut best: Option<(f64, u32)> = None;
        for (i, tri) in tris.iter().enumerate() {
            if let Some((t, _, _)) = intersect_triangle(o, d, *tri) {
                if t >= t_min && t <= t_max && best.is_none_or(|(bt, _)| t < bt) {
                    best = Some((t, i as u32));
                }
            }
        }
        best
    }

    proptest! {
        /// The tree finds the same nearest hit, and the same yes or no, as testing
        /// every triangle.
        #[test]
        fn hits_match_brute_force(
            ox in -3.0..3.0f64, oy in -3.0..3.0f64, oz in -3.0..3.0f64,
            dx in -1.0..1.0f64, dy in -1.0..1.0f64, dz in -1.0..1.0f64,
            t_max in 0.5..10.0f64,
        ) {
            let d = DVec3::new(dx, dy, dz);
            prop_assume!(d.length() > 1e-3);
            let tris = scene();
            let bvh = Bvh::new(&tris[..]);
            let o = DVec3::new(ox, oy, oz);
            let want = brute(&tris, o, d, 0.0, t_max);
            let got = bvh.closest_hit(o, d, 0.0, t_max);
            prop_assert_eq!(got.map(|h| h.t), want.map(|w| w.0));
            prop_assert_eq!(bvh.any_hit(o, d, 0.0, t_max), want.is_some());
            if let Some(h) = got {
                let t = tris[h.triangle as usize];
                let q = t[0] * h.bary[0] + t[1] * h.bary[1] + t[2] * h.bary[2];
                prop_assert!((q - (o + d * h.t)).length() < 1e-9);
            }
        }
    }

    #[test]
    fn simple_cases() {
        let tri = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let (t, u, v) = intersect_triangle(DVec3::new(0.25, 0.25, 2.0), -DVec3::Z, tri).unwrap();
        assert!((t - 2.0).abs() < 1e-15 && (u - 0.25).abs() < 1e-15 && (v - 0.25).abs() < 1e-15);
        // From behind too.
        assert!(intersect_triangle(DVec3::new(0.25, 0.25, -1.0), DVec3::Z, tri).is_some());
        // Parallel and outside.
        assert!(intersect_triangle(DVec3::new(0.25, 0.25, 1.0), DVec3::X, tri).is_none());
        assert!(intersect_triangle(DVec3::new(2.0, 2.0, 1.0), -DVec3::Z, tri).is_none());
        let bvh = Bvh::new(&[tri][..]);
        // Axis-aligned ray with zero direction components.
        assert!(bvh.any_hit(DVec3::new(0.25, 0.25, 1.0), -DVec3::Z, 0.0, f64::INFINITY));
        assert!(!bvh.any_hit(DVec3::new(0.25, 0.25, 1.0), -DVec3::Z, 0.0, 0.5));
        assert!(!Bvh::new(&[][..]).any_hit(DVec3::ZERO, DVec3::X, 0.0, 1.0));
    }
}
