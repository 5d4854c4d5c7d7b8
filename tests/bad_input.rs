//! Bad input through the command line, as a user meets it: a non-zero exit,
//! one message naming the file, the place and the problem, and never a panic.

mod common;

use common::*;
use std::path::Path;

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
        ("empty.obj", b"", &["file", "no triangles"]),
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
