//! Our `.vdb` writer and reader, judged by OpenVDB 10.0.1 (Debian's pyopenvdb
//! on /usr/bin/python3, `vdb_print`, `vdb_tool`; `scripts/install-test-tools.sh`
//! installs them). These tests fail, not skip, when a tool is missing.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use stoneweather::io::vdb::{write_vdb, Codec, WriteOptions};
use stoneweather::volume::Grid;

const PYTHON: &str = "/usr/bin/python3";
const BIN: &str = env!("CARGO_BIN_EXE_stoneweather");

fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/scripts")
        .join(name)
}

fn run(cmd: &mut Command) -> Output {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e} (run scripts/install-test-tools.sh)"));
    out
}

fn run_ok(cmd: &mut Command) -> String {
    let out = run(cmd);
    assert!(
        out.status.success(),
        "{cmd:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Grids written by OpenVDB itself: ls.vdb, mixed.vdb, half.vdb.
fn make_openvdb_files(dir: &Path) {
    run_ok(Command::new(PYTHON).arg(script("vdb_make.py")).arg(dir));
}

/// `vdb_print -l -m`: must succeed with nothing on stderr; returns the
/// per-grid "(name, active voxel count)" pairs it lists, sorted.
fn vdb_print_counts(file: &Path) -> Vec<(String, u64)> {
    let out = run(Command::new("vdb_print").args(["-l", "-m"]).arg(file));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && stderr.trim().is_empty(),
        "vdb_print {file:?}: {stderr}"
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        !text.to_lowercase().contains("error"),
        "vdb_print {file:?}:\n{text}"
    );
    let mut name = String::new();
    let mut counts = Vec::new();
    for line in text.lines() {
        if let Some(n) = line.strip_prefix("Name: ") {
            name = n.trim().to_string();
        }
        if let Some(c) = line.trim().strip_prefix("Number of active voxels:") {
            counts.push((
                name.clone(),
                c.trim().replace(',', "").parse().expect("a count"),
            ));
        }
    }
    counts.sort();
    counts
}

#[test]
fn openvdb_grids_survive_convert_with_every_codec_mask_and_precision() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    make_openvdb_files(d);
    let mut compare_args: Vec<String> = Vec::new();
    let mut outputs = 0;
    for src in ["ls", "mixed", "half"] {
        let input = d.join(format!("{src}.vdb"));
        let ref_counts = vdb_print_counts(&input);
        assert!(!ref_counts.is_empty());
        for codec in ["none", "zip", "blosc"] {
            for mask in [false, true] {
                for half in [false, true] {
                    let out = d.join(format!("{src}-{codec}-{mask}-{half}.vdb"));
                    let mut cmd = Command::new(BIN);
                    cmd.arg("convert")
                        .arg(&input)
                        .arg(&out)
                        .args(["--codec", codec]);
                    if mask {
                        cmd.arg("--active-mask");
                    }
                    if half {
                        cmd.arg("--half");
                    }
                    run_ok(&mut cmd);
                    assert_eq!(vdb_print_counts(&out), ref_counts, "{out:?}");
                    compare_args.push(input.display().to_string());
                    compare_args.push(out.display().to_string());
                    compare_args.push(if half { "half" } else { "exact" }.to_string());
                    outputs += 1;
                }
            }
        }
    }
    let report = run_ok(
        Command::new(PYTHON)
            .arg(script("vdb_compare.py"))
            .args(&compare_args),
    );
    let lines: Vec<&str> = report.lines().collect();
    assert_eq!(lines.len(), outputs, "{report}");
    // Every pair checked a non-trivial number of voxels.
    for l in &lines {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        assert!(v["active_voxels_checked"].as_u64().unwrap() > 40, "{l}");
    }
}

#[test]
fn compare_script_catches_a_precision_loss() {
    // The judge must be able to fail: a half-precision copy is not bit-exact.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    make_openvdb_files(d);
    let out = d.join("ls-half.vdb");
    run_ok(
        Command::new(BIN)
            .arg("convert")
            .arg(d.join("ls.vdb"))
            .arg(&out)
            .arg("--half"),
    );
    let res = run(Command::new(PYTHON)
        .arg(script("vdb_compare.py"))
        .arg(d.join("ls.vdb"))
        .arg(&out)
        .arg("exact"));
    assert!(!res.status.success());
    assert!(String::from_utf8_lossy(&res.stdout).contains("MISMATCH"));
}

#[test]
fn our_level_set_meshes_with_vdb_tool_and_reads_in_pyopenvdb() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let grid = Grid::level_set_sphere("stone", 2.0, [0.3, -1.0, 0.5], 0.1, 3.0);
    let ours = grid.stats();
    for (name, opts) in [
        ("default.vdb", WriteOptions::default()),
        (
            "zip-half.vdb",
            WriteOptions {
                codec: Codec::Zip,
                active_mask: false,
                half: true,
            },
        ),
    ] {
        let file = d.join(name);
        write_vdb(&file, std::slice::from_ref(&grid), &opts).unwrap();
        let report = run_ok(Command::new(PYTHON).arg(script("vdb_report.py")).arg(&file));
        let v: serde_json::Value = serde_json::from_str(&report).unwrap();
        let g = &v["grids"][0];
        assert_eq!(g["name"], "stone");
        assert_eq!(g["class"], "level set");
        assert_eq!(g["active_voxels"].as_u64().unwrap(), ours.active_voxels);
        assert_eq!(g["bbox_min"], serde_json::json!(ours.bbox.unwrap().0));
        assert_eq!(g["half"], opts.half);
        let obj = d.join(format!("{name}.obj"));
        run_ok(
            Command::new("vdb_tool")
                .arg("-read")
                .arg(&file)
                .arg("-ls2mesh")
                .arg("-write")
                .arg(&obj),
        );
        let text = std::fs::read_to_string(&obj).unwrap();
        let faces = text.lines().filter(|l| l.starts_with("f ")).count();
        let verts = text.lines().filter(|l| l.starts_with("v ")).count();
        // A sphere of radius 20 voxels meshes to thousands of faces, all
        // within a voxel of the sphere.
        assert!(faces > 1000, "{name}: {faces} faces");
        for l in text.lines().filter(|l| l.starts_with("v ")).take(500) {
            let p: Vec<f64> = l[2..]
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            let r = ((p[0] - 0.3).powi(2) + (p[1] + 1.0).powi(2) + (p[2] - 0.5).powi(2)).sqrt();
            assert!((r - 2.0).abs() < 0.1, "{name}: vertex {p:?} at radius {r}");
        }
        assert!(verts > 500);
    }
}

#[test]
fn inspect_json_agrees_with_pyopenvdb_on_openvdb_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    make_openvdb_files(d);
    for src in ["ls", "mixed", "half"] {
        let file = d.join(format!("{src}.vdb"));
        let ours: serde_json::Value = serde_json::from_str(&run_ok(
            Command::new(BIN).arg("inspect").arg("--json").arg(&file),
        ))
        .unwrap();
        let theirs: serde_json::Value = serde_json::from_str(&run_ok(
            Command::new(PYTHON).arg(script("vdb_report.py")).arg(&file),
        ))
        .unwrap();
        let theirs = theirs["grids"].as_array().unwrap();
        let ours = ours["grids"].as_array().unwrap();
        assert_eq!(ours.len(), theirs.len(), "{src}");
        for t in theirs {
            let o = ours
                .iter()
                .find(|o| o["name"] == t["name"])
                .expect("same grid names");
            for key in [
                "type",
                "class",
                "active_voxels",
                "bbox_min",
                "bbox_max",
                "half",
                "compression",
            ] {
                assert_eq!(o[key], t[key], "{src} {} {key}", t["name"]);
            }
            let vs = |v: &serde_json::Value| v.as_f64().unwrap();
            assert!((vs(&o["voxel_size"]) - vs(&t["voxel_size"])).abs() < 1e-12);
            // OpenVDB's evalMinMax on vectors is not per component; compare
            // min and max for float grids.
            if t["type"] == "float" {
                assert_eq!(o["min"], t["min"], "{src} {} min", t["name"]);
                assert_eq!(o["max"], t["max"], "{src} {} max", t["name"]);
            }
        }
    }
}

#[test]
fn corrupt_files_give_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    make_openvdb_files(d);
    let good = std::fs::read(d.join("mixed.vdb")).unwrap();
    let mut cases: Vec<(String, Vec<u8>)> = Vec::new();
    for cut in [0, 5, 40, 200, good.len() / 2, good.len() - 1] {
        cases.push((format!("truncated at {cut}"), good[..cut].to_vec()));
    }
    let mut bad_magic = good.clone();
    bad_magic[0] = b'X';
    cases.push(("wrong magic".into(), bad_magic));
    for (label, bytes) in cases {
        let f = d.join("bad.vdb");
        std::fs::write(&f, &bytes).unwrap();
        let out = run(Command::new(BIN).arg("inspect").arg(&f));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{label}: accepted");
        assert!(
            err.contains("bad.vdb") && err.contains("byte"),
            "{label}: {err}"
        );
        assert!(!err.contains("panicked"), "{label}: {err}");
        // convert writes nothing when the input is bad.
        let target = d.join("never.vdb");
        let out = run(Command::new(BIN).arg("convert").arg(&f).arg(&target));
        assert!(!out.status.success() && !target.exists(), "{label}");
    }
}
