//! A structural check of a USD crate (`.usdc`) file, run before openusd
//! opens it.
//!
//! openusd 0.6 sizes buffers by counts read from the file without checking
//! them against the file (for example `vec![0; compressed_size]` in its
//! section reader), so a corrupt count makes it request terabytes, and an
//! allocation failure aborts the process, which `catch_unwind` cannot stop.
//! This check walks the same structure first and rejects counts the file
//! cannot hold.
//!
//! Layout (Pixar's `crateFile.cpp`, versions 0.4.0 and later): an 88-byte
//! bootstrap (`PXR-USDC`, 8 version bytes, the `u64` offset of the table of
//! contents, reserved bytes); the TOC (a `u64` section count, then per section
//! a 16-byte name and `u64` start and size); the structural sections, each a
//! `u64` element count followed by LZ4 blocks (a `u64` compressed size, then
//! the bytes): TOKENS (count, uncompressed size, one block), STRINGS (count,
//! `count` u32), FIELDS (count, two blocks), FIELDSETS (count, one block),
//! PATHS (path count, count, three blocks), SPECS (count, three blocks).
//!
//! Bounds: every block lies inside its section, every section inside the
//! file; an element count may not exceed what the section could decompress
//! to. LZ4 expands at most 255-fold, and the densest encoding (integer codes
//! of 2 bits) holds 4 elements per byte, so `count <= 1024 * section size +
//! 64`. Counts inside attribute values (array lengths) are not checked here;
//! see the reader's documentation.

use crate::io::{Location, ReadError};
use std::path::Path;

const BOOTSTRAP: usize = 88;

/// Checks the crate file held in `bytes`.
pub fn check(bytes: &[u8], path: &Path) -> Result<(), ReadError> {
    let bad = |at: usize, msg: String| ReadError::malformed(path, Location::Byte(at as u64), msg);
    let len = bytes.len();
    let u64_at = |at: usize, what: &str| -> Result<u64, ReadError> {
        bytes
            .get(at..at.saturating_add(8))
            .map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
            .ok_or_else(|| {
                bad(
                    at,
                    format!("{what} lies past the end of the file ({len} bytes)"),
                )
            })
    };
    if len < BOOTSTRAP {
        return Err(bad(
            0,
            format!("crate file of {len} bytes is shorter than its 88-byte header"),
        ));
    }
    let toc = u64_at(16, "the TOC offset")?;
    let toc = usize::try_from(toc).unwrap_or(usize::MAX);
    let sections = u64_at(toc, "the table of contents")?;
    if sections == 0 || sections >= 64 {
        return Err(bad(
            toc,
            format!("the table of contents lists {sections} sections"),
        ));
    }
    for s in 0..sections as usize {
        let entry = toc + 8 + s * 32;
        let name = bytes
            .get(entry..entry + 16)
            .ok_or_else(|| bad(entry, "a TOC entry lies past the end of the file".into()))?;
        let name =
            String::from_utf8_lossy(name.split(|&b| b == 0).next().unwrap_or(&[])).into_owned();
        let start = u64_at(entry + 16, "a TOC entry")?;
        let size = u64_at(entry + 24, "a TOC entry")?;
        if start.checked_add(size).is_none_or(|end| end > len as u64) {
            return Err(bad(
                entry,
                format!(
                    "section {name} (bytes {start}..+{size}) lies outside the file ({len} bytes)"
                ),
            ));
        }
        let (start, size) = (start as usize, size as usize);
        check_section(bytes, &name, start, size)
            .map_err(|(at, msg)| bad(at, format!("section {name}: {msg}")))?;
    }
    Ok(())
}

/// Walks one structural section; the error is (byte offset, message).
fn check_section(
    bytes: &[u8],
    name: &str,
    start: usize,
    size: usize,
) -> Result<(), (usize, String)> {
    let end = start + size;
    let mut at = start;
    let max_count = 1024u64.saturating_mul(size as u64).saturating_add(64);
    let word = |at: &mut usize, what: &str| -> Result<(usize, u64), (usize, String)> {
        let here = *at;
        let b = bytes
            .get(here..here + 8)
            .filter(|_| here + 8 <= end)
            .ok_or_else(|| (here, format!("{what} lies past the section's end")))?;
        *at += 8;
        Ok((here, u64::from_le_bytes(b.try_into().unwrap_or([0; 8]))))
    };
    let counted = |(here, n): (usize, u64), what: &str| {
        if n > max_count {
            Err((
                here,
                format!("{what} {n} is more than the {size}-byte section can hold"),
            ))
        } else {
            Ok(n)
        }
    };
    let blocks = match name {
        "TOKENS" => {
            counted(word(&mut at, "the token count")?, "token count")?;
            counted(word(&mut at, "the uncompressed size")?, "uncompressed size")?;
            1
        }
        "STRINGS" => {
            let n = counted(word(&mut at, "the string count")?, "string count")?;
            if n.saturating_mul(4) > (size as u64).saturating_sub(8) {
                return Err((
                    start,
                    format!("{n} strings need {} bytes", n.saturating_mul(4)),
                ));
            }
            0
        }
        "FIELDS" => {
            counted(word(&mut at, "the field count")?, "field count")?;
            2
        }
        "FIELDSETS" => {
            counted(word(&mut at, "the field set count")?, "field set count")?;
            1
        }
        "PATHS" => {
            counted(word(&mut at, "the path count")?, "path count")?;
            counted(
                word(&mut at, "the encoded path count")?,
                "encoded path count",
            )?;
            3
        }
        "SPECS" => {
            counted(word(&mut at, "the spec count")?, "spec count")?;
            3
        }
        _ => 0,
    };
    for b in 0..blocks {
        let (here, csize) = word(&mut at, "a compressed block size")?;
        if csize > (end - at) as u64 {
            return Err((
                here,
                format!(
                    "compressed block {b} of {csize} bytes overruns the section ({} bytes left)",
                    end - at
                ),
            ));
        }
        at += csize as usize;
    }
    Ok(())
}

/// Checks the lengths stored with attribute and metadata values (arrays,
/// token/path/string vectors, dictionaries, list ops) of every field against
/// the bytes after them. Runs openusd's structural reader, so call it only
/// after [`check`], under `catch_unwind`.
///
/// Not covered: values nested in time samples (their reps are not in the
/// FIELDS table) and the items of reference and payload list ops past the
/// first list.
pub fn check_values(bytes: &[u8], path: &Path) -> Result<(), ReadError> {
    let file = openusd::usdc::CrateFile::open(std::io::Cursor::new(bytes)).map_err(|e| {
        ReadError::malformed(path, Location::File, format!("corrupt crate file: {e:#}"))
    })?;
    let minor = file.version().minor;
    for (i, field) in file.fields.iter().enumerate() {
        check_rep(bytes, field.value_rep.0, minor).map_err(|(at, msg)| {
            ReadError::malformed(path, Location::Byte(at as u64), format!("field {i}: {msg}"))
        })?;
    }
    Ok(())
}

/// One value representation: 8 bits of type, array/inlined/compressed flags,
/// 48 bits of payload (the file offset of a non-inlined value).
fn check_rep(bytes: &[u8], rep: u64, minor: u8) -> Result<(), (usize, String)> {
    const ARRAY: u64 = 1 << 63;
    const INLINED: u64 = 1 << 62;
    const COMPRESSED: u64 = 1 << 61;
    if rep & INLINED != 0 {
        return Ok(());
    }
    let ty = (rep >> 48) & 0xff;
    let payload = (rep & ((1 << 48) - 1)) as usize;
    let len = bytes.len();
    let read = |at: usize, width: usize| -> Result<u64, (usize, String)> {
        let b = bytes.get(at..at.saturating_add(width)).ok_or_else(|| {
            (
                at,
                format!("value at byte {at} lies past the end of the file"),
            )
        })?;
        let mut w = [0u8; 8];
        w[..width].copy_from_slice(b);
        Ok(u64::from_le_bytes(w))
    };
    let bounded = |at: usize, count: u64, bytes_each: u64| {
        let left = (len - at.min(len)) as u64;
        if count.saturating_mul(bytes_each) > left {
            Err((
                at,
                format!("{count} elements of {bytes_each} bytes but {left} bytes remain"),
            ))
        } else {
            Ok(())
        }
    };
    match ty {
        // Arrays, and double vectors (read as arrays).
        _ if rep & ARRAY != 0 || ty == 48 => {
            if payload == 0 {
                return Ok(());
            }
            let mut at = payload + if minor < 5 { 4 } else { 0 };
            let count = if minor < 7 {
                at += 4;
                read(at - 4, 4)?
            } else {
                at += 8;
                read(at - 8, 8)?
            };
            if rep & COMPRESSED != 0 && count >= 4 {
                // 2-bit codes, LZ4 at most 255-fold: 1020 elements a byte.
                let left = (len - at.min(len)) as u64;
                if count > 1024 * left + 64 {
                    return Err((at, format!("{count} compressed elements in {left} bytes")));
                }
                Ok(())
            } else {
                bounded(at, count, 1)
            }
        }
        // Token, path and string vectors: u32 indices.
        40 | 41 | 50 => bounded(payload + 8, read(payload, 8)?, 4),
        // Layer offsets: two doubles each.
        49 => bounded(payload + 8, read(payload, 8)?, 16),
        // Dictionaries and variant selections: at least two u32 a pair.
        31 | 45 => bounded(payload + 8, read(payload, 8)?, 8),
        // List ops: a header byte, then the lists it announces.
        32..=39 | 54 | 55 => {
            let header = read(payload, 1)?;
            let each = match ty {
                32 | 33 | 34 | 36 | 38 | 54 => Some(4),
                37 | 39 => Some(8),
                _ => None,
            };
            let mut at = payload + 1;
            // Explicit, added, prepended, appended, deleted, ordered.
            for bit in [1u64 << 1, 1 << 2, 1 << 5, 1 << 6, 1 << 3, 1 << 4] {
                if header & bit == 0 {
                    continue;
                }
                let count = read(at, 8)?;
                match each {
                    Some(e) => {
                        bounded(at + 8, count, e)?;
                        at += 8 + (count * e) as usize;
                    }
                    None => return bounded(at + 8, count, 8),
                }
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A crate header whose TOC at `toc` lists one section.
    fn crate_with(name: &str, start: u64, size: u64, body: &[u8]) -> Vec<u8> {
        let mut b = b"PXR-USDC".to_vec();
        b.extend([0, 8, 0, 0, 0, 0, 0, 0]);
        let toc = (BOOTSTRAP + body.len()) as u64;
        b.extend(toc.to_le_bytes());
        b.resize(BOOTSTRAP, 0);
        b.extend(body);
        b.extend(1u64.to_le_bytes());
        let mut n = [0u8; 16];
        n[..name.len()].copy_from_slice(name.as_bytes());
        b.extend(n);
        b.extend(start.to_le_bytes());
        b.extend(size.to_le_bytes());
        b
    }

    fn err(bytes: &[u8]) -> String {
        check(bytes, Path::new("t.usdc")).unwrap_err().to_string()
    }

    #[test]
    fn sound_structure_passes() {
        // FIELDSETS: count 2, one block of 3 bytes.
        let mut body = 2u64.to_le_bytes().to_vec();
        body.extend(3u64.to_le_bytes());
        body.extend([1, 2, 3]);
        let b = crate_with("FIELDSETS", BOOTSTRAP as u64, body.len() as u64, &body);
        assert!(check(&b, Path::new("t.usdc")).is_ok());
    }

    #[test]
    fn counts_and_sizes_beyond_the_file_are_refused() {
        assert!(err(b"PXR-USDC").contains("shorter than its 88-byte header"));
        let b = crate_with("SPECS", 0, 1 << 40, &[]);
        assert!(err(&b).contains("lies outside the file"), "{}", err(&b));
        // A spec count of 2^40 in a 16-byte section.
        let mut body = (1u64 << 40).to_le_bytes().to_vec();
        body.extend(0u64.to_le_bytes());
        let b = crate_with("SPECS", BOOTSTRAP as u64, 16, &body);
        assert!(err(&b).contains("spec count 1099511627776"), "{}", err(&b));
        assert!(err(&b).contains("byte 88"), "{}", err(&b));
        // A compressed block longer than the section.
        let mut body = 1u64.to_le_bytes().to_vec();
        body.extend(100u64.to_le_bytes());
        let b = crate_with("FIELDSETS", BOOTSTRAP as u64, 16, &body);
        assert!(err(&b).contains("overruns the section"), "{}", err(&b));
        // 2^40 strings of 4 bytes.
        let body = (1u64 << 40).to_le_bytes();
        let b = crate_with("STRINGS", BOOTSTRAP as u64, 8, &body);
        assert!(err(&b).contains("more than"), "{}", err(&b));
    }

    #[test]
    fn value_lengths_are_bounded_by_the_bytes_after_them() {
        let mut bytes = vec![0u8; 64];
        bytes[16..24].copy_from_slice(&(1u64 << 40).to_le_bytes());
        let token_vector = (41u64 << 48) | 16;
        assert!(check_rep(&bytes, token_vector, 8).is_err());
        bytes[16..24].copy_from_slice(&10u64.to_le_bytes());
        assert!(check_rep(&bytes, token_vector, 8).is_ok());
        // An uncompressed float array (type 8) of 2^40 elements at byte 16.
        let array = (1u64 << 63) | (8u64 << 48) | 16;
        bytes[16..24].copy_from_slice(&(1u64 << 40).to_le_bytes());
        assert!(check_rep(&bytes, array, 8).is_err());
        // Inlined values carry no length.
        assert!(check_rep(&bytes, array | (1 << 62), 8).is_ok());
    }
}
