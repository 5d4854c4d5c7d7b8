//! Byte codecs of OpenVDB value arrays: none, zip (zlib) and blosc.
//!
//! Framing follows OpenVDB's `io/Compression.cc`: a zip or blosc chunk is an
//! i64 size followed by that many compressed bytes, or, when compressing
//! would not shrink the data, the negated raw size followed by the raw bytes.
//! Zip is a zlib stream at level 6 (`Z_DEFAULT_COMPRESSION`).
//!
//! Blosc is a c-blosc 1.x frame (format version 2), written here over the
//! pure-Rust `lz4_flex`: the 16-byte header (version, lz4 format version,
//! flags, type size, u32 uncompressed size, u32 block size, u32 frame size),
//! one u32 start offset per block, then per block one or `typesize` LZ4
//! streams ("splits"), each an i32 length and the LZ4 block (stored raw when
//! its length equals the split size). OpenVDB asks for LZ4, byte shuffle and a
//! type size of 4 (also for half and Vec3 values), with the whole buffer as
//! one block; the split rule is c-blosc 1.21's: split a full block into
//! `typesize` streams when `blocksize / typesize >= 128`, otherwise set the
//! no-split flag (0x10).

use std::io::Read;

/// Blosc header flag: byte shuffle.
const BLOSC_DOSHUFFLE: u8 = 0x1;
/// Blosc header flag: the frame holds the raw bytes.
const BLOSC_MEMCPYED: u8 = 0x2;
/// Blosc header flag: bit shuffle.
const BLOSC_DOBITSHUFFLE: u8 = 0x4;
/// Blosc header flag: blocks are not split into per-byte streams.
const BLOSC_NOSPLIT: u8 = 0x10;
/// Compressor format numbers in the top three flag bits.
const BLOSC_LZ4_FORMAT: u8 = 1;
const BLOSC_ZLIB_FORMAT: u8 = 3;
/// c-blosc's minimum buffer size for compression and for splitting.
const MIN_BUFFERSIZE: usize = 128;
/// The type size OpenVDB passes to blosc for every value type.
pub const BLOSC_TYPESIZE: usize = 4;

/// Which codec a file's value arrays use (also the values of `--codec`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Codec {
    None,
    Zip,
    /// OpenVDB's and Houdini's default.
    #[default]
    Blosc,
}

/// Appends `data` framed for `codec`.
pub fn write_chunk(out: &mut Vec<u8>, data: &[u8], codec: Codec) {
    let packed = match codec {
        Codec::None => {
            out.extend_from_slice(data);
            return;
        }
        Codec::Zip => zlib_compress(data),
        Codec::Blosc => blosc_compress(data, BLOSC_TYPESIZE),
    };
    // Zip output is kept only when smaller than the input (as zipToStream);
    // a blosc frame is kept whenever blosc produced one (as bloscToStream).
    let keep = |p: &Vec<u8>| !data.is_empty() && (codec == Codec::Blosc || p.len() < data.len());
    match packed {
        Some(p) if keep(&p) => {
            out.extend_from_slice(&(p.len() as i64).to_le_bytes());
            out.extend_from_slice(&p);
        }
        _ => {
            out.extend_from_slice(&(-(data.len() as i64)).to_le_bytes());
            out.extend_from_slice(data);
        }
    }
}

fn zlib_compress(data: &[u8]) -> Option<Vec<u8>> {
    use flate2::write::ZlibEncoder;
    use std::io::Write;
    let mut e = ZlibEncoder::new(Vec::new(), flate2::Compression::new(6));
    e.write_all(data).ok()?;
    e.finish().ok()
}

/// Inflates a zlib stream that must hold exactly `expected` bytes.
pub fn zlib_decompress(data: &[u8], expected: usize) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(expected);
    let mut d = flate2::read::ZlibDecoder::new(data).take(expected as u64 + 1);
    d.read_to_end(&mut out)
        .map_err(|e| format!("zip stream is corrupt: {e}"))?;
    if out.len() != expected {
        return Err(format!(
            "zip stream holds {}{} bytes, expected {expected}",
            out.len().min(expected),
            if out.len() > expected { "+" } else { "" }
        ));
    }
    Ok(out)
}

fn shuffle(typesize: usize, src: &[u8], dst: &mut Vec<u8>) {
    let n = src.len() / typesize;
    let start = dst.len();
    dst.resize(start + src.len(), 0);
    let d = &mut dst[start..];
    for i in 0..n {
        for j in 0..typesize {
            d[j * n + i] = src[i * typesize + j];
        }
    }
    d[n * typesize..].copy_from_slice(&src[n * typesize..]);
}

fn unshuffle(typesize: usize, src: &[u8], dst: &mut [u8]) {
    let n = src.len() / typesize;
    for i in 0..n {
        for j in 0..typesize {
            dst[i * typesize + j] = src[j * n + i];
        }
    }
    dst[n * typesize..].copy_from_slice(&src[n * typesize..]);
}

/// A blosc1 frame of `data` (LZ4, byte shuffle, one block as OpenVDB asks),
/// or `None` when `data` is too small to compress (under 128 bytes) or does
/// not shrink. Deterministic: the same bytes give the same frame.
pub fn blosc_compress(data: &[u8], typesize: usize) -> Option<Vec<u8>> {
    let nbytes = data.len();
    if nbytes < MIN_BUFFERSIZE || nbytes > i32::MAX as usize - 16 {
        return None;
    }
    // c-blosc's compute_blocksize with forced blocksize = nbytes.
    let blocksize = if nbytes > typesize {
        nbytes / typesize * typesize
    } else {
        nbytes
    };
    let nblocks = nbytes.div_ceil(blocksize);
    let split = typesize <= 16 && blocksize / typesize >= MIN_BUFFERSIZE;
    let mut flags = BLOSC_DOSHUFFLE | (BLOSC_LZ4_FORMAT << 5);
    if !split {
        flags |= BLOSC_NOSPLIT;
    }
    let mut out = Vec::with_capacity(nbytes / 2 + 64);
    out.extend_from_slice(&[2, 1, flags, typesize as u8]);
    out.extend_from_slice(&(nbytes as u32).to_le_bytes());
    out.extend_from_slice(&(blocksize as u32).to_le_bytes());
    out.extend_from_slice(&[0; 4]); // frame size, patched below
    let bstarts = out.len();
    out.resize(bstarts + 4 * nblocks, 0);
    let mut shuffled = Vec::with_capacity(blocksize);
    for b in 0..nblocks {
        let block = &data[b * blocksize..((b + 1) * blocksize).min(nbytes)];
        let leftover = block.len() < blocksize;
        let start = out.len() as u32;
        out[bstarts + 4 * b..bstarts + 4 * b + 4].copy_from_slice(&start.to_le_bytes());
        shuffled.clear();
        if typesize > 1 {
            shuffle(typesize, block, &mut shuffled);
        } else {
            shuffled.extend_from_slice(block);
        }
        let nsplits = if split && !leftover { typesize } else { 1 };
        let neblock = block.len() / nsplits;
        for s in 0..nsplits {
            let part = &shuffled[s * neblock..(s + 1) * neblock];
            let c = lz4_flex::block::compress(part);
            if c.is_empty() || c.len() >= neblock {
                out.extend_from_slice(&(neblock as i32).to_le_bytes());
                out.extend_from_slice(part);
            } else {
                out.extend_from_slice(&(c.len() as i32).to_le_bytes());
                out.extend_from_slice(&c);
            }
        }
        if out.len() >= nbytes + 16 {
            return None;
        }
    }
    let total = out.len() as u32;
    out[12..16].copy_from_slice(&total.to_le_bytes());
    Some(out)
}

fn u32_at(b: &[u8], at: usize) -> Result<u32, String> {
    b.get(at..at + 4)
        .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
        .ok_or_else(|| format!("blosc frame ends inside a field at frame byte {at}"))
}

/// Decodes a blosc1 frame that must hold exactly `expected` bytes. Reads
/// frames from c-blosc 1.x with the LZ4 or zlib compressor, with or without
/// byte shuffle and splits.
pub fn blosc_decompress(frame: &[u8], expected: usize) -> Result<Vec<u8>, String> {
    if frame.len() < 16 {
        return Err(format!(
            "blosc frame of {} bytes is shorter than its 16-byte header",
            frame.len()
        ));
    }
    let (version, flags, typesize) = (frame[0], frame[2], frame[3] as usize);
    let nbytes = u32_at(frame, 4)? as usize;
    let blocksize = u32_at(frame, 8)? as usize;
    let cbytes = u32_at(frame, 12)? as usize;
    if version == 0 || version > 2 {
        return Err(format!(
            "blosc frame format version {version} is not blosc1 (1 or 2)"
        ));
    }
    if nbytes != expected {
        return Err(format!(
            "blosc frame holds {nbytes} bytes, expected {expected}"
        ));
    }
    if cbytes > frame.len() {
        return Err(format!(
            "blosc frame claims {cbytes} bytes but its chunk has {}",
            frame.len()
        ));
    }
    let frame = &frame[..cbytes];
    if nbytes == 0 {
        return Ok(Vec::new());
    }
    if flags & BLOSC_MEMCPYED != 0 {
        return frame
            .get(16..16 + nbytes)
            .map(|s| s.to_vec())
            .ok_or_else(|| "blosc frame stored raw is shorter than its size".to_string());
    }
    if flags & BLOSC_DOBITSHUFFLE != 0 && flags & BLOSC_DOSHUFFLE == 0 {
        return Err("blosc bit shuffle is not supported".to_string());
    }
    let format = flags >> 5;
    if format != BLOSC_LZ4_FORMAT && format != BLOSC_ZLIB_FORMAT {
        return Err(format!(
            "blosc compressor format {format} is not supported (only LZ4 and zlib)"
        ));
    }
    if blocksize == 0 || typesize == 0 {
        return Err("blosc frame has a zero block or type size".to_string());
    }
    let nblocks = nbytes.div_ceil(blocksize);
    if 16 + 4 * nblocks > frame.len() {
        return Err(format!(
            "blosc frame too short for its {nblocks} block offsets"
        ));
    }
    let shuffled = flags & BLOSC_DOSHUFFLE != 0 && typesize > 1;
    let dont_split = flags & BLOSC_NOSPLIT != 0;
    let mut out = vec![0u8; nbytes];
    let mut tmp = Vec::with_capacity(blocksize);
    for b in 0..nblocks {
        let bsize = blocksize.min(nbytes - b * blocksize);
        let leftover = bsize < blocksize;
        let nsplits =
            if !dont_split && typesize <= 16 && blocksize / typesize >= MIN_BUFFERSIZE && !leftover
            {
                typesize
            } else {
                1
            };
        let neblock = bsize / nsplits;
        let mut at = u32_at(frame, 16 + 4 * b)? as usize;
        tmp.clear();
        tmp.resize(bsize, 0);
        for s in 0..nsplits {
            let c = u32_at(frame, at)? as i32;
            at += 4;
            if c < 0 || at + c as usize > frame.len() {
                return Err(format!("blosc block {b} split {s} has a bad length {c}"));
            }
            let src = &frame[at..at + c as usize];
            let dst = &mut tmp[s * neblock..(s + 1) * neblock];
            if c as usize == neblock {
                dst.copy_from_slice(src);
            } else if format == BLOSC_LZ4_FORMAT {
                let n = lz4_flex::block::decompress_into(src, dst)
                    .map_err(|e| format!("blosc block {b}: LZ4 data is corrupt: {e}"))?;
                if n != neblock {
                    return Err(format!(
                        "blosc block {b}: LZ4 gave {n} bytes, expected {neblock}"
                    ));
                }
            } else {
                dst.copy_from_slice(&zlib_decompress(src, neblock)?);
            }
            at += c as usize;
        }
        let dst = &mut out[b * blocksize..b * blocksize + bsize];
        if shuffled {
            unshuffle(typesize, &tmp, dst);
        } else {
            dst.copy_from_slice(&tmp);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_bytes(n: usize) -> Vec<u8> {
        (0..n / 4)
            .flat_map(|i| (((i % 7) as f32) * 0.3 + (i / 64) as f32).to_le_bytes())
            .chain((0..n % 4).map(|i| i as u8))
            .collect()
    }

    #[test]
    fn blosc_round_trips_with_and_without_splits_and_leftovers() {
        for n in [128usize, 130, 511, 512, 2048, 6 * 301, 12 * 512] {
            let data = sample_bytes(n);
            let f = blosc_compress(&data, 4).expect("compressible");
            assert_eq!(u32_at(&f, 4).unwrap() as usize, n);
            assert_eq!(u32_at(&f, 12).unwrap() as usize, f.len());
            assert_eq!(f[2] & BLOSC_NOSPLIT != 0, n / 4 * 4 / 4 < 128, "n = {n}");
            assert_eq!(blosc_decompress(&f, n).unwrap(), data, "n = {n}");
            // Deterministic.
            assert_eq!(blosc_compress(&data, 4).unwrap(), f);
        }
        assert!(blosc_compress(&[1, 2, 3], 4).is_none());
    }

    #[test]
    fn blosc_rejects_wrong_sizes_and_garbage() {
        let data = sample_bytes(2048);
        let mut f = blosc_compress(&data, 4).unwrap();
        assert!(blosc_decompress(&f, 2044)
            .unwrap_err()
            .contains("expected 2044"));
        assert!(blosc_decompress(&f[..10], 2048).is_err());
        let len = f.len();
        for b in &mut f[24..len] {
            *b = 0xff;
        }
        assert!(blosc_decompress(&f, 2048).is_err());
    }

    #[test]
    fn chunks_round_trip_for_each_codec() {
        for codec in [Codec::None, Codec::Zip, Codec::Blosc] {
            for n in [0usize, 7, 2048] {
                let data = sample_bytes(n);
                let mut out = Vec::new();
                write_chunk(&mut out, &data, codec);
                let back = match codec {
                    Codec::None => out.clone(),
                    _ => {
                        let size = i64::from_le_bytes(out[..8].try_into().unwrap());
                        if size <= 0 {
                            assert_eq!(-size as usize, n);
                            out[8..].to_vec()
                        } else if codec == Codec::Zip {
                            zlib_decompress(&out[8..], n).unwrap()
                        } else {
                            blosc_decompress(&out[8..], n).unwrap()
                        }
                    }
                };
                assert_eq!(back, data, "{codec:?} {n}");
                if n == 2048 && codec != Codec::None {
                    assert!(out.len() < n, "{codec:?} should compress");
                }
            }
        }
        assert!(zlib_decompress(&zlib_compress(&[1, 2, 3]).unwrap(), 4).is_err());
    }
}
