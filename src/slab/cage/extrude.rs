//! Extrusion of a cage's surface quads along their columns, then the
//! repair, coverage and tightening rounds (steps 4 to 6 of the cage
//! module's doc), shared by the automatic and the artist's cage.

use super::samples::CoverSamples;
use super::{
    repair, Cage, CageOptions, QuadMesh, COVERAGE_ROUNDS, FINAL_CHECK, FINER_COVERAGE_ROUNDS,
};
use crate::mesh::Bvh;
use crate::slab::index;
use glam::DVec3;

/// Where [`extrude`] brings the outer ends to the margin ([`repair::tighten`]).
pub(super) struct Tighten<'a> {
    /// Where each column meets the surface, below its shell vertex.
    pub(super) crossing: &'a [f64],
    /// The outer margin asked for, meters.
    pub(super) margin: f64,
    /// Raise outer ends that stand lower than the margin, too.
    pub(super) raise: bool,
}

/// Thickness limit along `dir` from surface point p: the last step (of 24,
/// up to `reach`) at which the mesh's closest point stays within 1.2 t of p,
/// times 0.8.
pub(super) fn thickness_limit(bvh: &Bvh, p: DVec3, dir: DVec3, reach: f64) -> f64 {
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

/// The thickness below surface point `p` along `-n`: the smaller of
/// [`thickness_limit`] and 0.45 of the distance to the next wall a ray meets
/// (the middle of a thin part, less a tenth, so slabs from its two sides
/// stay apart).
pub(super) fn inner_limit(bvh: &Bvh, p: DVec3, n: DVec3, reach: f64) -> f64 {
    let march = thickness_limit(bvh, p, -n, reach);
    let wall = bvh
        .closest_hit(p, -n, 1e-6 * reach, 2.0 * reach)
        .map_or(f64::INFINITY, |h| 0.45 * h.t);
    march.min(wall).max(reach / 96.0)
}

/// Extrudes `surface` along `normals` by the given (inner, outer) extents
/// per vertex, then alternates coverage and repair rounds within the
/// (inner, outer) limits.
pub(super) fn extrude(
    surface: QuadMesh,
    normals: Vec<DVec3>,
    (inner, outer, limits): (Vec<f64>, Vec<f64>, Vec<(f64, f64)>),
    core: Option<&[(f64, f64)]>,
    tighten: Option<Tighten>,
    samples: &CoverSamples,
    options: &CageOptions,
) -> Cage {
    let mut cage = Cage {
        inner,
        outer,
        surface,
        normals,
        repair_rounds: 0,
        shell_level: None,
        removed: Vec::new(),
        relax_columns: 0,
        covered: 0.0,
    };
    // Repair on a coarser lattice (fast), check raises and the final cage
    // on the lattice the measures use (FINAL_CHECK³).
    let n = options.check_resolution.max(2);
    cage.repair_rounds = repair::make_valid(&mut cage, n, core, 20).0;
    // Raises driven by four samples per triangle, then (where large
    // triangles are sampled finer) by the measure's samples.
    let check = FINAL_CHECK.max(n);
    let drivers = [(&samples.repair, COVERAGE_ROUNDS)]
        .into_iter()
        .chain(samples.finer.iter().map(|f| (f, FINER_COVERAGE_ROUNDS)));
    for (driver, rounds) in drivers {
        let mut open: Vec<usize> = (0..driver.len()).collect();
        for _ in 0..rounds {
            if !repair::raise_for_coverage(&mut cage, driver, &mut open, &limits, check) {
                break;
            }
        }
    }
    let samples = samples.measure();
    if let Some(t) = tighten {
        repair::tighten(&mut cage, samples, t.crossing, t.margin, t.raise, check);
    }
    let (rounds, mut left) = repair::make_valid(&mut cage, FINAL_CHECK.max(n), core, 0);
    cage.repair_rounds += rounds;
    // What the repair left inverted, overlapping or shrunk to no thickness
    // is taken out: it covers nothing, and a simulation cannot step on it.
    let slabs = cage.slabs();
    left.extend((0..slabs.len()).filter(|&s| repair::degenerate(&slabs[s])));
    left.sort_unstable();
    left.dedup();
    repair::remove_slabs(&mut cage, &left);
    cage.covered = covered_area(&cage, samples);
    cage
}

/// The fraction of the samples' area that lies inside the cage's slabs
/// ([`index::coverage`], which sums in sample order: the same bits whatever
/// the thread count, so the choice between two shells is deterministic).
pub(super) fn covered_area(cage: &Cage, samples: &[(DVec3, f64)]) -> f64 {
    let slabs = cage.slabs();
    index::coverage(&index::SlabIndex::new(&slabs), samples).0
}

#[cfg(test)]
mod tests {
    use super::super::nets;
    use super::*;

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
