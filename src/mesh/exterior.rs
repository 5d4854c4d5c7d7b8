//! The air outside a mesh that reaches the open world, and the pockets that
//! do not: closed voids between the stacked parts of a model (the chess
//! rook's base, ring and body enclose flat air gaps between them), or bubbles
//! left inside a solid. No rain, air or light reaches a sealed pocket, so the
//! weathering skin has nothing to do there.
//!
//! Method: a flood fill of the open nodes of a lattice of spacing h over the
//! mesh's bounds padded by two nodes. A node is *blocked* when a triangle
//! lies within r = 0.55 h of it. A segment between two 6-neighbours (length
//! h) that crosses the surface does so within h/2 of one end, so that end is
//! blocked: no path of open nodes crosses the surface, and the fill from the
//! lattice's boundary reaches exactly the air connected to the outside at
//! this resolution. What the fill does not reach and the winding number puts
//! outside the solid is a sealed pocket.
//!
//! Errors go one way only. A hole in the mesh wider than about h lets the
//! fill in (an open scan's hollow counts as outside: nothing is called
//! sealed), and a gap narrower than about 1.1 h has no open node at all
//! (its walls count as outside too). Only a pocket whose every way out is
//! narrower than 1.1 h while the pocket itself is wider is called sealed
//! though it is not: a bottle with a neck under a lattice spacing.

use super::{Bvh, WindingNumber};
use glam::{DVec3, IVec3};
use rayon::prelude::*;

/// Blocking radius as a fraction of the lattice spacing (over ½, see the
/// module comment).
const BLOCK: f64 = 0.55;

/// Most lattice nodes of one fill (about 64 MB of flags).
pub const MAX_NODES: usize = 64 << 20;

/// The reach of the outside air, on a lattice.
pub struct Exterior {
    origin: DVec3,
    h: f64,
    dims: [usize; 3],
    /// Per node: 0 blocked, 1 open but not reached, 2 reached from outside.
    state: Vec<u8>,
}

impl Exterior {
    /// The fill around `bvh`'s triangles inside the box `lo..hi` at spacing
    /// `h` (made coarser if the lattice would pass [`MAX_NODES`]).
    pub fn new(bvh: &Bvh, lo: DVec3, hi: DVec3, h: f64) -> Self {
        let mut h = h;
        let dims = loop {
            let d = ((hi - lo) / h).ceil().as_ivec3() + IVec3::splat(5);
            let n = d.x.max(1) as usize * d.y.max(1) as usize * d.z.max(1) as usize;
            if n <= MAX_NODES {
                break [d.x as usize, d.y as usize, d.z as usize];
            }
            h *= 1.26;
        };
        let origin = lo - DVec3::splat(2.0 * h);
        let r = BLOCK * h;
        let plane = dims[0] * dims[1];
        // Blocked nodes, a z-plane at a time; a row far from every triangle
        // (by the distance at its middle, 1-Lipschitz) is open without a
        // query per node.
        let mut state: Vec<u8> = vec![1; plane * dims[2]];
        state
            .par_chunks_mut(dims[0])
            .enumerate()
            .for_each(|(row, out)| {
                let (j, k) = (row % dims[1], row / dims[1]);
                let half = 0.5 * (dims[0] - 1) as f64 * h;
                let mid = origin + DVec3::new(half, j as f64 * h, k as f64 * h);
                if bvh.closest_within(mid, half + r).is_none() {
                    return;
                }
                for (i, s) in out.iter_mut().enumerate() {
                    let p = origin + DVec3::new(i as f64, j as f64, k as f64) * h;
                    if bvh.closest_within(p, r).is_some() {
                        *s = 0;
                    }
                }
            });
        let mut ext = Exterior {
            origin,
            h,
            dims,
            state,
        };
        ext.fill();
        ext
    }

    fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// Flood fill (6-connected) from every open node on the lattice's faces.
    fn fill(&mut self) {
        let [nx, ny, nz] = self.dims;
        let mut stack: Vec<usize> = Vec::new();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let face = i == 0 || j == 0 || k == 0 || i + 1 == nx || j + 1 == ny || k + 1 == nz;
                    let a = self.index(i, j, k);
                    if face && self.state[a] == 1 {
                        self.state[a] = 2;
                        stack.push(a);
                    }
                }
            }
        }
        let (sx, sy) = (1, nx);
        let sz = nx * ny;
        while let Some(a) = stack.pop() {
            let (i, j, k) = (a % nx, (a / nx) % ny, a / sz);
            let mut visit = |b: usize, st: &mut Vec<usize>| {
                if self.state[b] == 1 {
                    self.state[b] = 2;
                    st.push(b);
                }
            };
            if i > 0 {
                visit(a - sx, &mut stack);
            }
            if i + 1 < nx {
                visit(a + sx, &mut stack);
            }
            if j > 0 {
                visit(a - sy, &mut stack);
            }
            if j + 1 < ny {
                visit(a + sy, &mut stack);
            }
            if k > 0 {
                visit(a - sz, &mut stack);
            }
            if k + 1 < nz {
                visit(a + sz, &mut stack);
            }
        }
    }

    /// The lattice spacing used.
    pub fn spacing(&self) -> f64 {
        self.h
    }

    /// Whether the air at `q` (a point outside the solid) lies in a sealed
    /// pocket: no node of the lattice cell around q is reached from
    /// outside, and one of them is open and outside the solid (by the
    /// winding number). Points off the lattice are outside.
    pub fn sealed(&self, winding: &WindingNumber, q: DVec3) -> bool {
        let c = ((q - self.origin) / self.h).floor();
        if !(c.x >= 0.0 && c.y >= 0.0 && c.z >= 0.0) {
            return false;
        }
        let (i, j, k) = (c.x as usize, c.y as usize, c.z as usize);
        if i + 1 >= self.dims[0] || j + 1 >= self.dims[1] || k + 1 >= self.dims[2] {
            return false;
        }
        let mut pocket = false;
        for n in 0..8 {
            let (a, b, e) = (i + (n & 1), j + ((n >> 1) & 1), k + (n >> 2));
            match self.state[self.index(a, b, e)] {
                2 => return false,
                1 if !pocket => {
                    let p = self.origin + DVec3::new(a as f64, b as f64, e as f64) * self.h;
                    pocket = winding.at(p) < 0.5;
                }
                _ => {}
            }
        }
        pocket
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;

    /// Triangles of an axis-aligned box, outward (`flip` turns them inward,
    /// for the wall of a void inside a solid).
    fn box_mesh(lo: DVec3, hi: DVec3, flip: bool, mesh: &mut Mesh) {
        let base = mesh.positions.len() as u32;
        for n in 0..8 {
            mesh.positions.push(DVec3::new(
                if n & 1 == 0 { lo.x } else { hi.x },
                if n & 2 == 0 { lo.y } else { hi.y },
                if n & 4 == 0 { lo.z } else { hi.z },
            ));
        }
        let faces: [[u32; 4]; 6] = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        for f in faces {
            let f = f.map(|i| i + base);
            let (t1, t2) = ([f[0], f[1], f[2]], [f[0], f[2], f[3]]);
            for t in [t1, t2] {
                mesh.triangles
                    .push(if flip { [t[0], t[2], t[1]] } else { t });
            }
        }
    }

    #[test]
    fn a_void_inside_a_cube_is_sealed_and_the_outside_is_not() {
        let mut mesh = Mesh::from_triangles(Vec::new(), Vec::new());
        box_mesh(DVec3::ZERO, DVec3::ONE, false, &mut mesh);
        box_mesh(DVec3::splat(0.3), DVec3::splat(0.6), true, &mut mesh);
        let bvh = Bvh::new(&mesh);
        let wn = WindingNumber::new(&bvh);
        let ext = Exterior::new(&bvh, DVec3::ZERO, DVec3::ONE, 0.02);
        // Inside the void, and outside the cube.
        assert!(ext.sealed(&wn, DVec3::splat(0.45)));
        assert!(ext.sealed(&wn, DVec3::new(0.31, 0.45, 0.45)));
        assert!(!ext.sealed(&wn, DVec3::new(1.05, 0.5, 0.5)));
        assert!(!ext.sealed(&wn, DVec3::new(-0.03, 0.5, 0.5)));
        // In the solid: no open node outside the solid, so not a pocket.
        assert!(!ext.sealed(&wn, DVec3::splat(0.15)));
    }

    #[test]
    fn a_void_with_a_wide_door_is_not_sealed() {
        // A cup: a box whose top face is missing, so the fill runs in.
        let mut mesh = Mesh::from_triangles(Vec::new(), Vec::new());
        box_mesh(DVec3::ZERO, DVec3::ONE, false, &mut mesh);
        mesh.triangles.remove(2);
        mesh.triangles.remove(2);
        let bvh = Bvh::new(&mesh);
        let wn = WindingNumber::new(&bvh);
        let ext = Exterior::new(&bvh, DVec3::ZERO, DVec3::ONE, 0.05);
        assert!(!ext.sealed(&wn, DVec3::splat(0.5)));
    }
}
