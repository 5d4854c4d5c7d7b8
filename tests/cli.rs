//! The command line a user meets first: --help, --version, and the demo.

mod common;

use common::*;

#[test]
fn help_lists_the_subcommands_and_version_matches_the_crate() {
    let out = stoneweather(&[&"--help"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for cmd in [
        "inspect", "convert", "voxelize", "weather", "surface", "demo",
    ] {
        assert!(text.contains(cmd), "--help does not list {cmd}:\n{text}");
    }
    let out = stoneweather(&[&"--version"]);
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        format!("stoneweather {}", env!("CARGO_PKG_VERSION"))
    );
    let out = stoneweather(&[&"frobnicate"]);
    assert_eq!(out.status.code(), Some(2), "clap's usage error");
}

/// `stoneweather demo` with no arguments writes into ./stoneweather-demo, and
/// OpenVDB reads what it wrote.
#[test]
fn demo_runs_with_no_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_stoneweather"))
        .arg("demo")
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let demo = dir.path().join("stoneweather-demo");
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(demo.join("inspect.json")).unwrap()).unwrap();
    assert_eq!(report["watertight"], true);
    let listing = std::process::Command::new("vdb_print")
        .arg("-l")
        .arg(demo.join("column.vdb"))
        .output()
        .unwrap();
    assert!(
        listing.status.success(),
        "{}",
        String::from_utf8_lossy(&listing.stderr)
    );
    assert!(String::from_utf8_lossy(&listing.stdout).contains("class: level set"));
    // The weathered asset: vdb_print lists every grid; usd-core opens the
    // stage with the mesh, its material and its volume, and plays the
    // epochs.
    let listing = std::process::Command::new("vdb_print")
        .arg(demo.join("weathered.vdb"))
        .output()
        .unwrap();
    assert!(
        listing.status.success(),
        "{}",
        String::from_utf8_lossy(&listing.stderr)
    );
    let text = String::from_utf8_lossy(&listing.stdout);
    for grid in [
        "density", "surface", "calcite", "carbon", "salt", "moisture", "decay", "crust", "Cd",
    ] {
        assert!(
            text.lines().any(|l| l.starts_with(grid)),
            "{grid} not in:\n{text}"
        );
    }
    let stage = demo.join("weathered.usda");
    let check = std::process::Command::new(repo().join(".tools/venv/bin/python"))
        .arg(repo().join("tests/scripts/weathered_stage_check.py"))
        .arg(&stage)
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&check.stdout).unwrap();
    assert_eq!(v["validation_errors"], serde_json::json!([]), "{v}");
    let meshes = v["meshes"].as_array().unwrap();
    assert_eq!(meshes.len(), 5, "one mesh per epoch: {v}");
    assert!(meshes
        .iter()
        .all(|m| m["bound_material"] == "/Weathered/Looks/Stone"));
    assert_eq!(
        v["time_codes"],
        serde_json::json!(["0.0", "5.0", "10.0", "15.0", "20.0"])
    );
    let fields = v["volumes"][0]["fields"].as_object().unwrap();
    for f in fields["density"]["files"].as_array().unwrap() {
        assert_eq!(f["grid_found"], true, "{f}");
    }
}
