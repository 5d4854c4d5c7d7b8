//! Cages of slabs around a mesh: automatic (a surface net of the signed
//! distance on a coarse grid, sized to the requested slab count or size) or
//! an artist's quad mesh, extruded along smoothed normals.
//!
//! The paper (section 4.1) fits slabs with interactive tools; a batch
//! pipeline cannot, so the automatic cage is built as follows.
//!
//! 1. Quads: [`nets::surface_net`] of the signed distance on a grid of cell c.
//!    For a slab count N the cell starts at c = √(A / N) (A the surface area)
//!    and is corrected by √(quads / N) until the count is within 10 % (at most
//!    six tries). We size the net directly rather than subdividing a coarser
//!    one with Catmull-Clark: a net at the final size follows thin parts that a
//!    coarser net would have lost.
//! 2. Projection: every vertex moves to its closest point on the mesh
//!    ([`crate::mesh::Bvh::closest`]), except the vertices of quads that the
//!    move would fold, which go back towards the net (halfway, five times,
//!    then all the way).
//! 3. Normals: area-weighted quad normals, smoothed by two rounds of
//!    averaging over the one-ring, then turned towards every quad they touch
//!    until the cosine with each is at least 0.3 (a slab's Jacobian changes
//!    sign with the extrusion direction against its quad, whatever the depth).
//! 4. Extrusion: inner point p - d n, outer point p + m n, with the inner depth
//!    d and the outer margin m (meters, or a fraction of the bounding-box
//!    diagonal; defaults 3 % and 1.5 %) limited per vertex by the local
//!    thickness: marching along ∓n, the depth stops before the closest point
//!    of the mesh jumps away from p (the medial axis, beyond which slabs from
//!    the other side of a thin part or a concavity would overlap), times 0.8.
//! 5. Coverage: samples of the surface that bounds the solid (see
//!    [`super::index::bounding_samples`]) outside every slab raise the extents
//!    of the nearest quad's vertices to 1.3 times their offset, up to the
//!    thickness limit marched to 3 times the requested extent or 15 % of the
//!    diagonal, whichever is more.
//! 6. Repair: slabs inverted at a voxel centre (scaled Jacobian ≤ 0.02) or
//!    overlapping another get their vertices' extents shrunk by 0.7 and their
//!    normals smoothed again and turned towards every quad they touch, for up
//!    to 8 rounds; steps 5 and 6 alternate three times.
//!
//! An artist's cage skips steps 1 and 2 and keeps the vertices where the
//! artist put them.

pub mod nets;

pub use nets::QuadMesh;

use super::geometry::Slab;
use super::index::{self, SlabIndex};
use crate::mesh::{Bvh, Mesh, WindingNumber};
use glam::DVec3;
use rayon::prelude::*;

/// A length in meters or as a fraction of the mesh's bounding-box diagonal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Length {
    Meters(f64),
    Fraction(f64),
}

impl Length {
    pub fn meters(self, diagonal: f64) -> f64 {
        match self {
            Length::Meters(m) => m,
            Length::Fraction(f) => f * diagonal,
        }
    }
}

/// How many slabs the automatic cage aims for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// About this many slabs.
    Count(u32),
    /// Slabs about this wide along the surface, meters.
    Size(f64),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CageOptions {
    pub target: Target,
    /// Inner depth below the surface (default 3 % of the diagonal).
    pub depth: Length,
    /// Outer margin above the surface (default 1.5 % of the diagonal).
    pub margin: Length,
    /// Lattice n³ at which inversion and overlaps are checked while repairing.
    pub check_resolution: u32,
}

impl Default for CageOptions {
    fn default() -> Self {
        CageOptions {
            target: Target::Count(300),
            depth: Length::Fraction(0.03),
            margin: Length::Fraction(0.015),
            check_resolution: 4,
        }
    }
}

/// Most slabs a cage may have.
pub const MAX_SLABS: u32 = 200_000;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CageError {
    #[error("the mesh has no triangles")]
    Empty,
    #[error("the mesh has zero extent")]
    Flat,
    #[error("slab count {0} must be between 1 and {MAX_SLABS}")]
    Count(u32),
    #[error("{what} {value} must be a positive finite length")]
    Length { what: &'static str, value: f64 },
    #[error("slab size {size} m is too small for this mesh (over {MAX_SLABS} slabs)")]
    TooFine { size: f64 },
    #[error("the surface net found no surface (is the mesh smaller than one cell?)")]
    NoSurface,
    #[error("cage quad {quad} has vertex index {index} out of range ({vertices} vertices)")]
    QuadIndex {
        quad: usize,
        index: u32,
        vertices: usize,
    },
}

/// An extruded cage: the surface quads, one normal and two extents per vertex.
#[derive(Clone, Debug, PartialEq)]
pub struct Cage {
    pub surface: QuadMesh,
    pub normals: Vec<DVec3>,
    /// Depth below the surface per vertex, meters.
    pub inner: Vec<f64>,
    /// Margin above the surface per vertex, meters.
    pub outer: Vec<f64>,
    /// Repair rounds used.
    pub repair_rounds: u32,
}

impl Cage {
    pub fn inner_point(&self, v: usize) -> DVec3 {
        self.surface.positions[v] - self.normals[v] * self.inner[v]
    }
    pub fn outer_point(&self, v: usize) -> DVec3 {
        self.surface.positions[v] + self.normals[v] * self.outer[v]
    }

    /// One slab per quad: w = 0 on the inner shell, 1 on the outer.
    pub fn slabs(&self) -> Vec<Slab> {
        self.surface
            .quads
            .iter()
            .map(|q| {
                let inner = q.map(|v| self.inner_point(v as usize));
                let outer = q.map(|v| self.outer_point(v as usize));
                Slab::from_shells(inner, outer)
            })
            .collect()
    }
}

fn check_length(what: &'static str, l: Length) -> Result<(), CageError> {
    let value = match l {
        Length::Meters(v) | Length::Fraction(v) => v,
    };
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(CageError::Length { what, value })
    }
}

/// Surface area and bounding-box diagonal.
fn measure(mesh: &Mesh) -> Result<(f64, DVec3, DVec3), CageError> {
    let (lo, hi) = mesh.bounds().ok_or(CageError::Empty)?;
    let area: f64 = mesh
        .triangles
        .iter()
        .map(|t| {
            let p = t.map(|i| mesh.positions[i as usize]);
            0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length()
        })
        .sum();
    if !((hi - lo).length() > 0.0) || !(area > 0.0) {
        return Err(CageError::Flat);
    }
    Ok((area, lo, hi))
}

/// The automatic cage of `mesh`.
pub fn automatic(mesh: &Mesh, options: &CageOptions) -> Result<Cage, CageError> {
    check_length("depth", options.depth)?;
    check_length("margin", options.margin)?;
    let (area, lo, hi) = measure(mesh)?;
    let bvh = Bvh::new(mesh);
    let winding = WindingNumber::new(&bvh);
    let net = match options.target {
        Target::Count(n) => {
            if n == 0 || n > MAX_SLABS {
                return Err(CageError::Count(n));
            }
            let mut cell = (area / n as f64).sqrt();
            let mut best: Option<QuadMesh> = None;
            for _ in 0..6 {
                let net = nets::surface_net(&bvh, &winding, lo, hi, cell)
                    .ok_or(CageError::TooFine { size: cell })?;
                let q = net.quads.len() as f64;
                let err = |m: &QuadMesh| (m.quads.len() as f64 / n as f64).ln().abs();
                let done = q > 0.0 && (q / n as f64 - 1.0).abs() <= 0.1;
                if best.as_ref().is_none_or(|b| err(&net) < err(b)) {
                    best = Some(net);
                }
                if done {
                    break;
                }
                cell *= if q > 0.0 {
                    (q / n as f64).sqrt().clamp(0.5, 2.0)
                } else {
                    0.5
                };
            }
            best.ok_or(CageError::NoSurface)?
        }
        Target::Size(s) => {
            if !(s.is_finite() && s > 0.0) {
                return Err(CageError::Length {
                    what: "slab size",
                    value: s,
                });
            }
            if area / (s * s) > 4.0 * MAX_SLABS as f64 {
                return Err(CageError::TooFine { size: s });
            }
            nets::surface_net(&bvh, &winding, lo, hi, s).ok_or(CageError::TooFine { size: s })?
        }
    };
    if net.quads.is_empty() {
        return Err(CageError::NoSurface);
    }
    if net.quads.len() > MAX_SLABS as usize {
        return Err(CageError::TooFine {
            size: (area / net.quads.len() as f64).sqrt(),
        });
    }
    let surface = project(&bvh, net);
    Ok(extrude(mesh, &bvh, surface, options, (hi - lo).length()))
}

/// The artist's cage `quads` extruded around `mesh` (vertices stay where the
/// artist put them).
pub fn artist(mesh: &Mesh, quads: QuadMesh, options: &CageOptions) -> Result<Cage, CageError> {
    check_length("depth", options.depth)?;
    check_length("margin", options.margin)?;
    let (_, lo, hi) = measure(mesh)?;
    if quads.quads.is_empty() {
        return Err(CageError::NoSurface);
    }
    if quads.quads.len() > MAX_SLABS as usize {
        return Err(CageError::Count(
            quads.quads.len().min(u32::MAX as usize) as u32
        ));
    }
    let nv = quads.positions.len();
    for (qi, q) in quads.quads.iter().enumerate() {
        if let Some(&bad) = q.iter().find(|&&i| i as usize >= nv) {
            return Err(CageError::QuadIndex {
                quad: qi,
                index: bad,
                vertices: nv,
            });
        }
    }
    let bvh = Bvh::new(mesh);
    Ok(extrude(mesh, &bvh, quads, options, (hi - lo).length()))
}

/// Moves every vertex to its closest point on the mesh, except where that
/// folds a quad (a corner's normal turns against the quad's, or the quad
/// turns against the net's): those quads' vertices stay on the net.
fn project(bvh: &Bvh, net: QuadMesh) -> QuadMesh {
    let mut positions: Vec<DVec3> = net
        .positions
        .par_iter()
        .map(|&p| bvh.closest(p).map_or(p, |h| h.point))
        .collect();
    for round in 0..6 {
        let mut revert = vec![false; positions.len()];
        for q in &net.quads {
            let p = q.map(|i| positions[i as usize]);
            let o = q.map(|i| net.positions[i as usize]);
            if folded(&p) || quad_normal(&p).dot(quad_normal(&o)) <= 0.0 {
                for &i in q {
                    revert[i as usize] = true;
                }
            }
        }
        if !revert.iter().any(|&r| r) {
            break;
        }
        for (v, r) in revert.iter().enumerate() {
            if *r {
                positions[v] = if round < 5 {
                    (positions[v] + net.positions[v]) * 0.5
                } else {
                    net.positions[v]
                };
            }
        }
    }
    QuadMesh {
        positions,
        quads: net.quads,
    }
}

fn quad_normal(p: &[DVec3; 4]) -> DVec3 {
    0.5 * (p[2] - p[0]).cross(p[3] - p[1])
}

/// Whether a corner normal of the quad turns against its mean normal.
fn folded(p: &[DVec3; 4]) -> bool {
    let n = quad_normal(p);
    (0..4).any(|c| {
        let nc = (p[(c + 1) % 4] - p[c]).cross(p[(c + 3) % 4] - p[c]);
        nc.dot(n) <= 0.2 * nc.length() * n.length()
    })
}

/// Vertex one-rings of a quad mesh (sorted, without repeats).
fn rings(q: &QuadMesh) -> Vec<Vec<u32>> {
    let mut r = vec![Vec::new(); q.positions.len()];
    for quad in &q.quads {
        for e in 0..4 {
            let (a, b) = (quad[e], quad[(e + 1) % 4]);
            r[a as usize].push(b);
            r[b as usize].push(a);
        }
    }
    for l in &mut r {
        l.sort_unstable();
        l.dedup();
    }
    r
}

fn vertex_normals(q: &QuadMesh) -> Vec<DVec3> {
    let mut n = vec![DVec3::ZERO; q.positions.len()];
    for quad in &q.quads {
        let p = quad.map(|i| q.positions[i as usize]);
        let qn = 0.5 * (p[2] - p[0]).cross(p[3] - p[1]);
        for &i in quad {
            n[i as usize] += qn;
        }
    }
    n.iter().map(|v| v.normalize_or(DVec3::Z)).collect()
}

fn smooth(normals: &mut [DVec3], rings: &[Vec<u32>], only: Option<&[bool]>) {
    let old = normals.to_vec();
    for (v, n) in normals.iter_mut().enumerate() {
        if only.is_some_and(|o| !o[v]) {
            continue;
        }
        let s: DVec3 = rings[v].iter().map(|&j| old[j as usize]).sum();
        *n = (old[v] * 2.0 + s).normalize_or(old[v]);
    }
}

/// Turns each vertex normal towards the unit normals of its quads until it
/// makes an angle below about 72° with every one (cosine ≥ 0.3): the
/// Jacobian of an extruded slab changes sign with the dot product of the
/// extrusion direction and the quad's normal, whatever the depth.
fn enforce_normals(q: &QuadMesh, normals: &mut [DVec3]) {
    let mut around: Vec<Vec<DVec3>> = vec![Vec::new(); q.positions.len()];
    for quad in &q.quads {
        let p = quad.map(|i| q.positions[i as usize]);
        let n = quad_normal(&p).normalize_or_zero();
        for &i in quad {
            around[i as usize].push(n);
        }
    }
    for (n, qs) in normals.iter_mut().zip(&around) {
        for _ in 0..16 {
            let Some(worst) = qs
                .iter()
                .copied()
                .min_by(|a, b| a.dot(*n).total_cmp(&b.dot(*n)))
            else {
                break;
            };
            if worst.dot(*n) >= 0.3 {
                break;
            }
            *n = (*n + worst * 0.5).normalize_or(worst);
        }
    }
}

/// Thickness limit along `dir` from surface point p: the last step (of 24,
/// up to `reach`) at which the mesh's closest point stays within 1.2 t of p,
/// times 0.8.
fn thickness_limit(bvh: &Bvh, p: DVec3, dir: DVec3, reach: f64) -> f64 {
    let steps = 24;
    let mut ok = 0.0;
    for s in 1..=steps {
        let t = reach * s as f64 / steps as f64;
        let q = p + dir * t;
        match bvh.closest(q) {
            Some(h) if h.point.distance(p) <= 1.2 * t => ok = t,
            _ => break,
        }
    }
    (0.8 * ok).max(reach / (4.0 * steps as f64))
}

fn extrude(
    mesh: &Mesh,
    bvh: &Bvh,
    surface: QuadMesh,
    options: &CageOptions,
    diagonal: f64,
) -> Cage {
    let depth = options.depth.meters(diagonal);
    let margin = options.margin.meters(diagonal);
    let rings = rings(&surface);
    let mut normals = vertex_normals(&surface);
    smooth(&mut normals, &rings, None);
    smooth(&mut normals, &rings, None);
    enforce_normals(&surface, &mut normals);
    let nv = surface.positions.len();
    // Limits up to 3 times the requested extents or 15 % of the diagonal,
    // whichever is more, for the coverage repair.
    let limits: Vec<(f64, f64)> = (0..nv)
        .into_par_iter()
        .map(|v| {
            let p = surface.positions[v];
            (
                thickness_limit(bvh, p, -normals[v], (3.0 * depth).max(0.15 * diagonal)),
                thickness_limit(bvh, p, normals[v], (3.0 * margin).max(0.15 * diagonal)),
            )
        })
        .collect();
    let mut cage = Cage {
        inner: limits.iter().map(|l| l.0.min(depth)).collect(),
        outer: limits.iter().map(|l| l.1.min(margin)).collect(),
        surface,
        normals,
        repair_rounds: 0,
    };
    let tris: Vec<[DVec3; 3]> = (0..mesh.triangles.len())
        .map(|t| mesh.triangles[t].map(|i| mesh.positions[i as usize]))
        .collect();
    let winding = WindingNumber::new(bvh);
    let samples = index::bounding_samples(&tris, &winding, 1e-4 * diagonal).0;
    let n = options.check_resolution.max(2);
    for _ in 0..3 {
        let raised = raise_for_coverage(&mut cage, &samples, &limits);
        let repaired = repair(&mut cage, &rings, n);
        if !raised && !repaired {
            break;
        }
    }
    cage
}

/// Raises the extents of the nearest quad's vertices where a surface sample
/// lies outside every slab (up to the thickness limits). Whether anything
/// changed.
fn raise_for_coverage(cage: &mut Cage, samples: &[(DVec3, f64)], limits: &[(f64, f64)]) -> bool {
    let slabs = cage.slabs();
    let idx = SlabIndex::new(&slabs);
    let (frac, missed) = index::coverage(&idx, samples);
    tracing::debug!("coverage {frac}, {} samples missed", missed.len());
    if missed.is_empty() {
        return false;
    }
    let shell_tris: Vec<[DVec3; 3]> = cage
        .surface
        .quads
        .iter()
        .flat_map(|q| {
            let p = q.map(|i| cage.surface.positions[i as usize]);
            [[p[0], p[1], p[2]], [p[0], p[2], p[3]]]
        })
        .collect();
    let shell = Bvh::new(&shell_tris[..]);
    let mut changed = false;
    for m in missed {
        let x = samples[m].0;
        let Some(hit) = shell.closest(x) else {
            continue;
        };
        let quad = cage.surface.quads[hit.triangle as usize / 2];
        for &v in &quad {
            let v = v as usize;
            let off = (x - cage.surface.positions[v]).dot(cage.normals[v]);
            let (ext, lim, want) = if off > 0.0 {
                (&mut cage.outer[v], limits[v].1, 1.3 * off)
            } else {
                (&mut cage.inner[v], limits[v].0, -1.3 * off)
            };
            let new = ext.max(want.min(lim));
            if new > *ext {
                *ext = new;
                changed = true;
            }
        }
    }
    changed
}

/// Shrinks the extents of slabs inverted at a check point (scaled Jacobian
/// ≤ 0.02; the inner or outer half, whichever is) or overlapping another,
/// and smooths their normals. Whether anything was repaired.
fn repair(cage: &mut Cage, rings: &[Vec<u32>], n: u32) -> bool {
    let nv = cage.surface.positions.len();
    let mut any = false;
    for _ in 0..8 {
        let slabs = cage.slabs();
        let idx = SlabIndex::new(&slabs);
        // (inner half bad, outer half bad) per slab.
        let mut bad: Vec<(bool, bool)> = slabs
            .par_iter()
            .map(|s| {
                let (lo, hi) = index::scaled_jacobian_halves(s, n);
                (lo <= 0.02, hi <= 0.02)
            })
            .collect();
        for (a, b) in index::overlapping_pairs(&slabs, &idx, n) {
            bad[a as usize] = (true, true);
            bad[b as usize] = (true, true);
        }
        if !bad.iter().any(|&(a, b)| a || b) {
            break;
        }
        any = true;
        cage.repair_rounds += 1;
        let mut touch = vec![(false, false); nv];
        for (q, &(bi, bo)) in cage.surface.quads.iter().zip(&bad) {
            for &v in q {
                let t = &mut touch[v as usize];
                t.0 |= bi;
                t.1 |= bo;
            }
        }
        for (v, &(ti, to)) in touch.iter().enumerate() {
            if ti {
                cage.inner[v] *= 0.7;
            }
            if to {
                cage.outer[v] *= 0.7;
            }
        }
        let mask: Vec<bool> = touch.iter().map(|&(a, b)| a || b).collect();
        smooth(&mut cage.normals, rings, Some(&mask));
        enforce_normals(&cage.surface, &mut cage.normals);
    }
    any
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_and_targets_are_checked() {
        assert_eq!(Length::Fraction(0.5).meters(4.0), 2.0);
        assert!(check_length("depth", Length::Meters(-1.0)).is_err());
        assert!(check_length("depth", Length::Fraction(f64::NAN)).is_err());
    }

    #[test]
    fn thickness_limit_stops_at_the_middle_of_a_plate() {
        // Plate 0.1 thick (z in [0, 0.1]), wide.
        let tris =
            nets::tests_support::box_tris(DVec3::new(-1.0, -1.0, 0.0), DVec3::new(1.0, 1.0, 0.1));
        let bvh = Bvh::new(&tris[..]);
        let d = thickness_limit(&bvh, DVec3::new(0.0, 0.0, 0.1), -DVec3::Z, 0.3);
        assert!(d > 0.025 && d <= 0.05, "{d}");
        // Nothing in the way: the full reach, times 0.8.
        let d = thickness_limit(&bvh, DVec3::new(0.0, 0.0, 0.1), DVec3::Z, 0.3);
        assert!((d - 0.24).abs() < 1e-9, "{d}");
    }
}
