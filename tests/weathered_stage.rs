//! The weathered asset stage against Pixar's usd-core and OpenVDB
//! (`tests/scripts/weathered_stage_check.py`): it opens, every registered
//! validator passes, the material is bound and reads `displayColor`, each
//! Volume field's file resolves and holds the grid it names with the type
//! and class it declares; without the .vdb the validators report
//! `UnresolvableDependency`. With epochs of one topology, one mesh carries
//! time samples per epoch; with epochs of different topologies, exactly one
//! mesh is visible at each time.

mod common;

use common::{box_mesh, run_python, script, tools_python};
use glam::{DVec3, Vec3};
use serde_json::Value as Json;
use std::path::Path;
use stoneweather::io::usda::weathered::{write_stage, SurfaceEpoch, VolumeField, WeatheredStage};
use stoneweather::io::vdb::{write_vdb, WriteOptions};
use stoneweather::mesh::{Mesh, UpAxis};
use stoneweather::volume::{Grid, GridClass, GridData, Transform};

/// A 0.2 m box with colours and a `wetness` attribute, grown by `grow`.
fn stone(grow: f64) -> Mesh {
    let mut m = box_mesh(
        DVec3::splat(-0.1 - grow),
        DVec3::splat(0.1 + grow),
        [2, 2, 2],
    );
    let n = m.positions.len();
    m.colors = Some(
        (0..n)
            .map(|i| Vec3::new(0.5, 0.4, i as f32 / n as f32))
            .collect(),
    );
    m.attributes.insert(
        "wetness".into(),
        (0..n)
            .map(|i| (i as f32 / n as f32) * (1.0 - grow as f32))
            .collect(),
    );
    m
}

/// A .vdb with `density` (fog volume), `Cd` (vec3) and `surface` (level set).
fn write_grids(path: &Path, scale: f32) {
    let t = Transform::new(0.02, [0.0; 3]);
    let mut density = Grid::new_float("density", GridClass::FogVolume, t, 0.0);
    let mut surface = Grid::new_float("surface", GridClass::LevelSet, t, 0.06);
    let mut cd = Grid::new_vec3("Cd", GridClass::Unknown, t, [0.0; 3]);
    for i in -5..5 {
        for j in -5..5 {
            for k in -5..5 {
                if let GridData::Float(tree) = &mut density.data {
                    tree.set_value([i, j, k], scale, true);
                }
                if let GridData::Float(tree) = &mut surface.data {
                    tree.set_value([i, j, k], -0.01, true);
                }
                if let GridData::Vec3(tree) = &mut cd.data {
                    tree.set_value([i, j, k], [0.6, 0.5, 0.4], true);
                }
            }
        }
    }
    write_vdb(path, &[density, cd, surface], &WriteOptions::default()).unwrap();
}

fn fields() -> Vec<VolumeField> {
    let f = |name: &str, grid: &str, ty: &str, class: Option<&str>| VolumeField {
        name: name.into(),
        grid: grid.into(),
        data_type: ty.into(),
        class: class.map(Into::into),
    };
    vec![
        f("density", "density", "float", Some("fogVolume")),
        f("Cd", "Cd", "float3", None),
        f("surface", "surface", "float", Some("levelSet")),
    ]
}

fn check(stage: &Path) -> Json {
    let out = run_python(
        &tools_python(),
        &script("weathered_stage_check.py"),
        &[&stage],
    );
    serde_json::from_str(&out).unwrap()
}

/// Every field of every volume: files resolve and hold their grid as declared.
fn assert_fields_resolve(v: &Json, want_files: usize) {
    let fields = v["volumes"][0]["fields"].as_object().unwrap();
    for name in ["density", "Cd", "color", "surface"] {
        let f = &fields[name];
        let files = f["files"].as_array().unwrap();
        assert_eq!(files.len(), want_files, "{name}: {f}");
        for file in files {
            for k in ["resolved", "exists", "grid_found", "type_ok", "class_ok"] {
                assert_eq!(file[k], true, "{name} {k}: {file}");
            }
        }
    }
    assert_eq!(fields["color"]["prim"], "/Weathered/Volume/Cd");
    assert_eq!(fields["Cd"]["prim"], "/Weathered/Volume/Cd");
    assert_eq!(fields["Cd"]["files"][0]["grid_type"], "vec3s");
    assert_eq!(fields["surface"]["files"][0]["grid_class"], "level set");
    assert_eq!(fields["density"]["files"][0]["grid_class"], "fog volume");
}

#[test]
fn one_epoch_stage_passes_usd_validation_and_its_fields_resolve() {
    let dir = tempfile::tempdir().unwrap();
    let vdb = dir.path().join("weathered.vdb");
    write_grids(&vdb, 1.0);
    let mesh = stone(0.0);
    let usda = dir.path().join("weathered.usda");
    let desc = WeatheredStage {
        epochs: vec![SurfaceEpoch {
            time: 0.0,
            mesh: &mesh,
        }],
        vdb_files: vec![(0.0, "weathered.vdb".into())],
        fields: fields(),
        up_axis: UpAxis::Z,
        meters_per_unit: 0.01,
    };
    write_stage(&usda, &desc).unwrap();
    let v = check(&usda);
    assert_eq!(v["validation_errors"], serde_json::json!([]), "{v}");
    assert_eq!(v["default_prim"], "/Weathered");
    assert_eq!(v["up_axis"], "Z");
    assert_eq!(v["meters_per_unit"], 0.01);
    assert_eq!(v["time_codes"], serde_json::json!([]));
    let meshes = v["meshes"].as_array().unwrap();
    assert_eq!(meshes.len(), 1);
    let m = &meshes[0];
    assert_eq!(m["bound_material"], "/Weathered/Looks/Stone");
    assert_eq!(m["points"].as_u64().unwrap() as usize, mesh.positions.len());
    assert_eq!(m["faces"].as_u64().unwrap() as usize, mesh.triangles.len());
    assert_eq!(m["normals_interpolation"], "vertex");
    assert_eq!(m["subdivision"], "none");
    assert_eq!(m["double_sided"], false);
    for (name, ty) in [("displayColor", "color3f[]"), ("wetness", "float[]")] {
        let p = &m["primvars"][name];
        assert_eq!(p["type"], ty, "{name}");
        assert_eq!(p["interpolation"], "vertex", "{name}");
        assert_eq!(p["count"].as_u64().unwrap() as usize, mesh.positions.len());
    }
    // Points are in the stage's units: meters / 0.01.
    let p0 = m["first_point"]["default"].as_array().unwrap();
    for d in 0..3 {
        let want = (mesh.positions[0][d] / 0.01) as f32;
        assert!(
            (p0[d].as_f64().unwrap() as f32 - want).abs() < 1e-5,
            "{p0:?}"
        );
    }
    let mat = &v["materials"]["/Weathered/Looks/Stone"];
    assert_eq!(mat["surface_id"], "UsdPreviewSurface");
    assert_eq!(mat["diffuse_from"]["id"], "UsdPrimvarReader_float3");
    assert_eq!(mat["diffuse_from"]["varname"], "displayColor");
    assert!((mat["roughness"].as_f64().unwrap() - 0.8).abs() < 1e-6);
    assert_eq!(mat["metallic"], 0.0);
    assert_fields_resolve(&v, 1);

    // The check can fail: without the .vdb, the validators say so.
    std::fs::remove_file(&vdb).unwrap();
    let v = check(&usda);
    let errors = v["validation_errors"].as_array().unwrap();
    assert!(
        errors.iter().any(|e| e["name"]
            .as_str()
            .unwrap()
            .contains("UnresolvableDependency")),
        "{errors:?}"
    );
    assert_eq!(
        v["volumes"][0]["fields"]["density"]["files"][0]["exists"],
        false
    );
}

#[test]
fn three_epochs_of_one_topology_are_time_samples_of_one_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let times = [0.0, 50.0, 100.0];
    let meshes: Vec<Mesh> = (0..3).map(|i| stone(0.01 * i as f64)).collect();
    let mut files = Vec::new();
    for (i, t) in times.iter().enumerate() {
        let name = format!("weathered.{:04}.vdb", i + 1);
        write_grids(&dir.path().join(&name), 1.0 - 0.3 * i as f32);
        files.push((*t, name));
    }
    let desc = WeatheredStage {
        epochs: times
            .iter()
            .zip(&meshes)
            .map(|(&time, mesh)| SurfaceEpoch { time, mesh })
            .collect(),
        vdb_files: files,
        fields: fields(),
        up_axis: UpAxis::Y,
        meters_per_unit: 1.0,
    };
    let usda = dir.path().join("weathered.usda");
    write_stage(&usda, &desc).unwrap();
    let v = check(&usda);
    assert_eq!(v["validation_errors"], serde_json::json!([]), "{v}");
    assert_eq!(v["start"], 0.0);
    assert_eq!(v["end"], 100.0);
    let keys = serde_json::json!(["0.0", "50.0", "100.0"]);
    assert_eq!(v["time_codes"], keys);
    let all = v["meshes"].as_array().unwrap();
    assert_eq!(all.len(), 1, "one mesh prim");
    let m = &all[0];
    for attr in [
        "points",
        "normals",
        "extent",
        "primvars:displayColor",
        "primvars:wetness",
    ] {
        assert_eq!(m["sampled"][attr], keys, "{attr}");
    }
    assert!(m["sampled"].get("faceVertexIndices").is_none());
    for (i, k) in ["0.0", "50.0", "100.0"].iter().enumerate() {
        let p = m["first_point"][k].as_array().unwrap();
        let want = meshes[i].positions[0];
        for d in 0..3 {
            assert!(
                (p[d].as_f64().unwrap() - want[d]).abs() < 1e-6,
                "{k}: {p:?} vs {want}"
            );
        }
        assert_eq!(m["visible"][k], true);
    }
    assert_fields_resolve(&v, 3);
    let density = &v["volumes"][0]["fields"]["density"]["files"];
    for (i, k) in ["0.0", "50.0", "100.0"].iter().enumerate() {
        assert_eq!(density[i]["time"], *k);
        assert_eq!(
            density[i]["path"],
            format!("./weathered.{:04}.vdb", i + 1),
            "{density}"
        );
    }
}

#[test]
fn epochs_of_different_topology_take_turns_being_visible() {
    let dir = tempfile::tempdir().unwrap();
    let a = stone(0.0);
    let b = box_mesh(DVec3::splat(-0.1), DVec3::splat(0.1), [3, 3, 3]);
    let desc = WeatheredStage {
        epochs: vec![
            SurfaceEpoch {
                time: 0.0,
                mesh: &a,
            },
            SurfaceEpoch {
                time: 10.0,
                mesh: &b,
            },
        ],
        vdb_files: vec![],
        fields: vec![],
        up_axis: UpAxis::Y,
        meters_per_unit: 1.0,
    };
    let usda = dir.path().join("weathered.usda");
    write_stage(&usda, &desc).unwrap();
    let v = check(&usda);
    assert_eq!(v["validation_errors"], serde_json::json!([]), "{v}");
    let meshes = v["meshes"].as_array().unwrap();
    assert_eq!(meshes.len(), 2);
    for k in ["0.0", "10.0"] {
        let visible = meshes.iter().filter(|m| m["visible"][k] == true).count();
        assert_eq!(visible, 1, "at {k}: {meshes:?}");
    }
    assert_eq!(meshes[0]["visible"]["0.0"], true);
    assert_eq!(meshes[1]["visible"]["10.0"], true);
    for m in meshes {
        assert_eq!(m["bound_material"], "/Weathered/Looks/Stone");
    }
    assert!(v["volumes"].as_array().unwrap().is_empty());
}
