//! `stoneweather weather` end to end: outputs, determinism across thread
//! counts, checkpoints, bad input, the report's schema.

mod common;

use common::*;
use glam::DVec3;
use std::path::{Path, PathBuf};
use std::process::Command;

fn mesh_file(dir: &Path) -> PathBuf {
    let path = dir.join("slab.obj");
    write_obj(
        &box_mesh(DVec3::ZERO, DVec3::new(0.2, 0.3, 0.1), [4, 6, 2]),
        &path,
    );
    path
}

fn weather(mesh: &Path, out: &Path, threads: &str, extra: &[&str]) -> std::process::Output {
    weather_at("4", mesh, out, threads, extra)
}

/// [`weather`] at `--resolution res`.
fn weather_at(
    res: &str,
    mesh: &Path,
    out: &Path,
    threads: &str,
    extra: &[&str],
) -> std::process::Output {
    let mut cmd = weather_command(res, mesh, out, threads, "200");
    cmd.args(extra);
    cmd.output().unwrap()
}

/// `stoneweather weather` on the 24-slab cage of `mesh` at `--resolution
/// res` on `threads` threads, industrial at `--intensity intensity`, rain
/// from 30° off the vertical.
fn weather_command(res: &str, mesh: &Path, out: &Path, threads: &str, intensity: &str) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_stoneweather"));
    cmd.env("RAYON_NUM_THREADS", threads)
        .arg("weather")
        .arg(mesh)
        .arg("-o")
        .arg(out)
        .args(["--slabs", "24", "--resolution", res])
        .args(["--environment", "industrial", "--intensity", intensity])
        .args(["--rain-dir", "0,-0.5,-0.866"]);
    cmd
}

fn ok(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn writes_the_report_and_the_grids_the_same_on_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = mesh_file(dir.path());
    let (a, b) = (dir.path().join("one"), dir.path().join("two"));
    let first = weather(&mesh, &a, "1", &["--years", "6", "--json"]);
    ok(&first);
    // A box is covered whole, so nothing warns of surface left unweathered.
    let err = String::from_utf8_lossy(&first.stderr);
    assert!(!err.contains("outside every slab"), "{err}");
    ok(&weather(&mesh, &b, "2", &["--years", "6"]));
    let va = std::fs::read(a.join("weathered.vdb")).unwrap();
    let vb = std::fs::read(b.join("weathered.vdb")).unwrap();
    assert!(va == vb, "weathered.vdb differs between 1 and 2 threads");
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("report.json")).unwrap()).unwrap();
    for key in [
        "input",
        "stone",
        "years",
        "seed",
        "slabs",
        "cage_coverage",
        "voxels",
        "stage_seconds",
        "mass_balance",
        "eroded_volume",
    ] {
        assert!(report.get(key).is_some(), "report.json lacks {key}");
    }
    assert!(report["eroded_volume"].as_f64().unwrap() > 0.0);
    let covered = report["cage_coverage"].as_f64().unwrap();
    assert!((1.0 - 1e-4..=1.0).contains(&covered), "{covered}");
    // Erosion on: solid + dissolved + crust + removed balances.
    for (name, err) in report["mass_balance"].as_object().unwrap() {
        assert!(err.as_f64().unwrap() < 1e-9, "{name}: {err}");
    }
    // The grids, read back by OpenVDB itself.
    let text = run_python(
        &debian_python(),
        &script("vdb_report.py"),
        &[&a.join("weathered.vdb")],
    );
    let vdb: serde_json::Value = serde_json::from_str(&text).unwrap();
    let names: Vec<&str> = vdb["grids"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["name"].as_str().unwrap())
        .collect();
    for n in ["density", "calcite", "dolomite", "moisture", "decay"] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    let density = vdb["grids"]
        .as_array()
        .unwrap()
        .iter()
        .find(|g| g["name"] == "density")
        .unwrap();
    let active = density["active_voxels"].as_u64().unwrap();
    assert!(active > 200, "{active}");
    assert!(density["max"].as_f64().unwrap() <= 1.0 && density["min"].as_f64().unwrap() > 0.0);
    // The report matches its schema (independent validator).
    run_python(
        &tools_python(),
        &script("validate_json.py"),
        &[
            &repo().join("schemas/weather-report.schema.json"),
            &a.join("report.json"),
        ],
    );
}

#[test]
fn resuming_a_checkpoint_gives_the_uninterrupted_result() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = mesh_file(dir.path());
    let (whole, half, rest) = (
        dir.path().join("whole"),
        dir.path().join("half"),
        dir.path().join("rest"),
    );
    ok(&weather(&mesh, &whole, "2", &["--years", "4"]));
    ok(&weather(
        &mesh,
        &half,
        "2",
        &["--years", "2", "--checkpoint"],
    ));
    let ck = half.join("checkpoint.swck");
    ok(&weather(
        &mesh,
        &rest,
        "1",
        &["--years", "4", "--resume", ck.to_str().unwrap()],
    ));
    let a = std::fs::read(whole.join("weathered.vdb")).unwrap();
    let b = std::fs::read(rest.join("weathered.vdb")).unwrap();
    assert!(a == b, "resumed run differs from the uninterrupted one");
    // A checkpoint of another seed is refused with a message naming it.
    let other = weather(
        &mesh,
        &dir.path().join("x"),
        "1",
        &[
            "--years",
            "4",
            "--seed",
            "4",
            "--resume",
            ck.to_str().unwrap(),
        ],
    );
    refused_resume(
        other,
        "checkpoint.swck: the checkpoint was made with --seed 1; this run has --seed 4",
    );
    // Another --intensity and --rain-dir: both named, each with both values.
    // Both are refused from the checkpoint's header, before the setup.
    let resume = |extra: &[&str]| {
        let start = std::time::Instant::now();
        let out = Command::new(env!("CARGO_BIN_EXE_stoneweather"))
            .arg("weather")
            .arg(&mesh)
            .arg("-o")
            .arg(dir.path().join("y"))
            .args([
                "--slabs",
                "24",
                "--resolution",
                "4",
                "--environment",
                "industrial",
            ])
            .args(["--resume", ck.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap();
        assert!(
            start.elapsed().as_secs_f64() < 2.0,
            "refused after {:?}",
            start.elapsed()
        );
        out
    };
    refused_resume(
        resume(&["--years", "4", "--intensity", "300", "--rain-dir", "1,0,0"]),
        "the checkpoint was made with --intensity 200 and --rain-dir 0,-0.5,-0.866; \
         this run has --intensity 300 and --rain-dir 1,0,0",
    );
    // A checkpoint past the years asked is told in simulated years.
    let past = resume(&[
        "--years",
        "1",
        "--intensity",
        "200",
        "--rain-dir",
        "0,-0.5,-0.866",
    ]);
    let err = refused_resume(
        past,
        "the checkpoint is at 2 simulated years, past --years 1",
    );
    assert!(!err.contains("step"), "{err}");
}

/// Checks a refused `--resume`: exit status 1, one line holding `want`.
fn refused_resume(out: std::process::Output, want: &str) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("--resume ") && err.contains(want),
        "{want:?} in {err}"
    );
    err
}

/// SIGTERM in the middle of a run with `--checkpoint-every 1` leaves a
/// checkpoint (and exit status 130, and no report); resuming from it gives the
/// same bytes as the run that was never stopped.
#[test]
fn sigterm_keeps_a_checkpoint_that_resumes_to_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = mesh_file(dir.path());
    let (whole, part) = (dir.path().join("whole"), dir.path().join("part"));
    let years = ["--years", "600", "--outputs", "vdb"];
    ok(&weather(&mesh, &whole, "2", &years));
    let mut cmd = weather_command("4", &mesh, &part, "2", "200");
    cmd.args(years)
        .args(["--checkpoint-every", "1"])
        .stderr(std::process::Stdio::piped());
    let mut child = cmd.spawn().unwrap();
    let ck = part.join("checkpoint.swck");
    let start = std::time::Instant::now();
    while !ck.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its first checkpoint"
        );
        assert!(start.elapsed().as_secs() < 120, "no checkpoint after 120 s");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    let r = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert!(!part.join("report.json").exists() && !part.join("weathered.vdb").exists());
    // Resumed into the same folder without --checkpoint: the finished run
    // leaves no checkpoint older than its report behind.
    ok(&weather(
        &mesh,
        &part,
        "1",
        &[&years[..], &["--resume", ck.to_str().unwrap()]].concat(),
    ));
    let a = std::fs::read(whole.join("weathered.vdb")).unwrap();
    let b = std::fs::read(part.join("weathered.vdb")).unwrap();
    assert!(a == b, "the resumed run differs from the uninterrupted one");
    assert!(
        part.join("report.json").exists() && !ck.exists(),
        "the stale checkpoint was left beside the new report"
    );
}

#[test]
fn bad_input_gets_one_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = mesh_file(dir.path());
    let out = dir.path().join("out");
    let cases: [(&[&str], &str); 11] = [
        (&["--years=-1", "--resolution", "4"], "--years"),
        (&["--intensity=-1", "--resolution", "4"], "--intensity"),
        (
            &["--stone", "no-such-stone.toml", "--resolution", "4"],
            "no-such-stone.toml",
        ),
        (
            &["--rain-dir", "0,0,0", "--resolution", "4"],
            "rain direction",
        ),
        (&["--resolution", "1"], "--resolution"),
        (&["--gain", "rust=2"], "\"rust\" is not a process"),
        (&["--gain", "erosion=-1"], "--gain erosion=-1"),
        (&["--substeps", "0"], "--substeps"),
        (&["--stepping", "leapfrog"], "--stepping"),
        (&["--depth", "0"], "--depth 0: expected a positive length"),
        (
            &["--depth", "60%"],
            "--depth 60% of the diagonal: at most 50%",
        ),
    ];
    let bare = |mesh: &Path, args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_stoneweather"))
            .arg("weather")
            .arg(mesh)
            .arg("-o")
            .arg(&out)
            .args(["--slabs", "8"])
            .args(args)
            .output()
            .unwrap()
    };
    for (args, needle) in cases {
        let o = bare(&mesh, args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains(needle) && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
    let missing = bare(&dir.path().join("nope.obj"), &[]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("nope.obj"));
    assert!(!out.join("report.json").exists() && !out.join("weathered.vdb").exists());
}

/// `--stepping implicit` takes the water's κ at its physical value where
/// the explicit step caps it to what its sub-steps resolve: a sandstone
/// box at `--resolution 8` soaks deeper, and raising the explicit step's
/// cap (64 sub-steps instead of 4) moves it part of the way, so the
/// difference is the cap's. The moisture grid is read by OpenVDB.
#[test]
fn implicit_stepping_lets_the_water_soak_as_deep_as_its_physical_diffusivity() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = mesh_file(dir.path());
    let soak = |name: &str, extra: &[&str]| -> (serde_json::Value, f64, u64) {
        let out = dir.path().join(name);
        let mut args = vec!["--stone", "sandstone", "--years", "1", "--outputs", "vdb"];
        args.extend_from_slice(extra);
        ok(&weather_at("8", &mesh, &out, "2", &args));
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
        let text = run_python(
            &debian_python(),
            &script("vdb_grid_sum.py"),
            &[&out.join("weathered.vdb"), &"moisture", &"0.01"],
        );
        let grid: serde_json::Value = serde_json::from_str(&text).unwrap();
        (
            report,
            grid["sum"].as_f64().unwrap(),
            grid["above"].as_u64().unwrap(),
        )
    };
    let (explicit, water_explicit, wet_explicit) = soak("explicit", &[]);
    let (finer, water_finer, _) = soak("explicit64", &["--substeps", "64"]);
    let (implicit, water_implicit, wet_implicit) = soak("implicit", &["--stepping", "implicit"]);
    eprintln!(
        "moisture summed: explicit {water_explicit:.1}, 64 explicit sub-steps {water_finer:.1}, \
         implicit {water_implicit:.1}; voxels above 0.01: {wet_explicit} and {wet_implicit}"
    );
    for (r, stepping, substeps) in [
        (&explicit, "explicit", 4),
        (&finer, "explicit", 64),
        (&implicit, "implicit", 2),
    ] {
        assert_eq!(r["stepping"], stepping);
        assert_eq!(r["substeps"], substeps);
        for (name, err) in r["mass_balance"].as_object().unwrap() {
            assert!(err.as_f64().unwrap() < 1e-9, "{stepping}: {name}: {err}");
        }
    }
    assert!(
        wet_implicit as f64 > 1.8 * wet_explicit as f64,
        "wet voxels: implicit {wet_implicit}, explicit {wet_explicit}"
    );
    assert!(
        water_explicit < water_finer && water_finer < water_implicit,
        "moisture: {water_explicit} (4 sub-steps) < {water_finer} (64) < {water_implicit} (implicit)"
    );
    run_python(
        &tools_python(),
        &script("validate_json.py"),
        &[
            &repo().join("schemas/weather-report.schema.json"),
            &dir.path().join("implicit/report.json"),
        ],
    );
}

/// The cage's depth bounds the erosion: on the box at 50 times the
/// industrial rates for a year, the default cage (3 % of the diagonal,
/// 11 mm) is eroded through to its inner shell in some columns, the run
/// says so and names `--depth`, and the deeper cage of `--depth 10%` keeps
/// the erosion inside and lets the stone recede further. With the washing
/// and granular erosion off nothing reaches the shell, so the count is the
/// recession's.
#[test]
fn a_cage_too_shallow_for_its_erosion_is_named_and_a_deeper_one_holds_it() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = mesh_file(dir.path());
    let run = |name: &str, extra: &[&str]| -> (serde_json::Value, String) {
        let out = dir.path().join(name);
        let o = weather_command("4", &mesh, &out, "2", "50")
            .args(["--years", "1", "--outputs", "vdb"])
            .args(extra)
            .output()
            .unwrap();
        ok(&o);
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
        (report, String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let share = |r: &serde_json::Value| r["eroded_through"].as_f64().unwrap();
    let recession = |r: &serde_json::Value| r["mean_recession_mm"].as_f64().unwrap();
    let (shallow, said) = run("shallow", &[]);
    let (deep, deep_said) = run("deep", &["--depth", "10%"]);
    let (still, still_said) = run("still", &["--gain", "dissolution=0,erosion=0"]);
    eprintln!(
        "eroded through: default depth {:.4} ({:.3} mm), 10% {:.4} ({:.3} mm), washing off {:.4} ({:.3} mm)",
        share(&shallow),
        recession(&shallow),
        share(&deep),
        recession(&deep),
        share(&still),
        recession(&still)
    );
    let diagonal = (0.2f64 * 0.2 + 0.3 * 0.3 + 0.1 * 0.1).sqrt();
    for (r, fraction) in [(&shallow, 0.03), (&deep, 0.10)] {
        let depth = r["cage_depth"].as_f64().unwrap();
        assert!((depth - fraction * diagonal).abs() < 1e-9, "{depth}");
    }
    assert!(share(&shallow) > 0.01, "{}", share(&shallow));
    for r in [&shallow, &deep, &still] {
        let thin = r["eroded_through_shallow"].as_f64().unwrap();
        assert!((0.0..=share(r)).contains(&thin), "{thin}");
    }
    assert!(
        said.contains("reached the cage's inner shell") && said.contains("--depth"),
        "{said}"
    );
    assert!(share(&deep) < 0.2 * share(&shallow), "{}", share(&deep));
    assert!(!deep_said.contains("inner shell"), "{deep_said}");
    assert!(recession(&deep) > recession(&shallow));
    assert_eq!(share(&still), 0.0);
    assert!(!still_said.contains("inner shell"), "{still_said}");
}

#[test]
fn zero_years_erode_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = mesh_file(dir.path());
    let out = dir.path().join("zero");
    ok(&weather(&mesh, &out, "2", &["--years", "0"]));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["steps"], 0);
    assert_eq!(report["eroded_volume"].as_f64(), Some(0.0));
}

#[test]
fn render_writes_the_before_and_after_frames_or_is_refused_first() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = mesh_file(dir.path());
    let out = dir.path().join("rendered");
    let r = weather(
        &mesh,
        &out,
        "2",
        &[
            "--years",
            "4",
            "--render",
            "--render-spp",
            "1",
            "--render-width",
            "40",
            "--render-height",
            "30",
        ],
    );
    ok(&r);
    for name in ["before.exr", "before.png", "after.exr", "after.png"] {
        let bytes = std::fs::read(out.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(bytes.len() > 1000, "{name}: {} bytes", bytes.len());
    }
    // The frames differ: the after frame is the weathered stone.
    assert_ne!(
        std::fs::read(out.join("before.exr")).unwrap(),
        std::fs::read(out.join("after.exr")).unwrap()
    );
    // Without the grids or a surface to render, refused before any work.
    let bare = dir.path().join("bare");
    let r = weather(&mesh, &bare, "2", &["--render", "--outputs", "usd"]);
    assert_eq!(r.status.code(), Some(1));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("--render") && err.lines().count() == 1,
        "{err}"
    );
    assert!(!bare.exists());
}

/// The box as ASCII PLY with the vertex properties `masks`, each a
/// function of the vertex position.
fn masked_ply(path: &Path, masks: &[(&str, &dyn Fn(DVec3) -> f32)]) {
    let mesh = box_mesh(DVec3::ZERO, DVec3::new(0.2, 0.3, 0.1), [4, 6, 2]);
    let mut s = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n",
        mesh.positions.len()
    );
    for (name, _) in masks {
        s += &format!("property float {name}\n");
    }
    s += &format!(
        "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.triangles.len()
    );
    for p in &mesh.positions {
        s += &format!("{} {} {}", p.x, p.y, p.z);
        for (_, f) in masks {
            s += &format!(" {}", f(*p));
        }
        s += "\n";
    }
    for t in &mesh.triangles {
        s += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
    }
    std::fs::write(path, s).unwrap();
}

/// Masks painted on the mesh's vertices (a PLY's properties) scale their
/// processes through `--use-mesh-maps`: erosion, dissolution and sulfation
/// painted to 0 on the box's upper half (its top face, the most eroded,
/// among it) leave a fraction of the erosion the unpainted run has; the
/// report names the masks; a mask out of range is refused, naming the
/// file, the attribute and the vertex, before any output.
#[test]
fn painted_masks_scale_their_processes_and_bad_ones_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("masked.ply");
    let off_above = |p: DVec3| if p.y > 0.15 { 0.0 } else { 1.0 };
    masked_ply(
        &mesh,
        &[
            ("mask_erosion", &off_above),
            ("mask_dissolution", &off_above),
            ("mask_sulfation", &off_above),
        ],
    );
    let eroded = |out: &Path| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap()
    };
    let (painted, plain) = (dir.path().join("painted"), dir.path().join("plain"));
    ok(&weather(
        &mesh,
        &painted,
        "2",
        &["--years", "6", "--use-mesh-maps"],
    ));
    ok(&weather(&mesh, &plain, "2", &["--years", "6"]));
    let (rp, rq) = (eroded(&painted), eroded(&plain));
    let (ep, eq) = (
        rp["eroded_volume"].as_f64().unwrap(),
        rq["eroded_volume"].as_f64().unwrap(),
    );
    eprintln!("eroded: painted {ep:.3e} m³, unpainted {eq:.3e} m³");
    assert!(ep > 0.0 && ep < 0.6 * eq, "{ep} {eq}");
    assert_eq!(
        rp["masks"],
        serde_json::json!(["mask_erosion", "mask_dissolution", "mask_sulfation"])
    );
    assert!(rq.get("masks").is_none());
    run_python(
        &tools_python(),
        &script("validate_json.py"),
        &[
            &repo().join("schemas/weather-report.schema.json"),
            &painted.join("report.json"),
        ],
    );
    let bad = dir.path().join("bad.ply");
    masked_ply(
        &bad,
        &[("mask_soot", &|p: DVec3| {
            if p == DVec3::ZERO {
                -1.0
            } else {
                1.0
            }
        })],
    );
    let out = dir.path().join("refused");
    let o = weather(&bad, &out, "2", &["--years", "1", "--use-mesh-maps"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("bad.ply") && err.contains("\"mask_soot\"") && err.contains("vertex 0"),
        "{err}"
    );
    assert!(!out.join("report.json").exists());
}
