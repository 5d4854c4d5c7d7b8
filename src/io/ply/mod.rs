//! PLY (Stanford polygon file) reader.
//!
//! Reads the three encodings of the PLY specification (Greg Turk, "The PLY
//! Polygon File Format", 1994): `ascii`, `binary_little_endian` and
//! `binary_big_endian`, with every scalar type and its sized alias.
//!
//! What is kept:
//! - element `vertex`: `x y z` (required, any scalar type) become positions;
//!   `nx ny nz` normals; `red green blue` (or `r g b`) colors, divided by 255
//!   for `uchar` and by 65535 for `ushort`, kept as stored for other types.
//!   Every other scalar vertex property (`quality`, `confidence`, `alpha`,
//!   `u`, `v`, ...) becomes a named `f32` attribute with its raw value. List
//!   properties of vertices are skipped. Every vertex is kept, in file order.
//! - element `face`: the list `vertex_indices` (or `vertex_index`), any
//!   count and index types; polygons are triangulated with
//!   [`triangulate_polygon`]. Other face properties are skipped.
//! - element `tristrips`: the list `vertex_indices`, strips separated by -1;
//!   triangle `i` of a strip is `(s[i], s[i+1], s[i+2])` for even `i` and
//!   `(s[i], s[i+2], s[i+1])` for odd `i`, so all face the same way.
//!   Degenerate strip triangles (a repeated index, used to join strips) are
//!   dropped.
//! - any other element is read past and ignored, list properties included.
//!
//! `source_polygons` counts faces plus non-degenerate strip triangles. PLY has
//! no unit or up-axis metadata: positions are taken as meters, Y up.
//!
//! Before anything is allocated, the element counts of the header are checked
//! against the bytes after it (each record takes at least its scalar sizes in
//! binary, two characters per value in ASCII), so a header claiming 10^12
//! vertices is refused at once.

mod data;
mod header;

use crate::io::{Location, ReadError};
use crate::mesh::{strip_triangles, triangulate_polygon, Mesh, MeshFormat, Provenance, UpAxis};
use data::Cursor;
use glam::{DVec3, Vec3};
use header::{Element, Encoding, Kind, Scalar};
use std::collections::BTreeMap;
use std::path::Path;

/// Parses a PLY file held in memory. `path` is used for provenance and errors.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Mesh, ReadError> {
    let header = header::parse(bytes, path)?;
    check_counts(&header, bytes.len(), path)?;

    let vertex_count = vertex_count(&header, path)?;

    let mut cursor = Cursor::new(
        bytes,
        path,
        header.encoding,
        header.data_start,
        header.lines,
    );
    let mut vertices = None;
    let mut polygons = Polygons::default();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut strip_triangles = 0usize;
    for element in &header.elements {
        match element.name.as_str() {
            "vertex" => vertices = Some(read_vertices(&mut cursor, element, path)?),
            "face" => {
                let list = index_list(element, &["vertex_indices", "vertex_index"], path)?;
                cursor.read_element(element, Some(list), |_, items, at| {
                    if items.len() < 3 {
                        return Err(at_error(
                            path,
                            at,
                            element,
                            format!("face has {} corners; at least 3 needed", items.len()),
                        ));
                    }
                    polygons.starts.push(polygons.corners.len());
                    for &v in items {
                        polygons
                            .corners
                            .push(vertex_index(v, vertex_count, path, at, element)?);
                    }
                    Ok(())
                })?;
            }
            "tristrips" => {
                let list = index_list(element, &["vertex_indices"], path)?;
                let mut strip = Vec::new();
                cursor.read_element(element, Some(list), |_, items, at| {
                    strip.clear();
                    for &v in items.iter().chain(std::iter::once(&-1.0)) {
                        if v == -1.0 {
                            strip_triangles += push_strip(&strip, &mut triangles);
                            strip.clear();
                        } else {
                            strip.push(vertex_index(v, vertex_count, path, at, element)?);
                        }
                    }
                    Ok(())
                })?;
            }
            _ => cursor.read_element(element, None, |_, _, _| Ok(()))?,
        }
    }
    if cursor.remaining() > 0 && header.encoding != Encoding::Ascii {
        tracing::warn!(
            "{}: {} bytes after the last element are ignored",
            path.display(),
            cursor.remaining()
        );
    }

    let vertices = vertices.unwrap_or_default();
    let mut face_triangles = Vec::with_capacity(polygons.corners.len());
    for (i, &start) in polygons.starts.iter().enumerate() {
        let end = polygons
            .starts
            .get(i + 1)
            .copied()
            .unwrap_or(polygons.corners.len());
        triangulate_polygon(
            &vertices.positions,
            &polygons.corners[start..end],
            &mut face_triangles,
        );
    }
    face_triangles.extend_from_slice(&triangles);

    Ok(Mesh {
        positions: vertices.positions,
        triangles: face_triangles,
        normals: vertices.normals,
        colors: vertices.colors,
        attributes: vertices.attributes,
        source_polygons: polygons.starts.len() + strip_triangles,
        provenance: Provenance {
            source: path.to_path_buf(),
            format: MeshFormat::Ply,
            up_axis: UpAxis::Y,
            meters_per_unit: 1.0,
        },
    })
}

/// The count of the header's one vertex element; refuses a header with
/// none or several, or with no face or tristrips element.
fn vertex_count(header: &header::Header, path: &Path) -> Result<u64, ReadError> {
    let vertex_count = match header.elements.iter().find(|e| e.name == "vertex") {
        Some(e) => e.count,
        None => {
            return Err(ReadError::malformed(
                path,
                Location::Line(header.lines),
                "the header has no vertex element",
            ))
        }
    };
    if header
        .elements
        .iter()
        .filter(|e| e.name == "vertex")
        .count()
        > 1
    {
        return Err(ReadError::malformed(
            path,
            Location::Line(header.lines),
            "the header has more than one vertex element",
        ));
    }
    if !header
        .elements
        .iter()
        .any(|e| e.name == "face" || e.name == "tristrips")
    {
        return Err(ReadError::unsupported(
            path,
            Location::File,
            "no face or tristrips element: a point cloud is not a mesh",
        ));
    }
    Ok(vertex_count)
}

/// Face corners, all faces in one array.
#[derive(Default)]
struct Polygons {
    corners: Vec<u32>,
    starts: Vec<usize>,
}

#[derive(Default)]
struct Vertices {
    positions: Vec<DVec3>,
    normals: Option<Vec<Vec3>>,
    colors: Option<Vec<Vec3>>,
    attributes: BTreeMap<String, Vec<f32>>,
}

/// Refuses a header whose element counts need more bytes than follow it.
fn check_counts(header: &header::Header, len: usize, path: &Path) -> Result<(), ReadError> {
    let available = len.saturating_sub(header.data_start) as u128;
    // The last ASCII line may lack its line end.
    let slack = u128::from(header.encoding == Encoding::Ascii);
    let mut needed: u128 = 0;
    for e in &header.elements {
        needed += u128::from(e.count) * u128::from(e.min_record_bytes(header.encoding));
        if needed > available + slack {
            return Err(ReadError::malformed(
                path,
                Location::Line(e.line),
                format!(
                    "element {} claims {} records, which need at least {needed} bytes with the elements before it, but the file has {available} bytes after its header",
                    e.name, e.count
                ),
            ));
        }
    }
    Ok(())
}

/// The index of the first of `names` that is a list property of `element`.
fn index_list(element: &Element, names: &[&str], path: &Path) -> Result<usize, ReadError> {
    names
        .iter()
        .find_map(|n| {
            element
                .property(n)
                .filter(|&i| matches!(element.properties[i].kind, Kind::List { .. }))
        })
        .ok_or_else(|| {
            ReadError::malformed(
                path,
                Location::Line(element.line),
                format!(
                    "element {} has no list property {}",
                    element.name,
                    names.join(" or ")
                ),
            )
        })
}

fn at_error(path: &Path, at: &Location, element: &Element, msg: String) -> ReadError {
    ReadError::malformed(path, at.clone(), format!("element {}: {msg}", element.name))
}

/// Checks a vertex index read from a list.
fn vertex_index(
    v: f64,
    vertex_count: u64,
    path: &Path,
    at: &Location,
    element: &Element,
) -> Result<u32, ReadError> {
    if v.fract() != 0.0 || v < 0.0 || v >= vertex_count as f64 || v > u32::MAX as f64 {
        return Err(at_error(
            path,
            at,
            element,
            format!(
                "vertex index {} is out of range (the file has {vertex_count} vertices)",
                crate::num::Num(v)
            ),
        ));
    }
    Ok(v as u32)
}

/// Appends the non-degenerate triangles of one strip
/// ([`strip_triangles`]); returns how many.
fn push_strip(strip: &[u32], out: &mut Vec<[u32; 3]>) -> usize {
    let before = out.len();
    out.extend(strip_triangles(strip));
    out.len() - before
}

/// Reads the vertex element: positions, normals, colors and attributes.
fn read_vertices(
    cursor: &mut Cursor,
    element: &Element,
    path: &Path,
) -> Result<Vertices, ReadError> {
    let scalar = |name: &str| {
        element
            .property(name)
            .filter(|&i| matches!(element.properties[i].kind, Kind::Scalar(_)))
    };
    let find3 = |a, b, c| Some([scalar(a)?, scalar(b)?, scalar(c)?]);
    let Some(xyz) = find3("x", "y", "z") else {
        let missing: Vec<&str> = ["x", "y", "z"]
            .into_iter()
            .filter(|n| scalar(n).is_none())
            .collect();
        return Err(ReadError::malformed(
            path,
            Location::Line(element.line),
            format!(
                "element vertex has no scalar property {}",
                missing.join(", ")
            ),
        ));
    };
    let nxyz = find3("nx", "ny", "nz");
    let rgb = find3("red", "green", "blue").or_else(|| find3("r", "g", "b"));
    let color_scale: Option<[f32; 3]> = rgb.map(|c| {
        c.map(|i| match element.properties[i].kind {
            Kind::Scalar(Scalar::U8) => 1.0 / 255.0,
            Kind::Scalar(Scalar::U16) => 1.0 / 65535.0,
            _ => 1.0,
        })
    });
    let used: Vec<usize> = xyz
        .iter()
        .chain(nxyz.iter().flatten())
        .chain(rgb.iter().flatten())
        .copied()
        .collect();
    let extra: Vec<usize> = (0..element.properties.len())
        .filter(|i| !used.contains(i) && scalar(&element.properties[*i].name).is_some())
        .collect();
    for p in &element.properties {
        if matches!(p.kind, Kind::List { .. }) {
            tracing::warn!(
                "{}: vertex list property {} is skipped",
                path.display(),
                p.name
            );
        }
    }

    // check_counts bounded the count by the file size.
    let n = element.count as usize;
    let mut positions = Vec::with_capacity(n);
    let mut normals = nxyz.map(|_| Vec::with_capacity(n));
    let mut colors = rgb.map(|_| Vec::with_capacity(n));
    let mut attrs: Vec<Vec<f32>> = extra.iter().map(|_| Vec::with_capacity(n)).collect();
    cursor.read_element(element, None, |v, _, at| {
        let p = DVec3::new(v[xyz[0]], v[xyz[1]], v[xyz[2]]);
        if !p.is_finite() {
            return Err(at_error(
                path,
                at,
                element,
                format!(
                    "vertex {} has a non-finite position {}",
                    positions.len(),
                    crate::num::Nums3::from(p)
                ),
            ));
        }
        positions.push(p);
        if let (Some(out), Some(i)) = (normals.as_mut(), nxyz) {
            out.push(Vec3::new(v[i[0]] as f32, v[i[1]] as f32, v[i[2]] as f32));
        }
        if let (Some(out), Some(i), Some(s)) = (colors.as_mut(), rgb, color_scale) {
            out.push(Vec3::new(
                v[i[0]] as f32 * s[0],
                v[i[1]] as f32 * s[1],
                v[i[2]] as f32 * s[2],
            ));
        }
        for (out, &i) in attrs.iter_mut().zip(&extra) {
            out.push(v[i] as f32);
        }
        Ok(())
    })?;
    let attributes = extra
        .iter()
        .zip(attrs)
        .map(|(&i, a)| (element.properties[i].name.clone(), a))
        .collect();
    Ok(Vertices {
        positions,
        normals,
        colors,
        attributes,
    })
}

#[cfg(test)]
mod tests;
