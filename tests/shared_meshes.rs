//! Every mesh in fixtures/meshes read through `stoneweather inspect --json`,
//! with the figures the Foundation issue gives for each, and positions checked
//! against an independent reader (trimesh).

mod common;

use common::*;
use serde_json::Value;

fn inspect(name: &str) -> Value {
    let out = stoneweather(&[&"inspect", &"--json", &shared_mesh(name)]);
    assert!(
        out.status.success(),
        "inspect {name} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("inspect --json prints one JSON object")
}

const KEYS: [&str; 14] = [
    "format",
    "vertices",
    "unreferenced_vertices",
    "triangles",
    "polygons",
    "bbox_min",
    "bbox_max",
    "boundary_edges",
    "non_manifold_edges",
    "components",
    "degenerate_triangles",
    "watertight",
    "meters_per_unit",
    "up_axis",
];

fn check(
    name: &str,
    format: &str,
    vertices: u64,
    triangles: u64,
    watertight: Option<bool>,
) -> Value {
    let r = inspect(name);
    for k in KEYS {
        assert!(r.get(k).is_some(), "{name}: key {k} missing in {r}");
    }
    assert_eq!(r["format"], format, "{name}");
    assert_eq!(r["vertices"], vertices, "{name}");
    assert_eq!(r["triangles"], triangles, "{name}");
    if let Some(w) = watertight {
        assert_eq!(r["watertight"], w, "{name}");
        assert_eq!(
            r["boundary_edges"].as_u64().unwrap() == 0,
            w,
            "{name}: boundary edges vs watertight"
        );
    }
    r
}

#[test]
fn bunny_obj() {
    let r = check("stanford-bunny.obj", "obj", 35_947, 69_451, Some(false));
    assert_eq!(r["unreferenced_vertices"], 1_113);
    assert_eq!(r["polygons"], 69_451);
}

#[test]
fn bunny_glb() {
    let r = check("stanford-bunny.glb", "glb", 34_834, 69_451, Some(false));
    assert_eq!(r["unreferenced_vertices"], 0);
    assert_eq!(r["up_axis"], "Y");
}

#[test]
fn teapot_obj() {
    check("teapot.obj", "obj", 3_644, 6_320, Some(false));
}

#[test]
fn fandisk_obj() {
    let r = check("fandisk.obj", "obj", 6_475, 12_946, Some(true));
    assert_eq!(r["non_manifold_edges"], 0);
    assert_eq!(r["components"], 1);
}

#[test]
fn spot_obj() {
    check("spot.obj", "obj", 2_930, 5_856, None);
}

#[test]
fn chess_rook_usdc() {
    let r = check("chess-rook.usdc", "usdc", 15_270, 30_528, None);
    assert_eq!(r["polygons"], 15_264);
    assert_eq!(r["prims"].as_array().unwrap().len(), 1);
    assert_eq!(r["prims"][0]["path"], "/Rook/Geom/Render");
    assert_eq!(r["prims"][0]["points"], 15_270);
    assert_eq!(r["prims"][0]["faces"], 15_264);
    assert_eq!(r["up_axis"], "Y");
    assert_eq!(r["meters_per_unit"], 1.0);
}

#[test]
fn utah_teapot_usda() {
    let r = check("utah-teapot.usda", "usda", 1_286, 2_472, None);
    assert_eq!(r["polygons"], 1_236);
    assert_eq!(r["prims"][0]["path"], "/UtahTeapot/Geometry");
    assert_eq!(r["prims"][0]["faces"], 1_236);
    assert_eq!(r["up_axis"], "Y");
}

/// Our triangles, corner by corner, against trimesh's (process=False keeps
/// the file's face order; for these all-triangle files no triangulation
/// choice can differ).
#[test]
fn positions_agree_with_trimesh() {
    let dir = tempfile::tempdir().unwrap();
    for name in [
        "stanford-bunny.obj",
        "stanford-bunny.glb",
        "teapot.obj",
        "fandisk.obj",
        "spot.obj",
    ] {
        let path = shared_mesh(name);
        let dump = dir.path().join(format!("{name}.bin"));
        run_python(
            &tools_python(),
            &script("trimesh_corners.py"),
            &[&path, &dump],
        );
        let theirs = read_f64s(&dump);
        let mesh = stoneweather::io::read_mesh(&path).unwrap();
        assert_eq!(
            theirs.len(),
            mesh.triangles.len() * 9,
            "{name}: triangle count vs trimesh"
        );
        let mut worst = 0.0f64;
        for (t, chunk) in mesh.triangles.iter().zip(theirs.chunks_exact(9)) {
            for (k, &i) in t.iter().enumerate() {
                let ours = mesh.positions[i as usize];
                for a in 0..3 {
                    worst = worst.max((ours[a] - chunk[3 * k + a]).abs());
                }
            }
        }
        // glb stores f32: allow its rounding, nothing more.
        let scale = mesh
            .bounds()
            .map(|(lo, hi)| (hi - lo).max_element())
            .unwrap();
        assert!(
            worst <= 1e-6 * scale.max(1.0),
            "{name}: corners differ from trimesh by {worst}"
        );
    }
}

/// Every report matches schemas/inspect-mesh.schema.json, by an independent
/// validator (Python `jsonschema`).
#[test]
fn reports_match_the_schema() {
    let dir = tempfile::tempdir().unwrap();
    let mut docs = Vec::new();
    for name in [
        "stanford-bunny.obj",
        "stanford-bunny.glb",
        "teapot.obj",
        "fandisk.obj",
        "spot.obj",
        "chess-rook.usdc",
        "utah-teapot.usda",
    ] {
        let doc = dir.path().join(format!("{name}.json"));
        std::fs::write(&doc, inspect(name).to_string()).unwrap();
        docs.push(doc);
    }
    let schema = repo().join("schemas/inspect-mesh.schema.json");
    let mut args: Vec<&dyn AsRef<std::ffi::OsStr>> = vec![&schema];
    for d in &docs {
        args.push(d);
    }
    run_python(&tools_python(), &script("validate_json.py"), &args);
}
