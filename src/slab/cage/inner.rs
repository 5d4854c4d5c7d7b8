//! The inner shell of the automatic cage: where each column ends, relaxed
//! along the level set it ends on.
//!
//! A column first runs straight down from its shell vertex o along the
//! smoothed shell normal n, through the surface at t and on by the
//! inner depth (limited by the local thickness), so that it ends at
//! q = o - n e on the level set φ = λ = -(e - t) of the signed distance.
//! Under convex parts of the shell (the bunny's ears, the rook's rims)
//! neighbouring columns converge: the inner quads shrink to slivers, and
//! the repair must then pull the columns up before they reach the surface,
//! since deepening them would invert a slab. The inner ends are therefore
//! relaxed as the outer shell is ([`super::shell::shell`]): each moves
//! halfway to the centroid of its one-ring's ends and back onto its own
//! level set λ ([`super::shell::snap`]), for the rounds asked for.
//! The column is then the segment from o to the relaxed end: it bends away
//! from where its neighbours crowd it. A move is kept only while the new
//! column stays within [`MAX_TILT`] of every shell quad at o and within 60°
//! of its first direction, so that shell quads still face their columns.
//!
//! Why this can reach more of the surface: the surface φ = 0 lies between
//! the outer shell (φ = ℓ > 0) and the inner ends (φ = λ < 0); where the
//! slabs between them are valid, they cover it. Relaxation keeps the inner
//! quads open, so fewer slabs are inverted and pulled up.
//!
//! Not applied everywhere, for what it does elsewhere: by default
//! (`Relaxation::Auto`) a coarse cage is built without and with 10 and 20
//! rounds on each of its three shells and keeps the one that covers the
//! most (`super::AUTO_ROUNDS`), and a fine cage is not relaxed. At about
//! 300 slabs relaxation gains on some meshes and loses on others, so the
//! cage is chosen by coverage; at 10,000 slabs it loses, and a cap on how
//! far an end may move (half an edge) keeps the fine cages but loses the
//! gains at 300. Forced on every cage, it also moves the calibrated
//! 100-year recession of the tests' marble tombstone (24 slabs,
//! tests/weather.rs) out of Meierding's range. Why it loses at fine sizes
//! is not known (the tuning record: docs/cage.md, section "Relaxation of
//! the inner ends").

use super::nets::QuadMesh;
use super::shell::{quad_normals_around, rings, snap};
use crate::mesh::{Bvh, WindingNumber};
use glam::DVec3;
use rayon::prelude::*;

/// Smallest cosine between a relaxed column and the normal of any shell
/// quad at its vertex (0.5: 60°), as [`super::shell::column_directions`]
/// keeps the first directions.
pub const MAX_TILT: f64 = 0.5;

/// Columns from `shell` vertices along `normals` ending `inner` below them,
/// where `crossing` is how far below each vertex its column meets the
/// surface: returns the relaxed columns' directions and lengths (the new
/// inner extents). Vertices whose column ends above the surface (λ ≥ 0) and
/// vertices without neighbours stay as they are. Each round reads only the
/// last round's ends, so the result does not depend on the thread count.
pub fn relax(
    bvh: &Bvh,
    winding: &WindingNumber,
    shell: &QuadMesh,
    normals: &[DVec3],
    inner: &[f64],
    crossing: &[f64],
    rounds: u32,
) -> (Vec<DVec3>, Vec<f64>) {
    let nv = shell.positions.len();
    let ring = rings(shell);
    let level: Vec<f64> = (0..nv).map(|v| -(inner[v] - crossing[v])).collect();
    let faces = quad_normals_around(shell);
    let mut end: Vec<DVec3> = (0..nv)
        .map(|v| shell.positions[v] - normals[v] * inner[v])
        .collect();
    for _ in 0..rounds {
        end = (0..nv)
            .into_par_iter()
            .map(|v| {
                if ring[v].is_empty() || level[v] >= 0.0 {
                    return end[v];
                }
                let c =
                    ring[v].iter().map(|&j| end[j as usize]).sum::<DVec3>() / ring[v].len() as f64;
                let (x, _) = snap(bvh, winding, (end[v] + c) * 0.5, level[v]);
                let d = (shell.positions[v] - x).normalize_or_zero();
                let faces_it = faces[v].iter().all(|n| n.dot(d) >= MAX_TILT);
                if faces_it && d.dot(normals[v]) > 0.5 {
                    x
                } else {
                    end[v]
                }
            })
            .collect();
    }
    let dirs = (0..nv)
        .map(|v| (shell.positions[v] - end[v]).normalize_or(normals[v]))
        .collect();
    let lengths = (0..nv)
        .map(|v| shell.positions[v].distance(end[v]))
        .collect();
    (dirs, lengths)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slab::cage::shell::quad_normal;

    /// Length along the ray p - n t at which it first reaches |x| = r.
    fn reach(p: DVec3, n: DVec3, r: f64) -> f64 {
        // |p|² - 2 t p·n + t² = r²
        let b = p.dot(n);
        b - (b * b - p.length_squared() + r * r).sqrt()
    }

    #[test]
    fn relaxed_ends_stay_on_their_level_and_open_crowded_quads() {
        // The cage's own shell of a unit sphere (a net of φ = 0.3, snapped),
        // columns along the distance gradient, except that those near the
        // top lean in towards the axis, crowding their inner ends together.
        let tris = crate::mesh::winding::test_meshes::uv_sphere(64, 64, false);
        let bvh = Bvh::new(&tris[..]);
        let winding = WindingNumber::new(&bvh);
        let net = crate::slab::cage::nets::surface_net(
            &bvh,
            &winding,
            DVec3::splat(-1.0),
            DVec3::splat(1.0),
            0.25,
            0.3,
        )
        .expect("a net");
        let (shell, gradient) = crate::slab::cage::shell::shell(&bvh, &winding, net, 0.3, 3);
        let nv = shell.positions.len();
        let normals: Vec<DVec3> = (0..nv)
            .map(|v| {
                let p = shell.positions[v];
                let lean = if p.z > 0.9 { 0.5 } else { 0.0 };
                (gradient[v] + DVec3::new(p.x, p.y, 0.0) * lean).normalize()
            })
            .collect();
        let crossing: Vec<f64> = (0..nv)
            .map(|v| reach(shell.positions[v], normals[v], 1.0))
            .collect();
        let inner: Vec<f64> = (0..nv)
            .map(|v| reach(shell.positions[v], normals[v], 0.7))
            .collect();
        let (dirs, len) = relax(&bvh, &winding, &shell, &normals, &inner, &crossing, 20);
        let ends: Vec<DVec3> = (0..nv)
            .map(|v| shell.positions[v] - dirs[v] * len[v])
            .collect();
        let before: Vec<DVec3> = (0..nv)
            .map(|v| shell.positions[v] - normals[v] * inner[v])
            .collect();
        for v in 0..nv {
            // On its level λ = -(inner - crossing), to within the polygonal
            // sphere's sagitta (1.2e-3), below the sphere.
            let want = 1.0 - (inner[v] - crossing[v]);
            assert!(
                (ends[v].length() - want).abs() < 2e-3,
                "{v}: {} {want}",
                ends[v].length()
            );
            assert!((dirs[v].length() - 1.0).abs() < 1e-12);
            // Within 60° of the first direction.
            assert!(dirs[v].dot(normals[v]) > 0.5, "{v}");
        }
        // Inner quad area over outer quad area: the most crowded quad opens
        // up, and no inner quad turns over.
        let area = |p: &[DVec3], q: &[u32; 4]| quad_normal(&q.map(|i| p[i as usize]));
        let worst = |p: &[DVec3]| {
            shell
                .quads
                .iter()
                .map(|q| {
                    let c = q.iter().map(|&i| p[i as usize]).sum::<DVec3>() / 4.0;
                    area(p, q).dot(c.normalize()) / area(&shell.positions, q).length()
                })
                .fold(f64::INFINITY, f64::min)
        };
        let (b, a) = (worst(&before), worst(&ends));
        assert!(a > 0.0 && a > 1.5 * b, "worst inner/outer area {b} -> {a}");
        // Ends at or above the surface (λ ≥ 0) stay put.
        let (d2, l2) = relax(&bvh, &winding, &shell, &normals, &crossing, &crossing, 5);
        for v in 0..nv {
            assert!(d2[v].distance(normals[v]) < 1e-12 && (l2[v] - crossing[v]).abs() < 1e-12);
        }
    }
}
