//! OpenVDB `.vdb` files: a writer and a reader for float and Vec3s grids in
//! the `5-4-3` tree layout, file format version 224 (what OpenVDB 10 to 12
//! write).
//!
//! The layout is OpenVDB's `io/Archive.cc`, `io/Compression.h` and
//! `tree/{RootNode,InternalNode,LeafNode}.h`; the facts we rely on are listed
//! in `../shared/reference/openvdb-file-format-notes.md` and each is checked
//! against OpenVDB 10.0.1 in `tests/vdb_openvdb.rs`.

pub(crate) mod codec;
pub(crate) mod read;
pub mod write;

pub use codec::Codec;
pub use read::{decode, read_vdb, ReadGrid};
pub use write::{encode, write_vdb, WriteOptions};

use std::path::PathBuf;

/// OpenVDB's magic number, the first 8 bytes of every file (`" BDV"` + 4 zeros).
pub const MAGIC: i64 = 0x5644_4220;
/// The file format version we write.
pub const FILE_VERSION: u32 = 224;
/// The oldest version we read: 222 introduced per-grid compression flags and
/// node mask compression, which the reader relies on.
pub const MIN_FILE_VERSION: u32 = 222;

/// Per-grid compression flags (`io::COMPRESS_*`).
pub const COMPRESS_ZIP: u32 = 0x1;
pub const COMPRESS_ACTIVE_MASK: u32 = 0x2;
pub const COMPRESS_BLOSC: u32 = 0x4;

/// OpenVDB's description of compression flags, as `vdb_print` shows it in
/// `file_compression`: `none`, `zip`, `blosc`, `active values`, or
/// `zip + active values` and `blosc + active values`.
pub fn compression_to_string(flags: u32) -> String {
    if flags == 0 {
        return "none".to_string();
    }
    let mut words = Vec::new();
    if flags & COMPRESS_ZIP != 0 {
        words.push("zip");
    }
    if flags & COMPRESS_BLOSC != 0 {
        words.push("blosc");
    }
    if flags & COMPRESS_ACTIVE_MASK != 0 {
        words.push("active values");
    }
    words.join(" + ")
}

/// Errors of the `.vdb` reader and writer. Messages name the file, the byte
/// offset and, once known, the grid.
#[derive(Debug, thiserror::Error)]
pub enum VdbError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file breaks the format (truncated, wrong magic, counts the file
    /// cannot hold, corrupt compressed data ...).
    #[error("{}: byte {offset}{}: {message}", path.display(), grid_label(grid))]
    Malformed {
        path: PathBuf,
        offset: u64,
        grid: Option<String>,
        message: String,
    },
    /// A well-formed file using something we do not handle (other value
    /// types, non-uniform transforms, old format versions ...).
    #[error("{}: byte {offset}{}: unsupported: {message}", path.display(), grid_label(grid))]
    Unsupported {
        path: PathBuf,
        offset: u64,
        grid: Option<String>,
        message: String,
    },
    /// The grids given to the writer cannot be written.
    #[error("{}{}: cannot write: {message}", path.display(), grid_label(grid))]
    Invalid {
        path: PathBuf,
        grid: Option<String>,
        message: String,
    },
}

fn grid_label(grid: &Option<String>) -> String {
    match grid {
        Some(g) => format!(", grid {g:?}"),
        None => String::new(),
    }
}
