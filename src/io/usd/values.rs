//! Attribute values of a composed stage, resolved and converted to our types.
//!
//! Time policy (used for every attribute the reader reads, xformOps
//! included): the attribute's `default` value when one is authored, else its
//! earliest time sample, else no value. This equals USD's
//! `UsdTimeCode::Default()` query whenever a default is authored, and
//! `UsdTimeCode::EarliestTime()` for attributes that only have samples. It
//! differs from C++ USD at `EarliestTime` for an attribute that has both a
//! default and samples (USD would give the sample there; we give the default).

use crate::io::{Location, ReadError};
use openusd::sdf::Value;
use openusd::usd::{Attribute, Prim, TimeCode};
use std::path::Path;

/// The file and prim being read, to build errors that name both.
pub struct Ctx<'a> {
    pub(crate) file: &'a Path,
    pub(crate) prim: String,
}

impl Ctx<'_> {
    pub fn malformed(&self, msg: impl Into<String>) -> ReadError {
        ReadError::malformed(self.file, Location::Prim(self.prim.clone()), msg)
    }

    pub fn unsupported(&self, msg: impl Into<String>) -> ReadError {
        ReadError::unsupported(self.file, Location::Prim(self.prim.clone()), msg)
    }
}

/// The resolved value of `attr` under the time policy of this module.
pub fn resolved(attr: &Attribute, ctx: &Ctx) -> Result<Option<Value>, ReadError> {
    let name = attr_name(attr);
    let default = attr
        .get::<Value>()
        .map_err(|e| ctx.malformed(format!("{name}: cannot read the default value: {e:#}")))?;
    if let Some(v) = default.filter(is_value) {
        return Ok(Some(v));
    }
    // The composed sample map, searched for its smallest time: openusd 0.6
    // keeps `.usda` samples in authored order (unsorted), so its own
    // "earliest" query and `time_sample_times().first()` can be wrong.
    let samples = attr
        .time_samples()
        .map_err(|e| ctx.malformed(format!("{name}: cannot read the time samples: {e:#}")))?;
    if let Some(samples) = samples {
        return Ok(samples
            .into_iter()
            .filter(|(t, _)| !t.is_nan())
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, v)| v)
            .filter(is_value));
    }
    // Samples reached some other way (value clips): the smallest listed time.
    let times = attr
        .time_sample_times()
        .map_err(|e| ctx.malformed(format!("{name}: cannot read the time samples: {e:#}")))?;
    let Some(first) = times
        .into_iter()
        .filter(|t| !t.is_nan())
        .min_by(f64::total_cmp)
    else {
        return Ok(None);
    };
    let v = attr.get_at::<Value>(TimeCode::new(first)).map_err(|e| {
        ctx.malformed(format!(
            "{name}: cannot read the time sample at {}: {e:#}",
            crate::num::Num(first)
        ))
    })?;
    Ok(v.filter(is_value))
}

/// Blocked (`None`) values read as no value at all.
fn is_value(v: &Value) -> bool {
    !matches!(v, Value::None | Value::ValueBlock)
}

/// The property name of `attr` (`points`, `primvars:displayColor`, ...).
pub fn attr_name(attr: &Attribute) -> String {
    attr.path()
        .as_str()
        .rsplit_once('.')
        .map(|(_, n)| n.to_string())
        .unwrap_or_else(|| attr.path().as_str().to_string())
}

/// A short name of a value's type for messages: the name of its variant
/// (`Double`, `Token`, `Vec3fVec`), never the value itself.
pub fn type_of(v: &Value) -> String {
    let dbg = format!("{v:?}");
    dbg.split(['(', ' ', '{']).next().unwrap_or("").to_string()
}

/// `attr` of `prim` as a list of 3-vectors in `f64`, from `point3f[]`,
/// `float3[]`, `double3[]`, `half3[]` and the roles built on them.
pub fn vec3_array(v: &Value) -> Option<Vec<[f64; 3]>> {
    Some(match v {
        Value::Vec3fVec(a) => a
            .iter()
            .map(|p| [p.x as f64, p.y as f64, p.z as f64])
            .collect(),
        Value::Vec3dVec(a) => a.iter().map(|p| [p.x, p.y, p.z]).collect(),
        Value::Vec3hVec(a) => a
            .iter()
            .map(|p| [p.x.to_f64(), p.y.to_f64(), p.z.to_f64()])
            .collect(),
        _ => return None,
    })
}

/// An integer array (`int[]`, also `int64[]`, `uint[]`) widened to `i64`.
pub fn int_array(v: &Value) -> Option<Vec<i64>> {
    Some(match v {
        Value::IntVec(a) => a.iter().map(|&i| i as i64).collect(),
        Value::Int64Vec(a) => a.clone(),
        Value::UintVec(a) => a.iter().map(|&i| i as i64).collect(),
        _ => return None,
    })
}

/// A floating-point array with `width` components per element (1 for
/// `float[]`, 2 for `float2[]`/`texCoord2f[]`, 3 for `float3[]`/`color3f[]`,
/// ...), flattened; `None` for any other type.
pub fn float_array(v: &Value) -> Option<(usize, Vec<f32>)> {
    fn flat<const N: usize, T: Copy>(a: &[T], f: impl Fn(T) -> [f32; N]) -> (usize, Vec<f32>) {
        (N, a.iter().flat_map(|&x| f(x)).collect())
    }
    Some(match v {
        Value::FloatVec(a) => (1, a.clone()),
        Value::DoubleVec(a) => (1, a.iter().map(|&x| x as f32).collect()),
        Value::HalfVec(a) => (1, a.iter().map(|x| x.to_f32()).collect()),
        Value::Vec2fVec(a) => flat(a, |p| [p.x, p.y]),
        Value::Vec2dVec(a) => flat(a, |p| [p.x as f32, p.y as f32]),
        Value::Vec2hVec(a) => flat(a, |p| [p.x.to_f32(), p.y.to_f32()]),
        Value::Vec3fVec(a) => flat(a, |p| [p.x, p.y, p.z]),
        Value::Vec3dVec(a) => flat(a, |p| [p.x as f32, p.y as f32, p.z as f32]),
        Value::Vec3hVec(a) => flat(a, |p| [p.x.to_f32(), p.y.to_f32(), p.z.to_f32()]),
        Value::Vec4fVec(a) => flat(a, |p| [p.x, p.y, p.z, p.w]),
        Value::Vec4dVec(a) => flat(a, |p| [p.x as f32, p.y as f32, p.z as f32, p.w as f32]),
        Value::Vec4hVec(a) => flat(a, |p| {
            [p.x.to_f32(), p.y.to_f32(), p.z.to_f32(), p.w.to_f32()]
        }),
        _ => return None,
    })
}

/// A token or string value as text.
pub fn text(v: &Value) -> Option<String> {
    match v {
        Value::Token(t) => Some(t.as_str().to_string()),
        Value::String(s) => Some(s.clone()),
        _ => None,
    }
}

/// A scalar number of any numeric type as `f64`.
pub fn scalar(v: &Value) -> Option<f64> {
    Some(match v {
        Value::Double(d) => *d,
        Value::Float(f) => *f as f64,
        Value::Half(h) => h.to_f64(),
        Value::Int(i) => *i as f64,
        Value::Int64(i) => *i as f64,
        Value::Uint(i) => *i as f64,
        Value::Uint64(i) => *i as f64,
        _ => return None,
    })
}

/// How a primvar's values map onto the mesh (UsdGeom `interpolation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    Constant,
    Uniform,
    Varying,
    Vertex,
    FaceVarying,
}

/// A primvar resolved to one run of `width` floats per element, with
/// `:indices` already applied.
pub struct Primvar {
    pub(crate) interpolation: Interpolation,
    /// Floats per element: 1 for `float[]`, 3 for `color3f[]`, ...
    pub(crate) width: usize,
    /// The `elementSize` metadata (values per mesh element), fallback 1.
    pub(crate) element_size: i64,
    pub(crate) values: Vec<f32>,
}

impl Primvar {
    /// Number of elements (values / width).
    pub fn len(&self) -> usize {
        self.values.len() / self.width.max(1)
    }

    pub fn element(&self, i: usize) -> &[f32] {
        &self.values[i * self.width..(i + 1) * self.width]
    }
}

/// Reads the attribute `name` of `prim` as a primvar: its value (indexed
/// through `<name>:indices` when that holds a non-empty array), its
/// `interpolation` (fallback `fallback`) and `elementSize`. `Ok(None)` when
/// the attribute has no value or is not of a floating-point type.
pub fn primvar(
    prim: &Prim,
    name: &str,
    fallback: Interpolation,
    ctx: &Ctx,
) -> Result<Option<Primvar>, ReadError> {
    let attr = prim.attribute(name);
    let Some(value) = resolved(&attr, ctx)? else {
        return Ok(None);
    };
    let Some((width, mut values)) = float_array(&value) else {
        return Ok(None);
    };
    let interpolation = match attr
        .get_metadata::<Value>("interpolation")
        .map_err(|e| ctx.malformed(format!("{name}: cannot read its interpolation: {e:#}")))?
        .as_ref()
        .and_then(text)
        .as_deref()
    {
        None => fallback,
        Some("constant") => Interpolation::Constant,
        Some("uniform") => Interpolation::Uniform,
        Some("varying") => Interpolation::Varying,
        Some("vertex") => Interpolation::Vertex,
        Some("faceVarying") => Interpolation::FaceVarying,
        Some(other) => {
            return Err(ctx.malformed(format!("{name}: unknown interpolation {other:?}")))
        }
    };
    let element_size = attr
        .get_metadata::<Value>("elementSize")
        .map_err(|e| ctx.malformed(format!("{name}: cannot read its elementSize: {e:#}")))?
        .as_ref()
        .and_then(scalar)
        .unwrap_or(1.0) as i64;
    let index_name = format!("{name}:indices");
    if let Some(idx) = resolved(&prim.attribute(index_name.as_str()), ctx)? {
        let idx = int_array(&idx).ok_or_else(|| {
            ctx.malformed(format!("{index_name} is {}, expected int[]", type_of(&idx)))
        })?;
        if !idx.is_empty() {
            let n = values.len() / width;
            let mut flat = Vec::with_capacity(idx.len() * width);
            for (k, &i) in idx.iter().enumerate() {
                if i < 0 || i as usize >= n {
                    return Err(ctx.malformed(format!(
                        "{index_name}[{k}] = {i} is out of range for {n} values"
                    )));
                }
                let i = i as usize;
                flat.extend_from_slice(&values[i * width..(i + 1) * width]);
            }
            values = flat;
        }
    }
    Ok(Some(Primvar {
        interpolation,
        width,
        element_size,
        values,
    }))
}
