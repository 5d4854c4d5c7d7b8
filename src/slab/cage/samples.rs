//! The surface samples a cage is repaired towards and measured on.

use crate::mesh::{Bvh, Mesh, WindingNumber};
use crate::slab::index;
use glam::DVec3;

/// The surface samples a cage must cover ([`index::exposed_samples`]),
/// made once per mesh: the automatic cage's tries ([`covering`](super::covering)) and the
/// pipeline's measure of the cage kept share them, so that the winding
/// numbers behind them, a sizeable share of a run, are computed once (the
/// tuning record: docs/cage.md, section "Surface samples made once").
#[derive(Clone, Debug)]
pub struct CoverSamples {
    /// Four per triangle: what the coverage raises are driven by first.
    pub(super) repair: Vec<(DVec3, f64)>,
    /// As `stoneweather slabs` measures coverage ([`index::SAMPLE_AREA`]:
    /// large triangles sampled finer, the same four on the others), where
    /// that differs from `repair` (`None`: no triangle is that large).
    pub(super) finer: Option<Vec<(DVec3, f64)>>,
    /// The measure's shares of the whole area buried in the solid and
    /// facing sealed pockets ([`index::Exposed`]).
    buried: f64,
    sealed: f64,
}

impl CoverSamples {
    /// The samples of `mesh` (its exposed samples at four per triangle and
    /// at [`index::SAMPLE_AREA`], the winding numbers a distance of 1e-4
    /// of the bounding-box diagonal off each side).
    pub fn new(mesh: &Mesh) -> CoverSamples {
        let diagonal = mesh.bounds().map_or(0.0, |(lo, hi)| (hi - lo).length());
        Self::with(mesh, &Bvh::new(mesh), diagonal)
    }

    /// `given`, or, where none were, the samples of `mesh` made on its `bvh`.
    pub(super) fn given_or_made<'a>(
        given: Option<&'a CoverSamples>,
        mesh: &Mesh,
        bvh: &Bvh,
        diagonal: f64,
    ) -> std::borrow::Cow<'a, CoverSamples> {
        match given {
            Some(s) => std::borrow::Cow::Borrowed(s),
            None => std::borrow::Cow::Owned(Self::with(mesh, bvh, diagonal)),
        }
    }

    /// [`CoverSamples::new`] on the mesh's `bvh`. Two sets, because the
    /// raises go by four samples per triangle first and by the finer ones
    /// after ([`FINER_COVERAGE_ROUNDS`](super::FINER_COVERAGE_ROUNDS)): driving every raise by the finer
    /// samples gives worse cages, even by the finer measure, and takes about
    /// twice as long, while the finer rounds after the coarse ones gain on
    /// meshes with large triangles for a fraction more time. A mesh whose
    /// triangles are all small (the OBJ bunny) has the same samples in both
    /// (the tuning record: docs/cage.md, section "Raises towards the finer
    /// samples").
    fn with(mesh: &Mesh, bvh: &Bvh, diagonal: f64) -> CoverSamples {
        let tris: Vec<[DVec3; 3]> = (0..mesh.triangles.len())
            .map(|t| mesh.triangles[t].map(|i| mesh.positions[i as usize]))
            .collect();
        let winding = WindingNumber::new(bvh);
        let eps = 1e-4 * diagonal;
        // No triangle is sampled finer: both are the same.
        if index::samples_at(&tris, index::SAMPLE_AREA).0.len() == 4 * tris.len() {
            let e = index::exposed_samples(&tris, bvh, &winding, eps, f64::INFINITY);
            return CoverSamples {
                repair: e.samples,
                finer: None,
                buried: e.buried,
                sealed: e.sealed,
            };
        }
        let mut sets = index::exposed_samples_at(
            &tris,
            bvh,
            &winding,
            eps,
            &[f64::INFINITY, index::SAMPLE_AREA],
        )
        .into_iter();
        let repair = sets.next().map(|e| e.samples).unwrap_or_default();
        let finer = sets.next().unwrap_or(index::Exposed {
            samples: Vec::new(),
            buried: 0.0,
            sealed: 0.0,
        });
        CoverSamples {
            repair,
            finer: Some(finer.samples),
            buried: finer.buried,
            sealed: finer.sealed,
        }
    }

    /// The samples the last raises, the tightening and the choice between
    /// candidate cages go by, and `stoneweather slabs` measures coverage
    /// on: the finer ones.
    pub fn measure(&self) -> &[(DVec3, f64)] {
        self.finer.as_deref().unwrap_or(&self.repair)
    }

    /// The share of the whole area buried in the solid (not to be covered).
    pub fn buried(&self) -> f64 {
        self.buried
    }

    /// The share of the whole area facing sealed pockets of air.
    pub fn sealed(&self) -> f64 {
        self.sealed
    }
}
