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
        // Blocked nodes, a row along x at a time; a row far from every triangle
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
                    let face =
                        i == 0 || j == 0 || k == 0 || i + 1 == nx || j + 1 == ny || k + 1 == nz;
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
    use crate::slab::cage::nets::tests_support::box_tris;

    /// Triangles of an axis-aligned box, outward (`flip` turns them inward,
    /// for the wall of a void inside a solid).
    fn box_mesh(lo: DVec3, hi: DVec3, flip: bool, tris: &mut Vec<[DVec3; 3]>) {
        for t in box_tris(lo, hi) {
            tris.push(if flip { [t[0], t[2], t[1]] } else { t });
        }
    }

    #[test]
    fn a_void_inside_a_cube_is_sealed_and_the_outside_is_not() {
        let mut tris = Vec::new();
        box_mesh(DVec3::ZERO, DVec3::ONE, false, &mut tris);
        box_mesh(DVec3::splat(0.3), DVec3::splat(0.6), true, &mut tris);
        let bvh = Bvh::new(&tris[..]);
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
    fn a_well_open_at_the_top_is_not_sealed_and_closed_it_is() {
        // A cube with a well [0.3, 0.7]² × [0.4, 1] cut from its top, and
        // the same cube with the well closed 0.1 below the top (a void).
        let q = DVec3::new(0.5, 0.5, 0.7);
        let mut open = box_tris(DVec3::ZERO, DVec3::ONE);
        // Triangles 2 and 3 of a box are its face at z = hi.
        open.drain(2..4);
        let mut well = Vec::new();
        box_mesh(
            DVec3::new(0.3, 0.3, 0.4),
            DVec3::new(0.7, 0.7, 1.0),
            true,
            &mut well,
        );
        well.drain(2..4);
        open.extend(well);
        let o = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        let i = [(0.3, 0.3), (0.7, 0.3), (0.7, 0.7), (0.3, 0.7)];
        let at = |(x, y): (f64, f64)| DVec3::new(x, y, 1.0);
        for k in 0..4 {
            let (a, b, c, d) = (at(o[k]), at(o[(k + 1) % 4]), at(i[(k + 1) % 4]), at(i[k]));
            open.push([a, b, c]);
            open.push([a, c, d]);
        }
        let bvh = Bvh::new(&open[..]);
        let wn = WindingNumber::new(&bvh);
        assert!(wn.at(q) < 0.5, "the well is air");
        let ext = Exterior::new(&bvh, DVec3::ZERO, DVec3::ONE, 0.025);
        assert!(!ext.sealed(&wn, q));
        let mut closed = Vec::new();
        box_mesh(DVec3::ZERO, DVec3::ONE, false, &mut closed);
        box_mesh(
            DVec3::new(0.3, 0.3, 0.4),
            DVec3::new(0.7, 0.7, 0.9),
            true,
            &mut closed,
        );
        let bvh = Bvh::new(&closed[..]);
        let wn = WindingNumber::new(&bvh);
        let ext = Exterior::new(&bvh, DVec3::ZERO, DVec3::ONE, 0.025);
        assert!(ext.sealed(&wn, q));
    }
}
