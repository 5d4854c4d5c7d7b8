//! A pinhole camera, and the default view that frames an asset.
//!
//! Image coordinates (u, v) run over [0, 1]², u to the right and v down, the
//! way the film stores rows (top row first). The vertical field of view is
//! `fov` degrees; the horizontal one follows from the aspect ratio.

use glam::DVec3;

/// A pinhole camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: DVec3,
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    /// tan(fov/2), vertical.
    tan_half: f64,
    /// Width over height.
    aspect: f64,
}

/// A camera that cannot be built from what was given.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CameraError {
    #[error("the eye and the target are the same point")]
    NoDirection,
    #[error("the up vector is zero or parallel to the view direction")]
    Up,
    #[error("field of view {} degrees: expected more than 0 and less than 180", crate::num::Num(*.0))]
    Fov(f64),
    #[error("{0}: a coordinate is not a finite number")]
    NotFinite(&'static str),
}

impl Camera {
    /// A camera at `eye` looking at `target`, with `up` the image's up
    /// direction, vertical field of view `fov_deg` and `aspect` = width/height.
    pub fn look_at(
        eye: DVec3,
        target: DVec3,
        up: DVec3,
        fov_deg: f64,
        aspect: f64,
    ) -> Result<Camera, CameraError> {
        for (name, v) in [("eye", eye), ("target", target), ("up", up)] {
            if !v.is_finite() {
                return Err(CameraError::NotFinite(name));
            }
        }
        if !(fov_deg > 0.0 && fov_deg < 180.0) {
            return Err(CameraError::Fov(fov_deg));
        }
        let forward = (target - eye)
            .try_normalize()
            .ok_or(CameraError::NoDirection)?;
        let right = forward.cross(up).try_normalize().ok_or(CameraError::Up)?;
        let up = right.cross(forward);
        Ok(Camera {
            eye,
            forward,
            right,
            up,
            tan_half: (fov_deg.to_radians() / 2.0).tan(),
            aspect,
        })
    }

    /// The vertical field of view of [`Camera::framing`], degrees.
    pub const FRAMING_FOV: f64 = 30.0;

    /// The default view of an asset with bounds `[lo, hi]` and up axis `up`:
    /// from the front right, a little above, with a 30° vertical field of view
    /// and the bounding sphere filling the frame's shorter side.
    pub fn framing(lo: DVec3, hi: DVec3, up: DVec3, aspect: f64) -> Camera {
        let center = (lo + hi) / 2.0;
        let radius = ((hi - lo).length() / 2.0).max(1e-6);
        // The file's up axis, and "front" taken as +Z for Y-up and -Y for Z-up.
        let front = if up.z.abs() > 0.5 {
            -DVec3::Y
        } else {
            DVec3::Z
        };
        let side = front.cross(up);
        let dir = (front * 1.0 + side * 0.55 + up * 0.45).normalize();
        let fov = Camera::FRAMING_FOV;
        let half = (fov.to_radians() / 2.0)
            .tan()
            .min((fov.to_radians() / 2.0).tan() * aspect);
        let distance = radius * 1.08 / half.atan().sin();
        // The inputs are finite and the direction not parallel to up.
        Camera::look_at(center + dir * distance, center, up, fov, aspect).unwrap_or(Camera {
            eye: center + dir * distance,
            forward: -dir,
            right: side,
            up,
            tan_half: half,
            aspect,
        })
    }

    /// The unit direction of the ray through image point (u, v).
    pub fn ray(&self, u: f64, v: f64) -> DVec3 {
        let x = (2.0 * u - 1.0) * self.tan_half * self.aspect;
        let y = (1.0 - 2.0 * v) * self.tan_half;
        (self.forward + self.right * x + self.up * y).normalize()
    }

    /// The camera's unit axes in the world: right, up, and back (from the
    /// target toward the eye).
    pub fn frame(&self) -> (DVec3, DVec3, DVec3) {
        (self.right, self.up, -self.forward)
    }

    /// Distance along the view axis (the depth AOV) of a point.
    pub fn depth(&self, p: DVec3) -> f64 {
        (p - self.eye).dot(self.forward)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_span_the_field_of_view() {
        let c = Camera::look_at(DVec3::ZERO, -DVec3::Z, DVec3::Y, 90.0, 2.0).unwrap();
        assert!((c.ray(0.5, 0.5) + DVec3::Z).length() < 1e-12);
        // Top edge at 45° up, right edge at atan(2) right.
        let top = c.ray(0.5, 0.0);
        assert!((top.y.atan2(-top.z) - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        let right = c.ray(1.0, 0.5);
        assert!((right.x.atan2(-right.z) - 2f64.atan()).abs() < 1e-12);
        assert!((c.depth(DVec3::new(3.0, 1.0, -2.0)) - 2.0).abs() < 1e-12);
        assert_eq!(
            Camera::look_at(DVec3::ZERO, DVec3::ZERO, DVec3::Y, 40.0, 1.0),
            Err(CameraError::NoDirection)
        );
        assert!(Camera::look_at(DVec3::ZERO, DVec3::Y, DVec3::Y, 40.0, 1.0).is_err());
        assert!(Camera::look_at(DVec3::ZERO, DVec3::Z, DVec3::Y, 180.0, 1.0).is_err());
    }

    #[test]
    fn framing_sees_every_corner() {
        for up in [DVec3::Y, DVec3::Z] {
            for aspect in [0.5, 1.0, 2.0] {
                let (lo, hi) = (DVec3::new(-1.0, 0.0, -0.3), DVec3::new(2.0, 1.5, 0.4));
                let c = Camera::framing(lo, hi, up, aspect);
                for i in 0..8 {
                    let p = DVec3::new(
                        if i & 1 == 0 { lo.x } else { hi.x },
                        if i & 2 == 0 { lo.y } else { hi.y },
                        if i & 4 == 0 { lo.z } else { hi.z },
                    );
                    let d = p - c.eye;
                    let z = d.dot(c.forward);
                    assert!(z > 0.0);
                    let x = d.dot(c.right) / z / (c.tan_half * c.aspect);
                    let y = d.dot(c.up) / z / c.tan_half;
                    assert!(x.abs() < 1.0 && y.abs() < 1.0, "{up} {aspect}: {x} {y}");
                }
            }
        }
    }
}
