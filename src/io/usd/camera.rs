//! UsdGeomCamera prims of a composed stage, as pinhole cameras in metres.
//!
//! Following the UsdGeomCamera schema
//! (<https://openusd.org/release/api/class_usd_geom_camera.html>): the camera
//! looks down −Z of its local frame with +Y up; its world matrix composes the
//! xformOp stacks as for meshes (see `xform`), and its position is scaled by
//! the stage's `metersPerUnit`. The vertical field of view is
//! `2 atan(verticalAperture / (2 focalLength))` (both in the same tenths of a
//! scene unit, so the ratio is unitless), with the schema's fallbacks
//! `focalLength` 50 and `verticalAperture` 15.2908, `horizontalAperture`
//! 20.955. Orthographic cameras are refused. Values follow the time policy of
//! `values` (default, else earliest sample).

use super::values::{resolved, scalar, text, Ctx};
use super::{guarded, open_stage, type_name_of, world_matrix};
use crate::io::{Location, ReadError};
use glam::DVec3;
use openusd::usd::PrimPredicate;
use std::collections::HashMap;
use std::path::Path;

/// A camera of the stage.
#[derive(Clone, Debug, PartialEq)]
pub struct StageCamera {
    /// The prim path, e.g. `/World/Cam`.
    pub path: String,
    /// Metres, world frame.
    pub eye: DVec3,
    /// Unit view direction.
    pub forward: DVec3,
    /// Unit up direction, perpendicular to `forward`.
    pub up: DVec3,
    /// Vertical field of view, degrees.
    pub vertical_fov_deg: f64,
    /// Width over height of the aperture.
    pub aspect: f64,
}

/// Every Camera prim of the stage at `path`, in traversal order.
pub fn read_cameras(path: &Path) -> Result<Vec<StageCamera>, ReadError> {
    guarded(path, |name, _| {
        let (stage, meters_per_unit, _) = open_stage(path, name)?;
        let mut paths = Vec::new();
        stage
            .traverse(PrimPredicate::DEFAULT, |p| paths.push(p.clone()))
            .map_err(|e| {
                ReadError::malformed(
                    path,
                    Location::File,
                    format!("cannot traverse the stage: {e:#}"),
                )
            })?;
        let mut worlds = HashMap::new();
        let mut cameras = Vec::new();
        for prim_path in &paths {
            let ctx = Ctx {
                file: path,
                prim: prim_path.as_str().to_string(),
            };
            if type_name_of(&stage, prim_path, &ctx)? != "Camera" {
                continue;
            }
            let prim = stage.prim(prim_path.clone());
            let number = |name: &str, fallback: f64| -> Result<f64, ReadError> {
                match resolved(&prim.attribute(name), &ctx)? {
                    None => Ok(fallback),
                    Some(v) => match scalar(&v) {
                        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
                        _ => Err(ctx.malformed(format!("{name} is not a positive number"))),
                    },
                }
            };
            if let Some(p) = resolved(&prim.attribute("projection"), &ctx)? {
                if text(&p).as_deref() != Some("perspective") {
                    return Err(ctx.unsupported(
                        "the camera's projection is not perspective; only pinhole cameras render",
                    ));
                }
            }
            let focal = number("focalLength", 50.0)?;
            let vertical = number("verticalAperture", 15.2908)?;
            let horizontal = number("horizontalAperture", 20.955)?;
            let world = world_matrix(&stage, prim_path, &mut worlds, path)?;
            let eye = world.transform_point3(DVec3::ZERO) * meters_per_unit;
            let forward = world.transform_vector3(DVec3::NEG_Z).try_normalize();
            let up = world.transform_vector3(DVec3::Y);
            let (Some(forward), true) = (forward, eye.is_finite()) else {
                return Err(ctx.malformed("the camera's transform is degenerate"));
            };
            let Some(up) = (up - forward * up.dot(forward)).try_normalize() else {
                return Err(ctx.malformed("the camera's transform is degenerate"));
            };
            cameras.push(StageCamera {
                path: ctx.prim.clone(),
                eye,
                forward,
                up,
                vertical_fov_deg: 2.0 * (vertical / (2.0 * focal)).atan().to_degrees(),
                aspect: horizontal / vertical,
            });
        }
        Ok(cameras)
    })
}
