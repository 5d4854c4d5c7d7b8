//! USD writer for meshes with per-vertex float primvars, through `openusd` 0.6:
//! one `Mesh` prim at `/Stone/Mesh` (default prim `/Stone`), `points` in the
//! source's units, `faceVertexCounts` / `faceVertexIndices`, each map as a
//! `float[] primvars:NAME` with `interpolation = "vertex"`, and
//! `color3f[] primvars:displayColor`. The stage keeps the source's `upAxis` and
//! `metersPerUnit`. Written as .usda text, atomically.

use crate::mesh::Mesh;
use openusd::gf;
use openusd::sdf::Value;
use openusd::usd::Stage;
use std::path::Path;

/// The .usda text of the stage.
pub fn encode_mesh(
    mesh: &Mesh,
    primvars: &[(&str, &[f32])],
    colors: &[[f32; 3]],
) -> Result<String, String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let stage = Stage::builder()
        .in_memory("stoneweather.usda")
        .map_err(|x| e(&x))?;
    stage
        .define_prim("/Stone")
        .map_err(|x| e(&x))?
        .set_type_name("Xform")
        .map_err(|x| e(&x))?;
    stage.set_default_prim("Stone").map_err(|x| e(&x))?;
    let prim = stage
        .define_prim("/Stone/Mesh")
        .map_err(|x| e(&x))?
        .set_type_name("Mesh")
        .map_err(|x| e(&x))?;
    let scale = 1.0 / mesh.provenance.meters_per_unit;
    let points: Vec<gf::Vec3f> = mesh
        .positions
        .iter()
        .map(|p| {
            let q = *p * scale;
            gf::vec3f(q.x as f32, q.y as f32, q.z as f32)
        })
        .collect();
    let attr = |name: &str, ty: &str, value: Value| -> Result<(), String> {
        prim.create_attribute(name, ty)
            .map_err(|x| e(&x))?
            .set_custom(false)
            .map_err(|x| e(&x))?
            .set(value)
            .map_err(|x| e(&x))?;
        Ok(())
    };
    attr("points", "point3f[]", Value::Vec3fVec(points))?;
    attr(
        "faceVertexCounts",
        "int[]",
        Value::IntVec(vec![3; mesh.triangles.len()]),
    )?;
    attr(
        "faceVertexIndices",
        "int[]",
        Value::IntVec(mesh.triangles.iter().flatten().map(|&i| i as i32).collect()),
    )?;
    attr("subdivisionScheme", "token", Value::Token("none".into()))?;
    let primvar = |name: &str, ty: &str, value: Value| -> Result<(), String> {
        prim.create_attribute(format!("primvars:{name}").as_str(), ty)
            .map_err(|x| e(&x))?
            .set_custom(false)
            .map_err(|x| e(&x))?
            .set(value)
            .map_err(|x| e(&x))?
            .set_metadata("interpolation", Value::Token("vertex".into()))
            .map_err(|x| e(&x))?;
        Ok(())
    };
    for (name, values) in primvars {
        primvar(name, "float[]", Value::FloatVec(values.to_vec()))?;
    }
    primvar(
        "displayColor",
        "color3f[]",
        Value::Vec3fVec(colors.iter().map(|c| gf::vec3f(c[0], c[1], c[2])).collect()),
    )?;
    let text = stage.root_layer().export_to_string().map_err(|x| e(&x))?;
    Ok(with_stage_metadata(&text, mesh))
}

/// Adds `upAxis` and `metersPerUnit` to the layer's metadata block.
fn with_stage_metadata(text: &str, mesh: &Mesh) -> String {
    let meta = format!(
        "    metersPerUnit = {}\n    upAxis = \"{}\"\n",
        mesh.provenance.meters_per_unit,
        mesh.provenance.up_axis.as_str()
    );
    match text.find("(\n") {
        Some(i) if text[..i].trim() == "#usda 1.0" => {
            format!("{}(\n{}{}", &text[..i], meta, &text[i + 2..])
        }
        _ => {
            let body = text.strip_prefix("#usda 1.0").unwrap_or(text);
            format!("#usda 1.0\n(\n{meta})\n{body}")
        }
    }
}

/// Writes [`encode_mesh`]'s text to `path` atomically.
pub fn write_mesh(
    path: &Path,
    mesh: &Mesh,
    primvars: &[(&str, &[f32])],
    colors: &[[f32; 3]],
) -> Result<(), String> {
    let text = encode_mesh(mesh, primvars, colors)?;
    super::write_atomic(path, text.as_bytes()).map_err(|e| e.to_string())
}
