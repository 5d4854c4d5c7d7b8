//! The USD stage of a weathered asset, the file a pipeline drops into a shot:
//! the weathered surface as a `Mesh`, a `UsdPreviewSurface` material showing
//! its vertex colours, and a `Volume` whose fields are the grids of the
//! simulation's .vdb file(s).
//!
//! Layout, under the default prim `/Weathered` (an Xform of kind
//! `component`):
//! - `/Weathered/Stone`: the mesh, with `points` (in the stage's units),
//!   `normals` (vertex; area-weighted from the triangles where the mesh has
//!   none), `faceVertexCounts` / `faceVertexIndices`, `extent`,
//!   `subdivisionScheme = "none"`, `doubleSided = 0`,
//!   `primvars:displayColor` (vertex; mid grey where the mesh has no
//!   colours) and one `float[] primvars:NAME` (vertex) per named attribute,
//!   bound to the material through `MaterialBindingAPI`.
//! - `/Weathered/Looks/Stone`: the material, a `UsdPreviewSurface`
//!   (roughness 0.8, metallic 0) whose `diffuseColor` is connected from a
//!   `UsdPrimvarReader_float3` reading `displayColor`.
//! - `/Weathered/Volume`: a `Volume` with one `OpenVDBAsset` child per field
//!   and a relationship `field:NAME` to each. The field holding the `Cd`
//!   grid is also the target of `field:color`, the name Cycles' Hydra
//!   delegate binds colour by.
//!
//! Time: **time codes are years of weathering**, the epochs' own times, so
//! uneven spacing is kept and a shot can retime with a clip or offset.
//! `startTimeCode` / `endTimeCode` span the epochs and .vdb files; a stage
//! with one epoch and one .vdb file has no time samples. When every epoch
//! has the same vertex count, triangles and attribute names, one mesh
//! carries time-sampled points, normals, extent and primvars; otherwise
//! each epoch is its own mesh (`/Weathered/Stone_0`, `Stone_1`, ...) whose
//! time-sampled `visibility` makes exactly one visible at any time (token
//! samples are held, so each shows from its own time until the next
//! epoch's). With several .vdb files, each field's `filePath` is
//! time-sampled at their times.

use super::mesh::{extent, topology};
use super::{Attribute, Prim, Relationship, Stage, UsdWriteError, Value, ValueType};
use crate::mesh::{Mesh, UpAxis};
use std::path::Path;

/// The name of the default prim.
pub const ROOT: &str = "Weathered";

/// The `fieldDataType` tokens UsdVol's `OpenVDBAsset` allows (its schema's
/// `allowedTokens`). The validators do not check this token, so we do.
pub const FIELD_DATA_TYPES: &[&str] = &[
    "half", "float", "double", "int", "uint", "int64", "half2", "float2", "double2", "int2",
    "half3", "float3", "double3", "int3", "matrix3d", "matrix4d", "quatd", "bool", "mask",
    "string",
];

/// The `fieldClass` tokens UsdVol's `OpenVDBAsset` allows.
pub const FIELD_CLASSES: &[&str] = &["levelSet", "fogVolume", "staggered", "unknown"];

/// The colour of vertices of a mesh without colours (linear mid grey).
pub const DEFAULT_COLOR: [f32; 3] = [0.5, 0.5, 0.5];

/// One state of the weathered surface.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceEpoch<'a> {
    /// Years of weathering; the time code of this state.
    pub time: f64,
    /// Positions in meters, triangles, optional normals and colours (linear
    /// albedo), named per-vertex attributes.
    pub mesh: &'a Mesh,
}

/// A grid of the .vdb file(s) as a field of the Volume.
#[derive(Clone, Debug, PartialEq)]
pub struct VolumeField {
    /// The field prim's name and its relationship's (`field:NAME`), e.g.
    /// `density`.
    pub name: String,
    /// The grid's name in the .vdb file, e.g. `Cd`.
    pub grid: String,
    /// A `fieldDataType` token: one of [`FIELD_DATA_TYPES`] (`float`,
    /// `half`, `float3`, ...).
    pub data_type: String,
    /// A `fieldClass` token: `fogVolume`, `levelSet`, ... ([`FIELD_CLASSES`]).
    pub class: Option<String>,
}

/// What the stage holds.
#[derive(Clone, Debug)]
pub struct WeatheredStage<'a> {
    /// One or more states, in increasing time.
    pub epochs: Vec<SurfaceEpoch<'a>>,
    /// (time in years, path relative to the stage such as `weathered.vdb`),
    /// in increasing time; one entry gives an unsampled `filePath`. A path
    /// without `./`, `../` or `/` in front is written with `./`, so USD
    /// resolves it beside the stage rather than on its search path.
    pub vdb_files: Vec<(f64, String)>,
    /// The Volume's fields; none for no Volume. With fields, one must be
    /// named `density`.
    pub fields: Vec<VolumeField>,
    pub up_axis: UpAxis,
    /// The stage's unit; points are written as meters / `meters_per_unit`.
    pub meters_per_unit: f64,
}

fn invalid(msg: impl Into<String>) -> UsdWriteError {
    UsdWriteError::Invalid(msg.into())
}

/// Refuses times that are not finite and strictly increasing.
fn check_times(times: impl Iterator<Item = f64>, what: &str) -> Result<(), UsdWriteError> {
    let mut last = f64::NEG_INFINITY;
    for t in times {
        if !t.is_finite() || t <= last {
            return Err(invalid(format!(
                "{what}: times must be finite and strictly increasing ({} after {})",
                crate::num::Num(t),
                crate::num::Num(last)
            )));
        }
        last = t;
    }
    Ok(())
}

/// The stage for `w`.
pub fn build_stage(w: &WeatheredStage) -> Result<Stage, UsdWriteError> {
    if w.epochs.is_empty() {
        return Err(invalid(
            "a weathered stage needs at least one surface epoch",
        ));
    }
    if !(w.meters_per_unit.is_finite() && w.meters_per_unit > 0.0) {
        return Err(invalid(format!(
            "metersPerUnit must be a positive number, not {}",
            crate::num::Num(w.meters_per_unit)
        )));
    }
    check_times(w.epochs.iter().map(|e| e.time), "surface epochs")?;
    check_times(w.vdb_files.iter().map(|f| f.0), "vdb files")?;
    for (i, e) in w.epochs.iter().enumerate() {
        e.mesh
            .validate()
            .map_err(|source| UsdWriteError::Mesh { epoch: i, source })?;
    }
    let material = format!("/{ROOT}/Looks/Stone");
    let first = w.epochs[0].mesh;
    let shared = w.epochs.iter().all(|e| {
        e.mesh.positions.len() == first.positions.len()
            && e.mesh.triangles == first.triangles
            && e.mesh.attributes.keys().eq(first.attributes.keys())
    });
    let mut root = Prim::def("Xform", ROOT).kind("component");
    let all: Vec<(f64, &Mesh)> = w.epochs.iter().map(|e| (e.time, e.mesh)).collect();
    if shared {
        root = root.child(surface("Stone", &all, w.meters_per_unit, &material)?);
    } else {
        for (i, e) in all.iter().enumerate() {
            let mut visibility = Attribute::declared("visibility", ValueType::Token);
            for (j, (t, _)) in all.iter().enumerate() {
                let v = if i == j { "inherited" } else { "invisible" };
                visibility = visibility.sample(*t, Value::Token(v.into()));
            }
            let prim = surface(
                &format!("Stone_{i}"),
                std::slice::from_ref(e),
                w.meters_per_unit,
                &material,
            )?
            .attr(visibility);
            root = root.child(prim);
        }
    }
    root = root.child(looks());
    if !w.fields.is_empty() {
        root = root.child(volume(w)?);
    }
    let mut stage = Stage::new(w.up_axis, w.meters_per_unit);
    stage.doc =
        Some("Weathered stone written by stoneweather. Time codes are years of weathering.".into());
    stage.default_prim = Some(ROOT.into());
    let times: Vec<f64> = w
        .epochs
        .iter()
        .map(|e| e.time)
        .chain(w.vdb_files.iter().map(|f| f.0))
        .collect();
    if w.epochs.len() > 1 || w.vdb_files.len() > 1 {
        stage.start_time_code = times.iter().copied().reduce(f64::min);
        stage.end_time_code = times.iter().copied().reduce(f64::max);
    }
    stage.root_prims.push(root);
    Ok(stage)
}

/// Builds and writes the stage to `path` atomically.
pub fn write_stage(path: &Path, w: &WeatheredStage) -> Result<(), UsdWriteError> {
    build_stage(w)?.write(path)
}

/// A mesh prim for one epoch (unsampled values) or several of one topology
/// (time-sampled values).
fn surface(
    name: &str,
    epochs: &[(f64, &Mesh)],
    meters_per_unit: f64,
    material: &str,
) -> Result<Prim, UsdWriteError> {
    let first = epochs[0].1;
    let (counts, indices) = topology(first);
    let sampled = epochs.len() > 1;
    // One attribute whose value comes from each epoch's mesh.
    let varying = |name: &str, value: &dyn Fn(&Mesh) -> Value| -> Attribute {
        if sampled {
            let mut a = Attribute::declared(name, value(first).value_type());
            for (t, m) in epochs {
                a = a.sample(*t, value(m));
            }
            a
        } else {
            Attribute::new(name, value(first))
        }
    };
    let points = |m: &Mesh| -> Vec<[f32; 3]> {
        m.positions
            .iter()
            .map(|p| (*p / meters_per_unit).as_vec3().to_array())
            .collect()
    };
    let mut prim = Prim::def("Mesh", name)
        .api("MaterialBindingAPI")
        .attr(varying("points", &|m| Value::Point3fArray(points(m))))
        .attr(
            varying("normals", &|m| {
                Value::Normal3fArray(match &m.normals {
                    Some(n) => n.iter().map(|v| v.to_array()).collect(),
                    None => crate::surface::vertex_normals(&m.positions, &m.triangles)
                        .iter()
                        .map(|v| v.to_array())
                        .collect(),
                })
            })
            .interpolation("vertex"),
        )
        .attr(Attribute::new("faceVertexCounts", Value::IntArray(counts)))
        .attr(Attribute::new(
            "faceVertexIndices",
            Value::IntArray(indices),
        ))
        .attr(varying("extent", &|m| {
            Value::Float3Array(extent(&points(m)))
        }))
        .attr(Attribute::new("subdivisionScheme", Value::Token("none".into())).uniform())
        .attr(Attribute::new("doubleSided", Value::Bool(false)).uniform())
        .attr(
            varying("primvars:displayColor", &|m| {
                Value::Color3fArray(match &m.colors {
                    Some(c) => c.iter().map(|v| v.to_array()).collect(),
                    None => vec![DEFAULT_COLOR; m.positions.len()],
                })
            })
            .interpolation("vertex"),
        );
    for key in first.attributes.keys() {
        prim = prim.attr(
            varying(&format!("primvars:{key}"), &|m| {
                Value::FloatArray(m.attributes.get(key).cloned().unwrap_or_default())
            })
            .interpolation("vertex"),
        );
    }
    Ok(prim.rel(Relationship::new("material:binding", material)))
}

/// `/Weathered/Looks` with the material `Stone`.
fn looks() -> Prim {
    let base = format!("/{ROOT}/Looks/Stone");
    let surface = Prim::def("Shader", "PreviewSurface")
        .attr(Attribute::new("info:id", Value::Token("UsdPreviewSurface".into())).uniform())
        .attr(
            Attribute::declared("inputs:diffuseColor", ValueType::Color3f)
                .connect(&format!("{base}/DisplayColor.outputs:result")),
        )
        .attr(Attribute::new("inputs:roughness", Value::Float(0.8)))
        .attr(Attribute::new("inputs:metallic", Value::Float(0.0)))
        .attr(Attribute::declared("outputs:surface", ValueType::Token));
    let reader = Prim::def("Shader", "DisplayColor")
        .attr(Attribute::new("info:id", Value::Token("UsdPrimvarReader_float3".into())).uniform())
        .attr(Attribute::new(
            "inputs:varname",
            Value::String("displayColor".into()),
        ))
        .attr(Attribute::new(
            "inputs:fallback",
            Value::Float3(DEFAULT_COLOR),
        ))
        .attr(Attribute::declared("outputs:result", ValueType::Float3));
    let material = Prim::def("Material", "Stone")
        .attr(
            Attribute::declared("outputs:surface", ValueType::Token)
                .connect(&format!("{base}/PreviewSurface.outputs:surface")),
        )
        .child(surface)
        .child(reader);
    Prim::def("Scope", "Looks").child(material)
}

/// `path` anchored beside the stage (`./path`) unless it already is
/// anchored or absolute.
fn anchored(path: &str) -> String {
    if path.starts_with("./") || path.starts_with("../") || path.starts_with('/') {
        path.to_string()
    } else {
        format!("./{path}")
    }
}

/// `/Weathered/Volume` with its fields.
fn volume(w: &WeatheredStage) -> Result<Prim, UsdWriteError> {
    if w.vdb_files.is_empty() {
        return Err(invalid("a Volume with fields needs at least one .vdb file"));
    }
    if !w.fields.iter().any(|f| f.name == "density") {
        return Err(invalid(
            "the Volume needs a field named \"density\" (renderers show nothing without one)",
        ));
    }
    let base = format!("/{ROOT}/Volume");
    let mut vol = Prim::def("Volume", "Volume");
    let mut assets = Vec::new();
    for f in &w.fields {
        super::text::check_prim_name(&f.name)?;
        if !FIELD_DATA_TYPES.contains(&f.data_type.as_str()) {
            return Err(invalid(format!(
                "field {}: fieldDataType {:?} is not one of {FIELD_DATA_TYPES:?}",
                f.name, f.data_type
            )));
        }
        let mut prim = Prim::def("OpenVDBAsset", &f.name);
        prim = match w.vdb_files.as_slice() {
            [(_, one)] => prim.attr(Attribute::new("filePath", Value::Asset(anchored(one)))),
            files => {
                let mut a = Attribute::declared("filePath", ValueType::Asset);
                for (t, p) in files {
                    a = a.sample(*t, Value::Asset(anchored(p)));
                }
                prim.attr(a)
            }
        };
        prim = prim
            .attr(Attribute::new("fieldName", Value::Token(f.grid.clone())))
            .attr(Attribute::new(
                "fieldDataType",
                Value::Token(f.data_type.clone()),
            ));
        if let Some(c) = &f.class {
            if !FIELD_CLASSES.contains(&c.as_str()) {
                return Err(invalid(format!(
                    "field {}: fieldClass {c:?} is not one of {FIELD_CLASSES:?}",
                    f.name
                )));
            }
            prim = prim.attr(Attribute::new("fieldClass", Value::Token(c.clone())));
        }
        let target = format!("{base}/{}", f.name);
        vol = vol.rel(Relationship::new(&format!("field:{}", f.name), &target));
        assets.push(prim);
    }
    let has_color = w.fields.iter().any(|f| f.name == "color");
    if let Some(cd) = w.fields.iter().find(|f| f.grid == "Cd" || f.name == "Cd") {
        if !has_color {
            vol = vol.rel(Relationship::new(
                "field:color",
                &format!("{base}/{}", cd.name),
            ));
        }
    }
    for a in assets {
        vol = vol.child(a);
    }
    Ok(vol)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> Mesh {
        let mut m = Mesh::from_triangles(
            vec![glam::DVec3::ZERO, glam::DVec3::X, glam::DVec3::Y],
            vec![[0, 1, 2]],
        );
        m.attributes.insert("wetness".into(), vec![0.0, 0.5, 1.0]);
        m
    }

    fn field(name: &str, grid: &str, ty: &str) -> VolumeField {
        VolumeField {
            name: name.into(),
            grid: grid.into(),
            data_type: ty.into(),
            class: None,
        }
    }

    fn desc<'a>(m: &'a Mesh, fields: Vec<VolumeField>) -> WeatheredStage<'a> {
        WeatheredStage {
            epochs: vec![SurfaceEpoch { time: 0.0, mesh: m }],
            vdb_files: vec![(0.0, "weathered.vdb".into())],
            fields,
            up_axis: UpAxis::Y,
            meters_per_unit: 1.0,
        }
    }

    #[test]
    fn the_cd_field_is_also_bound_as_color() {
        let m = tri();
        let d = desc(
            &m,
            vec![
                field("density", "density", "float"),
                field("Cd", "Cd", "float3"),
            ],
        );
        let text = build_stage(&d).unwrap().to_usda().unwrap();
        assert!(
            text.contains("rel field:Cd = </Weathered/Volume/Cd>"),
            "{text}"
        );
        assert!(
            text.contains("rel field:color = </Weathered/Volume/Cd>"),
            "{text}"
        );
        assert!(
            text.contains("asset filePath = @./weathered.vdb@"),
            "{text}"
        );
        assert!(
            text.contains("float[] primvars:wetness = [0.0, 0.5, 1.0]"),
            "{text}"
        );
        assert!(
            text.contains("normal3f[] normals = [(0.0, 0.0, 1.0)"),
            "{text}"
        );
        // Deterministic.
        assert_eq!(text, build_stage(&d).unwrap().to_usda().unwrap());
    }

    #[test]
    fn bad_descriptions_are_refused() {
        let m = tri();
        let no_density = desc(&m, vec![field("Cd", "Cd", "float3")]);
        assert!(build_stage(&no_density).is_err());
        let bad_type = desc(&m, vec![field("density", "density", "vector3f")]);
        let e = build_stage(&bad_type).unwrap_err().to_string();
        assert!(e.contains("vector3f") && e.contains("float3"), "{e}");
        let bad_name = desc(
            &m,
            vec![
                field("density", "density", "float"),
                field("a b", "x", "float"),
            ],
        );
        assert!(build_stage(&bad_name).is_err());
        let mut no_file = desc(&m, vec![field("density", "density", "float")]);
        no_file.vdb_files.clear();
        assert!(build_stage(&no_file).is_err());
        let mut backwards = desc(&m, vec![]);
        backwards.epochs.push(SurfaceEpoch {
            time: -1.0,
            mesh: &m,
        });
        assert!(build_stage(&backwards).is_err());
        let mut nan = tri();
        nan.attributes
            .insert("bad".into(), vec![0.0, f32::NAN, 0.0]);
        let e = build_stage(&desc(&nan, vec![]))
            .unwrap()
            .to_usda()
            .unwrap_err()
            .to_string();
        assert!(e.contains("/Weathered/Stone.primvars:bad"), "{e}");
        let mut none = desc(&m, vec![]);
        none.epochs.clear();
        assert!(build_stage(&none).is_err());
    }
}
