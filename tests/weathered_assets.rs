//! The weathered asset beyond one state: epochs as a time-sampled stage,
//! the USDZ package, decimation, `stoneweather surface` on our grids and
//! OpenVDB's, the world grids' continuity across slab boundaries, and
//! Blender importing and rendering the asset. Checked by usd-core, OpenVDB
//! (pyopenvdb), trimesh, libigl and Blender 3.4.

mod common;

use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn demo_column() -> PathBuf {
    repo().join("fixtures/demo/column.obj")
}

/// `weather` on the demo column into `dir`, 20 industrial years at
/// intensity 8 on a small cage; returns report.json.
fn weather_column(dir: &Path, extra: &[&str]) -> Value {
    let d = dir.display().to_string();
    let m = demo_column().display().to_string();
    let mut args = vec![
        "weather",
        &m,
        "-o",
        &d,
        "--slabs",
        "40",
        "--resolution",
        "6",
        "--years",
        "20",
        "--environment",
        "industrial",
        "--intensity",
        "8",
    ];
    args.extend_from_slice(extra);
    stoneweather_ok(&args);
    json(&std::fs::read_to_string(dir.join("report.json")).unwrap())
}

fn stage_check(stage: &Path) -> Value {
    json(&run_python(
        &tools_python(),
        &script("weathered_stage_check.py"),
        &[&stage],
    ))
}

#[test]
fn epochs_play_the_weathering_as_time_samples_and_the_usdz_packs_them() {
    let dir = tempfile::tempdir().unwrap();
    let report = weather_column(
        dir.path(),
        &["--epochs", "2", "--usdz", "--target-triangles", "3000"],
    );
    assert_eq!(report["epoch_years"], serde_json::json!([0.0, 10.0, 20.0]));
    for k in 0..3 {
        assert!(dir.path().join(format!("weathered.{k:04}.vdb")).exists());
    }
    let v = stage_check(&dir.path().join("weathered.usda"));
    assert_eq!(v["validation_errors"], serde_json::json!([]), "{v}");
    assert_eq!(v["time_codes"], serde_json::json!(["0.0", "10.0", "20.0"]));
    assert_eq!(
        (v["start"].as_f64(), v["end"].as_f64()),
        (Some(0.0), Some(20.0))
    );
    // One mesh per epoch (erosion changes the topology), each visible at
    // its own time only, each bound to the material.
    let meshes = v["meshes"].as_array().unwrap();
    assert_eq!(meshes.len(), 3, "{v}");
    for (i, m) in meshes.iter().enumerate() {
        assert_eq!(m["bound_material"], "/Weathered/Looks/Stone");
        for (j, t) in ["0.0", "10.0", "20.0"].iter().enumerate() {
            assert_eq!(m["visible"][t], i == j, "mesh {i} at {t}: {m}");
        }
    }
    // Each field plays a .vdb per epoch, and finds its grid in each.
    let fields = v["volumes"][0]["fields"].as_object().unwrap();
    for name in ["density", "surface", "color", "iron_oxide", "carbon"] {
        let files = fields[name]["files"].as_array().unwrap();
        assert_eq!(files.len(), 3, "{name}");
        for (k, f) in files.iter().enumerate() {
            assert_eq!(f["path"], format!("./weathered.{k:04}.vdb"));
            for key in ["exists", "grid_found", "type_ok", "class_ok"] {
                assert_eq!(f[key], true, "{name} {key}: {f}");
            }
        }
    }
    // The weathering shows between the epochs: the fresh stone's grids
    // carry no carbon, the last epoch's do.
    let carbon = |k: u32| {
        let r = json(&run_python(
            &debian_python(),
            &script("vdb_report.py"),
            &[&dir.path().join(format!("weathered.{k:04}.vdb"))],
        ));
        r["grids"]
            .as_array()
            .unwrap()
            .iter()
            .find(|g| g["name"] == "carbon")
            .unwrap()["max"]
            .as_f64()
            .unwrap()
    };
    assert_eq!(carbon(0), 0.0);
    assert!(carbon(2) > 0.0);

    // The package: stored, 64-byte aligned, the stage first, every .vdb in
    // it and every field resolving inside it. USD's validators accept no
    // .vdb in a USDZ (UnsupportedFileExtensionInPackage): that, and only
    // that, is reported.
    let z = stage_check(&dir.path().join("weathered.usdz"));
    let package = z["package"].as_array().unwrap();
    assert_eq!(package[0]["name"], "weathered.usda");
    assert_eq!(package.len(), 4, "{z}");
    for f in package {
        assert_eq!(f["stored"], true, "{f}");
        assert_eq!(f["aligned"], true, "{f}");
    }
    for e in z["validation_errors"].as_array().unwrap() {
        assert_eq!(e["name"], "UnsupportedFileExtensionInPackage", "{e}");
        assert!(e["message"].as_str().unwrap().contains(".vdb"), "{e}");
    }
    let zf = z["volumes"][0]["fields"].as_object().unwrap();
    for f in zf["density"]["files"].as_array().unwrap() {
        assert_eq!(f["exists"], true, "{f}");
        assert_eq!(f["grid_found"], true, "{f}");
    }
    assert_eq!(z["meshes"].as_array().unwrap().len(), 3);

    // Decimated to the budget, still closed and consistently wound in
    // every file, with the same vertices as the report.
    let tris = report["surface_triangles"].as_u64().unwrap();
    assert!(tris <= 3000, "{report}");
    let before = report["decimated_from"].as_u64().unwrap();
    assert!(before > 3 * tris, "{report}");
    let files: Vec<PathBuf> = ["weathered.glb", "weathered.ply", "weathered.obj"]
        .iter()
        .map(|f| dir.path().join(f))
        .collect();
    let t = json(&run_python(
        &tools_python(),
        &script("trimesh_watertight.py"),
        &[&files[0], &files[1], &files[2]],
    ));
    for (path, m) in t.as_object().unwrap() {
        assert_eq!(m["watertight"], true, "{path}: {m}");
        assert_eq!(m["winding_consistent"], true, "{path}: {m}");
        assert_eq!(m["faces"].as_u64().unwrap(), tris, "{path}");
        assert_eq!(
            m["vertices"].as_u64().unwrap(),
            report["surface_vertices"].as_u64().unwrap(),
            "{path}"
        );
    }
    // The decimation is what cut the triangles: without it the surface
    // keeps them all.
    let full = tempfile::tempdir().unwrap();
    let r = weather_column(full.path(), &["--outputs", "ply"]);
    assert_eq!(r["surface_triangles"].as_u64().unwrap(), before);
    assert!(r.get("decimated_from").is_none());
}

#[test]
fn surface_meshes_openvdbs_level_sets_and_fog_and_our_grids() {
    let dir = tempfile::tempdir().unwrap();
    let vdb = dir.path().join("sphere.vdb");
    let s = json(&run_python(
        &debian_python(),
        &script("vdb_sphere.py"),
        &[&vdb],
    ));
    let (r, h) = (
        s["radius"].as_f64().unwrap(),
        s["voxel_size"].as_f64().unwrap(),
    );
    let c: Vec<f64> = s["center"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let v = dir.path().display().to_string();
    for (grid, out, max_voxels) in [("sphere", "level.ply", 0.05), ("fog", "fog.obj", 0.15)] {
        let path = format!("{v}/{out}");
        let summary = json(&stoneweather_ok(&[
            "surface",
            &vdb.display().to_string(),
            "-o",
            &path,
            "--grid",
            grid,
            "--json",
        ]));
        let m = json(&run_python(
            &tools_python(),
            &script("sphere_fit.py"),
            &[
                &path,
                &c[0].to_string(),
                &c[1].to_string(),
                &c[2].to_string(),
            ],
        ));
        assert_eq!(m["watertight"], true, "{grid}: {m}");
        assert_eq!(m["winding_consistent"], true, "{grid}: {m}");
        assert!(m["volume"].as_f64().unwrap() > 0.0, "{grid}: inside out");
        let err = (m["max_radius"].as_f64().unwrap() - r)
            .abs()
            .max((m["min_radius"].as_f64().unwrap() - r).abs());
        assert!(err < max_voxels * h, "{grid}: {err} m off the sphere: {m}");
        assert_eq!(m["vertices"], summary["vertices"]);
    }
    // The default grid of OpenVDB's file is its level set; the fog rides
    // along as a vertex attribute, 0.5 on the surface.
    let summary = json(&stoneweather_ok(&[
        "surface",
        &vdb.display().to_string(),
        "-o",
        &format!("{v}/default.ply"),
        "--json",
    ]));
    assert_eq!(summary["grid"], "sphere");
    assert_eq!(summary["attributes"], serde_json::json!(["fog"]));

    // Our own grids: meshing `surface` again gives the job's surface (up to
    // the snap of unweathered vertices onto the input), decimated on request.
    let job = dir.path().join("job");
    let report = weather_column(&job, &["--outputs", "vdb,ply"]);
    let ours = job.join("weathered.vdb").display().to_string();
    let again = format!("{v}/again.ply");
    let summary = json(&stoneweather_ok(&[
        "surface", &ours, "-o", &again, "--json",
    ]));
    assert_eq!(summary["grid"], "surface");
    assert_eq!(summary["colors"], "Cd");
    assert_eq!(summary["vertices"], report["surface_vertices"]);
    let d = json(&run_python(
        &tools_python(),
        &script("surface_distance.py"),
        &[&job.join("weathered.ply"), &again],
    ));
    let hv = report["voxel_size"].as_f64().unwrap();
    assert!(d["max_vertices"].as_f64().unwrap() < 0.5 * hv, "{d}");
    let small = format!("{v}/small.glb");
    let summary = json(&stoneweather_ok(&[
        "surface",
        &ours,
        "-o",
        &small,
        "--target-triangles",
        "1500",
        "--json",
    ]));
    assert!(summary["triangles"].as_u64().unwrap() <= 1500, "{summary}");
    let t = json(&run_python(
        &tools_python(),
        &script("trimesh_watertight.py"),
        &[&small],
    ));
    assert_eq!(t[&small]["watertight"], true, "{t}");

    // Bad requests: a clear error, a non-zero exit, no file.
    let cases: [(&[&str], &str); 4] = [
        (&["-o", "x.stl"], "unknown mesh extension"),
        (&["-o", "x.ply", "--grid", "nope"], "no grid named \"nope\""),
        (&["-o", "x.ply", "--grid", "Cd"], "vector grid"),
        (&["-o", "x.ply", "--iso", "nan"], "--iso"),
    ];
    for (extra, message) in cases {
        let out_name = extra[1];
        let target = dir.path().join(out_name).display().to_string();
        let mut args = vec!["surface", ours.as_str(), "-o", target.as_str()];
        args.extend_from_slice(&extra[2..]);
        let refs: Vec<&dyn AsRef<std::ffi::OsStr>> = args
            .iter()
            .map(|a| a as &dyn AsRef<std::ffi::OsStr>)
            .collect();
        let out = stoneweather(&refs);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}");
        assert!(err.contains(message), "{args:?}: {err}");
        assert!(!Path::new(&target).exists(), "{args:?} left {target}");
    }
}

#[test]
fn world_grids_have_no_seams_across_slab_boundaries() {
    use stoneweather::pipeline::outputs::weathered;
    use stoneweather::pipeline::weather::{prepare, Job};
    use stoneweather::quarry::Stone;
    use stoneweather::sim::Environment;
    use stoneweather::slab::index::SlabIndex;
    use stoneweather::volume::{sample::sample_world, GridData};

    let path = demo_column();
    let mesh = stoneweather::io::read_mesh(&path).unwrap();
    let mut job = Job::new(path.clone(), PathBuf::from("unused"));
    job.slabs = 120;
    job.resolution = [8, 8];
    job.environment = Environment::Industrial;
    job.intensity = 50.0;
    let prepared = prepare(&mesh, &path, &job).unwrap();
    let mut sim = prepared.sim;
    let steps = sim.steps_for(20.0);
    sim.run(steps);
    let spec = stoneweather::pipeline::quarry::load_stone("marble").unwrap();
    let stone = Stone::new(&spec, job.seed);
    let w = weathered(&mesh, &prepared.grids, &sim, &stone, None).unwrap();
    let index = SlabIndex::new(&prepared.grids.slabs);
    let h = w.world.voxel_size;
    let float = |name: &str| {
        let g = w
            .world
            .grids()
            .into_iter()
            .find(|g| g.name == name)
            .unwrap();
        match &g.data {
            GridData::Float(t) => (t.clone(), g.transform),
            GridData::Vec3(_) => panic!("{name} is a vector grid"),
        }
    };
    let (surface, st) = float("surface");
    // Circles around the shaft, 1.5 voxels under the weathered surface,
    // sampled every quarter voxel; the slab under each sample from the
    // cage's own index.
    let mut path_points = Vec::new();
    for y in [0.8, 1.0, 1.2, 1.4, 1.6] {
        let n = 2000;
        let mut ring = Vec::new();
        for k in 0..n {
            let th = std::f64::consts::TAU * k as f64 / n as f64;
            let dir = glam::DVec3::new(th.cos(), 0.0, th.sin());
            let mut r = 0.0;
            while r < 1.0
                && sample_world(&surface, &st, (dir * r + glam::DVec3::Y * y).to_array()) < 0.0
            {
                r += h / 8.0;
            }
            ring.push(dir * (r - 1.5 * h) + glam::DVec3::Y * y);
        }
        // Resample the ring at quarter-voxel steps.
        for k in 0..n {
            let (a, b) = (ring[k], ring[(k + 1) % n]);
            let m = ((b - a).length() / (0.25 * h)).ceil().max(1.0) as usize;
            for j in 0..m {
                path_points.push(a.lerp(b, j as f64 / m as f64));
            }
        }
        path_points.push(ring[0]);
    }
    let slab: Vec<Option<u32>> = path_points
        .iter()
        .map(|p| index.locate(*p).map(|x| x.0))
        .collect();
    let mut crossings = 0;
    for name in [
        "density",
        "calcite",
        "dolomite",
        "graphite",
        "iron_oxide",
        "carbon",
    ] {
        let (tree, tr) = float(name);
        let v: Vec<f32> = path_points
            .iter()
            .map(|p| sample_world(&tree, &tr, p.to_array()))
            .collect();
        let (mut within, mut across) = (0.0f32, 0.0f32);
        let mut n_across = 0;
        for i in 0..path_points.len() - 1 {
            if (path_points[i + 1] - path_points[i]).length() > h {
                continue; // from one ring to the next
            }
            let d = (v[i + 1] - v[i]).abs();
            match (slab[i], slab[i + 1]) {
                (Some(a), Some(b)) if a == b => within = within.max(d),
                (Some(_), Some(_)) => {
                    across = across.max(d);
                    n_across += 1;
                }
                _ => {}
            }
        }
        crossings = n_across;
        eprintln!("{name}: {n_across} steps across slab boundaries, largest change {across}; inside a slab {within}");
        assert!(
            across <= within,
            "{name}: a step across a slab boundary changes by {across}, inside a slab by at most {within}"
        );
    }
    assert!(
        crossings >= 30,
        "the rings cross {crossings} slab boundaries"
    );
}

#[test]
fn blender_imports_the_asset_and_renders_the_stone_where_the_mesh_is() {
    let dir = tempfile::tempdir().unwrap();
    weather_column(dir.path(), &["--outputs", "vdb,glb"]);
    let png = dir.path().join("blender.png");
    let out = std::process::Command::new("blender")
        .args([
            "-b",
            "--factory-startup",
            "--python-exit-code",
            "1",
            "--python",
        ])
        .arg(script("blender_check.py"))
        .arg("--")
        .arg(dir.path().join("weathered.glb"))
        .arg(dir.path().join("weathered.vdb"))
        .arg(&png)
        .output()
        .expect("blender runs (scripts/install-test-tools.sh installs it)");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("{\"check\": \"blender_check\""))
        .unwrap_or_else(|| {
            panic!(
                "no result from Blender:\n{stdout}\n{}",
                String::from_utf8_lossy(&out.stderr)
            )
        });
    let r = json(line);
    assert!(
        out.status.success(),
        "{r}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(r["ok"], true, "{r}");
    for g in ["density", "surface", "Cd", "iron_oxide"] {
        assert!(
            r["grids"].as_array().unwrap().iter().any(|x| x == g),
            "{g}: {r}"
        );
    }
    assert!(r["iou"].as_f64().unwrap() > 0.9, "{r}");
    assert!(r["coverage"].as_f64().unwrap() > 0.01, "{r}");
    assert!(png.exists());
}
