//! Scene-level tests of the renderer with known answers: furnaces, a pure
//! absorber against its transmittance, the lights' on/off switch, and
//! thread-count independence.

use super::integrator::Flight;
use super::stats::normal_two_sided_p;
use super::*;
use super::{boundary, photon};
use crate::mesh::Mesh;

pub(crate) fn sphere(r: f64, rings: usize, segments: usize) -> Mesh {
    crate::mesh::shapes::uv_sphere(r, rings, segments)
}

fn homogeneous(sigma_s: f64, sigma_a: f64) -> Medium {
    Medium::Homogeneous(Coefficients {
        sigma_s: [sigma_s; 3],
        sigma_a: [sigma_a; 3],
    })
}

fn camera() -> Camera {
    Camera::look_at(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, DVec3::Y, 24.0, 1.0).unwrap()
}

const SMALL: Settings = Settings {
    width: 8,
    height: 8,
    spp: 8,
    seed: 1,
};

/// Every pixel's z-score against `expected` (per pixel and channel), with
/// variance of the pixel's mean the larger of `var` and the render's own
/// sample variance; the two-sided p-value of the worst pixel after a
/// Bonferroni correction over all of them.
fn worst_p(frame: &Frame, expected: impl Fn(usize) -> f64, var: impl Fn(usize) -> f64) -> f64 {
    let n = (frame.beauty.len() * 3) as f64;
    let mut worst: f64 = 1.0;
    for i in 0..frame.beauty.len() {
        for c in 0..3 {
            let diff = frame.beauty[i][c] as f64 - expected(i);
            let var = var(i).max(frame.variance[i][c] as f64);
            let p = if var > 0.0 {
                normal_two_sided_p(diff / var.sqrt())
            } else if diff.abs() < 1e-6 {
                1.0
            } else {
                0.0
            };
            worst = worst.min((p * n).min(1.0));
        }
    }
    worst
}

/// A white furnace: a non-absorbing medium under a uniform white environment
/// gives back exactly the environment, whether the boundary is index-matched
/// or refracts; absorption makes it darker.
#[test]
fn furnace_gives_back_the_environment() {
    let mesh = sphere(0.5, 12, 24);
    for eta in [1.0, 1.5] {
        for tracking in [Tracking::Delta, Tracking::March] {
            let mut scene = Scene::new(
                &mesh,
                Boundary {
                    eta,
                    roughness: 1.0,
                    alpha: 0.0,
                },
                homogeneous(40.0, 0.0),
                TwoLobe::STONE,
                vec![],
                Environment::Constant([1.0; 3]),
            );
            scene.tracking = tracking;
            let f = render(&scene, &camera(), &SMALL);
            assert!(
                f.beauty.iter().any(|p| p[3] == 1.0),
                "the sphere is in view"
            );
            let p = worst_p(&f, |_| 1.0, |_| 0.0);
            assert!(p > 1e-3, "η {eta} {tracking:?}: worst pixel p = {p}");
            // Absorption switched on: the stone's pixels fall below 1.
            scene.medium = homogeneous(40.0, 2.0);
            let g = render(&scene, &camera(), &SMALL);
            let stone: Vec<usize> = (0..g.beauty.len())
                .filter(|&i| g.beauty[i][3] == 1.0)
                .collect();
            let n = stone.len() as f64;
            let mean = stone.iter().map(|&i| g.beauty[i][0] as f64).sum::<f64>() / n;
            let var = stone.iter().map(|&i| g.variance[i][0] as f64).sum::<f64>() / (n * n);
            assert!(
                (1.0 - mean) / var.sqrt() > 5.0,
                "η {eta}: mean {mean} ± {}",
                var.sqrt()
            );
        }
    }
}

/// A pure absorber with an index-matched boundary transmits `exp(-σa L)` of
/// the white environment along a chord of length L. The expected pixel is
/// that integrated over the pixel by quadrature, with the chord from the
/// scene's own intersections.
#[test]
fn pure_absorber_transmits_beer_lambert() {
    let mesh = sphere(0.5, 16, 32);
    let sigma_a = 3.0;
    for tracking in [Tracking::Delta, Tracking::March] {
        let mut scene = Scene::new(
            &mesh,
            Boundary::MATCHED,
            homogeneous(0.0, sigma_a),
            TwoLobe::ISOTROPIC,
            vec![],
            Environment::Constant([1.0; 3]),
        );
        scene.tracking = tracking;
        let cam = camera();
        let settings = Settings { spp: 1024, ..SMALL };
        let f = render(&scene, &cam, &settings);
        let q = 24;
        let expected: Vec<(f64, f64)> = (0..f.beauty.len())
            .map(|i| {
                let (x, y) = (i % f.width, i / f.width);
                let vals: Vec<f64> = (0..q * q)
                    .map(|s| {
                        let u = (x as f64 + ((s % q) as f64 + 0.5) / q as f64) / f.width as f64;
                        let v = (y as f64 + ((s / q) as f64 + 0.5) / q as f64) / f.height as f64;
                        let d = cam.ray(u, v);
                        let Some(a) = scene.bvh.closest_hit(cam.eye, d, 1e-9, f64::INFINITY) else {
                            return 1.0;
                        };
                        let from = cam.eye + d * a.t;
                        let b = scene
                            .bvh
                            .closest_hit(from, d, 1e-7, f64::INFINITY)
                            .map_or(0.0, |b| b.t);
                        (-sigma_a * b).exp()
                    })
                    .collect();
                let mean = vals.iter().sum::<f64>() / vals.len() as f64;
                let var = vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / vals.len() as f64;
                // The quadrature's own error, taken as that of a random mean.
                (mean, var / vals.len() as f64)
            })
            .collect();
        // Each sample returns 1 (transmitted) or 0, so the variance of a pixel's
        // mean is μ(1 - μ)/spp for its expected value μ; the sample variance is
        // zero whenever all of a pixel's few samples agree.
        let spp = settings.spp as f64;
        let p = worst_p(
            &f,
            |i| expected[i].0,
            |i| expected[i].0 * (1.0 - expected[i].0) / spp + expected[i].1,
        );
        assert!(p > 1e-3, "{tracking:?}: worst pixel p = {p}");
        // And the whole image, where a few per cent off would show.
        let (mut diff, mut var) = (0.0, 0.0);
        for (i, e) in expected.iter().enumerate() {
            diff += (0..3).map(|c| f.beauty[i][c] as f64 - e.0).sum::<f64>();
            var += 3.0 * (e.0 * (1.0 - e.0) / spp + e.1);
        }
        let z = diff / var.sqrt();
        assert!(z.abs() < 3.3, "{tracking:?}: image z = {z}");
        // The chord matters: the centre is darker than the rim.
        assert!(
            expected[27].0 < 0.3 && f.beauty[27][0] < 0.3,
            "{:?}",
            f.beauty[27]
        );
    }
}

/// Light from a point light reaches the camera only through the medium's
/// scattering: no light, no image; no scattering, no image.
#[test]
fn point_light_is_seen_through_scattering() {
    let mesh = sphere(0.5, 12, 24);
    let light = Light::Point {
        position: DVec3::new(1.0, 2.0, 2.0),
        intensity: [5.0; 3],
    };
    let make = |medium: Medium, lights: Vec<Light>| {
        Scene::new(
            &mesh,
            Boundary {
                eta: 1.5,
                roughness: 1.0,
                alpha: 0.0,
            },
            medium,
            TwoLobe::STONE,
            lights,
            Environment::Constant([0.0; 3]),
        )
    };
    let lit = render(
        &make(homogeneous(20.0, 0.5), vec![light.clone()]),
        &camera(),
        &SMALL,
    );
    assert!(lit.mean()[0] > 0.01, "{:?}", lit.mean());
    let total: f64 = lit.direct.iter().map(|p| p[0] as f64).sum();
    let indirect: f64 = lit.indirect.iter().map(|p| p[0] as f64).sum();
    assert!(total > 0.0 && indirect > 0.0, "{total} {indirect}");
    let dark = render(&make(homogeneous(20.0, 0.5), vec![]), &camera(), &SMALL);
    assert_eq!(dark.mean(), [0.0; 3]);
    let clear = render(&make(homogeneous(0.0, 0.5), vec![light]), &camera(), &SMALL);
    assert_eq!(clear.mean(), [0.0; 3]);
}

/// The same seed gives the same pixels on one thread and on several; another
/// seed gives other pixels.
#[test]
fn frame_does_not_depend_on_threads() {
    let mesh = sphere(0.5, 8, 16);
    let scene = Scene::new(
        &mesh,
        Boundary {
            eta: 1.5,
            roughness: 1.0,
            alpha: 0.0,
        },
        homogeneous(30.0, 1.0),
        TwoLobe::STONE,
        vec![Light::Sun {
            direction: DVec3::new(0.3, 1.0, 0.5).normalize(),
            irradiance: [2.0; 3],
            half_angle: 0.01,
        }],
        Environment::Constant([0.2, 0.3, 0.4]),
    );
    let run = |threads: usize, seed: u64| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render(&scene, &camera(), &Settings { seed, ..SMALL }))
    };
    let one = run(1, 4);
    assert_eq!(one, run(3, 4));
    assert_ne!(one, run(3, 5));
}

/// A closed, outward-facing box from `lo` to `hi`.
pub(crate) fn cuboid(lo: DVec3, hi: DVec3) -> Mesh {
    let pos: Vec<DVec3> = (0..8)
        .map(|i| {
            DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            )
        })
        .collect();
    let quads = [
        [0, 2, 3, 1], // -z
        [4, 5, 7, 6], // +z
        [0, 4, 6, 2], // -x
        [1, 3, 7, 5], // +x
        [0, 1, 5, 4], // -y
        [2, 6, 7, 3], // +y
    ];
    let tris = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    Mesh::from_triangles(pos, tris)
}

/// Single scattering in a half-space below a refracting boundary, lit by a
/// sun beyond the critical angle of a straight ray out of the stone
/// (Hanrahan and Krueger 1993):
/// `L1 = E (1 - F_i)(1 - F_o)/η² · σs/σt · p · cos θ_i / (cos θ_i' + cos θ_o')`,
/// with the primes the refracted angles inside. The `direct` AOV holds
/// exactly the light scattered once. A straight shadow ray would be totally
/// reflected and give nothing.
#[test]
fn refracted_sun_gives_single_scattering_of_a_half_space() {
    let mesh = cuboid(DVec3::new(-2.0, -1.0, -2.0), DVec3::new(2.0, 0.0, 2.0));
    let (sigma_s, sigma_a, eta) = (60.0, 40.0, 1.5);
    let theta_i: f64 = 60f64.to_radians();
    let sun = DVec3::new(-theta_i.sin(), theta_i.cos(), 0.0);
    let e = 2.0;
    let scene = Scene::new(
        &mesh,
        Boundary {
            eta,
            roughness: 1.0,
            alpha: 0.0,
        },
        homogeneous(sigma_s, sigma_a),
        TwoLobe::STONE,
        vec![Light::Sun {
            direction: sun,
            irradiance: [e; 3],
            half_angle: 0.0,
        }],
        Environment::Constant([0.0; 3]),
    );
    let theta_o: f64 = 30f64.to_radians();
    let eye = DVec3::new(theta_o.sin(), theta_o.cos(), 0.0) * 3.0;
    let cam = Camera::look_at(eye, DVec3::ZERO, DVec3::Y, 2.0, 1.0).unwrap();
    let settings = Settings {
        width: 8,
        height: 8,
        spp: 256,
        seed: 2,
    };
    let f = render(&scene, &cam, &settings);
    let n = DVec3::Y;
    let fresnel = |c: f64| boundary::fresnel_dielectric(c, eta);
    let wt = boundary::refract(-sun, n, eta).unwrap();
    let diffs: Vec<f64> = (0..64)
        .map(|i| {
            let (x, y) = (i % 8, i / 8);
            let d = cam.ray((x as f64 + 0.5) / 8.0, (y as f64 + 0.5) / 8.0);
            let d_in = boundary::refract(d, n, eta).unwrap();
            let p = TwoLobe::STONE.eval(-wt.dot(d_in));
            let l1 = e * (1.0 - fresnel(sun.y)) * (1.0 - fresnel(-d.y)) / (eta * eta) * sigma_s
                / (sigma_s + sigma_a)
                * p
                * sun.y
                / (-wt.y - d_in.y);
            (f.direct[i][1] as f64 - l1) / l1
        })
        .collect();
    let mean = diffs.iter().sum::<f64>() / 64.0;
    let sd = (diffs.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 63.0).sqrt();
    let z = mean / (sd / 8.0);
    assert!(
        z.abs() < 4.0 && mean.abs() < 0.03,
        "relative error {mean} ± {}",
        sd / 8.0
    );
}

/// The photon map's estimate approaches the path-traced one on a sphere of
/// homogeneous medium in a dielectric under a constant environment, as
/// photons grow (the map alone: sparse neighbourhoods are estimated, not
/// handed back to path tracing).
#[test]
fn photon_map_converges_to_path_tracing() {
    let mesh = sphere(0.5, 16, 32);
    let mut scene = Scene::new(
        &mesh,
        Boundary {
            eta: 1.5,
            roughness: 1.0,
            alpha: 0.0,
        },
        homogeneous(8.0, 1.0),
        TwoLobe::STONE,
        vec![],
        Environment::Constant([1.0; 3]),
    );
    let settings = Settings {
        width: 8,
        height: 8,
        spp: 2048,
        seed: 3,
    };
    let reference = render(&scene, &camera(), &settings);
    let stone: Vec<usize> = (0..64).filter(|&i| reference.beauty[i][3] == 1.0).collect();
    let mean =
        |f: &Frame| stone.iter().map(|&i| f.beauty[i][1] as f64).sum::<f64>() / stone.len() as f64;
    let want = mean(&reference);
    let mut errors = Vec::new();
    for photons in [1_000, 10_000, 300_000] {
        let mut map = photon::PhotonMap::build(&scene, photons, 5);
        map.fallback = false;
        scene.photons = Some(map);
        // Looked up at the first collision, where every path still is.
        scene.gather = 1;
        let f = render(&scene, &camera(), &settings);
        errors.push((mean(&f) - want) / want);
    }
    // The bias shrinks with the gathering radius; what is left at 300 000 is
    // the photons' own noise and the two renders' (each about 0.4 %).
    assert!(errors[0].abs() > 0.02, "{errors:?}");
    // With the fallback, the sparse map's neighbourhoods go back to path
    // tracing, and its bias goes with them.
    scene.photons = Some(photon::PhotonMap::build(&scene, 1_000, 5));
    let f = render(&scene, &camera(), &settings);
    let sparse = (mean(&f) - want) / want;
    assert!(sparse.abs() < 0.01, "{sparse} against {errors:?}");
    assert!(
        errors[2].abs() < errors[0].abs() / 2.0 && errors[2].abs() < 0.02,
        "{errors:?}"
    );
}

/// A camera looking straight down at the ground around (x, 0, 0) from 2 m.
fn looking_down(x: f64) -> Camera {
    Camera::look_at(
        DVec3::new(x, 2.0, 0.0),
        DVec3::new(x, 0.0, 0.0),
        DVec3::Z,
        10.0,
        1.0,
    )
    .unwrap()
}

fn ground(albedo: f64) -> Option<super::Ground> {
    Some(super::Ground {
        up: DVec3::Y,
        height: 0.0,
        albedo: [albedo; 3],
    })
}

/// The ground alone is Lambertian: under a uniform sky of radiance L it
/// gives back ρL (one bounce, by the cosine-sampled direction), and under
/// the sun of irradiance E at zenith angle θ it gives ρ E cos θ / π (by the
/// shadow ray); without the ground both views show the black sky.
#[test]
fn the_ground_is_lambertian_under_sky_and_sun() {
    // A small stone far off to the side, out of view.
    let mesh = sphere(0.1, 8, 16);
    let mut scene = Scene::new(
        &mesh,
        Boundary {
            eta: 1.5,
            roughness: 1.0,
            alpha: 0.0,
        },
        homogeneous(40.0, 1.0),
        TwoLobe::STONE,
        vec![],
        Environment::Constant([0.8; 3]),
    );
    scene.ground = ground(0.6);
    let far = looking_down(30.0);
    let f = render(&scene, &far, &SMALL);
    let p = worst_p(&f, |_| 0.6 * 0.8, |_| 0.0);
    assert!(p > 1e-3, "sky: worst pixel p = {p}");
    let zenith = 50f64.to_radians();
    scene.environment = Environment::Constant([0.0; 3]);
    scene.lights = vec![Light::Sun {
        direction: DVec3::new(zenith.sin(), zenith.cos(), 0.0),
        irradiance: [2.0; 3],
        half_angle: 0.0,
    }];
    let f = render(&scene, &far, &SMALL);
    let want = 0.6 * 2.0 * zenith.cos() / std::f64::consts::PI;
    for px in &f.beauty {
        for &v in &px[..3] {
            assert!((v as f64 - want).abs() < 1e-3 * want, "{v} against {want}");
        }
    }
    scene.ground = None;
    let f = render(&scene, &far, &SMALL);
    assert!(f.beauty.iter().all(|px| px[..3] == [0.0; 3]));
}

/// A stone above the ground shadows it: under a sun at the zenith, the
/// ground right below a dense sphere is far darker than open ground, and the
/// shadow goes with the stone.
#[test]
fn the_stone_shadows_the_ground() {
    let mesh = sphere(0.3, 12, 24);
    let mut shifted = mesh.clone();
    for p in &mut shifted.positions {
        p.y += 0.5;
    }
    let sun = vec![Light::Sun {
        direction: DVec3::Y,
        irradiance: [1.0; 3],
        half_angle: 0.0,
    }];
    let mut scene = Scene::new(
        &shifted,
        Boundary {
            eta: 1.0,
            roughness: 1.0,
            alpha: 0.0,
        },
        homogeneous(1.0, 200.0),
        TwoLobe::STONE,
        sun.clone(),
        Environment::Constant([0.0; 3]),
    );
    scene.ground = ground(0.5);
    // The ground below the stone (whose bottom is 0.2 m up), seen from the
    // side under it: the view covers |x| < 0.02, -0.14 < z < 0.1, inside
    // the shadow's disc of 0.3 m.
    let under =
        Camera::look_at(DVec3::new(0.0, 0.15, 1.0), DVec3::ZERO, DVec3::Y, 2.0, 1.0).unwrap();
    let open = 0.5 / std::f64::consts::PI;
    let f = render(&scene, &under, &SMALL);
    let mean = f.mean()[1];
    assert!(
        mean < 0.1 * open,
        "shadow {mean} against open ground {open}"
    );
    // The same view with the stone moved away: open ground.
    let mut away = mesh;
    for p in &mut away.positions {
        p.x += 5.0;
        p.y += 0.5;
    }
    let mut scene = Scene::new(
        &away,
        Boundary {
            eta: 1.0,
            roughness: 1.0,
            alpha: 0.0,
        },
        homogeneous(1.0, 200.0),
        TwoLobe::STONE,
        sun,
        Environment::Constant([0.0; 3]),
    );
    scene.ground = ground(0.5);
    let f = render(&scene, &under, &SMALL);
    assert!((f.mean()[1] - open).abs() < 0.01 * open, "{:?}", f.mean());
}

/// Delta tracking against the majorant grid is unbiased: through a grid
/// medium whose σt varies 60-fold from cell to cell, the share of flights
/// that pass a segment without a collision is its exact transmittance
/// `exp(-τ)`, with the bound taken per cell or as one global majorant.
#[test]
fn majorant_grid_flights_pass_with_the_exact_transmittance() {
    let dims = [8, 8, 8];
    let cells: Vec<Coefficients> = (0..512)
        .map(|n: usize| {
            let t = 1.0 + ((n * 37) % 60) as f64;
            Coefficients {
                sigma_s: [0.7 * t; 3],
                sigma_a: [0.3 * t; 3],
            }
        })
        .collect();
    let grid = GridMedium::new(DVec3::splat(-0.5), 0.125, dims, cells).unwrap();
    let medium = Medium::Grid(Box::new(grid.clone()));
    let mut scene = Scene::new(
        &sphere(0.5, 16, 32),
        Boundary::MATCHED,
        medium,
        TwoLobe::ISOTROPIC,
        vec![],
        Environment::Constant([1.0; 3]),
    );
    let mut rng = Rng::new(11, 0);
    let rays: Vec<(DVec3, f64, f64)> = (0..12)
        .map(|_| {
            let z = 1.0 - 2.0 * rng.uniform();
            let phi = std::f64::consts::TAU * rng.uniform();
            let r = (1.0 - z * z).sqrt();
            let d = DVec3::new(r * phi.cos(), r * phi.sin(), z);
            // A short stretch, so that a fair share of flights get through.
            let t_max = 0.02 + 0.06 * rng.uniform();
            let steps = 20_000;
            let tau: f64 = (0..steps)
                .map(|i| {
                    let k = grid.at(d * ((i as f64 + 0.5) / steps as f64 * t_max));
                    (k.sigma_s[0] + k.sigma_a[0]) * t_max / steps as f64
                })
                .sum();
            (d, t_max, (-tau).exp())
        })
        .collect();
    for cells in [1, 32] {
        scene.set_majorant_cells(cells);
        let n = 4000;
        let mut worst: f64 = 1.0;
        for &(d, t_max, want) in &rays {
            let through = (0..n)
                .filter(|_| {
                    matches!(
                        scene.fly(DVec3::ZERO, d, t_max, 0, &mut rng),
                        Flight::Through
                    )
                })
                .count() as f64
                / n as f64;
            let z = (through - want) / (want * (1.0 - want) / n as f64).sqrt();
            worst = worst.min(normal_two_sided_p(z) * rays.len() as f64);
        }
        assert!(worst > 1e-3, "cells {cells}: worst p {worst}");
    }
    assert_eq!(scene.majorant_dims(), [32, 32, 32]);
}
