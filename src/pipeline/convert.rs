//! `stoneweather convert in.vdb out.vdb`: reads every grid and writes it again
//! through our writer with the chosen codec, mask and precision (like
//! `vdb_tool -read in.vdb -write codec=... out.vdb`).

use crate::io::vdb::{read_vdb, write_vdb, VdbError, WriteOptions};
use std::path::Path;

/// What was converted.
#[derive(Clone, Debug)]
pub struct ConvertSummary {
    pub(crate) grids: usize,
    pub(crate) active_voxels: u64,
}

impl std::fmt::Display for ConvertSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "wrote {} grids, {} active voxels",
            self.grids, self.active_voxels
        )
    }
}

/// Reads `input`, writes `output` atomically with `opts`.
pub fn run(input: &Path, output: &Path, opts: &WriteOptions) -> Result<ConvertSummary, VdbError> {
    let grids: Vec<_> = read_vdb(input)?.into_iter().map(|g| g.grid).collect();
    write_vdb(output, &grids, opts)?;
    Ok(ConvertSummary {
        grids: grids.len(),
        active_voxels: grids.iter().map(|g| g.stats().active_voxels).sum(),
    })
}
