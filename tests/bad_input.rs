//! Bad input through the command line, as a user meets it: a non-zero exit,
//! one message naming the file, the place and the problem, and never a panic.

mod common;

use common::*;
use std::ffi::OsStr;
use std::path::Path;
use std::time::{Duration, Instant};

/// Writes `bytes` to DIR/NAME, runs `inspect` on it, and returns stderr after
/// checking the exit status and that the message names the file.
fn refused(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    let out = stoneweather(&[&"inspect", &path]);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "{name}: accepted, stdout {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(
        out.status.code(),
        Some(1),
        "{name}: exit code (a panic exits 101)"
    );
    assert!(!err.contains("panicked"), "{name}: {err}");
    assert!(
        err.contains(&path.display().to_string()),
        "{name}: message does not name the file: {err}"
    );
    assert_eq!(
        err.trim().lines().count(),
        1,
        "{name}: one message, got {err}"
    );
    err
}

fn expect(err: &str, parts: &[&str]) {
    for p in parts {
        assert!(
            err.to_lowercase().contains(&p.to_lowercase()),
            "expected {p:?} in {err}"
        );
    }
}

#[test]
fn missing_file_and_unknown_extension() {
    let dir = tempfile::tempdir().unwrap();
    let out = stoneweather(&[&"inspect", &dir.path().join("nothing.obj")]);
    assert_eq!(out.status.code(), Some(1));
    expect(
        &String::from_utf8_lossy(&out.stderr),
        &["nothing.obj", "cannot read"],
    );
    let err = refused(dir.path(), "mesh.stl", b"solid x\n");
    expect(&err, &["unknown mesh extension"]);
}

#[test]
fn obj_problems_name_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &[u8], &[&str]); 5] = [
        (
            "range.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n",
            &["line 4", "vertex 7"],
        ),
        (
            "nan.obj",
            b"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n",
            &["line 2", "not finite"],
        ),
        (
            "inf.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 -inf 0\nf 1 2 3\n",
            &["line 3", "not finite"],
        ),
        ("empty.obj", b"", &["empty.obj: the mesh has no triangles"]),
        (
            "truncated.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nv 1 2",
            &["line 5"],
        ),
    ];
    for (name, bytes, parts) in cases {
        expect(&refused(dir.path(), name, bytes), parts);
    }
}

#[test]
fn ply_problems() {
    let dir = tempfile::tempdir().unwrap();
    let huge = b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    expect(&refused(dir.path(), "huge.ply", huge), &["vertex"]);
    let unknown = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float128 x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
    expect(&refused(dir.path(), "unknown.ply", unknown), &["float128"]);
    let range = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n";
    expect(&refused(dir.path(), "range.ply", range), &["9"]);
    let mut truncated = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
    truncated.extend_from_slice(&[0u8; 20]);
    expect(&refused(dir.path(), "truncated.ply", &truncated), &["byte"]);
}

#[test]
fn gltf_problems() {
    let dir = tempfile::tempdir().unwrap();
    let missing = br#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"gone.bin"}],
      "bufferViews":[{"buffer":0,"byteLength":36}],
      "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],
      "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0}"#;
    expect(&refused(dir.path(), "missing.gltf", missing), &["gone.bin"]);
    expect(
        &refused(dir.path(), "garbage.glb", b"glTF\x02\x00\x00\x00\xff\xff"),
        &["garbage.glb"],
    );
}

#[test]
fn usd_problems() {
    let dir = tempfile::tempdir().unwrap();
    let no_mesh = b"#usda 1.0\n(\n    upAxis = \"Y\"\n)\n\ndef Xform \"World\"\n{\n}\n";
    expect(
        &refused(dir.path(), "empty-stage.usda", no_mesh),
        &["no UsdGeomMesh"],
    );
    expect(
        &refused(
            dir.path(),
            "broken.usda",
            b"#usda 1.0\ndef Mesh \"M\" {\n  point3f[] points = [(0,0,0),\n",
        ),
        &["broken.usda"],
    );
    expect(
        &refused(
            dir.path(),
            "broken.usdc",
            b"PXR-USDC\x00\x00\x00\x00\x00\x00\x00\x00",
        ),
        &["broken.usdc"],
    );
}

/// An output that is the input, under its own name or through a link, is
/// refused before any work, with one line, and the input keeps its bytes;
/// `weather` refuses a folder whose outputs would replace its input mesh.
#[test]
fn an_output_that_is_the_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("tp.obj");
    let text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    std::fs::write(&mesh, text).unwrap();
    let alias = dir.path().join("alias.vdb");
    std::os::unix::fs::symlink(&mesh, &alias).unwrap();
    let weather_dir = dir.path().join("w");
    std::fs::create_dir(&weather_dir).unwrap();
    let again = weather_dir.join("weathered.obj");
    std::fs::write(&again, text).unwrap();
    let cases: [Vec<&dyn AsRef<std::ffi::OsStr>>; 4] = [
        vec![&"voxelize", &mesh, &"-o", &mesh],
        vec![&"voxelize", &mesh, &"-o", &alias],
        vec![&"slabs", &mesh, &"-o", &mesh],
        vec![&"weather", &again, &"-o", &weather_dir, &"--slabs", &"8"],
    ];
    for args in cases {
        let out = stoneweather(&args);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains("is the input") && !err.contains("panicked"),
            "{err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
    assert_eq!(std::fs::read(&mesh).unwrap(), text);
    assert_eq!(std::fs::read(&again).unwrap(), text);
    assert!(!weather_dir.join("report.json").exists());
    // A file where weather's output folder should be, refused at once.
    let out = stoneweather(&[&"weather", &mesh, &"-o", &again, &"--slabs", &"8"]);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("not a folder"), "{err}");
    assert_eq!(std::fs::read(&again).unwrap(), text);
}

/// Outputs refused before any work: `-` (which would be a file named "-"),
/// a device, a file in a folder that does not exist; and a log filter that
/// names no level. Each one line, exit 1, nothing written.
#[test]
fn outputs_and_log_filters_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("tp.obj");
    let text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    std::fs::write(&mesh, text).unwrap();
    let missing = dir.path().join("no").join("such").join("out.vdb");
    let missing_exr = dir.path().join("no").join("frame.exr");
    let cases: [(Vec<&dyn AsRef<std::ffi::OsStr>>, &str); 5] = [
        (vec![&"voxelize", &mesh, &"-o", &"-"], "not standard output"),
        (
            vec![&"voxelize", &mesh, &"-o", &"/dev/null"],
            "a device, pipe or socket",
        ),
        (vec![&"voxelize", &mesh, &"-o", &missing], "does not exist"),
        (
            vec![&"render", &mesh, &"-o", &missing_exr],
            "does not exist",
        ),
        (vec![&"weather", &mesh, &"-o", &"-"], "not standard output"),
    ];
    for (args, want) in cases {
        let out = stoneweather(&args);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains(want) && !err.contains("panicked"),
            "{want}: {err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
    assert!(!dir.path().join("-").exists() && !Path::new("-").exists());
    // A job too large for its voxels, refused before the cage is built.
    let big = dir.path().join("big");
    let start = std::time::Instant::now();
    let out = stoneweather(&[
        &"weather",
        &mesh,
        &"-o",
        &big,
        &"--slabs",
        &"3000",
        &"--resolution",
        &"64",
    ]);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("voxels, more than"), "{err}");
    assert!(
        start.elapsed().as_secs_f64() < 2.0,
        "refused after {:?}",
        start.elapsed()
    );
    assert!(!big.exists());
    assert!(!dir.path().join("no").exists());
    // The same refusal with --coverage (whose first cage has the slabs
    // asked for), and a job over --max-memory: before the cage, by name.
    for (extra, says) in [
        (
            &["--slabs", "3000", "--resolution", "64", "--coverage", "0.9"][..],
            "voxels, more than",
        ),
        (
            &["--slabs", "300", "--resolution", "32", "--max-memory", "1"][..],
            "more than the 1.0 GiB --max-memory",
        ),
        // 1.2 million voxels: 1.3 GiB under the explicit step, 1.9 GiB with
        // the implicit solvers' vectors.
        (
            &[
                "--slabs",
                "300",
                "--resolution",
                "16",
                "--max-memory",
                "1.5",
                "--stepping",
                "implicit",
            ][..],
            "need about 1.9 GiB of memory with --stepping implicit, more than the 1.5 GiB --max-memory",
        ),
        (&["--max-memory", "0"][..], "--max-memory"),
    ] {
        let start = std::time::Instant::now();
        let out = stoneweather(
            &[
                &[
                    &"weather" as &dyn AsRef<std::ffi::OsStr>,
                    &mesh,
                    &"-o",
                    &big,
                ][..],
                &extra
                    .iter()
                    .map(|a| a as &dyn AsRef<std::ffi::OsStr>)
                    .collect::<Vec<_>>()[..],
            ]
            .concat(),
        );
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(1), "{extra:?}: {err}");
        assert!(
            err.contains(says) && err.trim().lines().count() == 1,
            "{extra:?}: {err}"
        );
        assert!(
            start.elapsed().as_secs_f64() < 2.0,
            "{extra:?}: refused after {:?}",
            start.elapsed()
        );
        assert!(!big.exists());
    }
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_stoneweather"))
        .env("RUST_LOG", "nonsense")
        .args(["inspect"])
        .arg(&mesh)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("RUST_LOG \"nonsense\"") && err.contains("TARGET=LEVEL"),
        "{err}"
    );
    let fine = std::process::Command::new(env!("CARGO_BIN_EXE_stoneweather"))
        .env("RUST_LOG", "stoneweather=debug,warn")
        .args(["inspect"])
        .arg(&mesh)
        .output()
        .unwrap();
    assert!(
        fine.status.success(),
        "{}",
        String::from_utf8_lossy(&fine.stderr)
    );
}

/// A USD stage whose sublayer or reference lies outside its folder (`..`,
/// an absolute path) is refused naming the path; the same layer inside the
/// folder composes.
#[test]
fn usd_references_stay_in_the_stage_folder() {
    let dir = tempfile::tempdir().unwrap();
    let asset = dir.path().join("asset");
    std::fs::create_dir(&asset).unwrap();
    let mesh = "#usda 1.0\ndef Mesh \"m\" {\n  int[] faceVertexCounts = [3]\n  int[] faceVertexIndices = [0, 1, 2]\n  point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]\n}\n";
    std::fs::write(dir.path().join("outside.usda"), mesh).unwrap();
    std::fs::write(asset.join("inside.usda"), mesh).unwrap();
    let outside_abs = dir.path().join("outside.usda");
    let cases = [
        (
            "sub.usda",
            "(\n  subLayers = [@../outside.usda@]\n)\n".to_string(),
            "outside.usda",
        ),
        (
            "ref.usda",
            format!(
                "def \"a\" (\n  references = @{}@</m>\n) {{\n}}\n",
                outside_abs.display()
            ),
            "outside.usda",
        ),
    ];
    for (name, body, named) in cases {
        let path = asset.join(name);
        std::fs::write(&path, format!("#usda 1.0\n{body}")).unwrap();
        let out = stoneweather(&[&"inspect", &path]);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(1), "{name}: {err}");
        assert!(
            err.contains("outside the stage's folder") && err.contains(named),
            "{name}: {err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
    let ok = asset.join("ok.usda");
    std::fs::write(&ok, "#usda 1.0\n(\n  subLayers = [@inside.usda@]\n)\n").unwrap();
    let out = stoneweather(&[&"inspect", &ok]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A glTF buffer that points outside the file's folder (`..`, an absolute
/// path) is refused naming the buffer; nothing outside is read.
#[test]
fn gltf_buffers_stay_in_the_asset_folder() {
    let dir = tempfile::tempdir().unwrap();
    let asset = dir.path().join("asset");
    std::fs::create_dir(&asset).unwrap();
    std::fs::write(dir.path().join("secret.bin"), [0u8; 36]).unwrap();
    for uri in ["../secret.bin", "/etc/hostname"] {
        let json = format!(
            r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"uri":"{uri}","byteLength":36}}],"meshes":[]}}"#
        );
        let err = refused(&asset, "escape.gltf", json.as_bytes());
        expect(&err, &[uri, "buffer 0"]);
        assert!(err.contains("outside") || err.contains("absolute"), "{err}");
    }
}

/// `--allow-path DIR` lets an asset's references reach DIR as well as the
/// asset's own folder, for USD layers and glTF buffers alike; without it the
/// same files are refused, and a folder that does not exist is refused by
/// name before anything is read.
#[test]
fn allow_path_lets_references_reach_another_folder() {
    let dir = tempfile::tempdir().unwrap();
    let (asset, shared) = (dir.path().join("asset"), dir.path().join("shared"));
    std::fs::create_dir(&asset).unwrap();
    std::fs::create_dir(&shared).unwrap();
    let mesh = "#usda 1.0\ndef Mesh \"m\" {\n  int[] faceVertexCounts = [3]\n  int[] faceVertexIndices = [0, 1, 2]\n  point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]\n}\n";
    std::fs::write(shared.join("lib.usda"), mesh).unwrap();
    let stage = asset.join("stage.usda");
    std::fs::write(
        &stage,
        "#usda 1.0\n(\n  subLayers = [@../shared/lib.usda@]\n)\n",
    )
    .unwrap();
    let positions: Vec<u8> = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    std::fs::write(shared.join("tri.bin"), &positions).unwrap();
    let gltf = asset.join("tri.gltf");
    std::fs::write(
        &gltf,
        r#"{"asset":{"version":"2.0"},"buffers":[{"uri":"../shared/tri.bin","byteLength":36}],
        "bufferViews":[{"buffer":0,"byteLength":36}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0}"#,
    )
    .unwrap();
    for file in [&stage, &gltf] {
        let out = stoneweather(&[&"inspect", file]);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains("outside") && err.contains("--allow-path"),
            "{err}"
        );
        let out = stoneweather(&[&"--allow-path", &shared, &"inspect", file]);
        assert!(
            out.status.success(),
            "{}: {}",
            file.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        let report = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(report.contains("triangles"), "{report}");
    }
    let missing = dir.path().join("missing");
    let out = stoneweather(&[&"inspect", &gltf, &"--allow-path", &missing]);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--allow-path") && err.contains("missing"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

/// Runs `stoneweather ARGS` and checks a refusal as the house writes it:
/// exit status 1, one line on stderr holding each of `parts`, no run of
/// more than 8 digits (a number printed with every digit), and, where
/// `quick`, the refusal within 2 s (an argument refused before any work).
/// Returns the line.
fn one_refusal(args: &[&dyn AsRef<OsStr>], parts: &[&str], quick: bool) -> String {
    let start = Instant::now();
    let out = stoneweather(args);
    let took = start.elapsed();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let shown: Vec<String> = args
        .iter()
        .map(|a| a.as_ref().to_string_lossy().into_owned())
        .collect();
    assert_eq!(out.status.code(), Some(1), "{shown:?}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{shown:?}: one line: {err}");
    for p in parts {
        assert!(err.contains(p), "{shown:?}: expected {p:?} in {err}");
    }
    let longest = err
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(
        longest <= 8,
        "{shown:?}: a number of {longest} digits: {err}"
    );
    if quick {
        assert!(
            took < Duration::from_secs(2),
            "{shown:?}: refused after {took:?}"
        );
    }
    err
}

/// Numbers in messages are short: no 300 digits for 1e300, no seventeen
/// for a computed length, whether an option or a file gives them.
#[test]
fn numbers_in_messages_are_short() {
    let dir = tempfile::tempdir().unwrap();
    let teapot = shared_mesh("teapot.obj");
    let out = dir.path().join("out");
    let vdb = dir.path().join("v.vdb");
    one_refusal(
        &[&"weather", &teapot, &"-o", &out, &"--years", &"1e300"],
        &["--years 1e300: expected a number of years from 0 to 100000"],
        true,
    );
    one_refusal(
        &[
            &"voxelize",
            &teapot,
            &"-o",
            &vdb,
            &"--voxel-size",
            &"1e-300",
        ],
        &["teapot.obj: ", "at voxel size 1e-300 m"],
        true,
    );
    one_refusal(
        &[&"voxelize", &teapot, &"-o", &vdb, &"--half-width", &"100"],
        &[
            "teapot.obj: voxel size 0.0251328 m with a band of 100 voxels each side",
            "at most 4e9",
        ],
        true,
    );
    one_refusal(
        &[&"weather", &teapot, &"-o", &out, &"--intensity", &"1e300"],
        &["--intensity 1e300: expected a positive number up to 1e6"],
        true,
    );
    // A stage's number, and a file's vertex, come back short too.
    let stage = dir.path().join("far.usda");
    std::fs::write(
        &stage,
        "#usda 1.0\n(\n    metersPerUnit = -1e300\n)\ndef Mesh \"m\" {\n  int[] faceVertexCounts = [3]\n  int[] faceVertexIndices = [0, 1, 2]\n  point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]\n}\n",
    )
    .unwrap();
    one_refusal(
        &[&"inspect", &stage],
        &["far.usda: metersPerUnit is -1e300, expected a positive number"],
        true,
    );
    let obj = dir.path().join("inf.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1e999 0.5 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    one_refusal(
        &[&"inspect", &obj],
        &["inf.obj: line 2: vertex position (inf, 0.5, 0) is not finite"],
        true,
    );
    assert!(!out.exists() && !vdb.exists());
}

/// A problem of the whole file reads `PATH: PROBLEM`, with no made-up
/// place between them; a problem at a place still names it.
#[test]
fn whole_file_problems_name_no_place() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &[u8], &str); 4] = [
        (
            "faces.obj",
            b"v 0 0 0\nv 1 0 0\n",
            "faces.obj: the mesh has no triangles",
        ),
        (
            "points.ply",
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n",
            "points.ply: unsupported: no face",
        ),
        (
            "xform.usda",
            b"#usda 1.0\ndef Xform \"W\"\n{\n}\n",
            "xform.usda: no UsdGeomMesh prim",
        ),
        (
            "line.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
            "line.obj: line 4: ",
        ),
    ];
    for (name, bytes, want) in cases {
        let err = refused(dir.path(), name, bytes);
        assert!(err.contains(want), "{name}: expected {want:?} in {err}");
        assert!(!err.contains(": file:"), "{name}: {err}");
    }
}

/// A value of the wrong kind in a USD stage is named by its number or its
/// type, never by the reader's debug form (`Double(0.0)`).
#[test]
fn usd_values_are_named_by_number_or_type() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = "def Mesh \"m\" {\n  int[] faceVertexCounts = [3]\n  int[] faceVertexIndices = [0, 1, 2]\n  point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]\n}\n";
    for (name, meta, want) in [
        (
            "zero.usda",
            "metersPerUnit = 0",
            "zero.usda: metersPerUnit is 0, expected a positive number",
        ),
        (
            "nan.usda",
            "metersPerUnit = nan",
            "nan.usda: metersPerUnit is NaN, expected a positive number",
        ),
    ] {
        let text = format!("#usda 1.0\n(\n    {meta}\n)\n{mesh}");
        let err = refused(dir.path(), name, text.as_bytes());
        assert!(err.contains(want), "{name}: expected {want:?} in {err}");
        assert!(!err.contains("Double("), "{name}: {err}");
    }
}

/// `--resolution` and `--normal-resolution` take 2 to 256 voxels per slab
/// axis in every subcommand that has them, refused as the arguments are
/// read; the voxels of the slabs asked for are a message of their own,
/// with the count, before the cage.
#[test]
fn resolutions_have_one_range_everywhere() {
    let dir = tempfile::tempdir().unwrap();
    let teapot = shared_mesh("teapot.obj");
    let cage = dir.path().join("cage.obj");
    let out = dir.path().join("out");
    for command in ["slabs", "weather"] {
        let output: &dyn AsRef<OsStr> = if command == "slabs" { &cage } else { &out };
        for flag in ["--resolution", "--normal-resolution"] {
            for value in ["1", "257", "1024"] {
                one_refusal(
                    &[&command, &teapot, &"-o", output, &flag, &value],
                    &[&format!(
                        "{flag} {value}: expected 2 to 256 voxels per slab axis"
                    )],
                    true,
                );
            }
        }
    }
    one_refusal(
        &[
            &"slabs",
            &teapot,
            &"-o",
            &cage,
            &"--slabs",
            &"3000",
            &"--resolution",
            &"64",
        ],
        &["--slabs 3000 at --resolution 64: 786,432,000 voxels, more than 500,000,000"],
        true,
    );
    assert!(!cage.exists() && !out.exists());
}

/// `--slabs`, `--max-slabs`, `--depth`, `--margin`, `--slab-size` and
/// `--half-width` are refused naming the option the user gave, with the
/// range it takes.
#[test]
fn cage_and_band_options_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let teapot = shared_mesh("teapot.obj");
    let cage = dir.path().join("cage.obj");
    let out = dir.path().join("out");
    let vdb = dir.path().join("v.vdb");
    for value in ["0", "200001"] {
        let want = format!("--slabs {value}: expected 1 to 200000 slabs");
        one_refusal(
            &[&"slabs", &teapot, &"-o", &cage, &"--slabs", &value],
            &[&want],
            true,
        );
        one_refusal(
            &[&"weather", &teapot, &"-o", &out, &"--slabs", &value],
            &[&want],
            true,
        );
    }
    one_refusal(
        &[&"slabs", &teapot, &"-o", &cage, &"--slab-size", &"0.001"],
        &["teapot.obj: --slab-size 0.001 m: too fine for this mesh, over the 200000 slabs"],
        true,
    );
    for flag in ["--depth", "--margin"] {
        let want = format!(
            "teapot.obj: {flag} 1e9 m: more than half the bounding-box diagonal; at most 4.1024 m (50%)"
        );
        one_refusal(
            &[&"slabs", &teapot, &"-o", &cage, &flag, &"1e9"],
            &[&want],
            true,
        );
    }
    for value in ["0.5", "1e9"] {
        one_refusal(
            &[&"voxelize", &teapot, &"-o", &vdb, &"--half-width", &value],
            &[&format!("--half-width {value}: expected 1 to 256 voxels")],
            true,
        );
    }
    // --max-slabs: at least 1, and at least --slabs, where the tries start.
    one_refusal(
        &[
            &"slabs",
            &teapot,
            &"-o",
            &cage,
            &"--coverage",
            &"0.9999",
            &"--max-slabs",
            &"0",
        ],
        &["--max-slabs 0: expected 1 to 200000 slabs"],
        true,
    );
    one_refusal(
        &[
            &"slabs",
            &teapot,
            &"-o",
            &cage,
            &"--coverage",
            &"0.9999",
            &"--slabs",
            &"500",
            &"--max-slabs",
            &"100",
        ],
        &["--max-slabs 100: expected at least --slabs 500"],
        true,
    );
    assert!(!cage.exists() && !out.exists() && !vdb.exists());
}

/// Files the fuzz targets found to panic inside the glTF and USD crates
/// (kept in the corpus): each is refused in one line naming the file, with
/// no panic message or backtrace on stderr.
#[test]
fn third_party_panics_are_one_line_refusals() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus");
    for (file, library) in [
        ("gltf/crash-gltf-json-primitive-index.gltf", "glTF"),
        ("usd/crash-openusd-token-index.usdc", "USD"),
    ] {
        let path = corpus.join(file);
        let out = stoneweather(&[&"inspect", &path]);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(1), "{file}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{file}: {err}");
        assert!(
            err.contains(&format!("the {library} library failed (panicked)"))
                && err.contains(path.file_name().unwrap().to_str().unwrap())
                && !err.contains("stack backtrace"),
            "{file}: {err}"
        );
    }
}
