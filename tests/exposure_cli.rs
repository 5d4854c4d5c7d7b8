//! `stoneweather exposure` end to end: PLY read back by trimesh and by MeshLab
//! (pymeshlab), USD opened and validated by Pixar's USD, maps from the input mesh,
//! bad input.

mod common;

use common::*;
use serde_json::Value;

fn check(path: &std::path::Path) -> Value {
    serde_json::from_str(&run_python(
        &tools_python(),
        &script("exposure_check.py"),
        &[&path],
    ))
    .unwrap()
}

#[test]
fn teapot_maps_as_ply_open_in_trimesh() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("maps.ply");
    let teapot = shared_mesh("teapot.obj");
    let r = stoneweather(&[
        &"exposure",
        &teapot,
        &"-o",
        &out,
        &"--rain-dir",
        &"0,-1,0",
        &"--json",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let v = check(&out);
    assert_eq!(v["vertices"], 3644);
    assert_eq!(v["faces"], 6320);
    for name in ["wetness", "deposit", "salt"] {
        assert_eq!(v[name]["dtype"], "float32", "{name}");
        let (lo, hi) = (
            v[name]["min"].as_f64().unwrap(),
            v[name]["max"].as_f64().unwrap(),
        );
        assert!(
            (0.0..=1.0).contains(&lo) && (0.0..=1.0).contains(&hi) && hi > lo,
            "{name}: {lo}..{hi}"
        );
    }
    assert_eq!(v["colors"], 3644);
    assert_eq!(v["color_matches_maps"], true);

    // Rain falling upward wets what straight-down rain left dry, unless the maps
    // come from the input mesh.
    let up = dir.path().join("up.ply");
    let kept = dir.path().join("kept.ply");
    let r = stoneweather(&[&"exposure", &out, &"-o", &up, &"--rain-dir", &"0,1,0"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let r = stoneweather(&[
        &"exposure",
        &out,
        &"-o",
        &kept,
        &"--rain-dir",
        &"0,1,0",
        &"--use-mesh-maps",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let (down, up, kept) = (
        &v["wetness"]["values"],
        &check(&up)["wetness"]["values"],
        &check(&kept)["wetness"]["values"],
    );
    assert_ne!(down, up);
    assert_eq!(down, kept);
}

#[test]
fn rook_maps_as_usda_pass_usd_validation() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("maps.usda");
    let rook = shared_mesh("chess-rook.usdc");
    let r = stoneweather(&[&"exposure", &rook, &"-o", &out, &"--rays", &"16"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let mesh = stoneweather::io::read_mesh(&rook).unwrap();
    let v = check(&out);
    assert_eq!(v["validation"], serde_json::json!([]), "{v}");
    assert_eq!(
        v["vertices"].as_u64().unwrap() as usize,
        mesh.positions.len()
    );
    assert_eq!(v["up_axis"], "Y");
    assert!(
        (v["meters_per_unit"].as_f64().unwrap() - mesh.provenance.meters_per_unit).abs() < 1e-12
    );
    for name in ["wetness", "deposit", "salt", "displayColor"] {
        assert_eq!(v[name]["interpolation"], "vertex", "{name}");
        let n = if name == "displayColor" { 3 } else { 1 };
        assert_eq!(
            v[name]["count"].as_u64().unwrap() as usize,
            mesh.positions.len(),
            "{name} {n}"
        );
        assert!(v[name]["max"].as_f64().unwrap() <= 1.0 && v[name]["min"].as_f64().unwrap() >= 0.0);
    }
    assert_eq!(v["wetness"]["type"], "float[]");
    assert!(
        v["wetness"]["max"].as_f64().unwrap() > 0.99,
        "the rook's top is wet"
    );
}

#[test]
fn bad_input_is_named_and_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("maps.ply");
    let teapot = shared_mesh("teapot.obj");
    for (args, needle) in [
        (vec!["--rain-dir", "0,0,0"], "rain direction"),
        (vec!["--rain-dir", "1,2"], "--rain-dir"),
        (vec!["--rays", "0"], "rays 0"),
    ] {
        let mut a: Vec<&dyn AsRef<std::ffi::OsStr>> = vec![&"exposure", &teapot, &"-o", &out];
        for s in &args {
            a.push(s);
        }
        let r = stoneweather(&a);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{args:?}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists());
    }
    let r = stoneweather(&[&"exposure", &teapot, &"-o", &dir.path().join("maps.obj")]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains(".ply or .usda"));
    // A map on the input outside [0, 1] is refused, naming the vertex.
    let bad = dir.path().join("bad.ply");
    let mut text = String::from("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty float wetness\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n");
    text += "0 0 0 0.5\n1 0 0 1.5\n0 1 0 0\n3 0 1 2\n";
    std::fs::write(&bad, text).unwrap();
    let r = stoneweather(&[&"exposure", &bad, &"-o", &out, &"--use-mesh-maps"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1));
    assert!(
        err.contains("bad.ply") && err.contains("\"wetness\"") && err.contains("vertex 1"),
        "{err}"
    );
    assert!(!out.exists());
}

/// MeshLab (pymeshlab, MeshLab's own PLY reader) opens the PLY and its vertex
/// colors carry the maps that trimesh reads from the float properties.
#[test]
fn teapot_maps_as_ply_open_in_meshlab() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("maps.ply");
    let r = stoneweather(&[&"exposure", &shared_mesh("teapot.obj"), &"-o", &out]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let ml: Value = serde_json::from_str(&run_python(
        &tools_python(),
        &script("exposure_meshlab.py"),
        &[&out],
    ))
    .unwrap();
    assert_eq!(ml["vertices"], 3644);
    assert_eq!(ml["faces"], 6320);
    assert_eq!(ml["has_vertex_color"], true);
    assert!(ml["bbox_diagonal"].as_f64().unwrap() > 0.0);
    let tm = check(&out);
    let colors = ml["colors"].as_array().unwrap();
    assert_eq!(colors.len(), 3644);
    let mut worst = 0.0f64;
    for (channel, name) in [(0, "deposit"), (1, "salt"), (2, "wetness")] {
        let values = tm[name]["values"].as_array().unwrap();
        for (c, v) in colors.iter().zip(values) {
            let d = (c[channel].as_f64().unwrap() - v.as_f64().unwrap()).abs();
            worst = worst.max(d);
        }
    }
    println!(
        "meshlab: 3644 vertices, colors within {worst:.4} of the maps; custom attributes {}",
        ml["custom_attributes"]
    );
    assert!(
        worst <= 1.0 / 255.0 + 1e-6,
        "colors differ from the maps by {worst}"
    );
}
