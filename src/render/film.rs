//! The film: each pixel's mean radiance with its sample variance, and the
//! AOVs a compositor needs.
//!
//! A pixel is the box-filtered mean of its samples. Beside the beauty it keeps
//! the direct and indirect parts (see `integrator`), the coverage (alpha: the
//! fraction of samples whose camera ray met the stone), and for the samples
//! that met it the mean albedo, normal and depth. Background pixels have zero
//! albedo, normal and depth. The variance is that of the pixel's mean (the
//! samples' variance over their count), which per-pixel statistical tests
//! compare against.

use super::integrator::PathRadiance;
use glam::DVec3;

/// What the camera ray of a sample met.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    pub albedo: [f64; 3],
    pub normal: DVec3,
    pub depth: f64,
}

/// One pixel's running sums.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pixel {
    sum: [f64; 3],
    sum_sq: [f64; 3],
    direct: [f64; 3],
    indirect: [f64; 3],
    hits: usize,
    albedo: [f64; 3],
    normal: DVec3,
    depth: f64,
}

impl Pixel {
    /// Adds one sample: the three channels' paths and the camera ray's surface.
    pub fn add(&mut self, radiance: &[PathRadiance; 3], surface: Option<Surface>) {
        for (c, r) in radiance.iter().enumerate() {
            let l = r.direct + r.indirect;
            self.sum[c] += l;
            self.sum_sq[c] += l * l;
            self.direct[c] += r.direct;
            self.indirect[c] += r.indirect;
        }
        if let Some(s) = surface {
            self.hits += 1;
            for c in 0..3 {
                self.albedo[c] += s.albedo[c];
            }
            self.normal += s.normal;
            self.depth += s.depth;
        }
    }
}

/// A rendered image, rows top first, linear RGB.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub width: usize,
    pub height: usize,
    pub spp: usize,
    /// The seed the samples were drawn with.
    pub seed: u64,
    /// RGB and alpha (coverage).
    pub beauty: Vec<[f32; 4]>,
    /// Variance of each pixel's mean, per channel.
    pub variance: Vec<[f32; 3]>,
    pub direct: Vec<[f32; 3]>,
    pub indirect: Vec<[f32; 3]>,
    pub albedo: Vec<[f32; 3]>,
    /// Unit world-space normal (zero on the background).
    pub normal: Vec<[f32; 3]>,
    /// Distance along the camera's view axis, m (zero on the background).
    pub depth: Vec<f32>,
}

impl Frame {
    /// The frame of `pixels` (row-major) of `spp` samples each, drawn with
    /// `seed`.
    pub fn from_pixels(
        width: usize,
        height: usize,
        spp: usize,
        seed: u64,
        pixels: Vec<Pixel>,
    ) -> Frame {
        let n = spp.max(1) as f64;
        let mut f = Frame {
            width,
            height,
            spp,
            seed,
            beauty: Vec::with_capacity(pixels.len()),
            variance: Vec::with_capacity(pixels.len()),
            direct: Vec::with_capacity(pixels.len()),
            indirect: Vec::with_capacity(pixels.len()),
            albedo: Vec::with_capacity(pixels.len()),
            normal: Vec::with_capacity(pixels.len()),
            depth: Vec::with_capacity(pixels.len()),
        };
        for p in pixels {
            let mean = p.sum.map(|s| s / n);
            let var = [0, 1, 2].map(|c| {
                if spp > 1 {
                    ((p.sum_sq[c] - p.sum[c] * mean[c]) / (n - 1.0)).max(0.0) / n
                } else {
                    0.0
                }
            });
            f.beauty.push([
                mean[0] as f32,
                mean[1] as f32,
                mean[2] as f32,
                (p.hits as f64 / n) as f32,
            ]);
            f.variance.push(var.map(|v| v as f32));
            f.direct.push(p.direct.map(|s| (s / n) as f32));
            f.indirect.push(p.indirect.map(|s| (s / n) as f32));
            let h = p.hits.max(1) as f64;
            f.albedo.push(p.albedo.map(|a| (a / h) as f32));
            let nrm = p.normal.normalize_or_zero();
            f.normal.push([nrm.x as f32, nrm.y as f32, nrm.z as f32]);
            f.depth.push((p.depth / h) as f32);
        }
        f
    }

    /// The beauty as 8-bit sRGB, `exposure` stops brighter, clamped: the
    /// preview beside the EXR.
    pub fn preview_srgb8(&self, exposure: f64) -> Vec<u8> {
        let scale = 2f64.powf(exposure);
        self.beauty
            .iter()
            .flat_map(|p| {
                [0, 1, 2].map(|c| crate::quarry::optics::linear_to_srgb8(p[c] as f64 * scale))
            })
            .collect()
    }

    /// The mean of the beauty over all pixels, per channel.
    pub fn mean(&self) -> [f64; 3] {
        let n = self.beauty.len().max(1) as f64;
        [0, 1, 2].map(|c| self.beauty.iter().map(|p| p[c] as f64).sum::<f64>() / n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixel_keeps_mean_and_variance_of_the_mean() {
        let mut p = Pixel::default();
        let samples = [1.0, 2.0, 3.0, 6.0];
        for (i, &l) in samples.iter().enumerate() {
            let r = PathRadiance {
                direct: l,
                indirect: 0.0,
            };
            let surf = (i % 2 == 0).then_some(Surface {
                albedo: [0.5; 3],
                normal: DVec3::Y,
                depth: 2.0,
            });
            p.add(&[r; 3], surf);
        }
        let f = Frame::from_pixels(1, 1, 4, 0, vec![p]);
        assert_eq!(f.beauty[0], [3.0, 3.0, 3.0, 0.5]);
        // Sample variance 14/3, of the mean 14/12.
        assert!((f.variance[0][0] - 14.0 / 12.0).abs() < 1e-6);
        assert_eq!(f.albedo[0], [0.5; 3]);
        assert_eq!(f.normal[0], [0.0, 1.0, 0.0]);
        assert_eq!(f.depth[0], 2.0);
        assert_eq!(f.direct[0], [3.0; 3]);
    }
}
