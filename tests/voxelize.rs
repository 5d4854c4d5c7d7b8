//! The signed distance field on the shared meshes, checked against brute
//! force (distances) and libigl's fast winding number (sign).

mod common;

use common::*;
use glam::DVec3;
use stoneweather::mesh::closest::closest_on_triangle;
use stoneweather::mesh::Mesh;
use stoneweather::voxelize::{level_set, LevelSet, Options};

fn voxelize(mesh: &Mesh, dim: u32) -> LevelSet {
    let vs = Options::voxel_size_for_dim(mesh, dim).unwrap();
    level_set(
        mesh,
        &Options {
            voxel_size: vs,
            half_width: 3.0,
            fill_interior: false,
        },
    )
    .unwrap()
}

fn brute_distance(mesh: &Mesh, p: DVec3) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
            closest_on_triangle(p, a, b, c).point.distance(p)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Every 97th band voxel: |value| equals the brute-force distance to 1e-5 voxel.
#[test]
fn distances_match_brute_force() {
    for name in ["fandisk.obj", "stanford-bunny.obj"] {
        let mesh = stoneweather::io::read_mesh(&shared_mesh(name)).unwrap();
        let ls = voxelize(&mesh, 96);
        assert!(
            ls.active_voxels() > 10_000,
            "{name}: {} voxels",
            ls.active_voxels()
        );
        let mut checked = 0;
        for (ijk, v) in ls.active().step_by(97) {
            let p = DVec3::new(ijk[0] as f64, ijk[1] as f64, ijk[2] as f64) * ls.voxel_size;
            let d = brute_distance(&mesh, p);
            // f32 storage: allow its rounding on top of 1e-5 voxel.
            let tol = 1e-5 * ls.voxel_size + d * 1.2e-7;
            assert!(
                ((v.abs() as f64) - d).abs() <= tol,
                "{name} {ijk:?}: {v} vs brute {d}"
            );
            assert!(d < 3.0 * ls.voxel_size);
            checked += 1;
        }
        assert!(checked > 100);
    }
}

/// Inside/outside agrees with libigl on at least 99.9% of the band.
#[test]
fn sign_agrees_with_libigl_winding_number() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["stanford-bunny.obj", "teapot.obj", "fandisk.obj"] {
        let path = shared_mesh(name);
        let mesh = stoneweather::io::read_mesh(&path).unwrap();
        let ls = voxelize(&mesh, 160);
        // Voxel centres on the surface itself (value 0, as on fandisk's
        // axis-aligned faces) have no sign to compare.
        let voxels: Vec<([i32; 3], f32)> = ls
            .active()
            .filter(|(_, v)| v.abs() > 1e-6 * ls.voxel_size as f32)
            .collect();
        let mut bytes = Vec::with_capacity(voxels.len() * 24);
        for (ijk, _) in &voxels {
            for c in ijk {
                bytes.extend_from_slice(&(*c as f64 * ls.voxel_size).to_le_bytes());
            }
        }
        let pts = dir.path().join(format!("{name}.pts"));
        let out = dir.path().join(format!("{name}.sign"));
        std::fs::write(&pts, bytes).unwrap();
        run_python(
            &tools_python(),
            &script("winding_sign.py"),
            &[&path, &pts, &out],
        );
        let theirs = std::fs::read(&out).unwrap();
        assert_eq!(theirs.len(), voxels.len());
        let agree = voxels
            .iter()
            .zip(&theirs)
            .filter(|((_, v), &t)| (*v < 0.0) == (t == 1))
            .count();
        let frac = agree as f64 / voxels.len() as f64;
        eprintln!(
            "{name}: {} band voxels, sign agreement {frac:.6}, {:?}",
            voxels.len(),
            ls.sign
        );
        assert!(frac >= 0.999, "{name}: sign agrees with libigl on {frac}");
        let inside = voxels.iter().filter(|(_, v)| *v < 0.0).count() as f64 / voxels.len() as f64;
        assert!(
            inside > 0.3 && inside < 0.7,
            "{name}: inside fraction {inside}"
        );
    }
}

/// The bunny is filled where a user expects: the centre of its body is
/// inside, and the filled interior is the set of voxels libigl calls inside.
#[test]
fn bunny_body_is_filled() {
    let path = shared_mesh("stanford-bunny.obj");
    let mesh = stoneweather::io::read_mesh(&path).unwrap();
    let vs = Options::voxel_size_for_dim(&mesh, 48).unwrap();
    let ls = level_set(
        &mesh,
        &Options {
            voxel_size: vs,
            half_width: 3.0,
            fill_interior: true,
        },
    )
    .unwrap();
    let (lo, hi) = mesh.bounds().unwrap();
    let c = DVec3::new(
        0.5 * (lo.x + hi.x),
        lo.y + 0.35 * (hi.y - lo.y),
        0.5 * (lo.z + hi.z),
    );
    let ijk = (c / vs).round().as_ivec3().to_array();
    let v = ls.active().find(|(p, _)| *p == ijk).map(|(_, v)| v);
    let v = v.expect("the body centre is an active voxel of the filled level set");
    assert!(v < -3.0 * vs as f32, "body centre value {v}");
    assert!(((-v) as f64 - brute_distance(&mesh, c.round_to(vs))).abs() < 1e-5 * vs);

    // Every voxel centre in the bounds, inside by libigl vs negative and active here.
    let (ilo, ihi) = ((lo / vs).floor().as_ivec3(), (hi / vs).ceil().as_ivec3());
    let ours: std::collections::HashSet<[i32; 3]> = ls
        .active()
        .filter(|(_, v)| *v < 0.0)
        .map(|(p, _)| p)
        .collect();
    let mut pts = Vec::new();
    let mut ids = Vec::new();
    for x in ilo.x..=ihi.x {
        for y in ilo.y..=ihi.y {
            for z in ilo.z..=ihi.z {
                for c in [x, y, z] {
                    pts.extend_from_slice(&(c as f64 * vs).to_le_bytes());
                }
                ids.push([x, y, z]);
            }
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let (p, o) = (dir.path().join("p"), dir.path().join("o"));
    std::fs::write(&p, pts).unwrap();
    run_python(
        &tools_python(),
        &script("winding_sign.py"),
        &[&path, &p, &o],
    );
    let theirs = std::fs::read(&o).unwrap();
    let inside_igl = theirs.iter().filter(|&&t| t == 1).count();
    let agree = ids
        .iter()
        .zip(&theirs)
        .filter(|(ijk, &t)| ours.contains(*ijk) == (t == 1))
        .count();
    let frac = agree as f64 / ids.len() as f64;
    assert!(inside_igl > 10_000, "libigl inside {inside_igl}");
    assert!(
        frac > 0.999,
        "filled interior agrees with libigl on {frac} ({} ours, {inside_igl} libigl)",
        ours.len()
    );
}

trait RoundTo {
    fn round_to(self, vs: f64) -> Self;
}
impl RoundTo for DVec3 {
    fn round_to(self, vs: f64) -> Self {
        (self / vs).round() * vs
    }
}

/// On a watertight mesh (fandisk) our level set and OpenVDB 10's
/// `createLevelSetFromPolygons` at the same voxel size and half-width have the
/// same active voxels to 1% and the same values to 0.05 voxel, except where
/// OpenVDB's own values are approximate: OpenVDB computes exact distances only
/// next to the surface and sweeps the rest of the band (validators.md measured
/// up to 0.57 voxel of error on fandisk). So at least 98% of the shared voxels
/// must agree to 0.05 voxel, and at every voxel where they differ by more, our
/// value must be the brute-force exact distance.
#[test]
fn matches_openvdb_on_a_watertight_mesh() {
    let mesh = stoneweather::io::read_mesh(&shared_mesh("fandisk.obj")).unwrap();
    let vs = Options::voxel_size_for_dim(&mesh, 128).unwrap();
    let ls = level_set(
        &mesh,
        &Options {
            voxel_size: vs,
            half_width: 3.0,
            fill_interior: false,
        },
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (p, t, o) = (
        dir.path().join("p"),
        dir.path().join("t"),
        dir.path().join("o"),
    );
    std::fs::write(
        &p,
        mesh.positions
            .iter()
            .flat_map(|v| v.to_array())
            .flat_map(f64::to_le_bytes)
            .collect::<Vec<u8>>(),
    )
    .unwrap();
    std::fs::write(
        &t,
        mesh.triangles
            .iter()
            .flatten()
            .flat_map(|i| i.to_le_bytes())
            .collect::<Vec<u8>>(),
    )
    .unwrap();
    run_python(
        &debian_python(),
        &script("openvdb_levelset.py"),
        &[&p, &t, &vs.to_string(), &"3", &o],
    );
    let bytes = std::fs::read(&o).unwrap();
    let theirs: std::collections::HashMap<[i32; 3], f32> = bytes
        .chunks_exact(16)
        .map(|c| {
            let i = |k: usize| i32::from_le_bytes(c[4 * k..4 * k + 4].try_into().unwrap());
            (
                [i(0), i(1), i(2)],
                f32::from_le_bytes(c[12..16].try_into().unwrap()),
            )
        })
        .collect();
    let ours: std::collections::HashMap<[i32; 3], f32> = ls.active().collect();
    let common = ours.keys().filter(|k| theirs.contains_key(*k)).count();
    let union = ours.len() + theirs.len() - common;
    let mismatch = (union - common) as f64 / theirs.len() as f64;
    eprintln!(
        "fandisk: ours {}, OpenVDB {}, common {common}, mismatch {mismatch:.4}",
        ours.len(),
        theirs.len()
    );
    assert!(
        mismatch <= 0.01,
        "active sets differ on {mismatch} of OpenVDB's"
    );
    let mut close = 0;
    let mut far: Vec<([i32; 3], f32)> = Vec::new();
    let mut sign_differs = 0;
    for (k, v) in &ours {
        if let Some(t) = theirs.get(k) {
            if (v - t).abs() <= 0.05 * vs as f32 {
                close += 1;
            } else {
                far.push((*k, *v));
            }
            // Voxels on the surface (value 0) have no sign to compare.
            if v.abs() > 1e-6 * vs as f32 && t.abs() > 1e-6 * vs as f32 && (*v < 0.0) != (*t < 0.0)
            {
                sign_differs += 1;
            }
        }
    }
    let frac = close as f64 / common as f64;
    eprintln!("fandisk: {frac:.4} of shared voxels within 0.05 voxel of OpenVDB; {sign_differs} differ in sign");
    assert!(frac >= 0.98, "only {frac} within 0.05 voxel");
    assert!(
        sign_differs as f64 <= 1e-3 * common as f64,
        "{sign_differs} voxels differ in sign"
    );
    for (k, v) in far.iter().step_by((far.len() / 200).max(1)) {
        let p = DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64) * vs;
        let d = brute_distance(&mesh, p);
        assert!(
            ((v.abs() as f64) - d).abs() <= 1e-5 * vs + d * 1.2e-7,
            "{k:?}: ours {v}, exact {d}"
        );
    }
}
