//! Implicit diffusion of the dissolved load through the water film, at the
//! species' physical diffusivities D_i (Dorsey et al. 1999, section 4.3.3:
//! the solutes move with the water and diffuse within it).
//!
//! In a sub-step of length dt each mobile species i solves, by backward
//! Euler over the wet voxels that hold water,
//!
//!   W_a C_a + Σ_b D_i k_ab (C_a − C_b) = M_a,
//!   k_ab = dt G_ab φ_ab s min(p_a, p_b),
//!
//! W_a = s V_a p_a the voxel's water (m³), M_a its load (kg) after the
//! advection sweep, C_a the new concentration (kg/m³ of water). This is the
//! explicit step's film flux F_ab = D_i k_ab (C_a − C_b) taken at the end of
//! the sub-step instead of its start, so no D_i needs capping to the
//! lattice's spacing. The matrix, W + D_i L with L the film's graph
//! Laplacian, is symmetric positive definite; every species is solved at
//! once by conjugate gradients preconditioned by the diagonal, each with its
//! own step lengths, to a residual of [`TOLERANCE`] of its right-hand side,
//! sums in fixed chunks and then in order (the same bytes on any thread
//! count). The new loads are M_a − Σ_b F_ab from the solution's fluxes,
//! which are antisymmetric, so the load is conserved to round-off whatever
//! the residual. Voxels with no water keep their load and take no part.

use super::context::StepContext;
use super::state::Zone;
use super::transport::Substep;
use rayon::prelude::*;

/// Relative residual at which each species' conjugate gradients stop.
pub const TOLERANCE: f64 = 1e-8;
/// Most iterations a solve takes.
pub const MAX_ITERATIONS: usize = 1000;
/// Rows per chunk of the solvers' sums (this one's and
/// [`super::implicit`]'s).
const CHUNK: usize = 4096;
/// Fewest rows a thread takes in the solver's loops.
const ROWS: usize = 512;

/// The film's links among the wet voxels: row a (the index into `wet`) links
/// to `to[start[a]..start[a + 1]]` with conductance `k` (m³, without D_i).
struct Film {
    water: Vec<f64>,
    ksum: Vec<f64>,
    start: Vec<u32>,
    to: Vec<u32>,
    k: Vec<f64>,
}

impl Film {
    /// `local` holds every wet voxel's index in `wet`.
    fn build(cx: StepContext, dt: f64, p: &[f64], wet: &[u32], local: &[u32]) -> Film {
        let (lat, med, zones, _) = cx.parts();
        let rows: Vec<(f64, Vec<(u32, f64)>)> = wet
            .par_iter()
            .map(|&a| {
                let a = a as usize;
                let w = med.storage * lat.volume[a] * p[a].max(0.0);
                let mut links = Vec::new();
                if w > 0.0 {
                    for k in lat.links(a) {
                        let b = lat.link_to[k] as usize;
                        if !matches!(zones[b], Zone::Moist | Zone::Surface) {
                            continue;
                        }
                        let film = dt
                            * lat.link_g[k]
                            * med.link_phi[k]
                            * med.storage
                            * p[a].min(p[b]).max(0.0);
                        if film > 0.0 {
                            links.push((local[b], film));
                        }
                    }
                }
                (w, links)
            })
            .collect();
        let mut film = Film {
            water: Vec::with_capacity(rows.len()),
            ksum: Vec::with_capacity(rows.len()),
            start: vec![0],
            to: Vec::new(),
            k: Vec::new(),
        };
        for (w, links) in rows {
            film.water.push(w);
            film.ksum.push(links.iter().map(|l| l.1).sum());
            for (b, k) in links {
                film.to.push(b);
                film.k.push(k);
            }
            film.start.push(film.to.len() as u32);
        }
        film
    }

    fn links(&self, a: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let (s, e) = (self.start[a] as usize, self.start[a + 1] as usize);
        (s..e).map(|k| (self.to[k] as usize, self.k[k]))
    }

    /// y = (W + D L) x for every species at once (`[row × species]`); rows
    /// with no water are the identity.
    fn apply(&self, d: &[f64], x: &[f64], y: &mut [f64]) {
        let nm = d.len();
        y.par_chunks_mut(nm)
            .enumerate()
            .with_min_len(ROWS)
            .for_each(|(a, y)| {
                let xa = &x[a * nm..(a + 1) * nm];
                if self.water[a] <= 0.0 {
                    y.copy_from_slice(xa);
                    return;
                }
                y.fill(0.0);
                for (b, k) in self.links(a) {
                    for (y, &xb) in y.iter_mut().zip(&x[b * nm..(b + 1) * nm]) {
                        *y -= k * xb;
                    }
                }
                for ((y, &xa), &dm) in y.iter_mut().zip(xa).zip(d) {
                    *y = (self.water[a] + dm * self.ksum[a]) * xa + dm * *y;
                }
            });
    }

    fn diagonal(&self, d: &[f64]) -> Vec<f64> {
        let nm = d.len();
        (0..self.water.len() * nm)
            .map(|i| {
                let a = i / nm;
                if self.water[a] <= 0.0 {
                    1.0
                } else {
                    self.water[a] + d[i % nm] * self.ksum[a]
                }
            })
            .collect()
    }
}

/// Σ x_i y_i per species (`[row × species]`), in chunks of [`CHUNK`] rows
/// added in order.
pub(super) fn dots(nm: usize, x: &[f64], y: &[f64]) -> Vec<f64> {
    let parts: Vec<Vec<f64>> = x
        .par_chunks(CHUNK * nm)
        .zip(y.par_chunks(CHUNK * nm))
        .map(|(a, b)| {
            let mut s = vec![0.0; nm];
            for (u, v) in a.chunks_exact(nm).zip(b.chunks_exact(nm)) {
                for ((s, u), v) in s.iter_mut().zip(u).zip(v) {
                    *s += u * v;
                }
            }
            s
        })
        .collect();
    let mut total = vec![0.0; nm];
    for part in parts {
        for (t, s) in total.iter_mut().zip(part) {
            *t += s;
        }
    }
    total
}

/// Solves (W + D_m L) C_m = M_m for every species m from C's values, by
/// Jacobi-preconditioned conjugate gradients, each species stepping on its
/// own and stopping at [`TOLERANCE`]. Returns the iterations taken.
fn solve(film: &Film, d: &[f64], rhs: &[f64], x: &mut [f64]) -> usize {
    let nm = d.len();
    let diag = film.diagonal(d);
    let mut r = vec![0.0; x.len()];
    film.apply(d, x, &mut r);
    r.par_iter_mut().zip(rhs).for_each(|(r, &b)| *r = b - *r);
    let norm_b: Vec<f64> = dots(nm, rhs, rhs).iter().map(|s| s.sqrt()).collect();
    let mut z: Vec<f64> = r.iter().zip(&diag).map(|(r, d)| r / d).collect();
    let mut dir = z.clone();
    let mut rz = dots(nm, &r, &z);
    let mut q = vec![0.0; x.len()];
    let open = |r: &[f64]| -> Vec<bool> {
        dots(nm, r, r)
            .iter()
            .zip(&norm_b)
            .map(|(rr, nb)| rr.sqrt() > TOLERANCE * nb)
            .collect()
    };
    let mut active = open(&r);
    let mut iterations = 0;
    while active.contains(&true) && iterations < MAX_ITERATIONS {
        film.apply(d, &dir, &mut q);
        let dq = dots(nm, &dir, &q);
        let alpha: Vec<f64> = (0..nm)
            .map(|m| {
                if active[m] && dq[m] > 0.0 {
                    rz[m] / dq[m]
                } else {
                    0.0
                }
            })
            .collect();
        x.par_chunks_mut(nm)
            .zip(r.par_chunks_mut(nm))
            .zip(dir.par_chunks(nm).zip(q.par_chunks(nm)))
            .zip(z.par_chunks_mut(nm).zip(diag.par_chunks(nm)))
            .with_min_len(ROWS)
            .for_each(|(((x, r), (d, q)), (z, g))| {
                for m in 0..nm {
                    x[m] += alpha[m] * d[m];
                    r[m] -= alpha[m] * q[m];
                    z[m] = r[m] / g[m];
                }
            });
        let rz_new = dots(nm, &r, &z);
        let beta: Vec<f64> = (0..nm)
            .map(|m| if rz[m] > 0.0 { rz_new[m] / rz[m] } else { 0.0 })
            .collect();
        rz = rz_new;
        dir.par_chunks_mut(nm)
            .zip(z.par_chunks(nm))
            .with_min_len(ROWS)
            .for_each(|(d, z)| {
                for m in 0..nm {
                    d[m] = z[m] + beta[m] * d[m];
                }
            });
        iterations += 1;
        let still = open(&r);
        for (m, a) in active.iter_mut().enumerate() {
            *a = *a && still[m] && alpha[m] != 0.0;
        }
    }
    iterations
}

/// Diffuses the mobile species' loads among the `wet` voxels (increasing
/// order; `local` holds each one's index in `wet`) at pressure `p`, in
/// `dissolved`. Returns the solver's iterations.
pub fn diffuse(
    cx: StepContext,
    sub: Substep,
    p: &[f64],
    wet: &[u32],
    local: &[u32],
    dissolved: &mut [f64],
) -> usize {
    let ns = cx.med.species_count();
    let (mobile, nm) = (sub.mobile, sub.mobile.len());
    let d: Vec<f64> = mobile.iter().map(|&i| sub.diffusivity[i]).collect();
    if nm == 0 || wet.is_empty() || d.iter().all(|&d| d <= 0.0) {
        return 0;
    }
    let film = Film::build(cx, sub.dt, p, wet, local);
    let mut rhs = vec![0.0; wet.len() * nm];
    let mut x = vec![0.0; wet.len() * nm];
    for (r, &a) in wet.iter().enumerate() {
        if film.water[r] <= 0.0 {
            continue;
        }
        for (m, &sp) in mobile.iter().enumerate() {
            let load = dissolved[a as usize * ns + sp];
            rhs[r * nm + m] = load;
            x[r * nm + m] = load / film.water[r];
        }
    }
    let iterations = solve(&film, &d, &rhs, &mut x);
    // Each row's loss through its links, F_ab = D k_ab (C_a − C_b): the
    // same value with opposite signs on the two rows of a link.
    let loss: Vec<f64> = (0..wet.len())
        .into_par_iter()
        .flat_map_iter(|a| {
            let (film, x, d) = (&film, &x, &d);
            (0..nm).map(move |m| {
                film.links(a)
                    .map(|(b, k)| d[m] * k * (x[a * nm + m] - x[b * nm + m]))
                    .sum::<f64>()
            })
        })
        .collect();
    for (r, &a) in wet.iter().enumerate() {
        if film.water[r] <= 0.0 {
            continue;
        }
        for (m, &sp) in mobile.iter().enumerate() {
            let pool = &mut dissolved[a as usize * ns + sp];
            *pool = (*pool - loss[r * nm + m]).max(0.0);
        }
    }
    iterations
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of rows with water `w` and links of conductance `k`.
    fn chain(w: &[f64], k: f64) -> Film {
        let n = w.len();
        let mut film = Film {
            water: w.to_vec(),
            ksum: vec![0.0; n],
            start: vec![0],
            to: Vec::new(),
            k: Vec::new(),
        };
        for a in 0..n {
            for b in [a.wrapping_sub(1), a + 1] {
                if b < n && w[a] > 0.0 && w[b] > 0.0 {
                    film.to.push(b as u32);
                    film.k.push(k);
                    film.ksum[a] += k;
                }
            }
            film.start.push(film.to.len() as u32);
        }
        film
    }

    #[test]
    fn the_solve_meets_its_equation_for_every_species_and_keeps_the_load() {
        // Two species, one diffusing a thousand times faster; all the load
        // starts in the first row; a dry row in the middle cuts the chain.
        let w = [1.0, 2.0, 0.5, 1.5, 0.0, 1.0, 1.0];
        let film = chain(&w, 3.0);
        let d = [1e-3, 1.0];
        let mut rhs = vec![0.0; w.len() * 2];
        rhs[0] = 1.0;
        rhs[1] = 2.0;
        rhs[5 * 2 + 1] = 0.5;
        let mut x: Vec<f64> = (0..rhs.len())
            .map(|i| {
                if w[i / 2] > 0.0 {
                    rhs[i] / w[i / 2]
                } else {
                    0.0
                }
            })
            .collect();
        solve(&film, &d, &rhs, &mut x);
        let mut y = vec![0.0; x.len()];
        film.apply(&d, &x, &mut y);
        for i in 0..y.len() {
            if w[i / 2] > 0.0 {
                assert!((y[i] - rhs[i]).abs() < 1e-9, "{i}: {} {}", y[i], rhs[i]);
            }
        }
        // Load within each part of the chain is kept; the fast species
        // spreads (its first row keeps less than half of its load), and
        // nothing crosses the dry row.
        let held = |m: usize, rows: std::ops::Range<usize>| -> f64 {
            rows.map(|a| w[a] * x[a * 2 + m]).sum()
        };
        assert!((held(0, 0..4) - 1.0).abs() < 1e-9);
        assert!((held(1, 0..4) - 2.0).abs() < 1e-9);
        assert!((held(1, 5..7) - 0.5).abs() < 1e-9);
        assert!(x[0] * w[0] > 0.99 && x[1] * w[0] < 1.0, "{x:?}");
        assert!(x.iter().all(|&c| c >= 0.0));
    }
}
