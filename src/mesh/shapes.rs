//! Simple closed shapes for tests, benchmarks and scenes described to other
//! renderers alike.

use super::Mesh;
use glam::DVec3;

/// A closed UV sphere of radius `r` at the origin, outward-facing: poles on
/// ±y, `rings` bands of latitude, `segments` of longitude (rings ≥ 2,
/// segments ≥ 3).
pub fn uv_sphere(r: f64, rings: usize, segments: usize) -> Mesh {
    let mut pos = vec![DVec3::new(0.0, r, 0.0)];
    for i in 1..rings {
        let th = std::f64::consts::PI * i as f64 / rings as f64;
        for j in 0..segments {
            let ph = 2.0 * std::f64::consts::PI * j as f64 / segments as f64;
            pos.push(DVec3::new(th.sin() * ph.cos(), th.cos(), -th.sin() * ph.sin()) * r);
        }
    }
    pos.push(DVec3::new(0.0, -r, 0.0));
    let bottom = (pos.len() - 1) as u32;
    let ring = |i: usize, j: usize| (1 + (i - 1) * segments + j % segments) as u32;
    let mut tris = Vec::new();
    for j in 0..segments {
        tris.push([0, ring(1, j), ring(1, j + 1)]);
        tris.push([ring(rings - 1, j), bottom, ring(rings - 1, j + 1)]);
    }
    for i in 1..rings - 1 {
        for j in 0..segments {
            let (a, b, c, d) = (
                ring(i, j),
                ring(i, j + 1),
                ring(i + 1, j),
                ring(i + 1, j + 1),
            );
            tris.push([a, c, b]);
            tris.push([b, c, d]);
        }
    }
    Mesh::from_triangles(pos, tris)
}
