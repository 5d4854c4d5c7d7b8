//! Helpers shared by the integration tests: where the shared meshes and the
//! independent tools are, and how to run the binary.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `fixtures/meshes/NAME`, the real meshes nobody here made (copies of
/// the project's shared meshes, kept as they are; fixtures/meshes/SOURCES.md).
pub fn shared_mesh(name: &str) -> PathBuf {
    let p = repo().join("fixtures/meshes").join(name);
    assert!(p.exists(), "shared mesh {} is missing", p.display());
    p
}

/// The venv with trimesh, usd-core, libigl (scripts/install-test-tools.sh).
/// Tests fail, not skip, when it is missing.
pub fn tools_python() -> PathBuf {
    let p = repo().join(".tools/venv/bin/python");
    assert!(
        p.exists(),
        "{} is missing: run scripts/install-test-tools.sh (the README's test command does)",
        p.display()
    );
    p
}

/// Debian's interpreter, the only one that imports pyopenvdb.
pub fn debian_python() -> PathBuf {
    PathBuf::from("/usr/bin/python3")
}

pub fn script(name: &str) -> PathBuf {
    repo().join("tests/scripts").join(name)
}

/// Runs a Python script and asserts it succeeded; returns its stdout.
pub fn run_python(python: &Path, script: &Path, args: &[&dyn AsRef<std::ffi::OsStr>]) -> String {
    let mut cmd = Command::new(python);
    cmd.arg(script);
    for a in args {
        cmd.arg(a.as_ref());
    }
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", python.display()));
    assert!(
        out.status.success(),
        "{} {} failed:\n{}\n{}",
        python.display(),
        script.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Runs the stoneweather binary with `args`.
pub fn stoneweather(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_stoneweather"));
    for a in args {
        cmd.arg(a.as_ref());
    }
    cmd.output().expect("the stoneweather binary runs")
}

/// Runs the binary with `args`, asserts it succeeded, returns its stdout.
pub fn stoneweather_ok(args: &[&str]) -> String {
    let refs: Vec<&dyn AsRef<std::ffi::OsStr>> = args
        .iter()
        .map(|a| a as &dyn AsRef<std::ffi::OsStr>)
        .collect();
    let out = stoneweather(&refs);
    assert!(
        out.status.success(),
        "stoneweather {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Parses one JSON value, naming the text when it is not one.
pub fn json(s: &str) -> serde_json::Value {
    serde_json::from_str(s.trim()).unwrap_or_else(|e| panic!("{e}: {s}"))
}

/// Reads a file of little-endian f64 values.
pub fn read_f64s(path: &Path) -> Vec<f64> {
    let bytes = std::fs::read(path).unwrap();
    bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

/// An axis-aligned box from `lo` to `hi` with each face cut into a grid of
/// `n` cells along each axis (two triangles a cell, outward facing), so that
/// per-vertex maps have vertices to live on.
pub fn box_mesh(lo: glam::DVec3, hi: glam::DVec3, n: [usize; 3]) -> stoneweather::mesh::Mesh {
    use glam::DVec3;
    use std::collections::BTreeMap;
    let mut positions: Vec<DVec3> = Vec::new();
    let mut ids: BTreeMap<[i64; 3], u32> = BTreeMap::new();
    let mut triangles = Vec::new();
    let mut vid = |p: DVec3, positions: &mut Vec<DVec3>| -> u32 {
        let key = [p.x, p.y, p.z].map(|c| (c * 1e9).round() as i64);
        *ids.entry(key).or_insert_with(|| {
            positions.push(p);
            positions.len() as u32 - 1
        })
    };
    for axis in 0..3 {
        let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in 0..2 {
            for i in 0..n[a] {
                for j in 0..n[b] {
                    let corner = |di: usize, dj: usize| {
                        let mut p = [0.0; 3];
                        p[axis] = if side == 1 { hi[axis] } else { lo[axis] };
                        p[a] = lo[a] + (hi[a] - lo[a]) * (i + di) as f64 / n[a] as f64;
                        p[b] = lo[b] + (hi[b] - lo[b]) * (j + dj) as f64 / n[b] as f64;
                        DVec3::from_array(p)
                    };
                    let q = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
                    let mut v = q.map(|p| vid(p, &mut positions));
                    // (a, b, axis) is right-handed: counter-clockwise seen from +axis.
                    if side == 0 {
                        v.reverse();
                    }
                    triangles.push([v[0], v[1], v[2]]);
                    triangles.push([v[0], v[2], v[3]]);
                }
            }
        }
    }
    stoneweather::mesh::Mesh::from_triangles(positions, triangles)
}

/// Writes a mesh as OBJ text.
pub fn write_obj(mesh: &stoneweather::mesh::Mesh, path: &Path) {
    let mut s = String::new();
    for p in &mesh.positions {
        s.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
    }
    for t in &mesh.triangles {
        s.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    std::fs::write(path, s).unwrap();
}
