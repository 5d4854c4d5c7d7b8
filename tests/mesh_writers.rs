//! The surface mesh writers (glTF binary, OBJ, PLY) on real shared meshes,
//! judged by independent tools: the Khronos glTF validator (node,
//! `.tools/node`) and trimesh (`.tools/venv`), and read back by the crate's
//! own readers. The meshes get area-weighted normals, colors and three
//! attributes computed from the positions, so every value is checkable.
//! These tests fail, not skip, when node, the validator or the venv is
//! missing.

mod common;

use common::{read_f64s, run_python, script, shared_mesh, tools_python};
use glam::{DVec3, Vec3};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use stoneweather::io::{gltf_write, obj_write, ply_write, read_mesh};
use stoneweather::mesh::{Mesh, UpAxis};
use stoneweather::quarry::optics::linear_to_srgb8;

/// The three attributes every test mesh carries, in the writers' name order.
const ATTRS: [&str; 3] = ["decay", "iron_oxide", "moisture"];

/// Adds normals, colors and attributes derived from the positions: colors are
/// the position's place in the bounding box, `decay` the height fraction
/// (along the mesh's up axis), `iron_oxide` = x + 2z in meters, `moisture` the
/// distance from the box center in meters.
fn dress(mut mesh: Mesh) -> Mesh {
    let (lo, hi) = mesh.bounds().expect("a mesh with triangles");
    let size = (hi - lo).max(DVec3::splat(1e-12));
    let center = 0.5 * (lo + hi);
    let up = mesh.provenance.up_axis.vector();
    mesh.normals = Some(mesh.area_weighted_normals());
    mesh.colors = Some(
        mesh.positions
            .iter()
            .map(|p| ((*p - lo) / size).clamp(DVec3::ZERO, DVec3::ONE).as_vec3())
            .collect(),
    );
    let height: Vec<f32> = mesh
        .positions
        .iter()
        .map(|p| ((*p - lo).dot(up) / size.dot(up)) as f32)
        .collect();
    let iron: Vec<f32> = mesh
        .positions
        .iter()
        .map(|p| (p.x + 2.0 * p.z) as f32)
        .collect();
    let moisture: Vec<f32> = mesh
        .positions
        .iter()
        .map(|p| (*p - center).length() as f32)
        .collect();
    mesh.attributes.insert(ATTRS[0].into(), height);
    mesh.attributes.insert(ATTRS[1].into(), iron);
    mesh.attributes.insert(ATTRS[2].into(), moisture);
    mesh
}

/// The three files of `mesh` in `dir`, named `stem.glb`, `stem.obj`, `stem.ply`.
fn write_all(mesh: &Mesh, dir: &Path, stem: &str) -> [PathBuf; 3] {
    let glb = dir.join(format!("{stem}.glb"));
    let obj = dir.join(format!("{stem}.obj"));
    let ply = dir.join(format!("{stem}.ply"));
    gltf_write::write(&glb, mesh).unwrap();
    obj_write::write(&obj, mesh).unwrap();
    ply_write::write_surface(&ply, mesh).unwrap();
    [glb, obj, ply]
}

/// The Khronos validator's report on `path`.
fn validate_gltf(path: &Path) -> Value {
    let out = Command::new("node")
        .arg(script("gltf_validate.js"))
        .arg(path)
        .output()
        .unwrap_or_else(|e| panic!("cannot run node ({e}); it must be installed for this test"));
    assert!(
        out.status.success(),
        "the glTF validator failed on {}:\n{}\n{}",
        path.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("the validator prints JSON")
}

fn assert_valid_gltf(path: &Path) {
    let report = validate_gltf(path);
    let issues = &report["issues"];
    eprintln!(
        "{}: validator errors {}, warnings {}, infos {}, hints {}",
        path.display(),
        issues["numErrors"],
        issues["numWarnings"],
        issues["numInfos"],
        issues["numHints"]
    );
    assert_eq!(issues["numErrors"], 0, "{}", issues["messages"]);
    assert_eq!(issues["numWarnings"], 0, "{}", issues["messages"]);
    assert_eq!(report["info"]["generator"], "stoneweather");
}

/// What trimesh found in a file (see `tests/scripts/trimesh_load.py`).
struct Trimesh {
    summary: Value,
    dir: PathBuf,
}

impl Trimesh {
    fn load(path: &Path, out: &Path) -> Trimesh {
        let stdout = run_python(&tools_python(), &script("trimesh_load.py"), &[&path, &out]);
        let summary: Value = serde_json::from_str(stdout.trim().lines().last().unwrap_or(""))
            .unwrap_or_else(|e| panic!("trimesh_load.py printed no JSON ({e}): {stdout}"));
        Trimesh {
            summary,
            dir: out.to_path_buf(),
        }
    }

    fn has(&self, name: &str) -> bool {
        self.summary["files"]
            .as_array()
            .is_some_and(|f| f.iter().any(|v| v == name))
    }

    fn array(&self, name: &str) -> Vec<f64> {
        assert!(
            self.has(name),
            "trimesh gave no {name}; it gave {}",
            self.summary["files"]
        );
        read_f64s(&self.dir.join(format!("{name}.f64")))
    }

    fn flag(&self, name: &str) -> bool {
        self.summary[name].as_bool().unwrap()
    }
}

/// The largest distance between the expected and the found positions.
fn worst_position(expected: &[DVec3], found: &[f64]) -> f64 {
    assert_eq!(found.len(), 3 * expected.len());
    expected
        .iter()
        .zip(found.chunks_exact(3))
        .map(|(p, q)| (*p - DVec3::new(q[0], q[1], q[2])).length())
        .fold(0.0, f64::max)
}

fn worst_values(expected: &[f32], found: &[f64]) -> f64 {
    assert_eq!(found.len(), expected.len());
    expected
        .iter()
        .zip(found)
        .map(|(a, b)| (f64::from(*a) - b).abs())
        .fold(0.0, f64::max)
}

/// Checks the three files of `mesh` with trimesh and the crate's readers.
/// `expect_glb` are the positions the .glb must hold (rotated to Y up).
fn check_files(mesh: &Mesh, files: &[PathBuf; 3], dir: &Path, closed: bool) {
    let [glb, obj, ply] = files;
    let n = mesh.positions.len();
    let mpu = mesh.provenance.meters_per_unit;
    let up = mesh.provenance.up_axis;
    let extent = {
        let (lo, hi) = mesh.bounds().unwrap();
        (hi - lo)
            .max_element()
            .max(lo.abs().max(hi.abs()).max_element())
    };
    // f32 storage: half an ulp of the largest coordinate, with margin.
    let f32_tol = extent * 1e-6;
    let source: Vec<DVec3> = mesh.positions.iter().map(|p| *p / mpu).collect();
    let y_up: Vec<DVec3> = mesh
        .positions
        .iter()
        .map(|p| gltf_write::to_y_up(*p, up))
        .collect();
    let faces: Vec<f64> = mesh
        .triangles
        .iter()
        .flat_map(|t| t.map(f64::from))
        .collect();
    let colors = mesh.colors.as_ref().unwrap();
    let srgb8: Vec<f64> = colors
        .iter()
        .flat_map(|c| {
            c.to_array()
                .map(|x| f64::from(linear_to_srgb8(f64::from(x))))
        })
        .collect();

    for (path, expected, tol) in [
        (glb, &y_up, f32_tol),
        (obj, &source, extent * 1e-12),
        (ply, &source, f32_tol),
    ] {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let t = Trimesh::load(path, &dir.join(format!("trimesh-{name}")));
        assert_eq!(t.summary["vertices"], n, "{name}: trimesh vertex count");
        assert_eq!(
            t.summary["faces"],
            mesh.triangles.len(),
            "{name}: trimesh face count"
        );
        let worst = worst_position(expected, &t.array("vertices"));
        eprintln!("{name}: trimesh positions differ by at most {worst:e} (tolerance {tol:e})");
        assert!(worst <= tol, "{name}: positions differ by {worst}");
        assert_eq!(t.array("faces"), faces, "{name}: faces differ");
        if closed {
            assert!(
                t.flag("is_watertight"),
                "{name}: trimesh says not watertight"
            );
            assert!(
                t.flag("is_winding_consistent"),
                "{name}: trimesh says the winding is inconsistent"
            );
        }

        if path == glb {
            // glTF COLOR_0 is linear float RGB; trimesh keeps it as stored.
            let expect: Vec<f32> = colors.iter().flat_map(|c| c.to_array()).collect();
            assert_eq!(
                worst_values(&expect, &t.array("material_colors")),
                0.0,
                "{name}: COLOR_0"
            );
        } else {
            // OBJ and PLY hold sRGB-encoded colors; trimesh gives RGBA bytes.
            let rgba = t.array("colors");
            let rgb: Vec<f64> = rgba
                .chunks_exact(4)
                .flat_map(|c| [c[0], c[1], c[2]])
                .collect();
            assert_eq!(rgb.len(), srgb8.len());
            let worst = rgb
                .iter()
                .zip(&srgb8)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            eprintln!("{name}: trimesh sRGB colors differ by at most {worst} (of 255)");
            assert!(worst <= 1.0, "{name}: colors differ by {worst} of 255");
        }

        // The attributes, where the format carries them.
        for a in ATTRS {
            let values = &mesh.attributes[a];
            if path == ply {
                assert_eq!(
                    worst_values(values, &t.array(&format!("ply_{a}"))),
                    0.0,
                    "{name}: {a}"
                );
            } else if path == glb {
                let key = format!("attr_{}", a.to_uppercase());
                let key = if t.has(&key) {
                    key
                } else {
                    format!("attr__{}", a.to_uppercase())
                };
                assert_eq!(worst_values(values, &t.array(&key)), 0.0, "{name}: {a}");
            }
        }
        if path == ply {
            let normals = mesh.normals.as_ref().unwrap();
            for (k, axis) in ["nx", "ny", "nz"].iter().enumerate() {
                let expect: Vec<f32> = normals.iter().map(|v| v[k]).collect();
                assert_eq!(worst_values(&expect, &t.array(&format!("ply_{axis}"))), 0.0);
            }
        }
    }

    // The crate's own readers.
    for (path, expected, tol) in [
        (glb, &y_up, f32_tol),
        (obj, &source, extent * 1e-12),
        (ply, &source, f32_tol),
    ] {
        let back = read_mesh(path).unwrap();
        assert_eq!(back.positions.len(), n, "{}", path.display());
        assert_eq!(back.triangles, mesh.triangles, "{}", path.display());
        let flat: Vec<f64> = back.positions.iter().flat_map(|p| p.to_array()).collect();
        let worst = worst_position(expected, &flat);
        assert!(worst <= tol, "{}: {worst}", path.display());
        let normals = back.normals.as_ref().expect("normals come back");
        let expect_n: Vec<Vec3> = mesh
            .normals
            .as_ref()
            .unwrap()
            .iter()
            .map(|v| {
                let v = if path == glb {
                    gltf_write::to_y_up(v.as_dvec3(), up).as_vec3()
                } else {
                    *v
                };
                // The glTF writer replaces zero normals; compare the others.
                if v == Vec3::ZERO {
                    Vec3::NAN
                } else {
                    v
                }
            })
            .collect();
        let worst_n = expect_n
            .iter()
            .zip(normals)
            .filter(|(a, _)| a.is_finite())
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0f32, f32::max);
        assert!(
            worst_n < 1e-5,
            "{}: normals differ by {worst_n}",
            path.display()
        );
        if path != obj {
            for a in ATTRS {
                let key = if path == glb {
                    a.to_uppercase()
                } else {
                    a.to_string()
                };
                let got = back
                    .attributes
                    .get(&key)
                    .unwrap_or_else(|| panic!("{}: no attribute {key}", path.display()));
                assert_eq!(got, &mesh.attributes[a], "{}: {key}", path.display());
            }
        }
    }
}

fn check_shared(name: &str) -> Mesh {
    let mesh = dress(read_mesh(&shared_mesh(name)).unwrap());
    let dir = tempfile::tempdir().unwrap();
    let stem = name.split('.').next().unwrap();
    let files = write_all(&mesh, dir.path(), stem);
    assert_valid_gltf(&files[0]);
    let closed = mesh.topology().watertight;
    eprintln!("{name}: watertight by the crate's topology: {closed}");
    check_files(&mesh, &files, dir.path(), closed);
    mesh
}

#[test]
fn spot_obj() {
    let mesh = check_shared("spot.obj");
    assert!(mesh.positions.len() > 1000);
}

#[test]
fn fandisk_obj() {
    check_shared("fandisk.obj");
}

/// The rook is read as Y up (its layer says so). Turned into a Z-up mesh here,
/// the OBJ and PLY keep the Z-up frame and the glTF turns it back upright: the
/// .glb must hold the rook's original Y-up positions.
#[test]
fn chess_rook_z_up() {
    let rook = read_mesh(&shared_mesh("chess-rook.usdc")).unwrap();
    assert_eq!(rook.provenance.up_axis, UpAxis::Y);
    let mut z = rook.clone();
    // Y up to Z up: (x, y, z) → (x, −z, y), the inverse of the writer's turn.
    for p in &mut z.positions {
        *p = DVec3::new(p.x, -p.z, p.y);
    }
    z.provenance.up_axis = UpAxis::Z;
    let z = dress(z);
    for (a, b) in rook.positions.iter().zip(&z.positions) {
        assert_eq!(gltf_write::to_y_up(*b, UpAxis::Z), *a);
    }
    let dir = tempfile::tempdir().unwrap();
    let files = write_all(&z, dir.path(), "rook");
    assert_valid_gltf(&files[0]);
    let t = z.topology();
    assert_eq!(t.boundary_edges, 0, "the rook is closed");
    check_files(&z, &files, dir.path(), true);
    // Upright in glTF: the rook is taller along +Y than it is wide.
    let back = read_mesh(&files[0]).unwrap();
    let (lo, hi) = back.bounds().unwrap();
    let size = hi - lo;
    assert!(size.y > size.x && size.y > size.z, "{size}");
}

/// A closed box: trimesh must call all three files watertight with
/// consistent winding.
#[test]
fn closed_box_stays_closed() {
    let mesh = dress(common::box_mesh(
        DVec3::new(-0.5, 0.0, -0.25),
        DVec3::new(0.5, 2.0, 0.25),
        [4, 6, 3],
    ));
    let dir = tempfile::tempdir().unwrap();
    let files = write_all(&mesh, dir.path(), "box");
    assert_valid_gltf(&files[0]);
    check_files(&mesh, &files, dir.path(), true);
}

/// The OBJ writer on a million vertices: every line is there, and the time
/// is printed.
#[test]
fn obj_writer_is_fast() {
    let k = 1000u32;
    let positions: Vec<DVec3> = (0..k * k)
        .map(|i| DVec3::new(f64::from(i % k) * 0.01, 0.0, f64::from(i / k) * 0.01))
        .collect();
    let mut triangles = Vec::with_capacity(2 * (k as usize - 1).pow(2));
    for j in 0..k - 1 {
        for i in 0..k - 1 {
            let a = j * k + i;
            triangles.push([a, a + k, a + 1]);
            triangles.push([a + 1, a + k, a + k + 1]);
        }
    }
    let mut mesh = Mesh::from_triangles(positions, triangles);
    mesh.normals = Some(vec![Vec3::Y; mesh.positions.len()]);
    mesh.colors = Some(vec![Vec3::new(0.3, 0.2, 0.1); mesh.positions.len()]);
    let start = std::time::Instant::now();
    let bytes = obj_write::encode(&mesh).unwrap();
    let obj_s = start.elapsed().as_secs_f64();
    let start = std::time::Instant::now();
    let glb = gltf_write::encode(&mesh).unwrap();
    let glb_s = start.elapsed().as_secs_f64();
    eprintln!(
        "1M vertices, 2M triangles: OBJ {:.1} MB in {obj_s:.2} s, GLB {:.1} MB in {glb_s:.2} s",
        bytes.len() as f64 / 1e6,
        glb.len() as f64 / 1e6
    );
    let text = std::str::from_utf8(&bytes).unwrap();
    let count = |p: &str| text.lines().filter(|l| l.starts_with(p)).count();
    assert_eq!(count("v "), mesh.positions.len());
    assert_eq!(count("vn "), mesh.positions.len());
    assert_eq!(count("f "), mesh.triangles.len());
    assert!(obj_s < 20.0, "the OBJ writer took {obj_s} s");
}
