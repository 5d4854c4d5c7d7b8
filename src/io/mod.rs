//! Everything that reads or writes files. Core modules never touch the file
//! system; they get a [`Mesh`] or a grid from here.
//!
//! Each format has its own module. Readers return [`ReadError`], whose message
//! always names the file, the place in it (line, byte offset, accessor, prim
//! path) and what is wrong. The surface mesh writers ([`gltf_write`],
//! [`obj_write`], [`ply_write`]) encode in memory, refusing data they cannot
//! write faithfully with a [`MeshDataError`], and write the file with
//! [`write_atomic`]; their file-level error is [`MeshWriteError`].

pub(crate) mod cage;
pub mod exr;
pub(crate) mod gltf;
pub mod gltf_write;
pub mod guard;
pub mod obj;
pub mod obj_write;
pub mod paths;
pub(crate) mod ply;
pub mod ply_write;
pub(crate) mod png;
pub mod usd;
pub mod usda;
pub(crate) mod usdz;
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
    /// The file as a whole (for example: it holds no mesh). A message
    /// names no place for it: the file's path says it all.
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
            Location::File => write!(f, "the whole file"),
        }
    }
}

impl Location {
    /// The place as a message puts it between the path and the problem:
    /// `line 3: `, or nothing for [`Location::File`], so that a problem
    /// of the whole file reads `PATH: PROBLEM`.
    fn prefix(&self) -> String {
        match self {
            Location::File => String::new(),
            place => format!("{place}: "),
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
    #[error("{}: {}{message}", path.display(), location.prefix())]
    Malformed {
        path: PathBuf,
        location: Location,
        message: String,
    },
    /// The mesh the file describes breaks an invariant of [`Mesh`] (the
    /// reader found no problem in the format itself).
    #[error("{}: {source}", path.display())]
    InvalidMesh {
        path: PathBuf,
        #[source]
        source: crate::mesh::InvalidMesh,
    },
    /// A well-formed file using something we do not read.
    #[error("{}: {}unsupported: {message}", path.display(), location.prefix())]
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

/// Why a mesh cannot be encoded by a writer. Encoders work in memory, so these
/// name the offending array and element but not a file; [`MeshWriteError`]
/// adds the path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshDataError {
    /// The mesh breaks an invariant of [`Mesh::validate`] (no triangles, an
    /// index out of range, a per-vertex array of the wrong length, ...).
    #[error("invalid mesh: {0}")]
    Invalid(#[from] crate::mesh::InvalidMesh),
    /// The provenance's meters per unit is not a positive number.
    #[error("invalid mesh: meters per unit is {}, not a positive number", crate::num::Num(*.0))]
    MetersPerUnit(f64),
    /// An array given beside the mesh, not one value per vertex.
    #[error("invalid mesh: {what} has {len} values for {vertices} vertices")]
    Length {
        what: String,
        len: usize,
        vertices: usize,
    },
    /// The container could not be assembled (the encoder's message).
    #[error("invalid mesh: {0}")]
    Encoding(String),
    /// A value that the format cannot hold or that readers reject.
    #[error("{what} {index} is not finite")]
    NonFinite { what: String, index: usize },
    /// An attribute name the format cannot carry (empty, or a clash with a
    /// reserved name or with another attribute after sanitizing).
    #[error("attribute name {name:?}: {message}")]
    AttributeName { name: String, message: String },
    /// The mesh is larger than the format allows.
    #[error("too large: {0}")]
    TooLarge(String),
}

/// The error of every mesh writer: the file and what went wrong.
#[derive(Debug, thiserror::Error)]
pub enum MeshWriteError {
    /// The mesh could not be encoded; nothing was written.
    #[error("{}: cannot write: {source}", path.display())]
    Data {
        path: PathBuf,
        #[source]
        source: MeshDataError,
    },
    /// The file could not be written (the previous file, if any, is intact).
    #[error("{}: cannot write: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// Encodes with `encode` and writes the bytes to `path` atomically, naming
/// `path` in either error.
pub fn encode_and_write(
    path: &Path,
    encode: impl FnOnce() -> Result<Vec<u8>, MeshDataError>,
) -> Result<(), MeshWriteError> {
    let bytes = encode().map_err(|source| MeshWriteError::Data {
        path: path.to_path_buf(),
        source,
    })?;
    write_atomic(path, &bytes).map_err(|source| MeshWriteError::Io {
        path: path.to_path_buf(),
        source,
    })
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
        MeshFormat::Vdb => {
            return Err(ReadError::unsupported(
                path,
                Location::File,
                "a .vdb holds volumes, not a mesh (`stoneweather surface` meshes one)",
            ))
        }
    };
    check(mesh, path)
}

/// Applies the invariants of [`Mesh::validate`] and turns a violation into an
/// error naming the file.
pub fn check(mesh: Mesh, path: &Path) -> Result<Mesh, ReadError> {
    match mesh.validate() {
        Ok(()) => Ok(mesh),
        Err(source) => Err(ReadError::InvalidMesh {
            path: path.to_path_buf(),
            source,
        }),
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
/// A symbolic link is written through to its target; a path holding
/// anything but a regular file is refused ([`paths::target`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let target = paths::target(path)?;
    let path = target.as_path();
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
