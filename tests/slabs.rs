//! `stoneweather slabs` on the shared meshes: the cage it writes opens in
//! usd-core with the parts it should have, its --json measures are sane, and
//! bad input fails cleanly. The measured figures are printed (run with
//! `--nocapture` to see them).

mod common;
use common::*;

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "stoneweather failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("--json prints JSON")
}

/// The automatic cage at the default slab count (300): no slab inverted at
/// any voxel centre, no two slabs overlapping, and at least `coverage` of the
/// surface that bounds the solid inside slabs. The issue asks for full
/// coverage (to 1e-4), which spot, fandisk and the chess rook reach; the other
/// floors are what the cage reaches now (measured at 300 slabs, less 0.004
/// to 0.005), so a regression fails. The surface to cover
/// is what bounds the solid and faces the outside air: sheets buried in the
/// solid and walls of sealed pockets are left out (and reported).
/// The report matches schemas/slabs.schema.json (Python jsonschema).
fn matches_the_schema(dir: &std::path::Path, report: &serde_json::Value) {
    let doc = dir.join("report.json");
    std::fs::write(&doc, report.to_string()).unwrap();
    let schema = repo().join("schemas/slabs.schema.json");
    run_python(
        &tools_python(),
        &script("validate_json.py"),
        &[&schema, &doc],
    );
}

/// A cage short of the goal (coverage 1 - 1e-4) says so on stderr, once,
/// naming the mesh and the percentage it leaves out; one that reaches it
/// is quiet.
fn warns_if_short(out: &std::process::Output, coverage: f64, mesh: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    let warned = err.matches("lies outside every slab").count();
    assert_eq!(warned, usize::from(coverage < 1.0 - 1e-4), "{mesh}: {err}");
    if warned == 1 {
        let pct = format!("{:.3} %", 100.0 * (1.0 - coverage));
        assert!(err.contains(&pct) && err.contains(mesh), "{pct}: {err}");
    }
}

/// Returns the measures and the directory holding the cage (`cage.usda`).
/// `kept` is the relaxation the default cage must keep (0, 10 or 20 rounds).
fn cage_on(mesh: &str, coverage: f64, kept: u32) -> (serde_json::Value, tempfile::TempDir) {
    let (m, dir) = cage_with(mesh, coverage, None);
    assert_eq!(m["relax_columns"].as_u64(), Some(kept as u64));
    (m, dir)
}

/// [`cage_on`] with the inner ends relaxed exactly `relax` rounds
/// (`--relax-columns`), or as the default chooses (`None`).
fn cage_with(
    mesh: &str,
    coverage: f64,
    relax: Option<u32>,
) -> (serde_json::Value, tempfile::TempDir) {
    let slabs = 300u32;
    let dir = tempfile::tempdir().unwrap();
    let usda = dir.path().join("cage.usda");
    let rounds = relax.map(|r| r.to_string());
    let input = shared_mesh(mesh);
    let mut args: Vec<&dyn AsRef<std::ffi::OsStr>> = vec![
        &"slabs",
        &input,
        &"-o",
        &usda,
        &"--resolution",
        &"4",
        &"--json",
    ];
    if let Some(r) = &rounds {
        args.extend([&"--relax-columns" as &dyn AsRef<std::ffi::OsStr>, r]);
    }
    let out = stoneweather(&args);
    let m = json(&out);
    eprintln!("{mesh}: {m}");
    if let Some(r) = relax {
        assert_eq!(m["relax_columns"].as_u64(), Some(r as u64));
    }
    // At about 300 slabs the shell stands 0.75 cell above the surface,
    // which on every shared mesh is more than the margin: one shell.
    let level = m["shell_level"]
        .as_f64()
        .expect("an automatic cage reports its shell");
    let (lo, hi) = stoneweather::io::read_mesh(&shared_mesh(mesh))
        .unwrap()
        .bounds()
        .unwrap();
    assert!(level >= 0.015 * (hi - lo).length(), "shell {level}");
    // Every slab was made valid: none had to be left out.
    assert_eq!(m["removed_slabs"].as_u64(), Some(0));
    matches_the_schema(dir.path(), &m);
    let count = m["slab_count"].as_u64().unwrap();
    // The net is sized to the request within the 10 % the cage aims for
    // (284 to 327 slabs on the shared meshes).
    assert!(
        (count as f64 - slabs as f64).abs() <= 0.1 * slabs as f64,
        "{count} slabs for {slabs}"
    );
    assert_eq!(m["voxels"].as_u64().unwrap(), count * 64);
    let cov = m["surface_coverage"].as_f64().unwrap();
    assert!(cov >= coverage && cov <= 1.0, "coverage {cov} < {coverage}");
    warns_if_short(&out, cov, mesh);
    let jac = m["min_jacobian"].as_f64().unwrap();
    assert!(jac > 0.0, "a slab is inverted: min scaled Jacobian {jac}");
    assert_eq!(m["overlaps"].as_u64(), Some(0), "slabs overlap");
    let buried = m["buried_area"].as_f64().unwrap();
    assert!((0.0..0.1).contains(&buried), "buried {buried}");
    let sealed = m["sealed_area"].as_f64().unwrap();
    assert!((0.0..0.3).contains(&sealed), "sealed {sealed}");
    assert!(m["min_jacobian"].as_f64().unwrap() <= 1.0 + 1e-9);
    assert!(m["max_aspect"].as_f64().unwrap() >= 1.0);
    // usd-core opens the cage: outer and inner shells of one quad per slab,
    // walls on every edge, every index in range and every point finite.
    let report = run_python(&tools_python(), &script("usd_cage_check.py"), &[&usda]);
    let r: serde_json::Value = serde_json::from_str(&report).unwrap();
    assert_eq!(r["default_prim"], "/Cage");
    assert_eq!(
        r["validation_errors"],
        serde_json::json!([]),
        "UsdValidation"
    );
    let meshes = r["meshes"].as_array().unwrap();
    let paths: Vec<&str> = meshes.iter().map(|m| m["path"].as_str().unwrap()).collect();
    assert_eq!(paths, ["/Cage/outer", "/Cage/inner", "/Cage/sides"]);
    for part in meshes {
        assert_eq!(part["face_sizes"], serde_json::json!([4]));
        assert_eq!(part["indices_in_range"], true);
        assert_eq!(part["finite"], true);
    }
    assert_eq!(meshes[0]["faces"].as_u64().unwrap(), count);
    assert_eq!(meshes[1]["faces"].as_u64().unwrap(), count);
    // One wall per distinct quad edge: 2 per quad on a closed manifold net,
    // fewer where edges are shared by four quads, never more than 4.
    let walls = meshes[2]["faces"].as_u64().unwrap();
    assert!(walls >= count && walls <= 4 * count, "{walls} walls");
    // The surface no slab covers is marked, one point per uncovered sample,
    // each with a positive width: as many as --json counts, and some
    // wherever the coverage falls short of 1.
    let marks = r["points"].as_array().unwrap();
    assert_eq!(marks.len(), 1, "{marks:?}");
    let u = &marks[0];
    assert_eq!(u["path"], "/Cage/uncovered");
    assert_eq!(u["points"], m["uncovered_points"]);
    assert_eq!(u["widths"], m["uncovered_points"]);
    assert_eq!(u["widths_interpolation"], "vertex");
    assert_eq!(u["finite"], true);
    let n = m["uncovered_points"].as_u64().unwrap();
    assert_eq!(n > 0, cov < 1.0, "{n} uncovered points at coverage {cov}");
    if n > 0 {
        assert!(u["min_width"].as_f64().unwrap() > 0.0);
    }
    (m, dir)
}

#[test]
fn cage_of_the_bunny_obj() {
    // The scan is open (holes in its base): its hollow is outside air, and
    // nothing is sealed.
    let (m, dir) = cage_on("stanford-bunny.obj", 0.985, 20);
    assert_eq!(m["sealed_area"].as_f64(), Some(0.0));
    // The marked points, read back by usd-core, lie on the input mesh
    // (libigl's point-mesh distance) and stand for the uncovered area:
    // the sum of their widths squared is (1 - coverage) of the area that
    // must be covered (the whole area less the buried and sealed shares;
    // trimesh's area of the mesh).
    let report = run_python(
        &tools_python(),
        &script("uncovered_on_surface.py"),
        &[
            &shared_mesh("stanford-bunny.obj"),
            &dir.path().join("cage.usda"),
        ],
    );
    let r: serde_json::Value = serde_json::from_str(&report).unwrap();
    eprintln!("uncovered points on the bunny: {r}");
    assert_eq!(r["points"], m["uncovered_points"]);
    let diag = r["diagonal"].as_f64().unwrap();
    let far = r["max_distance"].as_f64().unwrap();
    assert!(
        far <= 1e-6 * diag,
        "an uncovered point lies {far} m off the mesh"
    );
    let cov = m["surface_coverage"].as_f64().unwrap();
    let must = r["mesh_area"].as_f64().unwrap()
        * (1.0 - m["buried_area"].as_f64().unwrap() - m["sealed_area"].as_f64().unwrap());
    let want = (1.0 - cov) * must;
    let got = r["area"].as_f64().unwrap();
    assert!(
        (got - want).abs() <= 1e-4 * want,
        "uncovered area {got} m², expected {want} m²"
    );
}
#[test]
fn cage_of_the_teapot() {
    cage_on("teapot.obj", 0.987, 0);
}
#[test]
fn cage_of_fandisk() {
    // 0.99999 since the repair checks the neighbours of a raised slab for
    // overlaps too (0.99901 before: the final check found the overlaps the
    // raises had made and shrank those slabs), 1.0 since it also raises
    // towards the measure's finer samples (session 16).
    cage_on("fandisk.obj", 1.0 - 1e-4, 20);
}
#[test]
fn cage_of_spot() {
    cage_on("spot.obj", 1.0 - 1e-4, 20);
}
#[test]
fn cage_of_the_chess_rook() {
    // Five closed parts stacked, with flat voids between base, ring, body,
    // ring and top: a quarter of the area faces sealed air (measured 0.246).
    // The rest is covered to the 1e-4 (measured 1.00000).
    let (m, _dir) = cage_on("chess-rook.usdc", 1.0 - 1e-4, 10);
    let sealed = m["sealed_area"].as_f64().unwrap();
    assert!(sealed > 0.2, "sealed {sealed}");
}
/// `--relax-columns` is obeyed exactly: 0 gives an unrelaxed cage, which
/// covers less of spot than the default (measured 0.98489 unrelaxed, on the
/// shell it keeps then; the default keeps 20 rounds, 1.00000), and the
/// rounds the default kept give its cage byte for byte (the same shell is
/// then the best), with no slab inverted and none overlapping. (The rook
/// behaves alike, 0.99174 unrelaxed against 1.00000 with the 10 rounds its
/// default keeps, which `cage_of_the_chess_rook` checks.)
#[test]
fn relax_columns_is_obeyed_and_the_default_keeps_the_best() {
    let (mesh, kept) = ("spot.obj", 20);
    let (none, _d0) = cage_with(mesh, 0.96, Some(0));
    let (auto, d1) = cage_with(mesh, 0.985, None);
    let (same, d2) = cage_with(mesh, 0.985, Some(kept));
    let cov = |m: &serde_json::Value| m["surface_coverage"].as_f64().unwrap();
    assert!(
        cov(&none) < cov(&auto),
        "{mesh}: {} {}",
        cov(&none),
        cov(&auto)
    );
    assert_eq!(auto["relax_columns"].as_u64(), Some(kept as u64), "{mesh}");
    assert_eq!(cov(&auto), cov(&same), "{mesh}");
    let read = |d: &tempfile::TempDir| std::fs::read(d.path().join("cage.usda")).unwrap();
    assert!(read(&d1) == read(&d2), "{mesh}: the cages differ");
}

/// A fine cage (10,000 slabs asked for) of `mesh` covers at least
/// `coverage` of its surface (the 1e-4 where it is reached), with
/// no slab inverted, none overlapping and none degenerate, on a shell below
/// the margin. At that size the margin (1.5 % of the diagonal) is more than
/// 0.75 of a net cell, so the cage is built on a shell at the margin and on
/// shells at 0.75, 0.6 and 0.5 cell, and keeps the one that covers the
/// most; on the meshes below a lower one, which the report's `shell_level`
/// must show. Returns the report.
fn fine_cage_of(mesh: &str, coverage: f64) -> serde_json::Value {
    let mesh = shared_mesh(mesh);
    let dir = tempfile::tempdir().unwrap();
    let usda = dir.path().join("cage.usda");
    let out = stoneweather(&[
        &"slabs",
        &mesh,
        &"-o",
        &usda,
        &"--slabs",
        &"10000",
        &"--resolution",
        &"2",
        &"--json",
    ]);
    let m = json(&out);
    eprintln!("{}, 10,000 slabs: {m}", mesh.display());
    matches_the_schema(dir.path(), &m);
    let count = m["slab_count"].as_u64().unwrap();
    assert!((9_000..=11_000).contains(&count), "{count}");
    let cov = m["surface_coverage"].as_f64().unwrap();
    assert!(cov >= coverage, "coverage {cov}, floor {coverage}");
    warns_if_short(&out, cov, &mesh.display().to_string());
    assert!(m["min_jacobian"].as_f64().unwrap() > 0.0);
    assert_eq!(m["overlaps"].as_u64(), Some(0), "slabs overlap");
    // A fine cage is not relaxed (relaxing loses at fine sizes).
    assert_eq!(m["relax_columns"].as_u64(), Some(0));
    // No degenerate slab (the bunny's shell at the margin left one with no
    // extent along one axis at its centre: aspect 1.2e15).
    assert!(
        m["max_aspect"].as_f64().unwrap() < 100.0,
        "{}",
        m["max_aspect"]
    );
    let (lo, hi) = stoneweather::io::read_mesh(&mesh)
        .unwrap()
        .bounds()
        .unwrap();
    let margin = 0.015 * (hi - lo).length();
    let level = m["shell_level"].as_f64().unwrap();
    assert!(
        level > 0.0 && level < 0.9 * margin,
        "shell {level}, margin {margin}"
    );
    m
}

/// The Stanford bunny, an open scan with holes: kept on the 0.75-cell
/// shell (measured 0.99995, against 0.99968 on the margin's shell by the
/// repair's samples).
#[test]
fn a_fine_cage_covers_all_of_the_bunny() {
    fine_cage_of("stanford-bunny.obj", 1.0 - 1e-4);
}

/// Spot: where the ears meet the head the raises of the ear's slabs and the
/// head's overlap under the margin's and the 0.75-cell shells (0.99952
/// before the lower shells were tried, less than at 300 slabs); the
/// 0.6-cell shell covers it all.
#[test]
fn a_fine_cage_covers_all_of_spot() {
    let m = fine_cage_of("spot.obj", 1.0 - 1e-4);
    assert_eq!(m["surface_coverage"].as_f64(), Some(1.0));
}

/// Fandisk, CAD with creases: the 0.5-cell shell reaches more of its
/// concave corners (0.99986, against 0.99954 on the 0.75-cell shell), and
/// raising towards the measure's finer samples on its large triangles
/// takes it to the goal (0.99993, session 16; 0.99986 without).
#[test]
fn a_fine_cage_of_fandisk_covers_more_on_a_lower_shell() {
    fine_cage_of("fandisk.obj", 1.0 - 1e-4);
}

#[test]
fn cage_of_the_usd_teapot() {
    cage_on("utah-teapot.usda", 0.983, 0);
}

#[test]
fn an_artist_cage_keeps_its_quads() {
    let dir = tempfile::tempdir().unwrap();
    let auto = dir.path().join("auto.obj");
    let mesh = shared_mesh("teapot.obj");
    let m = json(&stoneweather(&[
        &"slabs",
        &mesh,
        &"-o",
        &auto,
        &"--slabs",
        &"50",
        &"--resolution",
        &"4",
        &"--json",
    ]));
    // The outer shell of the automatic cage, as an artist's quad mesh.
    let text = std::fs::read_to_string(&auto).unwrap();
    let outer = &text[..text.find("g inner").expect("groups in order")];
    let cage = dir.path().join("artist.obj");
    std::fs::write(&cage, outer).unwrap();
    let out = dir.path().join("artist-cage.obj");
    let a = json(&stoneweather(&[
        &"slabs",
        &mesh,
        &"-o",
        &out,
        &"--cage",
        &cage,
        &"--resolution",
        &"4",
        &"--depth",
        &"0.2",
        &"--json",
    ]));
    eprintln!("artist cage on teapot.obj: {a}");
    assert_eq!(a["slab_count"], m["slab_count"]);
    // The artist's quads are the cage's surface: no shell of ours.
    assert!(m["shell_level"].as_f64().is_some_and(|l| l > 0.0));
    assert!(a["shell_level"].is_null(), "{}", a["shell_level"]);
    assert_eq!(a["relax_columns"].as_u64(), Some(0));
    let written = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        written.lines().filter(|l| l.starts_with("f ")).count() as u64,
        2 * a["slab_count"].as_u64().unwrap()
            + written
                .lines()
                .skip_while(|l| *l != "g sides")
                .filter(|l| l.starts_with("f "))
                .count() as u64
    );
}

/// An artist's cage with one quad folded into a bow tie, whose slab is
/// inverted at any extents: that slab is left out, `--json` counts it, and
/// the warning that says where comes once.
#[test]
fn a_folded_quad_of_an_artists_cage_is_left_out_with_one_warning() {
    let dir = tempfile::tempdir().unwrap();
    let corners = (0..8)
        .map(|i| format!("v {} {} {}\n", i & 1, (i >> 1) & 1, (i >> 2) & 1))
        .collect::<String>();
    let faces = [
        [1, 3, 4, 2],
        [5, 6, 8, 7],
        [1, 2, 6, 5],
        [3, 7, 8, 4],
        [1, 5, 7, 3],
        [2, 4, 8, 6],
    ];
    let obj = |folded: bool| {
        let mut t = corners.clone();
        for (n, f) in faces.iter().enumerate() {
            let f = if folded && n == 0 { [1, 3, 2, 4] } else { *f };
            t += &format!("f {} {} {} {}\n", f[0], f[1], f[2], f[3]);
        }
        t
    };
    let mesh = dir.path().join("cube.obj");
    let cage = dir.path().join("folded.obj");
    std::fs::write(&mesh, obj(false)).unwrap();
    std::fs::write(&cage, obj(true)).unwrap();
    let usda = dir.path().join("c.usda");
    let out = stoneweather(&[
        &"slabs",
        &mesh,
        &"-o",
        &usda,
        &"--cage",
        &cage,
        &"--resolution",
        &"4",
        &"--json",
    ]);
    let m = json(&out);
    assert_eq!(m["removed_slabs"].as_u64(), Some(1), "{m}");
    assert_eq!(m["slab_count"].as_u64(), Some(5));
    assert!(m["min_jacobian"].as_f64().unwrap() > 0.0);
    assert_eq!(m["overlaps"].as_u64(), Some(0));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        err.matches("1 of the cage's slabs could not be made valid")
            .count(),
        1,
        "{err}"
    );
    matches_the_schema(dir.path(), &m);
}

#[test]
fn bad_input_fails_with_one_message_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cage.obj");
    let missing = dir.path().join("missing.obj");
    let r = stoneweather(&[&"slabs", &missing, &"-o", &out]);
    assert_eq!(r.status.code(), Some(1));
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(e.contains("missing.obj"), "{e}");
    assert!(!out.exists());
    // A cage of triangles.
    let tri = dir.path().join("tri.obj");
    std::fs::write(&tri, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let r = stoneweather(&[
        &"slabs",
        &shared_mesh("teapot.obj"),
        &"-o",
        &out,
        &"--cage",
        &tri,
    ]);
    assert_eq!(r.status.code(), Some(1));
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(e.contains("tri.obj") && e.contains("quads"), "{e}");
    assert!(!out.exists());
    // A bad depth and an unknown output format.
    let r = stoneweather(&[
        &"slabs",
        &shared_mesh("teapot.obj"),
        &"-o",
        &out,
        &"--depth",
        &"-3%",
    ]);
    assert_eq!(r.status.code(), Some(2), "clap refuses the value");
    // A depth beyond the middle of any mesh.
    let r = stoneweather(&[
        &"slabs",
        &shared_mesh("teapot.obj"),
        &"-o",
        &out,
        &"--depth",
        &"500%",
    ]);
    assert_eq!(r.status.code(), Some(1));
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(e.contains("depth 500% of the diagonal: at most 50%"), "{e}");
    assert!(!out.exists());
    let stl = dir.path().join("cage.stl");
    let r = stoneweather(&[
        &"slabs",
        &shared_mesh("teapot.obj"),
        &"-o",
        &stl,
        &"--slabs",
        &"20",
        &"--resolution",
        &"2",
    ]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("cage.stl"));
    assert!(!stl.exists());
    let r = stoneweather(&[
        &"slabs",
        &shared_mesh("teapot.obj"),
        &"-o",
        &out,
        &"--resolution",
        &"0",
    ]);
    assert_eq!(r.status.code(), Some(1));
    assert!(!out.exists());
    // A coverage goal that is no fraction: refused before any cage is built.
    let r = stoneweather(&[
        &"slabs",
        &shared_mesh("teapot.obj"),
        &"-o",
        &out,
        &"--coverage",
        &"1.5",
    ]);
    assert_eq!(r.status.code(), Some(1));
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(
        e.contains("teapot.obj") && e.contains("coverage goal 1.5"),
        "{e}"
    );
    assert!(!out.exists());
}

/// `--coverage 0.9999` on fandisk from 40 slabs: that cage leaves its
/// creases uncovered (0.99214), so the count grows until the whole surface
/// facing air is covered to the 1e-4 (measured: 36, 162 and 628
/// slabs, 1.00000, in 30 s of a release build; the bunny from 300 slabs
/// takes 313, 1,252 and 4,540 slabs, 0.99996, in 91 s);
/// the cage written is the first try that reaches it, with no slab inverted
/// or overlapping, and no warning.
#[test]
fn a_coverage_goal_grows_the_cage_until_it_covers_everything() {
    let mesh = shared_mesh("fandisk.obj");
    let dir = tempfile::tempdir().unwrap();
    let usda = dir.path().join("cage.usda");
    let out = stoneweather(&[
        &"slabs",
        &mesh,
        &"-o",
        &usda,
        &"--slabs",
        &"40",
        &"--coverage",
        &"0.9999",
        &"--resolution",
        &"2",
        &"--json",
    ]);
    let m = json(&out);
    eprintln!("fandisk, --slabs 40 --coverage 0.9999: {m}");
    matches_the_schema(dir.path(), &m);
    let tries = m["coverage_tries"].as_array().expect("coverage_tries");
    let at = |i: usize, k: &str| tries[i][k].as_f64().unwrap();
    assert!(tries.len() >= 2, "{tries:?}");
    assert!(at(0, "surface_coverage") < 0.9999, "{tries:?}");
    for i in 1..tries.len() {
        assert!(at(i, "slabs") > 1.5 * at(i - 1, "slabs"), "{tries:?}");
        assert!(
            at(i - 1, "surface_coverage") < 0.9999,
            "went on past the goal: {tries:?}"
        );
    }
    let last = tries.len() - 1;
    let cov = m["surface_coverage"].as_f64().unwrap();
    assert!(cov >= 0.9999, "{cov}");
    assert_eq!(cov, at(last, "surface_coverage"));
    assert_eq!(m["slab_count"].as_f64(), Some(at(last, "slabs")));
    assert!(m["min_jacobian"].as_f64().unwrap() > 0.0);
    assert_eq!(m["overlaps"].as_u64(), Some(0), "slabs overlap");
    warns_if_short(&out, cov, &mesh.display().to_string());
    // usd-core opens the cage written, the one of the last try.
    let report = run_python(&tools_python(), &script("usd_cage_check.py"), &[&usda]);
    let r: serde_json::Value = serde_json::from_str(&report).unwrap();
    assert_eq!(
        r["validation_errors"],
        serde_json::json!([]),
        "UsdValidation"
    );
    assert_eq!(r["meshes"][0]["path"], "/Cage/outer");
    assert_eq!(r["meshes"][0]["faces"].as_f64(), Some(at(last, "slabs")));
}

#[test]
fn density_fills_the_teapot_cage() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cage.obj");
    let m = json(&stoneweather(&[
        &"slabs",
        &shared_mesh("teapot.obj"),
        &"-o",
        &out,
        &"--slabs",
        &"40",
        &"--resolution",
        &"4",
        &"--normal-resolution",
        &"6",
        &"--density",
        &"--json",
    ]));
    eprintln!("teapot density: {m}");
    matches_the_schema(dir.path(), &m);
    assert_eq!(m["resolution"], serde_json::json!([4, 4, 6]));
    let mean = m["mean_density"].as_f64().unwrap();
    // The slabs straddle the surface: part stone, part air.
    assert!(mean > 0.05 && mean < 0.95, "{mean}");
    let surface = m["surface_voxels"].as_u64().unwrap();
    assert!(surface > 0 && surface < m["voxels"].as_u64().unwrap());
}

/// Density from the voxelizer's band (what `slabs --density` uses) against
/// density from exact distances at every corner (the BVH and the winding
/// number): the stone volume agrees, the covered fractions agree, and where
/// one calls a voxel wholly stone or air the other is within a sliver of it.
#[test]
fn density_from_the_voxelizer_field_matches_exact_distances() {
    use stoneweather::mesh::{Bvh, WindingNumber};
    use stoneweather::slab::cage::{self, CageOptions, Target};
    use stoneweather::slab::{density, grid::SlabGrids};
    let mesh = stoneweather::io::read_mesh(&shared_mesh("spot.obj")).unwrap();
    let options = CageOptions {
        target: Target::Count(60),
        ..Default::default()
    };
    let cage = cage::automatic(&mesh, &options).unwrap();
    let grids = SlabGrids::new(cage.slabs(), &cage.surface.quads, 6, 6);
    let field = density::SdfField::for_grids(&mesh, &grids, 0.5).unwrap();
    let bvh = Bvh::new(&mesh);
    let winding = WindingNumber::new(&bvh);
    let fast = density::density(&grids, |p| field.at(p));
    let exact = density::density(&grids, |p| density::signed_distance(&bvh, &winding, p));
    let (mut sum_fast, mut sum_exact, mut max_d, mut abs_sum, mut surface) =
        (0.0f64, 0.0f64, 0.0f32, 0.0f64, 0usize);
    for (a, b) in fast.iter().flatten().zip(exact.iter().flatten()) {
        sum_fast += *a as f64;
        sum_exact += *b as f64;
        max_d = max_d.max((a - b).abs());
        if *b > 0.0 && *b < 1.0 {
            surface += 1;
            abs_sum += (a - b).abs() as f64;
        }
    }
    let mean_err = abs_sum / surface.max(1) as f64;
    let rel = (sum_fast - sum_exact).abs() / sum_exact;
    eprintln!("{surface} surface voxels, stone volume rel. diff {rel}, mean |Δ| {mean_err}, max |Δ| {max_d}");
    assert!(surface > 100);
    // Trilinear blending of distances at half the slab voxel edge: a few
    // tenths of a percent of the stone volume.
    assert!(rel < 5e-3, "stone volume differs by {rel}");
    assert!(mean_err < 0.02, "{mean_err}");
    assert!(max_d < 0.25, "{max_d}");
}
