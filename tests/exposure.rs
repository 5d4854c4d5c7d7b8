//! Rain wetness, accessibility and deposits on scenes whose answers follow from
//! their geometry: a capped column on a plinth, the Utah teapot's spout, a bowl.

mod common;

use glam::DVec3;
use std::f64::consts::PI;
use stoneweather::exposure::{self, directions::vertex_normals, rain::Directional, Options};
use stoneweather::mesh::{Bvh, Mesh};

fn mesh(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Mesh {
    Mesh::from_triangles(positions, triangles)
}

/// Appends an axis-aligned box with each face an n × n grid of quads, its own
/// vertices per face (so that face vertices have the face's normal), outward.
fn add_box(p: &mut Vec<DVec3>, t: &mut Vec<[u32; 3]>, lo: DVec3, hi: DVec3, n: usize) {
    for axis in 0..3 {
        for side in [0.0, 1.0] {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = p.len() as u32;
            for i in 0..=n {
                for j in 0..=n {
                    let mut q = DVec3::ZERO;
                    q[axis] = if side == 0.0 { lo[axis] } else { hi[axis] };
                    q[u] = lo[u] + (hi[u] - lo[u]) * i as f64 / n as f64;
                    q[v] = lo[v] + (hi[v] - lo[v]) * j as f64 / n as f64;
                    p.push(q);
                }
            }
            let idx = |i: usize, j: usize| base + (i * (n + 1) + j) as u32;
            for i in 0..n {
                for j in 0..n {
                    let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
                    // (u × v) = axis direction: counter-clockwise seen from +axis.
                    if side == 1.0 {
                        t.push([a, b, c]);
                        t.push([a, c, d]);
                    } else {
                        t.push([a, c, b]);
                        t.push([a, d, c]);
                    }
                }
            }
        }
    }
}

/// A plinth, a column on it and a cap overhanging the column by 0.4 m.
fn capped_column() -> Mesh {
    let (mut p, mut t) = (Vec::new(), Vec::new());
    add_box(
        &mut p,
        &mut t,
        DVec3::new(-1.0, 0.0, -1.0),
        DVec3::new(1.0, 0.2, 1.0),
        20,
    );
    add_box(
        &mut p,
        &mut t,
        DVec3::new(-0.3, 0.2, -0.3),
        DVec3::new(0.3, 1.0, 0.3),
        6,
    );
    add_box(
        &mut p,
        &mut t,
        DVec3::new(-0.7, 1.0, -0.7),
        DVec3::new(0.7, 1.1, 0.7),
        14,
    );
    mesh(p, t)
}

fn select<'a>(
    m: &'a Mesh,
    normals: &'a [DVec3],
    f: impl Fn(DVec3, DVec3) -> bool + 'a,
) -> Vec<usize> {
    (0..m.positions.len())
        .filter(|&i| f(m.positions[i], normals[i]))
        .collect()
}

fn stats(map: &[f32], ids: &[usize]) -> (f32, f32) {
    assert!(!ids.is_empty());
    let lo = ids.iter().map(|&i| map[i]).fold(f32::INFINITY, f32::min);
    let hi = ids
        .iter()
        .map(|&i| map[i])
        .fold(f32::NEG_INFINITY, f32::max);
    (lo, hi)
}

/// Rain falling toward +x at 45°.
fn slanted_rain(m: &Mesh) -> Options {
    Options::for_mesh(m)
        .with_rain_dir(DVec3::new(1.0, -1.0, 0.0))
        .unwrap()
}

/// The vertices of the cap's upright face toward +x (`sign` 1) or −x (−1).
fn cap_face(m: &Mesh, n: &[DVec3], sign: f64) -> Vec<usize> {
    select(m, n, move |q, n| {
        n.x * sign > 0.99 && (q.x - 0.7 * sign).abs() < 1e-9 && q.y > 1.02 && q.y < 1.08
    })
}

#[test]
fn rain_from_above_wets_the_top_and_spares_the_underside_and_the_overhang() {
    let m = capped_column();
    let n = vertex_normals(&m);
    // Still air: the rain falls straight down (in its 15° cone).
    let still = Options::for_mesh(&m).with_rain_dir(-DVec3::Y).unwrap();
    let maps = exposure::compute(&m, &still).unwrap();
    let inner = |q: DVec3, lim: f64| q.x.abs() < lim && q.z.abs() < lim;
    let top = select(&m, &n, |q, n| {
        n.y > 0.99 && (q.y - 1.1).abs() < 1e-9 && inner(q, 0.69)
    });
    let bottom = select(&m, &n, |q, n| {
        n.y < -0.99 && q.y.abs() < 1e-9 && inner(q, 0.99)
    });
    let cap_under = select(&m, &n, |q, n| n.y < -0.99 && (q.y - 1.0).abs() < 1e-9);
    let ring = |q: DVec3| q.x.abs().max(q.z.abs());
    let sheltered = select(&m, &n, |q, n| {
        n.y > 0.99 && (q.y - 0.2).abs() < 1e-9 && ring(q) > 0.31 && ring(q) < 0.45
    });
    let open_rim = select(&m, &n, |q, n| {
        n.y > 0.99 && (q.y - 0.2).abs() < 1e-9 && ring(q) > 0.95
    });
    let (top_lo, _) = stats(&maps.wetness, &top);
    assert!(top_lo >= 0.999, "the top is fully wet: {top_lo}");
    assert_eq!(stats(&maps.wetness, &bottom).1, 0.0, "the underside is dry");
    assert_eq!(
        stats(&maps.wetness, &cap_under).1,
        0.0,
        "the cap's underside is dry"
    );
    let (_, sh_hi) = stats(&maps.wetness, &sheltered);
    assert_eq!(sh_hi, 0.0, "the plinth under the overhang is dry");
    let (rim_lo, _) = stats(&maps.wetness, &open_rim);
    assert!(rim_lo > 0.9, "the plinth's open rim is wet: {rim_lo}");
    println!(
        "capped column: top >= {top_lo}, sheltered <= {sh_hi}, open rim >= {rim_lo}, over {} / {} / {} vertices",
        top.len(),
        sheltered.len(),
        open_rim.len()
    );
    for map in [&maps.wetness, &maps.deposit, &maps.salt] {
        assert!(map.iter().all(|v| (0.0..=1.0).contains(v)));
    }
    // The default rain is driven by winds from every side (a 45° cone): it
    // reaches under the overhang, less than the open rim, and the upright
    // sides at 0.18 of the top; undersides stay dry.
    let windy = exposure::compute(&m, &Options::for_mesh(&m)).unwrap();
    let (_, windy_sheltered) = stats(&windy.wetness, &sheltered);
    let (windy_rim, _) = stats(&windy.wetness, &open_rim);
    assert!(
        windy_sheltered > 0.0 && windy_sheltered < 0.8 * windy_rim,
        "sheltered {windy_sheltered}, open rim {windy_rim}"
    );
    assert_eq!(stats(&windy.wetness, &bottom).1, 0.0);
    assert_eq!(stats(&windy.wetness, &cap_under).1, 0.0);
    let upright = select(&m, &n, |q, n| {
        n.x > 0.99 && (q.x - 1.0).abs() < 1e-9 && q.y > 0.05 && q.y < 0.15 && q.z.abs() < 0.8
    });
    let (up_lo, up_hi) = stats(&windy.wetness, &upright);
    assert!(
        up_lo > 0.1 && up_hi < 0.3,
        "upright sides {up_lo} to {up_hi}, expected about 0.18"
    );
    // Slanted rain falling toward +x wets the cap's -x face and not its +x face.
    let slanted = slanted_rain(&m);
    let wet = exposure::compute(&m, &slanted).unwrap().wetness;
    let face = |sign: f64| cap_face(&m, &n, sign);
    assert!(stats(&wet, &face(-1.0)).0 > 0.5, "windward face is wet");
    assert_eq!(stats(&wet, &face(1.0)).1, 0.0, "leeward face is dry");
    assert!(Options::for_mesh(&m).with_rain_dir(DVec3::ZERO).is_err());
}

#[test]
fn the_teapot_spout_shelters_its_inside() {
    let m = stoneweather::io::read_mesh(&common::shared_mesh("teapot.obj")).unwrap();
    let bvh = Bvh::new(&m);
    let rain = Directional::new(-DVec3::Y, 15f64.to_radians(), 128);
    // The spout is the only part between x = 2.4 and 2.6: the centroid of its
    // ring of vertices there lies on the spout's axis, inside the tube.
    let ring: Vec<DVec3> = m
        .positions
        .iter()
        .copied()
        .filter(|p| p.x > 2.4 && p.x < 2.6)
        .collect();
    assert!(ring.len() > 10, "{} spout vertices", ring.len());
    let axis = ring.iter().copied().sum::<DVec3>() / ring.len() as f64;
    let inside = rain.exposure(&bvh, axis, DVec3::Y, 1e-6);
    assert_eq!(
        inside, 0.0,
        "a floor facing up inside the spout at {axis} stays dry"
    );
    // The same floor above the teapot is wet.
    let above = rain.exposure(&bvh, axis + DVec3::Y * 2.0, DVec3::Y, 1e-6);
    assert!(above > 0.999, "{above}");
    // The computed map: the lid is wet, the base dry.
    let n = vertex_normals(&m);
    let maps = exposure::compute(&m, &Options::for_mesh(&m)).unwrap();
    let lid = select(&m, &n, |q, n| q.y > 2.9 && n.y > 0.9);
    let base = select(&m, &n, |q, n| q.y < 0.05 && n.y < -0.9);
    let lid_mean = lid.iter().map(|&i| maps.wetness[i]).sum::<f32>() / lid.len() as f32;
    assert!(lid_mean > 0.9, "lid {lid_mean}");
    if !base.is_empty() {
        assert_eq!(stats(&maps.wetness, &base).1, 0.0);
    }
    // Spout vertices facing down are dry.
    let under_spout = select(&m, &n, |q, n| q.x > 2.2 && q.x < 2.8 && n.y < -0.7);
    assert!(!under_spout.is_empty());
    assert_eq!(stats(&maps.wetness, &under_spout).1, 0.0);
}

/// A bowl of revolution: outer hemisphere of radius 1, inner of radius 0.8, a
/// flat rim between them at y = 0, closed and oriented outward.
fn bowl(segments: usize, rings: usize) -> Mesh {
    let mut profile: Vec<(f64, f64)> = Vec::new();
    for k in 0..=rings {
        let a = PI / 2.0 * k as f64 / rings as f64;
        profile.push((a.sin(), -a.cos())); // outer, bottom to rim
    }
    for k in 1..=4 {
        profile.push((1.0 - 0.05 * k as f64, 0.0)); // rim, outside to inside
    }
    for k in (0..rings).rev() {
        let a = PI / 2.0 * k as f64 / rings as f64;
        profile.push((0.8 * a.sin(), -0.8 * a.cos())); // inner, rim to bottom
    }
    let (mut p, mut t) = (Vec::new(), Vec::new());
    for &(r, y) in &profile {
        for s in 0..segments {
            let ph = 2.0 * PI * s as f64 / segments as f64;
            p.push(DVec3::new(r * ph.cos(), y, r * ph.sin()));
        }
    }
    let idx = |k: usize, s: usize| (k * segments + s % segments) as u32;
    for k in 0..profile.len() - 1 {
        for s in 0..segments {
            let (a, b, c, d) = (idx(k, s), idx(k, s + 1), idx(k + 1, s + 1), idx(k + 1, s));
            for tri in [[a, c, b], [a, d, c]] {
                let [x, y, z] = tri.map(|i| p[i as usize]);
                if (y - x).cross(z - x).length() > 1e-12 {
                    t.push(tri);
                }
            }
        }
    }
    let mut m = mesh(p, t);
    // Orient outward: the outer bottom must face down.
    let n = vertex_normals(&m);
    if n[segments].y > 0.0 {
        for tri in &mut m.triangles {
            tri.swap(1, 2);
        }
    }
    m
}

#[test]
fn the_bowl_is_less_accessible_at_its_inside_bottom_than_at_its_rim() {
    let m = bowl(48, 16);
    let n = vertex_normals(&m);
    let mut opts = Options::for_mesh(&m);
    opts.max_radius = 2.0;
    let maps = exposure::compute(&m, &opts).unwrap();
    let inner_bottom = select(&m, &n, |q, n| {
        q.y < -0.79 && q.y > -0.81 && q.x.hypot(q.z) < 0.2 && n.y > 0.9
    });
    let rim = select(&m, &n, |q, n| q.y.abs() < 1e-9 && n.y > 0.99);
    let (b_lo, b_hi) = stats(&maps.accessibility, &inner_bottom);
    let (r_lo, _) = stats(&maps.accessibility, &rim);
    println!("bowl accessibility: inside bottom {b_lo}..{b_hi}, rim >= {r_lo}");
    assert!(b_hi < 0.5 * r_lo, "inside bottom {b_hi} vs rim {r_lo}");
    // The largest sphere that fits the inside bottom is the inner hemisphere's own
    // (radius 0.8): 0.8 / 2.0, less up to a quarter for the facets.
    assert!(b_hi <= 0.4 + 1e-3 && b_lo > 0.3, "{b_lo}..{b_hi}");
    // Deposits gather in the bowl rather than on the open rim.
    let (_, rim_dep) = stats(&maps.deposit, &rim);
    let (bottom_dep, _) = stats(&maps.deposit, &inner_bottom);
    assert!(bottom_dep > rim_dep, "{bottom_dep} vs {rim_dep}");
}

#[test]
fn maps_are_the_same_on_one_and_two_threads() {
    let m = capped_column();
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| exposure::compute(&m, &Options::for_mesh(&m)).unwrap())
    };
    assert_eq!(run(1), run(2));
}

/// Deposits come from beyond the sky: the soil the rain splashes from the
/// ground soils the stone's base and fades with height (the plinth's
/// underside at the ground takes some, the cap's underside a metre up next
/// to none, as before the splash), and a rain from one side brings the
/// wind's particles to its windward faces.
#[test]
fn the_ground_splashes_the_base_and_the_wind_soils_its_side() {
    let m = capped_column();
    let n = vertex_normals(&m);
    let maps = exposure::compute(&m, &Options::for_mesh(&m)).unwrap();
    let inner = |q: DVec3, lim: f64| q.x.abs() < lim && q.z.abs() < lim;
    let bottom = select(&m, &n, |q, n| {
        n.y < -0.99 && q.y.abs() < 1e-9 && inner(q, 0.9)
    });
    let cap_under = select(&m, &n, |q, n| {
        n.y < -0.99 && (q.y - 1.0).abs() < 1e-9 && !inner(q, 0.4)
    });
    let plinth_side = select(&m, &n, |q, n| {
        n.x > 0.99 && (q.x - 1.0).abs() < 1e-9 && q.y < 0.15 && q.z.abs() < 0.8
    });
    let cap_side = select(&m, &n, |q, n| {
        n.x > 0.99 && (q.x - 0.7).abs() < 1e-9 && q.y > 1.02 && q.y < 1.08
    });
    let (bottom_lo, _) = stats(&maps.deposit, &bottom);
    let (_, under_hi) = stats(&maps.deposit, &cap_under);
    let mean = |ids: &[usize]| ids.iter().map(|&i| maps.deposit[i]).sum::<f32>() / ids.len() as f32;
    let (low, high) = (mean(&plinth_side), mean(&cap_side));
    eprintln!(
        "deposit: plinth underside >= {bottom_lo}, cap underside <= {under_hi}; \
         upright sides: plinth {low:.3}, cap {high:.3}"
    );
    assert!(bottom_lo > 0.2, "the ground splashes the base: {bottom_lo}");
    assert!(under_hi < 0.05, "a metre up the splash is gone: {under_hi}");
    assert!(
        low > high + 0.1,
        "the base's side is soiled more: {low} {high}"
    );
    // Rain falling toward +x: the wind that drives it comes from -x.
    let dep = exposure::compute(&m, &slanted_rain(&m)).unwrap().deposit;
    let face = |sign: f64| {
        let ids = cap_face(&m, &n, sign);
        ids.iter().map(|&i| dep[i]).sum::<f32>() / ids.len() as f32
    };
    let (windward, leeward) = (face(-1.0), face(1.0));
    eprintln!("cap faces' deposit: windward {windward:.3}, leeward {leeward:.3}");
    assert!(windward > 1.4 * leeward, "{windward} {leeward}");
}
