//! The `.vdb` writer.
//!
//! File: header (magic, version 224, library 10.0, "has grid offsets" = 1,
//! 36-character UUID, no file metadata, grid count), then per grid its
//! descriptor (name, type such as `Tree_float_5_4_3[_HalfFloat]`, empty
//! instance parent, three i64 positions patched after the grid is written),
//! compression flags, metadata (sorted by name, as OpenVDB's `MetaMap`),
//! transform, topology and leaf buffers (see `Archive::writeGrid`).
//!
//! The UUID is derived from a hash of the grid bytes, so the same grids and
//! options always give the same file. Leaves are compressed in parallel and
//! concatenated in tree order.

use super::codec::{write_chunk, Codec};
use super::{compression_to_string, VdbError, COMPRESS_ACTIVE_MASK, COMPRESS_BLOSC, COMPRESS_ZIP};
use super::{FILE_VERSION, MAGIC};
use crate::volume::tree::Node;
use crate::volume::{Grid, GridClass, GridData, Internal, Leaf, RootEntry, Tree, VoxelValue};
use rayon::prelude::*;
use std::path::Path;

/// How to write value arrays. Default: blosc with the active mask, full
/// precision (what Houdini writes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriteOptions {
    pub codec: Codec,
    /// Store only active values where inactive ones are ±background (or one
    /// or two other values), as OpenVDB's `COMPRESS_ACTIVE_MASK`.
    pub active_mask: bool,
    /// Store float and Vec3 values as 16-bit halves.
    pub half: bool,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions {
            codec: Codec::Blosc,
            active_mask: true,
            half: false,
        }
    }
}

impl WriteOptions {
    /// The per-grid compression flags.
    pub fn flags(&self) -> u32 {
        let c = match self.codec {
            Codec::None => 0,
            Codec::Zip => COMPRESS_ZIP,
            Codec::Blosc => COMPRESS_BLOSC,
        };
        c | if self.active_mask {
            COMPRESS_ACTIVE_MASK
        } else {
            0
        }
    }
}

/// Writes `grids` to `path` atomically (temporary file and rename).
pub fn write_vdb(path: &Path, grids: &[Grid], opts: &WriteOptions) -> Result<(), VdbError> {
    let bytes = encode(grids, opts).map_err(|(grid, message)| VdbError::Invalid {
        path: path.to_path_buf(),
        grid,
        message,
    })?;
    crate::io::write_atomic(path, &bytes).map_err(|source| VdbError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn put_u32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}
fn put_i32(out: &mut Vec<u8>, v: i32) {
    out.extend_from_slice(&v.to_le_bytes());
}
fn put_i64(out: &mut Vec<u8>, v: i64) {
    out.extend_from_slice(&v.to_le_bytes());
}
fn put_str(out: &mut Vec<u8>, s: &str) {
    put_u32(out, s.len() as u32);
    out.extend_from_slice(s.as_bytes());
}
fn put_vec3d(out: &mut Vec<u8>, v: [f64; 3]) {
    for c in v {
        out.extend_from_slice(&c.to_le_bytes());
    }
}
fn put_mask(out: &mut Vec<u8>, words: &[u64]) {
    for w in words {
        out.extend_from_slice(&w.to_le_bytes());
    }
}

/// Encodes `grids` as a whole `.vdb` file. Errors carry the grid name.
pub fn encode(grids: &[Grid], opts: &WriteOptions) -> Result<Vec<u8>, (Option<String>, String)> {
    for (i, g) in grids.iter().enumerate() {
        if g.name.is_empty() || g.name.contains('\u{1e}') {
            return Err((
                Some(g.name.clone()),
                "grid names must be non-empty and hold no U+001E".into(),
            ));
        }
        if grids[..i].iter().any(|h| h.name == g.name) {
            return Err((Some(g.name.clone()), "two grids have this name".into()));
        }
        if !g.transform.is_valid() {
            return Err((
                Some(g.name.clone()),
                format!(
                    "invalid transform: voxel size {}, translation {} (expected a positive \
                     voxel size and a finite translation)",
                    crate::num::Num(g.transform.voxel_size),
                    crate::num::Nums3(g.transform.translation)
                ),
            ));
        }
    }
    let mut out = Vec::new();
    put_i64(&mut out, MAGIC);
    put_u32(&mut out, FILE_VERSION);
    put_u32(&mut out, 10);
    put_u32(&mut out, 0);
    out.push(1); // has grid offsets
    let uuid_at = out.len();
    out.extend_from_slice(&[b'0'; 36]);
    put_u32(&mut out, 0); // no file metadata
    put_u32(&mut out, grids.len() as u32);
    for g in grids {
        write_grid(&mut out, g, opts);
    }
    let uuid = uuid_of(&out[uuid_at + 36..]);
    out[uuid_at..uuid_at + 36].copy_from_slice(uuid.as_bytes());
    Ok(out)
}

/// A version-4-shaped UUID string from two FNV-1a hashes of `bytes`.
fn uuid_of(bytes: &[u8]) -> String {
    let a = crate::hash::fnv1a(bytes);
    let b = crate::hash::fnv1a_from(0x6c62_272e_07bb_0142, bytes);
    let mut x = ((a as u128) << 64) | b as u128;
    x = (x & !(0xf000u128 << 64)) | (0x4000u128 << 64); // version 4
    x = (x & !(0xc000u128 << 48)) | (0x8000u128 << 48); // RFC 4122 variant
    let h = format!("{x:032x}");
    format!(
        "{}-{}-{}-{}-{}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

fn write_grid(out: &mut Vec<u8>, g: &Grid, opts: &WriteOptions) {
    let half = opts.half;
    put_str(out, &g.name);
    let type_name = format!(
        "Tree_{}_5_4_3{}",
        g.value_type(),
        if half { "_HalfFloat" } else { "" }
    );
    put_str(out, &type_name);
    put_str(out, ""); // instance parent
    let offsets_at = out.len();
    out.extend_from_slice(&[0; 24]);
    let grid_pos = out.len() as i64;
    let flags = opts.flags();
    put_u32(out, flags);
    write_metadata(out, g, opts);
    write_transform(out, g);
    let block_pos = match &g.data {
        GridData::Float(t) => write_tree(out, t, flags, half, opts.codec),
        GridData::Vec3(t) => write_tree(out, t, flags, half, opts.codec),
    };
    let end_pos = out.len() as i64;
    for (i, v) in [grid_pos, block_pos, end_pos].into_iter().enumerate() {
        out[offsets_at + 8 * i..offsets_at + 8 * i + 8].copy_from_slice(&v.to_le_bytes());
    }
}

fn write_metadata(out: &mut Vec<u8>, g: &Grid, opts: &WriteOptions) {
    let (active_voxels, bbox) = match &g.data {
        GridData::Float(t) => t.active_bbox(),
        GridData::Vec3(t) => t.active_bbox(),
    };
    let (lo, hi) = bbox.unwrap_or(([i32::MAX; 3], [i32::MIN; 3]));
    let vec3i = |v: [i32; 3]| v.iter().flat_map(|c| c.to_le_bytes()).collect::<Vec<u8>>();
    let mut entries: Vec<(String, &str, Vec<u8>)> = vec![
        ("file_bbox_min".into(), "vec3i", vec3i(lo)),
        ("file_bbox_max".into(), "vec3i", vec3i(hi)),
        (
            "file_compression".into(),
            "string",
            compression_to_string(opts.flags()).into_bytes(),
        ),
        (
            "file_mem_bytes".into(),
            "int64",
            (mem_bytes(g) as i64).to_le_bytes().to_vec(),
        ),
        (
            "file_voxel_count".into(),
            "int64",
            (active_voxels as i64).to_le_bytes().to_vec(),
        ),
        (
            "is_saved_as_half_float".into(),
            "bool",
            vec![opts.half as u8],
        ),
        ("name".into(), "string", g.name.clone().into_bytes()),
    ];
    if g.class != GridClass::Unknown {
        entries.push((
            "class".into(),
            "string",
            g.class.as_str().as_bytes().to_vec(),
        ));
    }
    for e in &g.extra_metadata {
        if !entries.iter().any(|(n, _, _)| *n == e.name) {
            entries.push((e.name.clone(), e.type_name.as_str(), e.bytes.clone()));
        }
    }
    entries.sort_by(|a, b| a.0.cmp(&b.0));
    put_u32(out, entries.len() as u32);
    for (name, ty, bytes) in entries {
        put_str(out, &name);
        put_str(out, ty);
        put_u32(out, bytes.len() as u32);
        out.extend_from_slice(&bytes);
    }
}

/// An estimate of the in-memory size of the tree, for `file_mem_bytes`.
fn mem_bytes(g: &Grid) -> u64 {
    fn of<T: VoxelValue>(t: &Tree<T>) -> u64 {
        let s = T::SIZE as u64;
        let mut bytes = 64;
        for u in t.uppers() {
            bytes += 32768 * (s + 8) + 8192;
            for (_, l) in u.iter_children() {
                bytes += 4096 * (s + 8) + 1024 + l.iter_children().count() as u64 * (512 * s + 96);
            }
        }
        bytes
    }
    match &g.data {
        GridData::Float(t) => of(t),
        GridData::Vec3(t) => of(t),
    }
}

/// `UniformScaleMap` when there is no translation, else
/// `UniformScaleTranslateMap` (translation first). The derived values are
/// OpenVDB's: scale, |scale| (voxel size), 1/scale, 1/scale², 1/scale / 2.
fn write_transform(out: &mut Vec<u8>, g: &Grid) {
    let t = &g.transform;
    let s = t.voxel_size;
    if t.translation == [0.0; 3] {
        put_str(out, "UniformScaleMap");
    } else {
        put_str(out, "UniformScaleTranslateMap");
        put_vec3d(out, t.translation);
    }
    let inv = 1.0 / s;
    for v in [s, s.abs(), inv, inv * inv, inv / 2.0] {
        put_vec3d(out, [v; 3]);
    }
}

/// Writes topology and buffers; returns the file position of the buffers.
fn write_tree<T: VoxelValue>(
    out: &mut Vec<u8>,
    t: &Tree<T>,
    flags: u32,
    half: bool,
    codec: Codec,
) -> i64 {
    let ctx = ValueCtx {
        background: t.background,
        flags,
        half,
        codec,
    };
    put_i32(out, 1); // buffer count
    let bg = if half {
        t.background.to_half_precision()
    } else {
        t.background
    };
    bg.put(out);
    let tiles: Vec<_> = t
        .root
        .iter()
        .filter_map(|(k, e)| match e {
            RootEntry::Tile { value, active } => Some((k, value, active)),
            RootEntry::Child(_) => None,
        })
        .collect();
    put_u32(out, tiles.len() as u32);
    put_u32(out, (t.root.len() - tiles.len()) as u32);
    for (k, value, active) in tiles {
        for c in k {
            put_i32(out, *c);
        }
        value.put(out);
        out.push(*active as u8);
    }
    for (k, e) in &t.root {
        if let RootEntry::Child(u) = e {
            for c in k {
                put_i32(out, *c);
            }
            write_internal(out, u, &ctx, |out, l| {
                write_internal(out, l, &ctx, |out, leaf: &Leaf<T>| {
                    put_mask(out, &leaf.value_mask)
                })
            });
        }
    }
    let block_pos = out.len() as i64;
    let leaves = t.leaves();
    let chunks: Vec<Vec<u8>> = leaves
        .par_chunks(256)
        .map(|chunk| {
            let mut buf = Vec::new();
            for leaf in chunk {
                put_mask(&mut buf, &leaf.value_mask);
                write_values(&mut buf, &leaf.values, &leaf.value_mask, None, &ctx);
            }
            buf
        })
        .collect();
    for c in chunks {
        out.extend_from_slice(&c);
    }
    block_pos
}

struct ValueCtx<T> {
    background: T,
    flags: u32,
    half: bool,
    codec: Codec,
}

fn write_internal<C: Node<T>, T: VoxelValue, const L: u32>(
    out: &mut Vec<u8>,
    node: &Internal<C, T, L>,
    ctx: &ValueCtx<T>,
    mut child: impl FnMut(&mut Vec<u8>, &C),
) {
    put_mask(out, &node.child_mask);
    // A child slot is never also an active tile.
    let value_mask: Vec<u64> = node
        .value_mask
        .iter()
        .zip(&node.child_mask)
        .map(|(v, c)| v & !c)
        .collect();
    put_mask(out, &value_mask);
    let zero = T::default();
    let values: Vec<T> = (0..node.tiles.len())
        .map(|n| {
            if node.is_child(n) {
                zero
            } else {
                node.tiles[n]
            }
        })
        .collect();
    write_values(out, &values, &value_mask, Some(&node.child_mask), ctx);
    for (_, c) in node.iter_children() {
        child(out, c);
    }
}

fn bit(mask: &[u64], n: usize) -> bool {
    mask[n >> 6] & (1 << (n & 63)) != 0
}

/// OpenVDB's `writeCompressedValues`: a mode byte, the inactive values and
/// selection mask the mode needs, then the stored values through the codec.
/// Modes (with the active mask): 0 inactive = +bg, 1 = -bg, 2 = one other
/// value, 3 = ±bg by mask, 4 = bg or one value by mask, 5 = two values by
/// mask, 6 = all values stored.
fn write_values<T: VoxelValue>(
    out: &mut Vec<u8>,
    values: &[T],
    value_mask: &[u64],
    child_mask: Option<&[u64]>,
    ctx: &ValueCtx<T>,
) {
    let n = values.len();
    let mut mode = 6u8;
    let mut inactive = [ctx.background; 2];
    if ctx.flags & COMPRESS_ACTIVE_MASK != 0 {
        let bg = ctx.background;
        let mut unique = 0;
        for (i, &v) in values.iter().enumerate() {
            if bit(value_mask, i) || child_mask.is_some_and(|c| bit(c, i)) {
                continue;
            }
            let seen = (unique > 0 && v == inactive[0]) || (unique > 1 && v == inactive[1]);
            if !seen {
                if unique < 2 {
                    inactive[unique] = v;
                }
                unique += 1;
                if unique > 2 {
                    break;
                }
            }
        }
        mode = match unique {
            0 => 0,
            1 if inactive[0] == bg => 0,
            1 if inactive[0] == bg.negative() => 1,
            1 => 2,
            2 if inactive[0] != bg && inactive[1] != bg => 5,
            2 if inactive[1] == bg => {
                if inactive[0] == bg.negative() {
                    3
                } else {
                    4
                }
            }
            2 => {
                inactive.swap(0, 1);
                if inactive[0] == bg.negative() {
                    3
                } else {
                    4
                }
            }
            _ => 6,
        };
    }
    out.push(mode);
    if matches!(mode, 2 | 4 | 5) {
        let t = |v: T| if ctx.half { v.to_half_precision() } else { v };
        t(inactive[0]).put(out);
        if mode == 5 {
            t(inactive[1]).put(out);
        }
    }
    let mut raw = Vec::with_capacity(n * T::SIZE);
    let mut put = |v: &T| {
        if ctx.half {
            v.put_half(&mut raw)
        } else {
            v.put(&mut raw)
        }
    };
    let mut count = 0;
    if mode == 6 {
        values.iter().for_each(&mut put);
        count = n;
    } else {
        let mut selection = vec![0u64; n.div_ceil(64)];
        for (i, v) in values.iter().enumerate() {
            if bit(value_mask, i) {
                put(v);
                count += 1;
            } else if *v == inactive[1] {
                // As OpenVDB, child slots (value 0) take part in the selection.
                selection[i >> 6] |= 1 << (i & 63);
            }
        }
        if matches!(mode, 3..=5) {
            put_mask(out, &selection);
        }
    }
    if ctx.half && count == 0 {
        return; // HalfWriter writes nothing at all for an empty array.
    }
    write_chunk(out, &raw, ctx.codec);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::vdb::decode;
    use crate::volume::Transform;

    fn sample_grids() -> Vec<Grid> {
        let ls = Grid::level_set_sphere("ls", 1.0, [-0.5, 0.25, 0.0], 0.1, 3.0);
        let mut fog = Grid::new_float(
            "fog",
            GridClass::FogVolume,
            Transform::new(0.5, [1.0, 2.0, -3.0]),
            0.0,
        );
        let mut cd = Grid::new_vec3("Cd", GridClass::Unknown, Transform::default(), [0.0; 3]);
        if let (GridData::Float(t), GridData::Vec3(c)) = (&mut fog.data, &mut cd.data) {
            for i in -12..9 {
                for j in -3..4 {
                    t.set([i * 3, j, 5000 - i], (i * j) as f32 * 0.1);
                    c.set([i, -j * 700, 3], [i as f32, j as f32, 0.5]);
                }
            }
            // Inactive values of several kinds, to exercise modes 2 to 6.
            t.set_value([0, 0, 5000], 0.75, false);
            t.set_value([0, 1, 5000], -0.0, false);
            t.set_value([0, 2, 5000], 9.0, false);
            c.set_value([1, 1, 3], [1.0, 2.0, 3.0], false);
        }
        vec![ls, fog, cd]
    }

    fn all_options() -> Vec<WriteOptions> {
        let mut v = Vec::new();
        for codec in [Codec::None, Codec::Zip, Codec::Blosc] {
            for active_mask in [false, true] {
                for half in [false, true] {
                    v.push(WriteOptions {
                        codec,
                        active_mask,
                        half,
                    });
                }
            }
        }
        v
    }

    fn same_tree<T: VoxelValue>(a: &Tree<T>, b: &Tree<T>, half: bool) {
        let h = |v: T| if half { v.to_half_precision() } else { v };
        assert_eq!(h(a.background), b.background);
        assert_eq!(a.active_voxel_count(), b.active_voxel_count());
        let (la, lb) = (a.leaves(), b.leaves());
        assert_eq!(la.len(), lb.len());
        for (x, y) in la.iter().zip(&lb) {
            assert_eq!(x.origin, y.origin);
            assert_eq!(x.value_mask, y.value_mask);
            for n in 0..512 {
                assert_eq!(h(x.values[n]), y.values[n], "leaf {:?} voxel {n}", x.origin);
            }
        }
    }

    #[test]
    fn every_option_round_trips_through_our_reader() {
        let grids = sample_grids();
        for opts in all_options() {
            let bytes = encode(&grids, &opts).unwrap();
            let back = decode(&bytes, Path::new("mem.vdb")).unwrap();
            assert_eq!(back.len(), 3);
            for (g, r) in grids.iter().zip(&back) {
                assert_eq!(r.grid.name, g.name);
                assert_eq!(r.grid.class, g.class);
                assert_eq!(r.grid.transform, g.transform);
                assert_eq!(r.half, opts.half);
                assert_eq!(r.compression, opts.flags());
                match (&g.data, &r.grid.data) {
                    (GridData::Float(a), GridData::Float(b)) => same_tree(a, b, opts.half),
                    (GridData::Vec3(a), GridData::Vec3(b)) => same_tree(a, b, opts.half),
                    _ => panic!("value type changed"),
                }
            }
        }
    }

    #[test]
    fn output_is_deterministic_across_thread_counts() {
        let grids = sample_grids();
        let opts = WriteOptions::default();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let four = rayon::ThreadPoolBuilder::new()
            .num_threads(4)
            .build()
            .unwrap();
        let a = one.install(|| encode(&grids, &opts).unwrap());
        let b = four.install(|| encode(&grids, &opts).unwrap());
        assert_eq!(a, b);
        // The UUID is 36 characters of hex and dashes at byte 21.
        let uuid = std::str::from_utf8(&a[21..57]).unwrap();
        assert_eq!(uuid.matches('-').count(), 4);
        assert!(uuid.chars().all(|c| c == '-' || c.is_ascii_hexdigit()));
    }

    #[test]
    fn active_mask_and_codecs_shrink_a_level_set() {
        let grids = vec![Grid::level_set_sphere("ls", 2.0, [0.0; 3], 0.1, 3.0)];
        let size = |codec, active_mask| {
            encode(
                &grids,
                &WriteOptions {
                    codec,
                    active_mask,
                    half: false,
                },
            )
            .unwrap()
            .len()
        };
        let raw = size(Codec::None, false);
        assert!(size(Codec::None, true) < raw * 2 / 3);
        assert!(size(Codec::Zip, true) < size(Codec::None, true));
        assert!(size(Codec::Blosc, true) < size(Codec::None, true));
    }

    #[test]
    fn invalid_grids_are_refused() {
        let g = Grid::new_float("a", GridClass::Unknown, Transform::default(), 0.0);
        let err = encode(&[g.clone(), g.clone()], &WriteOptions::default()).unwrap_err();
        assert!(err.1.contains("two grids"));
        let mut bad = g.clone();
        bad.transform.voxel_size = 0.0;
        assert!(encode(&[bad], &WriteOptions::default()).is_err());
        let mut unnamed = g;
        unnamed.name.clear();
        assert!(encode(&[unnamed], &WriteOptions::default()).is_err());
    }
}
