//! Per-slab voxel grids and the adjacency of slabs, so that a simulation can
//! read across slab boundaries and see no seams.
//!
//! Each slab carries an n_t × n_t × n_n grid (tangential resolution n_t along
//! u and v, normal resolution n_n along w: the paper's future work of
//! independent resolutions; default 32³). Voxel (i, j, k) is centred at
//! local ((i + ½)/n_t, (j + ½)/n_t, (k + ½)/n_n).
//!
//! Slabs meet across the sides of their quads. Side s of a quad runs from its
//! corner s to corner s + 1: side 0 is v = 0 (along +u), 1 is u = 1 (+v),
//! 2 is v = 1 (-u), 3 is u = 0 (-v). Two consistently oriented quads traverse a
//! shared edge in opposite directions, so a halo voxel `along` = m, `depth`
//! = -1 - d beyond side s of slab A is voxel `along` = n_t - 1 - m, `depth` = d
//! inside side s' of slab B; k (across the surface) is the same in both, since
//! both are extruded from the same shared vertices. Edge neighbours (across a
//! cage vertex) are reached through two face steps; where the two routes
//! disagree (a vertex where other than four quads meet) the voxel is reported
//! missing and the 13-point fit (`super::laplacian`) drops that point.

use super::geometry::Slab;
use super::laplacian::{stencil_at, Stencil};
use glam::DVec3;
use std::collections::BTreeMap;

/// Slabs with their grids and face adjacency.
#[derive(Clone, Debug)]
pub struct SlabGrids {
    pub slabs: Vec<Slab>,
    /// Voxels along u and v.
    pub(crate) tangential: u32,
    /// Voxels along w.
    pub(crate) normal: u32,
    /// Per slab and side: the slab across it and that slab's side.
    pub(crate) neighbours: Vec<[Option<(u32, u8)>; 4]>,
}

/// A voxel: slab and (i, j, k) in its grid.
pub type VoxelId = (u32, [i32; 3]);

impl SlabGrids {
    /// Grids over the slabs of `quads` (one slab per quad, same order). Edges
    /// used by other than two quads have no neighbour.
    pub fn new(slabs: Vec<Slab>, quads: &[[u32; 4]], tangential: u32, normal: u32) -> Self {
        let mut edges: BTreeMap<(u32, u32), Vec<(u32, u8)>> = BTreeMap::new();
        for (q, quad) in quads.iter().enumerate() {
            for s in 0..4u8 {
                let (a, b) = (quad[s as usize], quad[(s as usize + 1) % 4]);
                edges
                    .entry((a.min(b), a.max(b)))
                    .or_default()
                    .push((q as u32, s));
            }
        }
        let mut neighbours = vec![[None; 4]; quads.len()];
        for uses in edges.values() {
            if let [x, y] = uses.as_slice() {
                neighbours[x.0 as usize][x.1 as usize] = Some(*y);
                neighbours[y.0 as usize][y.1 as usize] = Some(*x);
            }
        }
        SlabGrids {
            slabs,
            tangential: tangential.max(1),
            normal: normal.max(1),
            neighbours,
        }
    }

    pub fn voxels_per_slab(&self) -> usize {
        (self.tangential * self.tangential * self.normal) as usize
    }

    /// Linear index of (i, j, k) in a slab's grid: layer by layer along w
    /// (k slowest, j fastest), so that a layer of constant depth is one run
    /// of memory. The weathering happens in a thin skin at roughly constant
    /// depth in each slab; stored this way its voxels, links and pools are
    /// long runs that the processor streams, not one short piece per column.
    pub fn linear(&self, ijk: [i32; 3]) -> usize {
        let t = self.tangential as usize;
        (ijk[2] as usize * t + ijk[0] as usize) * t + ijk[1] as usize
    }

    /// (i, j, k) of a linear index ([`SlabGrids::linear`]).
    pub fn ijk(&self, l: usize) -> [i32; 3] {
        let t = self.tangential as usize;
        [((l / t) % t) as i32, (l % t) as i32, (l / (t * t)) as i32]
    }

    /// World position of a voxel centre.
    pub fn center(&self, slab: u32, ijk: [i32; 3]) -> DVec3 {
        let t = self.tangential as f64;
        let uvw = DVec3::new(
            (ijk[0] as f64 + 0.5) / t,
            (ijk[1] as f64 + 0.5) / t,
            (ijk[2] as f64 + 0.5) / self.normal as f64,
        );
        self.slabs[slab as usize].point(uvw)
    }

    /// (along, depth) of (i, j) relative to side s; depth < 0 is outside.
    fn to_side(&self, s: u8, ij: [i32; 2]) -> [i32; 2] {
        let n = self.tangential as i32;
        match s {
            0 => [ij[0], ij[1]],
            1 => [ij[1], n - 1 - ij[0]],
            2 => [n - 1 - ij[0], n - 1 - ij[1]],
            _ => [n - 1 - ij[1], ij[0]],
        }
    }

    fn onto_side(&self, s: u8, ad: [i32; 2]) -> [i32; 2] {
        let n = self.tangential as i32;
        match s {
            0 => [ad[0], ad[1]],
            1 => [n - 1 - ad[1], ad[0]],
            2 => [n - 1 - ad[0], n - 1 - ad[1]],
            _ => [ad[1], n - 1 - ad[0]],
        }
    }

    /// One face step: (i, j) outside side s of `slab` in the neighbour's grid.
    fn cross(&self, slab: u32, s: u8, ij: [i32; 2]) -> Option<(u32, [i32; 2])> {
        let (b, sb) = self.neighbours[slab as usize][s as usize]?;
        let [along, depth] = self.to_side(s, ij);
        let n = self.tangential as i32;
        let mapped = [n - 1 - along, -1 - depth];
        Some((b, self.onto_side(sb, mapped)))
    }

    /// The voxel that the (possibly out-of-range) index `ijk` of `slab` names:
    /// itself, or the voxel of a neighbour across a side or a vertex. `None`
    /// beyond the inner and outer shells, at open edges and where the routes
    /// around an irregular vertex disagree.
    pub fn resolve(&self, slab: u32, ijk: [i32; 3]) -> Option<VoxelId> {
        let n = self.tangential as i32;
        if ijk[2] < 0 || ijk[2] >= self.normal as i32 {
            return None;
        }
        let inside = |c: i32| (0..n).contains(&c);
        let side_of = |ij: [i32; 2], axis: usize| -> Option<u8> {
            match (axis, ij[axis]) {
                (0, c) if c < 0 => Some(3),
                (0, c) if c >= n => Some(1),
                (1, c) if c < 0 => Some(0),
                (1, c) if c >= n => Some(2),
                _ => None,
            }
        };
        let ij = [ijk[0], ijk[1]];
        let done = |s: u32, ij: [i32; 2]| {
            (inside(ij[0]) && inside(ij[1])).then_some((s, [ij[0], ij[1], ijk[2]]))
        };
        match (side_of(ij, 0), side_of(ij, 1)) {
            (None, None) => Some((slab, ijk)),
            (Some(s), None) | (None, Some(s)) => {
                let (b, ij2) = self.cross(slab, s, ij)?;
                done(b, ij2)
            }
            (Some(su), Some(sv)) => {
                // Two routes around the vertex; they must agree.
                let route = |first: u8, second_axis: usize| -> Option<VoxelId> {
                    let (b, ij2) = self.cross(slab, first, ij)?;
                    let s2 = side_of(ij2, 0).or(side_of(ij2, 1));
                    let _ = second_axis;
                    let (c, ij3) = self.cross(b, s2?, ij2)?;
                    done(c, ij3)
                };
                let a = route(su, 1)?;
                let b = route(sv, 0)?;
                (a == b).then_some(a)
            }
        }
    }

    /// The 13-point stencil of every voxel (`None` where it cannot be fitted),
    /// slab by slab in linear order, over positions resolved across slabs.
    pub fn stencils(&self) -> Vec<Vec<Option<Stencil>>> {
        use rayon::prelude::*;
        (0..self.slabs.len() as u32)
            .into_par_iter()
            .map(|s| self.slab_stencils(s))
            .collect()
    }

    /// The stencils of slab `s`'s voxels, in [`SlabGrids::linear`] order
    /// (one slab at a time: all of a sphinx-sized lattice's at once would
    /// take 2.5 GB).
    pub fn slab_stencils(&self, s: u32) -> Vec<Option<Stencil>> {
        let mut out = vec![None; self.voxels_per_slab()];
        for i in 0..self.tangential as i32 {
            for j in 0..self.tangential as i32 {
                for k in 0..self.normal as i32 {
                    let pos = |x: [i32; 3]| self.resolve(s, x).map(|(b, y)| self.center(b, y));
                    out[self.linear([i, j, k])] = stencil_at(pos, [i, j, k]);
                }
            }
        }
        out
    }

    /// Whether every point of the voxel's 13-point stencil exists.
    pub fn full_stencil(&self, slab: u32, ijk: [i32; 3], st: &Stencil) -> bool {
        st.offsets.iter().all(|o| {
            self.resolve(slab, [ijk[0] + o[0], ijk[1] + o[1], ijk[2] + o[2]])
                .is_some()
        })
    }

    /// One explicit step u += dt Δu on the voxels whose full stencil exists
    /// (the others are held fixed: Dirichlet). `u[slab][linear]`.
    pub fn diffuse_step(
        &self,
        stencils: &[Vec<Option<Stencil>>],
        u: &[Vec<f64>],
        dt: f64,
    ) -> Vec<Vec<f64>> {
        let mut next = u.to_vec();
        for s in 0..self.slabs.len() {
            for i in 0..self.tangential as i32 {
                for j in 0..self.tangential as i32 {
                    for k in 0..self.normal as i32 {
                        let l = self.linear([i, j, k]);
                        let Some(st) = &stencils[s][l] else { continue };
                        if !self.full_stencil(s as u32, [i, j, k], st) {
                            continue;
                        }
                        let lap = st.apply([i, j, k], |x| {
                            self.resolve(s as u32, x)
                                .map_or(0.0, |(b, y)| u[b as usize][self.linear(y)])
                        });
                        next[s][l] += dt * lap;
                    }
                }
            }
        }
        next
    }
}

#[cfg(test)]
mod tests;
