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
/// OpenVDB reads what it wrote: the embedded column is three closed parts,
/// its maps wet the capital's top and leave its undersides dry, and the 20
/// years of weathering erode it, write every asset, and change the frame.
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
    assert_eq!(report["components"], 3);
    assert_eq!(report["polygons"], 6 + 40 * 96 + 2 + 6);
    let usda = std::fs::read_to_string(demo.join("column-cage.usda")).unwrap();
    assert!(usda.starts_with("#usda 1.0") && usda.contains("def Mesh \"outer\""));
    let maps = stoneweather::io::read_mesh(&demo.join("maps.ply")).unwrap();
    let wet = &maps.attributes["wetness"];
    assert_eq!(wet.len(), maps.positions.len());
    // The capital's top corners are wet (their normals lean out), the undersides dry.
    assert!(wet.iter().any(|&w| w > 0.9) && wet.contains(&0.0));
    let weathered: serde_json::Value =
        serde_json::from_slice(&std::fs::read(demo.join("report.json")).unwrap()).unwrap();
    assert_eq!(weathered["years"], 20.0);
    assert!(weathered["eroded_volume"].as_f64().unwrap() > 0.0);
    for name in [
        "weathered.usda",
        "weathered.glb",
        "weathered.obj",
        "weathered.ply",
        "before.png",
        "after.png",
    ] {
        assert!(demo.join(name).exists(), "{name}");
    }
    // The frames before and after: the stone in view, and erosion changed it.
    let frame = |name: &str| {
        exr::prelude::read_first_rgba_layer_from_file(
            demo.join(name),
            |size, _| (size.0, vec![[0f32; 4]; size.0 * size.1]),
            |px: &mut (usize, Vec<[f32; 4]>), pos, (r, g, b, a): (f32, f32, f32, f32)| {
                px.1[pos.1 * px.0 + pos.0] = [r, g, b, a];
            },
        )
        .unwrap()
        .layer_data
        .channel_data
        .pixels
        .1
    };
    let (before, after) = (frame("before.exr"), frame("after.exr"));
    assert!(before.iter().filter(|p| p[3] == 1.0).count() > 1000);
    assert_ne!(before, after);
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
