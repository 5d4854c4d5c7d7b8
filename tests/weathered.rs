//! The weathered asset of `stoneweather weather`, checked by the tools users
//! trust: OpenVDB 10 (pyopenvdb, its own mesher), trimesh and libigl.

mod common;

use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn demo_column() -> PathBuf {
    repo().join("fixtures/demo/column.obj")
}

/// Runs `weather` on `mesh` into `dir` with a small cage; returns the report.
fn weather(mesh: &Path, dir: &Path, extra: &[&str]) -> Value {
    let mut args: Vec<String> = vec![
        "weather".into(),
        mesh.display().to_string(),
        "-o".into(),
        dir.display().to_string(),
        "--slabs".into(),
        "40".into(),
        "--resolution".into(),
        "6".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    stoneweather_ok(&refs);
    serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap()
}

/// Largest distance from the weathered surface's vertices, and from its face
/// centroids, to the input mesh, in output voxels.
fn distance_in_voxels(
    input: &Path,
    dir: &Path,
    report: &Value,
    skip_below: Option<f64>,
) -> (f64, f64) {
    let ply = dir.join("weathered.ply");
    let skip = skip_below.map(|y| y.to_string());
    let mut args: Vec<&dyn AsRef<std::ffi::OsStr>> = vec![&input, &ply];
    let flag = "--skip-below";
    if let Some(s) = &skip {
        args.push(&flag);
        args.push(s);
    }
    let d = json(&run_python(
        &tools_python(),
        &script("surface_distance.py"),
        &args,
    ));
    let h = report["voxel_size"].as_f64().unwrap();
    (
        d["max_vertices"].as_f64().unwrap() / h,
        d["max_centroids"].as_f64().unwrap() / h,
    )
}

#[test]
fn unweathered_surface_keeps_the_input_at_any_voxel_size() {
    // Closed meshes, and the bunny away from its open base (the winding
    // number closes it with a cap the input does not have).
    let bunny = shared_mesh("stanford-bunny.obj");
    // The quarter-size run on the three closed meshes only: the bunny's
    // (a slower cage, from 69,000 triangles) takes as long as theirs
    // together.
    let cases: Vec<(PathBuf, Option<f64>, bool)> = vec![
        (demo_column(), None, true),
        (shared_mesh("spot.obj"), None, true),
        (shared_mesh("fandisk.obj"), None, true),
        (bunny, Some(0.065), false),
    ];
    for (mesh, skip, quarter) in cases {
        let dir = tempfile::tempdir().unwrap();
        let report = weather(&mesh, dir.path(), &["--years", "0", "--outputs", "ply"]);
        let (v, c) = distance_in_voxels(&mesh, dir.path(), &report, skip);
        // Vertices lie on the input; a face across a part thinner than a
        // voxel (the bunny's ears) may leave it by half a voxel.
        assert!(
            v < 0.5 && c < 0.75,
            "{}: {v}, {c} voxels at the default size",
            mesh.display()
        );
        if !quarter {
            continue;
        }
        // A quarter of the voxel size: finer than the slab voxels.
        let h = report["voxel_size"].as_f64().unwrap() / 4.0;
        let fine = tempfile::tempdir().unwrap();
        let hs = h.to_string();
        let report = weather(
            &mesh,
            fine.path(),
            &["--years", "0", "--outputs", "ply", "--voxel-size", &hs],
        );
        let (v, c) = distance_in_voxels(&mesh, fine.path(), &report, skip);
        assert!(
            v < 0.5 && c < 0.75,
            "{}: {v}, {c} voxels at a quarter size",
            mesh.display()
        );
    }
}

#[test]
fn erosion_moves_the_surface_and_no_time_does_not() {
    let mesh = demo_column();
    let mut far = Vec::new();
    for years in ["0", "50"] {
        let dir = tempfile::tempdir().unwrap();
        let report = weather(
            &mesh,
            dir.path(),
            &[
                "--years",
                years,
                "--environment",
                "industrial",
                "--intensity",
                "300",
                "--outputs",
                "ply",
            ],
        );
        far.push((
            distance_in_voxels(&mesh, dir.path(), &report, None),
            report["eroded_volume"].as_f64().unwrap(),
        ));
    }
    assert_eq!(far[0].1, 0.0, "0 years eroded {}", far[0].1);
    assert!(
        far[0].0 .0 < 0.5,
        "unweathered surface {:?} voxels off",
        far[0].0
    );
    assert!(far[1].1 > 0.0);
    assert!(
        far[1].0 .0 > 1.0,
        "eroded {} m³ but the surface moved only {:?} voxels",
        far[1].1,
        far[1].0
    );
}

#[test]
fn grids_open_in_openvdb_and_its_mesher_agrees_with_our_surface() {
    let dir = tempfile::tempdir().unwrap();
    let report = weather(
        &demo_column(),
        dir.path(),
        &[
            "--years",
            "20",
            "--environment",
            "industrial",
            "--intensity",
            "50",
        ],
    );
    let vdb = dir.path().join("weathered.vdb");
    let listed = json(&run_python(
        &debian_python(),
        &script("vdb_report.py"),
        &[&vdb],
    ));
    let grids = listed["grids"].as_array().unwrap();
    let find = |name: &str| {
        grids
            .iter()
            .find(|g| g["name"] == name)
            .unwrap_or_else(|| panic!("no grid {name} in {listed}"))
    };
    assert_eq!(find("surface")["class"], "level set");
    assert_eq!(find("density")["class"], "fog volume");
    assert_eq!(find("Cd")["type"], "vec3s");
    for name in ["calcite", "salt", "carbon", "moisture", "decay", "crust"] {
        assert_eq!(find(name)["type"], "float", "{name}");
        assert!(find(name)["active_voxels"].as_u64().unwrap() > 0, "{name}");
    }
    // Density covers the whole stone: 1 deep inside, 0 < d <= 1.
    assert_eq!(find("density")["max"].as_f64().unwrap(), 1.0);
    // OpenVDB's volumeToMesh on our level set, against our mesh.
    let npz = dir.path().join("openvdb.npz");
    run_python(
        &debian_python(),
        &script("vdb_ls2mesh.py"),
        &[&vdb, &"surface", &npz],
    );
    let ply = dir.path().join("weathered.ply");
    let h = json(&run_python(
        &tools_python(),
        &script("mesh_hausdorff.py"),
        &[&npz, &ply],
    ));
    assert!(
        h["hausdorff_voxels"].as_f64().unwrap() < 1.0,
        "{h} (report {report})"
    );
    // The surface files are closed and consistently wound, with every vertex.
    let glb = dir.path().join("weathered.glb");
    let obj = dir.path().join("weathered.obj");
    let files = json(&run_python(
        &tools_python(),
        &script("trimesh_watertight.py"),
        &[&ply, &glb, &obj],
    ));
    assert_eq!(files.as_object().unwrap().len(), 3);
    for (path, m) in files.as_object().unwrap() {
        assert_eq!(m["watertight"], true, "{path}: {m}");
        assert_eq!(m["winding_consistent"], true, "{path}: {m}");
        assert_eq!(
            m["vertices"].as_u64().unwrap(),
            report["surface_vertices"].as_u64().unwrap(),
            "{path}"
        );
        assert!(m["volume"].as_f64().unwrap() > 0.0, "{path}: inside out");
    }
    // report.json lists every output with its size.
    let outputs = report["outputs"].as_array().unwrap();
    for o in outputs {
        let p = PathBuf::from(o["path"].as_str().unwrap());
        assert_eq!(
            std::fs::metadata(&p).unwrap().len(),
            o["bytes"].as_u64().unwrap()
        );
    }
}

#[test]
fn albedo_darkens_with_the_simulated_carbon() {
    let mesh = demo_column();
    let fresh = tempfile::tempdir().unwrap();
    let old = tempfile::tempdir().unwrap();
    let common = ["--environment", "industrial", "--outputs", "vdb"];
    let mut a = vec!["--years", "0"];
    a.extend(common);
    weather(&mesh, fresh.path(), &a);
    let mut b = vec!["--years", "100"];
    b.extend(common);
    weather(&mesh, old.path(), &b);
    let r = json(&run_python(
        &debian_python(),
        &script("surface_albedo.py"),
        &[
            &old.path().join("weathered.vdb"),
            &fresh.path().join("weathered.vdb"),
        ],
    ));
    assert!(r["carbon_max"].as_f64().unwrap() > 0.0, "{r}");
    assert!(r["spearman_dark_carbon"].as_f64().unwrap() > 0.8, "{r}");
    assert!(r["darkening_top_carbon"].as_f64().unwrap() > 0.02, "{r}");
}

#[test]
fn the_stage_validates_and_its_volume_resolves_to_the_grids() {
    let dir = tempfile::tempdir().unwrap();
    weather(
        &demo_column(),
        dir.path(),
        &[
            "--years",
            "10",
            "--environment",
            "industrial",
            "--intensity",
            "20",
        ],
    );
    let stage = dir.path().join("weathered.usda");
    let v = json(&run_python(
        &tools_python(),
        &script("weathered_stage_check.py"),
        &[&stage],
    ));
    assert_eq!(v["validation_errors"], serde_json::json!([]), "{v}");
    assert_eq!(v["default_prim"], "/Weathered");
    assert_eq!(v["up_axis"], "Y");
    let m = &v["meshes"][0];
    assert_eq!(m["bound_material"], "/Weathered/Looks/Stone");
    for name in [
        "displayColor",
        "calcite",
        "iron_oxide",
        "decay",
        "crust",
        "moisture",
    ] {
        assert_eq!(
            m["primvars"][name]["interpolation"], "vertex",
            "{name}: {m}"
        );
    }
    let fields = v["volumes"][0]["fields"].as_object().unwrap();
    for name in [
        "density", "color", "Cd", "surface", "calcite", "carbon", "salt", "decay",
    ] {
        let f = &fields[name];
        for k in ["resolved", "exists", "grid_found", "type_ok", "class_ok"] {
            assert_eq!(f["files"][0][k], true, "{name} {k}: {f}");
        }
    }
    assert_eq!(fields["color"]["fieldName"], "Cd");
    // The check can fail: without the .vdb the validators say so.
    std::fs::remove_file(dir.path().join("weathered.vdb")).unwrap();
    let v = json(&run_python(
        &tools_python(),
        &script("weathered_stage_check.py"),
        &[&stage],
    ));
    assert!(
        v["validation_errors"]
            .to_string()
            .contains("UnresolvableDependency"),
        "{v}"
    );
    // The Khronos validator on the GLB: no error, no warning.
    let report = std::process::Command::new("node")
        .arg(script("gltf_validate.js"))
        .arg(dir.path().join("weathered.glb"))
        .env("NODE_PATH", repo().join(".tools/node/node_modules"))
        .output()
        .expect("node runs");
    assert!(
        report.status.success(),
        "{}",
        String::from_utf8_lossy(&report.stderr)
    );
    let r = json(&String::from_utf8_lossy(&report.stdout));
    assert_eq!(r["issues"]["numErrors"], 0, "{r}");
    assert_eq!(r["issues"]["numWarnings"], 0, "{r}");
}
