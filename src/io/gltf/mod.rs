//! glTF 2.0 reader (`.gltf` with external or base64 buffers, and `.glb`).
//!
//! The JSON and the GLB container are parsed and validated by the `gltf`
//! crate; buffers and accessors are read by `data`, with every byte range
//! checked. What is read (section numbers from the glTF 2.0 specification):
//!
//! - the scene: the default scene, else scene 0, else every root node (a
//!   node that is no node's child), else, in a file with no nodes, every mesh
//!   untransformed. Node transforms (`matrix`, or `translation` × `rotation`
//!   × `scale`) are composed from the root down (3.5.2) and baked into the
//!   positions, in `f64`. A node used by two parents, or a mesh used by two
//!   nodes, gives one copy of the vertices per use.
//! - every primitive of every mesh of those nodes, in order, concatenated.
//!   Modes `TRIANGLES`, `TRIANGLE_STRIP` and `TRIANGLE_FAN` (3.7.2.1) are
//!   read, indexed or not; strip and fan triangles follow the vertex orders
//!   of the specification and those with a repeated index (strip joins) are
//!   dropped. Point and line primitives are skipped with a warning, their
//!   vertices too. Where a node's transform mirrors (negative determinant)
//!   the triangles are flipped so that they stay counter-clockwise.
//! - every vertex of each primitive's `POSITION` accessor, referenced or not.
//!   `NORMAL` is transformed by the inverse transpose of the node matrix and
//!   renormalized. `COLOR_0` (VEC3 or VEC4, float or normalized `u8`/`u16`)
//!   gives colors; alpha is dropped. A custom scalar attribute `_NAME`
//!   becomes the attribute `NAME` (the underscore only marks it
//!   application-specific); non-scalar custom attributes are skipped with a
//!   warning. Where some primitives have normals, colors or an attribute and
//!   others do not, the others get zero normals, white, and 0.
//! - not read: texture coordinates, tangents, skins and morph targets (the
//!   mesh is taken in its bind pose) and sparse accessors. A file that lists
//!   any extension in `extensionsRequired` (Draco, meshopt, mesh
//!   quantization, ...) is refused by the `gltf` crate's validation, with the
//!   extension named.
//!
//! glTF is meters and Y up by specification (3.4).

mod data;

use crate::io::{read_bytes, Location, ReadError};
use crate::mesh::{
    fan_triangles, strip_triangles, Assembly, Mesh, MeshFormat, MeshPart, Provenance, UpAxis,
};
use data::{load_buffers, read_accessor, Values};
use glam::{DMat3, DMat4, DQuat, DVec3, Vec3};
use gltf::mesh::{Mode, Semantic};
use std::path::Path;

/// The most nodes a scene walk visits, so that a node graph that repeats
/// children cannot blow up.
const MAX_NODE_VISITS: usize = 1 << 20;

/// Reads a `.gltf` or `.glb` file.
pub fn read(path: &Path) -> Result<Mesh, ReadError> {
    parse(&read_bytes(path)?, path)
}

/// Parses a `.gltf` (JSON) or `.glb` file held in memory. `path` names it in
/// errors and provenance, and external buffer files are read relative to its
/// folder; base64 data URIs and the GLB binary chunk need no files.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Mesh, ReadError> {
    let format = if bytes.starts_with(b"glTF") {
        MeshFormat::Glb
    } else {
        MeshFormat::Gltf
    };
    let parsed = crate::io::guard::caught(|| gltf::Gltf::from_slice(bytes)).map_err(|msg| {
        ReadError::malformed(
            path,
            Location::File,
            format!("the glTF library failed (panicked) reading this file: {msg}"),
        )
    })?;
    let gltf::Gltf { document, blob } = parsed.map_err(|e| {
        ReadError::malformed(
            path,
            Location::File,
            format!("not a valid glTF 2.0 file: {e}"),
        )
    })?;
    let buffers = load_buffers(&document, blob, path)?;
    let mut builder = Builder::default();
    for (mesh, world) in instances(&document, path)? {
        for prim in mesh.primitives() {
            builder.add(&prim, mesh.index(), &world, &buffers, path)?;
        }
    }
    builder.finish(path, format)
}

/// Every mesh of the scene with its world matrix, in depth-first node order.
fn instances<'a>(
    document: &'a gltf::Document,
    path: &Path,
) -> Result<Vec<(gltf::Mesh<'a>, DMat4)>, ReadError> {
    let roots: Vec<gltf::Node> = match document
        .default_scene()
        .or_else(|| document.scenes().next())
    {
        Some(scene) => scene.nodes().collect(),
        None => {
            let mut is_child = vec![false; document.nodes().len()];
            for n in document.nodes() {
                for c in n.children() {
                    is_child[c.index()] = true;
                }
            }
            let roots: Vec<_> = document.nodes().filter(|n| !is_child[n.index()]).collect();
            if document.nodes().len() == 0 {
                return Ok(document.meshes().map(|m| (m, DMat4::IDENTITY)).collect());
            }
            roots
        }
    };
    let node_count = document.nodes().len();
    let mut out = Vec::new();
    let mut stack: Vec<(gltf::Node, DMat4, usize)> = roots
        .into_iter()
        .rev()
        .map(|n| (n, DMat4::IDENTITY, 0))
        .collect();
    let mut visits = 0usize;
    while let Some((node, parent, depth)) = stack.pop() {
        let at = || Location::Element(format!("node {}", node.index()));
        visits += 1;
        if depth > node_count {
            return Err(ReadError::malformed(
                path,
                at(),
                "the node hierarchy has a cycle",
            ));
        }
        if visits > MAX_NODE_VISITS {
            return Err(ReadError::unsupported(
                path,
                at(),
                format!("the scene repeats nodes more than {MAX_NODE_VISITS} times"),
            ));
        }
        let world = parent * local_matrix(&node);
        if !world.is_finite() {
            return Err(ReadError::malformed(
                path,
                at(),
                "the node transform is not finite",
            ));
        }
        if let Some(mesh) = node.mesh() {
            out.push((mesh, world));
        }
        for child in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((child, world, depth + 1));
        }
    }
    Ok(out)
}

/// A node's own transform, in `f64`.
fn local_matrix(node: &gltf::Node) -> DMat4 {
    match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => {
            DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from)))
        }
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => DMat4::from_scale_rotation_translation(
            DVec3::from(scale.map(f64::from)),
            DQuat::from_array(rotation.map(f64::from)).normalize(),
            DVec3::from(translation.map(f64::from)),
        ),
    }
}

/// The mesh being assembled from primitives.
#[derive(Default)]
struct Builder {
    all: Assembly,
    primitives: usize,
    skipped: usize,
}

/// A primitive's optional vertex arrays: NORMAL, COLOR_0 and the custom
/// scalar attributes (`_NAME`, by name without the underscore).
struct Given {
    normals: Option<Values>,
    colors: Option<Values>,
    attrs: Vec<(String, Values)>,
}

impl Builder {
    /// Adds primitive `prim` of mesh `mesh`, placed by `world`; skips (with a
    /// warning) one that is not made of triangles.
    fn add(
        &mut self,
        prim: &gltf::Primitive,
        mesh: usize,
        world: &DMat4,
        buffers: &[Vec<u8>],
        path: &Path,
    ) -> Result<(), ReadError> {
        let label = || format!("mesh {mesh} primitive {}", prim.index());
        let mode = prim.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            tracing::warn!(
                "{}: {}: {mode:?} primitive skipped",
                path.display(),
                label()
            );
            self.skipped += 1;
            return Ok(());
        }
        let Some(pos_acc) = prim.get(&Semantic::Positions) else {
            return Err(ReadError::malformed(
                path,
                Location::Element(label()),
                "the primitive has no POSITION attribute",
            ));
        };
        let positions = read_vec(&pos_acc, &[3], "POSITION", buffers, path)?;
        let n = positions.count();
        if self.all.vertices() + n > u32::MAX as usize {
            return Err(ReadError::unsupported(
                path,
                Location::Accessor(pos_acc.index()),
                "the scene has more than 2^32 - 1 vertices",
            ));
        }
        let given = read_given(prim, n, buffers, path, &label())?;
        let indices = read_indices(prim, &pos_acc, n, buffers, path)?;
        let triangles = triangles(mode, &indices, world);
        if triangles.is_empty() {
            tracing::warn!("{}: {}: no triangles", path.display(), label());
        }
        self.primitives += 1;
        self.all.push(part(world, &positions, triangles, given));
        Ok(())
    }

    fn finish(self, path: &Path, format: MeshFormat) -> Result<Mesh, ReadError> {
        if self.all.triangles() == 0 {
            return Err(ReadError::malformed(
                path,
                Location::File,
                format!(
                    "the scene has no triangles ({} triangle primitives, {} point or line primitives skipped)",
                    self.primitives, self.skipped
                ),
            ));
        }
        let provenance = Provenance {
            source: path.to_path_buf(),
            format,
            up_axis: UpAxis::Y,
            meters_per_unit: 1.0,
        };
        let triangles = self.all.triangles();
        Ok(self.all.into_mesh(triangles, provenance))
    }
}

/// The triangles `indices` make in `mode` (strips and fans without their
/// degenerate joins), turned to keep their winding where `world` mirrors.
fn triangles(mode: Mode, indices: &[u32], world: &DMat4) -> Vec<[u32; 3]> {
    let flip = DMat3::from_mat4(*world).determinant() < 0.0;
    let turn = |t: [u32; 3]| if flip { [t[0], t[2], t[1]] } else { t };
    match mode {
        Mode::Triangles => indices
            .chunks_exact(3)
            .map(|c| turn([c[0], c[1], c[2]]))
            .collect(),
        Mode::TriangleStrip => strip_triangles(indices).map(turn).collect(),
        _ => fan_triangles(indices).map(turn).collect(),
    }
}

/// One primitive as a part: the `positions` placed by `world`, and the
/// `given` arrays (normals by the inverse transpose).
fn part(world: &DMat4, positions: &Values, triangles: Vec<[u32; 3]>, given: Given) -> MeshPart {
    let Given {
        normals,
        colors,
        attrs,
    } = given;
    let normal_matrix = DMat3::from_mat4(*world).inverse().transpose();
    MeshPart {
        positions: positions
            .data
            .chunks_exact(3)
            .map(|p| world.transform_point3(DVec3::new(p[0], p[1], p[2])))
            .collect(),
        triangles,
        normals: normals.map(|v| {
            v.data
                .chunks_exact(3)
                .map(|c| {
                    (normal_matrix * DVec3::new(c[0], c[1], c[2]))
                        .normalize_or_zero()
                        .as_vec3()
                })
                .collect()
        }),
        colors: colors.map(|v| {
            v.data
                .chunks_exact(v.dims)
                .map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32))
                .collect()
        }),
        attributes: attrs
            .into_iter()
            .map(|(name, v)| (name, v.data.iter().map(|&x| x as f32).collect()))
            .collect(),
    }
}

/// The NORMAL, COLOR_0 and scalar `_NAME` arrays of `prim`, each checked to
/// have the `n` elements of POSITION (`label` names the primitive in
/// warnings).
fn read_given(
    prim: &gltf::Primitive,
    n: usize,
    buffers: &[Vec<u8>],
    path: &Path,
    label: &str,
) -> Result<Given, ReadError> {
    let same_count = |acc: &gltf::Accessor, values: &Values, what: &str| {
        if values.count() == n {
            Ok(())
        } else {
            Err(ReadError::malformed(
                path,
                Location::Accessor(acc.index()),
                format!(
                    "{what} has {} elements but POSITION has {n}",
                    values.count()
                ),
            ))
        }
    };

    let mut normals = None;
    let mut colors = None;
    let mut attrs = Vec::new();
    for (semantic, acc) in prim.attributes() {
        match semantic {
            Semantic::Normals => {
                let v = read_vec(&acc, &[3], "NORMAL", buffers, path)?;
                same_count(&acc, &v, "NORMAL")?;
                normals = Some(v);
            }
            Semantic::Colors(0) => {
                let v = read_vec(&acc, &[3, 4], "COLOR_0", buffers, path)?;
                same_count(&acc, &v, "COLOR_0")?;
                colors = Some(v);
            }
            Semantic::Extras(name) => {
                if acc.dimensions() != gltf::accessor::Dimensions::Scalar {
                    tracing::warn!(
                        "{}: {}: attribute _{name} is not SCALAR; skipped",
                        path.display(),
                        label
                    );
                    continue;
                }
                let v = read_accessor(&acc, buffers, path)?;
                same_count(&acc, &v, &format!("_{name}"))?;
                attrs.push((name, v));
            }
            _ => {}
        }
    }

    Ok(Given {
        normals,
        colors,
        attrs,
    })
}

/// The indices of `prim` (0 to n - 1 where it has none), each checked to
/// be a vertex of POSITION (`pos_acc`, `n` elements), and for TRIANGLES a
/// multiple of 3.
fn read_indices(
    prim: &gltf::Primitive,
    pos_acc: &gltf::Accessor,
    n: usize,
    buffers: &[Vec<u8>],
    path: &Path,
) -> Result<Vec<u32>, ReadError> {
    let indices: Vec<u32> = match prim.indices() {
        Some(acc) => {
            let v = read_vec(&acc, &[1], "indices", buffers, path)?;
            let mut out = Vec::with_capacity(v.data.len());
            for (k, &i) in v.data.iter().enumerate() {
                if i.fract() != 0.0 || i < 0.0 || i >= n as f64 {
                    return Err(ReadError::malformed(
                        path,
                        Location::Accessor(acc.index()),
                        format!("index {k} is {i}, out of range for the {n} vertices of POSITION"),
                    ));
                }
                out.push(i as u32);
            }
            out
        }
        None => (0..n as u32).collect(),
    };
    if prim.mode() == Mode::Triangles && !indices.len().is_multiple_of(3) {
        let at = prim
            .indices()
            .map_or(Location::Accessor(pos_acc.index()), |a| {
                Location::Accessor(a.index())
            });
        return Err(ReadError::malformed(
            path,
            at,
            format!(
                "a TRIANGLES primitive has {} vertices, not a multiple of 3",
                indices.len()
            ),
        ));
    }

    Ok(indices)
}

/// Reads an accessor that must have one of `dims` components per element.
fn read_vec(
    acc: &gltf::Accessor,
    dims: &[usize],
    what: &str,
    buffers: &[Vec<u8>],
    path: &Path,
) -> Result<Values, ReadError> {
    let v = read_accessor(acc, buffers, path)?;
    if !dims.contains(&v.dims) {
        return Err(ReadError::malformed(
            path,
            Location::Accessor(acc.index()),
            format!(
                "{what} has {} components per element; expected {dims:?}",
                v.dims
            ),
        ));
    }
    Ok(v)
}

#[cfg(test)]
mod tests;
