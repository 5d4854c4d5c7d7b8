//! What the kernels of a step share: the lattice, the medium, the zone of
//! every voxel and the voxels a kernel visits, borrowed once per kernel
//! call as one [`StepContext`].

use super::active::Visit;
use super::lattice::Lattice;
use super::state::{Medium, Zone};

/// The borrowed context every kernel of a step reads.
#[derive(Clone, Copy, Debug)]
pub struct StepContext<'a> {
    pub(crate) lat: &'a Lattice,
    pub(crate) med: &'a Medium,
    /// The zone of every voxel, in lattice order.
    pub(crate) zones: &'a [Zone],
    /// The voxels the kernel walks ([`Visit::All`]: every one).
    pub(crate) visit: Visit<'a>,
}

impl<'a> StepContext<'a> {
    /// The context of `lat`, `med` and `zones` walking every voxel (the
    /// reference kernels, the tests).
    pub fn every_voxel(lat: &'a Lattice, med: &'a Medium, zones: &'a [Zone]) -> StepContext<'a> {
        StepContext {
            lat,
            med,
            zones,
            visit: Visit::All,
        }
    }

    /// The lattice, the medium, the zones and the visit set.
    pub fn parts(self) -> (&'a Lattice, &'a Medium, &'a [Zone], Visit<'a>) {
        (self.lat, self.med, self.zones, self.visit)
    }

    /// The same context walking `visit` instead.
    pub fn visiting(self, visit: Visit<'a>) -> StepContext<'a> {
        StepContext { visit, ..self }
    }
}
