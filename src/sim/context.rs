//! What the kernels of a step share: the lattice, the medium, the zone of
//! every voxel and the voxels a kernel visits, borrowed once per kernel
//! call as one [`StepContext`].

use super::active::Visit;
use super::lattice::Lattice;
use super::state::{Medium, Zone};

/// The borrowed context every kernel of a step reads.
#[derive(Clone, Copy, Debug)]
pub struct StepContext<'a> {
    pub lat: &'a Lattice,
    pub med: &'a Medium,
    /// The zone of every voxel, in lattice order.
    pub zones: &'a [Zone],
    /// The voxels the kernel walks ([`Visit::All`]: every one).
    pub visit: Visit<'a>,
}

impl<'a> StepContext<'a> {
    /// The same context walking `visit` instead.
    pub fn visiting(self, visit: Visit<'a>) -> StepContext<'a> {
        StepContext { visit, ..self }
    }
}
