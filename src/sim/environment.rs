//! Environments and the simulation's constants: what the paper leaves to the
//! user (Dorsey et al. 1999, section 4.3: seasons, rain, pollution) and the
//! calibration that makes a simulated year a year.
//!
//! # Calibration
//!
//! Meierding (1993), "Marble tombstone weathering and air pollution in North
//! America", Annals of the Association of American Geographers 83(4):568-588,
//! measured the recession of upright Vermont marble tombstones in 135
//! Pennsylvania cemeteries: about 0.4 mm per 100 years in rural areas and up
//! to 3.0 mm per 100 years in urban and industrial ones. The presets differ
//! only in their pollution:
//!
//! | preset | pollution | rain | source |
//! |---|---|---|---|
//! | `rural` | 0.1 | 1.0 | Meierding 1993, rural cemeteries |
//! | `urban` | 0.5 | 1.0 | between Meierding's rural and industrial sites |
//! | `industrial` | 1.0 | 1.0 | Meierding 1993, urban/industrial sites |
//!
//! Pollution raises the saturation level of the carbonates (acid
//! deposition, [`super::state::Medium::new`]), so the rain's film dissolves
//! more of a washed marble face ([`super::runoff`]) and the pores' water
//! loosens more grains ([`super::erosion`]); it also sets the carbon
//! deposited where the stone is sheltered ([`super::crust`]); rain scales
//! the surface pressure in wet seasons. No preset sets a recession rate:
//! the constants of the processes ([`super::runoff::RUNOFF`],
//! [`super::erosion::GRANULAR_RECESSION`]) are calibrated once, and the
//! recession of marble, granite or sandstone in each environment follows
//! from them (tests/weather.rs checks Meierding's range).
//!
//! # Time
//!
//! A year is `cycles_per_year` wet/dry cycles of `steps_per_cycle` steps;
//! a step is `dt = year / (cycles_per_year × steps_per_cycle)` seconds of
//! calendar time. Within a cycle the surface pressure follows a clipped sine,
//! `p_s = wetness × rain × max(0, sin 2π t/T)`: half the cycle wet, half dry
//! (the paper: "p on the surface could be a continuous function such as a sine
//! wave"). Water moves only while the stone is moist: the moisture, front and
//! transport equations run for `active_fraction × dt` seconds of each step
//! (rain and drying spells), in explicit sub-steps within their stability
//! bound ([`super::moisture`]); dissolution is integrated exactly over the
//! same time; decay, erosion and deposits run over the whole step.

use super::gains::{GainError, Gains};
use serde::Serialize;

/// Seconds in a (Julian) year.
pub const YEAR: f64 = 365.25 * 86400.0;

/// The environment presets (also the values of `--environment`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Environment {
    Rural,
    Urban,
    Industrial,
}

impl Environment {
    pub const ALL: [Environment; 3] = [
        Environment::Rural,
        Environment::Urban,
        Environment::Industrial,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Environment::Rural => "rural",
            Environment::Urban => "urban",
            Environment::Industrial => "industrial",
        }
    }

    pub fn parse(s: &str) -> Option<Environment> {
        Environment::ALL.into_iter().find(|e| e.name() == s)
    }

    /// The preset's climate (table above).
    pub fn climate(self) -> Climate {
        let pollution = match self {
            Environment::Rural => 0.1,
            Environment::Urban => 0.5,
            Environment::Industrial => 1.0,
        };
        Climate {
            pollution,
            rain: 1.0,
            cycles_per_year: 2,
        }
    }
}

/// What an environment sets.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Climate {
    /// Pollution level in [0, 1] (SO₂ and soot).
    pub(crate) pollution: f64,
    /// Rain amount: surface pressure at wetness 1 in a wet season, in units
    /// of the reference capillary pressure.
    pub(crate) rain: f64,
    /// Wet/dry cycles per year.
    pub(crate) cycles_per_year: u32,
}

/// How the sub-steps of moisture and transport are taken (also the values
/// of `weather --stepping`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Stepping {
    /// Forward Euler within the stability bound, κ and D capped to what
    /// at most `max_substeps` sub-steps resolve (`sim::moisture`). The
    /// caps scale with the voxel size squared, so results carried by the
    /// water (iron, crusts without SO₂) change with the resolution.
    Explicit,
    /// Backward Euler on κ and the film's D_i at their physical values,
    /// the load upwind and implicit (`sim::implicit`, `sim::film`), in
    /// exactly `max_substeps` sub-steps: the water-carried results held
    /// from resolution 16 to 32, at some twenty times the explicit
    /// simulation's time (`docs/benchmarks.md`).
    Implicit,
}

impl Stepping {
    /// The sub-steps a step takes by default: at most 4 explicit ones,
    /// exactly 2 implicit ones (backward Euler's error in time is then
    /// some 13 % of the gypsum crust over the converged value,
    /// `docs/benchmarks.md`).
    pub fn default_substeps(self) -> u32 {
        match self {
            Stepping::Explicit => 4,
            Stepping::Implicit => 2,
        }
    }

    /// The name `--stepping` takes.
    pub fn name(self) -> &'static str {
        match self {
            Stepping::Explicit => "explicit",
            Stepping::Implicit => "implicit",
        }
    }
}

/// Every constant of the simulation. [`Params::new`] gives the defaults.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Params {
    pub(crate) environment: Environment,
    pub(crate) climate: Climate,
    /// Scales the erosion, deposit and dissolution rates for art direction;
    /// 1 is the calibrated value.
    pub(crate) intensity: f64,
    /// Per-process gains on top of the intensity (default 1 each).
    pub(crate) gains: Gains,
    /// Steps per wet/dry cycle (default 8).
    pub(crate) steps_per_cycle: u32,
    /// Fraction of each step during which water moves (default 0.05).
    pub(crate) active_fraction: f64,
    /// Most explicit sub-steps per step (default 4); faster processes are
    /// capped at the rate these resolve (see [`super::moisture`]). The
    /// implicit stepping takes exactly this many.
    pub(crate) max_substeps: u32,
    /// Reference capillary pressure p_ref, Pa (default 1e4, about 1 m of
    /// water head): p = 1 is p_ref.
    pub(crate) reference_pressure: f64,
    /// Dynamic viscosity of water η, Pa s (1.0e-3 at 20 °C).
    pub(crate) viscosity: f64,
    /// Density of water ρ, kg/m³.
    pub(crate) water_density: f64,
    /// Gravity g, m/s².
    pub(crate) gravity: f64,
    /// Lumped conversion of the stone file's dissolution rate constant k
    /// (mol m⁻² s⁻¹) into the rate of dC/dt = k(m − C), 1/s per unit k:
    /// reactive surface per volume of pore water times molar mass over the
    /// saturation scale (default 1e4).
    pub(crate) rate_scale: f64,
    /// Erosion: density removed from the voxel of an event (default 0.5).
    pub(crate) event_core: f64,
    /// Erosion: density removed from each axis neighbour of an event, the
    /// zone of influence (default 0.05).
    pub(crate) event_halo: f64,
    /// Erosion on or off (off for the conservation checks).
    pub erosion: bool,
    /// Pressure below which moist voxels dry out in dry seasons (default 0.01).
    pub(crate) dry_threshold: f64,
    /// The sub-steps' scheme (default explicit).
    pub(crate) stepping: Stepping,
}

impl Params {
    pub fn new(environment: Environment) -> Params {
        Params {
            environment,
            climate: environment.climate(),
            intensity: 1.0,
            gains: Gains::default(),
            steps_per_cycle: 8,
            active_fraction: 0.05,
            max_substeps: 4,
            reference_pressure: 1e4,
            viscosity: 1.0e-3,
            water_density: 1000.0,
            gravity: 9.81,
            rate_scale: 1e4,
            event_core: 0.5,
            event_halo: 0.05,
            erosion: true,
            dry_threshold: 0.01,
            stepping: Stepping::Explicit,
        }
    }

    /// Steps per year.
    pub fn steps_per_year(&self) -> u32 {
        self.climate.cycles_per_year.max(1) * self.steps_per_cycle.max(1)
    }

    /// Calendar seconds per step.
    pub fn dt(&self) -> f64 {
        YEAR / self.steps_per_year() as f64
    }

    /// The season factor in [0, 1] at the middle of step `step`:
    /// max(0, sin 2π t/T).
    pub fn season(&self, step: u64) -> f64 {
        let n = self.steps_per_cycle.max(1) as u64;
        let phase = ((step % n) as f64 + 0.5) / n as f64;
        (2.0 * std::f64::consts::PI * phase).sin().max(0.0)
    }

    /// Mean of [`Params::season`] over a cycle.
    pub fn season_mean(&self) -> f64 {
        let n = self.steps_per_cycle.max(1) as u64;
        (0..n).map(|s| self.season(s)).sum::<f64>() / n as f64
    }

    /// Checks the values a user can set.
    pub fn check(&self) -> Result<(), ParamsError> {
        if !(self.intensity.is_finite() && self.intensity > 0.0 && self.intensity <= 1e6) {
            return Err(ParamsError::Intensity(self.intensity));
        }
        if !(1..=1000).contains(&self.steps_per_cycle) || !(1..=64).contains(&self.max_substeps) {
            return Err(ParamsError::Steps {
                steps_per_cycle: self.steps_per_cycle,
                max_substeps: self.max_substeps,
            });
        }
        if !(self.active_fraction > 0.0 && self.active_fraction <= 1.0) {
            return Err(ParamsError::ActiveFraction(self.active_fraction));
        }
        self.gains.check()?;
        Ok(())
    }
}

/// A [`Params`] value out of its range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParamsError {
    #[error("intensity {}: expected a number in (0, 1e6]", crate::num::Num(*.0))]
    Intensity(f64),
    #[error("steps per cycle must be 1 to 1000 and sub-steps 1 to 64 (got {steps_per_cycle} and {max_substeps})")]
    Steps {
        steps_per_cycle: u32,
        max_substeps: u32,
    },
    #[error("active fraction {}: expected a number in (0, 1]", crate::num::Num(*.0))]
    ActiveFraction(f64),
    #[error(transparent)]
    Gain(#[from] GainError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seasons_alternate_wet_and_dry() {
        let p = Params::new(Environment::Rural);
        let s: Vec<f64> = (0..8).map(|i| p.season(i)).collect();
        assert!(s[..4].iter().all(|&x| x > 0.3));
        assert!(s[4..].iter().all(|&x| x == 0.0));
        assert!(
            (p.season_mean() - 0.3266).abs() < 1e-3,
            "{}",
            p.season_mean()
        );
        assert_eq!(p.steps_per_year(), 16);
        assert!(
            Environment::Industrial.climate().pollution > Environment::Rural.climate().pollution
        );
        assert_eq!(Environment::parse("urban"), Some(Environment::Urban));
    }
}
