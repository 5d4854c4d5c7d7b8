//! USDZ packages: a zip archive whose files are stored uncompressed, each
//! file's data starting at a multiple of 64 bytes from the start of the
//! archive, the first file the root layer (Pixar's USDZ specification,
//! "Zip file layout"). Written through the `zip` crate with no timestamps
//! (the DOS epoch), so the same files give the same bytes.

use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};
use zip::write::SimpleFileOptions;
use zip::CompressionMethod;

/// Alignment of every file's data, bytes.
pub const ALIGNMENT: u16 = 64;

#[derive(Debug, thiserror::Error)]
pub enum UsdzError {
    #[error("{}: cannot read {}: {source}", package.display(), file.display())]
    Read {
        package: PathBuf,
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: cannot pack {name:?}: {message}", package.display())]
    Zip {
        package: PathBuf,
        name: String,
        message: String,
    },
    #[error("{}: cannot write: {source}", package.display())]
    Write {
        package: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// The bytes of a package of `files` (name inside the package, bytes), the
/// first being the root layer.
pub fn encode(files: &[(String, Vec<u8>)]) -> Result<Vec<u8>, (String, String)> {
    let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Stored)
        .with_alignment(ALIGNMENT)
        .large_file(false);
    for (name, bytes) in files {
        let fail = |e: &dyn std::fmt::Display| (name.clone(), e.to_string());
        zip.start_file(name.as_str(), options)
            .map_err(|e| fail(&e))?;
        zip.write_all(bytes).map_err(|e| fail(&e))?;
    }
    let cursor = zip
        .finish()
        .map_err(|e| (String::from("<central directory>"), e.to_string()))?;
    Ok(cursor.into_inner())
}

/// Packs `files` (paths on disk, the root layer first; each stored under
/// its path relative to `base`) into `package`, atomically.
pub fn pack(package: &Path, base: &Path, files: &[PathBuf]) -> Result<(), UsdzError> {
    let mut entries = Vec::with_capacity(files.len());
    for f in files {
        let bytes = std::fs::read(f).map_err(|source| UsdzError::Read {
            package: package.to_path_buf(),
            file: f.clone(),
            source,
        })?;
        let name = f
            .strip_prefix(base)
            .unwrap_or(f)
            .to_string_lossy()
            .replace('\\', "/");
        entries.push((name, bytes));
    }
    let bytes = encode(&entries).map_err(|(name, message)| UsdzError::Zip {
        package: package.to_path_buf(),
        name,
        message,
    })?;
    super::write_atomic(package, &bytes).map_err(|source| UsdzError::Write {
        package: package.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Walks the local file headers: (name, data offset, data length).
    fn entries(zip: &[u8]) -> Vec<(String, usize, usize)> {
        let u16_at = |i: usize| u16::from_le_bytes([zip[i], zip[i + 1]]) as usize;
        let u32_at = |i: usize| u32::from_le_bytes(zip[i..i + 4].try_into().unwrap()) as usize;
        let mut out = Vec::new();
        let mut at = 0;
        while u32_at(at) == 0x0403_4b50 {
            assert_eq!(u16_at(at + 8), 0, "stored, not compressed");
            let size = u32_at(at + 18);
            let (n, extra) = (u16_at(at + 26), u16_at(at + 28));
            let name = String::from_utf8(zip[at + 30..at + 30 + n].to_vec()).unwrap();
            let data = at + 30 + n + extra;
            out.push((name, data, size));
            at = data + size;
        }
        out
    }

    #[test]
    fn files_are_stored_aligned_in_order_and_deterministic() {
        let files = vec![
            ("weathered.usda".to_string(), b"#usda 1.0\n".to_vec()),
            (
                "weathered.vdb".to_string(),
                (0..1000u32).map(|i| i as u8).collect(),
            ),
            ("a/b.vdb".to_string(), vec![7u8; 3]),
        ];
        let zip = encode(&files).unwrap();
        let found = entries(&zip);
        assert_eq!(found.len(), 3);
        for ((name, bytes), (n, at, len)) in files.iter().zip(&found) {
            assert_eq!(name, n);
            assert_eq!(at % ALIGNMENT as usize, 0, "{name} at {at}");
            assert_eq!(&zip[*at..at + len], &bytes[..]);
        }
        assert_eq!(encode(&files).unwrap(), zip);
    }
}
