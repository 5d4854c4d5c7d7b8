//! An artist's cage: the artist's quads, extruded along their smoothed
//! normals by the requested extents within the thickness limits.

use super::extrude::{extrude, inner_limit, thickness_limit};
use super::{
    check_lengths, measure, shell, warn_removed, Cage, CageError, CageOptions, CoverSamples,
    QuadMesh, MAX_SLABS,
};
use crate::mesh::{Bvh, Mesh};
use glam::DVec3;
use rayon::prelude::*;

/// The artist's cage `quads` extruded around `mesh` (vertices stay where the
/// artist put them).
pub fn artist(mesh: &Mesh, quads: QuadMesh, options: &CageOptions) -> Result<Cage, CageError> {
    artist_from(mesh, quads, options, None)
}

/// [`artist`], repairing by the `samples` of `mesh` made already
/// (`CoverSamples::new`).
pub fn artist_with(
    mesh: &Mesh,
    quads: QuadMesh,
    options: &CageOptions,
    samples: &CoverSamples,
) -> Result<Cage, CageError> {
    artist_from(mesh, quads, options, Some(samples))
}

fn artist_from(
    mesh: &Mesh,
    quads: QuadMesh,
    options: &CageOptions,
    given: Option<&CoverSamples>,
) -> Result<Cage, CageError> {
    let (_, lo, hi) = measure(mesh)?;
    check_lengths(options, (hi - lo).length())?;
    if quads.quads.is_empty() {
        return Err(CageError::NoSurface);
    }
    if quads.quads.len() > MAX_SLABS as usize {
        return Err(CageError::TooManyQuads(quads.quads.len()));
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
    let normals = shell::column_directions(&quads, &vertex_normals(&quads), 2, 0.3);
    let diagonal = (hi - lo).length();
    let depth = options.depth.meters(diagonal);
    let margin = options.margin.meters(diagonal);
    // Limits up to 3 times the requested extents or 15 % of the diagonal,
    // whichever is more, for the coverage repair.
    let limits: Vec<(f64, f64)> = (0..quads.positions.len())
        .into_par_iter()
        .map(|v| {
            let p = quads.positions[v];
            (
                inner_limit(&bvh, p, normals[v], (3.0 * depth).max(0.15 * diagonal)),
                thickness_limit(&bvh, p, normals[v], (3.0 * margin).max(0.15 * diagonal)),
            )
        })
        .collect();
    let inner = limits.iter().map(|l| l.0.min(depth)).collect();
    let outer = limits.iter().map(|l| l.1.min(margin)).collect();
    let samples = CoverSamples::given_or_made(given, mesh, &bvh, diagonal);
    Ok(warn_removed(extrude(
        quads,
        normals,
        (inner, outer, limits),
        None,
        None,
        &samples,
        options,
    )))
}

/// Area-weighted vertex normals of a quad mesh.
pub(super) fn vertex_normals(q: &QuadMesh) -> Vec<DVec3> {
    let mut n = vec![DVec3::ZERO; q.positions.len()];
    for quad in &q.quads {
        let qn = shell::quad_normal(&quad.map(|i| q.positions[i as usize]));
        for &i in quad {
            n[i as usize] += qn;
        }
    }
    n.iter().map(|v| v.normalize_or(DVec3::Z)).collect()
}

#[cfg(test)]
mod tests {
    use super::super::{nets, repair};
    use super::*;

    #[test]
    fn an_artists_folded_quad_is_left_out() {
        // A unit cube, and an artist's cage of its six faces with one
        // folded into a bow tie: that slab is inverted at any extents.
        let tris = nets::tests_support::box_tris(DVec3::ZERO, DVec3::ONE);
        let positions: Vec<DVec3> = tris.iter().flatten().copied().collect();
        let triangles = (0..tris.len() as u32)
            .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
            .collect();
        let mesh = Mesh::from_triangles(positions, triangles);
        let corner =
            |i: u32| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64);
        for flip in [false, true] {
            let mut quads: Vec<[u32; 4]> = nets::tests_support::BOX_FACES
                .iter()
                .map(|f| f.map(|i| i as u32))
                .collect();
            if flip {
                quads[0] = [0, 2, 1, 3];
            }
            let cage = QuadMesh {
                positions: (0..8).map(corner).collect(),
                quads,
            };
            let cage = artist(&mesh, cage, &CageOptions::default()).unwrap();
            let slabs = cage.slabs();
            let want = if flip { 5 } else { 6 };
            assert_eq!((slabs.len(), cage.removed.len()), (want, 6 - want));
            assert_eq!(cage.surface.positions.len(), 8);
            for s in &slabs {
                assert!(repair::halves(s).0 > repair::MIN_SCALED_JACOBIAN);
                assert!(!repair::degenerate(s));
            }
        }
    }
}
