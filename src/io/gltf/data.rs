//! glTF buffers and accessors: loading buffer bytes (GLB binary chunk, base64
//! data URIs, external files) and decoding accessors with every byte range
//! checked first.
//!
//! The `gltf` crate's own importer and accessor iterators are not used: the
//! importer gives no message naming the missing buffer, and the iterators
//! index slices without bounds checks, so an accessor pointing past its
//! buffer would panic. Here each range is checked and a failure names the
//! buffer or accessor (glTF 2.0 specification, sections 3.6 "Buffers and
//! Buffer Views" and 3.6.2 "Accessors").

use crate::io::{Location, ReadError};
use base64::Engine;
use gltf::accessor::{DataType, Dimensions};
use gltf::buffer::Source;
use std::path::Path;

/// Loads the bytes of every buffer of `document`. External files are found
/// relative to the folder of `path`.
pub fn load_buffers(
    document: &gltf::Document,
    mut blob: Option<Vec<u8>>,
    path: &Path,
) -> Result<Vec<Vec<u8>>, ReadError> {
    let mut out = Vec::new();
    for buffer in document.buffers() {
        let i = buffer.index();
        let (data, label) = match buffer.source() {
            Source::Bin => {
                let Some(data) = blob.take() else {
                    return Err(ReadError::malformed(
                        path,
                        Location::Element(format!("buffer {i}")),
                        "refers to the GLB binary chunk, but the file has none",
                    ));
                };
                (data, format!("buffer {i} (GLB binary chunk)"))
            }
            Source::Uri(uri) => {
                let label = if uri.starts_with("data:") {
                    format!("buffer {i} (data URI)")
                } else {
                    format!("buffer {i} ({uri:?})")
                };
                (read_uri(uri, path, &label)?, label)
            }
        };
        if data.len() < buffer.length() {
            return Err(ReadError::malformed(
                path,
                Location::Element(label),
                format!(
                    "holds {} bytes but its byteLength is {}",
                    data.len(),
                    buffer.length()
                ),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// Reads a buffer URI: a base64 `data:` URI or a relative file path
/// (percent-encoded, RFC 3986) that stays inside the glTF file's folder.
fn read_uri(uri: &str, path: &Path, label: &str) -> Result<Vec<u8>, ReadError> {
    let at = || Location::Element(label.to_string());
    if let Some(rest) = uri.strip_prefix("data:") {
        let Some((media, payload)) = rest.split_once(',') else {
            return Err(ReadError::malformed(path, at(), "data URI has no comma"));
        };
        if !media.ends_with(";base64") {
            return Err(ReadError::unsupported(
                path,
                at(),
                "data URI is not base64-encoded",
            ));
        }
        return base64::engine::general_purpose::STANDARD
            .decode(payload)
            .map_err(|e| ReadError::malformed(path, at(), format!("bad base64 data URI: {e}")));
    }
    let scheme = uri.split_once(':').map(|(s, _)| s);
    if scheme.is_some_and(|s| !s.is_empty() && !s.contains('/') && s.len() > 1) {
        return Err(ReadError::unsupported(
            path,
            at(),
            "only relative file paths and base64 data URIs are read",
        ));
    }
    let relative = percent_decode(uri)
        .ok_or_else(|| ReadError::malformed(path, at(), "the URI has a bad percent escape"))?;
    let folder = path.parent().unwrap_or(Path::new(""));
    let file = crate::io::paths::inside(folder, Path::new(&relative))
        .map_err(|message| ReadError::malformed(path, at(), message))?;
    std::fs::read(&file).map_err(|e| {
        ReadError::malformed(
            path,
            at(),
            format!("cannot read the buffer file {}: {e}", file.display()),
        )
    })
}

fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// The values of an accessor, `dims` per element, widened to `f64` (exact
/// for every glTF component type). Normalized integers are mapped to
/// [0, 1] or [-1, 1] as section 3.11 of the specification says.
pub struct Values {
    pub(crate) dims: usize,
    pub(crate) data: Vec<f64>,
}

impl Values {
    pub fn count(&self) -> usize {
        self.data.len() / self.dims.max(1)
    }
}

/// Decodes accessor `accessor`, after checking that its bytes lie inside its
/// buffer view and the view inside its buffer.
pub fn read_accessor(
    accessor: &gltf::Accessor,
    buffers: &[Vec<u8>],
    path: &Path,
) -> Result<Values, ReadError> {
    let index = accessor.index();
    let bad = |msg: String| ReadError::malformed(path, Location::Accessor(index), msg);
    if accessor.sparse().is_some() {
        return Err(ReadError::unsupported(
            path,
            Location::Accessor(index),
            "sparse accessors are not read",
        ));
    }
    let dims = match accessor.dimensions() {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 => 4,
        other => {
            return Err(ReadError::unsupported(
                path,
                Location::Accessor(index),
                format!("{other:?} accessors are not read for vertex data"),
            ))
        }
    };
    let Some(view) = accessor.view() else {
        return Err(ReadError::unsupported(
            path,
            Location::Accessor(index),
            "accessors without a bufferView (all zeros) are not read",
        ));
    };
    let ty = accessor.data_type();
    let comp = ty.size();
    let elem = comp * dims;
    let count = accessor.count();
    let Some(data) = buffers.get(view.buffer().index()) else {
        return Err(bad(format!(
            "buffer view {} refers to a missing buffer {}",
            view.index(),
            view.buffer().index()
        )));
    };
    let view_end = view.offset().checked_add(view.length());
    if view_end.is_none_or(|e| e > data.len()) {
        return Err(bad(format!(
            "buffer view {} (bytes {} + {}) runs past the end of buffer {} ({} bytes)",
            view.index(),
            view.offset(),
            view.length(),
            view.buffer().index(),
            data.len()
        )));
    }
    let stride = view.stride().unwrap_or(elem);
    if stride < elem {
        return Err(bad(format!(
            "buffer view {} has byteStride {stride}, less than the {elem} bytes of one element",
            view.index()
        )));
    }
    if count == 0 {
        return Ok(Values {
            dims,
            data: Vec::new(),
        });
    }
    let needed = (count - 1)
        .checked_mul(stride)
        .and_then(|n| n.checked_add(elem))
        .and_then(|n| n.checked_add(accessor.offset()));
    if needed.is_none_or(|n| n > view.length()) {
        return Err(bad(format!(
            "{count} elements of {elem} bytes from byte {} with stride {stride} run past the end of buffer view {} ({} bytes)",
            accessor.offset(),
            view.index(),
            view.length()
        )));
    }
    let normalized = accessor.normalized();
    let start = view.offset() + accessor.offset();
    // The range check above bounds `count` by the bytes of the view.
    let mut out = Vec::with_capacity(count * dims);
    for k in 0..count {
        let base = start + k * stride;
        for c in 0..dims {
            let at = base + c * comp;
            out.push(component(&data[at..at + comp], ty, normalized));
        }
    }
    Ok(Values { dims, data: out })
}

/// One little-endian component, normalized if asked.
fn component(b: &[u8], ty: DataType, normalized: bool) -> f64 {
    let (v, max) = match ty {
        DataType::I8 => (b[0] as i8 as f64, 127.0),
        DataType::U8 => (b[0] as f64, 255.0),
        DataType::I16 => (i16::from_le_bytes([b[0], b[1]]) as f64, 32767.0),
        DataType::U16 => (u16::from_le_bytes([b[0], b[1]]) as f64, 65535.0),
        DataType::U32 => (
            u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            4294967295.0,
        ),
        DataType::F32 => return f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
    };
    if normalized {
        (v / max).max(-1.0)
    } else {
        v
    }
}
