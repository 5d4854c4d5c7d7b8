//! The lexical pieces of .usda text: identifiers, prim and property paths,
//! quoted strings, asset paths and numbers. Each either writes text Pixar's
//! parser reads back as the same value, or refuses with a [`UsdWriteError`].

use super::UsdWriteError;
use std::fmt::Write as _;

/// Whether `s` is a USD identifier: an ASCII letter or `_`, then letters,
/// digits or `_`. (USD also accepts Unicode identifiers; we write only the
/// ASCII ones, which every USD release and every DCC reads.)
pub fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    match chars.next() {
        Some(c) if c.is_ascii_alphabetic() || c == '_' => {}
        _ => return false,
    }
    chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Whether `s` is a namespaced identifier such as `primvars:displayColor`:
/// one or more identifiers joined by `:`.
pub fn is_namespaced_identifier(s: &str) -> bool {
    s.split(':').all(is_identifier)
}

/// Refuses `name` unless it is a prim name (an identifier).
pub fn check_prim_name(name: &str) -> Result<(), UsdWriteError> {
    if is_identifier(name) {
        Ok(())
    } else {
        Err(UsdWriteError::InvalidName {
            kind: "prim",
            name: name.to_string(),
        })
    }
}

/// Refuses `name` unless it is a property name (a namespaced identifier).
pub fn check_property_name(name: &str) -> Result<(), UsdWriteError> {
    if is_namespaced_identifier(name) {
        Ok(())
    } else {
        Err(UsdWriteError::InvalidName {
            kind: "property",
            name: name.to_string(),
        })
    }
}

/// Refuses `path` unless it is an absolute prim path (`/A/B`) or, with
/// `property` allowed, a property path (`/A/B.outputs:surface`). These are
/// the paths relationship targets and connections hold.
pub fn check_path(path: &str, property: bool) -> Result<(), UsdWriteError> {
    let bad = || UsdWriteError::InvalidPath {
        path: path.to_string(),
    };
    let (prim, prop) = match path.split_once('.') {
        Some((a, b)) if property => (a, Some(b)),
        Some(_) => return Err(bad()),
        None => (path, None),
    };
    let rest = prim.strip_prefix('/').ok_or_else(bad)?;
    if !rest.split('/').all(is_identifier) {
        return Err(bad());
    }
    if let Some(p) = prop {
        if !is_namespaced_identifier(p) {
            return Err(bad());
        }
    }
    Ok(())
}

/// `s` as a double-quoted .usda string. Quotes and backslashes are escaped,
/// control characters become `\n`, `\t`, `\r` or `\xHH`, and other
/// characters, non-ASCII included, are written as UTF-8, which the format
/// allows and Pixar's parser keeps byte for byte.
pub fn quote(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if (c as u32) < 0x20 || c == '\u{7f}' => {
                let _ = write!(out, "\\x{:02x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// An asset path: `@path@`, or `@@@path@@@` when the path holds `@` (the
/// format's second delimiter). Refused when it holds `@@@` or a control
/// character, which neither form can carry.
pub fn asset(path: &str, what: &str) -> Result<String, UsdWriteError> {
    if path.contains("@@@") || path.chars().any(|c| c.is_control()) {
        return Err(UsdWriteError::InvalidAssetPath {
            what: what.to_string(),
            path: path.to_string(),
        });
    }
    Ok(if path.contains('@') {
        format!("@@@{path}@@@")
    } else {
        format!("@{path}@")
    })
}

/// An `f32` in the shortest decimal form that reads back as the same `f32`
/// (Rust's `{:?}`). Pixar's parser reads every number as a double and then
/// narrows it to `f32`; the text is checked against that double rounding,
/// and should it ever land on another `f32`, the exact value of the `f32`
/// as a double is written instead (no case is known: 300,000 random `f32`s
/// all read back). NaN and infinities are refused, naming `what`.
pub fn f32_text(x: f32, what: &str) -> Result<String, UsdWriteError> {
    if !x.is_finite() {
        return Err(non_finite(x as f64, what));
    }
    let s = format!("{x:?}");
    match s.parse::<f64>() {
        Ok(d) if d as f32 == x => Ok(s),
        _ => Ok(format!("{:?}", x as f64)),
    }
}

/// An `f64` in the shortest decimal form that reads back as the same value.
/// NaN and infinities are refused, naming `what`.
pub fn f64_text(x: f64, what: &str) -> Result<String, UsdWriteError> {
    if !x.is_finite() {
        return Err(non_finite(x, what));
    }
    Ok(format!("{x:?}"))
}

fn non_finite(value: f64, what: &str) -> UsdWriteError {
    UsdWriteError::NonFinite {
        what: what.to_string(),
        value: crate::num::Num(value).to_string(),
    }
}

/// `(a, b, c)` of `f32`s.
pub fn tuple_f32(v: &[f32], what: &str) -> Result<String, UsdWriteError> {
    let mut s = String::from("(");
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        s.push_str(&f32_text(*x, what)?);
    }
    s.push(')');
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identifiers() {
        for ok in ["a", "_x", "Mesh_0", "displayColor"] {
            assert!(is_identifier(ok), "{ok}");
        }
        for bad in ["", "0a", "a b", "a-b", "a:b", "é", "a.b", "a\"b"] {
            assert!(!is_identifier(bad), "{bad}");
        }
        assert!(is_namespaced_identifier("primvars:displayColor"));
        assert!(!is_namespaced_identifier("primvars:"));
        assert!(!is_namespaced_identifier(":a"));
        assert!(check_prim_name("a:b").is_err());
        assert!(check_property_name("field:density").is_ok());
    }

    #[test]
    fn paths() {
        assert!(check_path("/A/B", false).is_ok());
        assert!(check_path("/A/B.outputs:surface", true).is_ok());
        for bad in ["A/B", "/", "/A/", "/A//B", "/A/B.x", "/A/1B", "/A>B"] {
            assert!(check_path(bad, false).is_err(), "{bad}");
        }
        assert!(check_path("/A.b.c", true).is_err());
        assert!(check_path("/A.", true).is_err());
    }

    #[test]
    fn quoting() {
        assert_eq!(quote("plain"), "\"plain\"");
        assert_eq!(quote("a\"b\\c"), "\"a\\\"b\\\\c\"");
        assert_eq!(quote("l1\nl2\tx\r"), "\"l1\\nl2\\tx\\r\"");
        assert_eq!(quote("\u{1}\u{7f}"), "\"\\x01\\x7f\"");
        assert_eq!(quote("grès — 石"), "\"grès — 石\"");
    }

    #[test]
    fn assets() {
        assert_eq!(asset("./a.vdb", "x").unwrap(), "@./a.vdb@");
        assert_eq!(asset("a@b.vdb", "x").unwrap(), "@@@a@b.vdb@@@");
        assert!(asset("a@@@b", "x").is_err());
        assert!(asset("a\nb", "x").is_err());
    }

    #[test]
    fn numbers_round_trip_through_a_double() {
        for x in [
            0.0f32,
            -0.0,
            1.0,
            0.1,
            1.0 / 3.0,
            f32::MAX,
            f32::MIN_POSITIVE,
            1e-40,
            f32::from_bits(1),
            123456.79,
            -7.5e-12,
        ] {
            let s = f32_text(x, "t").unwrap();
            let back = s.parse::<f64>().unwrap() as f32;
            assert_eq!(back.to_bits(), x.to_bits(), "{x:?} -> {s}");
        }
        assert_eq!(f32_text(0.8, "t").unwrap(), "0.8");
        assert_eq!(f64_text(0.1, "t").unwrap(), "0.1");
        let e = f32_text(f32::NAN, "/M.points").unwrap_err().to_string();
        assert!(e.contains("/M.points") && e.contains("NaN"), "{e}");
        assert!(f64_text(f64::INFINITY, "metersPerUnit").is_err());
    }
}
