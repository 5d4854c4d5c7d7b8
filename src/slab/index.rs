//! A uniform grid over the slabs' bounding boxes, to find the slabs that may
//! contain a point, and the measures of a cage: inversion, aspect, overlaps
//! and how much of the input surface lies inside slabs.

use super::geometry::Slab;
use glam::DVec3;
use rayon::prelude::*;

/// Local-coordinate margin within which a point counts as inside a slab when
/// measuring coverage (points on shared faces belong to both).
pub const INSIDE_EPS: f64 = 1e-6;
/// How far inside another slab (in its local coordinates) a point must lie
/// to count as an overlap: shared faces and rounding are not overlaps.
pub const OVERLAP_EPS: f64 = 1e-3;

/// Slab bounding boxes binned on a uniform grid.
pub struct SlabIndex<'a> {
    slabs: &'a [Slab],
    lo: DVec3,
    cell: f64,
    dims: [usize; 3],
    cells: Vec<Vec<u32>>,
    /// Per slab: its corners' bounding box and [`Hull`].
    boxes: Vec<(DVec3, DVec3)>,
    hulls: Vec<Hull>,
}

/// A box around a slab in its own frame (axes along its mean u edge, the
/// part of its mean v edge across that, and their cross product): the
/// corners' extents along each axis, padded by 1e-5 of the slab's size;
/// and the same extents along the normals of its six faces, padded by 1e-4.
/// A trilinear volume lies in the convex hull of its corners (its weights
/// are non-negative and sum to 1), so a point outside these nine slabs of
/// space is outside the slab, and the Newton inversion (with its fallback
/// of 125 seeds when the first try fails, as it mostly does for points
/// outside) need not run. A slab slanted across the world axes fills a
/// small part of its axis-aligned box; the box in its frame is much
/// tighter, and the faces' normals cut off what lies just beyond a curved
/// or tapered slab's faces, such as a surface sample under its inner shell.
/// The faces' bounds change no answer: every point [`SlabIndex::contains`]
/// accepts lies within 1.3e-5 of the size outside the corners' hull (a
/// residual of 1e-5 and coordinates [`INSIDE_EPS`] past the faces), inside
/// their padding (the box's padding is as it was before they were added).
#[derive(Clone, Copy, Debug)]
struct Hull {
    axes: [DVec3; 9],
    lo: [f64; 9],
    hi: [f64; 9],
}

impl Hull {
    fn new(s: &Slab) -> Self {
        let c = &s.corners;
        let du = c[1] - c[0] + c[3] - c[2] + c[5] - c[4] + c[7] - c[6];
        let dv = c[2] - c[0] + c[3] - c[1] + c[6] - c[4] + c[7] - c[5];
        let e0 = du.normalize_or(DVec3::X);
        let e1 = (dv - e0 * dv.dot(e0)).normalize_or(e0.any_orthonormal_vector());
        // The six faces' normals (the cross product of each face's
        // diagonals), zero where a face has collapsed.
        let face = |bit: usize| {
            // The other two bits of the corner index (u = 1, v = 2, w = 4).
            let (b1, b2) = match bit {
                1 => (2, 4),
                2 => (1, 4),
                _ => (1, 2),
            };
            [0, bit].map(|f| {
                let x = |i: usize, j: usize| c[f | (i * b1) | (j * b2)];
                (x(1, 1) - x(0, 0))
                    .cross(x(0, 1) - x(1, 0))
                    .normalize_or_zero()
            })
        };
        let [u0, u1] = face(1);
        let [v0, v1] = face(2);
        let [w0, w1] = face(4);
        let axes = [e0, e1, e0.cross(e1), u0, u1, v0, v1, w0, w1];
        // The box (first three axes) pads by 1e-5 of the slab's size, as
        // before; the faces' slabs by ten times that, more than any point
        // that `contains` accepts can lie outside the corners' hull.
        let size = s.size();
        let mut lo = [f64::INFINITY; 9];
        let mut hi = [f64::NEG_INFINITY; 9];
        for p in c {
            for a in 0..9 {
                let pad = if a < 3 { 1e-5 } else { 1e-4 } * size;
                let x = p.dot(axes[a]);
                lo[a] = lo[a].min(x - pad);
                hi[a] = hi[a].max(x + pad);
            }
        }
        Hull { axes, lo, hi }
    }

    fn holds(&self, p: DVec3) -> bool {
        (0..9).all(|a| {
            let x = p.dot(self.axes[a]);
            x >= self.lo[a] && x <= self.hi[a]
        })
    }
}

impl<'a> SlabIndex<'a> {
    pub fn new(slabs: &'a [Slab]) -> Self {
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        let mut mean = 0.0;
        for s in slabs {
            let (a, b) = s.bounds();
            lo = lo.min(a);
            hi = hi.max(b);
            mean += (b - a).max_element();
        }
        if slabs.is_empty() {
            return SlabIndex {
                slabs,
                lo: DVec3::ZERO,
                cell: 1.0,
                dims: [0; 3],
                cells: Vec::new(),
                boxes: Vec::new(),
                hulls: Vec::new(),
            };
        }
        mean /= slabs.len() as f64;
        // About one slab per cell, at most 64³ cells.
        let ext = hi - lo;
        let cell = mean.max(ext.max_element() / 64.0).max(f64::MIN_POSITIVE);
        let dims = [0, 1, 2].map(|a| ((ext[a] / cell).floor() as usize + 1).min(65));
        let mut cells = vec![Vec::new(); dims[0] * dims[1] * dims[2]];
        let mut index = SlabIndex {
            slabs,
            lo,
            cell,
            dims,
            cells: Vec::new(),
            boxes: slabs.iter().map(Slab::bounds).collect(),
            hulls: slabs.iter().map(Hull::new).collect(),
        };
        for (n, s) in slabs.iter().enumerate() {
            let (a, b) = s.bounds();
            let (ca, cb) = (index.cell_of(a), index.cell_of(b));
            for i in ca[0]..=cb[0] {
                for j in ca[1]..=cb[1] {
                    for k in ca[2]..=cb[2] {
                        cells[(i * dims[1] + j) * dims[2] + k].push(n as u32);
                    }
                }
            }
        }
        index.cells = cells;
        index
    }

    fn cell_of(&self, p: DVec3) -> [usize; 3] {
        let r = (p - self.lo) / self.cell;
        [0, 1, 2].map(|a| (r[a].max(0.0) as usize).min(self.dims[a].saturating_sub(1)))
    }

    /// Slabs whose bounding boxes meet the box [lo, hi] (ascending, once
    /// each).
    pub fn meeting(&self, lo: DVec3, hi: DVec3) -> Vec<u32> {
        if self.cells.is_empty() {
            return Vec::new();
        }
        let (ca, cb) = (self.cell_of(lo), self.cell_of(hi));
        let mut found = Vec::new();
        for i in ca[0]..=cb[0] {
            for j in ca[1]..=cb[1] {
                for k in ca[2]..=cb[2] {
                    let list = &self.cells[(i * self.dims[1] + j) * self.dims[2] + k];
                    found.extend(list.iter().copied().filter(|&s| {
                        let (a, b) = self.boxes[s as usize];
                        a.cmple(hi).all() && b.cmpge(lo).all()
                    }));
                }
            }
        }
        found.sort_unstable();
        found.dedup();
        found
    }

    /// Slabs whose bounding box and hull (`Hull`) contain `p`.
    pub fn candidates(&self, p: DVec3) -> impl Iterator<Item = u32> + '_ {
        let list: &[u32] = if self.cells.is_empty() {
            &[]
        } else {
            let c = self.cell_of(p);
            &self.cells[(c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]]
        };
        list.iter().copied().filter(move |&s| self.may_hold(s, p))
    }

    /// Whether slab `s`'s bounding box and [`Hull`] contain `p` (the cheap
    /// tests before the inverse map).
    fn may_hold(&self, s: u32, p: DVec3) -> bool {
        let (a, b) = self.boxes[s as usize];
        p.cmpge(a).all() && p.cmple(b).all() && self.hulls[s as usize].holds(p)
    }

    /// The first slab (lowest index) containing `p`, with its local coordinates.
    pub fn locate(&self, p: DVec3) -> Option<(u32, DVec3)> {
        self.candidates(p)
            .find_map(|s| self.contains(s, p).map(|uvw| (s, uvw)))
    }

    /// The local coordinates of `p` in slab `s` if it lies there (inverse
    /// within 1e-5 of the slab's size, coordinates within [`INSIDE_EPS`]).
    fn contains(&self, s: u32, p: DVec3) -> Option<DVec3> {
        if !self.hulls[s as usize].holds(p) {
            return None;
        }
        let slab = &self.slabs[s as usize];
        let inv = slab.inverse(p);
        (inv.residual <= 1e-5 * slab.size() && inv.inside(INSIDE_EPS)).then_some(inv.uvw)
    }

    /// [`SlabIndex::locate`] when it gives slab `s`: the local coordinates
    /// of `p` in `s` if `s` is the first slab containing it, else `None`.
    /// Inverts only `s` unless `p` lies in it, then the lower candidates.
    pub fn locate_as(&self, s: u32, p: DVec3) -> Option<DVec3> {
        let (a, b) = self.boxes[s as usize];
        if !(p.cmpge(a).all() && p.cmple(b).all()) {
            return None;
        }
        let uvw = self.contains(s, p)?;
        let lower = self
            .candidates(p)
            .take_while(|&c| c < s)
            .any(|c| self.contains(c, p).is_some());
        (!lower).then_some(uvw)
    }
}

/// Most area one surface sample of the measures stands for, as a share of
/// the whole surface: 1e-5, so that the coverage goal's 1e-4 is ten samples'
/// worth even on a coarse mesh (one of the teapot's triangles is 6e-4 of its
/// area, and four samples per triangle gave it samples of 1.6e-4).
pub const SAMPLE_AREA: f64 = 1e-5;

/// Sample points on a triangle mesh for the measures: [`samples_at`] with
/// at most [`SAMPLE_AREA`] of the whole area per sample.
pub fn surface_samples(tris: &[[DVec3; 3]]) -> Vec<(DVec3, f64)> {
    samples_at(tris, SAMPLE_AREA).0
}

/// Sample points on a triangle mesh: the centroids of the m² congruent
/// sub-triangles of each triangle, with their areas, and the index of each
/// sample's triangle. m is 2, or more where a triangle is large: the least m
/// that makes every sub-triangle at most `share` of the whole area
/// (`f64::INFINITY`: m = 2 everywhere, four samples per triangle).
pub fn samples_at(tris: &[[DVec3; 3]], share: f64) -> (Vec<(DVec3, f64)>, Vec<u32>) {
    let area_of = |t: &[DVec3; 3]| 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length();
    let total: f64 = tris.iter().map(area_of).sum();
    let most = share * total;
    let mut out = Vec::with_capacity(tris.len() * 4);
    let mut of = Vec::with_capacity(tris.len() * 4);
    for (n, t) in tris.iter().enumerate() {
        let area = area_of(t);
        let (a, b, c) = (t[0], t[1], t[2]);
        // The sub-triangles per side. Over the mesh, Σ m² is at most
        // 1/share + 2 √(n/share) + 4n for n triangles, whatever their sizes.
        let m = if most.is_finite() && most > 0.0 && area > 4.0 * most {
            (area / most).sqrt().ceil() as usize
        } else {
            2
        };
        if m == 2 {
            let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
            for s in [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]] {
                out.push(((s[0] + s[1] + s[2]) / 3.0, area * 0.25));
            }
            of.extend([n as u32; 4]);
            continue;
        }
        // Barycentric grid of step 1/m: "up" sub-triangles have their
        // centroid at ((i + 1/3)/m, (j + 1/3)/m), "down" ones at
        // ((i + 2/3)/m, (j + 2/3)/m).
        let (e1, e2) = (b - a, c - a);
        let each = area / (m * m) as f64;
        let mf = m as f64;
        for j in 0..m {
            for i in 0..m - j {
                let (u, v) = ((i as f64 + 1.0 / 3.0) / mf, (j as f64 + 1.0 / 3.0) / mf);
                out.push((a + e1 * u + e2 * v, each));
            }
        }
        for j in 0..m - 1 {
            for i in 0..m - 1 - j {
                let (u, v) = ((i as f64 + 2.0 / 3.0) / mf, (j as f64 + 2.0 / 3.0) / mf);
                out.push((a + e1 * u + e2 * v, each));
            }
        }
        of.resize(out.len(), n as u32);
    }
    (out, of)
}

/// Lattice spacing of the sealed-pocket fill, as a fraction of the mesh's
/// bounding-box diagonal.
pub const SEALED_SPACING: f64 = 1.0 / 256.0;

/// The surface samples a skin of slabs must cover, and the shares of the
/// area left out (fractions of the whole input surface area).
#[derive(Clone, Debug, PartialEq)]
pub struct Exposed {
    /// (point, area) of each sample that bounds the solid and faces air
    /// connected to the outside.
    pub samples: Vec<(DVec3, f64)>,
    /// Area of sheets buried inside (or floating outside) the solid.
    pub buried: f64,
    /// Area that bounds the solid but faces a sealed pocket of air
    /// ([`crate::mesh::exterior`]): the voids between stacked parts.
    pub sealed: f64,
}

/// The samples of [`samples_at`] (at most `share` of the area each) that
/// bound the solid and face the outside air. A sample bounds the solid where
/// the generalized winding number a distance `eps` off its triangle is
/// inside (> ½) on one side and outside on the other; sheets buried inside
/// the solid (the teapot's spout
/// and handle running on inside its body) or outside it are left out
/// (`buried`). Of those, samples whose air side is a sealed pocket (by a
/// flood fill of the outside air at [`SEALED_SPACING`] of the diagonal) are
/// left out too (`sealed`): no weather reaches them.
pub fn exposed_samples(
    tris: &[[DVec3; 3]],
    bvh: &crate::mesh::Bvh,
    winding: &crate::mesh::WindingNumber,
    eps: f64,
    share: f64,
) -> Exposed {
    exposed_with(tris, bvh, winding, eps, share, &mut None)
}

/// [`exposed_samples`] at each of `shares`, with one flood fill of the
/// outside air for all.
pub fn exposed_samples_at(
    tris: &[[DVec3; 3]],
    bvh: &crate::mesh::Bvh,
    winding: &crate::mesh::WindingNumber,
    eps: f64,
    shares: &[f64],
) -> Vec<Exposed> {
    let mut exterior = None;
    shares
        .iter()
        .map(|&share| exposed_with(tris, bvh, winding, eps, share, &mut exterior))
        .collect()
}

/// [`exposed_samples`], with the flood fill of the outside air made once
/// into `exterior` (`None` until a set of samples with an air side needs
/// it; it depends on the mesh alone, so every set gets what a fill of its
/// own would give).
fn exposed_with(
    tris: &[[DVec3; 3]],
    bvh: &crate::mesh::Bvh,
    winding: &crate::mesh::WindingNumber,
    eps: f64,
    share: f64,
    exterior: &mut Option<crate::mesh::exterior::Exterior>,
) -> Exposed {
    let (all, of) = samples_at(tris, share);
    let total: f64 = all.iter().map(|s| s.1).sum();
    let (lo, hi) = tris
        .iter()
        .flatten()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), p| {
            (a.min(*p), b.max(*p))
        });
    let diagonal = (hi - lo).length();
    // The air side of each bounding sample (None: buried or degenerate).
    let air: Vec<Option<DVec3>> = all
        .par_iter()
        .enumerate()
        .map(|(n, (p, _))| {
            let t = &tris[of[n] as usize];
            let nrm = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
            if nrm == DVec3::ZERO {
                return None;
            }
            let a = winding.inside(*p + nrm * eps);
            let b = winding.inside(*p - nrm * eps);
            (a != b).then_some(if a { -nrm } else { nrm })
        })
        .collect();
    if exterior.is_none() && diagonal > 0.0 && air.iter().any(Option::is_some) {
        *exterior = Some(crate::mesh::exterior::Exterior::new(
            bvh,
            lo,
            hi,
            SEALED_SPACING * diagonal,
        ));
    }
    let sealed: Vec<bool> = all
        .par_iter()
        .zip(&air)
        .map(|((p, _), a)| match (a, &*exterior) {
            (Some(n), Some(ext)) => ext.sealed(winding, *p + *n * (0.75 * ext.spacing())),
            _ => false,
        })
        .collect();
    let share = |keep: &dyn Fn(usize) -> bool| -> f64 {
        let a: f64 = (0..all.len()).filter(|&i| keep(i)).map(|i| all[i].1).sum();
        // (+ 0.0: an empty sum is -0.0.)
        if total > 0.0 {
            a / total + 0.0
        } else {
            0.0
        }
    };
    let buried = share(&|i| air[i].is_none());
    let sealed_share = share(&|i| air[i].is_some() && sealed[i]);
    let samples = (0..all.len())
        .filter(|&i| air[i].is_some() && !sealed[i])
        .map(|i| all[i])
        .collect();
    Exposed {
        samples,
        buried,
        sealed: sealed_share,
    }
}

/// Fraction of the total area of `samples` inside some slab, and the indices
/// of the samples outside every slab.
pub fn coverage(index: &SlabIndex, samples: &[(DVec3, f64)]) -> (f64, Vec<usize>) {
    let inside: Vec<bool> = samples
        .par_iter()
        .map(|(p, _)| index.locate(*p).is_some())
        .collect();
    let total: f64 = samples.iter().map(|s| s.1).sum();
    let covered: f64 = samples
        .iter()
        .zip(&inside)
        .filter(|(_, &i)| i)
        .map(|(s, _)| s.1)
        .sum();
    let missed = inside
        .iter()
        .enumerate()
        .filter(|(_, &i)| !i)
        .map(|(n, _)| n)
        .collect();
    let frac = if total > 0.0 { covered / total } else { 1.0 };
    (frac, missed)
}

/// The scaled Jacobian det J / (|J_u| |J_v| |J_w|) of `slab` at `uvw`: 1 for
/// a box, ≤ 0 where the slab is inverted (0 where a column vanishes).
pub fn scaled_jacobian(slab: &Slab, uvw: DVec3) -> f64 {
    let jm = slab.jacobian(uvw);
    let l = jm.col(0).length() * jm.col(1).length() * jm.col(2).length();
    if l > 0.0 {
        jm.determinant() / l
    } else {
        0.0
    }
}

/// The smallest [`scaled_jacobian`] at the voxel centres of a grid of `res`
/// cells per axis.
pub fn min_scaled_jacobian_res(slab: &Slab, res: [u32; 3]) -> f64 {
    let r = res.map(|n| n.max(1));
    let mut m = f64::INFINITY;
    for i in 0..r[0] {
        for j in 0..r[1] {
            for k in 0..r[2] {
                let c = (DVec3::new(i as f64, j as f64, k as f64) + 0.5)
                    / DVec3::new(r[0] as f64, r[1] as f64, r[2] as f64);
                m = m.min(scaled_jacobian(slab, c));
            }
        }
    }
    m
}

/// The smallest [`scaled_jacobian`] over the points (u, v, w) with every
/// coordinate in `coords`, on the lower (w < ½) and the upper half.
pub fn scaled_jacobian_halves(slab: &Slab, coords: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::INFINITY);
    for &u in coords {
        for &v in coords {
            for &w in coords {
                let s = scaled_jacobian(slab, DVec3::new(u, v, w));
                if w < 0.5 {
                    lo = lo.min(s);
                } else {
                    hi = hi.min(s);
                }
            }
        }
    }
    (lo, hi)
}

/// Pairs (a, b), a < b, of slabs where a cell centre of an n³ lattice of one
/// lies inside the other by more than [`OVERLAP_EPS`].
pub fn overlapping_pairs(slabs: &[Slab], index: &SlabIndex, n: u32) -> Vec<(u32, u32)> {
    lattice_overlaps(slabs, index, n, None, None)
}

/// The pairs of [`overlapping_pairs`] that hold a slab with `changed[s]`.
/// The lattice points of the changed slabs are tested against every slab,
/// and those of every other slab whose bounding box meets a changed one's
/// against the changed slabs: a slab that grew can swallow a neighbour's
/// lattice points while none of its own lies in that neighbour, so the
/// changed slabs' lattices alone miss such overlaps.
pub fn overlapping_pairs_around(
    slabs: &[Slab],
    index: &SlabIndex,
    n: u32,
    changed: &[bool],
) -> Vec<(u32, u32)> {
    let mut near = changed.to_vec();
    for (s, _) in changed.iter().enumerate().filter(|&(_, &c)| c) {
        let (lo, hi) = index.boxes[s];
        for b in index.meeting(lo, hi) {
            near[b as usize] = true;
        }
    }
    lattice_overlaps(slabs, index, n, Some(&near), Some(changed))
}

/// Pairs (a, b), a < b, where a cell centre of the n³ lattice of a slab
/// with `from[a]` lies deep inside another b; b is any slab, or when
/// `from` marks a slab without `changed[a]`, only those with `changed[b]`.
fn lattice_overlaps(
    slabs: &[Slab],
    index: &SlabIndex,
    n: u32,
    from: Option<&[bool]>,
    changed: Option<&[bool]>,
) -> Vec<(u32, u32)> {
    let n = n.max(1);
    let mut pairs: Vec<(u32, u32)> = (0..slabs.len())
        .into_par_iter()
        .flat_map_iter(|a| {
            let mut found = Vec::new();
            let rows = if from.is_some_and(|o| !o[a]) { 0 } else { n };
            // A neighbour of the changed slabs is tested against them only:
            // those whose bounding boxes meet its own, since its lattice
            // lies in its box. The same slabs `candidates` would give, less
            // the unchanged ones, without testing every slab of the cell.
            let against: Option<Vec<u32>> = match changed.filter(|c| !c[a]) {
                Some(c) if rows > 0 => {
                    let (lo, hi) = index.boxes[a];
                    Some(
                        index
                            .meeting(lo, hi)
                            .into_iter()
                            .filter(|&b| c[b as usize])
                            .collect(),
                    )
                }
                _ => None,
            };
            for i in 0..rows {
                for j in 0..n {
                    for k in 0..n {
                        let c = (DVec3::new(i as f64, j as f64, k as f64) + 0.5) / n as f64;
                        let p = slabs[a].point(c);
                        let mut test = |b: u32| {
                            if b as usize == a || found.contains(&b) {
                                return;
                            }
                            let sb = &slabs[b as usize];
                            let inv = sb.inverse(p);
                            let deep = inv.uvw.min_element() > OVERLAP_EPS
                                && inv.uvw.max_element() < 1.0 - OVERLAP_EPS;
                            if deep && inv.residual <= 1e-5 * sb.size() {
                                found.push(b);
                            }
                        };
                        match &against {
                            Some(list) => list
                                .iter()
                                .filter(|&&b| index.may_hold(b, p))
                                .for_each(|&b| test(b)),
                            None => index.candidates(p).for_each(test),
                        }
                    }
                }
            }
            found
                .into_iter()
                .map(move |b| ((a as u32).min(b), (a as u32).max(b)))
        })
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_of_samples_made_together_are_the_sets_made_apart() {
        // A unit box with a cavity (an inward box of side 0.4): the cavity's
        // walls bound the solid but face sealed air, 0.96 of 6.96 of the
        // area. The sets at two shares, made with one flood fill, are what
        // each gives alone.
        use crate::slab::cage::nets::tests_support::box_tris;
        let mut tris = box_tris(DVec3::ZERO, DVec3::ONE);
        tris.extend(
            box_tris(DVec3::splat(0.3), DVec3::splat(0.7))
                .into_iter()
                .map(|t| [t[0], t[2], t[1]]),
        );
        let bvh = crate::mesh::Bvh::new(&tris[..]);
        let winding = crate::mesh::WindingNumber::new(&bvh);
        let shares = [f64::INFINITY, 1e-3];
        let together = exposed_samples_at(&tris, &bvh, &winding, 1e-5, &shares);
        for (set, &share) in together.iter().zip(&shares) {
            assert_eq!(*set, exposed_samples(&tris, &bvh, &winding, 1e-5, share));
            assert!((set.sealed - 0.96 / 6.96).abs() < 1e-12, "{}", set.sealed);
            assert_eq!(set.buried, 0.0);
        }
        assert_eq!(together[0].samples.len(), 4 * 12);
        assert!(together[1].samples.len() > 10 * together[0].samples.len());
    }

    fn unit(at: DVec3) -> Slab {
        let inner = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y].map(|p| p + at);
        Slab::from_shells(inner, inner.map(|p| p + DVec3::Z))
    }

    #[test]
    fn the_faces_cut_off_what_the_frame_box_holds_beside_a_tapered_slab() {
        // Columns spread from the unit square at z = 0 to [-0.5, 1.5]² at
        // z = 1; beside the u = 0 face, at z = 0.1, the face is at x = -0.05.
        let inner = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let outer =
            inner.map(|p| (p - DVec3::new(0.5, 0.5, 0.0)) * 2.0 + DVec3::new(0.5, 0.5, 1.0));
        let slab = Slab::from_shells(inner, outer);
        let hull = Hull::new(&slab);
        let beside = DVec3::new(-0.4, 0.5, 0.1);
        let box_only = (0..3).all(|a| {
            let x = beside.dot(hull.axes[a]);
            x >= hull.lo[a] && x <= hull.hi[a]
        });
        assert!(box_only, "the frame box alone holds it");
        assert!(!hull.holds(beside));
        assert!(hull.holds(DVec3::new(-0.04, 0.5, 0.1)));
        assert!(slab.inverse(beside).uvw.x < 0.0);
    }

    proptest::proptest! {
        /// Every point of a distorted, tilted slab lies in its frame box
        /// (the box may only reject points outside the slab), and a point
        /// well outside the corners' hull is rejected.
        #[test]
        fn the_frame_box_holds_every_point_of_its_slab(
            jitter in proptest::collection::vec(-0.3f64..0.3, 24),
            tilt in 0.0f64..3.0,
            uvw in proptest::array::uniform3(0.0f64..=1.0),
        ) {
            let rot = glam::DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), tilt);
            let corners: [DVec3; 8] = std::array::from_fn(|c| {
                let base = DVec3::new((c & 1) as f64, ((c >> 1) & 1) as f64, 0.2 * (c >> 2) as f64);
                rot * (base + DVec3::new(jitter[3 * c], jitter[3 * c + 1], 0.3 * jitter[3 * c + 2]))
            });
            let slab = Slab::new(corners);
            let hull = Hull::new(&slab);
            proptest::prop_assert!(hull.holds(slab.point(DVec3::from(uvw))));
            // So does every point `contains` could accept: coordinates up to
            // INSIDE_EPS past a face, and a residual of 1e-5 of the size.
            let past = DVec3::from(uvw) * (1.0 + 2.0 * INSIDE_EPS) - DVec3::splat(INSIDE_EPS);
            let off = rot * DVec3::new(jitter[0], jitter[1], jitter[2]).normalize_or(DVec3::X);
            proptest::prop_assert!(hull.holds(slab.point(past) + off * (1e-5 * slab.size())));
            let centre = slab.point(DVec3::splat(0.5));
            proptest::prop_assert!(!hull.holds(centre + rot * DVec3::new(5.0, 0.0, 0.0)));
        }
    }

    #[test]
    fn large_triangles_are_sampled_finer_and_small_ones_as_before() {
        // One large triangle among 1,000 specks: its samples each stand for
        // at most SAMPLE_AREA of the whole, lie inside it, add up to its
        // area and estimate the area on one side of a line to 1/m.
        let big = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let mut tris = vec![big];
        for k in 0..1000 {
            let o = DVec3::new(2.0 + k as f64 * 1e-2, 0.0, 0.0);
            tris.push([o, o + DVec3::X * 1e-3, o + DVec3::Y * 2e-3]);
        }
        let total = 0.5 + 1000.0 * 1e-6;
        let samples = surface_samples(&tris);
        let of_big: Vec<&(DVec3, f64)> = samples.iter().filter(|s| s.0.x < 1.5).collect();
        let sum: f64 = of_big.iter().map(|s| s.1).sum();
        assert!((sum - 0.5).abs() < 1e-12, "{sum}");
        assert!(of_big
            .iter()
            .all(|s| s.1 <= SAMPLE_AREA * total * (1.0 + 1e-12)));
        assert!(of_big.len() > 90_000, "{}", of_big.len());
        assert!(of_big
            .iter()
            .all(|s| s.0.x > 0.0 && s.0.y > 0.0 && s.0.x + s.0.y < 1.0 && s.0.z == 0.0));
        let mean = of_big.iter().map(|s| s.0 * s.1).sum::<DVec3>() / sum;
        assert!(
            mean.distance(DVec3::new(1.0, 1.0, 0.0) / 3.0) < 1e-9,
            "{mean}"
        );
        let left: f64 = of_big.iter().filter(|s| s.0.x < 0.5).map(|s| s.1).sum();
        assert!((left / sum - 0.75).abs() < 0.005, "{}", left / sum);
        // A speck keeps the four midpoint-subdivision centroids.
        let [a, b, c] = tris[1];
        let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
        let want = [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
            .map(|t| (t[0] + t[1] + t[2]) / 3.0);
        let got: Vec<DVec3> = samples[of_big.len()..of_big.len() + 4]
            .iter()
            .map(|s| s.0)
            .collect();
        assert_eq!(got, want);
    }

    #[test]
    fn a_grown_slab_that_swallows_a_neighbour_overlaps_it() {
        // A slab grown to [0, 10]³ around a unit slab at its centre: its 2³
        // lattice points (2.5 and 7.5 on each axis) all miss the small one,
        // whose lattice points all lie inside it.
        let big = {
            let inner =
                [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y].map(|p| p * 10.0);
            Slab::from_shells(inner, inner.map(|p| p + DVec3::Z * 10.0))
        };
        let slabs = vec![unit(DVec3::splat(4.5)), big, unit(DVec3::splat(20.0))];
        let index = SlabIndex::new(&slabs);
        assert_eq!(overlapping_pairs(&slabs, &index, 2), vec![(0, 1)]);
        // Only the big one changed: its own lattice misses the overlap, the
        // neighbours' lattices find it; the far slab is not tested.
        let changed = [false, true, false];
        let own = lattice_overlaps(&slabs, &index, 2, Some(&changed), None);
        assert!(own.is_empty(), "{own:?}");
        assert_eq!(
            overlapping_pairs_around(&slabs, &index, 2, &changed),
            vec![(0, 1)]
        );
        // An overlap between two unchanged slabs is not reported.
        let twins = vec![
            unit(DVec3::ZERO),
            unit(DVec3::new(0.5, 0.0, 0.0)),
            unit(DVec3::X * 5.0),
        ];
        let index = SlabIndex::new(&twins);
        assert_eq!(overlapping_pairs(&twins, &index, 4), vec![(0, 1)]);
        assert!(overlapping_pairs_around(&twins, &index, 4, &[false, false, true]).is_empty());
        assert_eq!(
            overlapping_pairs_around(&twins, &index, 4, &[true, false, false]),
            vec![(0, 1)]
        );
    }

    proptest::proptest! {
        /// Around the changed slabs, the overlaps are those of the whole
        /// cage that hold a changed slab: none missed, none invented.
        #[test]
        fn the_overlaps_around_changed_slabs_are_the_whole_cages_that_hold_one(
            at in proptest::collection::vec((0.0..3.0f64, 0.0..3.0f64, 0.0..1.5f64), 2..9),
            mask in proptest::collection::vec(proptest::bool::ANY, 9),
        ) {
            let slabs: Vec<Slab> = at.iter().map(|&(x, y, z)| unit(DVec3::new(x, y, z))).collect();
            let changed = &mask[..slabs.len()];
            let index = SlabIndex::new(&slabs);
            let want: Vec<(u32, u32)> = overlapping_pairs(&slabs, &index, 3)
                .into_iter()
                .filter(|&(a, b)| changed[a as usize] || changed[b as usize])
                .collect();
            proptest::prop_assert_eq!(overlapping_pairs_around(&slabs, &index, 3, changed), want);
        }
    }

    #[test]
    fn neighbours_do_not_overlap_and_shifted_copies_do() {
        let slabs = vec![
            unit(DVec3::ZERO),
            unit(DVec3::X),
            unit(DVec3::new(0.5, 0.5, 0.0)),
        ];
        let index = SlabIndex::new(&slabs);
        let pairs = overlapping_pairs(&slabs, &index, 4);
        assert_eq!(pairs, vec![(0, 2), (1, 2)]);
        assert_eq!(
            index.locate(DVec3::new(1.5, 0.2, 0.5)).map(|x| x.0),
            Some(1)
        );
        assert!(index.locate(DVec3::new(0.2, 0.2, 1.5)).is_none());
        let tri = [[
            DVec3::new(0.1, 0.1, 0.5),
            DVec3::new(0.9, 0.1, 0.5),
            DVec3::new(0.1, 0.9, 1.5),
        ]];
        let (frac, missed) = coverage(&index, &surface_samples(&tri));
        assert!(frac > 0.2 && frac < 0.8, "{frac}");
        assert!(!missed.is_empty());
    }
}
