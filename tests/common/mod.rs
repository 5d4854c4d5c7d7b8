//! Helpers shared by the integration tests: where the shared meshes and the
//! independent tools are, and how to run the binary.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `../shared/meshes/NAME`, the real meshes nobody here made.
pub fn shared_mesh(name: &str) -> PathBuf {
    let p = repo().join("../shared/meshes").join(name);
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

/// Reads a file of little-endian f64 values.
pub fn read_f64s(path: &Path) -> Vec<f64> {
    let bytes = std::fs::read(path).unwrap();
    bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}
