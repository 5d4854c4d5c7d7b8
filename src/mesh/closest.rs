//! Exact closest point on a triangle (Ericson, *Real-Time Collision
//! Detection*, 2005, section 5.1.5: Voronoi regions of the vertices, edges and
//! face), with barycentric coordinates of the result.

use glam::DVec3;

/// The point of a triangle closest to a query, with its barycentric
/// coordinates (u, v, w) such that `point = u a + v b + w c`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosestOnTriangle {
    pub point: DVec3,
    pub(crate) bary: [f64; 3],
    /// Which feature the point lies on: the face, an edge or a vertex.
    pub(crate) feature: Feature,
}

/// The feature of a triangle a closest point lies on. Edges are numbered by
/// their first vertex: `Edge(0)` is a-b, `Edge(1)` b-c, `Edge(2)` c-a.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feature {
    Face,
    Edge(u8),
    Vertex(u8),
}

/// Closest point on triangle (a, b, c) to p. Degenerate triangles (zero area)
/// give the closest point on their longest edge or their one point.
pub fn closest_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> ClosestOnTriangle {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return vertex(a, 0);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return vertex(b, 1);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return edge(a + ab * v, [1.0 - v, v, 0.0], 0);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return vertex(c, 2);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return edge(a + ac * w, [1.0 - w, 0.0, w], 2);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return edge(b + (c - b) * w, [0.0, 1.0 - w, w], 1);
    }
    let sum = va + vb + vc;
    if !(sum > 0.0) || !sum.is_finite() {
        return degenerate(p, a, b, c);
    }
    let denom = 1.0 / sum;
    let v = vb * denom;
    let w = vc * denom;
    ClosestOnTriangle {
        point: a + ab * v + ac * w,
        bary: [1.0 - v - w, v, w],
        feature: Feature::Face,
    }
}

fn vertex(p: DVec3, i: u8) -> ClosestOnTriangle {
    let mut bary = [0.0; 3];
    bary[i as usize] = 1.0;
    ClosestOnTriangle {
        point: p,
        bary,
        feature: Feature::Vertex(i),
    }
}

fn edge(p: DVec3, bary: [f64; 3], i: u8) -> ClosestOnTriangle {
    ClosestOnTriangle {
        point: p,
        bary,
        feature: Feature::Edge(i),
    }
}

/// Zero-area triangle: the best of its three edges as segments.
fn degenerate(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> ClosestOnTriangle {
    let seg = |s: DVec3, e: DVec3| {
        let d = e - s;
        let len2 = d.length_squared();
        let t = if len2 > 0.0 {
            ((p - s).dot(d) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (s + d * t, t)
    };
    let candidates = [(seg(a, b), 0u8), (seg(b, c), 1), (seg(c, a), 2)];
    let ((q, t), e) = candidates
        .into_iter()
        .min_by(|x, y| {
            x.0 .0
                .distance_squared(p)
                .total_cmp(&y.0 .0.distance_squared(p))
        })
        .unwrap_or(((a, 0.0), 0));
    let bary = match e {
        0 => [1.0 - t, t, 0.0],
        1 => [0.0, 1.0 - t, t],
        _ => [t, 0.0, 1.0 - t],
    };
    ClosestOnTriangle {
        point: q,
        bary,
        feature: Feature::Edge(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn v3() -> impl Strategy<Value = DVec3> {
        (-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
    }

    proptest! {
        /// The result lies on the triangle (barycentrics in [0,1] summing to 1
        /// and reproducing the point) and no sampled point of the triangle is
        /// nearer.
        #[test]
        fn closest_point_is_on_the_triangle_and_nearest(p in v3(), a in v3(), b in v3(), c in v3()) {
            let r = closest_on_triangle(p, a, b, c);
            let [u, v, w] = r.bary;
            prop_assert!((u + v + w - 1.0).abs() < 1e-9);
            prop_assert!(u >= -1e-9 && v >= -1e-9 && w >= -1e-9);
            prop_assert!((a * u + b * v + c * w - r.point).length() < 1e-9);
            let d = r.point.distance(p);
            for i in 0..=20 {
                for j in 0..=(20 - i) {
                    let (s, t) = (i as f64 / 20.0, j as f64 / 20.0);
                    let q = a + (b - a) * s + (c - a) * t;
                    prop_assert!(q.distance(p) >= d - 1e-9);
                }
            }
        }
    }

    #[test]
    fn regions_are_named() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        assert_eq!(
            closest_on_triangle(DVec3::new(0.2, 0.2, 1.0), a, b, c).feature,
            Feature::Face
        );
        assert_eq!(
            closest_on_triangle(DVec3::new(-1.0, -1.0, 0.0), a, b, c).feature,
            Feature::Vertex(0)
        );
        assert_eq!(
            closest_on_triangle(DVec3::new(0.5, -1.0, 0.0), a, b, c).feature,
            Feature::Edge(0)
        );
        assert_eq!(
            closest_on_triangle(DVec3::new(1.0, 1.0, 0.0), a, b, c).feature,
            Feature::Edge(1)
        );
        let deg = closest_on_triangle(DVec3::new(0.5, 1.0, 0.0), a, b, DVec3::X * 2.0);
        assert!((deg.point - DVec3::new(0.5, 0.0, 0.0)).length() < 1e-12);
    }
}
