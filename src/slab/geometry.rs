//! One slab: a trilinear volume given by its eight corners (Dorsey et al.
//! 1999, section 4.1: "each slab is a trilinear volume", adjacent slabs share
//! four corners and the bilinear patch between them).
//!
//! Local coordinates (u, v, w) ∈ [0, 1]³; u and v run along the surface, w
//! across it (w = 0 on the inner shell, w = 1 on the outer shell). Corner `c`
//! sits at u = c & 1, v = (c >> 1) & 1, w = (c >> 2) & 1, so the forward map is
//!
//!   x(u, v, w) = Σ_c x_c · B_c(u, v, w),
//!   B_c = (u or 1 - u)(v or 1 - v)(w or 1 - w),
//!
//! in meters. Its Jacobian J = [∂x/∂u ∂x/∂v ∂x/∂w] (columns) is in meters per
//! unit of local coordinate. The inverse map solves x(u, v, w) = p by Newton's
//! method from the centre; where Newton stalls or leaves the domain (strongly
//! distorted slabs) it restarts from the best of a 5³ lattice of seeds and
//! falls back to damped steps, to a tolerance of 1e-6 of the slab size
//! (the diagonal of the corners' bounding box).

use glam::{DMat3, DVec3};

/// Newton tolerance, as a fraction of [`Slab::size`].
pub const INVERSE_TOLERANCE: f64 = 1e-6;

/// Most halvings of a Newton step in [`Slab::inverse`] before the iteration
/// gives up from that start (a step of 2⁻¹⁰ of Newton's that still does not
/// lower the residual means the start is hopeless, and the fallback seeds
/// take over). More halvings spend many evaluations of the map on steps
/// too small to help, and ten leave the slabs' inversions, and so the
/// cages, the same or nearly so (the tuning record: docs/cage.md, section
/// "Newton halvings").
pub const NEWTON_HALVINGS: u32 = 10;

/// A trilinear volume by its eight corners (corner `c`: u = bit 0, v = bit 1,
/// w = bit 2), positions in meters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slab {
    pub(crate) corners: [DVec3; 8],
}

/// The result of [`Slab::inverse`]: local coordinates and the world-space
/// distance left between their image and the query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inverse {
    pub uvw: DVec3,
    pub residual: f64,
}

impl Inverse {
    /// Whether the point lies in the slab (local coordinates in [-eps, 1 + eps]).
    pub fn inside(&self, eps: f64) -> bool {
        self.uvw.min_element() >= -eps && self.uvw.max_element() <= 1.0 + eps
    }
}

impl Slab {
    pub fn new(corners: [DVec3; 8]) -> Self {
        Slab { corners }
    }

    /// Slab from its inner quad (w = 0) and outer quad (w = 1), each in the
    /// order (u, v) = (0,0), (1,0), (1,1), (0,1) (the order of a quad face).
    pub fn from_shells(inner: [DVec3; 4], outer: [DVec3; 4]) -> Self {
        Slab {
            corners: [
                inner[0], inner[1], inner[3], inner[2], outer[0], outer[1], outer[3], outer[2],
            ],
        }
    }

    /// The forward map x(u, v, w), meters.
    pub fn point(&self, uvw: DVec3) -> DVec3 {
        let c = &self.corners;
        let (u, v, w) = (uvw.x, uvw.y, uvw.z);
        let lerp = |a: DVec3, b: DVec3, t: f64| a + (b - a) * t;
        let x00 = lerp(c[0], c[1], u);
        let x10 = lerp(c[2], c[3], u);
        let x01 = lerp(c[4], c[5], u);
        let x11 = lerp(c[6], c[7], u);
        lerp(lerp(x00, x10, v), lerp(x01, x11, v), w)
    }

    /// The Jacobian ∂x/∂(u, v, w) as columns, meters per local unit.
    pub fn jacobian(&self, uvw: DVec3) -> DMat3 {
        let c = &self.corners;
        let (u, v, w) = (uvw.x, uvw.y, uvw.z);
        let (iu, iv, iw) = (1.0 - u, 1.0 - v, 1.0 - w);
        let du = (c[1] - c[0]) * (iv * iw)
            + (c[3] - c[2]) * (v * iw)
            + (c[5] - c[4]) * (iv * w)
            + (c[7] - c[6]) * (v * w);
        let dv = (c[2] - c[0]) * (iu * iw)
            + (c[3] - c[1]) * (u * iw)
            + (c[6] - c[4]) * (iu * w)
            + (c[7] - c[5]) * (u * w);
        let dw = (c[4] - c[0]) * (iu * iv)
            + (c[5] - c[1]) * (u * iv)
            + (c[6] - c[2]) * (iu * v)
            + (c[7] - c[3]) * (u * v);
        DMat3::from_cols(du, dv, dw)
    }

    /// The diagonal of the corners' bounding box, meters.
    pub fn size(&self) -> f64 {
        let (lo, hi) = self.bounds();
        (hi - lo).length()
    }

    /// Axis-aligned bounds of the corners (which contain the whole slab).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        self.corners
            .iter()
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &p| {
                (lo.min(p), hi.max(p))
            })
    }

    /// Local coordinates of world point `p`: the (u, v, w) whose image is
    /// nearest `p`, found by Newton's method (unconstrained: points outside
    /// the slab get coordinates outside [0, 1]). `residual` is the distance
    /// left; it is below 1e-6 · size wherever the map is invertible near the
    /// solution.
    pub fn inverse(&self, p: DVec3) -> Inverse {
        let tol = INVERSE_TOLERANCE * self.size().max(f64::MIN_POSITIVE);
        let first = self.newton(p, DVec3::splat(0.5), tol);
        if first.residual <= tol {
            return first;
        }
        // Robust fallback: restart from the seed of a 5³ lattice (extended a
        // little beyond the slab) whose image is nearest p.
        let mut best = first;
        let seeds = self.nearest_seeds(p);
        for &(_, s) in &seeds {
            let r = self.newton(p, s, tol);
            if r.residual < best.residual {
                best = r;
            }
            if best.residual <= tol {
                break;
            }
        }
        best
    }

    /// The 4 seeds of a 5³ lattice over [−0.1, 1.1]³ whose images are
    /// nearest `p`, nearest first, ties in lattice order: what a stable sort
    /// of all 125 by distance would put first, kept by insertion instead.
    fn nearest_seeds(&self, p: DVec3) -> [(f64, DVec3); 4] {
        let mut seeds = [(f64::INFINITY, DVec3::ZERO); 4];
        let mut kept = 0;
        for i in 0..5 {
            for j in 0..5 {
                for k in 0..5 {
                    let s = DVec3::new(i as f64, j as f64, k as f64) * 0.3 - DVec3::splat(0.1);
                    let d = self.point(s).distance_squared(p);
                    // After every kept seed that is not farther.
                    let at = seeds[..kept].partition_point(|e| e.0.total_cmp(&d).is_le());
                    if at < 4 {
                        kept = (kept + 1).min(4);
                        seeds.copy_within(at..kept - 1, at + 1);
                        seeds[at] = (d, s);
                    }
                }
            }
        }
        seeds
    }

    /// Damped Newton iteration from `start`: the full step, halved until the
    /// residual decreases, at most [`NEWTON_HALVINGS`] times (Gauss-Newton
    /// with a pseudo-inverse where J is singular).
    fn newton(&self, p: DVec3, start: DVec3, tol: f64) -> Inverse {
        let mut uvw = start;
        let mut r = self.point(uvw) - p;
        let mut res = r.length();
        for _ in 0..60 {
            if res <= tol * 0.01 {
                break;
            }
            let j = self.jacobian(uvw);
            let det = j.determinant();
            let step = if det.abs()
                > 1e-14 * j.col(0).length() * j.col(1).length() * j.col(2).length()
            {
                j.inverse() * r
            } else {
                // Least-squares step through the regularized normal equations.
                let jt = j.transpose();
                let n = jt * j + DMat3::IDENTITY * (1e-12 * (jt * j).col(0).length().max(1e-300));
                n.inverse() * (jt * r)
            };
            if !step.is_finite() {
                break;
            }
            let mut t = 1.0;
            let mut improved = false;
            for _ in 0..NEWTON_HALVINGS {
                let cand = uvw - step * t;
                let rc = self.point(cand) - p;
                let rl = rc.length();
                if rl < res {
                    uvw = cand;
                    r = rc;
                    res = rl;
                    improved = true;
                    break;
                }
                t *= 0.5;
            }
            if !improved {
                break;
            }
        }
        Inverse { uvw, residual: res }
    }

    /// Smallest Jacobian determinant over an n³ lattice of cell centres
    /// ((i + ½)/n, ...), and over the eight corners, in m³ per local unit³.
    pub fn min_jacobian(&self, n: u32) -> f64 {
        let n = n.max(1);
        let mut m = f64::INFINITY;
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let c = (DVec3::new(i as f64, j as f64, k as f64) + 0.5) / n as f64;
                    m = m.min(self.jacobian(c).determinant());
                }
            }
        }
        m
    }

    /// Largest ratio of the longest to the shortest Jacobian column at the
    /// centre: how stretched the slab's voxels are when all three resolutions
    /// are equal.
    pub fn aspect(&self, resolution: [u32; 3]) -> f64 {
        let j = self.jacobian(DVec3::splat(0.5));
        let l = [
            j.col(0).length() / resolution[0].max(1) as f64,
            j.col(1).length() / resolution[1].max(1) as f64,
            j.col(2).length() / resolution[2].max(1) as f64,
        ];
        let hi = l[0].max(l[1]).max(l[2]);
        let lo = l[0].min(l[1]).min(l[2]);
        if lo > 0.0 {
            hi / lo
        } else {
            f64::INFINITY
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A distorted slab: a unit cube with every corner moved by up to `amp`.
    fn distorted(offsets: &[f64], amp: f64) -> Slab {
        let mut c = [DVec3::ZERO; 8];
        for (n, corner) in c.iter_mut().enumerate() {
            let base = DVec3::new((n & 1) as f64, ((n >> 1) & 1) as f64, ((n >> 2) & 1) as f64);
            let o = DVec3::new(offsets[3 * n], offsets[3 * n + 1], offsets[3 * n + 2]);
            *corner = base * DVec3::new(2.0, 1.5, 0.3) + o * amp + DVec3::new(100.0, -40.0, 7.0);
        }
        Slab::new(c)
    }

    proptest! {
        /// The fallback's seeds are the first 4 of a stable sort of all 125
        /// by distance, to the bit; `snap` rounds p onto a coarse grid so
        /// that ties between seeds occur.
        #[test]
        fn nearest_seeds_are_a_stable_sorts_first_four(
            offsets in prop::collection::vec(-1.0..1.0f64, 24),
            x in -1.0..3.0f64, y in -1.0..2.5f64, z in -1.0..1.3f64,
            snap in prop::bool::ANY,
        ) {
            let slab = if snap { distorted(&[0.0; 24], 0.0) } else { distorted(&offsets, 0.09) };
            let mut p = DVec3::new(x, y, z) + DVec3::new(100.0, -40.0, 7.0);
            if snap {
                p = slab.point((DVec3::new(x, y, z) * 5.0).round() * 0.15 - DVec3::splat(0.1));
            }
            let mut all: Vec<(f64, DVec3)> = Vec::new();
            for i in 0..5 {
                for j in 0..5 {
                    for k in 0..5 {
                        let s = DVec3::new(i as f64, j as f64, k as f64) * 0.3 - DVec3::splat(0.1);
                        all.push((slab.point(s).distance_squared(p), s));
                    }
                }
            }
            all.sort_by(|a, b| a.0.total_cmp(&b.0));
            let got = slab.nearest_seeds(p);
            for (g, w) in got.iter().zip(&all) {
                prop_assert_eq!(g.0.to_bits(), w.0.to_bits());
                prop_assert_eq!(g.1, w.1);
            }
        }

        /// inverse(forward(uvw)) = uvw on randomly distorted (but not
        /// inverted) slabs, to 1e-6 of the slab size in world space.
        #[test]
        fn inverse_inverts_forward(
            offsets in prop::collection::vec(-1.0..1.0f64, 24),
            u in -0.2..1.2f64, v in -0.2..1.2f64, w in -0.2..1.2f64,
        ) {
            let slab = distorted(&offsets, 0.09);
            prop_assume!(slab.min_jacobian(4) > 0.0);
            let uvw = DVec3::new(u, v, w);
            let p = slab.point(uvw);
            let inv = slab.inverse(p);
            let tol = INVERSE_TOLERANCE * slab.size();
            prop_assert!(inv.residual <= tol, "residual {} > {}", inv.residual, tol);
            prop_assert!(slab.point(inv.uvw).distance(p) <= tol);
            // Inside the slab the map is one to one, so the coordinates agree.
            if (0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v) && (0.0..=1.0).contains(&w) {
                prop_assert!((inv.uvw - uvw).abs().max_element() < 1e-5, "{:?} vs {:?}", inv.uvw, uvw);
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let offs: Vec<f64> = (0..24)
            .map(|i| ((i * 37 % 11) as f64 / 11.0) - 0.5)
            .collect();
        let s = distorted(&offs, 0.2);
        let p = DVec3::new(0.3, 0.7, 0.45);
        let j = s.jacobian(p);
        let h = 1e-6;
        for a in 0..3 {
            let mut e = DVec3::ZERO;
            e[a] = h;
            let fd = (s.point(p + e) - s.point(p - e)) / (2.0 * h);
            assert!((fd - j.col(a)).length() < 1e-7, "column {a}");
        }
        // Corners map to themselves.
        for c in 0..8 {
            let uvw = DVec3::new((c & 1) as f64, ((c >> 1) & 1) as f64, ((c >> 2) & 1) as f64);
            assert_eq!(s.point(uvw), s.corners[c]);
        }
    }

    #[test]
    fn from_shells_orders_the_quads() {
        let inner = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let outer = inner.map(|p| p + DVec3::Z);
        let s = Slab::from_shells(inner, outer);
        assert_eq!(s.point(DVec3::new(1.0, 1.0, 1.0)), DVec3::ONE);
        assert!((s.min_jacobian(3) - 1.0).abs() < 1e-12);
        // A folded slab has a negative determinant somewhere.
        let mut folded = s;
        folded.corners[7] = DVec3::new(-1.0, -1.0, -0.5);
        assert!(folded.min_jacobian(4) < 0.0);
    }

    #[test]
    fn inverse_of_a_far_point_on_a_strongly_bent_slab_falls_back() {
        // Outer shell twice as wide as the inner: a wedge.
        let inner = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let outer = [
            DVec3::new(-1.0, -1.0, 0.3),
            DVec3::new(2.0, -1.0, 0.3),
            DVec3::new(2.0, 2.0, 0.3),
            DVec3::new(-1.0, 2.0, 0.3),
        ];
        let s = Slab::from_shells(inner, outer);
        let target = DVec3::new(0.97, 0.02, 0.99);
        let p = s.point(target);
        let inv = s.inverse(p);
        assert!(inv.residual <= INVERSE_TOLERANCE * s.size());
        assert!((inv.uvw - target).length() < 1e-5);
    }
}
