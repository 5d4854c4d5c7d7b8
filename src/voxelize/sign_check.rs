//! Where the pseudo-normal sign needs the winding number's confirmation.
//!
//! The angle-weighted pseudo-normal gives the exact inside/outside sign of a
//! closed, consistently oriented manifold mesh that does not overlap itself.
//! A leaf of the band is *in doubt* when that may not hold around it:
//! * the mesh has non-manifold or inconsistently oriented edges anywhere;
//! * the leaf is near a hole: within 1.2 R + (leaf half-diagonal) + band
//!   half-width of the centre of a boundary loop's bounding sphere (radius R).
//!   A spanning cap of the hole inside that sphere subtends at most
//!   2π(1 - √(1 - R²/D²)) seen from distance D, which moves w by less than
//!   0.25 once D > 1.155 R, so beyond it the closed-mesh sign stands;
//! * triangles of more than one connected component reach the leaf (parts
//!   may overlap, as the teapot's lid sits in its body).
//! * a closed component is inside out (negative signed volume): the winding
//!   number, not its normals, decides there.
//!
//! Leaves in doubt check the winding number at the deepest voxel of each sign in
//! each of their 4³ octants; other leaves take the pseudo-normal sign as it is.

use super::edges::Edges;
use crate::mesh::DisjointSets;
use glam::DVec3;
use std::collections::HashMap;

pub struct SignCheck {
    global: bool,
    component: Vec<u32>,
    inside_out: std::collections::HashSet<u32>,
    /// Boundary loops as (centre, radius) in index space.
    holes: Vec<(DVec3, f64)>,
    reach_extra: f64,
}

impl SignCheck {
    pub fn new(
        tris: &[[DVec3; 3]],
        indices: &[[u32; 3]],
        vertex_count: usize,
        w: f64,
        edges: &Edges,
    ) -> Self {
        let global = edges.defective;
        // Components of triangles (through shared vertices) and of boundary loops.
        let mut dsu = DisjointSets::new(vertex_count);
        for t in indices {
            dsu.union(t[0], t[1]);
            dsu.union(t[1], t[2]);
        }
        let component: Vec<u32> = indices.iter().map(|t| dsu.find(t[0])).collect();
        // Signed volume per component (divergence theorem); only meaningful
        // for closed ones, and open ones are handled as holes below.
        let mut volume: HashMap<u32, f64> = HashMap::new();
        for (c, t) in component.iter().zip(tris) {
            *volume.entry(*c).or_insert(0.0) += t[0].dot(t[1].cross(t[2])) / 6.0;
        }
        let inside_out: std::collections::HashSet<u32> = volume
            .iter()
            .filter(|(_, &v)| v < 0.0)
            .map(|(&c, _)| c)
            .collect();
        let mut loops = DisjointSets::new(vertex_count);
        let boundary = &edges.boundary;
        for &(a, b) in boundary {
            loops.union(a, b);
        }
        // Vertex positions in index space, from the triangles.
        let mut pos = vec![DVec3::ZERO; vertex_count];
        for (t, c) in indices.iter().zip(tris) {
            for k in 0..3 {
                pos[t[k] as usize] = c[k];
            }
        }
        let mut groups: std::collections::BTreeMap<u32, (DVec3, DVec3)> = Default::default();
        for &(a, b) in boundary {
            let root = loops.find(a);
            let g = groups
                .entry(root)
                .or_insert((DVec3::INFINITY, DVec3::NEG_INFINITY));
            for v in [a, b] {
                g.0 = g.0.min(pos[v as usize]);
                g.1 = g.1.max(pos[v as usize]);
            }
        }
        let holes = groups
            .values()
            .map(|(lo, hi)| (0.5 * (*lo + *hi), 0.5 * (*hi - *lo).length()))
            .collect();
        SignCheck {
            global,
            component,
            inside_out,
            holes,
            reach_extra: 3f64.sqrt() * 4.0 + w,
        }
    }

    /// Does the leaf with these triangles, centred at `centre` (index space),
    /// need the winding number to confirm its sign?
    pub fn needs_winding(&self, centre: DVec3, list: &[u32]) -> bool {
        if self.global {
            return true;
        }
        if let Some(&first) = list.first() {
            let c = self.component[first as usize];
            if self.inside_out.contains(&c) || list.iter().any(|&t| self.component[t as usize] != c)
            {
                return true;
            }
        }
        self.holes
            .iter()
            .any(|(h, r)| centre.distance(*h) < 1.2 * r + self.reach_extra)
    }
}
