//! `stoneweather quarry`: a slice of a stone's color through its unit cube, as PNG.

use crate::quarry::slice::{color_slice, Axis};
use crate::quarry::{QuarryError, Stone, StoneSpec, PRESETS};
use std::path::{Path, PathBuf};

/// The command's defaults, one definition for the CLI and the library.
pub mod defaults {
    pub const SLICE: &str = "z=0.5";
    pub const SEED: u64 = 1;
    /// Pixels along each side.
    pub const SIZE: u32 = 512;
}

#[derive(Clone, Debug)]
pub struct Job {
    /// A preset name (granite, marble, sandstone, limestone) or a stone file.
    pub stone: String,
    pub seed: u64,
    /// `AXIS=VALUE`, AXIS one of x, y, z and VALUE in [0, 1].
    pub slice: String,
    /// Pixels along each side.
    pub size: u32,
    pub output: PathBuf,
}

#[derive(Debug, thiserror::Error)]
pub enum QuarryJobError {
    #[error("{}: cannot read the stone file: {error} (presets: {})", path.display(), preset_names())]
    Read {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error(transparent)]
    Stone(#[from] QuarryError),
    #[error("--slice {given:?}: {message}")]
    Slice { given: String, message: String },
    #[error("--size {0}: expected 1 to 8192 pixels")]
    Size(u32),
    #[error("{}: the slice is written as PNG: expected a .png output", .0.display())]
    Extension(PathBuf),
    #[error("{}: cannot write: {error}", path.display())]
    Write {
        path: PathBuf,
        error: std::io::Error,
    },
}

fn preset_names() -> String {
    PRESETS.map(|(n, _)| n).join(", ")
}

/// Parses `x=0.5` style slices.
pub fn parse_slice(s: &str) -> Result<(Axis, f64), QuarryJobError> {
    let bad = |message: &str| QuarryJobError::Slice {
        given: s.to_string(),
        message: message.to_string(),
    };
    let (axis, value) = s
        .split_once('=')
        .ok_or_else(|| bad("expected AXIS=VALUE, for example z=0.5"))?;
    let axis = match axis.trim().to_ascii_lowercase().as_str() {
        "x" => Axis::X,
        "y" => Axis::Y,
        "z" => Axis::Z,
        _ => return Err(bad("AXIS must be x, y or z")),
    };
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|_| bad("VALUE is not a number"))?;
    if !(0.0..=1.0).contains(&value) {
        return Err(bad("VALUE must be in [0, 1]"));
    }
    Ok((axis, value))
}

/// The stone named by a preset or read from a file.
pub fn load_stone(name: &str) -> Result<StoneSpec, QuarryJobError> {
    if let Some(spec) = StoneSpec::preset(name) {
        return Ok(spec);
    }
    let path = Path::new(name);
    let text = std::fs::read_to_string(path).map_err(|error| QuarryJobError::Read {
        path: path.to_path_buf(),
        error,
    })?;
    Ok(StoneSpec::from_toml(&text, &path.display().to_string())?)
}

/// Renders and writes the slice; returns the stone's name.
pub fn run(job: &Job) -> Result<String, QuarryJobError> {
    let (axis, value) = parse_slice(&job.slice)?;
    if !(1..=8192).contains(&job.size) {
        return Err(QuarryJobError::Size(job.size));
    }
    let png = job
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !png {
        return Err(QuarryJobError::Extension(job.output.clone()));
    }
    let spec = load_stone(&job.stone)?;
    let stone = Stone::new(&spec, job.seed);
    let n = job.size as usize;
    let rgb = color_slice(&stone, axis, value, n);
    crate::io::png::write_rgb8(&job.output, &rgb, job.size, job.size).map_err(|error| {
        QuarryJobError::Write {
            path: job.output.clone(),
            error,
        }
    })?;
    Ok(spec.name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slices_parse() {
        assert_eq!(parse_slice("z=0.5").unwrap(), (Axis::Z, 0.5));
        assert_eq!(parse_slice(" X = 1 ").unwrap(), (Axis::X, 1.0));
        for bad in ["z", "w=0.5", "y=abc", "x=1.5", "x=-0.1", "x=NaN"] {
            assert!(parse_slice(bad).is_err(), "{bad}");
        }
    }
}
