//! USD reader: every UsdGeomMesh of a composed stage, in world space, merged.
//!
//! Built on the pure-Rust `openusd` crate (0.6), which reads `.usda` text,
//! `.usdc` crate and `.usdz` package layers and composes the stage
//! (sublayers, references, payloads, variants, inherits). A `.usd` file may be
//! either encoding; it is told apart by content (`PXR-USDC` magic or a
//! `#usda` header) and [`Provenance::format`] records what the file really is.
//!
//! What is read, following the UsdGeom schemas
//! (<https://openusd.org/release/api/usd_geom_page_front.html>):
//!
//! - **Prims**: the default traversal of the composed stage (active, loaded,
//!   defined, non-abstract prims, so inactive prims, `class` prims and
//!   `over`-only prims are skipped), keeping those of type `Mesh`. Traversal
//!   stops at instance prims as in C++ USD's default predicate: instanced
//!   content (prototypes, instance proxies) is not read, and a warning is
//!   logged for each instance met. Invisible meshes and all purposes (render,
//!   proxy, guide) are read.
//! - **Transforms**: each mesh's points are taken to world space with the
//!   xformOp stacks composed down the hierarchy (see `xform`), then scaled
//!   by the stage's `metersPerUnit`, so [`Mesh::positions`] is in meters.
//! - **Time**: every attribute is read at its default value, else at its
//!   earliest time sample (see `values`).
//! - **Topology**: `points`, `faceVertexCounts` and `faceVertexIndices`.
//!   Faces are triangulated with [`triangulate_polygon`]. Subdivision
//!   surfaces (`subdivisionScheme` other than `none`) are read as their
//!   control cage. Faces listed in `holeIndices` give no triangles and are
//!   **not** counted in [`Mesh::source_polygons`] (which counts the faces
//!   that were triangulated); [`PrimSummary`] reports faces and holes apart.
//! - **Winding**: triangles follow the face's vertex order, reversed when
//!   `orientation = "leftHanded"`, and reversed (again) when the world
//!   matrix mirrors (negative determinant), as Hydra does, so that faces that
//!   USD shows as front-facing are counter-clockwise in our mesh.
//! - **Colors**: `primvars:displayColor` (indexed or not) as vertex colors:
//!   `vertex`/`varying` as they are, `constant` broadcast to every point,
//!   `uniform` (per face) and `faceVarying` (per face corner) averaged over
//!   the faces, or corners, that use each point. Points no face uses, and the
//!   points of merged meshes without displayColor, are white (1, 1, 1).
//! - **Normals**: `primvars:normals`, else `normals` (whose interpolation
//!   falls back to `vertex`), taken to world space by the inverse transpose
//!   of the world matrix and normalized. `vertex`/`varying` normals are kept
//!   per point; `uniform` and `faceVarying` normals are summed per point and
//!   normalized, as the OBJ reader does. Merged meshes without normals give
//!   zero vectors.
//! - **Other primvars**: every other floating-point `primvars:*` of
//!   `vertex` or `varying` interpolation and `elementSize` 1 becomes a named
//!   attribute without the `primvars:` prefix: a scalar primvar keeps its
//!   name (`primvars:wetness` → `wetness`), a vector primvar gives one
//!   attribute per component (`primvars:rest` → `rest.x`, `rest.y`,
//!   `rest.z`, `.w` for a fourth). Primvars of other interpolations or
//!   element sizes are skipped (logged at debug/warn). Merged meshes without
//!   the attribute give 0.
//! - **Stage metadata**: `metersPerUnit`, with USD's fallback 0.01
//!   (centimeters) when the layer does not author it (UsdGeom "Linear
//!   Units": `UsdGeomLinearUnits::centimeters` is the schema fallback), and
//!   `upAxis` ("Y" or "Z", fallback "Y") into [`Provenance::up_axis`]. Points
//!   are not rotated to match the up axis.
//!
//! Several meshes are merged into one [`Mesh`] in traversal order, with their
//! indices offset.
//!
//! Errors: a file that fails to open or parse, or that openusd cannot
//! compose, is [`Location::File`]; so is a stage without any Mesh prim. A
//! mesh with missing or mistyped topology, face counts below 3, counts that
//! do not sum to the index count, indices or hole indices out of range,
//! non-finite points or transforms, or primvars with the wrong number of
//! values is reported at [`Location::Prim`] with the prim path. openusd may
//! panic on corrupt crate files: the whole read runs under
//! [`std::panic::catch_unwind`] and a panic becomes a [`ReadError`] (the
//! panic message is still printed by the process's panic hook).
//!
//! openusd 0.6 also sizes buffers by unchecked counts from crate files, and a
//! failed allocation aborts the process (no unwinding). A `.usdc` file (also
//! `.usd` with crate content) is therefore first checked by `usdc_precheck`,
//! which rejects structural counts, section sizes and value lengths (arrays,
//! vectors, dictionaries, list ops) that the file cannot hold. Not covered:
//! values nested in time samples, crate layers inside a
//! `.usdz` package, and crate layers reached through sublayers, references or
//! payloads; a corrupt count there can still abort the process.

mod camera;
mod confined;
mod primvars;
mod usdc_precheck;
mod values;
mod xform;

use crate::io::{Location, ReadError};
use crate::mesh::{triangulate_polygon, Assembly, Mesh, MeshFormat, MeshPart, Provenance, UpAxis};
use crate::num::{Num, Nums3};
pub use camera::{read_cameras, StageCamera};
use glam::{DMat3, DMat4, DVec3, Vec3};
use openusd::sdf;
use openusd::usd::{PrimPredicate, Stage};
use primvars::{check_primvar, other_primvars, to_vertices, Topo};
use serde::Serialize;
use std::collections::HashMap;
use std::io::Read;
use std::path::Path;
use values::{Ctx, Interpolation};

/// USD's `metersPerUnit` when the stage does not author one (centimeters).
pub const FALLBACK_METERS_PER_UNIT: f64 = 0.01;

/// What the reader found in one Mesh prim.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PrimSummary {
    /// The prim path, e.g. `/Rook/Geom/Render`.
    pub path: String,
    /// Points of the prim (all of them, used or not).
    pub points: usize,
    /// Faces in `faceVertexCounts`, holes included.
    pub faces: usize,
    /// Faces listed in `holeIndices` (not triangulated).
    pub holes: usize,
    /// Triangles this prim contributed.
    pub triangles: usize,
    /// The prim's `subdivisionScheme` (fallback `catmullClark`).
    pub subdivision_scheme: String,
    /// Whether the triangles were reversed (leftHanded xor mirrored).
    pub flipped: bool,
    /// Index of the prim's first point in the merged [`Mesh::positions`].
    pub first_vertex: usize,
}

/// Reads every Mesh prim of the stage at `path`, merged into one mesh.
pub fn read(path: &Path) -> Result<Mesh, ReadError> {
    read_with_prims(path).map(|(mesh, _)| mesh)
}

/// Like [`read`], also returning one [`PrimSummary`] per Mesh prim, in
/// traversal order. The mesh has passed [`Mesh::validate`].
pub fn read_with_prims(path: &Path) -> Result<(Mesh, Vec<PrimSummary>), ReadError> {
    let (mesh, prims) = guarded(path, |name, format| read_stage(path, name, format))?;
    Ok((crate::io::check(mesh, path)?, prims))
}

/// Runs `read` on the stage at `path` (its name as UTF-8 and its encoding)
/// after the crate-file prechecks, with a panic inside openusd turned into a
/// [`ReadError`].
fn guarded<T>(
    path: &Path,
    read: impl FnOnce(&str, MeshFormat) -> Result<T, ReadError>,
) -> Result<T, ReadError> {
    let format = sniff(path)?;
    if format == MeshFormat::Usdc {
        usdc_precheck::check(&crate::io::read_bytes(path)?, path)?;
    }
    let name = path.to_str().ok_or_else(|| {
        ReadError::unsupported(path, Location::File, "the path is not valid UTF-8")
    })?;
    let outcome = crate::io::guard::caught(|| {
        if format == MeshFormat::Usdc {
            usdc_precheck::check_values(&crate::io::read_bytes(path)?, path)?;
        }
        read(name, format)
    });
    match outcome {
        Ok(result) => result,
        Err(msg) => Err(ReadError::malformed(
            path,
            Location::File,
            format!("the USD library failed (panicked) reading this file: {msg}"),
        )),
    }
}

/// The encoding of the file, from its first bytes: `PXR-USDC` (crate),
/// `#usda` (text) or a zip local header (`.usdz` package).
pub fn sniff(path: &Path) -> Result<MeshFormat, ReadError> {
    let mut head = [0u8; 8];
    let mut n = 0;
    let mut f = std::fs::File::open(path).map_err(|e| ReadError::io(path, e))?;
    while n < head.len() {
        match f.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(ReadError::io(path, e)),
        }
    }
    let head = &head[..n];
    if head.starts_with(b"PXR-USDC") {
        Ok(MeshFormat::Usdc)
    } else if head.starts_with(b"#usda") {
        Ok(MeshFormat::Usda)
    } else if head.starts_with(b"PK\x03\x04") {
        Ok(MeshFormat::Usdz)
    } else {
        Err(ReadError::malformed(
            path,
            Location::Byte(0),
            format!(
                "not a USD file: it starts with {:?}, not \"#usda\", \"PXR-USDC\" or a zip (usdz) header",
                String::from_utf8_lossy(head)
            ),
        ))
    }
}

/// One Mesh prim, read and taken to world space (meters).
struct Part {
    mesh: MeshPart,
    polygons: usize,
    summary: PrimSummary,
}

fn read_stage(
    path: &Path,
    name: &str,
    format: MeshFormat,
) -> Result<(Mesh, Vec<PrimSummary>), ReadError> {
    let file_err = |msg: String| ReadError::malformed(path, Location::File, msg);
    let (stage, meters_per_unit, up_axis) = open_stage(path, name)?;

    let mut paths = Vec::new();
    stage
        .traverse(PrimPredicate::DEFAULT, |p| paths.push(p.clone()))
        .map_err(|e| file_err(format!("cannot traverse the stage: {e:#}")))?;

    let mut worlds: HashMap<String, DMat4> = HashMap::new();
    let mut parts = Vec::new();
    let mut first_vertex = 0usize;
    for prim_path in &paths {
        let ctx = Ctx {
            file: path,
            prim: prim_path.as_str().to_string(),
        };
        let prim = stage.prim(prim_path.clone());
        let type_name = type_name_of(&stage, prim_path, &ctx)?;
        if prim.is_instance().unwrap_or(false) {
            tracing::warn!(
                "{}: {}: instanced prim; its instanced content is not read",
                path.display(),
                ctx.prim
            );
        }
        if type_name != "Mesh" {
            continue;
        }
        let world = world_matrix(&stage, prim_path, &mut worlds, path)?;
        let part = read_mesh_prim(&prim, &ctx, world, meters_per_unit, first_vertex)?;
        first_vertex += part.mesh.positions.len();
        parts.push(part);
    }
    if parts.is_empty() {
        return Err(file_err("no UsdGeomMesh prim in the stage".into()));
    }
    if first_vertex > u32::MAX as usize {
        return Err(ReadError::unsupported(
            path,
            Location::File,
            format!("{first_vertex} points in all; at most 2^32 - 1 are supported"),
        ));
    }
    Ok(merge(parts, path, format, up_axis, meters_per_unit))
}

/// The composed stage at `path` (named `name`), its `metersPerUnit` and
/// its up axis.
fn open_stage(path: &Path, name: &str) -> Result<(Stage, f64, UpAxis), ReadError> {
    let file_err = |msg: String| ReadError::malformed(path, Location::File, msg);
    let (resolver, refused) = confined::Confined::new(path);
    let opened = Stage::builder().resolver(resolver).open(name);
    confined::check(&refused, path)?;
    let stage = opened.map_err(|e| file_err(format!("cannot open the USD stage: {e:#}")))?;
    // Composition resolves some arcs (references, payloads) only as prims
    // are visited: visit them all now, so that every path the stage reaches
    // has been judged before anything is read from it.
    stage
        .traverse(PrimPredicate::ALL, |p| {
            let _ = stage.prim(p.clone()).type_name();
        })
        .map_err(|e| file_err(format!("cannot traverse the stage: {e:#}")))?;
    confined::check(&refused, path)?;
    for err in stage.composition_errors() {
        tracing::warn!("{}: composition: {err}", path.display());
    }
    let meters_per_unit = match stage
        .stage_metadata("metersPerUnit")
        .map_err(|e| file_err(format!("cannot read metersPerUnit: {e:#}")))?
    {
        None => FALLBACK_METERS_PER_UNIT,
        Some(v) => match values::scalar(&v) {
            Some(m) if m.is_finite() && m > 0.0 => m,
            Some(m) => {
                return Err(file_err(format!(
                    "metersPerUnit is {}, expected a positive number",
                    Num(m)
                )))
            }
            None => {
                return Err(file_err(format!(
                    "metersPerUnit is a {} value, expected a positive number",
                    values::type_of(&v)
                )))
            }
        },
    };
    let up_axis = match stage
        .stage_metadata("upAxis")
        .map_err(|e| file_err(format!("cannot read upAxis: {e:#}")))?
        .as_ref()
        .map(|v| values::text(v).ok_or_else(|| values::type_of(v)))
    {
        None => UpAxis::Y,
        Some(Ok(t)) if t == "Y" => UpAxis::Y,
        Some(Ok(t)) if t == "Z" => UpAxis::Z,
        Some(Ok(t)) => {
            return Err(file_err(format!(
                "upAxis is {t:?}, expected \"Y\" or \"Z\""
            )))
        }
        Some(Err(type_name)) => {
            return Err(file_err(format!(
                "upAxis is a {type_name} value, expected the token \"Y\" or \"Z\""
            )))
        }
    };

    Ok((stage, meters_per_unit, up_axis))
}

fn type_name_of(stage: &Stage, prim: &sdf::Path, ctx: &Ctx) -> Result<String, ReadError> {
    Ok(stage
        .prim(prim.clone())
        .type_name()
        .map_err(|e| ctx.malformed(format!("cannot read the prim type: {e:#}")))?
        .map(|t| t.as_str().to_string())
        .unwrap_or_default())
}

/// The local-to-world matrix of `prim`, from the root down, memoized.
fn world_matrix(
    stage: &Stage,
    prim: &sdf::Path,
    cache: &mut HashMap<String, DMat4>,
    file: &Path,
) -> Result<DMat4, ReadError> {
    if *prim == sdf::Path::abs_root() {
        return Ok(DMat4::IDENTITY);
    }
    if let Some(m) = cache.get(prim.as_str()) {
        return Ok(*m);
    }
    let ctx = Ctx {
        file,
        prim: prim.as_str().to_string(),
    };
    let type_name = type_name_of(stage, prim, &ctx)?;
    let (local, reset) = xform::local(&stage.prim(prim.clone()), &type_name, &ctx)?;
    let world = if reset {
        local
    } else {
        let parent = prim.parent().unwrap_or_else(sdf::Path::abs_root);
        world_matrix(stage, &parent, cache, file)? * local
    };
    cache.insert(prim.as_str().to_string(), world);
    Ok(world)
}

fn read_mesh_prim(
    prim: &openusd::usd::Prim,
    ctx: &Ctx,
    world: DMat4,
    meters_per_unit: f64,
    first_vertex: usize,
) -> Result<Part, ReadError> {
    let (points, counts, indices) = read_topology(prim, ctx)?;
    let np = points.len();
    let nf = counts.len();
    let hole = read_holes(prim, ctx, nf)?;
    let (left_handed, subdivision_scheme) = read_orientation(prim, ctx)?;
    let flipped = left_handed ^ (world.determinant() < 0.0);

    let positions: Vec<DVec3> = points
        .iter()
        .map(|p| world.transform_point3(DVec3::from_array(*p)) * meters_per_unit)
        .collect();
    if let Some((i, p)) = positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
        return Err(ctx.malformed(format!(
            "point {i} is not finite in world space {}; the transform overflows",
            Nums3::from(*p)
        )));
    }

    // Faces as (start, count) runs of `indices`, all checked above.
    let faces: Vec<(usize, usize)> = counts
        .iter()
        .scan(0usize, |start, &c| {
            let run = (*start, c as usize);
            *start += c as usize;
            Some(run)
        })
        .collect();
    let mut triangles = Vec::with_capacity(indices.len().saturating_sub(2 * nf));
    let mut corners = Vec::new();
    let mut polygons = 0;
    for (f, &(start, count)) in faces.iter().enumerate() {
        if hole[f] {
            continue;
        }
        corners.clear();
        corners.extend(indices[start..start + count].iter().map(|&i| i as u32));
        let before = triangles.len();
        triangulate_polygon(&positions, &corners, &mut triangles);
        if flipped {
            for t in &mut triangles[before..] {
                t.swap(1, 2);
            }
        }
        polygons += 1;
    }
    // Local indices become merged ones in `merge`.
    let topo = Topo {
        np,
        faces: &faces,
        indices: &indices,
    };

    let (colors, normals) = vertex_primvars(prim, &topo, world, ctx)?;

    let attributes = other_primvars(prim, &topo, ctx)?;

    let summary = PrimSummary {
        path: ctx.prim.clone(),
        points: np,
        faces: nf,
        holes: hole.iter().filter(|&&h| h).count(),
        triangles: triangles.len(),
        subdivision_scheme,
        flipped,
        first_vertex,
    };
    Ok(Part {
        mesh: MeshPart {
            positions,
            triangles,
            normals,
            colors,
            attributes,
        },
        polygons,
        summary,
    })
}

/// A mesh prim's points, faceVertexCounts and faceVertexIndices.
type Topology = (Vec<[f64; 3]>, Vec<i64>, Vec<i64>);

/// Per-vertex colours and normals, where the mesh has them.
type ColorsNormals = (Option<Vec<Vec3>>, Option<Vec<Vec3>>);

/// The mesh's points, faceVertexCounts and faceVertexIndices, checked: the
/// points finite, every face of at least 3 vertices, the counts summing to
/// the indices, every index a point.
fn read_topology(prim: &openusd::usd::Prim, ctx: &Ctx) -> Result<Topology, ReadError> {
    let required = |name: &str| -> Result<sdf::Value, ReadError> {
        values::resolved(&prim.attribute(name), ctx)?
            .ok_or_else(|| ctx.malformed(format!("the mesh has no {name}")))
    };
    let points = required("points")?;
    let points = values::vec3_array(&points).ok_or_else(|| {
        ctx.malformed(format!(
            "points is {}, expected point3f[]",
            values::type_of(&points)
        ))
    })?;
    let counts = required("faceVertexCounts")?;
    let counts = values::int_array(&counts).ok_or_else(|| {
        ctx.malformed(format!(
            "faceVertexCounts is {}, expected int[]",
            values::type_of(&counts)
        ))
    })?;
    let indices = required("faceVertexIndices")?;
    let indices = values::int_array(&indices).ok_or_else(|| {
        ctx.malformed(format!(
            "faceVertexIndices is {}, expected int[]",
            values::type_of(&indices)
        ))
    })?;

    let np = points.len();
    if let Some((i, p)) = points
        .iter()
        .enumerate()
        .find(|(_, p)| !p.iter().all(|c| c.is_finite()))
    {
        return Err(ctx.malformed(format!("point {i} is not finite: {}", Nums3(*p))));
    }
    if let Some((f, &c)) = counts.iter().enumerate().find(|(_, &c)| c < 3) {
        return Err(ctx.malformed(format!(
            "face {f} has {c} vertices in faceVertexCounts; at least 3 needed"
        )));
    }
    let total: i64 = counts.iter().sum();
    if total != indices.len() as i64 {
        return Err(ctx.malformed(format!(
            "faceVertexCounts sum to {total} but faceVertexIndices has {} entries",
            indices.len()
        )));
    }
    if let Some((k, &i)) = indices
        .iter()
        .enumerate()
        .find(|(_, &i)| i < 0 || i as usize >= np)
    {
        return Err(ctx.malformed(format!(
            "faceVertexIndices[{k}] = {i} is out of range for {np} points"
        )));
    }
    Ok((points, counts, indices))
}

/// Which of the `nf` faces holeIndices marks as holes.
fn read_holes(prim: &openusd::usd::Prim, ctx: &Ctx, nf: usize) -> Result<Vec<bool>, ReadError> {
    let mut hole = vec![false; nf];
    if let Some(h) = values::resolved(&prim.attribute("holeIndices"), ctx)? {
        let h = values::int_array(&h).ok_or_else(|| {
            ctx.malformed(format!(
                "holeIndices is {}, expected int[]",
                values::type_of(&h)
            ))
        })?;
        for (k, &f) in h.iter().enumerate() {
            if f < 0 || f as usize >= nf {
                return Err(ctx.malformed(format!(
                    "holeIndices[{k}] = {f} is out of range for {nf} faces"
                )));
            }
            hole[f as usize] = true;
        }
    }
    Ok(hole)
}

/// Whether the mesh is left-handed (orientation), and its
/// subdivisionScheme.
fn read_orientation(prim: &openusd::usd::Prim, ctx: &Ctx) -> Result<(bool, String), ReadError> {
    let token = |name: &str, fallback: &str| -> Result<String, ReadError> {
        Ok(values::resolved(&prim.attribute(name), ctx)?
            .as_ref()
            .and_then(values::text)
            .unwrap_or_else(|| fallback.to_string()))
    };
    let left_handed = match token("orientation", "rightHanded")?.as_str() {
        "rightHanded" => false,
        "leftHanded" => true,
        other => {
            return Err(ctx.malformed(format!(
                "orientation is {other:?}, expected \"rightHanded\" or \"leftHanded\""
            )))
        }
    };
    let subdivision_scheme = token("subdivisionScheme", "catmullClark")?;
    Ok((left_handed, subdivision_scheme))
}

/// The displayColor and normals primvars on the vertices (normals by the
/// inverse transpose of `world`), where the mesh has them.
fn vertex_primvars(
    prim: &openusd::usd::Prim,
    topo: &Topo,
    world: DMat4,
    ctx: &Ctx,
) -> Result<ColorsNormals, ReadError> {
    let colors = match values::primvar(prim, "primvars:displayColor", Interpolation::Constant, ctx)?
    {
        None => None,
        Some(pv) => {
            check_primvar(&pv, "primvars:displayColor", 3, topo, ctx)?;
            to_vertices(&pv, topo).map(|v| {
                v.into_iter()
                    .map(|c| c.map_or(Vec3::ONE, |c| Vec3::new(c[0], c[1], c[2]) / c[3]))
                    .collect()
            })
        }
    };

    let normal_matrix = DMat3::from_mat4(world).inverse().transpose();
    let mut normals = None;
    for (name, fallback) in [
        ("primvars:normals", Interpolation::Constant),
        ("normals", Interpolation::Vertex),
    ] {
        if let Some(pv) = values::primvar(prim, name, fallback, ctx)? {
            check_primvar(&pv, name, 3, topo, ctx)?;
            normals = to_vertices(&pv, topo).map(|v| {
                v.into_iter()
                    .map(|n| {
                        let n = n.unwrap_or([0.0; 4]);
                        let w = normal_matrix * DVec3::new(n[0] as f64, n[1] as f64, n[2] as f64);
                        w.normalize_or_zero().as_vec3()
                    })
                    .collect()
            });
            break;
        }
    }

    Ok((colors, normals))
}

/// Concatenates the parts ([`Assembly`]), with the stage's provenance.
fn merge(
    parts: Vec<Part>,
    path: &Path,
    format: MeshFormat,
    up_axis: UpAxis,
    meters_per_unit: f64,
) -> (Mesh, Vec<PrimSummary>) {
    let mut all = Assembly::default();
    let mut polygons = 0;
    let mut summaries = Vec::with_capacity(parts.len());
    for part in parts {
        all.push(part.mesh);
        polygons += part.polygons;
        summaries.push(part.summary);
    }
    let provenance = Provenance {
        source: path.to_path_buf(),
        format,
        up_axis,
        meters_per_unit,
    };
    (all.into_mesh(polygons, provenance), summaries)
}
