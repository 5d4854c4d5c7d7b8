//! glTF 2.0 reader (not yet written).
use crate::io::{Location, ReadError};
use crate::mesh::Mesh;
use std::path::Path;

pub fn read(path: &Path) -> Result<Mesh, ReadError> {
    Err(ReadError::unsupported(
        path,
        Location::File,
        "glTF reader not yet written",
    ))
}
