//! The ranges of the options that more than one subcommand takes, one
//! definition each: the command line refuses a value outside them as it
//! parses the arguments (the `parse_*` functions are its value parsers),
//! and the jobs' `run` check them again for library callers, with the same
//! message (`FLAG VALUE: expected ...`).

use crate::num::{Count, Num};
use crate::slab::cage::{Target, MAX_SLABS};
use std::ops::RangeInclusive;

/// Voxels per slab axis (`--resolution`, `--normal-resolution`) in every
/// subcommand: at least 2, so that each voxel has a neighbour inside its
/// slab along every axis; at most 256, one slab then holding 256³ = 16.7
/// million voxels, a third of what a weather run may simulate
/// ([`crate::pipeline::weather::MAX_VOXELS`]).
pub const RESOLUTIONS: RangeInclusive<u32> = 2..=256;

/// Slabs a cage may be asked for (`--slabs`, `--max-slabs`): 1 to the
/// most a cage may have.
pub const SLAB_COUNTS: RangeInclusive<u32> = 1..=MAX_SLABS;

/// Half-widths of a narrow band, voxels (`voxelize --half-width`): at
/// least 1 (a band thinner than a voxel leaves holes), at most 256. Each
/// triangle costs at least (2w + 1)³ distance evaluations, 1.35e8 at 256,
/// so that some 30 triangles already reach
/// [`crate::voxelize::MAX_WORK_VOXELS`]; beyond it no mesh voxelizes.
pub const HALF_WIDTHS: RangeInclusive<f64> = 1.0..=256.0;

/// An option given a value outside its range: `option` was given `value`
/// (as the message prints it), and `expected` says what it takes.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{option} {value}: expected {expected}")]
pub struct RangeError {
    pub option: &'static str,
    pub value: String,
    pub expected: String,
}

/// The voxels in a cage's slab grids, refused where a job may hold no more
/// than `max`: `SLABS at --resolution R: N voxels, more than MAX`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{slabs} at {}: {} voxels, more than {}", resolution_flags(*resolution), Count(*total), Count(*max))]
pub struct VoxelCount {
    /// The slabs counted, as the message names them: `--slabs N` asked
    /// for, or the slabs of the cage built.
    pub slabs: String,
    /// Voxels per slab along the surface and across it.
    pub resolution: [u32; 2],
    pub total: u64,
    pub max: u64,
}

impl VoxelCount {
    /// The voxels of `slabs` slabs at `resolution`.
    pub fn voxels(slabs: u64, resolution: [u32; 2]) -> u64 {
        let [t, n] = resolution.map(u64::from);
        slabs.saturating_mul(t * t * n)
    }

    /// The voxels of the `--slabs` asked for.
    pub fn asked(slabs: u32, resolution: [u32; 2], max: u64) -> VoxelCount {
        VoxelCount {
            slabs: format!("--slabs {slabs}"),
            resolution,
            total: VoxelCount::voxels(slabs.into(), resolution),
            max,
        }
    }

    /// The voxels of a cage built with `slabs` slabs, for `target` where
    /// the cage is the automatic one.
    pub fn built(
        slabs: usize,
        target: Option<Target>,
        resolution: [u32; 2],
        max: u64,
    ) -> VoxelCount {
        let asked = target.map(|t| format!(" ({t})")).unwrap_or_default();
        VoxelCount {
            slabs: format!("the cage's {} slabs{asked}", Count(slabs as u64)),
            resolution,
            total: VoxelCount::voxels(slabs as u64, resolution),
            max,
        }
    }
}

/// `--resolution R`, and `--normal-resolution N` where it differs.
fn resolution_flags([t, n]: [u32; 2]) -> String {
    if t == n {
        format!("--resolution {t}")
    } else {
        format!("--resolution {t} and --normal-resolution {n}")
    }
}

fn expected_resolution() -> String {
    format!(
        "{} to {} voxels per slab axis",
        RESOLUTIONS.start(),
        RESOLUTIONS.end()
    )
}

fn expected_slabs() -> String {
    format!("{} to {} slabs", SLAB_COUNTS.start(), SLAB_COUNTS.end())
}

fn expected_half_width() -> String {
    format!(
        "{} to {} voxels",
        Num(*HALF_WIDTHS.start()),
        Num(*HALF_WIDTHS.end())
    )
}

/// Checks a resolution given to `option` (`--resolution` or
/// `--normal-resolution`) against [`RESOLUTIONS`].
pub fn check_resolution(option: &'static str, value: u32) -> Result<(), RangeError> {
    if RESOLUTIONS.contains(&value) {
        return Ok(());
    }
    Err(RangeError {
        option,
        value: value.to_string(),
        expected: expected_resolution(),
    })
}

/// Checks both resolutions of a job, `[along the surface, across it]`.
pub fn check_resolutions(resolution: [u32; 2]) -> Result<(), RangeError> {
    check_resolution("--resolution", resolution[0])?;
    check_resolution("--normal-resolution", resolution[1])
}

/// Checks a slab count given to `option` (`--slabs`, `--max-slabs`)
/// against [`SLAB_COUNTS`].
pub fn check_slabs(option: &'static str, value: u32) -> Result<(), RangeError> {
    if SLAB_COUNTS.contains(&value) {
        return Ok(());
    }
    Err(RangeError {
        option,
        value: value.to_string(),
        expected: expected_slabs(),
    })
}

/// Checks `--half-width` against [`HALF_WIDTHS`] (NaN fails).
pub fn check_half_width(value: f64) -> Result<(), RangeError> {
    if HALF_WIDTHS.contains(&value) {
        return Ok(());
    }
    Err(RangeError {
        option: "--half-width",
        value: Num(value).to_string(),
        expected: expected_half_width(),
    })
}

/// The command line's parser of `--resolution` and `--normal-resolution`;
/// the error is what follows `FLAG VALUE: ` in the message.
pub fn parse_resolution(s: &str) -> Result<u32, String> {
    match s.trim().parse::<u32>() {
        Ok(v) if RESOLUTIONS.contains(&v) => Ok(v),
        _ => Err(format!("expected {}", expected_resolution())),
    }
}

/// The command line's parser of `--slabs` and `--max-slabs`.
pub fn parse_slabs(s: &str) -> Result<u32, String> {
    match s.trim().parse::<u32>() {
        Ok(v) if SLAB_COUNTS.contains(&v) => Ok(v),
        _ => Err(format!("expected {}", expected_slabs())),
    }
}

/// The command line's parser of `--half-width`.
pub fn parse_half_width(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if HALF_WIDTHS.contains(&v) => Ok(v),
        _ => Err(format!("expected {}", expected_half_width())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_parsers_and_the_checks_agree() {
        for s in ["0", "1", "2", "256", "257", "1024", "-3", "x", ""] {
            let parsed = parse_resolution(s);
            let checked = s
                .parse::<u32>()
                .map_err(|_| ())
                .and_then(|v| check_resolution("--resolution", v).map_err(|_| ()));
            assert_eq!(parsed.is_ok(), checked.is_ok(), "{s}");
        }
        assert_eq!(parse_resolution("16"), Ok(16));
        assert_eq!(parse_slabs("200000"), Ok(MAX_SLABS));
        assert!(parse_slabs("0").is_err() && parse_slabs("200001").is_err());
        assert_eq!(parse_half_width("3"), Ok(3.0));
        assert!(parse_half_width("0.5").is_err() && parse_half_width("NaN").is_err());
    }

    #[test]
    fn the_messages_name_the_option_and_the_range() {
        assert_eq!(
            check_resolution("--normal-resolution", 1024)
                .unwrap_err()
                .to_string(),
            "--normal-resolution 1024: expected 2 to 256 voxels per slab axis"
        );
        assert_eq!(
            check_slabs("--max-slabs", 0).unwrap_err().to_string(),
            "--max-slabs 0: expected 1 to 200000 slabs"
        );
        assert_eq!(
            check_half_width(1e9).unwrap_err().to_string(),
            "--half-width 1e9: expected 1 to 256 voxels"
        );
        assert_eq!(
            VoxelCount::asked(3000, [64, 64], 50_000_000).to_string(),
            "--slabs 3000 at --resolution 64: 786,432,000 voxels, more than 50,000,000"
        );
        assert_eq!(
            VoxelCount::built(15_234, Some(Target::Size(0.01)), [64, 32], 500_000_000).to_string(),
            "the cage's 15,234 slabs (--slab-size 0.01 m) at --resolution 64 and \
             --normal-resolution 32: 1,996,750,848 voxels, more than 500,000,000"
        );
        assert_eq!(
            parse_resolution("1024").unwrap_err(),
            "expected 2 to 256 voxels per slab axis"
        );
    }
}
