//! The PLY header: format line, elements and their properties.
//!
//! Follows Greg Turk's PLY specification ("The PLY Polygon File Format",
//! 1994) as extended by later writers: the sized type aliases `int8` ...
//! `float64` are accepted beside the original `char` ... `double`, `comment`
//! and `obj_info` lines are skipped, and both `\n` and `\r\n` line ends are
//! read.

use crate::io::{Location, ReadError};
use std::path::Path;

/// How the data after `end_header` is stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    /// Parses a type name, either the original (`uchar`) or the sized alias
    /// (`uint8`).
    pub fn from_name(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    /// Bytes per value in the binary encodings.
    pub fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    pub fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

/// One property of an element.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    Scalar(Scalar),
    /// A list: the type of its length, then the type of its items.
    List {
        count: Scalar,
        item: Scalar,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Property {
    pub(crate) name: String,
    pub(crate) kind: Kind,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    pub(crate) name: String,
    pub(crate) count: u64,
    pub(crate) properties: Vec<Property>,
    /// 1-based line of the `element` statement, for errors.
    pub(crate) line: usize,
}

impl Element {
    /// The fewest bytes one record of this element can take: every scalar,
    /// and every list holding no items. In ASCII each value takes at least one
    /// character and one separator (space or line end).
    pub fn min_record_bytes(&self, encoding: Encoding) -> u64 {
        match encoding {
            Encoding::Ascii => 2 * self.properties.len() as u64,
            _ => self
                .properties
                .iter()
                .map(|p| match p.kind {
                    Kind::Scalar(s) => s.size() as u64,
                    Kind::List { count, .. } => count.size() as u64,
                })
                .sum(),
        }
    }

    pub fn property(&self, name: &str) -> Option<usize> {
        self.properties.iter().position(|p| p.name == name)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Header {
    pub(crate) encoding: Encoding,
    pub(crate) elements: Vec<Element>,
    /// Byte offset of the first byte after the `end_header` line.
    pub(crate) data_start: usize,
    /// Number of lines the header takes, `end_header` included.
    pub(crate) lines: usize,
}

/// Parses the header at the start of `bytes`.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Header, ReadError> {
    let bad = |line: usize, msg: String| ReadError::malformed(path, Location::Line(line), msg);
    let mut pos = 0usize;
    let mut lineno = 0usize;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if pos >= bytes.len() {
            return Err(bad(
                lineno.max(1),
                "the header ends without an end_header line".into(),
            ));
        }
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| pos + i);
        let raw = &bytes[pos..end];
        pos = (end + 1).min(bytes.len());
        lineno += 1;
        let Ok(text) = std::str::from_utf8(raw) else {
            return Err(bad(lineno, "the header line is not text".into()));
        };
        let text = text.trim_end_matches('\r');
        if lineno == 1 {
            if text.trim_end() != "ply" {
                return Err(bad(
                    1,
                    "not a PLY file: the first line is not \"ply\"".into(),
                ));
            }
            continue;
        }
        let words: Vec<&str> = text.split_ascii_whitespace().collect();
        match words.first().copied() {
            None => {}
            Some("comment") | Some("obj_info") => {}
            Some("format") => {
                if encoding.is_some() {
                    return Err(bad(lineno, "a second format line".into()));
                }
                let enc = parse_format(&words, text, lineno, path)?;
                encoding = Some(enc);
            }
            Some("element") => {
                let (Some(name), Some(count), 3) = (words.get(1), words.get(2), words.len()) else {
                    return Err(bad(
                        lineno,
                        format!("bad element line {text:?}: expected \"element <name> <count>\""),
                    ));
                };
                let count: u64 = count.parse().map_err(|_| {
                    bad(lineno, format!("element {name} has a bad count {count:?}"))
                })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                    line: lineno,
                });
            }
            Some("property") => {
                let Some(element) = elements.last_mut() else {
                    return Err(bad(lineno, "a property before any element".into()));
                };
                let (kind, name) = parse_property(&words, text, lineno, path)?;
                if element.property(name).is_some() {
                    return Err(bad(
                        lineno,
                        format!("element {} has property {name} twice", element.name),
                    ));
                }
                element.properties.push(Property {
                    name: name.to_string(),
                    kind,
                });
            }
            Some("end_header") => break,
            Some(other) => {
                return Err(bad(lineno, format!("unknown header keyword {other:?}")));
            }
        }
    }
    let Some(encoding) = encoding else {
        return Err(bad(lineno, "the header has no format line".into()));
    };
    Ok(Header {
        encoding,
        elements,
        data_start: pos,
        lines: lineno,
    })
}

/// A `format` line's encoding (`words`, the line split; `text`, the line).
fn parse_format(
    words: &[&str],
    text: &str,
    lineno: usize,
    path: &Path,
) -> Result<Encoding, ReadError> {
    let bad = |line: usize, msg: String| ReadError::malformed(path, Location::Line(line), msg);
    let enc = match words.get(1).copied() {
        Some("ascii") => Encoding::Ascii,
        Some("binary_little_endian") => Encoding::BinaryLittleEndian,
        Some("binary_big_endian") => Encoding::BinaryBigEndian,
        other => {
            return Err(bad(
                lineno,
                format!(
                    "bad format {:?}: expected ascii, binary_little_endian or binary_big_endian",
                    other.unwrap_or("")
                ),
            ))
        }
    };
    if words.len() != 3 || words[2] != "1.0" {
        return Err(bad(
            lineno,
            format!("bad format line {text:?}: expected \"format <encoding> 1.0\""),
        ));
    }
    Ok(enc)
}

/// A `property` line's kind and name (`words`, the line split; `text`, the
/// line).
fn parse_property<'a>(
    words: &[&'a str],
    text: &str,
    lineno: usize,
    path: &Path,
) -> Result<(Kind, &'a str), ReadError> {
    let bad = |line: usize, msg: String| ReadError::malformed(path, Location::Line(line), msg);
    let ty = |name: &str| {
        Scalar::from_name(name)
            .ok_or_else(|| bad(lineno, format!("unknown property type {name:?}")))
    };
    let (kind, name) = match words {
        ["property", "list", count, item, name] => {
            let count = ty(count)?;
            if !count.is_integer() {
                return Err(bad(
                    lineno,
                    format!("list {name} has a non-integer count type"),
                ));
            }
            (
                Kind::List {
                    count,
                    item: ty(item)?,
                },
                *name,
            )
        }
        ["property", t, name] if *t != "list" => (Kind::Scalar(ty(t)?), *name),
        _ => {
            return Err(bad(
                lineno,
                format!(
                    "bad property line {text:?}: expected \"property <type> <name>\" or \"property list <count type> <item type> <name>\""
                ),
            ))
        }
    };
    Ok((kind, name))
}
