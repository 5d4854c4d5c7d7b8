//! The renderer against Mitsuba 3 (scalar_rgb, volpath) on the same scenes,
//! described to both: a sphere of homogeneous medium (a) inside a dielectric
//! under a constant environment and (b) behind an index-matched boundary lit
//! by a point light; (c) a heterogeneous grid medium made from the world
//! grids of one of our own `weather` runs; (d) a thick slab of Jensen et
//! al.'s measured marble, whose total diffuse reflectance per channel must
//! agree within 1 %; (e) the sphere of (a) behind a GGX microfacet boundary,
//! lit by a point light and a dim sky. The images' means agree within 2 % per channel and no
//! pixel differs beyond what both renders' variances allow (two-sided z-test,
//! Bonferroni-corrected, at the 1e-3 level).

mod common;

use common::*;
use glam::DVec3;
use std::path::Path;
use stoneweather::render::{
    render, Boundary, Camera, Coefficients, Environment, GridMedium, Light, Medium, Scene,
    Settings, TwoLobe,
};

const SIGMA_S: [f64; 3] = [6.0, 8.0, 10.0];
const SIGMA_A: [f64; 3] = [0.5, 1.0, 2.0];
const SIZE: usize = 32;

/// A UV sphere of radius `r` as an OBJ file.
fn sphere_obj(path: &Path, r: f64, rings: usize, segments: usize) {
    write_obj(
        &stoneweather::mesh::shapes::uv_sphere(r, rings, segments),
        path,
    );
}

/// Where the camera looks from, and the image.
struct View {
    eye: [f64; 3],
    target: [f64; 3],
    up: [f64; 3],
    fov: f64,
    width: usize,
    height: usize,
}

/// Renders `scene` (whose surface is the OBJ `obj`) through `view` with us at
/// `spp` samples, and with Mitsuba as `spec` describes the medium, lights and
/// sampling; returns the comparison.
fn compare_scene(
    dir: &Path,
    obj: &Path,
    scene: &Scene,
    view: &View,
    spp: usize,
    mut spec: serde_json::Value,
) -> serde_json::Value {
    let camera = Camera::look_at(
        DVec3::from_array(view.eye),
        DVec3::from_array(view.target),
        DVec3::from_array(view.up),
        view.fov,
        view.width as f64 / view.height as f64,
    )
    .unwrap();
    let settings = Settings {
        width: view.width,
        height: view.height,
        spp,
        seed: 1,
    };
    let frame = render(scene, &camera, &settings);
    let ours = dir.join("ours.exr");
    stoneweather::io::exr::write(&ours, &frame).unwrap();
    for (k, v) in [
        ("mesh", serde_json::json!(obj)),
        ("eye", serde_json::json!(view.eye)),
        ("target", serde_json::json!(view.target)),
        ("up", serde_json::json!(view.up)),
        ("fov", serde_json::json!(view.fov)),
        ("width", serde_json::json!(view.width)),
        ("height", serde_json::json!(view.height)),
        ("eta", serde_json::json!(scene.boundary.eta)),
    ] {
        spec[k] = v;
    }
    let spec_path = dir.join("scene.json");
    std::fs::write(&spec_path, spec.to_string()).unwrap();
    json(&run_python(
        &tools_python(),
        &script("mitsuba_compare.py"),
        &[&spec_path, &ours],
    ))
}

fn point_light(point: Option<([f64; 3], [f64; 3])>) -> Vec<Light> {
    point
        .map(|(p, i)| Light::Point {
            position: DVec3::from_array(p),
            intensity: i,
        })
        .into_iter()
        .collect()
}

/// The sphere scenes (a), (b) and (e): a boundary of index `eta` and GGX
/// roughness `alpha`.
fn compare(
    eta: f64,
    alpha: f64,
    env: [f64; 3],
    point: Option<([f64; 3], [f64; 3])>,
) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("sphere.obj");
    sphere_obj(&obj, 0.5, 24, 48);
    let mesh = stoneweather::io::read_mesh(&obj).unwrap();
    let scene = Scene::new(
        &mesh,
        Boundary {
            eta,
            roughness: 1.0,
            alpha,
        },
        Medium::Homogeneous(Coefficients {
            sigma_s: SIGMA_S,
            sigma_a: SIGMA_A,
        }),
        TwoLobe::ISOTROPIC,
        point_light(point),
        Environment::Constant(env),
    );
    let view = View {
        eye: [0.0, 0.0, 3.0],
        target: [0.0; 3],
        up: [0.0, 1.0, 0.0],
        fov: 24.0,
        width: SIZE,
        height: SIZE,
    };
    let mut spec = serde_json::json!({
        "sigma_s": SIGMA_S, "sigma_a": SIGMA_A, "env": env, "spp": 32, "runs": 32,
        "alpha": alpha,
    });
    if let Some((p, i)) = point {
        spec["point"] = serde_json::json!({"position": p, "intensity": i});
    }
    compare_scene(dir.path(), &obj, &scene, &view, 512, spec)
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
    let v = compare(1.5, 0.0, [0.8, 1.0, 1.2], None);
    eprintln!("{v}");
    assert_agrees(&v);
}

#[test]
fn point_lit_sphere_matches_mitsuba() {
    let v = compare(1.0, 0.0, [0.0; 3], Some(([0.0, 2.0, 2.0], [5.0, 5.0, 5.0])));
    eprintln!("{v}");
    assert_agrees(&v);
}

/// (e) The microfacet boundary: the dielectric sphere with GGX roughness 0.3
/// under a dim sky and a point light, whose light reaches the medium only
/// through the rough surface (and glints off it).
#[test]
fn rough_dielectric_sphere_matches_mitsuba() {
    let v = compare(
        1.5,
        0.3,
        [0.2, 0.25, 0.3],
        Some(([0.0, 2.0, 2.0], [5.0, 5.0, 5.0])),
    );
    eprintln!("{v}");
    assert_agrees(&v);
}

/// σt of a cell of density 1, per metre, in scene (c).
const GRID_SIGMA_T: f64 = 60.0;

/// The world grids `density` and `Cd` of a short industrial `weather` run on
/// a box, as a dense grid medium (σt = GRID_SIGMA_T · density, the albedo
/// `Cd`), written for Mitsuba as raw float32 files; returns the medium and
/// the grid's entry of the scene description.
fn weathered_grid(dir: &Path) -> (GridMedium, serde_json::Value) {
    let mesh = dir.join("block.obj");
    write_obj(
        &box_mesh(
            DVec3::new(-0.1, -0.15, -0.05),
            DVec3::new(0.1, 0.15, 0.05),
            [4, 6, 2],
        ),
        &mesh,
    );
    let out = dir.join("weathered");
    stoneweather_ok(&[
        "weather",
        mesh.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--slabs",
        "24",
        "--resolution",
        "8",
        "--environment",
        "industrial",
        "--intensity",
        "200",
        "--years",
        "6",
        "--outputs",
        "vdb",
    ]);
    let grids: Vec<_> = stoneweather::io::vdb::read_vdb(&out.join("weathered.vdb"))
        .unwrap()
        .into_iter()
        .map(|g| g.grid)
        .collect();
    let find = |name: &str| grids.iter().find(|g| g.name == name).unwrap();
    let (density, cd) = (find("density"), find("Cd"));
    let (d_tree, cd_tree) = (density.float_tree().unwrap(), cd.vec3_tree().unwrap());
    let (a, b) = density.stats().bbox.unwrap();
    let dims = [0, 1, 2].map(|k| (b[k] - a[k] + 1) as usize);
    let (mut cells, mut sigma_t, mut albedo) = (Vec::new(), Vec::new(), Vec::new());
    let mut seen = (f32::INFINITY, f32::NEG_INFINITY);
    for k in a[2]..=b[2] {
        for j in a[1]..=b[1] {
            for i in a[0]..=b[0] {
                let d = d_tree.get([i, j, k]).clamp(0.0, 1.0);
                let c = cd_tree.get([i, j, k]).map(|x| x.clamp(0.0, 1.0));
                seen = (seen.0.min(c[1]), seen.1.max(c[1]));
                sigma_t.push(d);
                albedo.extend(c);
                let t = GRID_SIGMA_T * d as f64;
                cells.push(Coefficients {
                    sigma_s: c.map(|x| t * x as f64),
                    sigma_a: c.map(|x| t * (1.0 - x as f64)),
                });
            }
        }
    }
    // The weathered stone is heterogeneous: its albedo varies.
    assert!(seen.1 - seen.0 > 0.05, "albedo range {seen:?}");
    let w = |ijk: [f64; 3]| DVec3::from_array(density.transform.index_to_world(ijk));
    let lo = w([a[0] as f64 - 0.5, a[1] as f64 - 0.5, a[2] as f64 - 0.5]);
    let voxel = (w([1.0, 0.0, 0.0]) - w([0.0; 3])).x;
    let medium = GridMedium::new(lo, voxel, dims, cells).unwrap();
    let (lo, hi) = medium.bounds();
    let raw = |name: &str, v: &[f32]| {
        let path = dir.join(name);
        let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        std::fs::write(&path, bytes).unwrap();
        path
    };
    let spec = serde_json::json!({
        "dims": dims, "lo": lo.to_array(), "hi": hi.to_array(),
        "sigma_t": raw("sigma_t.f32", &sigma_t), "albedo": raw("albedo.f32", &albedo),
        "scale": GRID_SIGMA_T,
    });
    (medium, spec)
}

#[test]
fn heterogeneous_grid_from_a_weathered_volume_matches_mitsuba() {
    let dir = tempfile::tempdir().unwrap();
    let (medium, grid) = weathered_grid(dir.path());
    let (lo, hi) = medium.bounds();
    let obj = dir.path().join("grid-box.obj");
    write_obj(&box_mesh(lo, hi, [1, 1, 1]), &obj);
    let mesh = stoneweather::io::read_mesh(&obj).unwrap();
    let env = [0.3, 0.35, 0.4];
    let point = ([0.5, 0.6, 0.5], [0.6, 0.6, 0.6]);
    let scene = Scene::new(
        &mesh,
        Boundary {
            eta: 1.0,
            roughness: 1.0,
            alpha: 0.0,
        },
        Medium::Grid(Box::new(medium)),
        TwoLobe::ISOTROPIC,
        point_light(Some(point)),
        Environment::Constant(env),
    );
    let center = ((lo + hi) / 2.0).to_array();
    let view = View {
        eye: [0.45, 0.35, 0.75],
        target: center,
        up: [0.0, 1.0, 0.0],
        fov: 30.0,
        width: SIZE,
        height: SIZE,
    };
    let spec = serde_json::json!({
        "grid": grid, "env": env, "spp": 32, "runs": 32,
        "point": {"position": point.0, "intensity": point.1},
    });
    let v = compare_scene(dir.path(), &obj, &scene, &view, 512, spec);
    eprintln!("{v}");
    assert_agrees(&v);
}

/// Jensen et al. 2001's measured marble, per mm.
const MARBLE_SIGMA_S: [f64; 3] = [2.19, 2.62, 3.00];
const MARBLE_SIGMA_A: [f64; 3] = [0.0021, 0.0041, 0.0071];

#[test]
fn measured_marble_slab_reflects_as_in_mitsuba() {
    // A slab 10 cm thick (about 12 diffusion lengths, so effectively
    // semi-infinite) and 40 cm wide, seen from straight above under a white
    // sky: each pixel's radiance is the slab's reflectance for light from
    // the view direction (reciprocity), the Fresnel reflection F(0) = 0.04
    // plus the total diffuse reflectance Rd.
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("slab.obj");
    write_obj(
        &box_mesh(
            DVec3::new(-0.2, -0.1, -0.2),
            DVec3::new(0.2, 0.0, 0.2),
            [1, 1, 1],
        ),
        &obj,
    );
    let mesh = stoneweather::io::read_mesh(&obj).unwrap();
    let per_m = |v: [f64; 3]| v.map(|x| 1000.0 * x);
    let scene = Scene::new(
        &mesh,
        Boundary {
            eta: 1.5,
            roughness: 1.0,
            alpha: 0.0,
        },
        Medium::Homogeneous(Coefficients {
            sigma_s: per_m(MARBLE_SIGMA_S),
            sigma_a: per_m(MARBLE_SIGMA_A),
        }),
        TwoLobe::ISOTROPIC,
        Vec::new(),
        Environment::Constant([1.0; 3]),
    );
    let view = View {
        eye: [0.0, 0.5, 0.0],
        target: [0.0; 3],
        up: [0.0, 0.0, -1.0],
        fov: 2.0,
        width: 4,
        height: 4,
    };
    let spec = serde_json::json!({
        "sigma_s": per_m(MARBLE_SIGMA_S), "sigma_a": per_m(MARBLE_SIGMA_A),
        "env": [1.0, 1.0, 1.0], "spp": 256, "runs": 8, "per_channel": true,
        "rr_depth": 1_000_000, "units": 1000.0,
    });
    let v = compare_scene(dir.path(), &obj, &scene, &view, 4096, spec);
    eprintln!("{v}");
    let specular = 0.04;
    for c in 0..3 {
        let ours = v["ours_mean"][c].as_f64().unwrap() - specular;
        let theirs = v["mitsuba_mean"][c].as_f64().unwrap() - specular;
        let se = v["ours_se"][c]
            .as_f64()
            .unwrap()
            .hypot(v["mitsuba_se"][c].as_f64().unwrap());
        // Marble is white: Rd near 0.8 in every channel, bluer channels
        // absorbing more.
        assert!(theirs > 0.6 && theirs < 0.95, "channel {c}: {v}");
        assert!(
            (ours - theirs).abs() < 0.01 * theirs,
            "channel {c}: Rd {ours} against Mitsuba's {theirs} (standard error {se}): {v}"
        );
        // The comparison resolves 1 %: the standard error is well below it.
        assert!(se < 0.004 * theirs, "channel {c}: {v}");
    }
}
