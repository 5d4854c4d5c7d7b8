//! Where the pseudo-normal sign needs the winding number's confirmation.
//!
//! The angle-weighted pseudo-normal gives the exact inside/outside sign of a
//! closed, consistently oriented manifold mesh that does not overlap itself.
//! A leaf of the band is *risky* when that may not hold around it:
//! * the mesh has non-manifold or inconsistently oriented edges anywhere;
//! * the leaf is near a hole: within 1.2 R + (leaf half-diagonal) + band
//!   half-width of the centre of a boundary loop's bounding sphere (radius R).
//!   A spanning cap of the hole inside that sphere subtends at most
//!   2π(1 - √(1 - R²/D²)) seen from distance D, which moves w by less than
//!   0.25 once D > 1.155 R, so beyond it the closed-mesh sign stands;
//! * triangles of more than one connected component reach the leaf (parts
//!   may overlap, as the teapot's lid sits in its body).
//! Risky leaves check the winding number at the deepest voxel of each sign in
//! each of their 4³ octants; other leaves check it at their deepest inside and
//! outside voxel only (which still catches an inside-out component).

use glam::DVec3;
use std::collections::HashMap;

pub struct Risk {
    global: bool,
    component: Vec<u32>,
    /// Boundary loops as (centre, radius) in index space.
    holes: Vec<(DVec3, f64)>,
    reach_extra: f64,
}

impl Risk {
    pub fn new(tris: &[[DVec3; 3]], indices: &[[u32; 3]], vertex_count: usize, w: f64) -> Self {
        let mut uses: HashMap<(u32, u32), (u32, u32)> = HashMap::with_capacity(indices.len() * 3);
        for t in indices {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let e = uses.entry((a.min(b), a.max(b))).or_insert((0, 0));
                if a < b {
                    e.0 += 1
                } else {
                    e.1 += 1
                }
            }
        }
        let global = uses
            .values()
            .any(|&(f, b)| f + b > 2 || (f + b == 2 && f != 1));
        // Components of triangles (through shared vertices) and of boundary loops.
        let mut dsu = Dsu::new(vertex_count);
        for t in indices {
            dsu.union(t[0], t[1]);
            dsu.union(t[1], t[2]);
        }
        let component = indices.iter().map(|t| dsu.find(t[0])).collect();
        let mut loops = Dsu::new(vertex_count);
        let mut boundary: Vec<(u32, u32)> = uses
            .iter()
            .filter(|(_, &(f, b))| f + b == 1)
            .map(|(&e, _)| e)
            .collect();
        boundary.sort_unstable();
        for &(a, b) in &boundary {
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
        for &(a, b) in &boundary {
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
        Risk {
            global,
            component,
            holes,
            reach_extra: 3f64.sqrt() * 4.0 + w,
        }
    }

    /// Is the leaf with these triangles, centred at `centre` (index space), risky?
    pub fn risky(&self, centre: DVec3, list: &[u32]) -> bool {
        if self.global {
            return true;
        }
        if let Some(&first) = list.first() {
            let c = self.component[first as usize];
            if list.iter().any(|&t| self.component[t as usize] != c) {
                return true;
            }
        }
        self.holes
            .iter()
            .any(|(h, r)| centre.distance(*h) < 1.2 * r + self.reach_extra)
    }
}

struct Dsu(Vec<u32>);

impl Dsu {
    fn new(n: usize) -> Self {
        Dsu((0..n as u32).collect())
    }
    fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let p = self.0[x as usize];
            self.0[x as usize] = self.0[p as usize];
            x = p;
        }
        x
    }
    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.0[hi as usize] = lo;
        }
    }
}
