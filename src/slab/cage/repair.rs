//! Making a cage valid (no slab inverted, no two slabs overlapping) and then
//! as complete as validity allows (every surface sample inside a slab).
//!
//! Validity comes first and is kept as an invariant: [`make_valid`] shrinks
//! the extents of offending slabs until none is left (as the extents go to
//! zero a slab tends to its surface quad, which is valid when the quad faces
//! its columns, see [`super::shell::worst_corner`]); [`raise_for_coverage`]
//! then raises extents towards uncovered samples and takes back every raise
//! that would break validity. What it cannot repair (a quad that does not
//! face its columns, or a slab shrunk to a sheet of no thickness, which the
//! scaled Jacobian cannot see: [`degenerate`]) the cage builder takes out
//! with [`remove_slabs`].

use super::Cage;
use crate::mesh::Bvh;
use crate::slab::geometry::Slab;
use crate::slab::index::{self, SlabIndex};
use glam::DVec3;
use rayon::prelude::*;

/// Scaled Jacobian at or below which a slab counts as inverted.
pub const MIN_SCALED_JACOBIAN: f64 = 0.02;

/// Ratio of the longest to the shortest of the slab's axes at its centre
/// (|∂x/∂u|, |∂x/∂v|, |∂x/∂w|) above which it counts as having no extent
/// along one of them. The scaled Jacobian cannot see this (it is scale
/// free): [`make_valid`] shrinks an overlapping slab's extents towards its
/// surface quad, and one shrunk 0.7 a few dozen times is a sheet 1e-13 of
/// its width thick, which passes every check but covers nothing and gives
/// a simulation voxels of no volume. Cages on the shared meshes stay under
/// 40 (about 15 at 300 slabs), while such sheets come out near 1e15 (the
/// tuning record: docs/cage.md, section "Degenerate slabs left out").
pub const DEGENERATE_ASPECT: f64 = 1e6;

/// Whether `slab` has (next to) no extent along one of its axes
/// ([`DEGENERATE_ASPECT`]).
pub fn degenerate(slab: &Slab) -> bool {
    !(slab.aspect([1, 1, 1]) <= DEGENERATE_ASPECT)
}

/// Lattice coordinates of the check points: near the corners (1/64, the
/// voxel centres of a 32³ grid) and through the middle.
const CHECK: [f64; 5] = [1.0 / 64.0, 0.25, 0.5, 0.75, 63.0 / 64.0];

/// The smallest scaled Jacobian at the check points of the lower (w < ½)
/// and upper halves of `slab`.
pub fn halves(slab: &Slab) -> (f64, f64) {
    index::scaled_jacobian_halves(slab, &CHECK)
}

/// Per slab: (lower half bad, upper half bad), counting overlaps (checked on
/// an n³ lattice) as both. Only slabs with `only[s]` are checked when given.
fn offenders(slabs: &[Slab], n: u32, only: Option<&[bool]>) -> Vec<(bool, bool)> {
    let mut bad: Vec<(bool, bool)> = slabs
        .par_iter()
        .enumerate()
        .map(|(s, slab)| {
            if only.is_some_and(|o| !o[s]) {
                return (false, false);
            }
            let (lo, hi) = halves(slab);
            (lo <= MIN_SCALED_JACOBIAN, hi <= MIN_SCALED_JACOBIAN)
        })
        .collect();
    let idx = SlabIndex::new(slabs);
    let pairs = match only {
        Some(changed) => index::overlapping_pairs_around(slabs, &idx, n, changed),
        None => index::overlapping_pairs(slabs, &idx, n),
    };
    for (a, b) in pairs {
        bad[a as usize] = (true, true);
        bad[b as usize] = (true, true);
    }
    bad
}

/// Shrinks the extents of inverted or overlapping slabs until there are
/// none: each round moves an offender's extents 30 % of the way to their
/// targets (the inner extent for a bad lower half, both for a bad upper half
/// or an overlap). For the first `core_rounds` rounds the targets are
/// `core` (inner, outer) per vertex, the stretch of the column around where
/// it meets the surface, so that shrinking keeps the surface covered; then
/// they are 0 (the cage's surface quad, valid when it faces its columns);
/// after `core_rounds` + 30 rounds offenders go to 1 % of that at once.
/// Returns the rounds used and the slabs still inverted or overlapping when
/// it gave up (after `core_rounds` + 34 rounds; empty when it did not):
/// their extents have decayed to about 1e-13 of what they were, slabs of no
/// thickness whose quads do not face their columns.
pub fn make_valid(
    cage: &mut Cage,
    n: u32,
    core: Option<&[(f64, f64)]>,
    core_rounds: u32,
) -> (u32, Vec<usize>) {
    let nv = cage.surface.positions.len();
    let core_rounds = if core.is_some() { core_rounds } else { 0 };
    let mut rounds = 0;
    // After the first full check only slabs with a changed vertex can have
    // turned bad (an overlap between a changed and an unchanged slab shows
    // in the changed one's lattice).
    let mut changed: Option<Vec<bool>> = None;
    loop {
        let slabs = cage.slabs();
        let bad = offenders(&slabs, n, changed.as_deref());
        if !bad.iter().any(|&(a, b)| a || b) {
            return (rounds, Vec::new());
        }
        rounds += 1;
        if rounds > core_rounds + 34 {
            // Whatever is left cannot be shrunk away (its quad does not face
            // its columns); stop rather than loop.
            let left = (0..bad.len()).filter(|&s| bad[s].0 || bad[s].1).collect();
            return (rounds, left);
        }
        let keep = if rounds > core_rounds + 30 { 0.01 } else { 0.7 };
        let mut touch = vec![(false, false); nv];
        for (q, &(lo, hi)) in cage.surface.quads.iter().zip(&bad) {
            for &v in q {
                let t = &mut touch[v as usize];
                t.0 |= lo || hi;
                t.1 |= hi;
            }
        }
        changed = Some(
            cage.surface
                .quads
                .iter()
                .map(|q| q.iter().any(|&v| touch[v as usize] != (false, false)))
                .collect(),
        );
        for (v, &(ti, to)) in touch.iter().enumerate() {
            let (ci, co) = match core {
                Some(c) if rounds <= core_rounds => c[v],
                _ => (0.0, 0.0),
            };
            if ti {
                cage.inner[v] = ci + keep * (cage.inner[v] - ci);
            }
            if to {
                cage.outer[v] = co + keep * (cage.outer[v] - co);
            }
        }
    }
}

/// Takes the slabs `remove` (indices into the quads, ascending) out of the
/// cage, and with them the vertices no other slab uses; the rest keep their
/// order. Their quads' centres are added to `Cage::removed`. For what [`make_valid`] could not repair: a slab of no thickness
/// covers no surface, and a simulation cannot step on it.
pub fn remove_slabs(cage: &mut Cage, remove: &[usize]) {
    if remove.is_empty() {
        return;
    }
    let mut gone = vec![false; cage.surface.quads.len()];
    for &s in remove {
        gone[s] = true;
        let q = cage.surface.quads[s].map(|v| cage.surface.positions[v as usize]);
        cage.removed.push((q[0] + q[1] + q[2] + q[3]) / 4.0);
    }
    let quads: Vec<[u32; 4]> = cage
        .surface
        .quads
        .iter()
        .zip(&gone)
        .filter(|(_, &g)| !g)
        .map(|(q, _)| *q)
        .collect();
    let mut used = vec![false; cage.surface.positions.len()];
    for q in &quads {
        for &v in q {
            used[v as usize] = true;
        }
    }
    let mut map = vec![u32::MAX; used.len()];
    let mut next = 0u32;
    for (v, &u) in used.iter().enumerate() {
        if u {
            map[v] = next;
            next += 1;
        }
    }
    fn kept<T: Copy>(values: &[T], used: &[bool]) -> Vec<T> {
        values
            .iter()
            .zip(used)
            .filter(|(_, &u)| u)
            .map(|(x, _)| *x)
            .collect()
    }
    cage.surface.positions = kept(&cage.surface.positions, &used);
    cage.normals = kept(&cage.normals, &used);
    cage.inner = kept(&cage.inner, &used);
    cage.outer = kept(&cage.outer, &used);
    cage.surface.quads = quads.iter().map(|q| q.map(|v| map[v as usize])).collect();
}

/// A BVH over the cage's surface quads, two triangles each (triangle t is
/// quad t / 2), to find the quad nearest a sample.
pub fn surface_bvh(cage: &Cage) -> Bvh {
    let tris: Vec<[DVec3; 3]> = cage
        .surface
        .quads
        .iter()
        .flat_map(|q| {
            let p = q.map(|i| cage.surface.positions[i as usize]);
            [[p[0], p[1], p[2]], [p[0], p[2], p[3]]]
        })
        .collect();
    Bvh::new(&tris[..])
}

/// Raises the extents of the nearest quad's vertices where a surface sample
/// lies outside every slab (past the sample's offset along the column by 30 %
/// of the column's length, up to the `limits` (inner, outer) per vertex),
/// keeping only the raises that leave every slab valid. Whether anything changed.
///
/// The nearest quad is the one whose slab holds the sample in (u, v)
/// ([`holding_quad`]) where the sample lies beside the slab of the quad
/// nearest it on the cage's surface: raising that one's extents would not
/// reach it, while the slab that holds it in (u, v) grows over it (the
/// tuning record: docs/cage.md, section "Holding quad").
///
/// `open` holds the indices of the samples to test (all at first); it is
/// left holding those still outside every slab, since raising extents does
/// not uncover a sample that was covered.
pub fn raise_for_coverage(
    cage: &mut Cage,
    samples: &[(DVec3, f64)],
    open: &mut Vec<usize>,
    limits: &[(f64, f64)],
    n: u32,
) -> bool {
    let slabs = cage.slabs();
    let idx = SlabIndex::new(&slabs);
    let missed: Vec<usize> = open
        .par_iter()
        .copied()
        .filter(|&i| idx.locate(samples[i].0).is_none())
        .collect();
    tracing::debug!(
        "{} of {} samples outside every slab",
        missed.len(),
        samples.len()
    );
    *open = missed.clone();
    if missed.is_empty() {
        return false;
    }
    let shell = surface_bvh(cage);
    let old = (cage.inner.clone(), cage.outer.clone());
    let nv = cage.surface.positions.len();
    let of_vertex = super::shell::quads_of_vertices(&cage.surface);
    let mut raised = vec![false; nv];
    let targets: Vec<(usize, Option<usize>)> = missed
        .par_iter()
        .map(|&m| {
            let x = samples[m].0;
            let q = shell.closest(x).map(|h| h.triangle as usize / 2);
            (m, q.map(|q| holding_quad(cage, &slabs, &of_vertex, q, x)))
        })
        .collect();
    for (m, qi) in targets {
        let Some(qi) = qi else {
            continue;
        };
        let x = samples[m].0;
        let quad = cage.surface.quads[qi];
        for &v in &quad {
            let v = v as usize;
            // Offset along the column from the cage's surface point; the
            // slab spans [-inner, outer] (outer may be negative).
            let off = (x - cage.surface.positions[v]).dot(cage.normals[v]);
            let pad = 0.3 * (cage.inner[v] + cage.outer[v]).max(0.0);
            if off > cage.outer[v] {
                let new = (off + pad).min(limits[v].1);
                if new > cage.outer[v] {
                    cage.outer[v] = new;
                    raised[v] = true;
                }
            } else if -off > cage.inner[v] {
                let new = (-off + pad).min(limits[v].0);
                if new > cage.inner[v] {
                    cage.inner[v] = new;
                    raised[v] = true;
                }
            }
        }
    }
    if !raised.contains(&true) {
        return false;
    }
    // Take back raises that break validity: halving towards the old
    // extents three times, then all the way, then every raise.
    for attempt in 0..6 {
        let changed: Vec<bool> = cage
            .surface
            .quads
            .iter()
            .map(|q| q.iter().any(|&v| raised[v as usize]))
            .collect();
        let slabs = cage.slabs();
        let bad = offenders(&slabs, n, Some(&changed));
        if !bad.iter().any(|&(a, b)| a || b) {
            break;
        }
        if attempt == 5 {
            cage.inner = old.0;
            cage.outer = old.1;
            return false;
        }
        for (q, &(lo, hi)) in cage.surface.quads.iter().zip(&bad) {
            if !(lo || hi) {
                continue;
            }
            for &v in q {
                let v = v as usize;
                if !raised[v] {
                    continue;
                }
                if attempt < 3 {
                    cage.inner[v] = 0.5 * (cage.inner[v] + old.0[v]);
                    cage.outer[v] = 0.5 * (cage.outer[v] + old.1[v]);
                } else {
                    cage.inner[v] = old.0[v];
                    cage.outer[v] = old.1[v];
                    raised[v] = false;
                }
            }
        }
    }
    raised.contains(&true)
}

/// The quad whose slab's extents to raise for sample `x`, outside every
/// slab, given the quad `nearest` it on the cage's surface: that one, unless
/// `x` lies within the extents of all four of its columns (beside its slab,
/// where raising them does not reach it); then, of the slabs around its
/// corners, the one whose columns hold `x` (u, v within 1e-3 of the unit
/// square) and that it lies the least far past in w.
pub fn holding_quad(
    cage: &Cage,
    slabs: &[Slab],
    of_vertex: &[Vec<u32>],
    nearest: usize,
    x: DVec3,
) -> usize {
    let quad = cage.surface.quads[nearest];
    let beside = quad.iter().all(|&v| {
        let v = v as usize;
        let off = (x - cage.surface.positions[v]).dot(cage.normals[v]);
        off <= cage.outer[v] && -off <= cage.inner[v]
    });
    if !beside {
        return nearest;
    }
    let mut best = (f64::INFINITY, nearest);
    for &v in &quad {
        for &q in &of_vertex[v as usize] {
            let slab = &slabs[q as usize];
            let (lo, hi) = slab.bounds();
            let pad = DVec3::splat(0.5 * slab.size());
            if !(x.cmpge(lo - pad).all() && x.cmple(hi + pad).all()) {
                continue;
            }
            let inv = slab.inverse(x);
            if inv.residual > 1e-5 * slab.size() {
                continue;
            }
            let c = inv.uvw;
            let side = (-c.x).max(c.x - 1.0).max(-c.y).max(c.y - 1.0);
            let past = (-c.z).max(c.z - 1.0);
            if side <= 1e-3 && past < best.0 {
                best = (past, q as usize);
            }
        }
    }
    best.1
}

/// Moves the outer end of every column to `margin` above where it meets the
/// surface (`crossing[v]` below the cage's surface point). It lowers them
/// wherever the shell stands higher, so that slabs hug the surface (the
/// shell's level is 0.75 cell, far above a flat face of a coarse cage), and,
/// if `raise`, it also raises them wherever the shell stands lower (a fine
/// cage, whose shell lies under the margin), so that the slabs keep the
/// margin asked for above the surface. A move is taken back, halving
/// towards the old extents three times and then all the way, wherever it
/// would invert a slab, make two overlap, or uncover a sample of `samples`
/// that is covered now.
pub fn tighten(
    cage: &mut Cage,
    samples: &[(DVec3, f64)],
    crossing: &[f64],
    margin: f64,
    raise: bool,
    n: u32,
) {
    let old = cage.outer.clone();
    let nv = old.len();
    let slabs = cage.slabs();
    let idx = SlabIndex::new(&slabs);
    // Each covered sample with the slab it lies in: only a sample whose slab
    // changed can be lost.
    let covered: Vec<(usize, u32)> = (0..samples.len())
        .into_par_iter()
        .filter_map(|i| idx.locate(samples[i].0).map(|(s, _)| (i, s)))
        .collect();
    let mut moved = vec![false; nv];
    for v in 0..nv {
        let target = -(crossing[v] - margin);
        if target < cage.outer[v] || (raise && target > cage.outer[v]) {
            cage.outer[v] = target;
            moved[v] = true;
        }
    }
    if !moved.contains(&true) {
        return;
    }
    let shell = surface_bvh(cage);
    for attempt in 0..7 {
        let changed: Vec<bool> = cage
            .surface
            .quads
            .iter()
            .map(|q| q.iter().any(|&v| moved[v as usize]))
            .collect();
        let slabs = cage.slabs();
        let bad = offenders(&slabs, n, Some(&changed));
        let idx = SlabIndex::new(&slabs);
        let lost: Vec<usize> = covered
            .par_iter()
            .filter(|&&(i, s)| changed[s as usize] && idx.locate(samples[i].0).is_none())
            .map(|&(i, _)| i)
            .collect();
        let mut back = vec![false; nv];
        for (q, &(lo, hi)) in cage.surface.quads.iter().zip(&bad) {
            if lo || hi {
                for &v in q {
                    back[v as usize] = true;
                }
            }
        }
        for &i in &lost {
            if let Some(hit) = shell.closest(samples[i].0) {
                for &v in &cage.surface.quads[hit.triangle as usize / 2] {
                    back[v as usize] = true;
                }
            }
        }
        let todo: Vec<usize> = (0..nv).filter(|&v| back[v] && moved[v]).collect();
        if todo.is_empty() && bad.iter().all(|&(a, b)| !(a || b)) {
            tracing::debug!("tightened, {} samples stayed covered", covered.len());
            return;
        }
        if attempt == 6 || todo.is_empty() {
            cage.outer = old;
            return;
        }
        for v in todo {
            if attempt < 3 {
                cage.outer[v] = 0.5 * (cage.outer[v] + old[v]);
            } else {
                cage.outer[v] = old[v];
                moved[v] = false;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slab::cage::QuadMesh;

    /// A sheet of k × k quads over [0, 1]² at height `z`, columns along
    /// `up` (±z), inner extents `inner`, outer 0. Quads wind so that they
    /// face `up`.
    fn sheet(k: u32, z: f64, up: f64, inner: f64) -> Cage {
        let mut positions = Vec::new();
        for j in 0..=k {
            for i in 0..=k {
                positions.push(DVec3::new(i as f64 / k as f64, j as f64 / k as f64, z));
            }
        }
        let id = |i: u32, j: u32| j * (k + 1) + i;
        let quads = (0..k)
            .flat_map(|j| (0..k).map(move |i| (i, j)))
            .map(|(i, j)| {
                let q = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
                if up > 0.0 {
                    q
                } else {
                    [q[0], q[3], q[2], q[1]]
                }
            })
            .collect();
        let nv = positions.len();
        Cage {
            surface: QuadMesh { positions, quads },
            normals: vec![DVec3::new(0.0, 0.0, up); nv],
            inner: vec![inner; nv],
            outer: vec![0.0; nv],
            repair_rounds: 0,
            shell_level: None,
            removed: Vec::new(),
            relax_columns: 0,
            covered: 0.0,
        }
    }

    /// Two quads side by side in z = 0, A over x in [0, 1] and B over
    /// [1, 2]; the shared columns (x = 1) lean under A. A point under A's
    /// surface, within all four of A's extents but past its leaning side,
    /// lies in B's columns under B's shallow inner face: the holding quad is
    /// B. A point under A's inner face, in A's columns, keeps A.
    #[test]
    fn a_sample_beside_the_nearest_slab_raises_the_one_holding_it() {
        let positions = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(2.0, 1.0, 0.0),
        ];
        let lean = DVec3::new(0.5, 0.0, 1.0).normalize();
        let cage = Cage {
            surface: QuadMesh {
                positions,
                quads: vec![[0, 1, 2, 3], [1, 4, 5, 2]],
            },
            normals: vec![DVec3::Z, lean, lean, DVec3::Z, DVec3::Z, DVec3::Z],
            inner: vec![2.0, 2.0, 2.0, 2.0, 0.2, 0.2],
            outer: vec![0.1; 6],
            repair_rounds: 0,
            shell_level: None,
            removed: Vec::new(),
            relax_columns: 0,
            covered: 0.0,
        };
        let slabs = cage.slabs();
        let of_vertex = crate::slab::cage::shell::quads_of_vertices(&cage.surface);
        let beside = DVec3::new(0.9, 0.5, -1.5);
        // Outside both slabs: beside A, under B's inner face.
        let a = slabs[0].inverse(beside).uvw;
        let b = slabs[1].inverse(beside).uvw;
        assert!(a.x > 1.0 && (0.0..=1.0).contains(&a.z), "{a:?}");
        assert!((0.0..=1.0).contains(&b.x) && b.z < 0.0, "{b:?}");
        assert_eq!(holding_quad(&cage, &slabs, &of_vertex, 0, beside), 1);
        let under = DVec3::new(0.1, 0.5, -2.5);
        assert_eq!(holding_quad(&cage, &slabs, &of_vertex, 0, under), 0);
    }

    /// Samples on the plane z = `z` inside the unit square, equal areas.
    fn samples(z: f64) -> Vec<(DVec3, f64)> {
        (0..8)
            .flat_map(|j| (0..8).map(move |i| (i, j)))
            .map(|(i, j)| {
                let p = DVec3::new((i as f64 + 0.5) / 8.0, (j as f64 + 0.5) / 8.0, z);
                (p, 1.0 / 64.0)
            })
            .collect()
    }

    #[test]
    fn a_slab_that_cannot_be_repaired_is_taken_out() {
        // Four quads around the vertex 4; quad 0 (at vertex 0) winds against
        // its columns, so it is inverted at any extents.
        let mut cage = sheet(2, 0.0, 1.0, 0.2);
        let q = cage.surface.quads[0];
        cage.surface.quads[0] = [q[0], q[3], q[2], q[1]];
        let before: Vec<[DVec3; 4]> = cage.surface.quads[1..]
            .iter()
            .map(|q| q.map(|v| cage.surface.positions[v as usize]))
            .collect();
        let (_, left) = make_valid(&mut cage, 4, None, 0);
        assert_eq!(left, vec![0]);
        remove_slabs(&mut cage, &left);
        assert_eq!(cage.removed, vec![DVec3::new(0.25, 0.25, 0.0)]);
        assert_eq!(cage.surface.quads.len(), 3);
        // Vertex 0 served quad 0 alone; the rest keep their points.
        assert_eq!(cage.surface.positions.len(), 8);
        assert_eq!(cage.inner.len(), 8);
        let after: Vec<[DVec3; 4]> = cage
            .surface
            .quads
            .iter()
            .map(|q| q.map(|v| cage.surface.positions[v as usize]))
            .collect();
        assert_eq!(after, before);
        let slabs = cage.slabs();
        assert!(offenders(&slabs, 8, None).iter().all(|&(a, b)| !(a || b)));
        // The slabs left still have thickness away from the centre.
        assert!(slabs.iter().all(|s| halves(s).0 > MIN_SCALED_JACOBIAN));
        assert!(cage.inner.iter().any(|&i| i > 0.1));
    }

    #[test]
    fn a_slab_shrunk_to_no_thickness_is_degenerate() {
        // The scaled Jacobian is blind to thickness; the aspect is not.
        for (inner, want) in [(0.2, false), (1e-4, false), (1e-13, true), (0.0, true)] {
            let slabs = sheet(1, 0.0, 1.0, inner).slabs();
            assert_eq!(degenerate(&slabs[0]), want, "{inner}");
            if inner > 0.0 {
                assert!(halves(&slabs[0]).0 > 0.99, "{inner}");
            }
        }
    }

    #[test]
    fn tightening_raises_a_low_shell_to_the_margin_only_when_asked() {
        // The surface is the plane z = 0; the shell stands 0.05 above it and
        // the margin asked for is 0.1, so the outer ends belong 0.05 above
        // the shell.
        let crossing = vec![0.05; 25];
        for raise in [false, true] {
            let mut cage = sheet(4, 0.05, 1.0, 0.2);
            tighten(&mut cage, &samples(0.0), &crossing, 0.1, raise, 4);
            for v in 0..cage.outer.len() {
                let top = cage.outer_point(v).z;
                let want = if raise { 0.1 } else { 0.05 };
                assert!((top - want).abs() < 1e-12, "raise {raise}: {top}");
            }
        }
        // A shell above the margin is lowered either way.
        let mut cage = sheet(4, 0.3, 1.0, 0.5);
        tighten(&mut cage, &samples(0.0), &[0.3; 25], 0.1, true, 4);
        assert!(cage.outer.iter().all(|&o| (o + 0.2).abs() < 1e-12));
    }

    #[test]
    fn a_raise_into_the_slabs_across_a_gap_is_taken_back() {
        // Two sheets face each other across an air gap z in (0, 0.12):
        // the lower one's surface is z = 0 (shell at 0.04), the upper one's
        // z = 0.12 (shell at 0.08, columns along -z). Raising both outer
        // ends to a margin of 0.1 would make them overlap in the gap.
        let lower = sheet(4, 0.04, 1.0, 0.2);
        let upper = sheet(4, 0.08, -1.0, 0.2);
        let nv = lower.surface.positions.len() as u32;
        let mut cage = lower.clone();
        cage.surface.positions.extend(&upper.surface.positions);
        cage.surface
            .quads
            .extend(upper.surface.quads.iter().map(|q| q.map(|v| v + nv)));
        cage.normals.extend(&upper.normals);
        cage.inner.extend(&upper.inner);
        cage.outer.extend(&upper.outer);
        let mut both = samples(0.0);
        both.extend(samples(0.12));
        let crossing = vec![0.04; cage.outer.len()];
        assert_eq!(offenders(&cage.slabs(), 4, None), vec![(false, false); 32]);
        tighten(&mut cage, &both, &crossing, 0.1, true, 8);
        let slabs = cage.slabs();
        assert!(
            offenders(&slabs, 8, None).iter().all(|&(a, b)| !(a || b)),
            "an inverted or overlapping slab is left"
        );
        let idx = SlabIndex::new(&slabs);
        assert!(both.iter().all(|s| idx.locate(s.0).is_some()));
        // Every vertex of a sheet moves alike: the lower sheet's top stays
        // under the upper sheet's bottom, and both rose part of the way.
        let top = cage.outer_point(0).z;
        let bottom = cage.outer_point(nv as usize).z;
        for v in 0..nv as usize {
            assert!((cage.outer_point(v).z - top).abs() < 1e-12);
            assert!((cage.outer_point(v + nv as usize).z - bottom).abs() < 1e-12);
        }
        assert!(
            top <= bottom && top > 0.04 && bottom < 0.08,
            "{top} {bottom}"
        );
    }
}
