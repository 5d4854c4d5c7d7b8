//! `stoneweather voxelize` end to end, judged by OpenVDB 10 itself (pyopenvdb,
//! vdb_print, vdb_tool) and trimesh.

mod common;

use common::*;
use serde_json::Value;

fn probe(file: &std::path::Path, coords: &[[i32; 3]]) -> Value {
    let args: Vec<String> = coords
        .iter()
        .map(|c| format!("{},{},{}", c[0], c[1], c[2]))
        .collect();
    let mut a: Vec<&dyn AsRef<std::ffi::OsStr>> = vec![&file];
    for s in &args {
        a.push(s);
    }
    serde_json::from_str(&run_python(&debian_python(), &script("vdb_probe.py"), &a)).unwrap()
}

#[test]
fn bunny_level_set_opens_in_openvdb_with_its_inside_filled() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bunny.vdb");
    let bunny = shared_mesh("stanford-bunny.obj");
    let r = stoneweather(&[&"voxelize", &bunny, &"-o", &out, &"--dim", &"96", &"--json"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let summary: Value = serde_json::from_slice(&r.stdout).unwrap();
    let vs = summary["voxel_size"].as_f64().unwrap();
    let mesh = stoneweather::io::read_mesh(&bunny).unwrap();
    let (lo, hi) = mesh.bounds().unwrap();
    // Body centre (inside, beyond the band) and a point well outside.
    let c = glam::DVec3::new(
        0.5 * (lo.x + hi.x),
        lo.y + 0.35 * (hi.y - lo.y),
        0.5 * (lo.z + hi.z),
    );
    let inside = (c / vs).round().as_ivec3().to_array();
    let outside = ((hi / vs).round().as_ivec3() + 10).to_array();
    let g = &probe(&out, &[inside, outside])[0];
    assert_eq!(g["name"], "surface");
    assert_eq!(g["class"], "level set");
    assert!((g["voxel_size"][0].as_f64().unwrap() - vs).abs() < 1e-12);
    assert_eq!(g["active_voxels"], summary["active_voxels"]);
    let bg = g["background"].as_f64().unwrap();
    assert!((bg - 3.0 * vs).abs() < 1e-6 * vs);
    assert!(
        g["probe"][0][0].as_f64().unwrap() < 0.0,
        "body centre is inside: {g}"
    );
    assert!(
        g["probe"][1][0].as_f64().unwrap() > 0.0,
        "outside is outside: {g}"
    );

    let listing = std::process::Command::new("vdb_print")
        .args(["-l", "-m"])
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&listing.stdout);
    assert!(
        listing.status.success() && listing.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&listing.stderr)
    );
    let count = summary["active_voxels"].as_u64().unwrap();
    let pretty = count
        .to_string()
        .as_bytes()
        .rchunks(3)
        .rev()
        .map(|c| std::str::from_utf8(c).unwrap())
        .collect::<Vec<_>>()
        .join(",");
    assert!(
        text.contains(&format!("Number of active voxels:       {pretty}")),
        "{text}"
    );

    // OpenVDB meshes our level set: one closed piece with the bunny's bounds.
    let obj = dir.path().join("ls.obj");
    let m = std::process::Command::new("vdb_tool")
        .arg("-read")
        .arg(&out)
        .arg("-ls2mesh")
        .arg("-write")
        .arg(&obj)
        .output()
        .unwrap();
    assert!(m.status.success(), "{}", String::from_utf8_lossy(&m.stderr));
    let back = stoneweather::io::read_mesh(&obj).unwrap();
    let (blo, bhi) = back.bounds().unwrap();
    assert!(
        (blo - lo).abs().max_element() < 1.5 * vs && (bhi - hi).abs().max_element() < 1.5 * vs,
        "{blo} {bhi} vs {lo} {hi}"
    );
    assert_eq!(
        back.topology().components,
        1,
        "spurious surfaces from wrongly signed tiles"
    );
}

#[test]
fn fog_volume_is_one_inside_and_zero_outside() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fog.vdb");
    let r = stoneweather(&[
        &"voxelize",
        &shared_mesh("fandisk.obj"),
        &"-o",
        &out,
        &"--dim",
        &"64",
        &"--fog",
        &"--half",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let g = &probe(&out, &[])[0];
    assert_eq!(g["name"], "density");
    assert_eq!(g["class"], "fog volume");
    assert_eq!(g["background"], 0.0);
    assert_eq!(g["max"], 1.0);
    // Half precision may round the faintest density at the surface to 0.
    assert!(g["min"].as_f64().unwrap() >= 0.0);
    assert!(g["active_voxels"].as_u64().unwrap() > 10_000);
}

#[test]
fn bad_requests_fail_cleanly_without_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.vdb");
    // Each names what is refused: the option, or the mesh it fails on.
    for (args, named) in [
        (
            vec!["--voxel-size", "0"],
            "--voxel-size 0: expected a positive",
        ),
        (
            vec!["--voxel-size", "1e-7"],
            "teapot.obj: voxel size 1e-7 m",
        ),
        (
            vec!["--dim", "64", "--half-width", "0.2"],
            "--half-width 0.2: expected 1 to 256 voxels",
        ),
        (vec!["--dim", "0"], "teapot.obj: --dim 0"),
    ] {
        let mut a: Vec<&dyn AsRef<std::ffi::OsStr>> =
            vec![&"voxelize", &"fixtures/meshes/teapot.obj", &"-o", &out];
        for s in &args {
            a.push(s);
        }
        let r = stoneweather(&a);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains(named) && !err.contains("panicked"),
            "{args:?}: {err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} left an output file");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "partial files left"
        );
    }
}
