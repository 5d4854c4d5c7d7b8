//! Surface nets (Gibson 1998, "Constrained elastic surface nets") on a coarse
//! grid of the signed distance: an all-quad mesh that follows the shape.
//!
//! Grid nodes sit at lo + (i, j, k)·c. Each node gets the signed distance to
//! the mesh: the exact unsigned distance from the BVH, negative where the
//! generalized winding number exceeds 0.5 (so open scans are signed right).
//! Every cell whose corners change sign gets one vertex, the mean of the zero
//! crossings on its edges (linear interpolation of the distance); every grid
//! edge that changes sign gets one quad joining the four cells around it,
//! oriented so that its normal points from inside to outside.

use crate::mesh::{Bvh, WindingNumber};
use glam::DVec3;
use rayon::prelude::*;

/// Most grid nodes a net may use (about 100 MB of work data).
pub const MAX_NODES: usize = 8_000_000;

/// A quad mesh: vertices in meters and quads (u, v) = (0,0), (1,0), (1,1),
/// (0,1), counter-clockwise seen from outside.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct QuadMesh {
    pub positions: Vec<DVec3>,
    pub quads: Vec<[u32; 4]>,
}

/// The net of the level set φ = `level` (meters, ≥ 0; 0 is the surface) of
/// the signed distance to the mesh behind `bvh`, on a grid of cell size
/// `cell` over the bounds `lo`..`hi` padded by `level` + 1.5 cells. `None`
/// when the grid would exceed [`MAX_NODES`].
pub fn surface_net(
    bvh: &Bvh,
    winding: &WindingNumber,
    lo: DVec3,
    hi: DVec3,
    cell: f64,
    level: f64,
) -> Option<QuadMesh> {
    if !(cell > 0.0 && cell.is_finite() && level >= 0.0 && level.is_finite()) {
        return None;
    }
    let lo = lo - DVec3::splat(level);
    let hi = hi + DVec3::splat(level);
    let origin = lo - DVec3::splat(1.5 * cell);
    let ext = ((hi - origin) / cell).ceil() + DVec3::splat(2.0);
    if !ext.is_finite() || ext.x * ext.y * ext.z > MAX_NODES as f64 {
        return None;
    }
    let n = [ext.x as usize, ext.y as usize, ext.z as usize];
    let mut grid = NetGrid {
        origin,
        cell,
        n,
        sdf: Vec::new(),
    };
    grid.sdf = (0..n[0] * n[1] * n[2])
        .into_par_iter()
        .map(|id| {
            let (i, j, k) = (id / (n[1] * n[2]), (id / n[2]) % n[1], id % n[2]);
            let p = grid.pos(i, j, k);
            let d = bvh.closest(p).map_or(f64::INFINITY, |h| h.distance);
            let d = if winding.inside(p) { -d } else { d } - level;
            // Exactly 0 counts as outside, so every sign change is strict.
            if d == 0.0 {
                1e-12 * cell
            } else {
                d
            }
        })
        .collect();
    let (vertex_of, positions) = grid.cell_vertices();
    let quads = grid.quads(&vertex_of);
    Some(QuadMesh { positions, quads })
}

/// The grid of a surface net: nodes `origin + (i, j, k) · cell`, `n` per
/// axis, with the level set's signed distance φ − ℓ at each (`sdf`).
struct NetGrid {
    origin: DVec3,
    cell: f64,
    n: [usize; 3],
    sdf: Vec<f64>,
}

impl NetGrid {
    fn node(&self, i: usize, j: usize, k: usize) -> usize {
        (i * self.n[1] + j) * self.n[2] + k
    }

    fn pos(&self, i: usize, j: usize, k: usize) -> DVec3 {
        self.origin + DVec3::new(i as f64, j as f64, k as f64) * self.cell
    }

    fn inside(&self, i: usize, j: usize, k: usize) -> bool {
        self.sdf[self.node(i, j, k)] < 0.0
    }

    /// Cells per axis.
    fn cells(&self) -> [usize; 3] {
        [self.n[0] - 1, self.n[1] - 1, self.n[2] - 1]
    }

    fn cell_id(&self, i: usize, j: usize, k: usize) -> usize {
        let cells = self.cells();
        (i * cells[1] + j) * cells[2] + k
    }

    /// One vertex per cell with a sign change, at the mean of its edges'
    /// crossings: the vertex of each cell (`u32::MAX` for none) and the
    /// vertices' positions.
    fn cell_vertices(&self) -> (Vec<u32>, Vec<DVec3>) {
        let node = |i, j, k| self.node(i, j, k);
        let pos = |i, j, k| self.pos(i, j, k);
        let sdf = &self.sdf;
        let cells = self.cells();
        let mut vertex_of = vec![u32::MAX; cells[0] * cells[1] * cells[2]];
        let mut positions = Vec::new();
        const EDGES: [([usize; 3], [usize; 3]); 12] = [
            ([0, 0, 0], [1, 0, 0]),
            ([0, 1, 0], [1, 1, 0]),
            ([0, 0, 1], [1, 0, 1]),
            ([0, 1, 1], [1, 1, 1]),
            ([0, 0, 0], [0, 1, 0]),
            ([1, 0, 0], [1, 1, 0]),
            ([0, 0, 1], [0, 1, 1]),
            ([1, 0, 1], [1, 1, 1]),
            ([0, 0, 0], [0, 0, 1]),
            ([1, 0, 0], [1, 0, 1]),
            ([0, 1, 0], [0, 1, 1]),
            ([1, 1, 0], [1, 1, 1]),
        ];
        for i in 0..cells[0] {
            for j in 0..cells[1] {
                for k in 0..cells[2] {
                    let mut sum = DVec3::ZERO;
                    let mut count = 0;
                    for (a, b) in EDGES {
                        let (ia, ib) = (
                            node(i + a[0], j + a[1], k + a[2]),
                            node(i + b[0], j + b[1], k + b[2]),
                        );
                        let (da, db) = (sdf[ia], sdf[ib]);
                        if (da < 0.0) != (db < 0.0) {
                            let t = da / (da - db);
                            let pa = pos(i + a[0], j + a[1], k + a[2]);
                            let pb = pos(i + b[0], j + b[1], k + b[2]);
                            sum += pa + (pb - pa) * t;
                            count += 1;
                        }
                    }
                    if count > 0 {
                        vertex_of[self.cell_id(i, j, k)] = positions.len() as u32;
                        positions.push(sum / count as f64);
                    }
                }
            }
        }
        (vertex_of, positions)
    }

    /// One quad per sign-changing grid edge with four cells around it,
    /// facing out of the level set.
    fn quads(&self, vertex_of: &[u32]) -> Vec<[u32; 4]> {
        let n = self.n;
        let (inside, cell_id) = (
            |i, j, k| self.inside(i, j, k),
            |i, j, k| self.cell_id(i, j, k),
        );
        let mut quads = Vec::new();
        for i in 0..n[0] {
            for j in 0..n[1] {
                for k in 0..n[2] {
                    let here = inside(i, j, k);
                    // Edge along x: cells (i, j-1..j, k-1..k).
                    if i + 1 < n[0]
                        && j >= 1
                        && k >= 1
                        && j < n[1] - 1
                        && k < n[2] - 1
                        && here != inside(i + 1, j, k)
                    {
                        let c = [
                            cell_id(i, j - 1, k - 1),
                            cell_id(i, j, k - 1),
                            cell_id(i, j, k),
                            cell_id(i, j - 1, k),
                        ];
                        push_quad(&mut quads, vertex_of, c, here);
                    }
                    if j + 1 < n[1]
                        && i >= 1
                        && k >= 1
                        && i < n[0] - 1
                        && k < n[2] - 1
                        && here != inside(i, j + 1, k)
                    {
                        let c = [
                            cell_id(i - 1, j, k - 1),
                            cell_id(i - 1, j, k),
                            cell_id(i, j, k),
                            cell_id(i, j, k - 1),
                        ];
                        push_quad(&mut quads, vertex_of, c, here);
                    }
                    if k + 1 < n[2]
                        && i >= 1
                        && j >= 1
                        && i < n[0] - 1
                        && j < n[1] - 1
                        && here != inside(i, j, k + 1)
                    {
                        let c = [
                            cell_id(i - 1, j - 1, k),
                            cell_id(i, j - 1, k),
                            cell_id(i, j, k),
                            cell_id(i - 1, j, k),
                        ];
                        push_quad(&mut quads, vertex_of, c, here);
                    }
                }
            }
        }
        quads
    }
}

/// Adds the quad over cells `c` (counter-clockwise about the edge's positive
/// axis), reversed when the edge runs from outside to inside.
fn push_quad(quads: &mut Vec<[u32; 4]>, vertex_of: &[u32], c: [usize; 4], inside_first: bool) {
    let q = c.map(|id| vertex_of[id]);
    if q.contains(&u32::MAX) {
        return;
    }
    if inside_first {
        quads.push(q);
    } else {
        quads.push([q[0], q[3], q[2], q[1]]);
    }
}

#[cfg(test)]
pub(crate) mod tests_support {
    use glam::DVec3;

    /// The six faces of a box as quads of its corners (corner i has x at hi
    /// when bit 0 is set, y with bit 1, z with bit 2), wound outwards.
    pub(crate) const BOX_FACES: [[usize; 4]; 6] = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];

    /// Corner `i` of an axis-aligned box (see [`BOX_FACES`]).
    fn corner(lo: DVec3, hi: DVec3, i: usize) -> DVec3 {
        DVec3::new(
            if i & 1 == 1 { hi.x } else { lo.x },
            if i & 2 == 2 { hi.y } else { lo.y },
            if i & 4 == 4 { hi.z } else { lo.z },
        )
    }

    /// An axis-aligned box as 12 outward triangles.
    pub(crate) fn box_tris(lo: DVec3, hi: DVec3) -> Vec<[DVec3; 3]> {
        let c = |i: usize| corner(lo, hi, i);
        BOX_FACES
            .iter()
            .flat_map(|f| [[c(f[0]), c(f[1]), c(f[2])], [c(f[0]), c(f[2]), c(f[3])]])
            .collect()
    }

    /// An axis-aligned box as a closed mesh of 8 corners and 12 outward
    /// triangles.
    pub(crate) fn box_mesh(lo: DVec3, hi: DVec3) -> crate::mesh::Mesh {
        let positions = (0..8).map(|i| corner(lo, hi, i)).collect();
        let triangles = BOX_FACES
            .iter()
            .flat_map(|f| [[f[0], f[1], f[2]], [f[0], f[2], f[3]]].map(|t| t.map(|i| i as u32)))
            .collect();
        crate::mesh::Mesh::from_triangles(positions, triangles)
    }
}

#[cfg(test)]
mod tests {
    use super::tests_support::box_tris;
    use super::*;
    use crate::mesh::Bvh;

    #[test]
    fn net_of_a_box_is_closed_and_outward() {
        let tris = box_tris(DVec3::ZERO, DVec3::new(1.0, 0.6, 0.4));
        let bvh = Bvh::new(&tris[..]);
        let wn = WindingNumber::new(&bvh);
        let net =
            surface_net(&bvh, &wn, DVec3::ZERO, DVec3::new(1.0, 0.6, 0.4), 0.13, 0.0).unwrap();
        assert!(net.quads.len() > 20);
        // Closed: every edge used twice, once each way.
        let mut edges = std::collections::BTreeMap::new();
        for q in &net.quads {
            for e in 0..4 {
                *edges.entry((q[e], q[(e + 1) % 4])).or_insert(0) += 1;
            }
        }
        for (&(a, b), &n) in &edges {
            assert_eq!(n, 1);
            assert_eq!(edges.get(&(b, a)), Some(&1));
        }
        // Outward: the signed volume (divergence theorem) is positive and
        // close to the box's.
        let vol: f64 = net
            .quads
            .iter()
            .map(|q| {
                let p = q.map(|i| net.positions[i as usize]);
                (p[0].dot(p[1].cross(p[2])) + p[0].dot(p[2].cross(p[3]))) / 6.0
            })
            .sum();
        assert!((vol - 0.24).abs() < 0.06, "{vol}");
    }
}
