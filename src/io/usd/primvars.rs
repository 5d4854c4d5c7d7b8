//! Primvars mapped onto a mesh's points (UsdGeom primvar interpolation:
//! <https://openusd.org/release/api/class_usd_geom_primvar.html>).

use super::values::{self, Ctx, Interpolation, Primvar};
use crate::io::ReadError;
use std::collections::BTreeMap;

/// The face structure primvars are mapped over.
pub struct Topo<'a> {
    pub(crate) np: usize,
    pub(crate) faces: &'a [(usize, usize)],
    pub(crate) indices: &'a [i64],
}

/// Checks that a primvar has `width` floats per element, element size 1 and
/// as many elements as its interpolation needs.
pub fn check_primvar(
    pv: &Primvar,
    name: &str,
    width: usize,
    topo: &Topo,
    ctx: &Ctx,
) -> Result<(), ReadError> {
    if pv.width != width {
        return Err(ctx.malformed(format!(
            "{name} has {} components per value, expected {width}",
            pv.width
        )));
    }
    if pv.element_size != 1 {
        return Err(ctx.unsupported(format!(
            "{name} has elementSize {} (only 1 is read)",
            pv.element_size
        )));
    }
    let (need, what) = match pv.interpolation {
        Interpolation::Constant => (pv.len().max(1), "constant"),
        Interpolation::Uniform => (topo.faces.len(), "uniform (one per face)"),
        Interpolation::Vertex | Interpolation::Varying => (topo.np, "vertex (one per point)"),
        Interpolation::FaceVarying => (topo.indices.len(), "faceVarying (one per face corner)"),
    };
    if pv.len() != need {
        return Err(ctx.malformed(format!(
            "{name} has {} values; {what} interpolation needs {need}",
            pv.len()
        )));
    }
    Ok(())
}

/// Maps a checked primvar of up to 3 components onto the points: returns per
/// point `Some([sum0, sum1, sum2, weight])` (divide by the weight for the
/// mean) or `None` for a point no face or value reaches. `None` overall for a
/// constant primvar with no value.
pub fn to_vertices(pv: &Primvar, topo: &Topo) -> Option<Vec<Option<[f32; 4]>>> {
    let mut acc = vec![[0f32; 4]; topo.np];
    let mut add = |v: usize, e: &[f32]| {
        for (a, x) in acc[v].iter_mut().zip(e) {
            *a += x;
        }
        acc[v][3] += 1.0;
    };
    match pv.interpolation {
        Interpolation::Constant => {
            if pv.len() == 0 {
                return None;
            }
            for v in 0..topo.np {
                add(v, pv.element(0));
            }
        }
        Interpolation::Vertex | Interpolation::Varying => {
            for v in 0..topo.np {
                add(v, pv.element(v));
            }
        }
        Interpolation::Uniform => {
            for (f, &(start, count)) in topo.faces.iter().enumerate() {
                for &v in &topo.indices[start..start + count] {
                    add(v as usize, pv.element(f));
                }
            }
        }
        Interpolation::FaceVarying => {
            for (k, &v) in topo.indices.iter().enumerate() {
                add(v as usize, pv.element(k));
            }
        }
    }
    Some(acc.into_iter().map(|a| (a[3] > 0.0).then_some(a)).collect())
}

/// Float primvars of vertex/varying interpolation other than displayColor
/// and normals, as named per-point attributes.
pub fn other_primvars(
    prim: &openusd::usd::Prim,
    topo: &Topo,
    ctx: &Ctx,
) -> Result<BTreeMap<String, Vec<f32>>, ReadError> {
    let mut out = BTreeMap::new();
    let names = prim
        .property_names()
        .map_err(|e| ctx.malformed(format!("cannot list the properties: {e:#}")))?;
    for name in names {
        let name = name.as_str();
        let Some(short) = name.strip_prefix("primvars:") else {
            continue;
        };
        if name.ends_with(":indices") || short == "displayColor" || short == "normals" {
            continue;
        }
        let Some(pv) = values::primvar(prim, name, Interpolation::Constant, ctx)? else {
            continue;
        };
        if !matches!(
            pv.interpolation,
            Interpolation::Vertex | Interpolation::Varying
        ) {
            tracing::debug!(
                "{}: skipping {name}: {:?} interpolation",
                ctx.prim,
                pv.interpolation
            );
            continue;
        }
        if pv.element_size != 1 {
            tracing::warn!(
                "{}: skipping {name}: elementSize {} (only 1 is read)",
                ctx.prim,
                pv.element_size
            );
            continue;
        }
        check_primvar(&pv, name, pv.width, topo, ctx)?;
        if pv.width == 1 {
            out.insert(short.to_string(), pv.values);
        } else {
            for c in 0..pv.width.min(4) {
                let comp = ["x", "y", "z", "w"][c];
                let vals = (0..pv.len()).map(|i| pv.element(i)[c]).collect();
                out.insert(format!("{short}.{comp}"), vals);
            }
        }
    }
    Ok(out)
}
