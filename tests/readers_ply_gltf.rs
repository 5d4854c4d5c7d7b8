//! The PLY and glTF readers on real meshes, checked against trimesh (an
//! independent reader in the project's Python venv, `.tools/venv`). These
//! tests fail when the venv is missing: run `scripts/install-test-tools.sh`.

use std::path::{Path, PathBuf};
use std::process::Command;
use stoneweather::io::read_mesh;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn shared(name: &str) -> PathBuf {
    root().join("fixtures/meshes").join(name)
}

fn python(script: &str, args: &[&Path]) {
    let py = root().join(".tools/venv/bin/python");
    let out = Command::new(&py)
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "cannot run {} ({e}); install it with scripts/install-test-tools.sh",
                py.display()
            )
        });
    assert!(
        out.status.success(),
        "trimesh script failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Reads numbers written by numpy.savetxt, one row per line.
fn rows(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split_whitespace().map(|w| w.parse().unwrap()).collect())
        .collect()
}

/// Checks our positions (and triangles, if given) against trimesh's dump.
fn agree(mesh: &stoneweather::mesh::Mesh, verts: &Path, faces: Option<&Path>) -> f64 {
    let theirs = rows(verts);
    assert_eq!(mesh.positions.len(), theirs.len());
    let mut worst = 0.0f64;
    for (p, q) in mesh.positions.iter().zip(&theirs) {
        for k in 0..3 {
            worst = worst.max((p[k] - q[k]).abs());
        }
    }
    eprintln!(
        "{}: {} vertices, largest difference from trimesh {worst:e} m",
        verts.display(),
        theirs.len()
    );
    assert!(worst <= 1e-6, "positions differ from trimesh by {worst}");
    if let Some(faces) = faces {
        let theirs: Vec<[u32; 3]> = rows(faces)
            .iter()
            .map(|r| [r[0] as u32, r[1] as u32, r[2] as u32])
            .collect();
        assert_eq!(mesh.triangles, theirs);
    }
    worst
}

const TO_PLY: &str = r#"
import sys, trimesh, numpy as np
src, out = sys.argv[1], sys.argv[2]
m = trimesh.load(src, process=False, force='mesh')
m.export(out + '/b.ply', encoding='binary')
m.export(out + '/a.ply', encoding='ascii')
for name in ['a', 'b']:
    r = trimesh.load(out + '/' + name + '.ply', process=False)
    np.savetxt(out + '/' + name + '.v.txt', r.vertices, fmt='%.17g')
    np.savetxt(out + '/' + name + '.f.txt', r.faces, fmt='%d')
"#;

#[test]
fn ply_written_by_trimesh_reads_as_trimesh_reads_it() {
    let dir = tempfile::tempdir().unwrap();
    let src = shared("fandisk.obj");
    python(TO_PLY, &[&src, dir.path()]);
    let obj = read_mesh(&src).unwrap();
    for name in ["a", "b"] {
        let ply = dir.path().join(format!("{name}.ply"));
        let mesh = read_mesh(&ply).unwrap();
        assert_eq!(mesh.positions.len(), 6475);
        assert_eq!(mesh.triangles.len(), 12946);
        assert_eq!(mesh.source_polygons, 12946);
        agree(
            &mesh,
            &dir.path().join(format!("{name}.v.txt")),
            Some(&dir.path().join(format!("{name}.f.txt"))),
        );
        // The same vertices as our own OBJ reader gives for the source.
        assert_eq!(mesh.triangles, obj.triangles);
        let worst = mesh
            .positions
            .iter()
            .zip(&obj.positions)
            .map(|(a, b)| (*a - *b).abs().max_element())
            .fold(0.0, f64::max);
        eprintln!("{name}.ply vs our OBJ reader: largest difference {worst:e} m");
        assert!(worst <= 1e-6, "{name}.ply vs OBJ: {worst}");
    }
}

#[test]
fn stanford_bunny_glb() {
    let glb = shared("stanford-bunny.glb");
    let mesh = read_mesh(&glb).unwrap();
    assert_eq!(mesh.positions.len(), 34_834);
    assert_eq!(mesh.triangles.len(), 69_451);
    assert_eq!(mesh.provenance.format, stoneweather::mesh::MeshFormat::Glb);
    let dir = tempfile::tempdir().unwrap();
    python(
        r#"
import sys, trimesh, numpy as np
m = trimesh.load(sys.argv[1], process=False, force='mesh')
np.savetxt(sys.argv[2] + '/v.txt', m.vertices, fmt='%.17g')
np.savetxt(sys.argv[2] + '/f.txt', m.faces, fmt='%d')
"#,
        &[&glb, dir.path()],
    );
    agree(
        &mesh,
        &dir.path().join("v.txt"),
        Some(&dir.path().join("f.txt")),
    );
    // The same surface as the OBJ it was converted from: triangle for
    // triangle, corner for corner, to f32 rounding (trimesh dropped the
    // OBJ's unreferenced vertices). So every stage after the reader sees
    // the OBJ bunny to 1e-7, and the cage tests run on the OBJ alone.
    let obj = read_mesh(&shared("stanford-bunny.obj")).unwrap();
    assert_eq!(obj.triangles.len(), mesh.triangles.len());
    let mut worst = 0.0f64;
    for (a, b) in obj.triangles.iter().zip(&mesh.triangles) {
        for k in 0..3 {
            let (p, q) = (obj.positions[a[k] as usize], mesh.positions[b[k] as usize]);
            worst = worst.max(p.distance(q));
        }
    }
    assert!(
        worst < 1e-7,
        "the glb's corners lie up to {worst} m from the OBJ's"
    );
}
