//! `stoneweather render`: frames of a real mesh that OpenImageIO reads with
//! every layer, a preview Pillow opens, the same bytes whatever the thread
//! count, and refusals that leave nothing behind.

mod common;

use common::*;
use std::path::Path;
use std::process::Command;

/// `oiiotool --stats` of `path`: the channel names and, per channel, the
/// statistics named `Min`, `Max`, `NanCount`, `InfCount`.
struct Stats {
    channels: Vec<String>,
    rows: std::collections::BTreeMap<String, Vec<f64>>,
}

fn oiio_stats(path: &Path) -> Stats {
    let out = Command::new("oiiotool")
        .arg("-v")
        .arg("--info")
        .arg("--stats")
        .arg(path)
        .output()
        .expect("oiiotool runs (Debian openimageio-tools, scripts/install-test-tools.sh)");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "oiiotool: {text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let list = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("channel list:"))
        .unwrap_or_else(|| panic!("no channel list in {text}"));
    let channels = list
        .split(',')
        .map(|c| c.trim().split(' ').next().unwrap().to_string())
        .collect();
    let mut rows = std::collections::BTreeMap::new();
    for line in text.lines() {
        let Some(rest) = line.trim().strip_prefix("Stats ") else {
            continue;
        };
        let Some((name, values)) = rest.split_once(':') else {
            continue;
        };
        let nums: Vec<f64> = values
            .split_whitespace()
            .filter_map(|v| v.parse::<f64>().ok())
            .collect();
        rows.insert(name.to_string(), nums);
    }
    Stats { channels, rows }
}

fn render(mesh: &Path, out: &Path, threads: &str, extra: &[&str]) -> std::process::Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_stoneweather"));
    cmd.env("RAYON_NUM_THREADS", threads)
        .arg("render")
        .arg(mesh)
        .arg("-o")
        .arg(out)
        .args(extra);
    // Small frames, unless the case sets the flag itself.
    for pair in [
        ["--width", "40"],
        ["--height", "30"],
        ["--spp", "2"],
        ["--photons", "20000"],
    ] {
        if !extra.contains(&pair[0]) {
            cmd.args(pair);
        }
    }
    cmd.output().expect("the binary runs")
}

#[test]
fn bunny_frame_has_every_layer_for_openimageio() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bunny.exr");
    let bunny = shared_mesh("stanford-bunny.obj");
    let r = render(&bunny, &out, "2", &["--json"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let summary = json(&String::from_utf8_lossy(&r.stdout));
    assert!(summary["photons"].as_u64().unwrap() > 10_000, "{summary}");

    let s = oiio_stats(&out);
    let want = [
        "R",
        "G",
        "B",
        "A",
        "albedo.R",
        "albedo.G",
        "albedo.B",
        "depth.Z",
        "direct.R",
        "direct.G",
        "direct.B",
        "indirect.R",
        "indirect.G",
        "indirect.B",
        "normal.X",
        "normal.Y",
        "normal.Z",
        "variance.R",
        "variance.G",
        "variance.B",
    ];
    for w in want {
        assert!(
            s.channels.iter().any(|c| c == w),
            "{w} not in {:?}",
            s.channels
        );
    }
    let n = s.channels.len();
    for key in ["NanCount", "InfCount"] {
        assert_eq!(s.rows[key], vec![0.0; n], "{key}");
    }
    let (min, max) = (&s.rows["Min"], &s.rows["Max"]);
    for (i, c) in s.channels.iter().enumerate() {
        if c.starts_with("normal.") {
            assert!(
                min[i] >= -1.0 && max[i] <= 1.0,
                "{c}: {} .. {}",
                min[i],
                max[i]
            );
        } else {
            assert!(min[i] >= 0.0, "{c} has a negative value {}", min[i]);
        }
    }
    let idx = |name: &str| s.channels.iter().position(|c| c == name).unwrap();
    // The bunny is in view, lit, and nearer than a metre.
    assert_eq!(max[idx("A")], 1.0);
    assert!(max[idx("R")] > 0.2 && max[idx("indirect.G")] > 0.05);
    assert!(max[idx("depth.Z")] > 0.1 && max[idx("depth.Z")] < 2.0);

    // The preview beside it opens in Pillow at the frame's size.
    let png = dir.path().join("bunny.png");
    let v = json(&run_python(
        &tools_python(),
        &script("png_bands.py"),
        &[&png],
    ));
    assert_eq!(v["size"], serde_json::json!([40, 30]));
    assert_eq!(v["format"], "PNG");
}

#[test]
fn same_seed_gives_the_same_bytes_on_one_thread_or_two() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = shared_mesh("spot.obj");
    let (a, b, c) = (
        dir.path().join("a.exr"),
        dir.path().join("b.exr"),
        dir.path().join("c.exr"),
    );
    for (out, threads, seed) in [(&a, "1", "7"), (&b, "2", "7"), (&c, "2", "8")] {
        let r = render(&mesh, out, threads, &["--seed", seed]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    }
    let read = |p: &Path| std::fs::read(p).unwrap();
    assert_eq!(read(&a), read(&b));
    assert_ne!(read(&a), read(&c));
}

#[test]
fn refusals_name_the_problem_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let bunny = shared_mesh("stanford-bunny.obj");
    let missing_env = dir.path().join("sky.exr");
    let cases: [(&str, Vec<&str>, &str); 10] = [
        ("frame.png", vec![], "must be written as .exr"),
        ("frame.exr", vec!["--spp", "0"], "--spp 0: expected 1 to"),
        (
            "frame.exr",
            vec!["--photons", "60000000"],
            "--photons 60000000: expected 0 to",
        ),
        (
            "frame.exr",
            vec!["--roughness", "0.5"],
            "--roughness 0.5: expected",
        ),
        (
            "frame.exr",
            vec!["--light", "lamp:1,2"],
            "--light \"lamp:1,2\"",
        ),
        (
            "frame.exr",
            vec!["--camera", "0,0,1,0,0,0,0,1,0,200"],
            "field of view 200",
        ),
        (
            "frame.exr",
            vec!["--env", missing_env.to_str().unwrap()],
            "sky.exr",
        ),
        (
            "frame.exr",
            vec!["--ground", "0.5,1.5,0.5"],
            "--ground \"0.5,1.5,0.5\": expected an albedo from 0 to 1",
        ),
        (
            "frame.exr",
            vec!["--ggx-alpha", "1.5"],
            "--ggx-alpha 1.5: expected a GGX roughness from 0",
        ),
        (
            "frame.exr",
            vec!["--majorant-cells", "0"],
            "--majorant-cells 0: expected 1 to 256",
        ),
    ];
    for (name, extra, message) in cases {
        let out = dir.path().join(name);
        let r = render(&bunny, &out, "2", &extra);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{extra:?}: {err}");
        assert!(err.contains(message), "{extra:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(
            !out.exists() && !out.with_extension("png").exists(),
            "{extra:?} wrote {name}"
        );
    }
}

#[test]
fn bunny_weather_folder_renders_its_grids_for_openimageio() {
    // A weather run's folder renders with its weathered surface and the
    // products its grids hold; the same folder without the grids renders
    // the fresh stone in the weathered shape: the soot and salt the
    // simulation made are what darken the frame.
    let dir = tempfile::tempdir().unwrap();
    let weathered = dir.path().join("weathered");
    stoneweather_ok(&[
        "weather",
        shared_mesh("stanford-bunny.obj").to_str().unwrap(),
        "-o",
        weathered.to_str().unwrap(),
        "--slabs",
        "60",
        "--resolution",
        "4",
        "--environment",
        "industrial",
        "--intensity",
        "50",
        "--years",
        "20",
        "--outputs",
        "vdb,ply",
    ]);
    let bare = dir.path().join("bare");
    std::fs::create_dir(&bare).unwrap();
    for f in ["report.json", "weathered.ply"] {
        std::fs::copy(weathered.join(f), bare.join(f)).unwrap();
    }
    let (with, without) = (dir.path().join("with.exr"), dir.path().join("without.exr"));
    for (input, out) in [(&weathered, &with), (&bare, &without)] {
        let r = render(input, out, "2", &[]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    }
    let s = oiio_stats(&with);
    assert_eq!(s.channels.len(), 20, "{:?}", s.channels);
    let n = s.channels.len();
    for key in ["NanCount", "InfCount"] {
        assert_eq!(s.rows[key], vec![0.0; n], "{key}");
    }
    for (i, c) in s.channels.iter().enumerate() {
        if !c.starts_with("normal.") {
            assert!(s.rows["Min"][i] >= 0.0, "{c}: {}", s.rows["Min"][i]);
        }
    }
    let fresh = oiio_stats(&without);
    assert_eq!(fresh.channels, s.channels);
    let avg = |st: &Stats, name: &str| {
        st.rows["Avg"][st.channels.iter().position(|c| c == name).unwrap()]
    };
    // Same shape, same view: the coverage is the same.
    assert!((avg(&s, "A") - avg(&fresh, "A")).abs() < 1e-6);
    // (At 20 years of intensity 50 the gypsum crusts spall again and again
    // and take their soot with them, while washed faces shed the insoluble
    // grains their calcite held: the beauty darkens by some 4 %, the albedo
    // by 9 %, the indirect light, which crosses more of the medium, by 13 %.)
    for (c, ratio) in [("albedo.G", 0.95), ("indirect.G", 0.9), ("G", 0.97)] {
        eprintln!(
            "{c}: {} weathered against {} fresh",
            avg(&s, c),
            avg(&fresh, c)
        );
        assert!(
            avg(&s, c) < ratio * avg(&fresh, c),
            "{c}: {} weathered against {} fresh",
            avg(&s, c),
            avg(&fresh, c)
        );
    }
}

#[test]
fn a_ground_plane_appears_under_the_stone() {
    // Spot on a grey ground under the default sun and sky: the ground fills
    // the lower part of the frame around the cow (alpha stays the stone's
    // coverage), and without it those pixels are the sky.
    let dir = tempfile::tempdir().unwrap();
    let cow = shared_mesh("spot.obj");
    let (with, without) = (dir.path().join("with.exr"), dir.path().join("without.exr"));
    for (out, extra) in [(&with, vec!["--ground", "0.5"]), (&without, vec![])] {
        let r = render(&cow, out, "2", &extra);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    }
    let (a, b) = (oiio_stats(&with), oiio_stats(&without));
    let avg =
        |s: &Stats, name: &str| s.rows["Avg"][s.channels.iter().position(|c| c == name).unwrap()];
    assert!((avg(&a, "A") - avg(&b, "A")).abs() < 1e-6);
    // The sky's green is 0.12; a grey ground lit by the sun is brighter.
    assert!(
        avg(&a, "G") > 1.5 * avg(&b, "G"),
        "{} against {}",
        avg(&a, "G"),
        avg(&b, "G")
    );
}

#[test]
fn a_usd_stage_renders_through_its_camera() {
    // A unit cube at the origin and a camera 5 m out on +x turned to look
    // at it (rotateY 90° takes the camera's -Z to -X): through the stage's
    // camera the centre pixel sees the cube's +x face 4.5 m away; the
    // default view, from the front right, sees it from elsewhere.
    let dir = tempfile::tempdir().unwrap();
    let stage = dir.path().join("cube.usda");
    std::fs::write(
        &stage,
        r#"#usda 1.0
(
    metersPerUnit = 1
    upAxis = "Y"
)

def Mesh "Cube"
{
    int[] faceVertexCounts = [4, 4, 4, 4, 4, 4]
    int[] faceVertexIndices = [0, 1, 3, 2, 4, 6, 7, 5, 0, 4, 5, 1, 2, 3, 7, 6, 0, 2, 6, 4, 1, 5, 7, 3]
    point3f[] points = [(-0.5, -0.5, -0.5), (0.5, -0.5, -0.5), (-0.5, 0.5, -0.5), (0.5, 0.5, -0.5), (-0.5, -0.5, 0.5), (0.5, -0.5, 0.5), (-0.5, 0.5, 0.5), (0.5, 0.5, 0.5)]
}

def Camera "Side"
{
    float focalLength = 50
    float verticalAperture = 15.2908
    float horizontalAperture = 20.955
    double3 xformOp:translate = (5, 0, 0)
    float3 xformOp:rotateXYZ = (0, 90, 0)
    uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateXYZ"]
}
"#,
    )
    .unwrap();
    let centre = |path: &Path| {
        json(&run_python(
            &tools_python(),
            &script("exr_pixel.py"),
            &[&path, &"20", &"15"],
        ))
    };
    let through = dir.path().join("through.exr");
    let r = render(&stage, &through, "2", &["--photons", "0"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let px = centre(&through);
    assert_eq!(px["A"], 1.0, "{px}");
    let depth = px["depth.Z"].as_f64().unwrap();
    assert!((depth - 4.5).abs() < 0.01, "{px}");
    assert!(px["normal.X"].as_f64().unwrap() > 0.99, "{px}");
    // Naming the camera gives the same frame; a wrong name is refused with
    // the cameras the stage has.
    let named = dir.path().join("named.exr");
    let r = render(
        &stage,
        &named,
        "2",
        &["--photons", "0", "--camera-prim", "/Side"],
    );
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(
        std::fs::read(&through).unwrap(),
        std::fs::read(&named).unwrap()
    );
    let wrong = dir.path().join("wrong.exr");
    let r = render(&stage, &wrong, "2", &["--camera-prim", "/Front"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(
        err.contains("no Camera prim /Front") && err.contains("/Side"),
        "{err}"
    );
    assert!(!wrong.exists());
    // The default view of a mesh without a camera looks from elsewhere.
    let obj = dir.path().join("cube.obj");
    write_obj(&stoneweather::io::read_mesh(&stage).unwrap(), &obj);
    let framed = dir.path().join("framed.exr");
    let r = render(&obj, &framed, "2", &["--photons", "0"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let px = centre(&framed);
    assert!((px["depth.Z"].as_f64().unwrap() - 4.5).abs() > 0.1, "{px}");
}

/// Ctrl-C during a render stops it before anything is written: exit status
/// 130, one line saying so, and no frame, preview or temporary file left.
#[test]
fn ctrl_c_leaves_no_partial_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frame.exr");
    let mut child = Command::new(env!("CARGO_BIN_EXE_stoneweather"))
        .env("RAYON_NUM_THREADS", "2")
        .arg("render")
        .arg(shared_mesh("stanford-bunny.obj"))
        .arg("-o")
        .arg(&out)
        .args(["--width", "320", "--height", "240", "--spp", "256"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    std::thread::sleep(std::time::Duration::from_millis(2500));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the render ended before the signal"
    );
    let pid = child.id().to_string();
    let kill = Command::new("kill").args(["-INT", &pid]).status().unwrap();
    assert!(kill.success());
    let r = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}
