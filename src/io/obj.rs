//! Wavefront OBJ reader.
//!
//! Reads `v` (with optional `w`, or `r g b` vertex colors as written by
//! MeshLab and ZBrush), `vn`, and `f` with any number of corners in the forms
//! `v`, `v/vt`, `v/vt/vn` and `v//vn`, positive or negative (relative)
//! indices. Objects, groups, smoothing groups and materials are merged into one
//! mesh; lines (`l`), points (`p`), curves and texture coordinates are skipped.
//! Every `v` is kept, referenced or not, in file order.
//!
//! OBJ has no unit or up-axis metadata: positions are taken as meters, Y up.

use crate::io::{Location, ReadError};
use crate::mesh::{triangulate_polygon, Mesh, MeshFormat, Provenance, UpAxis};
use glam::{DVec3, Vec3};
use std::path::Path;

/// A face's corners, resolved to 0-based indices, with the line that
/// defined it: vertex and (where given) normal of each corner.
type Face = (usize, Vec<i64>, Vec<Option<i64>>);

/// Parses an OBJ file held in memory. `path` is used for provenance and errors.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Mesh, ReadError> {
    let mut positions: Vec<DVec3> = Vec::new();
    let mut colors: Vec<Option<Vec3>> = Vec::new();
    let mut file_normals: Vec<Vec3> = Vec::new();
    // Corner lists of every face, with the line that defined it, resolved to
    // 0-based indices. Positive indices may point forward (some exporters
    // write faces first), so ranges are checked once the whole file is read.
    let mut faces: Vec<Face> = Vec::new();
    let mut texcoords = 0i64;

    let malformed =
        |line: usize, msg: String| ReadError::malformed(path, Location::Line(line), msg);

    for (lineno, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let lineno = lineno + 1;
        let text = String::from_utf8_lossy(raw);
        let text = text.split('#').next().unwrap_or("").trim();
        if text.is_empty() {
            continue;
        }
        let mut words = text.split_ascii_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        match keyword {
            "v" => {
                let (p, c) = parse_vertex(words, lineno, path)?;
                positions.push(p);
                colors.push(c);
            }
            "vn" => {
                let vals = parse_floats(words, lineno, path)?;
                if vals.len() != 3 {
                    return Err(malformed(
                        lineno,
                        format!("normal has {} numbers; expected 3", vals.len()),
                    ));
                }
                file_normals.push(Vec3::new(vals[0] as f32, vals[1] as f32, vals[2] as f32));
            }
            "vt" => texcoords += 1,
            "f" | "fo" => faces.push(parse_face(
                words,
                (positions.len(), texcoords as usize, file_normals.len()),
                lineno,
                path,
            )?),
            // Grouping, materials and free-form geometry carry nothing we use.
            "o" | "g" | "s" | "usemtl" | "mtllib" | "l" | "p" | "vp" | "cstype" | "deg"
            | "curv" | "curv2" | "surf" | "parm" | "trim" | "hole" | "scrv" | "sp" | "end"
            | "con" | "mg" | "bevel" | "c_interp" | "d_interp" | "lod" | "shadow_obj"
            | "trace_obj" | "ctech" | "stech" | "bmat" | "step" | "call" | "csh" | "maplib"
            | "usemap" => {}
            other => {
                return Err(ReadError::unsupported(
                    path,
                    Location::Line(lineno),
                    format!("unknown OBJ statement {other:?}"),
                ))
            }
        }
    }

    let (triangles, normals) = assemble(&positions, &file_normals, &faces, path)?;
    let colors = if colors.iter().any(Option::is_some) {
        Some(colors.into_iter().map(|c| c.unwrap_or(Vec3::ONE)).collect())
    } else {
        None
    };

    Ok(Mesh {
        positions,
        triangles,
        normals,
        colors,
        attributes: Default::default(),
        source_polygons: faces.len(),
        provenance: Provenance {
            source: path.to_path_buf(),
            format: MeshFormat::Obj,
            up_axis: UpAxis::Y,
            meters_per_unit: 1.0,
        },
    })
}

/// A `v` statement: the position, and the colour where it has one.
fn parse_vertex<'a>(
    words: impl Iterator<Item = &'a str>,
    lineno: usize,
    path: &Path,
) -> Result<(DVec3, Option<Vec3>), ReadError> {
    let malformed =
        |line: usize, msg: String| ReadError::malformed(path, Location::Line(line), msg);
    let vals = parse_floats(words, lineno, path)?;
    let (p, c) = match vals.len() {
        3 | 4 => (DVec3::new(vals[0], vals[1], vals[2]), None),
        6 | 7 => (
            DVec3::new(vals[0], vals[1], vals[2]),
            Some(Vec3::new(vals[3] as f32, vals[4] as f32, vals[5] as f32)),
        ),
        n => {
            return Err(malformed(
                lineno,
                format!("vertex has {n} numbers; expected 3, 4, 6 or 7"),
            ))
        }
    };
    if !p.is_finite() {
        return Err(malformed(
            lineno,
            format!(
                "vertex position {} is not finite",
                crate::num::Nums3::from(p)
            ),
        ));
    }
    Ok((p, c))
}

/// An `f` statement's corners, resolved against the `counts` of vertices,
/// texture coordinates and normals read so far.
fn parse_face<'a>(
    words: impl Iterator<Item = &'a str>,
    counts: (usize, usize, usize),
    lineno: usize,
    path: &Path,
) -> Result<Face, ReadError> {
    let malformed =
        |line: usize, msg: String| ReadError::malformed(path, Location::Line(line), msg);
    let mut corners = Vec::new();
    let mut corner_normals = Vec::new();
    for word in words {
        let mut parts = word.split('/');
        let v = parts.next().unwrap_or("");
        let vt = parts.next();
        let vn = parts.next();
        let vi = parse_index(v, counts.0, lineno, path, "vertex")?;
        if let Some(vt) = vt.filter(|s| !s.is_empty()) {
            parse_index(vt, counts.1, lineno, path, "texture coordinate")?;
        }
        let ni = match vn.filter(|s| !s.is_empty()) {
            Some(s) => Some(parse_index(s, counts.2, lineno, path, "normal")?),
            None => None,
        };
        corners.push(vi);
        corner_normals.push(ni);
    }
    if corners.len() < 3 {
        return Err(malformed(
            lineno,
            format!("face has {} corners; at least 3 needed", corners.len()),
        ));
    }
    Ok((lineno, corners, corner_normals))
}

/// Triangles, and vertex normals where the file gives any.
type Assembled = (Vec<[u32; 3]>, Option<Vec<Vec3>>);

/// The triangles of `faces`, each corner checked against the vertices and
/// normals read, and the vertex normals (the sum of each vertex's corner
/// normals, normalized) where the faces give any.
fn assemble(
    positions: &[DVec3],
    file_normals: &[Vec3],
    faces: &[Face],
    path: &Path,
) -> Result<Assembled, ReadError> {
    let malformed =
        |line: usize, msg: String| ReadError::malformed(path, Location::Line(line), msg);
    let nv = positions.len();
    let mut triangles = Vec::with_capacity(faces.len() * 2);
    let mut normal_sum = vec![Vec3::ZERO; if file_normals.is_empty() { 0 } else { nv }];
    let mut corners_u32 = Vec::new();
    for (lineno, corners, corner_normals) in faces {
        corners_u32.clear();
        for (&c, &cn) in corners.iter().zip(corner_normals) {
            if c < 0 || c as usize >= nv {
                return Err(malformed(
                    *lineno,
                    format!(
                        "face refers to vertex {} but the file has {nv} vertices",
                        c + 1
                    ),
                ));
            }
            if let Some(ni) = cn {
                if ni < 0 || ni as usize >= file_normals.len() {
                    return Err(malformed(
                        *lineno,
                        format!(
                            "face refers to normal {} but the file has {} normals",
                            ni + 1,
                            file_normals.len()
                        ),
                    ));
                }
                normal_sum[c as usize] += file_normals[ni as usize];
            }
            corners_u32.push(c as u32);
        }
        triangulate_polygon(positions, &corners_u32, &mut triangles);
    }

    let normals = if normal_sum.iter().any(|n| *n != Vec3::ZERO) {
        Some(
            normal_sum
                .into_iter()
                .map(|n| n.normalize_or_zero())
                .collect(),
        )
    } else {
        None
    };
    Ok((triangles, normals))
}

fn parse_floats<'a>(
    words: impl Iterator<Item = &'a str>,
    lineno: usize,
    path: &Path,
) -> Result<Vec<f64>, ReadError> {
    words
        .map(|w| {
            w.parse::<f64>().map_err(|_| {
                ReadError::malformed(
                    path,
                    Location::Line(lineno),
                    format!("{w:?} is not a number"),
                )
            })
        })
        .collect()
}

/// Turns a 1-based or negative (relative to `count` so far) OBJ index into a
/// 0-based one. Positive indices are range-checked later, since they may
/// point forward.
fn parse_index(
    word: &str,
    count: usize,
    lineno: usize,
    path: &Path,
    what: &str,
) -> Result<i64, ReadError> {
    let i: i64 = word.parse().map_err(|_| {
        ReadError::malformed(
            path,
            Location::Line(lineno),
            format!("{word:?} is not a {what} index"),
        )
    })?;
    match i {
        0 => Err(ReadError::malformed(
            path,
            Location::Line(lineno),
            format!("{what} index 0 (OBJ indices start at 1)"),
        )),
        i if i > 0 => Ok(i - 1),
        i => {
            let r = count as i64 + i;
            if r < 0 {
                Err(ReadError::malformed(
                    path,
                    Location::Line(lineno),
                    format!("relative {what} index {i} reaches before the first of {count}"),
                ))
            } else {
                Ok(r)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_str(s: &str) -> Result<Mesh, ReadError> {
        parse(s.as_bytes(), Path::new("test.obj"))
            .and_then(|m| crate::io::check(m, Path::new("test.obj")))
    }

    #[test]
    fn quads_ngons_and_negative_indices() {
        let m = parse_str(
            "o a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\n\
             g b\nv 0 0 1 1 0 0\nv 1 0 1\nv 2 1 1\nv 1 2 1\nv 0 1 1\nf 5/1 6 7 8 9\nv 9 9 9\n",
        )
        .unwrap();
        assert_eq!(m.positions.len(), 10);
        assert_eq!(m.triangles.len(), 2 + 3);
        assert_eq!(m.source_polygons, 2);
        assert_eq!(m.triangles[0..2], [[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.topology().unreferenced_vertices, 1);
        let colors = m.colors.unwrap();
        assert_eq!(colors[4], Vec3::new(1.0, 0.0, 0.0));
        assert_eq!(colors[5], Vec3::ONE);
    }

    #[test]
    fn face_normals_become_vertex_normals() {
        let m = parse_str("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 2\nf 1//1 2//1 3//1\n").unwrap();
        assert_eq!(m.normals.unwrap(), vec![Vec3::Z; 3]);
    }

    #[test]
    fn errors_name_the_line() {
        let cases = [
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "line 4", "vertex 4"),
            (
                "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
                "line 2",
                "not finite",
            ),
            ("v 0 0 0\nv inf 0 0\n", "line 2", "not finite"),
            ("v 0 0 0\nv 1 0 x\n", "line 2", "not a number"),
            ("v 0 0 0\nf 1 -2 1\n", "line 2", "relative"),
            ("v 0 0 0\nv 1 0 0\nf 1 2\n", "line 3", "corners"),
            ("v 0 0 0\nf 0 1 1\n", "line 2", "index 0"),
            // A problem of the whole file names no place.
            ("# nothing\n", "test.obj: the mesh", "no triangles"),
            ("v 0 0 0\nwhat 1\n", "line 2", "unknown"),
        ];
        for (text, place, what) in cases {
            let err = parse_str(text).unwrap_err().to_string();
            assert!(err.starts_with("test.obj: "), "{err}");
            assert!(
                err.contains(place) && err.contains(what),
                "{text:?} gave {err}"
            );
        }
    }
}
