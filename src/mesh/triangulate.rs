//! Triangulation of one planar-ish polygon, shared by the OBJ, PLY and USD
//! readers, and the triangles of strips and fans (PLY and glTF).
//!
//! Triangles and quads take the fast paths (a quad is split along the diagonal
//! that keeps both halves on the polygon's side of its Newell normal, so
//! concave quads are split correctly). Larger polygons are ear-clipped in the
//! plane of their Newell normal; if ear clipping cannot finish (self-intersecting
//! or degenerate input) the rest is fanned, so every polygon of n corners gives
//! exactly n - 2 triangles and no corner is lost.

use glam::{DVec2, DVec3};

/// The non-degenerate triangles of a triangle strip: triangle i is
/// `(s[i], s[i+1], s[i+2])` for even i and `(s[i], s[i+2], s[i+1])` for odd i,
/// so every one keeps the first's winding; those with a repeated index (the
/// joins between strips) are left out.
pub fn strip_triangles(strip: &[u32]) -> impl Iterator<Item = [u32; 3]> + '_ {
    (0..strip.len().saturating_sub(2))
        .map(|i| {
            if i % 2 == 0 {
                [strip[i], strip[i + 1], strip[i + 2]]
            } else {
                [strip[i], strip[i + 2], strip[i + 1]]
            }
        })
        .filter(|t| !degenerate(t))
}

/// The non-degenerate triangles of a triangle fan around `f[0]`, in glTF's
/// order `(f[i+1], f[i+2], f[0])`.
pub fn fan_triangles(fan: &[u32]) -> impl Iterator<Item = [u32; 3]> + '_ {
    (0..fan.len().saturating_sub(2))
        .map(|i| [fan[i + 1], fan[i + 2], fan[0]])
        .filter(|t| !degenerate(t))
}

/// A triangle with a repeated index.
fn degenerate(t: &[u32; 3]) -> bool {
    t[0] == t[1] || t[1] == t[2] || t[0] == t[2]
}

/// Appends the triangles of the polygon `corners` (indices into `positions`)
/// to `out`. Polygons with fewer than 3 corners add nothing.
pub fn triangulate_polygon(positions: &[DVec3], corners: &[u32], out: &mut Vec<[u32; 3]>) {
    let n = corners.len();
    if n < 3 {
        return;
    }
    if n == 3 {
        out.push([corners[0], corners[1], corners[2]]);
        return;
    }
    let p = |i: usize| positions[corners[i] as usize];
    let normal = newell_normal((0..n).map(p));
    if n == 4 {
        // Split along 0-2 unless that makes a triangle facing against the
        // polygon normal (the quad is concave at 1 or 3).
        let facing = |a: usize, b: usize, c: usize| (p(b) - p(a)).cross(p(c) - p(a)).dot(normal);
        let (c0, c1, c2, c3) = (corners[0], corners[1], corners[2], corners[3]);
        if facing(0, 1, 2) > 0.0 && facing(0, 2, 3) > 0.0
            || !(facing(1, 2, 3) > 0.0 && facing(1, 3, 0) > 0.0)
        {
            out.push([c0, c1, c2]);
            out.push([c0, c2, c3]);
        } else {
            out.push([c1, c2, c3]);
            out.push([c1, c3, c0]);
        }
        return;
    }
    ear_clip(&(0..n).map(p).collect::<Vec<_>>(), normal, corners, out);
}

/// Newell's method: a robust normal of a (possibly non-planar) polygon, with
/// length twice its projected area.
pub fn newell_normal(points: impl Iterator<Item = DVec3> + Clone) -> DVec3 {
    let mut n = DVec3::ZERO;
    let first = points.clone().next();
    let mut it = points.peekable();
    while let Some(a) = it.next() {
        let b = match it.peek() {
            Some(b) => *b,
            None => first.unwrap_or(a),
        };
        n += DVec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        );
    }
    n
}

fn ear_clip(points: &[DVec3], normal: DVec3, corners: &[u32], out: &mut Vec<[u32; 3]>) {
    // Project onto the plane of the normal with a right-handed basis (u, v, n),
    // so a polygon counter-clockwise about n stays counter-clockwise in 2D.
    let n = normal.try_normalize().unwrap_or(DVec3::Z);
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    let flat: Vec<DVec2> = points
        .iter()
        .map(|q| DVec2::new(q.dot(u), q.dot(v)))
        .collect();
    let area: f64 = (0..flat.len())
        .map(|i| flat[i].perp_dot(flat[(i + 1) % flat.len()]))
        .sum();
    let ccw = area >= 0.0;
    let cross = |a: DVec2, b: DVec2, c: DVec2| {
        let v = (b - a).perp_dot(c - a);
        if ccw {
            v
        } else {
            -v
        }
    };
    let mut ring: Vec<usize> = (0..flat.len()).collect();
    let mut guard = 0;
    while ring.len() > 3 && guard < 2 * points.len() * points.len() {
        guard += 1;
        let m = ring.len();
        let mut clipped = false;
        for k in 0..m {
            let (ia, ib, ic) = (ring[(k + m - 1) % m], ring[k], ring[(k + 1) % m]);
            let (a, b, c) = (flat[ia], flat[ib], flat[ic]);
            if cross(a, b, c) <= 0.0 {
                continue;
            }
            let blocked = ring.iter().any(|&j| {
                j != ia && j != ib && j != ic && {
                    let q = flat[j];
                    cross(a, b, q) >= 0.0 && cross(b, c, q) >= 0.0 && cross(c, a, q) >= 0.0
                }
            });
            if !blocked {
                out.push([corners[ia], corners[ib], corners[ic]]);
                ring.remove(k);
                clipped = true;
                break;
            }
        }
        if !clipped {
            break;
        }
    }
    for k in 1..ring.len().saturating_sub(1) {
        out.push([corners[ring[0]], corners[ring[k]], corners[ring[k + 1]]]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(positions: &[DVec3], tris: &[[u32; 3]]) -> f64 {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| positions[i as usize]);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    #[test]
    fn polygon_of_n_corners_gives_n_minus_2_triangles() {
        for n in 3..12u32 {
            let pts: Vec<DVec3> = (0..n)
                .map(|i| {
                    let t = i as f64 / n as f64 * std::f64::consts::TAU;
                    DVec3::new(t.cos(), t.sin(), 0.0)
                })
                .collect();
            let corners: Vec<u32> = (0..n).collect();
            let mut out = vec![];
            triangulate_polygon(&pts, &corners, &mut out);
            assert_eq!(out.len(), n as usize - 2);
            let expect = 0.5 * n as f64 * (std::f64::consts::TAU / n as f64).sin();
            assert!((area(&pts, &out) - expect).abs() < 1e-12);
        }
    }

    #[test]
    fn concave_polygons_keep_their_area() {
        // An L shape (area 3) and a concave quad (dart, area 0.75).
        let l = [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (0.0, 2.0),
        ];
        let dart = [(0.0, 0.0), (1.0, 0.25), (2.0, 0.0), (1.0, 1.0)];
        for (shape, expect) in [(&l[..], 3.0), (&dart[..], 0.75)] {
            for flip in [false, true] {
                let mut pts: Vec<DVec3> =
                    shape.iter().map(|&(x, y)| DVec3::new(x, y, 0.0)).collect();
                if flip {
                    pts.reverse();
                }
                let corners: Vec<u32> = (0..pts.len() as u32).collect();
                let mut out = vec![];
                triangulate_polygon(&pts, &corners, &mut out);
                assert!(
                    (area(&pts, &out) - expect).abs() < 1e-12,
                    "{shape:?} flip {flip}"
                );
                // Every triangle faces the same way as the polygon.
                let nrm = newell_normal(pts.iter().copied());
                for t in &out {
                    let [a, b, c] = t.map(|i| pts[i as usize]);
                    assert!((b - a).cross(c - a).dot(nrm) > 0.0);
                }
            }
        }
    }
}
