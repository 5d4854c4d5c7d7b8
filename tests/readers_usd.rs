//! USD reader against real files, hand-computed expectations and Pixar's own
//! USD (`pxr` from usd-core in `.tools/venv`), which must be installed: these
//! tests fail, not skip, without it (`scripts/install-test-tools.sh`).

use glam::{DVec3, Vec3};
use std::path::{Path, PathBuf};
use std::process::Command;
use stoneweather::io::usd::{read_with_prims, PrimSummary};
use stoneweather::io::{read_mesh, Location, ReadError};
use stoneweather::mesh::{Mesh, MeshFormat, UpAxis};

fn shared(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/meshes")
        .join(name)
}

fn python() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(".tools/venv/bin/python")
}

/// One mesh prim as pxr sees it.
#[derive(Debug)]
struct PxrPrim {
    path: String,
    points: usize,
    faces: usize,
    holes: usize,
    triangles: usize,
    orientation: String,
    world: Vec<DVec3>,
}

#[derive(Debug)]
struct PxrStage {
    meters_per_unit: f64,
    up_axis: String,
    prims: Vec<PxrPrim>,
}

/// Runs tests/support/pxr_dump_meshes.py on `files` and parses its output.
fn pxr_dump(files: &[&Path], earliest: bool) -> Vec<PxrStage> {
    let dir = tempfile::tempdir().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/support/pxr_dump_meshes.py");
    let mut cmd = Command::new(python());
    cmd.arg(&script);
    if earliest {
        cmd.arg("--earliest");
    }
    let outs: Vec<PathBuf> = (0..files.len())
        .map(|i| dir.path().join(format!("{i}.txt")))
        .collect();
    for (f, o) in files.iter().zip(&outs) {
        cmd.arg(f).arg(o);
    }
    let run = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", python().display()));
    assert!(
        run.status.success(),
        "pxr dump failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    outs.iter()
        .map(|o| {
            let text = std::fs::read_to_string(o).unwrap();
            let mut stage = PxrStage {
                meters_per_unit: f64::NAN,
                up_axis: String::new(),
                prims: Vec::new(),
            };
            for line in text.lines() {
                let w: Vec<&str> = line.split_whitespace().collect();
                match w[0] {
                    "meta" => {
                        stage.meters_per_unit = w[1].parse().unwrap();
                        stage.up_axis = w[2].to_string();
                    }
                    "prim" => stage.prims.push(PxrPrim {
                        path: w[1].to_string(),
                        points: w[2].parse().unwrap(),
                        faces: w[3].parse().unwrap(),
                        holes: w[4].parse().unwrap(),
                        triangles: w[5].parse().unwrap(),
                        orientation: w[6].to_string(),
                        world: Vec::new(),
                    }),
                    "p" => stage.prims.last_mut().unwrap().world.push(DVec3::new(
                        w[1].parse().unwrap(),
                        w[2].parse().unwrap(),
                        w[3].parse().unwrap(),
                    )),
                    other => panic!("unexpected line {other}"),
                }
            }
            stage
        })
        .collect()
}

/// Asserts that our mesh and prim list agree with pxr: same prims in the same
/// order, same counts, and every world-space point within 1e-6 relative
/// (|ours - pxr| <= 1e-6 |pxr| + 1e-12 * the largest |pxr| of the stage).
/// Returns the largest relative difference seen (relative to
/// max(|pxr|, 1e-6 * stage size)).
fn assert_agrees(mesh: &Mesh, prims: &[PrimSummary], pxr: &PxrStage) -> f64 {
    assert_eq!(mesh.provenance.meters_per_unit, pxr.meters_per_unit);
    assert_eq!(mesh.provenance.up_axis.as_str(), pxr.up_axis);
    let ours: Vec<&str> = prims.iter().map(|p| p.path.as_str()).collect();
    let theirs: Vec<&str> = pxr.prims.iter().map(|p| p.path.as_str()).collect();
    assert_eq!(ours, theirs, "mesh prims differ from pxr's traversal");
    let scale = pxr
        .prims
        .iter()
        .flat_map(|p| &p.world)
        .map(|w| w.length())
        .fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for (ours, theirs) in prims.iter().zip(&pxr.prims) {
        assert_eq!(ours.points, theirs.points, "{}", ours.path);
        assert_eq!(ours.faces, theirs.faces, "{}", ours.path);
        assert_eq!(ours.holes, theirs.holes, "{}", ours.path);
        assert_eq!(ours.triangles, theirs.triangles, "{}", ours.path);
        assert_eq!(
            ours.flipped,
            theirs.orientation == "leftHanded",
            "{} (no mirroring transforms in the compared files)",
            ours.path
        );
        for (i, w) in theirs.world.iter().enumerate() {
            let p = mesh.positions[ours.first_vertex + i];
            let d = (p - *w).length();
            assert!(
                d <= 1e-6 * w.length() + 1e-12 * scale,
                "{} point {i}: ours {p}, pxr {w}",
                ours.path
            );
            // Relative to the point, or to a millionth of the stage's size
            // for points at (or rounded near) the origin.
            worst = worst.max(d / w.length().max(1e-6 * scale));
        }
    }
    assert_eq!(
        mesh.positions.len(),
        pxr.prims.iter().map(|p| p.points).sum::<usize>()
    );
    worst
}

/// Six times the signed volume enclosed by the triangles (positive when they
/// wind counter-clockwise seen from outside).
fn signed_volume6(mesh: &Mesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            a.dot(b.cross(c))
        })
        .sum()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn close(a: DVec3, b: DVec3) -> bool {
    (a - b).length() < 1e-12
}

#[test]
fn chess_rook_usdc() {
    let path = shared("chess-rook.usdc");
    let (mesh, prims) = read_with_prims(&path).unwrap();
    assert_eq!(mesh.provenance.format, MeshFormat::Usdc);
    assert_eq!(mesh.provenance.up_axis, UpAxis::Y);
    assert_eq!(mesh.provenance.meters_per_unit, 1.0);
    assert_eq!(prims.len(), 1);
    assert_eq!(prims[0].path, "/Rook/Geom/Render");
    assert_eq!(mesh.positions.len(), 15_270);
    assert_eq!(mesh.source_polygons, 15_264);
    assert_eq!(mesh.triangles.len(), 30_528);
    assert_eq!(prims[0].subdivision_scheme, "catmullClark");
    // The rook is authored leftHanded and is closed: after our flip its
    // triangles must enclose a positive volume.
    assert!(prims[0].flipped);
    assert_eq!(mesh.topology().boundary_edges, 0);
    assert!(signed_volume6(&mesh) > 0.0, "rook winds inward");
    // primvars:st is faceVarying: not a vertex attribute.
    assert!(mesh.attributes.is_empty());

    let pxr = pxr_dump(&[&path], false);
    let worst = assert_agrees(&mesh, &prims, &pxr[0]);
    eprintln!("rook: largest relative difference to pxr {worst:e}");

    // The same crate bytes under `.usd` are sniffed as crate.
    let dir = tempfile::tempdir().unwrap();
    let usd = dir.path().join("rook.usd");
    std::fs::copy(&path, &usd).unwrap();
    let m = read_mesh(&usd).unwrap();
    assert_eq!(m.provenance.format, MeshFormat::Usdc);
    assert_eq!(m.positions, mesh.positions);
}

#[test]
fn utah_teapot_usda() {
    let path = shared("utah-teapot.usda");
    let text = std::fs::read_to_string(&path).unwrap();
    let authored: f64 = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("metersPerUnit = "))
        .expect("the teapot authors metersPerUnit")
        .trim()
        .parse()
        .unwrap();
    let (mesh, prims) = read_with_prims(&path).unwrap();
    assert_eq!(mesh.provenance.format, MeshFormat::Usda);
    assert_eq!(mesh.provenance.meters_per_unit, authored);
    assert_eq!(mesh.provenance.up_axis, UpAxis::Y);
    assert_eq!(prims.len(), 1);
    assert_eq!(prims[0].path, "/UtahTeapot/Geometry");
    assert_eq!(mesh.positions.len(), 1_286);
    assert_eq!(mesh.source_polygons, 1_236);
    assert_eq!(mesh.triangles.len(), 2_472);
    assert!(!prims[0].flipped);
    // primvars:rest is float3[] of vertex interpolation.
    for c in ["rest.x", "rest.y", "rest.z"] {
        assert_eq!(mesh.attributes[c].len(), 1_286, "{c}");
    }
    let pxr = pxr_dump(&[&path], false);
    let worst = assert_agrees(&mesh, &prims, &pxr[0]);
    eprintln!("teapot: largest relative difference to pxr {worst:e}");
    // The teapot's rest positions equal its points (no transform, 1 m/unit).
    for (i, p) in mesh.positions.iter().enumerate().step_by(97) {
        let rest = DVec3::new(
            mesh.attributes["rest.x"][i] as f64,
            mesh.attributes["rest.y"][i] as f64,
            mesh.attributes["rest.z"][i] as f64,
        );
        assert!(
            (rest - *p).length() < 1e-6,
            "vertex {i}: rest {rest} point {p}"
        );
    }
}

/// Nested transforms of every op kind, centimeters, Z up, and prims that the
/// default traversal must skip.
const NESTED: &str = r#"#usda 1.0
(
    metersPerUnit = 0.01
    upAxis = "Z"
)

def Xform "World"
{
    double3 xformOp:translate = (10, 0, 0)
    float xformOp:rotateZ = 90
    uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateZ"]

    def Xform "Arm"
    {
        float3 xformOp:scale = (2, 2, 2)
        uniform token[] xformOpOrder = ["xformOp:scale"]

        def Mesh "Tri"
        {
            point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
            int[] faceVertexCounts = [3]
            int[] faceVertexIndices = [0, 1, 2]
        }
    }

    def Mesh "Reset"
    {
        double3 xformOp:translate = (0, 0, 5)
        uniform token[] xformOpOrder = ["!resetXformStack!", "xformOp:translate"]
        point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
    }

    def Scope "Group"
    {
        def Mesh "MatrixOrient"
        {
            matrix4d xformOp:transform = ( (1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (3, 4, 5, 1) )
            quatf xformOp:orient = (0.70710677, 0, 0, 0.70710677)
            uniform token[] xformOpOrder = ["!resetXformStack!", "xformOp:transform", "xformOp:orient"]
            point3f[] points = [(1, 0, 0), (0, 0, 0), (0, 1, 0)]
            int[] faceVertexCounts = [3]
            int[] faceVertexIndices = [0, 1, 2]
        }
    }

    def Mesh "Pivot"
    {
        float3 xformOp:translate:pivot = (0, 1, 0)
        float xformOp:rotateX = 90
        uniform token[] xformOpOrder = ["!resetXformStack!", "xformOp:translate:pivot", "xformOp:rotateX", "!invert!xformOp:translate:pivot"]
        point3f[] points = [(0, 1, 1), (0, 0, 0), (1, 0, 0)]
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
    }

    def Mesh "Euler"
    {
        float3 xformOp:rotateXYZ = (90, 90, 0)
        uniform token[] xformOpOrder = ["!resetXformStack!", "xformOp:rotateXYZ"]
        point3f[] points = [(0, 1, 0), (0, 0, 0), (1, 0, 0)]
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
    }

    def Mesh "Inactive" (
        active = false
    )
    {
        point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
    }
}

over "OverOnly"
{
    def Mesh "Hidden"
    {
        point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
    }
}

class Mesh "Abstract"
{
    point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
    int[] faceVertexCounts = [3]
    int[] faceVertexIndices = [0, 1, 2]
}
"#;

#[test]
fn nested_xforms_units_and_traversal() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "nested.usda", NESTED);
    let (mesh, prims) = read_with_prims(&path).unwrap();
    assert_eq!(mesh.provenance.meters_per_unit, 0.01);
    assert_eq!(mesh.provenance.up_axis, UpAxis::Z);
    let names: Vec<&str> = prims.iter().map(|p| p.path.as_str()).collect();
    assert_eq!(
        names,
        [
            "/World/Arm/Tri",
            "/World/Reset",
            "/World/Group/MatrixOrient",
            "/World/Pivot",
            "/World/Euler"
        ]
    );
    let at = |prim: usize, i: usize| mesh.positions[prims[prim].first_vertex + i];
    // Tri: scale 2, then rotateZ 90, then translate (10, 0, 0), in cm.
    assert!(close(at(0, 1), DVec3::new(0.10, 0.02, 0.0)), "{}", at(0, 1));
    assert!(close(at(0, 2), DVec3::new(0.08, 0.0, 0.0)), "{}", at(0, 2));
    // Reset: only its own translate.
    assert!(close(at(1, 0), DVec3::new(0.0, 0.0, 0.05)), "{}", at(1, 0));
    // Orient (90 degrees about Z) acts first, then the matrix's translation.
    assert!(
        close(at(2, 0), DVec3::new(0.03, 0.05, 0.05)),
        "{}",
        at(2, 0)
    );
    // rotateX 90 about the pivot (0, 1, 0) takes (0, 1, 1) to (0, 0, 0).
    assert!(close(at(3, 0), DVec3::ZERO), "{}", at(3, 0));
    // rotateXYZ turns about X first: (0, 1, 0) -> (0, 0, 1) -> (1, 0, 0).
    assert!(close(at(4, 0), DVec3::new(0.01, 0.0, 0.0)), "{}", at(4, 0));
    assert_eq!(mesh.triangles.len(), 5);

    let pxr = pxr_dump(&[&path], false);
    let worst = assert_agrees(&mesh, &prims, &pxr[0]);
    eprintln!("nested: largest relative difference to pxr {worst:e}");

    // The same stage packaged by pxr as .usdz.
    let usdz = dir.path().join("nested.usdz");
    let run = Command::new(python())
        .arg("-c")
        .arg("import sys; from pxr import UsdUtils; sys.exit(0 if UsdUtils.CreateNewUsdzPackage(sys.argv[1], sys.argv[2]) else 1)")
        .arg(&path)
        .arg(&usdz)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let (z, zprims) = read_with_prims(&usdz).unwrap();
    assert_eq!(z.provenance.format, MeshFormat::Usdz);
    assert_eq!(z.positions, mesh.positions);
    assert_eq!(z.triangles, mesh.triangles);
    assert_eq!(zprims, prims);
    let pxr = pxr_dump(&[&usdz], false);
    assert_agrees(&z, &zprims, &pxr[0]);
}

#[test]
fn holes_winding_and_colors() {
    let dir = tempfile::tempdir().unwrap();
    // Two quads and a triangle; the second quad is a hole. No metersPerUnit:
    // USD's fallback is centimeters.
    let holes = write(
        dir.path(),
        "holes.usda",
        r#"#usda 1.0
def Mesh "Grid"
{
    point3f[] points = [(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 1, 0), (1, 1, 0), (2, 1, 0), (3, 0, 0)]
    int[] faceVertexCounts = [4, 4, 3]
    int[] faceVertexIndices = [0, 1, 4, 3, 1, 2, 5, 4, 2, 6, 5]
    int[] holeIndices = [1]
    color3f[] primvars:displayColor = [(1, 0, 0), (0, 1, 0), (0, 0, 1)] (
        interpolation = "uniform"
    )
}
"#,
    );
    let (mesh, prims) = read_with_prims(&holes).unwrap();
    assert_eq!(mesh.provenance.meters_per_unit, 0.01);
    assert_eq!(mesh.provenance.up_axis, UpAxis::Y);
    assert_eq!(prims[0].faces, 3);
    assert_eq!(prims[0].holes, 1);
    assert_eq!(mesh.source_polygons, 2);
    assert_eq!(mesh.triangles.len(), 3);
    assert!(mesh
        .triangles
        .iter()
        .all(|t| !t.contains(&5) || t.contains(&6)));
    // Uniform colors averaged over every face using the point (holes too).
    let c = mesh.colors.as_ref().unwrap();
    assert_eq!(c[0], Vec3::new(1.0, 0.0, 0.0));
    assert_eq!(c[1], Vec3::new(0.5, 0.5, 0.0));
    assert_eq!(c[6], Vec3::new(0.0, 0.0, 1.0));
    assert!((c[2] - Vec3::new(0.0, 0.5, 0.5)).length() < 1e-6);

    // Winding: rightHanded as is, leftHanded reversed, mirrored reversed,
    // leftHanded and mirrored as is. Plus color and primvar variants.
    let tri = |name: &str, extra: &str| {
        format!(
            "def Mesh \"{name}\"\n{{\n    point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]\n    int[] faceVertexCounts = [3]\n    int[] faceVertexIndices = [0, 1, 2]\n{extra}\n}}\n"
        )
    };
    let text = format!(
        "#usda 1.0\n(\n    metersPerUnit = 1\n)\n{}{}{}{}",
        tri(
            "Right",
            r#"    color3f[] primvars:displayColor = [(0.25, 0.5, 1)]
    float[] primvars:wetness = [0.1, 0.2, 0.3] (
        interpolation = "vertex"
    )
    float2[] primvars:st = [(0, 0), (1, 0), (0, 1)] (
        interpolation = "faceVarying"
    )
    normal3f[] normals = [(0, 0, 2), (0, 0, 1), (0, 0, 1)]"#
        ),
        tri(
            "Left",
            r#"    uniform token orientation = "leftHanded"
    color3f[] primvars:displayColor = [(1, 0, 0), (0, 1, 0)] (
        interpolation = "faceVarying"
    )
    int[] primvars:displayColor:indices = [0, 1, 1]"#
        ),
        tri(
            "Mirrored",
            r#"    float3 xformOp:scale = (-1, 1, 1)
    uniform token[] xformOpOrder = ["xformOp:scale"]
    color3f[] primvars:displayColor = [(0, 0, 0), (0.5, 0.5, 0.5), (1, 1, 1)] (
        interpolation = "vertex"
    )"#
        ),
        tri(
            "LeftMirrored",
            r#"    uniform token orientation = "leftHanded"
    float3 xformOp:scale = (1, 1, -1)
    uniform token[] xformOpOrder = ["xformOp:scale"]"#
        ),
    );
    let path = write(dir.path(), "winding.usda", &text);
    let (mesh, prims) = read_with_prims(&path).unwrap();
    assert_eq!(
        mesh.triangles,
        [[0, 1, 2], [3, 5, 4], [6, 8, 7], [9, 10, 11]]
    );
    assert_eq!(
        prims.iter().map(|p| p.flipped).collect::<Vec<_>>(),
        [false, true, true, false]
    );
    let c = mesh.colors.as_ref().unwrap();
    assert_eq!(c[0..3], [Vec3::new(0.25, 0.5, 1.0); 3]);
    assert_eq!(c[3..6], [Vec3::X, Vec3::Y, Vec3::Y]);
    assert_eq!(c[6..9], [Vec3::ZERO, Vec3::splat(0.5), Vec3::ONE]);
    assert_eq!(c[9..12], [Vec3::ONE; 3], "no displayColor: white");
    assert_eq!(mesh.attributes.keys().collect::<Vec<_>>(), ["wetness"]);
    assert_eq!(mesh.attributes["wetness"][0..3], [0.1, 0.2, 0.3]);
    assert_eq!(mesh.attributes["wetness"][3..], [0.0; 9]);
    let n = mesh.normals.as_ref().unwrap();
    assert_eq!(n[0..3], [Vec3::Z; 3], "normalized");
    assert_eq!(n[3..], [Vec3::ZERO; 9]);
    assert!(close(mesh.positions[7], DVec3::new(-1.0, 0.0, 0.0)));

    let pxr = pxr_dump(&[&holes], false);
    assert_agrees(
        &read_mesh(&holes).unwrap(),
        &read_with_prims(&holes).unwrap().1,
        &pxr[0],
    );
}

#[test]
fn time_samples_and_text_usd() {
    let dir = tempfile::tempdir().unwrap();
    // Points only as samples (the earliest, t = -1, is read); the translate
    // has a default, which wins over its samples.
    let path = write(
        dir.path(),
        "anim.usd",
        r#"#usda 1.0
(
    metersPerUnit = 1
)
def Mesh "Anim"
{
    point3f[] points.timeSamples = {
        3: [(0, 0, 3), (1, 0, 3), (0, 1, 3)],
        -1: [(0, 0, -1), (1, 0, -1), (0, 1, -1)],
    }
    double3 xformOp:translate = (5, 0, 0)
    double3 xformOp:translate.timeSamples = {
        0: (7, 0, 0),
    }
    uniform token[] xformOpOrder = ["xformOp:translate"]
    int[] faceVertexCounts = [3]
    int[] faceVertexIndices = [0, 1, 2]
}
"#,
    );
    let mesh = read_mesh(&path).unwrap();
    assert_eq!(
        mesh.provenance.format,
        MeshFormat::Usda,
        "sniffed text .usd"
    );
    assert_eq!(
        mesh.positions,
        [
            DVec3::new(5.0, 0.0, -1.0),
            DVec3::new(6.0, 0.0, -1.0),
            DVec3::new(5.0, 1.0, -1.0)
        ]
    );
    // pxr at EarliestTime agrees on the points (its translate there is the
    // sample, 7, so only compare the sampled points' z and the offsets).
    let pxr = pxr_dump(&[&path], true);
    let w = &pxr[0].prims[0].world;
    for (ours, theirs) in mesh.positions.iter().zip(w) {
        assert_eq!(ours.z, theirs.z);
        assert_eq!(ours.y, theirs.y);
        assert_eq!(theirs.x - ours.x, 2.0);
    }
}

fn err_of(dir: &Path, name: &str, text: &[u8]) -> ReadError {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    read_mesh(&p).expect_err(name)
}

fn location(e: &ReadError) -> Location {
    match e {
        ReadError::Malformed { location, .. } | ReadError::Unsupported { location, .. } => {
            location.clone()
        }
        ReadError::Io { .. } | ReadError::InvalidMesh { .. } => Location::File,
    }
}

#[test]
fn bad_input_gives_located_errors() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = |body: &str| {
        format!("#usda 1.0\ndef Xform \"W\"\n{{\n    def Mesh \"M\"\n    {{\n{body}\n    }}\n}}\n")
    };
    let good_pts = "point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]";
    let cases: Vec<(String, Location, &str)> = vec![
        (
            mesh(&format!("{good_pts}\nint[] faceVertexCounts = [3]\nint[] faceVertexIndices = [0, 1, 3]")),
            Location::Prim("/W/M".into()),
            "out of range",
        ),
        (
            mesh(&format!("{good_pts}\nint[] faceVertexCounts = [3, 3]\nint[] faceVertexIndices = [0, 1, 2]")),
            Location::Prim("/W/M".into()),
            "sum to 6",
        ),
        (
            mesh("point3f[] points = [(0, 0, 0), (nan, 0, 0), (0, 1, 0)]\nint[] faceVertexCounts = [3]\nint[] faceVertexIndices = [0, 1, 2]"),
            Location::Prim("/W/M".into()),
            "point 1 is not finite",
        ),
        (
            mesh(&format!("{good_pts}\nint[] faceVertexCounts = [3]\nint[] faceVertexIndices = [0, 1, 2]\nint[] holeIndices = [1]")),
            Location::Prim("/W/M".into()),
            "holeIndices[0] = 1",
        ),
        (
            mesh(&format!("{good_pts}\nint[] faceVertexCounts = [2, 1]\nint[] faceVertexIndices = [0, 1, 2]")),
            Location::Prim("/W/M".into()),
            "at least 3",
        ),
        (
            mesh("int[] faceVertexCounts = [3]\nint[] faceVertexIndices = [0, 1, 2]"),
            Location::Prim("/W/M".into()),
            "no points",
        ),
        (
            mesh(&format!("{good_pts}\nint[] faceVertexCounts = [3]\nint[] faceVertexIndices = [0, 1, 2]\ncolor3f[] primvars:displayColor = [(1, 0, 0), (0, 1, 0)] (\n interpolation = \"vertex\"\n)")),
            Location::Prim("/W/M".into()),
            "needs 3",
        ),
        (
            mesh(&format!("{good_pts}\nint[] faceVertexCounts = [3]\nint[] faceVertexIndices = [0, 1, 2]\ndouble3 xformOp:shear = (1, 2, 3)\nuniform token[] xformOpOrder = [\"xformOp:shear\"]")),
            Location::Prim("/W/M".into()),
            "unknown xformOp kind",
        ),
        (
            mesh(&format!("{good_pts}\nint[] faceVertexCounts = [3]\nint[] faceVertexIndices = [0, 1, 2]\nuniform token[] xformOpOrder = [\"xformOp:translate\"]")),
            Location::Prim("/W/M".into()),
            "has no value",
        ),
        (
            "#usda 1.0\ndef Xform \"W\"\n{\n    def Mesh \"M\" {\n int[] faceVertexCounts = [3, \n".into(),
            Location::File,
            "cannot open the USD stage",
        ),
        (
            "#usda 1.0\ndef Xform \"W\"\n{\n}\n".into(),
            Location::File,
            "no UsdGeomMesh prim in the stage",
        ),
        (
            "#usda 1.0\n(\n    upAxis = \"X\"\n)\ndef Mesh \"M\"\n{\n}\n".into(),
            Location::File,
            "upAxis",
        ),
        ("solid cube\nfacet\n".into(), Location::Byte(0), "not a USD file"),
    ];
    for (i, (text, loc, what)) in cases.iter().enumerate() {
        let err = err_of(dir.path(), &format!("case{i}.usda"), text.as_bytes());
        let msg = err.to_string();
        assert_eq!(&location(&err), loc, "case {i}: {msg}");
        assert!(msg.contains(what), "case {i}: {msg}");
        assert!(msg.contains(&format!("case{i}.usda")), "case {i}: {msg}");
    }
}

#[test]
fn corrupt_crate_files_give_errors_not_panics() {
    let bytes = std::fs::read(shared("chess-rook.usdc")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut failures = 0;
    let cases: Vec<(String, Vec<u8>)> = [16usize, 88, 1000, bytes.len() / 2, bytes.len() - 8]
        .iter()
        .map(|&n| (format!("truncated at {n}"), bytes[..n].to_vec()))
        .chain(
            [
                8usize,
                16,
                24,
                bytes.len() - 200,
                bytes.len() - 100,
                bytes.len() - 40,
            ]
            .iter()
            .map(|&at| {
                let mut b = bytes.clone();
                for x in &mut b[at..at + 8] {
                    *x = 0xff;
                }
                (format!("0xff at {at}"), b)
            }),
        )
        .collect();
    for (what, b) in &cases {
        let p = dir.path().join("corrupt.usdc");
        std::fs::write(&p, b).unwrap();
        let outcome = std::panic::catch_unwind(|| read_mesh(&p));
        let result = outcome.unwrap_or_else(|_| panic!("{what}: the reader panicked"));
        if let Err(e) = result {
            assert!(e.to_string().contains("corrupt.usdc"), "{what}: {e}");
            failures += 1;
        }
    }
    // Every truncation loses the table of contents at the end of the file.
    assert!(
        failures >= 5,
        "only {failures} of {} corruptions detected",
        cases.len()
    );

    // A count far beyond the file (here the PATHS section's path count) must
    // be refused before openusd allocates for it: such an allocation aborts.
    let u64_at = |b: &[u8], at: usize| u64::from_le_bytes(b[at..at + 8].try_into().unwrap());
    let toc = u64_at(&bytes, 16) as usize;
    let paths = (0..u64_at(&bytes, toc) as usize)
        .map(|s| toc + 8 + 32 * s)
        .find(|&e| bytes[e..e + 16].starts_with(b"PATHS\0"))
        .map(|e| u64_at(&bytes, e + 16) as usize)
        .expect("the rook has a PATHS section");
    let mut b = bytes.clone();
    b[paths..paths + 8].copy_from_slice(&(1u64 << 45).to_le_bytes());
    let p = dir.path().join("huge-count.usdc");
    std::fs::write(&p, &b).unwrap();
    let err = read_mesh(&p).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("section PATHS") && msg.contains("more than"),
        "{msg}"
    );
    assert_eq!(location(&err), Location::Byte(paths as u64));

    // Random byte changes, biased to the tail where the sections and the
    // table of contents live: each gives a mesh or an error, never a crash.
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let mut errors = 0;
    for it in 0..120 {
        let mut b = bytes.clone();
        for _ in 0..1 + next() % 3 {
            let r = next() as usize;
            let at = if it % 2 == 0 {
                b.len() - 1 - r % 4000
            } else {
                r % b.len()
            };
            b[at] = next() as u8;
        }
        let p = dir.path().join("mutated.usdc");
        std::fs::write(&p, &b).unwrap();
        let outcome = std::panic::catch_unwind(|| read_mesh(&p));
        match outcome.unwrap_or_else(|_| panic!("mutation {it}: the reader panicked")) {
            Ok(m) => assert!(m.validate().is_ok()),
            Err(_) => errors += 1,
        }
    }
    assert!(errors > 0, "no mutation was detected");
}
