//! Reading element records after the PLY header, in any of the three
//! encodings, with every error naming the byte offset (binary) or the line
//! (ASCII) where it was found.
//!
//! ASCII records are one per line, values separated by white space, as the
//! PLY specification lays them out; blank lines are skipped. Binary records
//! are packed with no padding, in the byte order of the format line.

use super::header::{Element, Encoding, Kind, Scalar};
use crate::io::{Location, ReadError};
use std::path::Path;

/// A read position in the data section.
pub struct Cursor<'a> {
    bytes: &'a [u8],
    path: &'a Path,
    encoding: Encoding,
    /// Binary: offset of the next byte. ASCII: offset of the next line.
    pos: usize,
    /// ASCII: 1-based number of the line now being read.
    line: usize,
    /// ASCII: the values of the line now being read, and how many are used.
    tokens: Vec<&'a str>,
    used: usize,
    /// The element and record being read, for messages.
    element: String,
    record: u64,
}

impl<'a> Cursor<'a> {
    /// A cursor at `start`, which is on line `header_lines + 1`.
    pub fn new(
        bytes: &'a [u8],
        path: &'a Path,
        encoding: Encoding,
        start: usize,
        header_lines: usize,
    ) -> Self {
        Cursor {
            bytes,
            path,
            encoding,
            pos: start,
            line: header_lines,
            tokens: Vec::new(),
            used: 0,
            element: String::new(),
            record: 0,
        }
    }

    /// Where the cursor is: the line (ASCII) or byte offset (binary).
    pub fn location(&self) -> Location {
        match self.encoding {
            Encoding::Ascii => Location::Line(self.line),
            _ => Location::Byte(self.pos as u64),
        }
    }

    /// An error at the cursor, prefixed with the element and record.
    pub fn error(&self, message: impl std::fmt::Display) -> ReadError {
        ReadError::malformed(
            self.path,
            self.location(),
            format!("element {} {}: {message}", self.element, self.record),
        )
    }

    /// Bytes (binary) or characters (ASCII) not yet read.
    pub fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }

    /// Starts record `record` of `element`. In ASCII this moves to its line.
    pub fn begin(&mut self, element: &str, record: u64) -> Result<(), ReadError> {
        if self.element != element {
            self.element = element.to_string();
        }
        self.record = record;
        if self.encoding != Encoding::Ascii {
            return Ok(());
        }
        loop {
            if self.pos >= self.bytes.len() {
                return Err(self.error("the file ends before this record"));
            }
            let rest = &self.bytes[self.pos..];
            let len = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
            let raw = &rest[..len];
            self.pos += (len + 1).min(rest.len());
            self.line += 1;
            let text = std::str::from_utf8(raw).map_err(|_| self.error("the line is not text"))?;
            self.tokens.clear();
            self.tokens.extend(text.split_ascii_whitespace());
            self.used = 0;
            if !self.tokens.is_empty() {
                return Ok(());
            }
        }
    }

    /// Ends a record; in ASCII the line must hold no more values.
    pub fn end(&mut self) -> Result<(), ReadError> {
        if self.encoding == Encoding::Ascii && self.used < self.tokens.len() {
            return Err(self.error(format!(
                "the line has {} values but the header describes {}",
                self.tokens.len(),
                self.used
            )));
        }
        Ok(())
    }

    /// Reads one value of type `ty`, widened to `f64` (exact for every PLY
    /// type).
    pub fn scalar(&mut self, ty: Scalar) -> Result<f64, ReadError> {
        if self.encoding == Encoding::Ascii {
            let Some(word) = self.tokens.get(self.used).copied() else {
                return Err(self.error(format!(
                    "the line has {} values but the header describes more",
                    self.tokens.len()
                )));
            };
            self.used += 1;
            let value = if ty.is_integer() {
                word.parse::<i64>().ok().map(|v| v as f64)
            } else {
                word.parse::<f64>().ok()
            };
            return value
                .ok_or_else(|| self.error(format!("{word:?} is not a value of type {ty:?}")));
        }
        let size = ty.size();
        let Some(b) = self.bytes.get(self.pos..self.pos + size) else {
            return Err(self.error(format!(
                "the file is truncated: {size} bytes needed, {} left",
                self.remaining()
            )));
        };
        self.pos += size;
        let le = self.encoding == Encoding::BinaryLittleEndian;
        macro_rules! num {
            ($t:ty, $n:literal) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(b);
                (if le {
                    <$t>::from_le_bytes(a)
                } else {
                    <$t>::from_be_bytes(a)
                }) as f64
            }};
        }
        Ok(match ty {
            Scalar::I8 => num!(i8, 1),
            Scalar::U8 => num!(u8, 1),
            Scalar::I16 => num!(i16, 2),
            Scalar::U16 => num!(u16, 2),
            Scalar::I32 => num!(i32, 4),
            Scalar::U32 => num!(u32, 4),
            Scalar::F32 => num!(f32, 4),
            Scalar::F64 => num!(f64, 8),
        })
    }

    /// Reads the length of a list and checks that the file can hold that
    /// many items (binary) before any is read.
    fn list_len(&mut self, count: Scalar, item: Scalar, name: &str) -> Result<usize, ReadError> {
        let at = self.location();
        let n = self.scalar(count)?;
        let fail = |msg: String| {
            ReadError::malformed(
                self.path,
                at.clone(),
                format!("element {} {}: {msg}", self.element, self.record),
            )
        };
        if n < 0.0 {
            return Err(fail(format!("list {name} has a negative length {n}")));
        }
        let n = n as usize;
        if self.encoding != Encoding::Ascii && n.saturating_mul(item.size()) > self.remaining() {
            return Err(fail(format!(
                "list {name} claims {n} items but only {} bytes are left",
                self.remaining()
            )));
        }
        Ok(n)
    }

    /// Reads every record of `element`. For each record, `on_record` gets the
    /// value of every scalar property (by property index; lists give their
    /// length), the items of the list property `wanted` if any, and the
    /// location where the record starts.
    pub fn read_element(
        &mut self,
        element: &Element,
        wanted: Option<usize>,
        mut on_record: impl FnMut(&[f64], &[f64], &Location) -> Result<(), ReadError>,
    ) -> Result<(), ReadError> {
        if element.properties.is_empty() {
            // Records without properties take no bytes (binary) and carry no
            // data; they are skipped without counting through them.
            return Ok(());
        }
        let mut values = vec![0.0; element.properties.len()];
        let mut items = Vec::new();
        for record in 0..element.count {
            self.begin(&element.name, record)?;
            let start = match self.encoding {
                Encoding::Ascii => Location::Line(self.line),
                _ => Location::Byte(self.pos as u64),
            };
            items.clear();
            for (i, p) in element.properties.iter().enumerate() {
                match p.kind {
                    Kind::Scalar(ty) => values[i] = self.scalar(ty)?,
                    Kind::List { count, item } => {
                        let n = self.list_len(count, item, &p.name)?;
                        values[i] = n as f64;
                        for _ in 0..n {
                            let v = self.scalar(item)?;
                            if wanted == Some(i) {
                                items.push(v);
                            }
                        }
                    }
                }
            }
            self.end()?;
            on_record(&values, &items, &start)?;
        }
        Ok(())
    }
}
