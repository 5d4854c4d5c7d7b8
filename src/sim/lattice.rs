//! The simulation lattice: every voxel of every slab grid with its volume,
//! its edge lengths and its links to the voxels its 13-point stencil reaches,
//! inside its own slab and, through [`SlabGrids::resolve`], in the halo of the
//! slabs across its sides and vertices (Dorsey et al. 1999, section 4.3.5).
//!
//! # Conservative form of the 13-point operator
//!
//! The stencil of voxel a gives weights w_ab (1/m²) with Δu(a) ≈ Σ_b w_ab
//! (u_b − u_a). Used as is, the operator does not conserve: on a distorted
//! lattice w_ab V_a ≠ w_ba V_b. We solve with the symmetric conductances
//!
//!   G_ab = max(V_a w_ab, V_b w_ba, 0)      (meters),
//!
//! so that V_a du_a/dt = Σ_b G_ab c_ab (u_b − u_a) for a diffusion
//! coefficient c_ab. Every exchange between two voxels is one flux, counted
//! once with each sign, so the total Σ V u changes only through boundaries
//! (conservation to round-off). On an undistorted lattice G_ab = V w_ab
//! exactly; elsewhere the symmetrisation is first-order consistent. The
//! larger of the two is taken (not their mean) because a voxel on the inner
//! or outer shell has a one-sided stencil whose weight toward the interior
//! is unreliable (often near 0); the interior side's weight is the right
//! one there, and the two agree to first order elsewhere. Negative
//! stencil weights (strong shear) are dropped, which keeps the operator an
//! M-matrix: an explicit step within its bound obeys the maximum principle.
//! Voxels whose 13 points do not all exist (the inner and outer shells, open
//! edges, irregular cage vertices) cannot fit a one-sided Laplacian reliably;
//! they link to their axis neighbours with the two-point conductance V / L²
//! (L the distance between the centres): a no-flux border.
//!
//! # Halo exchange
//!
//! Voxels are numbered globally, slab-major: slab s holds the run
//! `s × per_slab .. (s + 1) × per_slab`, in grid order
//! ([`SlabGrids::linear`], [`Lattice::new`]) or by depth below the surface
//! ([`Lattice::skin_first`]; [`Lattice::index`] and [`Lattice::grid_index`]
//! map between them).
//! The halo of each slab (the neighbour voxels its stencils read across its
//! sides and vertices) is resolved once, here, through
//! [`SlabGrids::resolve`], into link indices; each step then reads the
//! neighbours' current values through them, which is the halo exchange:
//! fields flow across slab boundaries with no seams.

use crate::slab::grid::SlabGrids;
use crate::slab::laplacian::{Stencil, AXIS_OFFSETS};
use crate::slab::Slab;
use glam::DVec3;
use rayon::prelude::*;

/// No neighbour.
pub const NONE: u32 = u32::MAX;

/// The lattice of all slab voxels.
#[derive(Clone, Debug)]
pub struct Lattice {
    pub slabs: usize,
    pub per_slab: usize,
    pub tangential: u32,
    pub normal: u32,
    /// Voxel volume, m³ (det J at the centre over the voxel count).
    pub volume: Vec<f64>,
    /// Voxel centre, meters.
    pub center: Vec<DVec3>,
    /// Voxel edge lengths along u, v, w, meters.
    pub edge: Vec<[f64; 3]>,
    /// Axis neighbours +u, -u, +v, -v, +w, -w (global index or [`NONE`]).
    pub(crate) axis: Vec<[u32; 6]>,
    /// CSR: links of voxel a are `link_start[a]..link_start[a + 1]`.
    pub(crate) link_start: Vec<u32>,
    pub link_to: Vec<u32>,
    /// Symmetric conductance G_ab, meters.
    pub(crate) link_g: Vec<f64>,
    /// Distance between the two centres, meters.
    pub(crate) link_len: Vec<f64>,
    /// Lattice index of each voxel by grid position, `slab × per_slab +`
    /// [`SlabGrids::linear`]; empty when the two are the same (see
    /// [`Lattice::skin_first`]). A voxel stays in its slab's run either way.
    pub(crate) order: Vec<u32>,
    /// The inverse of `order`: grid position (`slab × per_slab +`
    /// [`SlabGrids::linear`]) of each lattice voxel; empty with `order`.
    pub(crate) grid: Vec<u32>,
}

impl Lattice {
    pub fn len(&self) -> usize {
        self.volume.len()
    }

    pub fn is_empty(&self) -> bool {
        self.volume.is_empty()
    }

    pub fn links(&self, a: usize) -> std::ops::Range<usize> {
        self.link_start[a] as usize..self.link_start[a + 1] as usize
    }

    /// Lattice index of voxel `l` ([`SlabGrids::linear`]) of slab `s`.
    #[inline]
    pub fn index(&self, s: usize, l: usize) -> usize {
        let g = s * self.per_slab + l;
        if self.order.is_empty() {
            g
        } else {
            self.order[g] as usize
        }
    }

    /// The voxel beneath voxel `l` of slab `s` (its −w axis neighbour) as a
    /// local index of the same slab, if it has one there.
    #[inline]
    pub(crate) fn beneath(&self, s: usize, l: usize) -> Option<usize> {
        match self.axis[s * self.per_slab + l][5] {
            NONE => None,
            b => (b as usize)
                .checked_sub(s * self.per_slab)
                .filter(|&b| b < self.per_slab),
        }
    }

    /// Grid position (`slab × per_slab +` [`SlabGrids::linear`]) of lattice
    /// voxel `a`.
    #[inline]
    pub fn grid_index(&self, a: usize) -> usize {
        if self.grid.is_empty() {
            a
        } else {
            self.grid[a] as usize
        }
    }

    /// `v`, one value per voxel in grid order (slab by slab, each in
    /// [`SlabGrids::linear`] order), in lattice order.
    pub fn from_grid_order<T: Copy + Default + Send + Sync>(&self, v: &[T]) -> Vec<T> {
        if self.order.is_empty() {
            return v.to_vec();
        }
        let mut out = vec![T::default(); v.len()];
        for (g, &x) in v.iter().enumerate() {
            out[self.order[g] as usize] = x;
        }
        out
    }

    /// The lattice of `grids` with each slab's voxels stored by depth below
    /// the stone's surface, the skin first: for column (i, j) of a slab let
    /// k_s be the outermost layer whose voxel has density ≥ ½ (n − 1 for a
    /// column with none); the voxel in layer k has depth d = k_s − k, and a
    /// slab's voxels are stored by increasing d, then in grid order.
    ///
    /// Why: water reaches only a thin skin, and the surface crosses a median
    /// of 16 of a slab's 32 layers on the sphinx-sized bunny (the cage
    /// follows a simplified shape), so in grid order ([`Lattice::new`]) the
    /// voxels a step visits are short pieces scattered through half of the
    /// slab. By depth, the surface and the few layers under it are one run
    /// of memory, with their links and pools. The physics is the same; sums
    /// over links and voxels are taken in the new order, so the bytes differ
    /// from those of grid order in the last bits. The erosion draws are
    /// keyed by grid position ([`Lattice::grid_index`]), so they fall on the
    /// same voxels in either order.
    pub fn skin_first(grids: &SlabGrids, density: &[Vec<f32>]) -> Lattice {
        let per = grids.voxels_per_slab();
        let (t, n) = (grids.tangential as usize, grids.normal as usize);
        let layer = t * t;
        let mut order = vec![0u32; per * grids.slabs.len()];
        order.par_chunks_mut(per).enumerate().for_each(|(s, out)| {
            let dens = density.get(s);
            let at = |l: usize| dens.and_then(|d| d.get(l)).copied().unwrap_or(0.0);
            // Layer k of a slab is the run [k t², (k + 1) t²).
            let top: Vec<usize> = (0..layer)
                .map(|c| {
                    (0..n)
                        .rev()
                        .find(|&k| at(k * layer + c) >= 0.5)
                        .unwrap_or(n - 1)
                })
                .collect();
            // d + n − 1 in 0..2n − 1: count, offsets, then place in
            // grid order within each depth.
            let depth = |l: usize| top[l % layer] + n - 1 - l / layer;
            let mut start = vec![0usize; 2 * n];
            for l in 0..per {
                start[depth(l) + 1] += 1;
            }
            for d in 0..2 * n - 1 {
                start[d + 1] += start[d];
            }
            for (l, o) in out.iter_mut().enumerate() {
                let d = depth(l);
                *o = (s * per + start[d]) as u32;
                start[d] += 1;
            }
        });
        Lattice::ordered(grids, order)
    }

    /// The lattice of `grids` (stencils fitted over positions resolved
    /// across slabs), voxels in grid order.
    pub fn new(grids: &SlabGrids) -> Lattice {
        Lattice::ordered(grids, Vec::new())
    }

    /// The lattice of `grids` with voxel `g` (grid order) at `order[g]`
    /// (empty: at g).
    fn ordered(grids: &SlabGrids, order: Vec<u32>) -> Lattice {
        let per_slab = grids.voxels_per_slab();
        let slabs = grids.slabs.len();
        let parts: Vec<PerSlab> = (0..slabs)
            .into_par_iter()
            .map(|s| PerSlab::of(grids, s))
            .collect();
        let total = slabs * per_slab;
        let map = |g: u32| {
            if g == NONE || order.is_empty() {
                g
            } else {
                order[g as usize]
            }
        };
        let mut volume = vec![0.0; total];
        let mut center = vec![DVec3::ZERO; total];
        let mut edge = vec![[0.0; 3]; total];
        let mut axis = vec![[NONE; 6]; total];
        // Unordered pairs; the larger of the two directed contributions.
        let mut pairs: Vec<(u32, u32, f64)> = Vec::new();
        for (s, p) in parts.into_iter().enumerate() {
            for l in 0..per_slab {
                let a = map((s * per_slab + l) as u32) as usize;
                volume[a] = p.volume[l];
                center[a] = p.center[l];
                edge[a] = p.edge[l];
                axis[a] = p.axis[l].map(map);
            }
            pairs.extend(p.directed.into_iter().map(|(a, b, c)| {
                let (a, b) = (map(a), map(b));
                (a.min(b), a.max(b), c)
            }));
        }
        let merged = merge_pairs(pairs);
        let links = Links::of(total, &merged, &center);
        let mut grid = vec![0u32; if order.is_empty() { 0 } else { total }];
        for (g, &a) in order.iter().enumerate() {
            grid[a as usize] = g as u32;
        }
        Lattice {
            slabs,
            per_slab,
            tangential: grids.tangential,
            normal: grids.normal,
            volume,
            center,
            edge,
            axis,
            link_start: links.start,
            link_to: links.to,
            link_g: links.g,
            link_len: links.len,
            grid,
            order,
        }
    }
}

/// One slab's voxels before they are put in the lattice's order: volumes,
/// centres, edges, axis neighbours and the directed conductances.
struct PerSlab {
    volume: Vec<f64>,
    center: Vec<DVec3>,
    edge: Vec<[f64; 3]>,
    axis: Vec<[u32; 6]>,
    directed: Vec<(u32, u32, f64)>,
}

impl PerSlab {
    /// Slab `s` of `grids`, voxels in grid order.
    fn of(grids: &SlabGrids, s: usize) -> PerSlab {
        let (t, n) = (grids.tangential as i32, grids.normal as i32);
        let per_slab = grids.voxels_per_slab();
        let slab = &grids.slabs[s];
        let stencils = grids.slab_stencils(s as u32);
        let mut p = PerSlab {
            volume: vec![0.0; per_slab],
            center: vec![DVec3::ZERO; per_slab],
            edge: vec![[0.0; 3]; per_slab],
            axis: vec![[NONE; 6]; per_slab],
            directed: Vec::new(),
        };
        for i in 0..t {
            for j in 0..t {
                for k in 0..n {
                    p.voxel(grids, s, slab, &stencils, [i, j, k]);
                }
            }
        }
        p
    }

    /// Voxel `[i, j, k]` of slab `s`: its geometry, its axis neighbours, and
    /// its directed conductances (the stencil's positive weights times its
    /// volume, or two-point fluxes V / L² to the axis neighbours at a border).
    fn voxel(
        &mut self,
        grids: &SlabGrids,
        s: usize,
        slab: &Slab,
        stencils: &[Option<Stencil>],
        [i, j, k]: [i32; 3],
    ) {
        let (t, n) = (grids.tangential as i32, grids.normal as i32);
        let per_slab = grids.voxels_per_slab();
        let global = |(s, ijk): (u32, [i32; 3])| (s as usize * per_slab + grids.linear(ijk)) as u32;
        let p = self;
        let l = grids.linear([i, j, k]);
        let uvw = DVec3::new(
            (i as f64 + 0.5) / t as f64,
            (j as f64 + 0.5) / t as f64,
            (k as f64 + 0.5) / n as f64,
        );
        let jac = slab.jacobian(uvw);
        let vol = jac.determinant().abs() / (t * t * n) as f64;
        p.volume[l] = vol;
        p.center[l] = slab.point(uvw);
        p.edge[l] = [
            jac.col(0).length() / t as f64,
            jac.col(1).length() / t as f64,
            jac.col(2).length() / n as f64,
        ];
        for (d, o) in AXIS_OFFSETS.iter().enumerate() {
            p.axis[l][d] = grids
                .resolve(s as u32, [i + o[0], j + o[1], k + o[2]])
                .map_or(NONE, global);
        }
        let me = (s * per_slab + l) as u32;
        let full = stencils[l]
            .as_ref()
            .filter(|st| grids.full_stencil(s as u32, [i, j, k], st));
        match full {
            Some(st) => {
                for (o, &w) in st.offsets.iter().zip(&st.weights).skip(1) {
                    if w.is_nan() || w <= 0.0 {
                        continue;
                    }
                    if let Some(b) = grids.resolve(s as u32, [i + o[0], j + o[1], k + o[2]]) {
                        let b = global(b);
                        if b != me {
                            p.directed.push((me, b, vol * w));
                        }
                    }
                }
            }
            None => {
                // Border voxel: two-point fluxes to the
                // axis neighbours, V / L².
                for &b in &p.axis[l] {
                    if b == NONE || b == me {
                        continue;
                    }
                    let q = grids.center(
                        (b as usize / per_slab) as u32,
                        grids.ijk(b as usize % per_slab),
                    );
                    let d2 = q.distance_squared(p.center[l]);
                    if d2 > 0.0 {
                        p.directed.push((me, b, vol / d2));
                    }
                }
            }
        }
    }
}

/// The unordered pairs of `pairs` (a < b) merged, each with the larger of
/// its directed conductances, sorted by (a, b).
fn merge_pairs(mut pairs: Vec<(u32, u32, f64)>) -> Vec<(u32, u32, f64)> {
    // Entries that compare equal are equal to the bit, so an unstable
    // (parallel) sort gives the same order as a stable one.
    pairs.par_sort_unstable_by(|x, y| (x.0, x.1).cmp(&(y.0, y.1)).then(x.2.total_cmp(&y.2)));
    let mut merged: Vec<(u32, u32, f64)> = Vec::new();
    for (a, b, c) in pairs {
        match merged.last_mut() {
            Some(m) if m.0 == a && m.1 == b => m.2 = m.2.max(c),
            _ => merged.push((a, b, c)),
        }
    }
    merged
}

/// The links of every voxel, in compressed rows.
struct Links {
    start: Vec<u32>,
    to: Vec<u32>,
    g: Vec<f64>,
    len: Vec<f64>,
}

impl Links {
    /// The links of `total` voxels from the `merged` pairs, both ways, with
    /// their lengths between the voxels' `center`s.
    fn of(total: usize, merged: &[(u32, u32, f64)], center: &[DVec3]) -> Links {
        let mut count = vec![0u32; total + 1];
        for &(a, b, _) in merged {
            count[a as usize + 1] += 1;
            count[b as usize + 1] += 1;
        }
        for a in 0..total {
            count[a + 1] += count[a];
        }
        let link_start = count;
        let links = link_start[total] as usize;
        let mut fill = link_start.clone();
        let mut link_to = vec![0u32; links];
        let mut link_g = vec![0.0; links];
        let mut link_len = vec![0.0; links];
        // `merged` is sorted by (a, b): each voxel's links come out sorted by
        // neighbour for a (lower) and in increasing a for b.
        let mut put = |from: u32, to: u32, g: f64, len: f64| {
            let at = fill[from as usize] as usize;
            link_to[at] = to;
            link_g[at] = g;
            link_len[at] = len;
            fill[from as usize] += 1;
        };
        for &(a, b, g) in merged {
            let len = center[a as usize].distance(center[b as usize]);
            put(a, b, g, len);
            put(b, a, g, len);
        }
        Links {
            start: link_start,
            to: link_to,
            g: link_g,
            len: link_len,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slab::Slab;

    /// One box slab 1 × 1 × 0.5 m.
    pub(crate) fn box_grids(t: u32, n: u32) -> SlabGrids {
        let c = std::array::from_fn(|m| {
            DVec3::new(
                (m & 1) as f64,
                ((m >> 1) & 1) as f64,
                0.5 * ((m >> 2) & 1) as f64,
            )
        });
        SlabGrids::new(vec![Slab::new(c)], &[[0, 1, 2, 3]], t, n)
    }

    #[test]
    fn links_are_symmetric_and_volumes_add_up() {
        let g = box_grids(4, 3);
        let l = Lattice::new(&g);
        let v: f64 = l.volume.iter().sum();
        assert!((v - 0.5).abs() < 1e-12, "{v}");
        for a in 0..l.len() {
            for k in l.links(a) {
                let b = l.link_to[k] as usize;
                let back = l.links(b).find(|&m| l.link_to[m] as usize == a).unwrap();
                assert_eq!(l.link_g[k].to_bits(), l.link_g[back].to_bits());
                assert!(l.link_g[k] > 0.0);
            }
        }
        // An interior voxel of a box lattice links to its six axis neighbours
        // with G = V / h².
        let a = g.linear([1, 1, 1]);
        let h = 0.25;
        let gx = l
            .links(a)
            .find(|&k| l.link_to[k] as usize == g.linear([2, 1, 1]))
            .map(|k| l.link_g[k])
            .unwrap();
        assert!((gx - l.volume[a] / (h * h)).abs() < 1e-6 * gx, "{gx}");
    }
}
