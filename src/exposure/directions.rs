//! Deterministic directions over a spherical cap, and vertex normals.

use crate::mesh::Mesh;
use glam::DVec3;

/// `n` directions spread evenly over the cap of half-angle `half_angle` (radians)
/// around the unit vector `axis`: a Fibonacci spiral, uniform in solid angle
/// (cos θ evenly spaced, azimuth advanced by the golden angle).
pub fn cap_directions(axis: DVec3, half_angle: f64, n: usize) -> Vec<DVec3> {
    let (t, b) = axis.any_orthonormal_pair();
    let cos_max = half_angle.cos();
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|k| {
            let z = 1.0 - (1.0 - cos_max) * (k as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * k as f64;
            (axis * z + t * (r * phi.cos()) + b * (r * phi.sin())).normalize()
        })
        .collect()
}

/// Area-weighted vertex normals from the triangles' cross products (the file's
/// normals are not trusted for orientation). Zero for unreferenced vertices.
pub fn vertex_normals(mesh: &Mesh) -> Vec<DVec3> {
    crate::mesh::area_weighted_sums(&mesh.positions, &mesh.triangles)
        .into_iter()
        .map(|v| v.normalize_or_zero())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cap_directions_stay_in_the_cap_and_centre_on_the_axis() {
        let axis = DVec3::new(1.0, 2.0, -0.5).normalize();
        let d = cap_directions(axis, 0.4, 200);
        assert!(d.iter().all(|v| v.dot(axis) >= 0.4f64.cos() - 1e-12));
        let mean: DVec3 = d.iter().copied().sum::<DVec3>() / 200.0;
        assert!(mean.normalize().dot(axis) > 0.9999);
        // A hemisphere: the mean cosine of a uniform hemisphere is 1/2.
        let h = cap_directions(DVec3::Z, std::f64::consts::FRAC_PI_2, 2000);
        let c: f64 = h.iter().map(|v| v.z).sum::<f64>() / 2000.0;
        assert!((c - 0.5).abs() < 1e-3, "{c}");
    }
}
