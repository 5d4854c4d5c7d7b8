//! A mesh with per-vertex maps as a USD stage (what `stoneweather exposure`
//! writes): one `Mesh` prim at `/Stone/Mesh` under the default prim `/Stone`
//! (an Xform), `points` in the source's units, `faceVertexCounts` /
//! `faceVertexIndices`, each map as a `float[] primvars:NAME` with
//! `interpolation = "vertex"`, and `color3f[] primvars:displayColor`. The
//! stage keeps the source's `upAxis` and `metersPerUnit`.

use super::{Attribute, Prim, Stage, UsdWriteError, Value};
use crate::mesh::Mesh;
use std::path::Path;

/// The positions of `mesh` in the units of its source file (meters divided
/// by `metersPerUnit`), as `f32`, so the stage lines up with the input.
pub fn points(mesh: &Mesh) -> Vec<[f32; 3]> {
    let scale = 1.0 / mesh.provenance.meters_per_unit;
    mesh.positions
        .iter()
        .map(|p| (*p * scale).as_vec3().to_array())
        .collect()
}

/// The axis-aligned bounds of `points` as a USD `extent` (min, max); zeros
/// for no points.
pub fn extent(points: &[[f32; 3]]) -> Vec<[f32; 3]> {
    if points.is_empty() {
        return vec![[0.0; 3]; 2];
    }
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in points {
        for d in 0..3 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    vec![lo, hi]
}

/// `faceVertexCounts` and `faceVertexIndices` of a triangle list.
pub fn topology(mesh: &Mesh) -> (Vec<i32>, Vec<i32>) {
    (
        vec![3; mesh.triangles.len()],
        mesh.triangles.iter().flatten().map(|&i| i as i32).collect(),
    )
}

/// The stage: `/Stone` with `/Stone/Mesh`, `primvars` one value per vertex
/// each, `colors` one per vertex.
pub fn stage(
    mesh: &Mesh,
    primvars: &[(&str, &[f32])],
    colors: &[[f32; 3]],
) -> Result<Stage, UsdWriteError> {
    let (counts, indices) = topology(mesh);
    let mut prim = Prim::def("Mesh", "Mesh")
        .attr(Attribute::new("points", Value::Point3fArray(points(mesh))))
        .attr(Attribute::new("faceVertexCounts", Value::IntArray(counts)))
        .attr(Attribute::new(
            "faceVertexIndices",
            Value::IntArray(indices),
        ))
        .attr(Attribute::new("subdivisionScheme", Value::Token("none".into())).uniform());
    for (name, values) in primvars {
        prim = prim.attr(
            Attribute::new(
                &format!("primvars:{name}"),
                Value::FloatArray(values.to_vec()),
            )
            .interpolation("vertex"),
        );
    }
    prim = prim.attr(
        Attribute::new(
            "primvars:displayColor",
            Value::Color3fArray(colors.to_vec()),
        )
        .interpolation("vertex"),
    );
    let mut stage = Stage::new(mesh.provenance.up_axis, mesh.provenance.meters_per_unit);
    stage.default_prim = Some("Stone".into());
    stage
        .root_prims
        .push(Prim::def("Xform", "Stone").child(prim));
    Ok(stage)
}

/// The .usda text of [`stage`].
#[cfg(test)]
pub fn encode_mesh(
    mesh: &Mesh,
    primvars: &[(&str, &[f32])],
    colors: &[[f32; 3]],
) -> Result<String, UsdWriteError> {
    stage(mesh, primvars, colors)?.to_usda()
}

/// Writes [`stage`] to `path` atomically.
pub fn write_mesh(
    path: &Path,
    mesh: &Mesh,
    primvars: &[(&str, &[f32])],
    colors: &[[f32; 3]],
) -> Result<(), UsdWriteError> {
    stage(mesh, primvars, colors)?.write(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_become_vertex_primvars_in_source_units() {
        let obj = b"v 0 0 0\nv 100 0 0\nv 0 100 0\nf 1 2 3\n";
        let mut m = crate::io::obj::parse(obj, Path::new("t.obj")).unwrap();
        m.provenance.meters_per_unit = 0.01;
        for p in &mut m.positions {
            *p *= 0.01;
        }
        let w = [0.0f32, 0.5, 1.0];
        let text = encode_mesh(&m, &[("wetness", &w)], &[[1.0, 0.0, 0.0]; 3]).unwrap();
        assert!(text.contains("defaultPrim = \"Stone\""), "{text}");
        assert!(text.contains("metersPerUnit = 0.01"), "{text}");
        assert!(
            text.contains(
                "point3f[] points = [(0.0, 0.0, 0.0), (100.0, 0.0, 0.0), (0.0, 100.0, 0.0)]"
            ),
            "{text}"
        );
        assert!(
            text.contains("float[] primvars:wetness = [0.0, 0.5, 1.0] (\n            interpolation = \"vertex\""),
            "{text}"
        );
        assert!(encode_mesh(&m, &[("bad name", &w)], &[[0.0; 3]; 3]).is_err());
    }
}
