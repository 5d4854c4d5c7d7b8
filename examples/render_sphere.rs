//! Renders the Mitsuba comparison's scene (a): a sphere of radius 0.5 m of
//! homogeneous medium (σs 6, 8, 10 and σa 0.5, 1, 2 per metre, isotropic)
//! inside a dielectric boundary of η 1.5 under a constant sky (0.8, 1.0,
//! 1.2), seen from 3 m with a 24° field of view, and prints the render's
//! seconds (the surface and scene built outside the timing).
//!
//!     cargo run --release --example render_sphere -- SIZE SPP OUT.exr [SEED]
//!     cargo run --release --example render_sphere -- --obj SPHERE.obj
//!
//! The second form writes the sphere's surface for the other renderer.
//!
//! `scripts/bench_mitsuba.sh` times it against Mitsuba 3 on the same scene.

use glam::DVec3;
use std::time::Instant;
use stoneweather::render::{
    render, Boundary, Camera, Coefficients, Environment, Medium, Scene, Settings, TwoLobe,
};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mesh = stoneweather::mesh::shapes::uv_sphere(0.5, 24, 48);
    if args.len() == 3 && args[1] == "--obj" {
        stoneweather::io::obj_write::write(std::path::Path::new(&args[2]), &mesh)
            .expect("the OBJ is written");
        return;
    }
    if args.len() < 4 {
        eprintln!("usage: render_sphere SIZE SPP OUT.exr [SEED]");
        std::process::exit(2);
    }
    let size: usize = args[1].parse().expect("SIZE: a whole number");
    let spp: usize = args[2].parse().expect("SPP: a whole number");
    let seed: u64 = args
        .get(4)
        .map_or(1, |s| s.parse().expect("SEED: a whole number"));
    let scene = Scene::new(
        &mesh,
        Boundary {
            eta: 1.5,
            roughness: 1.0,
            alpha: 0.0,
        },
        Medium::Homogeneous(Coefficients {
            sigma_s: [6.0, 8.0, 10.0],
            sigma_a: [0.5, 1.0, 2.0],
        }),
        TwoLobe::ISOTROPIC,
        Vec::new(),
        Environment::Constant([0.8, 1.0, 1.2]),
    );
    let camera =
        Camera::look_at(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, DVec3::Y, 24.0, 1.0).unwrap();
    let settings = Settings {
        width: size,
        height: size,
        spp,
        seed,
    };
    let start = Instant::now();
    let frame = render(&scene, &camera, &settings);
    let seconds = start.elapsed().as_secs_f64();
    stoneweather::io::exr::write(std::path::Path::new(&args[3]), &frame)
        .expect("the EXR is written");
    println!("{{\"seconds\": {seconds}, \"spp\": {spp}}}");
}
