//! The renderer against Mitsuba 3 (scalar_rgb, volpath) on the same scenes,
//! described to both: a sphere of homogeneous medium (a) inside a dielectric
//! under a constant environment and (b) behind an index-matched boundary lit
//! by a point light. The images' means agree within 2 % per channel and no
//! pixel differs beyond what both renders' variances allow (two-sided z-test,
//! Bonferroni-corrected, at the 1e-3 level).

mod common;

use common::*;
use glam::DVec3;
use std::path::Path;
use stoneweather::render::{
    render, Boundary, Camera, Coefficients, Environment, Light, Medium, Scene, Settings, TwoLobe,
};

const SIGMA_S: [f64; 3] = [6.0, 8.0, 10.0];
const SIGMA_A: [f64; 3] = [0.5, 1.0, 2.0];
const SIZE: usize = 32;

/// A UV sphere of radius `r` as OBJ text, outward-facing.
fn sphere_obj(path: &Path, r: f64, rings: usize, segments: usize) {
    let mut s = String::new();
    s.push_str(&format!("v 0 {r} 0\n"));
    for i in 1..rings {
        let th = std::f64::consts::PI * i as f64 / rings as f64;
        for j in 0..segments {
            let ph = 2.0 * std::f64::consts::PI * j as f64 / segments as f64;
            let (x, y, z) = (th.sin() * ph.cos(), th.cos(), -th.sin() * ph.sin());
            s.push_str(&format!("v {} {} {}\n", x * r, y * r, z * r));
        }
    }
    s.push_str(&format!("v 0 {} 0\n", -r));
    let bottom = 2 + (rings - 1) * segments;
    let ring = |i: usize, j: usize| 2 + (i - 1) * segments + j % segments;
    for j in 0..segments {
        s.push_str(&format!("f 1 {} {}\n", ring(1, j), ring(1, j + 1)));
        s.push_str(&format!(
            "f {} {} {}\n",
            ring(rings - 1, j),
            bottom,
            ring(rings - 1, j + 1)
        ));
    }
    for i in 1..rings - 1 {
        for j in 0..segments {
            let (a, b, c, d) = (
                ring(i, j),
                ring(i, j + 1),
                ring(i + 1, j),
                ring(i + 1, j + 1),
            );
            s.push_str(&format!("f {a} {c} {b}\nf {b} {c} {d}\n"));
        }
    }
    std::fs::write(path, s).unwrap();
}

/// Renders the scene with us and with Mitsuba; returns the comparison.
fn compare(eta: f64, env: [f64; 3], point: Option<([f64; 3], [f64; 3])>) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("sphere.obj");
    sphere_obj(&obj, 0.5, 24, 48);
    let mesh = stoneweather::io::read_mesh(&obj).unwrap();
    let (eye, target, up, fov) = ([0.0, 0.0, 3.0], [0.0; 3], [0.0, 1.0, 0.0], 24.0);
    let lights = point
        .map(|(p, i)| Light::Point {
            position: DVec3::from_array(p),
            intensity: i,
        })
        .into_iter()
        .collect();
    let scene = Scene::new(
        &mesh,
        Boundary {
            eta,
            roughness: 1.0,
        },
        Medium::Homogeneous(Coefficients {
            sigma_s: SIGMA_S,
            sigma_a: SIGMA_A,
        }),
        TwoLobe::ISOTROPIC,
        lights,
        Environment::Constant(env),
    );
    let camera = Camera::look_at(
        DVec3::from_array(eye),
        DVec3::from_array(target),
        DVec3::from_array(up),
        fov,
        1.0,
    )
    .unwrap();
    let settings = Settings {
        width: SIZE,
        height: SIZE,
        spp: 512,
        seed: 1,
    };
    let frame = render(&scene, &camera, &settings);
    let ours = dir.path().join("ours.exr");
    stoneweather::io::exr::write(&ours, &frame).unwrap();
    let mut spec = serde_json::json!({
        "mesh": obj, "eye": eye, "target": target, "up": up, "fov": fov,
        "width": SIZE, "height": SIZE, "eta": eta,
        "sigma_s": SIGMA_S, "sigma_a": SIGMA_A, "env": env,
        "spp": 32, "runs": 32,
    });
    if let Some((p, i)) = point {
        spec["point"] = serde_json::json!({"position": p, "intensity": i});
    }
    let spec_path = dir.path().join("scene.json");
    std::fs::write(&spec_path, spec.to_string()).unwrap();
    json(&run_python(
        &tools_python(),
        &script("mitsuba_compare.py"),
        &[&spec_path, &ours],
    ))
}

fn assert_agrees(v: &serde_json::Value) {
    for c in 0..3 {
        let rel = v["relative"][c].as_f64().unwrap();
        assert!(rel.abs() < 0.02, "channel {c}: {v}");
    }
    assert!(v["worst_p"].as_f64().unwrap() > 1e-3, "{v}");
}

#[test]
fn dielectric_sphere_under_a_constant_sky_matches_mitsuba() {
    let v = compare(1.5, [0.8, 1.0, 1.2], None);
    eprintln!("{v}");
    assert_agrees(&v);
}

#[test]
fn point_lit_sphere_matches_mitsuba() {
    let v = compare(1.0, [0.0; 3], Some(([0.0, 2.0, 2.0], [5.0, 5.0, 5.0])));
    eprintln!("{v}");
    assert_agrees(&v);
}
