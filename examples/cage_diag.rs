//! Diagnostics of the automatic cage: why slabs invert, overlap or miss the
//! surface. `cargo run --release --example cage_diag -- MESH [SLABS [MISSED.txt]]`
//! prints the net's pinches and folded quads, inverted slabs with their
//! corner qualities and extents, overlapping pairs, and where the uncovered
//! surface samples lie (below the inner shell, above the outer, sideways),
//! and for the first few missed samples whose slab cannot be deepened past
//! them, which slabs that would invert; with a third argument it writes the
//! uncovered samples (x y z area) there. With `PROBE=x,y,z` in the
//! environment it also prints the 8 cage vertices nearest that point (their
//! columns' extents and where the columns meet the mesh, in diagonals), the
//! nearest shell quad, what deepening the slab over the point would invert
//! or make overlap, and the point's (u, v, w) in every slab around them.
use glam::DVec3;
use stoneweather::mesh::{Bvh, WindingNumber};
use stoneweather::slab::cage::{self, CageOptions, Target};
use stoneweather::slab::geometry::Slab;
use stoneweather::slab::index::{self, SlabIndex};

/// Winding-number probe distance for the bounding samples, as the cage uses.
const BURY: f64 = 1e-4;
fn main() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let args: Vec<String> = std::env::args().collect();
    let mesh = stoneweather::io::read_mesh(std::path::Path::new(&args[1]))?;
    let n: u32 = args.get(2).map_or(Ok(300), |s| s.parse())?;
    let opts = CageOptions {
        target: Target::Count(n),
        ..Default::default()
    };
    let c = cage::automatic(&mesh, &opts)?;
    let slabs = c.slabs();
    let (lo, hi) = mesh.bounds().unwrap();
    let diag = (hi - lo).length();
    println!(
        "slabs {} diag {diag:.4} rounds {}",
        slabs.len(),
        c.repair_rounds
    );
    let area = mesh.surface_area();
    net_report(&mesh, (area / n as f64).sqrt(), 0.015 * diag);
    // PROBE=x,y,z: the columns and slabs around one point (a missed sample).
    if let Ok(probe) = std::env::var("PROBE") {
        let v: Vec<f64> = probe.split(',').filter_map(|t| t.parse().ok()).collect();
        let &[px, py, pz] = v.as_slice() else {
            anyhow::bail!("PROBE must be x,y,z (three numbers), not {probe:?}");
        };
        let x = DVec3::new(px, py, pz);
        let bvh = Bvh::new(&mesh);
        let mut near: Vec<(f64, usize)> = c
            .surface
            .positions
            .iter()
            .enumerate()
            .map(|(i, p)| (p.distance(x), i))
            .collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0));
        for &(d, i) in near.iter().take(8) {
            let o = c.surface.positions[i];
            let n = c.normals[i];
            let hit = bvh.closest_hit(o, -n, 0.0, diag).map(|h| h.t / diag);
            println!(
                "vertex {i}: {:.4} away, n {n:.3}, inner {:.4} outer {:.4} crossing {hit:.4?} (/diag)",
                d / diag,
                c.inner[i] / diag,
                c.outer[i] / diag
            );
        }
        if let Some(h) = cage::repair::surface_bvh(&c).closest(x) {
            println!(
                "nearest shell quad (the one the coverage raise deepens): {}",
                h.triangle / 2
            );
        }
        // Deepen the slab whose column holds the point (of those with the
        // point below them, the nearest: w closest to 0) 5 % past it: which
        // slabs turn bad, and which pairs overlap?
        let below = slabs
            .iter()
            .enumerate()
            .filter_map(|(si, s)| {
                let inv = s.inverse(x);
                (inv.residual <= 1e-5 * s.size()
                    && (0.0..=1.0).contains(&inv.uvw.x)
                    && (0.0..=1.0).contains(&inv.uvw.y)
                    && inv.uvw.z < 0.0
                    && inv.uvw.z > -2.0)
                    .then_some((inv.uvw.z, si))
            })
            .max_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((_, si)) = below {
            let (_, ds, touched) = deepened(&c, si, x, 1.05);
            for (k, s) in ds.iter().enumerate().filter(|&(k, _)| touched[k]) {
                let (lo, hi) = cage::repair::halves(s);
                println!("deepened {si}: slab {k} J {lo:.3}/{hi:.3}");
            }
            let didx = SlabIndex::new(&ds);
            let pairs = index::overlapping_pairs_around(&ds, &didx, 8, &touched);
            println!("deepened {si}: overlapping pairs {pairs:?}");
        }
        for (si, s) in slabs.iter().enumerate() {
            let q = c.surface.quads[si];
            if !q
                .iter()
                .any(|&v| near.iter().take(8).any(|&(_, i)| i == v as usize))
            {
                continue;
            }
            let inv = s.inverse(x);
            println!(
                "slab {si} {q:?}: uvw {:.3} residual {:.1e} J {:.3?}",
                inv.uvw,
                inv.residual,
                cage::repair::halves(s)
            );
        }
    }
    let mut bad = 0;
    for (i, s) in slabs.iter().enumerate() {
        let (jl, jh) = cage::repair::halves(s);
        if jl <= 0.0 || jh <= 0.0 {
            bad += 1;
            let q = c.surface.quads[i];
            let inn: Vec<f64> = q.iter().map(|&v| c.inner[v as usize] / diag).collect();
            let out: Vec<f64> = q.iter().map(|&v| c.outer[v as usize] / diag).collect();
            let o = q.map(|v| c.outer_point(v as usize));
            let ip = q.map(|v| c.inner_point(v as usize));
            let nn = q.map(|v| c.normals[v as usize]);
            let wo = cage::shell::worst_corner(&o, &nn);
            let wi = cage::shell::worst_corner(&ip, &nn);
            let spread = (0..4)
                .map(|a| nn[a].dot(nn[(a + 1) % 4]))
                .fold(1.0, f64::min);
            if bad <= 15 {
                println!("slab {i}: J lo {jl:.3} hi {jh:.3} outerQ {wo:.2} innerQ {wi:.2} ncos {spread:.2} in {inn:.3?} out {out:.3?}");
            }
        }
    }
    println!("inverted {bad}");
    let idx = SlabIndex::new(&slabs);
    let pairs = index::overlapping_pairs(&slabs, &idx, 8);
    println!(
        "overlaps {}: {:?}",
        pairs.len(),
        &pairs[..pairs.len().min(10)]
    );
    let tris: Vec<[DVec3; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|i| mesh.positions[i as usize]))
        .collect();
    let bvh = Bvh::new(&mesh);
    let wn = WindingNumber::new(&bvh);
    let exposed = index::exposed_samples(&tris, &bvh, &wn, BURY * diag, index::SAMPLE_AREA);
    println!("buried {:.5} sealed {:.5}", exposed.buried, exposed.sealed);
    let samples = exposed.samples;
    let (frac, missed) = index::coverage(&idx, &samples);
    // Classify misses: above the outer shell / below the inner shell / other.
    let shell_tris: Vec<[DVec3; 3]> = c
        .surface
        .quads
        .iter()
        .flat_map(|q| {
            let p = q.map(|i| c.outer_point(i as usize));
            [[p[0], p[1], p[2]], [p[0], p[2], p[3]]]
        })
        .collect();
    let obvh = Bvh::new(&shell_tris[..]);
    let mut hist = [0usize; 6];
    for &m in &missed {
        let x = samples[m].0;
        let h = obvh.closest(x).unwrap();
        let d = h.distance / diag;
        let k = if d < 0.001 {
            0
        } else if d < 0.005 {
            1
        } else if d < 0.01 {
            2
        } else if d < 0.02 {
            3
        } else if d < 0.05 {
            4
        } else {
            5
        };
        hist[k] += 1;
    }
    let dump: String = missed
        .iter()
        .map(|&m| {
            let x = samples[m].0;
            format!("{} {} {} {}\n", x.x, x.y, x.z, samples[m].1)
        })
        .collect();
    if let Some(path) = args.get(3) {
        std::fs::write(path, dump)?;
    }
    // Classify by the slab whose inverse is nearest to the unit cube.
    // Below inner, above outer, sideways, no slab, bad inverse.
    let mut cls = [0usize; 5];
    // Below the inner shell: would deepening that slab's four columns past
    // the sample (by 10 %) invert a slab, make two overlap, or neither?
    let mut why = [0usize; 3]; // inverts, overlaps, fits
    for &mi in missed.iter().step_by(8) {
        let x = samples[mi].0;
        let Some(si) = slabs.iter().enumerate().find_map(|(si, s)| {
            let inv = s.inverse(x);
            let uvw = inv.uvw;
            (inv.residual <= 1e-5 * s.size()
                && (0.0..=1.0).contains(&uvw.x)
                && (0.0..=1.0).contains(&uvw.y)
                && uvw.z < 0.0
                && uvw.z > -2.0)
                .then_some(si)
        }) else {
            continue;
        };
        let q = c.surface.quads[si];
        let (d, ds, touched) = deepened(&c, si, x, 1.1);
        // The touched slabs that turn bad, with their halves' Jacobians.
        let bads: Vec<(usize, f64, f64)> = ds
            .iter()
            .zip(&touched)
            .enumerate()
            .filter(|(_, (_, t))| **t)
            .filter_map(|(k, (s, _))| {
                let (lo, hi) = cage::repair::halves(s);
                (lo <= cage::repair::MIN_SCALED_JACOBIAN || hi <= cage::repair::MIN_SCALED_JACOBIAN)
                    .then_some((k, lo, hi))
            })
            .collect();
        let inverts = !bads.is_empty();
        // The first 12 that invert: which slabs turn bad, and by how much.
        if inverts && why[0] < 12 {
            let nn = q.map(|v| c.normals[v as usize]);
            let cosmin = (0..4)
                .flat_map(|a| (0..4).map(move |b| (a, b)))
                .map(|(a, b)| nn[a].dot(nn[b]))
                .fold(1.0, f64::min);
            let old_in: Vec<f64> = q.iter().map(|&v| c.inner[v as usize] / diag).collect();
            let new_in: Vec<f64> = q.iter().map(|&v| d.inner[v as usize] / diag).collect();
            let (l0, h0) = cage::repair::halves(&slabs[si]);
            // The slabs that turn bad, with the scaled Jacobians of their
            // lower / upper halves; * marks the deepened slab itself.
            let bad: Vec<String> = bads
                .iter()
                .map(|&(k, lo, hi)| {
                    let own = if k == si { "*" } else { "" };
                    format!("{own}{k}:{lo:.3}/{hi:.3}")
                })
                .collect();
            println!(
                "slab {si} J before {l0:.3}/{h0:.3} cos_min {cosmin:.3} \
                 inner/diag {old_in:.3?} -> {new_in:.3?}; bad {bad:?}"
            );
        }
        if inverts {
            why[0] += 1;
            continue;
        }
        let didx = SlabIndex::new(&ds);
        if !index::overlapping_pairs_around(&ds, &didx, 8, &touched).is_empty() {
            why[1] += 1;
        } else {
            why[2] += 1;
        }
    }
    println!(
        "below inner, every 8th, deepening its slab past it: inverts {}, overlaps {}, fits {}",
        why[0], why[1], why[2]
    );
    for &mi in &missed {
        let x = samples[mi].0;
        let mut best: Option<(f64, DVec3)> = None;
        for (si, s) in slabs.iter().enumerate() {
            let (blo, bhi) = s.bounds();
            let pad = (bhi - blo).max_element() * 0.5;
            if (x - blo).min_element() < -pad || (bhi - x).min_element() < -pad {
                continue;
            }
            let inv = s.inverse(x);
            if inv.residual > 1e-5 * s.size() {
                continue;
            }
            let out = (inv.uvw - inv.uvw.clamp(DVec3::ZERO, DVec3::ONE))
                .abs()
                .max_element();
            let _ = si;
            if best.is_none_or(|b| out < b.0) {
                best = Some((out, inv.uvw));
            }
        }
        match best {
            None => cls[3] += 1,
            Some((_, uvw)) => {
                let tang = uvw.x < 0.0 || uvw.x > 1.0 || uvw.y < 0.0 || uvw.y > 1.0;
                if tang {
                    cls[2] += 1
                } else if uvw.z < 0.0 {
                    cls[0] += 1
                } else if uvw.z > 1.0 {
                    cls[1] += 1
                } else {
                    cls[4] += 1
                }
            }
        }
    }
    println!(
        "missed: below inner {}, above outer {}, sideways {}, no slab {}, other {}",
        cls[0], cls[1], cls[2], cls[3], cls[4]
    );
    println!("coverage {frac:.5}, missed {} samples; dist to outer shell /diag hist <.001 <.005 <.01 <.02 <.05 more: {hist:?}", missed.len());
    Ok(())
}

/// `c` with slab `si`'s columns deepened to `factor` times the depth of `x`
/// below each column's surface point, its slabs, and which slabs share a
/// vertex with slab `si`.
fn deepened(
    c: &cage::Cage,
    si: usize,
    x: DVec3,
    factor: f64,
) -> (cage::Cage, Vec<Slab>, Vec<bool>) {
    let mut d = c.clone();
    let q = c.surface.quads[si];
    for &v in &q {
        let v = v as usize;
        let off = (x - c.surface.positions[v]).dot(c.normals[v]);
        d.inner[v] = d.inner[v].max(-off * factor);
    }
    let touched = d
        .surface
        .quads
        .iter()
        .map(|qq| qq.iter().any(|v| q.contains(v)))
        .collect();
    let slabs = d.slabs();
    (d, slabs, touched)
}

#[allow(dead_code)]
pub fn net_report(mesh: &stoneweather::mesh::Mesh, cell: f64, m: f64) {
    let bvh = Bvh::new(mesh);
    let wn = WindingNumber::new(&bvh);
    let (lo, hi) = mesh.bounds().unwrap();
    let net = cage::nets::surface_net(&bvh, &wn, lo, hi, cell, m).unwrap();
    let mut edges = std::collections::BTreeMap::new();
    for q in &net.quads {
        for e in 0..4 {
            let (a, b) = (q[e], q[(e + 1) % 4]);
            *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    let nonman = edges.values().filter(|&&n| n != 2).count();
    let rounds = 3;
    let (shell, dir) = cage::shell::shell(&bvh, &wn, net.clone(), m, rounds);
    let cd = cage::shell::column_directions(&shell, &dir, cage::COLUMN_SMOOTHING, 0.5);
    let bad_cols = shell
        .quads
        .iter()
        .filter(|q| {
            cage::shell::worst_corner(
                &q.map(|i| shell.positions[i as usize]),
                &q.map(|i| cd[i as usize]),
            ) <= 0.0
        })
        .count();
    println!("bad vs columns {bad_cols}");
    let qual = |pos: &[DVec3], q: &[u32; 4]| {
        cage::shell::worst_corner(&q.map(|i| pos[i as usize]), &q.map(|i| dir[i as usize]))
    };
    let bad_net = net
        .quads
        .iter()
        .filter(|q| qual(&net.positions, q) <= 0.0)
        .count();
    let bad_shell = shell
        .quads
        .iter()
        .filter(|q| qual(&shell.positions, q) <= 0.0)
        .count();
    // vertices whose quads do not form one fan: count quads around vs ring size
    let rings = cage::shell::rings(&net);
    let mut valence = vec![0usize; net.positions.len()];
    for q in &net.quads {
        for &i in q {
            valence[i as usize] += 1;
        }
    }
    let pinched = (0..net.positions.len())
        .filter(|&v| rings[v].len() != valence[v])
        .count();
    println!("net cell {cell:.4}: {} quads, {} non-2 edges, {} pinched verts, folded quads: net {bad_net}, shell {bad_shell}", net.quads.len(), nonman, pinched);
}
