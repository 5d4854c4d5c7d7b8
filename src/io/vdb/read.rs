//! The `.vdb` reader: files we write and files OpenVDB writes (format
//! versions 222 to 225), float and Vec3s grids, full or half precision, any
//! of the codecs none / zip / blosc with or without the active mask.
//!
//! Every count read from the file is checked against the bytes left before
//! anything is allocated for it; compressed arrays decode into buffers sized
//! by the node (at most 32768 values), never by a size field.

use super::codec::{blosc_decompress, zlib_decompress};
use super::{
    VdbError, COMPRESS_ACTIVE_MASK, COMPRESS_BLOSC, COMPRESS_ZIP, MAGIC, MIN_FILE_VERSION,
};
use crate::volume::grid::ExtraMetadata;
use crate::volume::tree::{cell_origin, Node};
use crate::volume::{
    Grid, GridClass, GridData, Internal, Leaf, RootEntry, Transform, Tree, VoxelValue,
};
use std::path::Path;

/// A grid as read, with how it was stored.
#[derive(Clone, Debug)]
pub struct ReadGrid {
    pub grid: Grid,
    /// Values were stored as 16-bit halves.
    pub(crate) half: bool,
    /// The grid's compression flags (`COMPRESS_*`).
    pub(crate) compression: u32,
}

/// Reads every grid of a `.vdb` file.
pub fn read_vdb(path: &Path) -> Result<Vec<ReadGrid>, VdbError> {
    let bytes = std::fs::read(path).map_err(|source| VdbError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    decode(&bytes, path)
}

/// A problem at a byte offset, before the file name is attached.
struct Fail {
    offset: usize,
    message: String,
    unsupported: bool,
}

type R<T> = Result<T, Fail>;

struct Cursor<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Cursor<'a> {
    fn fail<T>(&self, message: impl Into<String>) -> R<T> {
        Err(Fail {
            offset: self.at,
            message: message.into(),
            unsupported: false,
        })
    }
    fn unsupported<T>(&self, message: impl Into<String>) -> R<T> {
        Err(Fail {
            offset: self.at,
            message: message.into(),
            unsupported: true,
        })
    }
    fn left(&self) -> usize {
        self.b.len() - self.at
    }
    fn take(&mut self, n: usize, what: &str) -> R<&'a [u8]> {
        if n > self.left() {
            return self.fail(format!(
                "file ends inside {what}: needs {n} bytes, {} left",
                self.left()
            ));
        }
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u8(&mut self, what: &str) -> R<u8> {
        Ok(self.take(1, what)?[0])
    }
    fn u32(&mut self, what: &str) -> R<u32> {
        let s = self.take(4, what)?;
        Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    }
    /// A `u32` count of `items`, each at least `min_bytes` long, refused
    /// (at the count) where the bytes left cannot hold them.
    fn count(&mut self, what: &str, items: &str, min_bytes: usize) -> R<usize> {
        let count = self.u32(what)? as usize;
        if count > self.left() / min_bytes {
            self.at -= 4;
            return self.fail(format!(
                "{count} {items} cannot fit in the {} bytes left",
                self.left()
            ));
        }
        Ok(count)
    }
    fn i32(&mut self, what: &str) -> R<i32> {
        Ok(self.u32(what)? as i32)
    }
    fn i64(&mut self, what: &str) -> R<i64> {
        let s = self.take(8, what)?;
        Ok(i64::from_le_bytes(s.try_into().unwrap_or([0; 8])))
    }
    fn f64(&mut self, what: &str) -> R<f64> {
        Ok(f64::from_bits(self.i64(what)? as u64))
    }
    fn vec3d(&mut self, what: &str) -> R<[f64; 3]> {
        Ok([self.f64(what)?, self.f64(what)?, self.f64(what)?])
    }
    fn string(&mut self, what: &str) -> R<String> {
        let n = self.u32(what)? as usize;
        let s = self.take(n, what)?;
        Ok(String::from_utf8_lossy(s).into_owned())
    }
    fn mask(&mut self, words: usize, what: &str) -> R<Vec<u64>> {
        let s = self.take(words * 8, what)?;
        Ok(s.chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
            .collect())
    }
    fn value<T: VoxelValue>(&mut self, what: &str) -> R<T> {
        Ok(T::get(self.take(T::SIZE, what)?))
    }
}

/// Decodes a whole file held in memory; `path` is only used in messages.
pub fn decode(bytes: &[u8], path: &Path) -> Result<Vec<ReadGrid>, VdbError> {
    let mut grid_name: Option<String> = None;
    decode_inner(bytes, &mut grid_name).map_err(|f| {
        let (path, offset, grid, message) =
            (path.to_path_buf(), f.offset as u64, grid_name, f.message);
        if f.unsupported {
            VdbError::Unsupported {
                path,
                offset,
                grid,
                message,
            }
        } else {
            VdbError::Malformed {
                path,
                offset,
                grid,
                message,
            }
        }
    })
}

fn decode_inner(bytes: &[u8], grid_name: &mut Option<String>) -> R<Vec<ReadGrid>> {
    let mut c = Cursor { b: bytes, at: 0 };
    let magic = c.i64("the magic number")?;
    if magic != MAGIC {
        c.at = 0;
        return c.fail(format!(
            "not an OpenVDB file: magic number {magic:#x}, expected {MAGIC:#x}"
        ));
    }
    let version = c.u32("the file format version")?;
    if !(MIN_FILE_VERSION..=225).contains(&version) {
        c.at -= 4;
        return c.unsupported(format!(
            "file format version {version} (this reader handles {MIN_FILE_VERSION} to 225)"
        ));
    }
    let _lib_major = c.u32("the library version")?;
    let _lib_minor = c.u32("the library version")?;
    let has_offsets = c.u8("the grid offsets flag")?;
    if has_offsets != 1 {
        return c.unsupported("streamed files without grid offsets");
    }
    c.take(36, "the UUID")?;
    skip_metadata(&mut c)?;
    // A descriptor holds at least three strings and three offsets.
    let count = c.count("the grid count", "grids", 36)?;
    let mut grids = Vec::with_capacity(count);
    for _ in 0..count {
        *grid_name = None;
        let unique = c.string("a grid name")?;
        let base = unique.split('\u{1e}').next().unwrap_or("").to_string();
        *grid_name = Some(base.clone());
        let type_name = c.string("a grid type")?;
        let parent = c.string("an instance parent name")?;
        if !parent.is_empty() {
            return c.unsupported(format!("instanced grid (parent {parent:?})"));
        }
        let desc_at = c.at;
        let grid_pos = c.i64("the grid position")?;
        let _block_pos = c.i64("the block position")?;
        let end_pos = c.i64("the grid end position")?;
        if grid_pos < c.at as i64 || end_pos < grid_pos || end_pos as u64 > bytes.len() as u64 {
            c.at = desc_at;
            return c.fail(format!(
                "grid positions {grid_pos}..{end_pos} lie outside the file ({} bytes)",
                bytes.len()
            ));
        }
        let mut g = Cursor {
            b: &bytes[..end_pos as usize],
            at: grid_pos as usize,
        };
        let (value_type, half) = match type_name.strip_suffix("_HalfFloat") {
            Some(t) => (t, true),
            None => (type_name.as_str(), false),
        };
        let rg = match value_type {
            "Tree_float_5_4_3" => read_grid::<f32>(&mut g, &base, half, GridData::Float)?,
            "Tree_vec3s_5_4_3" => read_grid::<[f32; 3]>(&mut g, &base, half, GridData::Vec3)?,
            other => {
                c.at = desc_at;
                return c.unsupported(format!(
                    "grid type {other} (only Tree_float_5_4_3 and Tree_vec3s_5_4_3)"
                ));
            }
        };
        *grid_name = Some(rg.grid.name.clone());
        grids.push(rg);
        c.at = end_pos as usize;
    }
    Ok(grids)
}

fn skip_metadata(c: &mut Cursor) -> R<()> {
    read_metadata(c).map(|_| ())
}

/// Metadata entries: name, type name, payload.
fn read_metadata(c: &mut Cursor) -> R<Vec<ExtraMetadata>> {
    let count = c.count("the metadata count", "metadata entries", 12)?;
    let mut out = Vec::with_capacity(count);
    for _ in 0..count {
        let name = c.string("a metadata name")?;
        let type_name = c.string("a metadata type")?;
        let size = c.u32("a metadata size")? as usize;
        let bytes = c.take(size, &format!("metadata {name:?}"))?.to_vec();
        out.push(ExtraMetadata {
            name,
            type_name,
            bytes,
        });
    }
    Ok(out)
}

fn read_grid<T: VoxelValue>(
    c: &mut Cursor,
    descriptor_name: &str,
    half: bool,
    wrap: fn(Tree<T>) -> GridData,
) -> R<ReadGrid> {
    let flags = c.u32("the compression flags")?;
    if flags & !(COMPRESS_ZIP | COMPRESS_ACTIVE_MASK | COMPRESS_BLOSC) != 0 {
        c.at -= 4;
        return c.unsupported(format!("compression flags {flags:#x}"));
    }
    let meta = read_metadata(c)?;
    let mut name = descriptor_name.to_string();
    let mut class = GridClass::Unknown;
    let mut extra = Vec::new();
    for m in meta {
        match m.name.as_str() {
            "name" if m.type_name == "string" => {
                name = String::from_utf8_lossy(&m.bytes).into_owned()
            }
            "class" if m.type_name == "string" => {
                class = GridClass::parse(&String::from_utf8_lossy(&m.bytes))
            }
            n if n.starts_with("file_") || n == "is_saved_as_half_float" => {}
            _ => extra.push(m),
        }
    }
    let transform = read_transform(c)?;
    let tree = read_tree::<T>(c, flags, half)?;
    Ok(ReadGrid {
        grid: Grid {
            name,
            class,
            transform,
            data: wrap(tree),
            extra_metadata: extra,
        },
        half,
        compression: flags,
    })
}

fn read_transform(c: &mut Cursor) -> R<Transform> {
    let at = c.at;
    let map = c.string("the transform type")?;
    let translation = match map.as_str() {
        "UniformScaleTranslateMap" | "ScaleTranslateMap" => c.vec3d("the translation")?,
        "UniformScaleMap" | "ScaleMap" => [0.0; 3],
        "TranslationMap" => {
            let t = c.vec3d("the translation")?;
            return Ok(Transform::new(1.0, t));
        }
        other => {
            c.at = at;
            return c.unsupported(format!(
                "transform {other} (only uniform scale and translate maps)"
            ));
        }
    };
    let scale = c.vec3d("the scale")?;
    for _ in 0..4 {
        c.vec3d("the derived scale values")?;
    }
    if scale[0] != scale[1] || scale[0] != scale[2] {
        c.at = at;
        return c.unsupported(format!(
            "non-uniform voxel size {}",
            crate::num::Nums3(scale)
        ));
    }
    let t = Transform::new(scale[0], translation);
    if !t.is_valid() {
        c.at = at;
        return c.fail(format!(
            "invalid transform: scale {}, translation {} (expected a positive voxel size and a finite translation)",
            crate::num::Nums3(scale),
            crate::num::Nums3(translation)
        ));
    }
    Ok(t)
}

struct Ctx<T> {
    background: T,
    flags: u32,
    half: bool,
}

fn read_tree<T: VoxelValue>(c: &mut Cursor, flags: u32, half: bool) -> R<Tree<T>> {
    let buffers = c.i32("the buffer count")?;
    if buffers != 1 {
        c.at -= 4;
        return c.unsupported(format!("{buffers} buffers per leaf (only 1)"));
    }
    let background = c.value::<T>("the background value")?;
    let ctx = Ctx {
        background,
        flags,
        half,
    };
    let num_tiles = c.u32("the root tile count")? as usize;
    let num_children = c.u32("the root child count")? as usize;
    let need = num_tiles as u64 * (13 + T::SIZE as u64) + num_children as u64 * (12 + 8192);
    if need > c.left() as u64 {
        c.at -= 8;
        return c.fail(format!(
            "{num_tiles} root tiles and {num_children} root children need {need} bytes, {} left",
            c.left()
        ));
    }
    let mut tree = Tree::new(background);
    let origin = |c: &mut Cursor, what: &str| -> R<[i32; 3]> {
        let at = c.at;
        let o = [c.i32(what)?, c.i32(what)?, c.i32(what)?];
        if o.iter().any(|v| v & 4095 != 0) {
            c.at = at;
            return c.fail(format!("{what} {o:?} is not aligned to 4096"));
        }
        Ok(o)
    };
    for _ in 0..num_tiles {
        let o = origin(c, "root tile origin")?;
        let value = c.value::<T>("a root tile value")?;
        let active = c.u8("a root tile state")? != 0;
        if tree
            .root
            .insert(o, RootEntry::Tile { value, active })
            .is_some()
        {
            return c.fail(format!("root entry {o:?} appears twice"));
        }
    }
    for _ in 0..num_children {
        let o = origin(c, "root child origin")?;
        let upper = read_internal::<_, T, 5>(c, o, &ctx, &mut |c, o| {
            read_internal::<_, T, 4>(c, o, &ctx, &mut |c, o| {
                let value_mask = c.mask(8, "a leaf value mask")?;
                Ok(Leaf {
                    origin: o,
                    value_mask: value_mask.try_into().unwrap_or([0; 8]),
                    values: vec![background; 512],
                })
            })
        })?;
        if tree
            .root
            .insert(o, RootEntry::Child(Box::new(upper)))
            .is_some()
        {
            return c.fail(format!("root entry {o:?} appears twice"));
        }
    }
    // Leaf buffers, in the same order as the topology.
    let mut leaves: Vec<&mut Leaf<T>> = Vec::new();
    for e in tree.root.values_mut() {
        if let RootEntry::Child(u) = e {
            for l in u.iter_children_mut() {
                leaves.extend(l.iter_children_mut());
            }
        }
    }
    for leaf in leaves {
        let at = c.at;
        let mask = c.mask(8, "a leaf buffer value mask")?;
        if mask[..] != leaf.value_mask[..] {
            c.at = at;
            return c.fail(format!(
                "leaf {:?}: buffer value mask differs from the topology's",
                leaf.origin
            ));
        }
        leaf.values = read_values(c, 512, &leaf.value_mask, &ctx)?;
    }
    Ok(tree)
}

fn read_internal<C: Node<T>, T: VoxelValue, const L: u32>(
    c: &mut Cursor,
    origin: [i32; 3],
    ctx: &Ctx<T>,
    child: &mut dyn FnMut(&mut Cursor, [i32; 3]) -> R<C>,
) -> R<Internal<C, T, L>> {
    let num = 1usize << (3 * L);
    let words = num / 64;
    // Both masks must be in the file before the node is allocated.
    if c.left() < 2 * words * 8 {
        return c.fail(format!(
            "file ends inside the masks of the node at {origin:?}"
        ));
    }
    let child_mask = c.mask(words, "a child mask")?;
    let mut value_mask = c.mask(words, "a value mask")?;
    for (v, ch) in value_mask.iter_mut().zip(&child_mask) {
        *v &= !ch;
    }
    let tiles = read_values(c, num, &value_mask, ctx)?;
    let mut node = Internal::<C, T, L>::filled(origin, ctx.background, false);
    node.value_mask = value_mask;
    node.tiles = tiles;
    for (w, &mask) in child_mask.iter().enumerate().take(words) {
        let mut word = mask;
        while word != 0 {
            let n = w * 64 + word.trailing_zeros() as usize;
            word &= word - 1;
            let o = cell_origin(origin, n, L, C::TOTAL_LOG2);
            let ch = child(c, o)?;
            node.set_child(n, ch);
        }
    }
    Ok(node)
}

fn bit(mask: &[u64], n: usize) -> bool {
    mask[n >> 6] & (1 << (n & 63)) != 0
}

/// OpenVDB's `readCompressedValues` for an array of `n` values.
fn read_values<T: VoxelValue>(
    c: &mut Cursor,
    n: usize,
    value_mask: &[u64],
    ctx: &Ctx<T>,
) -> R<Vec<T>> {
    let mode_at = c.at;
    let mode = c.u8("a value array mode")?;
    if mode > 6 {
        c.at = mode_at;
        return c.fail(format!("value array mode {mode} (expected 0 to 6)"));
    }
    let bg = ctx.background;
    let mut inactive0 = if mode == 0 { bg } else { bg.negative() };
    let mut inactive1 = bg;
    if matches!(mode, 2 | 4 | 5) {
        inactive0 = c.value::<T>("an inactive value")?;
        if mode == 5 {
            inactive1 = c.value::<T>("an inactive value")?;
        }
    }
    let selection = if matches!(mode, 3..=5) {
        Some(c.mask(n / 64, "a selection mask")?)
    } else {
        None
    };
    let masked = ctx.flags & COMPRESS_ACTIVE_MASK != 0 && mode != 6;
    let count = if masked {
        value_mask.iter().map(|w| w.count_ones() as usize).sum()
    } else {
        n
    };
    let size = if ctx.half { T::HALF_SIZE } else { T::SIZE };
    let nbytes = count * size;
    let stored: Vec<u8> = if ctx.half && count == 0 {
        Vec::new()
    } else {
        read_chunk(c, nbytes, ctx.flags)?
    };
    let get = |i: usize| {
        let b = &stored[i * size..(i + 1) * size];
        if ctx.half {
            T::get_half(b)
        } else {
            T::get(b)
        }
    };
    if !masked || count == n {
        return Ok((0..n).map(get).collect());
    }
    let mut out = Vec::with_capacity(n);
    let mut k = 0;
    for i in 0..n {
        if bit(value_mask, i) {
            out.push(get(k));
            k += 1;
        } else if selection.as_ref().is_some_and(|s| bit(s, i)) {
            out.push(inactive1);
        } else {
            out.push(inactive0);
        }
    }
    Ok(out)
}

/// One array of exactly `nbytes` bytes, framed by the grid's codec.
fn read_chunk(c: &mut Cursor, nbytes: usize, flags: u32) -> R<Vec<u8>> {
    if flags & (COMPRESS_BLOSC | COMPRESS_ZIP) == 0 {
        return Ok(c.take(nbytes, "uncompressed values")?.to_vec());
    }
    let at = c.at;
    let size = c.i64("a compressed size")?;
    if size <= 0 {
        if size.unsigned_abs() != nbytes as u64 {
            c.at = at;
            return c.fail(format!(
                "uncompressed chunk of {} bytes where {nbytes} are expected",
                size.unsigned_abs()
            ));
        }
        return Ok(c.take(nbytes, "uncompressed values")?.to_vec());
    }
    if size as u64 > c.left() as u64 {
        c.at = at;
        return c.fail(format!(
            "compressed size {size} exceeds the {} bytes left",
            c.left()
        ));
    }
    let data = c.take(size as usize, "compressed values")?;
    let result = if flags & COMPRESS_BLOSC != 0 {
        blosc_decompress(data, nbytes)
    } else {
        zlib_decompress(data, nbytes)
    };
    result.or_else(|m| {
        c.at = at;
        c.fail(m)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::vdb::{encode, WriteOptions};

    fn file(opts: WriteOptions) -> Vec<u8> {
        let g = Grid::level_set_sphere("ls", 1.0, [0.0; 3], 0.1, 3.0);
        encode(&[g], &opts).unwrap()
    }

    fn err(bytes: &[u8]) -> String {
        match decode(bytes, Path::new("x.vdb")) {
            Ok(_) => panic!("corrupt input accepted"),
            Err(e) => e.to_string(),
        }
    }

    /// Byte offset of the first occurrence of `needle`.
    fn find(hay: &[u8], needle: &[u8]) -> usize {
        hay.windows(needle.len()).position(|w| w == needle).unwrap()
    }

    #[test]
    fn truncation_anywhere_is_an_error_naming_the_offset() {
        let good = file(WriteOptions::default());
        assert!(decode(&good, Path::new("x.vdb")).is_ok());
        for cut in (0..good.len()).step_by(97) {
            let e = err(&good[..cut]);
            assert!(e.starts_with("x.vdb: byte "), "{e}");
        }
    }

    #[test]
    fn wrong_magic_and_version() {
        let mut b = file(WriteOptions::default());
        b[1] = 0;
        assert!(err(&b).contains("not an OpenVDB file"));
        let mut b = file(WriteOptions::default());
        b[8] = 200;
        assert!(err(&b).contains("unsupported: file format version 200"));
    }

    #[test]
    fn impossible_counts_are_refused_before_allocating() {
        let good = file(WriteOptions::default());
        // Header: magic, version, library version (20 bytes), offsets flag, UUID
        // (36), file metadata count, then the grid count at byte 61.
        let mut b = good.clone();
        b[61..65].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(err(&b).contains("grids cannot fit"), "{}", err(&b));
        // Root tile and child counts follow the background after "UniformScaleMap" + 120 bytes + 4 + 4.
        let at = find(&good, b"UniformScaleMap") + 15 + 120 + 8;
        let mut b = good.clone();
        b[at..at + 4].copy_from_slice(&0x4000_0000u32.to_le_bytes());
        let e = err(&b);
        assert!(e.contains("root tiles") && e.contains("grid \"ls\""), "{e}");
        let mut b = good.clone();
        b[at + 4..at + 8].copy_from_slice(&0x4000_0000u32.to_le_bytes());
        assert!(err(&b).contains("root children"));
    }

    #[test]
    fn bad_compressed_sizes_and_data_are_errors() {
        let opts = WriteOptions {
            half: false,
            ..WriteOptions::default()
        };
        let good = file(opts);
        let block = i64::from_le_bytes(good[103..111].try_into().unwrap()) as usize;
        // First leaf buffer: 64-byte mask, mode byte, then the i64 size.
        let size_at = block + 64 + 1;
        let mut b = good.clone();
        b[size_at..size_at + 8].copy_from_slice(&(1i64 << 40).to_le_bytes());
        assert!(err(&b).contains("exceeds the"), "{}", err(&b));
        let mut b = good.clone();
        b[size_at..size_at + 8].copy_from_slice(&(-5i64).to_le_bytes());
        assert!(err(&b).contains("expected"));
        // Garbage inside a blosc frame: find one by its header (version 2,
        // LZ4 version 1, LZ4 format, type size 4, preceded by its i64 size).
        let frame = (block + 8..good.len() - 16)
            .find(|&p| {
                good[p] == 2
                    && good[p + 1] == 1
                    && good[p + 2] >> 5 == 1
                    && good[p + 3] == 4
                    && i64::from_le_bytes(good[p - 8..p].try_into().unwrap())
                        == u32::from_le_bytes(good[p + 12..p + 16].try_into().unwrap()) as i64
            })
            .expect("a blosc frame");
        let mut b = good.clone();
        for x in &mut b[frame + 20..frame + 40] {
            *x = 0xee;
        }
        assert!(err(&b).contains("blosc"), "{}", err(&b));
        // A zip stream with garbage.
        let zip = file(WriteOptions {
            codec: crate::io::vdb::Codec::Zip,
            ..opts
        });
        let zblock = i64::from_le_bytes(zip[103..111].try_into().unwrap()) as usize;
        let z = (zblock + 8..zip.len() - 2)
            .find(|&p| {
                zip[p] == 0x78
                    && zip[p + 1] == 0x9c
                    && (1..4096).contains(&i64::from_le_bytes(zip[p - 8..p].try_into().unwrap()))
            })
            .expect("a zlib stream");
        let mut b = zip.clone();
        for x in &mut b[z + 2..z + 14] {
            *x = 0x55;
        }
        assert!(err(&b).contains("zip"), "{}", err(&b));
    }

    #[test]
    fn bad_mode_byte() {
        let good = file(WriteOptions::default());
        let block = i64::from_le_bytes(good[103..111].try_into().unwrap()) as usize;
        let mut b = good.clone();
        b[block + 64] = 9;
        assert!(err(&b).contains("value array mode 9"));
    }
}
