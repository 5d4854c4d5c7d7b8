//! The quarry's presets against what their files ask for: mean mineral fractions,
//! the orientation of veins and beds, and reproducibility from the seed.

mod common;

use glam::DVec3;
use stoneweather::quarry::{slice, PatternSpec, Stone, StoneSpec, PRESETS};

/// A deterministic stream of points in the cube [0, side]³ (splitmix64).
fn points(n: usize, side: f64, seed: u64) -> impl Iterator<Item = DVec3> {
    let mut s = seed;
    let mut next = move || {
        s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n).map(move |_| DVec3::new(next(), next(), next()) * side)
}

#[test]
fn every_preset_gives_its_mineral_fractions_within_two_percent() {
    for (name, _) in PRESETS {
        let spec = StoneSpec::preset(name).unwrap();
        let asked = spec.mean_fractions();
        let asked_porosity: f64 = spec.phases.iter().map(|p| p.share * p.porosity).sum();
        let stone = Stone::new(&spec, 42);
        // Enough volume for thousands of grains, or dozens of veins and beds.
        let side = match spec.pattern {
            PatternSpec::Granite { grain, .. } => 40.0 * grain,
            _ => 8.0,
        };
        let n = 60_000;
        let mut sum = vec![0.0; asked.len()];
        let mut porosity = 0.0;
        for p in points(n, side, 7) {
            let s = stone.sample(p);
            for (a, f) in sum.iter_mut().zip(s.fractions) {
                *a += f;
            }
            porosity += s.porosity;
        }
        let mut worst = 0.0f64;
        for (m, (s, a)) in spec.minerals.iter().zip(sum.iter().zip(&asked)) {
            let got = s / n as f64;
            worst = worst.max((got - a).abs());
            assert!(
                (got - a).abs() <= 0.02,
                "{name}: {} is {got:.4}, the preset asks {a:.4}",
                m.name
            );
        }
        let got_porosity = porosity / n as f64;
        assert!(
            (got_porosity - asked_porosity).abs() <= 0.02 * asked_porosity.max(0.01),
            "{name}: porosity {got_porosity} vs {asked_porosity}"
        );
        println!("{name}: largest fraction error {worst:.4}, porosity {got_porosity:.4} (asked {asked_porosity:.4})");
    }
}

/// Principal eigenvector of a symmetric 3×3 matrix (Jacobi rotations).
fn principal_axis(m: [[f64; 3]; 3]) -> (DVec3, [f64; 3]) {
    let mut a = m;
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..50 {
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            let mut b = a;
            for k in 0..3 {
                b[k][p] = c * a[k][p] - s * a[k][q];
                b[k][q] = s * a[k][p] + c * a[k][q];
            }
            a = b;
            for k in 0..3 {
                b[p][k] = c * a[p][k] - s * a[q][k];
                b[q][k] = s * a[p][k] + c * a[q][k];
            }
            a = b;
            for row in v.iter_mut() {
                let (x, y) = (row[p], row[q]);
                row[p] = c * x - s * y;
                row[q] = s * x + c * y;
            }
        }
    }
    let eig = [a[0][0], a[1][1], a[2][2]];
    let k = (0..3).max_by(|&i, &j| eig[i].total_cmp(&eig[j])).unwrap();
    (DVec3::new(v[0][k], v[1][k], v[2][k]), eig)
}

/// The structure tensor `Σ Δ² d dᵀ` of the phase indicator's differences
/// `Δ = f(p + h d) - f(p)` at `n` points spread over the cube [0, side]³, each
/// with its own random direction d: a step crosses a sheet with probability
/// proportional to |d·n|, so the tensor is `aI + b nnᵀ` and its principal axis is
/// the normal n of the sheets the phases form.
fn sheet_normal(stone: &Stone, side: f64, h: f64, n: usize) -> (DVec3, [f64; 3]) {
    let field = |p: DVec3| stone.sample(p).phase as f64;
    let mut j = [[0.0; 3]; 3];
    let dirs = points(4 * n, 2.0, 5)
        .map(|q| q - DVec3::ONE)
        .filter(|q| q.length_squared() <= 1.0 && q.length_squared() > 1e-6)
        .map(|q| q.normalize());
    for (p, d) in points(n, side, 99).zip(dirs) {
        let delta = field(p + d * h) - field(p);
        for (r, row) in j.iter_mut().enumerate() {
            for (c, e) in row.iter_mut().enumerate() {
                *e += delta * delta * d[r] * d[c];
            }
        }
    }
    principal_axis(j)
}

#[test]
fn marble_veins_and_sandstone_beds_run_as_asked() {
    for (name, normal) in [
        ("marble", DVec3::new(1.0, 2.0, 0.5)),
        ("sandstone", DVec3::new(0.0, 1.0, 1.0)),
        ("limestone", DVec3::new(1.0, 0.0, 0.0)),
    ] {
        let mut spec = StoneSpec::preset(name).unwrap();
        match &mut spec.pattern {
            PatternSpec::Marble(l) | PatternSpec::Sandstone(l) => l.normal = normal.to_array(),
            PatternSpec::Limestone { normal: n, .. } => *n = normal.to_array(),
            PatternSpec::Granite { .. } => unreachable!(),
        }
        let stone = Stone::new(&spec, 3);
        let (axis, eig) = sheet_normal(&stone, 6.0, 0.002, 150_000);
        let angle = axis
            .dot(normal.normalize())
            .abs()
            .min(1.0)
            .acos()
            .to_degrees();
        println!("{name}: sheet normal {axis:.3} is {angle:.2} degrees from the asked {normal}, eigenvalues {eig:?}");
        assert!(angle < 10.0, "{name}: {angle} degrees off");
        // Anisotropic: for perfect planes the largest eigenvalue is twice the
        // others (E|c|³ = 1/4 against E|c|(1 - c²)/2 = 1/8 over the sphere).
        let mut e = eig;
        e.sort_by(f64::total_cmp);
        assert!(e[2] > 1.5 * e[1], "{name}: {eig:?}");
    }
    // Granite is isotropic: no axis dominates.
    let stone = Stone::new(&StoneSpec::preset("granite").unwrap(), 3);
    let (_, mut e) = sheet_normal(&stone, 0.4, 0.0005, 100_000);
    e.sort_by(f64::total_cmp);
    println!("granite: eigenvalues {e:?}");
    assert!(e[2] < 1.2 * e[0], "granite {e:?}");
}

#[test]
fn the_same_seed_gives_the_same_bytes_on_any_thread_count() {
    let spec = StoneSpec::preset("granite").unwrap();
    let render = |seed: u64, threads: usize| {
        let stone = Stone::new(&spec, seed);
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| slice::color_slice(&stone, slice::Axis::Z, 0.5, 96))
    };
    let a = render(11, 1);
    assert_eq!(a, render(11, 2));
    assert_ne!(a, render(12, 1), "another seed, another stone");
    for (name, _) in PRESETS {
        let spec = StoneSpec::preset(name).unwrap();
        let bytes = |seed| -> Vec<u8> {
            let stone = Stone::new(&spec, seed);
            points(500, 2.0, 1)
                .flat_map(|p| {
                    let s = stone.sample(p);
                    let mut b = s.density.to_le_bytes().to_vec();
                    b.extend(s.fractions.iter().flat_map(|f| f.to_le_bytes()));
                    b
                })
                .collect()
        };
        assert_eq!(bytes(5), bytes(5), "{name}");
        assert_ne!(bytes(5), bytes(6), "{name}");
    }
}
