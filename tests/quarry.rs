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
            PatternSpec::Marble(m) => m.normal = normal.to_array(),
            PatternSpec::Sandstone(s) => s.normal = normal.to_array(),
            PatternSpec::Limestone(l) => {
                l.normal = normal.to_array();
                // The shells are round by design and would blur the measure of
                // the seams' anisotropy; their orientation is not asked.
                l.fossils = 0.0;
            }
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

/// The phase index every `h` m along the line `p0 + t d`, t in [0, len).
fn phases_along(stone: &Stone, p0: DVec3, d: DVec3, len: f64, h: f64) -> Vec<usize> {
    let n = (len / h) as usize;
    (0..n)
        .map(|i| stone.sample(p0 + d * (i as f64 * h)).phase)
        .collect()
}

/// Runs of `inside` along a sampled line, as (start, end) sample indices, where
/// runs apart by fewer than `bridge` samples are one run (a vein's speckled
/// edge is one vein).
fn runs(inside: &[bool], bridge: usize) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = Vec::new();
    let mut i = 0;
    while i < inside.len() {
        if !inside[i] {
            i += 1;
            continue;
        }
        let start = i;
        while i < inside.len() && inside[i] {
            i += 1;
        }
        match out.last_mut() {
            Some(last) if start - last.1 < bridge => last.1 = i,
            _ => out.push((start, i)),
        }
    }
    out
}

fn mean_and_cv(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt() / mean)
}

/// Start points for lines along `normal`, spread far apart along it (so that
/// the lines cross different beds, which run laterally for meters).
fn line_starts(normal: DVec3, lines: usize, seed: u64) -> Vec<DVec3> {
    points(lines, 1.0, seed)
        .enumerate()
        .map(|(i, q)| q * 3.0 + normal * (i as f64 * 37.0))
        .collect()
}

/// The autocorrelation of `x` at each lag in `lags` (samples), pooled over lines.
fn autocorrelation(lines: &[Vec<f64>], lags: std::ops::Range<usize>) -> Vec<f64> {
    let all: Vec<f64> = lines.iter().flatten().copied().collect();
    let mean = all.iter().sum::<f64>() / all.len() as f64;
    let var = all.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / all.len() as f64;
    lags.map(|lag| {
        let (mut s, mut n) = (0.0, 0usize);
        for x in lines {
            for i in 0..x.len().saturating_sub(lag) {
                s += (x[i] - mean) * (x[i + lag] - mean);
                n += 1;
            }
        }
        s / n as f64 / var
    })
    .collect()
}

/// The largest autocorrelation past its first zero crossing: a periodic
/// pattern comes back to nearly 1 after a period, a random one stays near 0.
fn largest_echo(r: &[f64]) -> (usize, f64) {
    let first_zero = r.iter().position(|&v| v <= 0.0).unwrap_or(r.len());
    r.iter()
        .enumerate()
        .skip(first_zero)
        .map(|(i, &v)| (i, v))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((r.len(), 0.0))
}

/// Gaps between the veins along the normal, and the largest autocorrelation
/// of the vein indicator past its first zero (and its lag, m).
fn vein_spacing(spec: &StoneSpec, normal: DVec3) -> (Vec<f64>, f64, f64) {
    let stone = Stone::new(spec, 3);
    let vein: Vec<bool> = stone
        .phases
        .iter()
        .map(|p| p.name.starts_with("vein"))
        .collect();
    let h = 0.002;
    let (mut gaps, mut signals) = (Vec::new(), Vec::new());
    for p0 in line_starts(normal, 60, 21) {
        let ph = phases_along(&stone, p0, normal, 4.0, h);
        let inside: Vec<bool> = ph.iter().map(|&i| vein[i]).collect();
        let r = runs(&inside, 5);
        gaps.extend(r.windows(2).map(|w| (w[1].0 - w[0].0) as f64 * h));
        signals.push(inside.iter().map(|&b| b as u8 as f64).collect::<Vec<_>>());
    }
    let r = autocorrelation(&signals, 1..500);
    let (lag, echo) = largest_echo(&r);
    (gaps, echo, (lag + 1) as f64 * h)
}

#[test]
fn marble_veins_are_irregularly_spaced_with_no_period() {
    let spec = StoneSpec::preset("marble").unwrap();
    let PatternSpec::Marble(m) = &spec.pattern else {
        panic!("marble is a marble pattern")
    };
    let normal = DVec3::from(m.normal).normalize();
    let (gaps, echo, lag) = vein_spacing(&spec, normal);
    let (mean, cv) = mean_and_cv(&gaps);
    println!(
        "marble: {} vein gaps along the normal, mean {mean:.3} m, CV {cv:.3}; \
         largest autocorrelation past the first zero {echo:.3} at {lag:.3} m",
        gaps.len()
    );
    assert!(gaps.len() > 200, "{} gaps", gaps.len());
    assert!(cv > 0.3, "veins too evenly spaced: CV {cv}");
    assert!(
        echo < 0.2,
        "periodic veins: autocorrelation {echo} at {lag} m"
    );

    // The control: flat, unwarped veins on the level sets (the old look) come
    // back after a spacing, and the measure sees it.
    let mut flat = spec.clone();
    if let PatternSpec::Marble(m) = &mut flat.pattern {
        m.turbulence = 0.0;
        m.warp = 0.0;
        m.veinlets = 0.0;
        m.cloud = 0.0;
    }
    let (_, echo0, lag0) = vein_spacing(&flat, normal);
    println!("marble control, flat veins: autocorrelation {echo0:.3} at {lag0:.3} m");
    assert!(echo0 > 0.2, "flat veins show no period: {echo0}");
}

#[test]
fn sandstone_beds_vary_in_thickness_with_no_period() {
    let spec = StoneSpec::preset("sandstone").unwrap();
    let PatternSpec::Sandstone(s) = &spec.pattern else {
        panic!("sandstone is a sandstone pattern")
    };
    let (normal, spacing) = (DVec3::from(s.normal).normalize(), s.spacing);
    // The preset as it is: the phase index along the bed normal has no period.
    let stone = Stone::new(&spec, 3);
    let h = 0.002;
    let signals: Vec<Vec<f64>> = line_starts(normal, 40, 5)
        .into_iter()
        .map(|p0| {
            phases_along(&stone, p0, normal, 4.0, h)
                .into_iter()
                .map(|i| i as f64)
                .collect()
        })
        .collect();
    let r = autocorrelation(&signals, 1..500);
    let (lag, echo) = largest_echo(&r);
    println!(
        "sandstone: largest autocorrelation of the phase along the normal past the first zero \
         {echo:.3} at {:.3} m",
        (lag + 1) as f64 * h
    );
    assert!(
        echo < 0.2,
        "periodic beds: autocorrelation {echo} at lag {lag}"
    );

    // Bed thickness: without laminae, grading and speckle, and with 48 phases of
    // equal share, two neighbouring beds seldom take the same phase, so each run
    // of one phase along the normal is a bed. Equal beds (thickness_cv = 0) are
    // the control that shows the measure sees evenness.
    let thickness = |cv: f64| {
        let mut plain = spec.clone();
        if let PatternSpec::Sandstone(s) = &mut plain.pattern {
            s.cross_bedded = 0.0;
            s.lamina = 1000.0;
            s.grading = 0.0;
            s.speckle = 0.0;
            s.thickness_cv = cv;
        }
        let bed = plain.phases[1].clone();
        plain.phases = (0..48)
            .map(|i| stoneweather::quarry::PhaseSpec {
                name: format!("bed{i}"),
                share: 1.0 / 48.0,
                ..bed.clone()
            })
            .collect();
        let stone = Stone::new(&plain, 3);
        let h = 0.001;
        let mut lengths = Vec::new();
        for p0 in line_starts(normal, 40, 6) {
            let ph = phases_along(&stone, p0, normal, 3.0, h);
            for k in 0..stone.phases.len() {
                let inside: Vec<bool> = ph.iter().map(|&i| i == k).collect();
                lengths.extend(
                    runs(&inside, 2)
                        .into_iter()
                        // The runs at the ends of the line are cut short.
                        .filter(|&(a, b)| a > 0 && b < ph.len())
                        .map(|(a, b)| (b - a) as f64 * h),
                );
            }
        }
        let (mean, cv) = mean_and_cv(&lengths);
        (lengths.len(), mean, cv)
    };
    let (n, mean, cv) = thickness(s.thickness_cv);
    let (n0, mean0, cv0) = thickness(0.0);
    println!(
        "sandstone: {n} beds, mean {mean:.4} m, CV {cv:.3} (thickness_cv {}); \
         control with equal beds: {n0} beds, mean {mean0:.4} m, CV {cv0:.3}",
        s.thickness_cv
    );
    assert!(n > 500 && n0 > 500, "{n} and {n0} beds");
    for m in [mean, mean0] {
        assert!(
            m > 0.7 * spacing && m < 1.6 * spacing,
            "mean bed {m} m against {spacing} m asked"
        );
    }
    assert!(cv > 0.25, "beds too even: CV {cv}");
    assert!(
        (cv - s.thickness_cv).abs() < 0.2,
        "bed thickness CV {cv}, the preset asks {}",
        s.thickness_cv
    );
    assert!(cv0 < 0.2, "equal beds measure as uneven: CV {cv0}");
}

#[test]
fn granite_grains_come_in_several_sizes() {
    // With 48 phases of equal share, neighbouring grains seldom share a phase,
    // so the runs of one phase along a line are chords of single grains.
    let chords = |spread: f64| {
        let mut spec = StoneSpec::preset("granite").unwrap();
        let PatternSpec::Granite {
            grain, size_spread, ..
        } = &mut spec.pattern
        else {
            panic!("granite is a granite pattern")
        };
        *size_spread = spread;
        let grain = *grain;
        let phase = spec.phases[0].clone();
        spec.phases = (0..48)
            .map(|i| stoneweather::quarry::PhaseSpec {
                name: format!("grain{i}"),
                share: 1.0 / 48.0,
                ..phase.clone()
            })
            .collect();
        let stone = Stone::new(&spec, 3);
        let h = grain / 25.0;
        let mut lengths = Vec::new();
        for p0 in points(60, 40.0 * grain, 8) {
            let ph = phases_along(&stone, p0, DVec3::X, 60.0 * grain, h);
            for k in 0..stone.phases.len() {
                let inside: Vec<bool> = ph.iter().map(|&i| i == k).collect();
                lengths.extend(
                    runs(&inside, 1)
                        .into_iter()
                        .filter(|&(a, b)| a > 0 && b < ph.len())
                        .map(|(a, b)| (b - a) as f64 * h / grain),
                );
            }
        }
        lengths.sort_by(f64::total_cmp);
        let q = |f: f64| lengths[((lengths.len() - 1) as f64 * f) as usize];
        let (mean, cv) = mean_and_cv(&lengths);
        (lengths.len(), mean, cv, q(0.9) / q(0.5))
    };
    let (n, mean, cv, spread) = chords(2.5);
    let (n0, mean0, cv0, spread0) = chords(0.0);
    println!(
        "granite chords: {n}, mean {mean:.3} grains, CV {cv:.3}, p90/p50 {spread:.3}; \
         equal grains (size_spread 0): {n0}, mean {mean0:.3}, CV {cv0:.3}, p90/p50 {spread0:.3}"
    );
    assert!(n > 1000 && n0 > 1000, "{n} and {n0} chords");
    assert!(
        cv > cv0 + 0.06,
        "grain chords vary no more than equal grains': {cv} vs {cv0}"
    );
    assert!(
        spread > spread0 + 0.2,
        "no large grains: p90/p50 {spread} vs {spread0} for equal grains"
    );
}
