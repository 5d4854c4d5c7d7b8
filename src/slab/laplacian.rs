//! The 13-point Laplacian of Dorsey et al. 1999, section 4.3.5, on the
//! distorted (trapezoidal) lattice of voxel centres inside slabs, and the
//! ordinary finite-difference gradient.
//!
//! # The stencil
//!
//! The paper names the points 0, ±u, ±v, ±w "and eight points consisting of
//! sums of any two of ±u, ±v and ±w", and calls that thirteen. It does not add
//! up: 0, ±u, ±v, ±w are 7 points; all sums of two distinct axes are 12 (19 in
//! all); eight of them would make 15. We use **13 = 7 + 6**: for each pair of
//! lattice axes (a, b) one diagonal pair ±(a + s·b), s = ±1:
//!
//! | k | offset |   | k | offset |
//! |---|---|---|---|---|
//! | 0 | 0 | | 7, 8 | ±(u + s_uv v) |
//! | 1, 2 | ±u | | 9, 10 | ±(u + s_uw w) |
//! | 3, 4 | ±v | | 11, 12 | ±(v + s_vw w) |
//! | 5, 6 | ±w | | | |
//!
//! Why: in lattice coordinates ξ the Laplacian is Σ G^{ab} ∂_a∂_b + (first
//! order terms), G = JᵀJ the metric. Its six second derivatives need six
//! symmetric point pairs: three axis pairs give ∂_aa, one diagonal pair per
//! axis pair gives ∂_aa + 2s ∂_ab + ∂_bb, so the six pairs determine the mixed
//! terms a sheared lattice has, which a 7-point stencil cannot (it diffuses a
//! point source into an ellipse, as the paper warns). The diagonal's sign s is
//! chosen per voxel as the sign of the metric's cross term G^{ab} (+1 when it is
//! 0), so that the diagonal weight comes out positive (≈ |G^{ab}| / h²) and the
//! stencil stays as close to an M-matrix as the shear allows. A point whose
//! voxel does not exist (the border of the simulated region, an irregular
//! vertex of the cage) is dropped and the fit uses the rest.
//!
//! # The weights
//!
//! Per voxel, with d_k = x_k - x_0 the world offsets of the stencil points
//! (meters), the weights w_k (1/m²) solve the paper's fourteen conditions
//! Σ_k w_k f(d_k) = Δf(0):
//!
//! * f = 1, x, y, z, xy, xz, yz → 0 and f = x², y², z² → 2, **exactly**
//!   (equality constraints: consistency of every degree-2 polynomial);
//! * f = x³, x²y, xy², z³ → 0 **in least squares** (the paper's four cubic
//!   conditions; thirteen unknowns cannot meet fourteen conditions in general),
//!   plus a Tikhonov term 1e-8 Σ w_k² in scaled units that picks the smallest
//!   weights where the fit leaves freedom.
//!
//! On an affine (sheared, stretched) lattice the points come in symmetric
//! pairs and the fit satisfies all fourteen exactly; on a trilinear lattice the
//! cubic residual is O(h) relative and the operator is second-order accurate
//! (both proved in the tests). The gradient is the central difference in
//! lattice coordinates mapped by the inverse of the finite-difference Jacobian:
//! ∇f = J⁻ᵀ (∂f/∂ξ), J = [(x_{+a} - x_{-a}) / 2].

use glam::{DMat3, DVec3};

/// Points in the stencil.
pub const POINTS: usize = 13;

/// A fitted stencil: lattice offsets (index space) and weights (1/m²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stencil {
    pub(crate) offsets: [[i32; 3]; POINTS],
    pub(crate) weights: [f64; POINTS],
}

impl Stencil {
    /// Σ w_k f(x + offset_k), with `value` returning the field at a lattice
    /// index (points with weight 0 are not asked for).
    pub fn apply(&self, at: [i32; 3], value: impl Fn([i32; 3]) -> f64) -> f64 {
        let mut s = 0.0;
        for (o, &w) in self.offsets.iter().zip(&self.weights) {
            if w != 0.0 {
                s += w * value([at[0] + o[0], at[1] + o[1], at[2] + o[2]]);
            }
        }
        s
    }
}

/// The six axis neighbours' offsets: +u, −u, +v, −v, +w, −w.
pub const AXIS_OFFSETS: [[i32; 3]; 6] = [
    [1, 0, 0],
    [-1, 0, 0],
    [0, 1, 0],
    [0, -1, 0],
    [0, 0, 1],
    [0, 0, -1],
];

/// The lattice offsets for diagonal signs `s = [s_uv, s_uw, s_vw]`.
pub fn offsets(s: [i32; 3]) -> [[i32; 3]; POINTS] {
    let a = AXIS_OFFSETS;
    [
        [0, 0, 0],
        a[0],
        a[1],
        a[2],
        a[3],
        a[4],
        a[5],
        [1, s[0], 0],
        [-1, -s[0], 0],
        [1, 0, s[1]],
        [-1, 0, -s[1]],
        [0, 1, s[2]],
        [0, -1, -s[2]],
    ]
}

/// The 13-point stencil at lattice index `at`. `position` gives the world
/// position of a voxel centre, `None` where there is no voxel. Returns `None`
/// where the centre is missing or the points left cannot fit a Laplacian.
pub fn stencil_at(position: impl Fn([i32; 3]) -> Option<DVec3>, at: [i32; 3]) -> Option<Stencil> {
    let p = |o: [i32; 3]| position([at[0] + o[0], at[1] + o[1], at[2] + o[2]]);
    let x0 = p([0, 0, 0])?;
    // Lattice tangents from central (or one-sided) differences.
    let mut cols = [DVec3::ZERO; 3];
    for (a, col) in cols.iter_mut().enumerate() {
        let mut e = [0; 3];
        e[a] = 1;
        let m = [-e[0], -e[1], -e[2]];
        *col = match (p(e), p(m)) {
            (Some(f), Some(b)) => (f - b) * 0.5,
            (Some(f), None) => f - x0,
            (None, Some(b)) => x0 - b,
            (None, None) => return None,
        };
    }
    let j = DMat3::from_cols(cols[0], cols[1], cols[2]);
    let g = j.transpose() * j;
    if g.determinant().abs() <= 0.0 {
        return None;
    }
    let gi = g.inverse();
    let sign = |v: f64| if v < 0.0 { -1 } else { 1 };
    let s = [
        sign(gi.col(1).x), // G^{uv}
        sign(gi.col(2).x), // G^{uw}
        sign(gi.col(2).y), // G^{vw}
    ];
    let offs = offsets(s);
    let pts: [Option<DVec3>; POINTS] = offs.map(|o| p(o).map(|q| q - x0));
    let weights = fit(&pts)?;
    Some(Stencil {
        offsets: offs,
        weights,
    })
}

/// Weights for the offsets `d` (`d[0]` = 0, the centre; `None` = no point).
///
/// Works in arrays on the stack (it runs once per voxel: 9.5 million times
/// on a sphinx-sized lattice), with the same arithmetic, in the same order,
/// as the textbook form: the KKT system below, solved by Gaussian
/// elimination with partial pivoting.
pub fn fit(d: &[Option<DVec3>; POINTS]) -> Option<[f64; POINTS]> {
    /// Most neighbours, hard rows, unknowns.
    const MAXN: usize = POINTS - 1;
    const M: usize = 9;
    const MAXS: usize = MAXN + M;
    let mut present = [0usize; MAXN];
    let mut n = 0;
    for (k, v) in d.iter().enumerate().skip(1) {
        if v.is_some() {
            present[n] = k;
            n += 1;
        }
    }
    if n < 9 {
        return None;
    }
    let present = &present[..n];
    // Scale so offsets are O(1).
    let h2 = present
        .iter()
        .map(|&k| d[k].map_or(0.0, |v| v.length_squared()))
        .sum::<f64>()
        / n as f64;
    if !(h2 > 0.0 && h2.is_finite()) {
        return None;
    }
    let h = h2.sqrt();
    let mut ys = [DVec3::ZERO; MAXN];
    for (y, &k) in ys.iter_mut().zip(present) {
        *y = d[k].unwrap_or_default() / h;
    }
    let ys = &ys[..n];
    // Unknowns: the weights of the present neighbours; the centre weight is
    // minus their sum (the condition on f = 1), so the remaining hard rows
    // are x, y, z, x², y², z², xy, xz, yz.
    let row = |f: fn(DVec3) -> f64| -> [f64; MAXN] {
        let mut r = [0.0; MAXN];
        for (r, &y) in r.iter_mut().zip(ys) {
            *r = f(y);
        }
        r
    };
    let hard: [([f64; MAXN], f64); M] = [
        (row(|y| y.x), 0.0),
        (row(|y| y.y), 0.0),
        (row(|y| y.z), 0.0),
        (row(|y| y.x * y.x), 2.0),
        (row(|y| y.y * y.y), 2.0),
        (row(|y| y.z * y.z), 2.0),
        (row(|y| y.x * y.y), 0.0),
        (row(|y| y.x * y.z), 0.0),
        (row(|y| y.y * y.z), 0.0),
    ];
    let soft: [[f64; MAXN]; 4] = [
        row(|y| y.x * y.x * y.x),
        row(|y| y.x * y.x * y.y),
        row(|y| y.x * y.y * y.y),
        row(|y| y.z * y.z * y.z),
    ];
    let eps = 1e-8;
    // KKT system: [2(CᵀC + εI)  Aᵀ] [w]   [0]
    //             [A            0 ] [λ] = [b]
    let size = n + M;
    let mut a = [0.0; MAXS * MAXS];
    let mut rhs = [0.0; MAXS];
    for r in 0..n {
        for c in 0..n {
            let mut v: f64 = soft.iter().map(|row| row[r] * row[c]).sum();
            if r == c {
                v += eps;
            }
            a[r * size + c] = 2.0 * v;
        }
    }
    for (i, (row, b)) in hard.iter().enumerate() {
        for c in 0..n {
            a[(n + i) * size + c] = row[c];
            a[c * size + n + i] = row[c];
        }
        rhs[n + i] = *b;
    }
    let mut sol = [0.0; MAXS];
    solve(&mut a[..size * size], &mut rhs[..size], &mut sol[..size])?;
    let mut w = [0.0; POINTS];
    for (i, &k) in present.iter().enumerate() {
        w[k] = sol[i] / h2;
    }
    w[0] = -w[1..].iter().sum::<f64>();
    w.iter().all(|v| v.is_finite()).then_some(w)
}

/// Gaussian elimination with partial pivoting of the n × n system `a` (row
/// major), `b`, into `x`; `None` when singular.
fn solve(a: &mut [f64], b: &mut [f64], x: &mut [f64]) -> Option<()> {
    let n = b.len();
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if !(scale > 0.0) {
        return None;
    }
    for col in 0..n {
        let piv =
            (col..n).max_by(|&x, &y| a[x * n + col].abs().total_cmp(&a[y * n + col].abs()))?;
        if a[piv * n + col].abs() <= 1e-13 * scale {
            return None;
        }
        if piv != col {
            for c in 0..n {
                a.swap(piv * n + c, col * n + c);
            }
            b.swap(piv, col);
        }
        let d = a[col * n + col];
        for r in col + 1..n {
            let f = a[r * n + col] / d;
            if f != 0.0 {
                for c in col..n {
                    a[r * n + c] -= f * a[col * n + c];
                }
                b[r] -= f * b[col];
            }
        }
    }
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|c| a[r * n + c] * x[c]).sum();
        x[r] = (b[r] - s) / a[r * n + r];
    }
    Some(())
}

/// Central-difference gradient at lattice index `at`, 1/m times the field's
/// unit. `None` where an axis has neither neighbour or the lattice is singular.
#[cfg(test)]
pub fn gradient(
    position: impl Fn([i32; 3]) -> Option<DVec3>,
    value: impl Fn([i32; 3]) -> Option<f64>,
    at: [i32; 3],
) -> Option<DVec3> {
    let mut cols = [DVec3::ZERO; 3];
    let mut df = DVec3::ZERO;
    let x0 = position(at)?;
    let f0 = value(at)?;
    for a in 0..3 {
        let mut f = at;
        f[a] += 1;
        let mut b = at;
        b[a] -= 1;
        let (xf, ff) = (position(f).zip(value(f)), position(b).zip(value(b)));
        let (dx, dv) = match (xf, ff) {
            (Some((xf, vf)), Some((xb, vb))) => ((xf - xb) * 0.5, (vf - vb) * 0.5),
            (Some((xf, vf)), None) => (xf - x0, vf - f0),
            (None, Some((xb, vb))) => (x0 - xb, f0 - vb),
            (None, None) => return None,
        };
        cols[a] = dx;
        df[a] = dv;
    }
    let j = DMat3::from_cols(cols[0], cols[1], cols[2]);
    if j.determinant() == 0.0 {
        return None;
    }
    Some(j.inverse().transpose() * df)
}

#[cfg(test)]
mod tests;
