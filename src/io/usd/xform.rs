//! UsdGeomXformable: local-to-world matrices from `xformOpOrder` stacks.
//!
//! Follows the UsdGeom Xformable schema
//! (<https://openusd.org/release/api/class_usd_geom_xformable.html>): a prim's
//! local transform is the product of the ops named in `xformOpOrder`, the
//! first entry outermost (in column-vector form `M = op[0] * op[1] * ...`, so
//! the last op acts on the point first); `!invert!` before an op name inverts
//! it; a leading `!resetXformStack!` makes the prim ignore its ancestors'
//! transforms. The world matrix is the product of the local matrices from the
//! root down.
//!
//! Op kinds: `translate`, `translateX|Y|Z`, `scale`, `scaleX|Y|Z`,
//! `rotateX|Y|Z` (degrees), the six three-axis `rotateXYZ`... orders
//! (`rotateXYZ` turns about X first, then Y, then Z), `orient` (a quaternion,
//! normalized here) and `transform` (a `matrix4d`, stored by USD row-major in
//! row-vector convention, i.e. the transpose of our column-vector matrix).
//! An op may carry a suffix (`xformOp:translate:pivot`). Values are resolved
//! with the time policy of `super::values` (default, else earliest sample).
//!
//! As in C++ USD, only Xformable prims contribute: authored ops on prims of
//! the non-Xformable types `Scope`, `Material`, `Shader`, `NodeGraph`,
//! `GeomSubset` and on typeless prims are ignored.

use super::values::{resolved, scalar, type_of, Ctx};
use crate::io::ReadError;
use glam::{DMat4, DQuat, DVec3};
use openusd::sdf::Value;
use openusd::usd::Prim;

/// Types whose prims are not UsdGeomXformable and so carry no transform.
const NOT_XFORMABLE: &[&str] = &["", "Scope", "Material", "Shader", "NodeGraph", "GeomSubset"];

/// The local transform of `prim` and whether it resets the transform stack.
pub fn local(prim: &Prim, type_name: &str, ctx: &Ctx) -> Result<(DMat4, bool), ReadError> {
    if NOT_XFORMABLE.contains(&type_name) {
        return Ok((DMat4::IDENTITY, false));
    }
    let order = match resolved(&prim.attribute("xformOpOrder"), ctx)? {
        None => return Ok((DMat4::IDENTITY, false)),
        Some(Value::TokenVec(v)) => v.iter().map(|t| t.as_str().to_string()).collect(),
        Some(Value::StringVec(v)) => v,
        Some(other) => {
            return Err(ctx.malformed(format!(
                "xformOpOrder is {}, expected token[]",
                type_of(&other)
            )))
        }
    };
    let mut m = DMat4::IDENTITY;
    let mut reset = false;
    for (i, entry) in order.iter().enumerate() {
        if entry == "!resetXformStack!" {
            if i != 0 {
                return Err(ctx.malformed(format!(
                    "xformOpOrder has !resetXformStack! at position {i}; it is only valid first"
                )));
            }
            reset = true;
            continue;
        }
        let (invert, name) = match entry.strip_prefix("!invert!") {
            Some(n) => (true, n),
            None => (false, entry.as_str()),
        };
        let op = op_matrix(prim, name, ctx)?;
        let op = if invert {
            if op.determinant().abs() < 1e-300 {
                return Err(ctx.malformed(format!(
                    "{entry}: the op is singular and cannot be inverted"
                )));
            }
            op.inverse()
        } else {
            op
        };
        m *= op;
    }
    if !m.is_finite() {
        return Err(
            ctx.malformed("the composed transform is not finite (its ops overflow)".to_string())
        );
    }
    Ok((m, reset))
}

/// The matrix of the single op attribute `name` (`xformOp:<kind>[:suffix]`).
fn op_matrix(prim: &Prim, name: &str, ctx: &Ctx) -> Result<DMat4, ReadError> {
    let kind = name
        .strip_prefix("xformOp:")
        .and_then(|k| k.split(':').next())
        .ok_or_else(|| {
            ctx.malformed(format!(
                "xformOpOrder entry {name:?} is not an xformOp: attribute"
            ))
        })?;
    let value = resolved(&prim.attribute(name), ctx)?
        .ok_or_else(|| ctx.malformed(format!("xformOpOrder names {name}, which has no value")))?;
    let bad = |want: &str| ctx.malformed(format!("{name} is {}, expected {want}", type_of(&value)));
    let finite = |x: f64| {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(ctx.malformed(format!("{name} has a non-finite value")))
        }
    };
    let vec3 = || -> Result<DVec3, ReadError> {
        let v = match &value {
            Value::Vec3d(a) => DVec3::new(a.x, a.y, a.z),
            Value::Vec3f(a) => DVec3::new(a.x as f64, a.y as f64, a.z as f64),
            Value::Vec3h(a) => DVec3::new(a.x.to_f64(), a.y.to_f64(), a.z.to_f64()),
            _ => return Err(bad("a 3-vector")),
        };
        if v.is_finite() {
            Ok(v)
        } else {
            Err(ctx.malformed(format!(
                "{name} has a non-finite value {}",
                crate::num::Nums3::from(v)
            )))
        }
    };
    let one = || {
        scalar(&value)
            .ok_or_else(|| bad("a number"))
            .and_then(finite)
    };
    let deg = |d: f64| d.to_radians();
    Ok(match kind {
        "translate" => DMat4::from_translation(vec3()?),
        "translateX" => DMat4::from_translation(DVec3::X * one()?),
        "translateY" => DMat4::from_translation(DVec3::Y * one()?),
        "translateZ" => DMat4::from_translation(DVec3::Z * one()?),
        "scale" => DMat4::from_scale(vec3()?),
        "scaleX" => DMat4::from_scale(DVec3::new(one()?, 1.0, 1.0)),
        "scaleY" => DMat4::from_scale(DVec3::new(1.0, one()?, 1.0)),
        "scaleZ" => DMat4::from_scale(DVec3::new(1.0, 1.0, one()?)),
        "rotateX" => DMat4::from_rotation_x(deg(one()?)),
        "rotateY" => DMat4::from_rotation_y(deg(one()?)),
        "rotateZ" => DMat4::from_rotation_z(deg(one()?)),
        "rotateXYZ" | "rotateXZY" | "rotateYXZ" | "rotateYZX" | "rotateZXY" | "rotateZYX" => {
            let a = vec3()?;
            let axis = |c: u8| match c {
                b'X' => DMat4::from_rotation_x(deg(a.x)),
                b'Y' => DMat4::from_rotation_y(deg(a.y)),
                _ => DMat4::from_rotation_z(deg(a.z)),
            };
            // The first named axis acts first, so it is rightmost.
            let b = kind.as_bytes();
            axis(b[8]) * axis(b[7]) * axis(b[6])
        }
        "orient" => {
            let q = match &value {
                Value::Quatd(q) => DQuat::from_xyzw(q.x, q.y, q.z, q.w),
                Value::Quatf(q) => DQuat::from_xyzw(q.x as f64, q.y as f64, q.z as f64, q.w as f64),
                Value::Quath(q) => {
                    DQuat::from_xyzw(q.x.to_f64(), q.y.to_f64(), q.z.to_f64(), q.w.to_f64())
                }
                _ => return Err(bad("a quaternion")),
            };
            if !q.is_finite() || q.length() < 1e-12 {
                let [x, y, z, w] = q.to_array().map(crate::num::Num);
                return Err(ctx.malformed(format!(
                    "{name} is not a usable rotation: ({x}, {y}, {z}, {w})"
                )));
            }
            DMat4::from_quat(q.normalize())
        }
        "transform" => match &value {
            Value::Matrix4d(m) => {
                let m = DMat4::from_cols_array(&m.0);
                if !m.is_finite() {
                    return Err(ctx.malformed(format!("{name} has a non-finite value")));
                }
                m
            }
            _ => return Err(bad("matrix4d")),
        },
        other => return Err(ctx.unsupported(format!("{name}: unknown xformOp kind {other:?}"))),
    })
}
