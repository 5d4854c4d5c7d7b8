//! The weathered bunny as a scene two renderers can share: a `weather`
//! folder's medium (the quarry's stone at full resolution, changed by the
//! world grids) baked into a dense grid of nearest-cell coefficients inside
//! its weathered surface, and our render of that grid, timed.
//!
//!     cargo run --release --example weathered_grid -- bake DIR CELL_M OUT
//!     cargo run --release --example weathered_grid -- render OUT W H SPP FRAME.exr SEED
//!
//! `bake` writes OUT/surface.obj (metres), OUT/sigma_t.f32 and
//! OUT/albedo.f32 (three little-endian floats per cell, x fastest, σt per
//! metre and σs/σt) and OUT/scene.json (the grid's box and dimensions, the
//! camera that frames the asset, the sky). The phase function is
//! isotropic, so σs is the stone's reduced scattering (the similarity
//! relation keeps the stone's diffuse colour). `render` prints the render's
//! seconds as JSON, the scene built outside the timing.
//!
//! `scripts/bench_mitsuba.sh bunny` times it against Mitsuba 3.

use glam::DVec3;
use std::path::{Path, PathBuf};
use std::time::Instant;
use stoneweather::render::{
    render, Boundary, Camera, Coefficients, Environment, GridMedium, Light, Medium, Scene,
    Settings, TwoLobe,
};

/// The sky's radiance, the only light: Mitsuba's paths cannot bring a delta
/// light (a sun of no angular size) in through a smooth dielectric, since
/// its shadow rays stop at the surface and its escaping paths never hit a
/// direction of measure zero.
const SKY: [f64; 3] = [0.8, 1.0, 1.2];

fn floats(path: &Path) -> Vec<f32> {
    let bytes = std::fs::read(path).expect("the grid is readable");
    bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

fn write_floats(path: &Path, v: &[f32]) {
    let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    std::fs::write(path, bytes).expect("the grid is written");
}

fn bake(dir: &Path, cell: f64, out: &Path) {
    let (mesh, stone, grids) =
        stoneweather::pipeline::render::read_weather_folder(dir).expect("a weather folder");
    let ior = stone.ior();
    let medium = stoneweather::pipeline::render::stone_medium(stone, &grids, &TwoLobe::ISOTROPIC);
    let (lo, hi) = mesh.bounds().expect("a surface");
    let dims = ((hi - lo) / cell)
        .ceil()
        .to_array()
        .map(|n| (n as usize).max(1));
    let (mut sigma_t, mut albedo) = (Vec::new(), Vec::new());
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let p = lo + (DVec3::new(i as f64, j as f64, k as f64) + 0.5) * cell;
                let c = medium.at(p);
                for ch in 0..3 {
                    let t = c.sigma_s[ch] + c.sigma_a[ch];
                    sigma_t.push(t as f32);
                    albedo.push(if t > 0.0 {
                        (c.sigma_s[ch] / t) as f32
                    } else {
                        0.0
                    });
                }
            }
        }
    }
    std::fs::create_dir_all(out).expect("the output folder");
    stoneweather::io::obj_write::write(&out.join("surface.obj"), &mesh).expect("the OBJ");
    write_floats(&out.join("sigma_t.f32"), &sigma_t);
    write_floats(&out.join("albedo.f32"), &albedo);
    // The default view, brought in so that the asset fills the frame.
    let view = stoneweather::pipeline::render::default_view(&mesh, 4, 3).expect("a view");
    let center = (lo + hi) / 2.0;
    let eye = center + (view.eye - center) * 0.5;
    let grid_hi = lo + DVec3::new(dims[0] as f64, dims[1] as f64, dims[2] as f64) * cell;
    let spec = serde_json::json!({
        "dims": dims, "lo": lo.to_array(), "hi": grid_hi.to_array(), "voxel": cell,
        "eta": ior,
        "eye": eye.to_array(), "target": center.to_array(),
        "up": view.up.to_array(), "fov": view.fov,
        "sky": SKY,
    });
    std::fs::write(out.join("scene.json"), spec.to_string()).expect("the scene");
    println!("{spec}");
}

fn render_baked(out: &Path, width: usize, height: usize, spp: usize, frame: &Path, seed: u64) {
    let spec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("scene.json")).expect("scene"))
            .expect("scene JSON");
    let v3 = |k: &str| {
        let a: Vec<f64> = serde_json::from_value(spec[k].clone()).expect("three numbers");
        DVec3::new(a[0], a[1], a[2])
    };
    let dims: [usize; 3] = serde_json::from_value(spec["dims"].clone()).expect("dims");
    let voxel = spec["voxel"].as_f64().expect("voxel");
    let (sigma_t, albedo) = (
        floats(&out.join("sigma_t.f32")),
        floats(&out.join("albedo.f32")),
    );
    let cells: Vec<Coefficients> = sigma_t
        .chunks_exact(3)
        .zip(albedo.chunks_exact(3))
        .map(|(t, a)| Coefficients {
            sigma_s: [0, 1, 2].map(|c| t[c] as f64 * a[c] as f64),
            sigma_a: [0, 1, 2].map(|c| t[c] as f64 * (1.0 - a[c] as f64)),
        })
        .collect();
    let medium = GridMedium::new(v3("lo"), voxel, dims, cells).expect("a grid");
    let mesh = stoneweather::io::read_mesh(&out.join("surface.obj")).expect("the surface");
    let scene = Scene::new(
        &mesh,
        Boundary {
            eta: spec["eta"].as_f64().expect("eta"),
            roughness: 1.0,
            alpha: 0.0,
        },
        Medium::Grid(Box::new(medium)),
        TwoLobe::ISOTROPIC,
        Vec::<Light>::new(),
        Environment::Constant(SKY),
    );
    let camera = Camera::look_at(
        v3("eye"),
        v3("target"),
        v3("up"),
        spec["fov"].as_f64().expect("fov"),
        width as f64 / height as f64,
    )
    .expect("a camera");
    let settings = Settings {
        width,
        height,
        spp,
        seed,
    };
    let start = Instant::now();
    let f = render(&scene, &camera, &settings);
    let seconds = start.elapsed().as_secs_f64();
    stoneweather::io::exr::write(frame, &f).expect("the EXR is written");
    println!("{{\"seconds\": {seconds}, \"spp\": {spp}}}");
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let num = |i: usize| -> usize { a[i].parse().expect("a whole number") };
    match a.get(1).map(String::as_str) {
        Some("bake") if a.len() == 5 => bake(
            Path::new(&a[2]),
            a[3].parse().expect("CELL_M: metres"),
            Path::new(&a[4]),
        ),
        Some("render") if a.len() == 8 => render_baked(
            Path::new(&a[2]),
            num(3),
            num(4),
            num(5),
            &PathBuf::from(&a[6]),
            a[7].parse().expect("SEED"),
        ),
        _ => {
            eprintln!(
                "usage: weathered_grid bake DIR CELL_M OUT | render OUT W H SPP FRAME.exr SEED"
            );
            std::process::exit(2);
        }
    }
}
