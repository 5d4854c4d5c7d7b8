//! Angle-weighted pseudo-normals (Bærentzen and Aanæs 2005, "Signed distance
//! computation using the angle weighted pseudonormal"): the sign of
//! (p - c)·n, with c the closest point of the mesh to p and n the pseudo-normal
//! of the feature c lies on, is the inside/outside sign for a closed,
//! consistently oriented manifold mesh.
//!
//! Where the mesh is open, non-manifold or inconsistently oriented around the
//! feature, there is no pseudo-normal and the caller falls back to the winding
//! number.

use super::edges::Edges;
use crate::mesh::closest::Feature;
use crate::mesh::TriangleSource;
use glam::DVec3;

pub struct PseudoNormals {
    face: Vec<DVec3>,
    /// Per triangle and edge (a-b, b-c, c-a): the sum of the two unit face
    /// normals, or `None` where the edge is not shared by exactly two
    /// consistently oriented triangles.
    edge: Vec<[Option<DVec3>; 3]>,
    /// Per vertex: the angle-weighted normal, `None` on a boundary or
    /// non-manifold vertex.
    vertex: Vec<Option<DVec3>>,
}

impl PseudoNormals {
    /// `triangles` index into a vertex array of `vertex_count` entries.
    pub fn new<S: TriangleSource + ?Sized>(
        source: &S,
        triangles: &[[u32; 3]],
        vertex_count: usize,
        edges: &Edges,
    ) -> Self {
        let face: Vec<DVec3> = (0..triangles.len())
            .map(|t| {
                let [a, b, c] = source.triangle(t);
                (b - a).cross(c - a).normalize_or_zero()
            })
            .collect();
        let mut vertex_sum = vec![DVec3::ZERO; vertex_count];
        let mut vertex_ok = vec![true; vertex_count];
        let mut edge = Vec::with_capacity(triangles.len());
        for (ti, t) in triangles.iter().enumerate() {
            let corners = source.triangle(ti);
            let mut per_edge = [None; 3];
            for k in 0..3 {
                match edges.across[ti][k] {
                    Some(other) => per_edge[k] = Some(face[ti] + face[other as usize]),
                    None => {
                        vertex_ok[t[k] as usize] = false;
                        vertex_ok[t[(k + 1) % 3] as usize] = false;
                    }
                }
                // Angle at corner k.
                let p = corners[k];
                let u = corners[(k + 1) % 3] - p;
                let v = corners[(k + 2) % 3] - p;
                let angle = u.angle_between(v);
                if angle.is_finite() {
                    vertex_sum[t[k] as usize] += angle * face[ti];
                }
            }
            edge.push(per_edge);
        }
        let vertex = vertex_sum
            .into_iter()
            .zip(vertex_ok)
            .map(|(n, ok)| {
                if ok && n != DVec3::ZERO {
                    Some(n)
                } else {
                    None
                }
            })
            .collect();
        PseudoNormals { face, edge, vertex }
    }

    /// The pseudo-normal at a feature of triangle `t`, if the mesh is a
    /// consistent manifold there.
    pub fn at(&self, t: u32, corners: &[u32; 3], feature: Feature) -> Option<DVec3> {
        match feature {
            Feature::Face => Some(self.face[t as usize]).filter(|n| *n != DVec3::ZERO),
            Feature::Edge(e) => self.edge[t as usize][e as usize],
            Feature::Vertex(v) => self.vertex[corners[v as usize] as usize],
        }
    }
}
