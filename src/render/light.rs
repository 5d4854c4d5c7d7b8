//! Lights: a point light, the sun, and the environment around the scene.
//!
//! Quantities are linear RGB radiometry in SI units: a point light's radiant
//! intensity in W/sr, the sun's irradiance in W/m² on a surface facing it, and
//! the environment's radiance in W/(m²·sr). The sun is a disc of angular
//! radius `half_angle` (0.265° for the real sun) of uniform radiance
//! `E / Ω`, with `Ω = 2π (1 - cos half_angle)` its solid angle.
//!
//! The environment is seen by rays that leave the scene. It is a constant, or a
//! latitude–longitude map: direction (x, y, z) in the scene's frame, with the
//! scene's up axis as the map's pole, maps to the column `φ/2π` (φ the angle
//! around up, from the scene's front) and the row `θ/π` (θ from up).

use super::phase::orthonormal;
use glam::DVec3;
use std::f64::consts::PI;

/// A light that shadow rays can sample.
#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    /// A point at `position` (m) with radiant intensity `intensity` (W/sr).
    Point {
        position: DVec3,
        intensity: [f64; 3],
    },
    /// The sun in direction `direction` (unit, from the scene toward the sun)
    /// with irradiance `irradiance` (W/m²) and angular radius `half_angle`
    /// (radians; 0 makes it a directional light).
    Sun {
        direction: DVec3,
        irradiance: [f64; 3],
        half_angle: f64,
    },
}

/// A direction toward a light, with what it delivers along it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Unit direction from the shaded point toward the light.
    pub wi: DVec3,
    /// Distance to the light (infinite for the sun).
    pub distance: f64,
    /// Irradiance-like weight: the light's contribution divided by the pdf of
    /// the direction, so that `weight · phase · transmittance` is the estimate.
    pub weight: [f64; 3],
}

impl Light {
    /// A direction toward the light from `p`, from two uniform numbers.
    pub fn sample(&self, p: DVec3, u: [f64; 2]) -> Option<LightSample> {
        match *self {
            Light::Point {
                position,
                intensity,
            } => {
                let d = position - p;
                let r2 = d.length_squared();
                if !(r2 > 0.0) {
                    return None;
                }
                let r = r2.sqrt();
                Some(LightSample {
                    wi: d / r,
                    distance: r,
                    weight: intensity.map(|i| i / r2),
                })
            }
            Light::Sun {
                direction,
                irradiance,
                half_angle,
            } => Some(LightSample {
                wi: sample_cone(direction, half_angle, u),
                distance: f64::INFINITY,
                weight: irradiance,
            }),
        }
    }
}

/// A direction uniform over the cone of half angle `half_angle` around unit
/// `axis`.
pub fn sample_cone(axis: DVec3, half_angle: f64, u: [f64; 2]) -> DVec3 {
    if half_angle <= 0.0 {
        return axis;
    }
    let cos_max = half_angle.cos();
    let cos_t = 1.0 - u[0] * (1.0 - cos_max);
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = 2.0 * PI * u[1];
    let (t, b) = orthonormal(axis);
    (t * (sin_t * phi.cos()) + b * (sin_t * phi.sin()) + axis * cos_t).normalize()
}

/// The radiance arriving from directions that leave the scene.
#[derive(Clone, Debug, PartialEq)]
pub enum Environment {
    Constant([f64; 3]),
    /// A latitude–longitude map, rows top (toward up) first.
    LatLong {
        width: usize,
        height: usize,
        texels: Vec<[f32; 3]>,
        /// The scene's up axis and front direction, unit and orthogonal.
        up: DVec3,
        front: DVec3,
    },
}

impl Environment {
    /// The radiance seen looking along unit `d`.
    pub fn radiance(&self, d: DVec3) -> [f64; 3] {
        match self {
            Environment::Constant(c) => *c,
            Environment::LatLong {
                width,
                height,
                texels,
                up,
                front,
            } => {
                let side = front.cross(*up);
                let theta = d.dot(*up).clamp(-1.0, 1.0).acos();
                let phi = d.dot(side).atan2(d.dot(*front)).rem_euclid(2.0 * PI);
                let col = ((phi / (2.0 * PI) * *width as f64) as usize).min(width - 1);
                let row = ((theta / PI * *height as f64) as usize).min(height - 1);
                texels[row * width + col].map(f64::from)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_light_falls_off_with_the_square_of_distance() {
        let l = Light::Point {
            position: DVec3::new(0.0, 2.0, 0.0),
            intensity: [4.0, 8.0, 12.0],
        };
        let s = l.sample(DVec3::ZERO, [0.5, 0.5]).unwrap();
        assert_eq!(s.wi, DVec3::Y);
        assert_eq!(s.distance, 2.0);
        assert_eq!(s.weight, [1.0, 2.0, 3.0]);
        assert!(l.sample(DVec3::new(0.0, 2.0, 0.0), [0.0; 2]).is_none());
    }

    /// The sun's directions are uniform over its disc: χ² over rings of equal
    /// solid angle, and none outside.
    #[test]
    fn sun_directions_fill_its_disc_uniformly() {
        use crate::render::rng::Rng;
        use crate::render::stats::chi_square_p;
        let axis = DVec3::new(0.2, 0.9, -0.3).normalize();
        let half = 0.1;
        let sun = Light::Sun {
            direction: axis,
            irradiance: [1.0; 3],
            half_angle: half,
        };
        let rings = 16;
        let n = 64_000;
        let mut counts = vec![0.0; rings];
        let mut rng = Rng::new(5, 0);
        for _ in 0..n {
            let s = sun.sample(DVec3::ZERO, rng.next2()).unwrap();
            let c = s.wi.dot(axis);
            assert!(c >= half.cos() - 1e-12);
            // Equal solid angle per ring: equal steps in cos θ.
            let i = ((1.0 - c) / (1.0 - half.cos()) * rings as f64) as usize;
            counts[i.min(rings - 1)] += 1.0;
        }
        assert!(chi_square_p(&counts, &vec![n as f64 / rings as f64; rings]) > 1e-3);
    }

    #[test]
    fn lat_long_maps_the_pole_to_the_top_row() {
        let (w, h) = (4, 2);
        let texels = (0..w * h).map(|i| [i as f32; 3]).collect();
        let env = Environment::LatLong {
            width: w,
            height: h,
            texels,
            up: DVec3::Y,
            front: DVec3::Z,
        };
        assert_eq!(env.radiance(DVec3::new(0.0, 0.9, 0.1).normalize())[0], 0.0);
        assert_eq!(env.radiance(DVec3::new(0.0, -0.9, 0.1).normalize())[0], 4.0);
        // A quarter turn around up moves one column.
        assert_eq!(env.radiance(DVec3::new(-0.9, 0.1, 0.0).normalize())[0], 1.0);
    }
}
