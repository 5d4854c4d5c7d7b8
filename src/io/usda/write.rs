//! Serialises a [`Stage`] to .usda text, checking names, paths, types and
//! numbers on the way, so that a refused stage gives an error and never a
//! file Pixar's parser rejects.

use super::text::{
    asset, check_path, check_prim_name, check_property_name, f32_text, f64_text, is_identifier,
    is_namespaced_identifier, quote, tuple_f32,
};
use super::{Attribute, Prim, Property, Relationship, Specifier, Stage, UsdWriteError, Value};
use std::collections::BTreeSet;
use std::fmt::Write as _;

const INDENT: &str = "    ";

/// The whole layer: header, layer metadata, root prims.
pub fn stage(stage: &Stage) -> Result<String, UsdWriteError> {
    let mut out = String::from("#usda 1.0\n(\n");
    if let Some(doc) = &stage.doc {
        let _ = writeln!(out, "{INDENT}doc = {}", quote(doc));
    }
    if let Some(name) = &stage.default_prim {
        if !stage.root_prims.iter().any(|p| &p.name == name) {
            return Err(UsdWriteError::Invalid(format!(
                "defaultPrim {name:?} is not a root prim of the stage"
            )));
        }
        let _ = writeln!(out, "{INDENT}defaultPrim = {}", quote(name));
    }
    let number = |key: &str, v: f64, out: &mut String| -> Result<(), UsdWriteError> {
        let _ = writeln!(out, "{INDENT}{key} = {}", f64_text(v, key)?);
        Ok(())
    };
    if let Some(t) = stage.end_time_code {
        number("endTimeCode", t, &mut out)?;
    }
    if !(stage.meters_per_unit.is_finite() && stage.meters_per_unit > 0.0) {
        return Err(UsdWriteError::Invalid(format!(
            "metersPerUnit must be a positive number, not {}",
            crate::num::Num(stage.meters_per_unit)
        )));
    }
    number("metersPerUnit", stage.meters_per_unit, &mut out)?;
    if let Some(t) = stage.start_time_code {
        number("startTimeCode", t, &mut out)?;
    }
    if let Some(t) = stage.time_codes_per_second {
        number("timeCodesPerSecond", t, &mut out)?;
    }
    let _ = writeln!(out, "{INDENT}upAxis = {}", quote(stage.up_axis.as_str()));
    out.push_str(")\n");
    check_unique(
        stage.root_prims.iter().map(|p| p.name.as_str()),
        "the stage",
    )?;
    for p in &stage.root_prims {
        out.push('\n');
        prim(p, "", 0, &mut out)?;
    }
    Ok(out)
}

fn check_unique<'a>(names: impl Iterator<Item = &'a str>, what: &str) -> Result<(), UsdWriteError> {
    let mut seen = BTreeSet::new();
    for n in names {
        if !seen.insert(n) {
            return Err(UsdWriteError::Duplicate {
                what: what.to_string(),
                name: n.to_string(),
            });
        }
    }
    Ok(())
}

fn prim(p: &Prim, parent: &str, depth: usize, out: &mut String) -> Result<(), UsdWriteError> {
    check_prim_name(&p.name)?;
    let path = format!("{parent}/{}", p.name);
    let ind = INDENT.repeat(depth);
    let spec = match p.specifier {
        Specifier::Def => "def",
        Specifier::Over => "over",
        Specifier::Class => "class",
    };
    let _ = write!(out, "{ind}{spec} ");
    if let Some(t) = &p.type_name {
        if !is_identifier(t) {
            return Err(UsdWriteError::InvalidName {
                kind: "type",
                name: t.clone(),
            });
        }
        let _ = write!(out, "{t} ");
    }
    out.push_str(&quote(&p.name));
    if !p.api_schemas.is_empty() || p.kind.is_some() {
        out.push_str(" (\n");
        if !p.api_schemas.is_empty() {
            let mut list = Vec::with_capacity(p.api_schemas.len());
            for s in &p.api_schemas {
                if !is_namespaced_identifier(s) {
                    return Err(UsdWriteError::InvalidName {
                        kind: "API schema",
                        name: s.clone(),
                    });
                }
                list.push(quote(s));
            }
            let _ = writeln!(
                out,
                "{ind}{INDENT}prepend apiSchemas = [{}]",
                list.join(", ")
            );
        }
        if let Some(k) = &p.kind {
            let _ = writeln!(out, "{ind}{INDENT}kind = {}", quote(k));
        }
        let _ = write!(out, "{ind})");
    }
    let _ = writeln!(out, "\n{ind}{{");
    check_unique(p.properties.iter().map(|q| q.name()), &path)?;
    check_unique(p.children.iter().map(|c| c.name.as_str()), &path)?;
    for q in &p.properties {
        match q {
            Property::Attribute(a) => attribute(a, &path, depth + 1, out)?,
            Property::Relationship(r) => relationship(r, depth + 1, out)?,
        }
    }
    for (i, c) in p.children.iter().enumerate() {
        if i > 0 || !p.properties.is_empty() {
            out.push('\n');
        }
        prim(c, &path, depth + 1, out)?;
    }
    let _ = writeln!(out, "{ind}}}");
    Ok(())
}

fn attribute(
    a: &Attribute,
    prim: &str,
    depth: usize,
    out: &mut String,
) -> Result<(), UsdWriteError> {
    check_property_name(&a.name)?;
    let what = format!("{prim}.{}", a.name);
    let ind = INDENT.repeat(depth);
    let ty = a.value_type.as_str();
    let variability = if a.uniform { "uniform " } else { "" };
    let head = format!("{ind}{variability}{ty} {}", a.name);
    let declare = a.default.is_some()
        || !a.metadata.is_empty()
        || a.custom
        || (a.time_samples.is_empty() && a.connections.is_empty());
    if declare {
        let custom = if a.custom { "custom " } else { "" };
        let _ = write!(out, "{ind}{custom}{variability}{ty} {}", a.name);
        if let Some(v) = &a.default {
            let _ = write!(out, " = {}", value(v, a, &what)?);
        }
        if !a.metadata.is_empty() {
            out.push_str(" (\n");
            for (key, v) in &a.metadata {
                if !is_identifier(key) {
                    return Err(UsdWriteError::InvalidName {
                        kind: "metadata",
                        name: key.clone(),
                    });
                }
                let _ = writeln!(
                    out,
                    "{ind}{INDENT}{key} = {}",
                    value_text(v, &format!("{what} ({key})"))?
                );
            }
            let _ = write!(out, "{ind})");
        }
        out.push('\n');
    }
    if !a.time_samples.is_empty() {
        let _ = writeln!(out, "{head}.timeSamples = {{");
        for (t, v) in &a.time_samples {
            let at = format!("{what} at time {}", crate::num::Num(*t));
            let _ = writeln!(
                out,
                "{ind}{INDENT}{}: {},",
                f64_text(*t, &at)?,
                value(v, a, &at)?
            );
        }
        let _ = writeln!(out, "{ind}}}");
    }
    if !a.connections.is_empty() {
        let _ = writeln!(out, "{head}.connect = {}", targets(&a.connections)?);
    }
    Ok(())
}

fn relationship(r: &Relationship, depth: usize, out: &mut String) -> Result<(), UsdWriteError> {
    check_property_name(&r.name)?;
    let ind = INDENT.repeat(depth);
    let custom = if r.custom { "custom " } else { "" };
    if r.targets.is_empty() {
        let _ = writeln!(out, "{ind}{custom}rel {}", r.name);
    } else {
        let _ = writeln!(
            out,
            "{ind}{custom}rel {} = {}",
            r.name,
            targets(&r.targets)?
        );
    }
    Ok(())
}

/// `<path>` for one target, `[<a>, <b>]` for several.
fn targets(paths: &[String]) -> Result<String, UsdWriteError> {
    for p in paths {
        check_path(p, true)?;
    }
    Ok(match paths {
        [one] => format!("<{one}>"),
        _ => format!(
            "[{}]",
            paths
                .iter()
                .map(|p| format!("<{p}>"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })
}

/// A value of attribute `a`, refused when its type is not the attribute's.
fn value(v: &Value, a: &Attribute, what: &str) -> Result<String, UsdWriteError> {
    if v.value_type() != a.value_type {
        return Err(UsdWriteError::TypeMismatch {
            what: what.to_string(),
            expected: a.value_type.as_str(),
            found: v.value_type().as_str(),
        });
    }
    value_text(v, what)
}

/// The text of a value.
fn value_text(v: &Value, what: &str) -> Result<String, UsdWriteError> {
    fn list<T>(
        items: &[T],
        f: impl Fn(&T) -> Result<String, UsdWriteError>,
    ) -> Result<String, UsdWriteError> {
        let mut s = String::from("[");
        for (i, x) in items.iter().enumerate() {
            if i > 0 {
                s.push_str(", ");
            }
            s.push_str(&f(x)?);
        }
        s.push(']');
        Ok(s)
    }
    Ok(match v {
        Value::Bool(b) => if *b { "1" } else { "0" }.to_string(),
        Value::Int(i) => i.to_string(),
        Value::Float(x) => f32_text(*x, what)?,
        Value::Double(x) => f64_text(*x, what)?,
        Value::Token(s) | Value::String(s) => quote(s),
        Value::Asset(p) => asset(p, what)?,
        Value::Float2(t) => tuple_f32(t, what)?,
        Value::Float3(t)
        | Value::Color3f(t)
        | Value::Vector3f(t)
        | Value::Normal3f(t)
        | Value::Point3f(t) => tuple_f32(t, what)?,
        Value::IntArray(v) => list(v, |i| Ok(i.to_string()))?,
        Value::FloatArray(v) => list(v, |x| f32_text(*x, what))?,
        Value::TokenArray(v) => list(v, |s| Ok(quote(s)))?,
        Value::Float2Array(v) | Value::TexCoord2fArray(v) => list(v, |t| tuple_f32(t, what))?,
        Value::Float3Array(v)
        | Value::Point3fArray(v)
        | Value::Normal3fArray(v)
        | Value::Vector3fArray(v)
        | Value::Color3fArray(v) => list(v, |t| tuple_f32(t, what))?,
    })
}
