//! Everything that reads or writes files. Core modules never touch the file
//! system; they get a [`Mesh`] or a grid from here.
//!
//! Each format has its own module. Readers return [`ReadError`], whose message
//! always names the file, the place in it (line, byte offset, accessor, prim
//! path) and what is wrong.

pub mod cage;
pub mod gltf;
pub mod obj;
pub mod ply;
pub mod ply_write;
pub mod png;
pub mod usd;
pub mod usda;
pub mod vdb;

use crate::mesh::{Mesh, MeshFormat};
use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a file a problem was found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Location {
    /// 1-based line of a text file.
    Line(usize),
    /// Byte offset from the start of the file.
    Byte(u64),
    /// A glTF accessor by index.
    Accessor(usize),
    /// A USD prim path.
    Prim(String),
    /// A named element or property (a PLY element, a glTF buffer, ...).
    Element(String),
    /// The file as a whole (for example: it holds no mesh).
    File,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(n) => write!(f, "line {n}"),
            Location::Byte(b) => write!(f, "byte {b}"),
            Location::Accessor(a) => write!(f, "accessor {a}"),
            Location::Prim(p) => write!(f, "prim {p}"),
            Location::Element(e) => write!(f, "{e}"),
            Location::File => write!(f, "file"),
        }
    }
}

/// The error of every mesh reader.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file breaks its format, or holds values we refuse (NaN, indices out
    /// of range, counts larger than the file can hold).
    #[error("{}: {location}: {message}", path.display())]
    Malformed {
        path: PathBuf,
        location: Location,
        message: String,
    },
    /// A well-formed file using something we do not read.
    #[error("{}: {location}: unsupported: {message}", path.display())]
    Unsupported {
        path: PathBuf,
        location: Location,
        message: String,
    },
}

impl ReadError {
    pub fn malformed(path: &Path, location: Location, message: impl Into<String>) -> Self {
        ReadError::Malformed {
            path: path.to_path_buf(),
            location,
            message: message.into(),
        }
    }

    pub fn unsupported(path: &Path, location: Location, message: impl Into<String>) -> Self {
        ReadError::Unsupported {
            path: path.to_path_buf(),
            location,
            message: message.into(),
        }
    }

    pub fn io(path: &Path, source: std::io::Error) -> Self {
        ReadError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Picks the reader from the file extension (case-insensitive).
pub fn mesh_format_of(path: &Path) -> Result<MeshFormat, ReadError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    Ok(match ext.as_str() {
        "obj" => MeshFormat::Obj,
        "ply" => MeshFormat::Ply,
        "gltf" => MeshFormat::Gltf,
        "glb" => MeshFormat::Glb,
        "usda" => MeshFormat::Usda,
        "usdc" => MeshFormat::Usdc,
        "usdz" => MeshFormat::Usdz,
        // `.usd` may be text or crate; the USD reader tells them apart.
        "usd" => MeshFormat::Usdc,
        _ => {
            return Err(ReadError::unsupported(
                path,
                Location::File,
                format!(
                    "unknown mesh extension {:?} (expected .obj, .ply, .gltf, .glb, .usd, .usda, .usdc or .usdz)",
                    ext
                ),
            ))
        }
    })
}

/// Reads any supported mesh file. The result has passed [`Mesh::validate`].
pub fn read_mesh(path: &Path) -> Result<Mesh, ReadError> {
    let format = mesh_format_of(path)?;
    let mesh = match format {
        MeshFormat::Obj => obj::parse(&read_bytes(path)?, path)?,
        MeshFormat::Ply => ply::parse(&read_bytes(path)?, path)?,
        MeshFormat::Gltf | MeshFormat::Glb => gltf::read(path)?,
        MeshFormat::Usda | MeshFormat::Usdc | MeshFormat::Usdz => usd::read(path)?,
    };
    check(mesh, path)
}

/// Applies the invariants of [`Mesh::validate`] and turns a violation into an
/// error naming the file.
pub fn check(mesh: Mesh, path: &Path) -> Result<Mesh, ReadError> {
    match mesh.validate() {
        Ok(()) => Ok(mesh),
        Err(msg) => Err(ReadError::malformed(path, Location::File, msg)),
    }
}

/// Reads a whole file, with the error naming it.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, ReadError> {
    std::fs::read(path).map_err(|e| ReadError::io(path, e))
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a
/// rename, so that a failure never leaves a partial output file behind. (No
/// fsync: the rename is atomic against a failing or killed process, which is
/// what a batch pipeline meets; it is not a guarantee against power loss.)
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.partial-{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
