//! Generalized winding number of a triangle soup (Jacobson, Kavan and
//! Sorkine-Hornung 2013, "Robust inside-outside segmentation using generalized
//! winding numbers"), evaluated fast with the hierarchical far-field expansion
//! of Barill, Dickson, Schmidt, Levin and Jacobson 2018, "Fast winding numbers
//! for soups and clouds".
//!
//! w(q) = (1 / 4π) Σ_t Ω_t(q), with Ω_t the signed solid angle of triangle t
//! seen from q (Van Oosterom and Strackee 1983:
//! tan(Ω/2) = a·(b×c) / (|a||b||c| + (a·b)|c| + (b·c)|a| + (c·a)|b|), with a, b, c
//! the corners minus q). w is 1 inside a closed, outward-oriented mesh, 0
//! outside, and varies smoothly across holes, so `w > 0.5` is a robust inside
//! test on open scans and non-manifold meshes.
//!
//! Far from a BVH node (|q - p̃| > β r, with p̃ the node's area-weighted
//! centroid and r the radius of its corners about p̃) the node's triangles are
//! replaced by the first two terms of the Taylor expansion of the dipole kernel
//! K(x) = x / (4π|x|³):
//!   w_node(q) ≈ K(p̃ - q)·N + J(p̃ - q) : T,
//! where N = Σ a_t n_t, T = Σ a_t n_t ⊗ (c_t - p̃) over the node's triangles
//! (area a_t, unit normal n_t, centroid c_t) and J = ∂K/∂x = (I|x|² - 3xxᵀ) /
//! (4π|x|⁵), plus the second-order term ½ H(p̃ - q) : S with the second moments
//! S_i = Σ_t (a_t n_t)_i ∫_t δδᵀ dA / a_t (Barill et al.'s order-3 expansion).
//! β defaults to 2, as in Barill et al.; the tests bound the error it leaves.

use super::bvh::Bvh;
use glam::{DMat3, DVec3};
use std::f64::consts::PI;

/// Default accuracy parameter β (Barill et al. 2018 use 2).
pub const DEFAULT_BETA: f64 = 2.0;

/// Per-node expansion data of the fast winding number.
#[derive(Clone, Copy, Debug)]
struct Expansion {
    center: DVec3,
    radius: f64,
    /// Σ a_t n_t (half the sum of corner cross products).
    normal: DVec3,
    /// Σ a_t n_t ⊗ (c_t - center), as a matrix with columns indexed by the
    /// offset component: `t.col(j)[i] = Σ a n_i d_j`.
    t: DMat3,
    /// Second moments: `s[i] = Σ_t (a_t n_t)_i ∫_t δδᵀ dA / a_t`, δ = x - center.
    s: [DMat3; 3],
}

/// A BVH with winding-number expansions at every node.
pub struct WindingNumber<'a> {
    bvh: &'a Bvh,
    nodes: Vec<Expansion>,
    beta: f64,
}

/// Signed solid angle of triangle (a, b, c) seen from q, divided by 4π.
pub fn triangle_winding(q: DVec3, t: &[DVec3; 3]) -> f64 {
    let (a, b, c) = (t[0] - q, t[1] - q, t[2] - q);
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let det = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    2.0 * det.atan2(den) / (4.0 * PI)
}

impl<'a> WindingNumber<'a> {
    pub fn new(bvh: &'a Bvh) -> Self {
        Self::with_beta(bvh, DEFAULT_BETA)
    }

    pub fn with_beta(bvh: &'a Bvh, beta: f64) -> Self {
        let mut nodes = vec![
            Expansion {
                center: DVec3::ZERO,
                radius: 0.0,
                normal: DVec3::ZERO,
                t: DMat3::ZERO,
                s: [DMat3::ZERO; 3]
            };
            bvh.nodes.len()
        ];
        // Children follow parents in the array, so a reverse sweep sees both
        // children of a node before the node.
        for ni in (0..bvh.nodes.len()).rev() {
            let node = bvh.nodes[ni];
            let range = leaf_range(bvh, ni);
            let tris = &bvh.triangles[range.clone()];
            let (mut area_sum, mut center) = (0.0, DVec3::ZERO);
            for t in tris {
                let a = 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length();
                area_sum += a;
                center += a * (t[0] + t[1] + t[2]) / 3.0;
            }
            center = if area_sum > 0.0 {
                center / area_sum
            } else {
                0.5 * (node.lo + node.hi)
            };
            let mut normal = DVec3::ZERO;
            let mut t_mat = DMat3::ZERO;
            let mut radius: f64 = 0.0;
            let mut s_mat = [DMat3::ZERO; 3];
            for t in tris {
                let an = 0.5 * (t[1] - t[0]).cross(t[2] - t[0]);
                let d = (t[0] + t[1] + t[2]) / 3.0 - center;
                normal += an;
                t_mat += DMat3::from_cols(an * d.x, an * d.y, an * d.z);
                // ∫_t δδᵀ dA = (a / 12) (Σ_v d_v d_vᵀ + (Σ_v d_v)(Σ_v d_v)ᵀ).
                let dv = t.map(|v| v - center);
                let sum = dv[0] + dv[1] + dv[2];
                let outer = |u: DVec3| DMat3::from_cols(u * u.x, u * u.y, u * u.z);
                let m = (outer(dv[0]) + outer(dv[1]) + outer(dv[2]) + outer(sum)) * (1.0 / 12.0);
                for (i, si) in s_mat.iter_mut().enumerate() {
                    *si += m * an[i];
                }
                for v in t {
                    radius = radius.max(v.distance(center));
                }
            }
            nodes[ni] = Expansion {
                center,
                radius,
                normal,
                t: t_mat,
                s: s_mat,
            };
        }
        WindingNumber { bvh, nodes, beta }
    }

    /// Whether q is inside: a winding number above one half (the open
    /// mesh's generalized inside, Jacobson et al. 2013).
    pub fn inside(&self, q: DVec3) -> bool {
        self.at(q) > 0.5
    }

    /// The winding number at q.
    pub fn at(&self, q: DVec3) -> f64 {
        if self.bvh.nodes.is_empty() {
            return 0.0;
        }
        let mut w = 0.0;
        let mut stack: Vec<u32> = Vec::with_capacity(64);
        stack.push(0);
        while let Some(ni) = stack.pop() {
            let node = &self.bvh.nodes[ni as usize];
            let e = &self.nodes[ni as usize];
            let x = e.center - q;
            let dist = x.length();
            if dist > self.beta * e.radius && node.count as usize != 1 {
                let d2 = dist * dist;
                let k = x / (4.0 * PI * d2 * dist);
                let mut far = k.dot(e.normal);
                // J : T with J = (I d² - 3 x xᵀ) / (4π d⁵).
                let s = 1.0 / (4.0 * PI * d2 * d2 * dist);
                let trace = e.t.x_axis.x + e.t.y_axis.y + e.t.z_axis.z;
                let xtx = x.dot(e.t * x);
                far += s * (d2 * trace - 3.0 * xtx);
                // ½ H : S with H_ijk = (15 x_i x_j x_k / d² - 3(δ_ij x_k + δ_ik x_j + δ_jk x_i)) / (4π d⁵).
                let (mut sx_diag, mut x_tr, mut xsx) = (0.0, 0.0, 0.0);
                for i in 0..3 {
                    let si = e.s[i];
                    let six = si * x;
                    sx_diag += six[i];
                    x_tr += x[i] * (si.x_axis.x + si.y_axis.y + si.z_axis.z);
                    xsx += x[i] * x.dot(six);
                }
                far += 0.5 * s * (15.0 * xsx / d2 - 3.0 * (2.0 * sx_diag + x_tr));
                w += far;
            } else if node.is_leaf() {
                let first = node.index as usize;
                for t in &self.bvh.triangles[first..first + node.count as usize] {
                    w += triangle_winding(q, t);
                }
            } else {
                stack.push(node.index);
                stack.push(ni + 1);
            }
        }
        w
    }

    /// The exact winding number at q, summing every triangle (for tests).
    pub fn exact(&self, q: DVec3) -> f64 {
        self.bvh
            .triangles
            .iter()
            .map(|t| triangle_winding(q, t))
            .sum()
    }
}

/// The range of `bvh.triangles` under node `ni`.
fn leaf_range(bvh: &Bvh, ni: usize) -> std::ops::Range<usize> {
    let node = bvh.nodes[ni];
    if node.is_leaf() {
        return node.index as usize..(node.index + node.count) as usize;
    }
    // Leftmost leaf start to rightmost leaf end.
    let mut l = ni;
    while !bvh.nodes[l].is_leaf() {
        l += 1;
    }
    let mut r = ni;
    while !bvh.nodes[r].is_leaf() {
        r = bvh.nodes[r].index as usize;
    }
    bvh.nodes[l].index as usize..(bvh.nodes[r].index + bvh.nodes[r].count) as usize
}

/// Meshes for tests here and in other modules.
#[cfg(test)]
pub(crate) mod test_meshes {
    use glam::DVec3;
    use std::f64::consts::PI;

    /// A UV sphere of radius 1 (y up), `nu` segments round and `nv` rings,
    /// outward CCW, optionally with its top cap removed.
    pub(crate) fn uv_sphere(nu: usize, nv: usize, open: bool) -> Vec<[DVec3; 3]> {
        let p = |i: usize, j: usize| {
            let th = PI * j as f64 / nv as f64;
            let ph = 2.0 * PI * i as f64 / nu as f64;
            DVec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin())
        };
        let mut t = Vec::new();
        for j in usize::from(open) * 2..nv {
            for i in 0..nu {
                let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
                if j > 0 {
                    t.push([a, b, c]);
                }
                if j + 1 < nv {
                    t.push([a, c, d]);
                }
            }
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::test_meshes::uv_sphere;
    use super::*;

    #[test]
    fn closed_sphere_is_one_inside_zero_outside() {
        let tris = uv_sphere(24, 12, false);
        let bvh = Bvh::new(&tris[..]);
        let w = WindingNumber::new(&bvh);
        for q in [
            DVec3::ZERO,
            DVec3::new(0.3, -0.5, 0.2),
            DVec3::new(0.0, 0.9, 0.0),
        ] {
            assert!((w.exact(q) - 1.0).abs() < 1e-9, "exact inside {q}");
            assert!((w.at(q) - 1.0).abs() < 5e-3, "fast inside {q}: {}", w.at(q));
        }
        for q in [
            DVec3::splat(2.0),
            DVec3::new(0.0, -1.2, 0.0),
            DVec3::new(10.0, 0.0, 0.0),
        ] {
            assert!(w.exact(q).abs() < 1e-9);
            assert!(w.at(q).abs() < 5e-3, "fast outside {q}: {}", w.at(q));
        }
    }

    #[test]
    fn fast_agrees_with_exact_on_an_open_sphere() {
        let tris = uv_sphere(24, 12, true);
        let bvh = Bvh::new(&tris[..]);
        let w = WindingNumber::new(&bvh);
        let mut worst: f64 = 0.0;
        for i in 0..200 {
            let s = i as f64 * 0.618_033_988_7;
            let q = DVec3::new((s * 7.1).sin(), (s * 3.3).cos(), (s * 5.7).sin())
                * (0.1 + 1.9 * (s.fract()));
            worst = worst.max((w.at(q) - w.exact(q)).abs());
        }
        assert!(worst < 5e-3, "fast winding error {worst}");
        // The centre of a sphere with its cap cut off is still mostly inside.
        assert!(w.at(DVec3::ZERO) > 0.5);
        assert!(w.at(DVec3::new(0.0, 0.99, 0.0)) < 0.5 + 0.2);
    }
}
