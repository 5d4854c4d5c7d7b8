//! PLY reader (not yet written).
use crate::io::{Location, ReadError};
use crate::mesh::Mesh;
use std::path::Path;

pub fn parse(_bytes: &[u8], path: &Path) -> Result<Mesh, ReadError> {
    Err(ReadError::unsupported(
        path,
        Location::File,
        "PLY reader not yet written",
    ))
}
