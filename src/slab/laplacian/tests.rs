use super::*;

/// A sheared, stretched affine lattice: x = A ξ h.
fn sheared(h: f64) -> impl Fn([i32; 3]) -> Option<DVec3> {
    let a = DMat3::from_cols(
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.6, 0.9, 0.0),
        DVec3::new(-0.3, 0.25, 0.7),
    );
    move |i: [i32; 3]| Some(a * DVec3::new(i[0] as f64, i[1] as f64, i[2] as f64) * h)
}

/// A smooth, non-affine lattice (the kind a curved trilinear slab has).
fn curved(h: f64) -> impl Fn([i32; 3]) -> Option<DVec3> {
    move |i: [i32; 3]| {
        let (u, v, w) = (i[0] as f64 * h, i[1] as f64 * h, i[2] as f64 * h);
        Some(DVec3::new(
            u + 0.3 * v + 0.2 * (2.0 * v).sin() + 0.1 * u * w,
            v + 0.25 * (1.5 * u).sin() + 0.15 * w,
            0.6 * w + 0.1 * u * v + 0.2,
        ))
    }
}

/// A test function: its name, f, and its Laplacian at x0.
type TestFunction = (&'static str, fn(DVec3) -> f64, f64);

/// The paper's fourteen test functions about x0, with their Laplacian at x0.
fn fourteen() -> Vec<TestFunction> {
    vec![
        ("1", |_| 1.0, 0.0),
        ("x", |d| d.x, 0.0),
        ("y", |d| d.y, 0.0),
        ("z", |d| d.z, 0.0),
        ("x2", |d| d.x * d.x, 2.0),
        ("y2", |d| d.y * d.y, 2.0),
        ("z2", |d| d.z * d.z, 2.0),
        ("xy", |d| d.x * d.y, 0.0),
        ("xz", |d| d.x * d.z, 0.0),
        ("yz", |d| d.y * d.z, 0.0),
        ("x3", |d| d.x * d.x * d.x, 0.0),
        ("x2y", |d| d.x * d.x * d.y, 0.0),
        ("xy2", |d| d.x * d.y * d.y, 0.0),
        ("z3", |d| d.z * d.z * d.z, 0.0),
    ]
}

fn apply_fn(
    pos: &impl Fn([i32; 3]) -> Option<DVec3>,
    at: [i32; 3],
    f: impl Fn(DVec3) -> f64,
) -> f64 {
    let st = stencil_at(pos, at).expect("stencil fits");
    let x0 = pos(at).unwrap();
    st.apply(at, |i| f(pos(i).unwrap() - x0))
}

#[test]
fn the_stencil_has_thirteen_distinct_symmetric_points() {
    for s in [[1, 1, 1], [-1, 1, -1], [1, -1, -1]] {
        let o = offsets(s);
        let mut sorted = o.to_vec();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), POINTS);
        // Every point but the centre has its mirror image in the stencil.
        for p in &o[1..] {
            assert!(o.contains(&[-p[0], -p[1], -p[2]]));
        }
        // Exactly 6 axis points and 6 diagonals, one pair per axis pair.
        let axes = o
            .iter()
            .filter(|p| p.iter().map(|c| c.abs()).sum::<i32>() == 1)
            .count();
        let diags = o
            .iter()
            .filter(|p| p.iter().map(|c| c.abs()).sum::<i32>() == 2)
            .count();
        assert_eq!((axes, diags), (6, 6));
    }
}

#[test]
fn exact_on_all_fourteen_polynomials_on_a_sheared_lattice() {
    let h = 0.01;
    let pos = sheared(h);
    for (name, f, want) in fourteen() {
        let got = apply_fn(&pos, [3, -2, 5], f);
        assert!((got - want).abs() < 1e-7, "{name}: {got} vs {want}");
    }
}

#[test]
fn exact_on_quadratics_and_close_on_cubics_on_a_curved_lattice() {
    let h = 0.05;
    let pos = curved(h);
    for (name, f, want) in fourteen() {
        let got = apply_fn(&pos, [2, 3, -1], f);
        let cubic = ["x3", "x2y", "xy2", "z3"].contains(&name);
        let tol = if cubic { 1e-3 } else { 1e-7 };
        assert!((got - want).abs() < tol, "{name}: {got} vs {want}");
    }
    // Any quadratic, not only the monomials about x0.
    let q = |x: DVec3| 3.0 * x.x * x.x - x.y * x.y + 0.5 * x.z * x.z + 2.0 * x.x * x.y - x.z + 4.0;
    let st = stencil_at(&pos, [1, 1, 1]).unwrap();
    let got = st.apply([1, 1, 1], |i| q(pos(i).unwrap()));
    assert!((got - 5.0).abs() < 1e-7, "{got}");
}

#[test]
fn diagonal_weights_are_positive_for_either_shear() {
    for shear in [0.5, -0.5] {
        let pos = move |i: [i32; 3]| {
            Some(DVec3::new(i[0] as f64 + shear * i[1] as f64, i[1] as f64, i[2] as f64) * 0.1)
        };
        let st = stencil_at(pos, [0, 0, 0]).unwrap();
        assert!(
            st.weights[7] > 0.0 && st.weights[8] > 0.0,
            "{shear}: {:?}",
            st.weights
        );
        assert_eq!(st.offsets[7][1], if shear > 0.0 { -1 } else { 1 });
    }
}

#[test]
fn second_order_convergence_on_a_curved_lattice() {
    // f = sin(x) cos(2y) e^{z/2}: Δf = (-1 - 4 + 1/4) f.
    let f = |x: DVec3| x.x.sin() * (2.0 * x.y).cos() * (0.5 * x.z).exp();
    let lap = |x: DVec3| -4.75 * f(x);
    let mut errors = Vec::new();
    for level in 0..4 {
        let h = 0.08 / 2f64.powi(level);
        let pos = curved(h);
        // The same world point region: lattice points at ξ ≈ (0.4, 0.3, 0.2).
        let n = 2i32.pow(level as u32);
        let mut err: f64 = 0.0;
        for at in [
            [5 * n, 4 * n, 2 * n],
            [3 * n, 6 * n, 5 * n],
            [6 * n, 2 * n, 4 * n],
        ] {
            let st = stencil_at(&pos, at).unwrap();
            let got = st.apply(at, |i| f(pos(i).unwrap()));
            err = err.max((got - lap(pos(at).unwrap())).abs());
        }
        errors.push(err);
    }
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(order > 1.8, "errors {errors:?}: order {order}");
    }
}

/// Explicit diffusion du/dt = Δu of a point source on an n³ block of `pos`,
/// border voxels held at 0; returns the second moments about the mean.
fn diffuse(
    pos: &impl Fn([i32; 3]) -> Option<DVec3>,
    n: i32,
    steps: usize,
    dt: f64,
    stencil: impl Fn([i32; 3]) -> Stencil,
) -> DMat3 {
    let idx = |i: [i32; 3]| ((i[0] * n + i[1]) * n + i[2]) as usize;
    let interior = |i: [i32; 3]| i.iter().all(|&c| c >= 2 && c < n - 2);
    let mut u = vec![0.0; (n * n * n) as usize];
    let c = n / 2;
    u[idx([c, c, c])] = 1.0;
    let mut stencils = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                if interior([i, j, k]) {
                    stencils.push(([i, j, k], stencil([i, j, k])));
                }
            }
        }
    }
    for _ in 0..steps {
        let mut next = u.clone();
        for (at, st) in &stencils {
            next[idx(*at)] += dt * st.apply(*at, |i| u[idx(i)]);
        }
        u = next;
    }
    let mass: f64 = u.iter().sum();
    let mut mean = DVec3::ZERO;
    let mut all = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let x = pos([i, j, k]).unwrap();
                let m = u[idx([i, j, k])];
                mean += x * m;
                all.push((x, m));
            }
        }
    }
    mean /= mass;
    let mut cov = DMat3::ZERO;
    for (x, m) in all {
        let d = x - mean;
        cov += DMat3::from_cols(d * d.x, d * d.y, d * d.z) * (m / mass);
    }
    cov
}

#[test]
fn a_point_source_on_a_sheared_lattice_diffuses_isotropically() {
    let h = 1.0;
    let pos = sheared(h);
    let n = 25;
    let (steps, dt) = (60, 0.02);
    let t = steps as f64 * dt;
    let cov = diffuse(&pos, n, steps, dt, |at| stencil_at(&pos, at).unwrap());
    let diag = [cov.col(0).x, cov.col(1).y, cov.col(2).z];
    let mean = (diag[0] + diag[1] + diag[2]) / 3.0;
    for d in diag {
        assert!((d - mean).abs() / mean < 0.02, "{cov:?}");
    }
    for (a, b) in [(0, 1), (0, 2), (1, 2)] {
        assert!(cov.col(a)[b].abs() / mean < 0.02, "{cov:?}");
    }
    // Continuous diffusion spreads variance 2t per axis.
    assert!(
        (mean - 2.0 * t).abs() / (2.0 * t) < 0.02,
        "{mean} vs {}",
        2.0 * t
    );

    // The test has teeth: the 7-point index-space stencil, with the weights of
    // an unsheared lattice, turns the same source into an ellipsoid.
    let naive = |_at: [i32; 3]| Stencil {
        offsets: offsets([1, 1, 1]),
        weights: [
            -6.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ],
    };
    let cov = diffuse(&pos, n, steps, dt, naive);
    let diag = [cov.col(0).x, cov.col(1).y, cov.col(2).z];
    let mean = (diag[0] + diag[1] + diag[2]) / 3.0;
    let spread = diag
        .iter()
        .map(|d| (d - mean).abs() / mean)
        .fold(0.0, f64::max);
    assert!(spread > 0.05, "naive stencil spread {spread}");
}

#[test]
fn gradient_is_exact_on_linear_fields() {
    let pos = curved(0.05);
    let g = DVec3::new(0.3, -1.2, 2.5);
    let f = |x: DVec3| g.dot(x) + 7.0;
    let got = gradient(&pos, |i| Some(f(pos(i).unwrap())), [2, 2, 2]).unwrap();
    assert!((got - g).length() < 1e-9, "{got}");
    // One-sided at a missing neighbour.
    let clipped = |i: [i32; 3]| if i[0] > 2 { None } else { pos(i) };
    let got = gradient(clipped, |i| Some(f(pos(i).unwrap())), [2, 2, 2]).unwrap();
    assert!((got - g).length() < 1e-9);
}

#[test]
fn missing_points_are_dropped_and_quadratics_stay_exact() {
    let pos = sheared(0.1);
    let clipped = |i: [i32; 3]| {
        if i == [1, 1, 0] || i == [-1, -1, 0] {
            None
        } else {
            pos(i)
        }
    };
    let st = stencil_at(clipped, [0, 0, 0]).expect("fits without a diagonal");
    let q = |x: DVec3| x.x * x.x + x.y * x.y + x.z * x.z;
    let got = st.apply([0, 0, 0], |i| q(pos(i).unwrap()));
    assert!((got - 6.0).abs() < 1e-6, "{got}");
    // Too few points: no stencil.
    let sparse = |i: [i32; 3]| if i[2] != 0 || i[1] != 0 { None } else { pos(i) };
    assert!(stencil_at(sparse, [0, 0, 0]).is_none());
}
