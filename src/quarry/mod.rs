//! The quarry (Dorsey et al. 1999, section 4.2): fresh, unweathered stone as solid
//! procedural textures that can be evaluated at any point, so that the slab voxels
//! and the renderer sample the same stone at any resolution.
//!
//! A [`Stone`] is built from a [`StoneSpec`] (a stone file, see
//! `fixtures/stones/` and `spec`) and a seed. [`Stone::sample`] returns, at a
//! point in meters of the stone's own frame, the phase found there (a grain type, a
//! vein, a bed) and with it:
//!
//! - the volume fractions of the stone's minerals in the solid (they sum to 1; the
//!   fraction of the bulk volume is `(1 - porosity) ×` that);
//! - porosity (volume fraction) and permeability (m²);
//! - dry bulk density `ρ = (1 - φ) Σ fᵢ ρᵢ`, kg/m³;
//! - the reduced scattering and absorption coefficients per linear RGB channel, per
//!   mm, as the fraction-weighted sums of the minerals' ([`optics`]), and the index
//!   of refraction;
//! - each mineral's constants ([`Mineral`]): density, solubility (the rate constant
//!   k of dC/dt = k(m - C), mol m⁻² s⁻¹), saturation level m (kg/m³ of water),
//!   diffusivity (m²/s) and optics.
//!
//! Sampling is pure and deterministic: the same spec and seed give the same
//! values at the same point, on any thread.

pub mod optics;
pub(crate) mod pattern;
pub mod slice;
pub(crate) mod spec;
mod spec_check;

pub use spec_check::SpecProblem;

pub use spec::{
    LimestoneSpec, MarbleSpec, MineralSpec, PatternSpec, PhaseSpec, SandstoneSpec, StoneSpec,
    PRESETS,
};

use glam::DVec3;

/// Most minerals a stone may list.
pub const MAX_MINERALS: usize = 16;

/// Errors of stone files.
#[derive(Debug, thiserror::Error)]
pub enum QuarryError {
    /// The file is not valid TOML or not a stone file (the message has the line).
    #[error("{source_name}: {message}")]
    Parse {
        source_name: String,
        message: String,
    },
    /// A value is out of range or inconsistent.
    #[error("{source_name}: {source}")]
    Invalid {
        source_name: String,
        #[source]
        source: SpecProblem,
    },
}

/// A mineral's constants (see [`MineralSpec`] for the units).
pub type Mineral = MineralSpec;

/// A phase with its derived, per-point properties.
#[derive(Clone, Debug)]
pub struct Phase {
    pub name: String,
    pub(crate) share: f64,
    pub(crate) porosity: f64,
    /// m².
    pub(crate) permeability: f64,
    /// Solid volume fractions, in the order of [`Stone::minerals`].
    pub(crate) fractions: Vec<f64>,
    /// Dry bulk density, kg/m³.
    pub(crate) density: f64,
    /// Reduced scattering, per mm, linear RGB.
    pub(crate) scattering: [f64; 3],
    /// Absorption, per mm, linear RGB.
    pub(crate) absorption: [f64; 3],
    /// Diffuse reflectance (linear RGB) of the phase's optics.
    pub(crate) color: [f64; 3],
}

/// A stone ready to sample.
#[derive(Clone, Debug)]
pub struct Stone {
    pub name: String,
    pub seed: u64,
    pub(crate) ior: f64,
    pub(crate) minerals: Vec<Mineral>,
    pub phases: Vec<Phase>,
    cumulative: Vec<f64>,
    pattern: pattern::Pattern,
}

/// What the quarry gives at a point.
#[derive(Clone, Copy, Debug)]
pub struct StoneSample<'a> {
    /// Index into [`Stone::phases`].
    pub phase: usize,
    /// Solid volume fractions, in the order of `minerals`; they sum to 1.
    pub fractions: &'a [f64],
    pub minerals: &'a [Mineral],
    pub porosity: f64,
    /// m².
    pub(crate) permeability: f64,
    /// Dry bulk density, kg/m³.
    pub density: f64,
    /// Reduced scattering coefficient σs', per mm, linear RGB.
    pub scattering: [f64; 3],
    /// Absorption coefficient σa, per mm, linear RGB.
    pub absorption: [f64; 3],
    pub ior: f64,
    /// Diffuse reflectance Rd, linear RGB (the color of the fresh stone).
    pub color: [f64; 3],
}

impl Stone {
    /// The stone's index of refraction relative to air.
    pub fn ior(&self) -> f64 {
        self.ior
    }

    /// Builds a stone from a checked spec (see [`StoneSpec::from_toml`]).
    pub fn new(spec: &StoneSpec, seed: u64) -> Stone {
        let phases = spec
            .phases
            .iter()
            .map(|p| {
                let fractions: Vec<f64> = spec
                    .minerals
                    .iter()
                    .map(|m| p.composition.get(&m.name).copied().unwrap_or(0.0))
                    .collect();
                let mix = |f: &dyn Fn(&Mineral) -> f64| -> f64 {
                    spec.minerals
                        .iter()
                        .zip(&fractions)
                        .map(|(m, x)| x * f(m))
                        .sum()
                };
                let scattering = [0, 1, 2].map(|c| mix(&|m| m.scattering[c]));
                let absorption = [0, 1, 2].map(|c| mix(&|m| m.absorption[c]));
                let color = [0, 1, 2]
                    .map(|c| optics::diffuse_reflectance(scattering[c], absorption[c], spec.ior));
                Phase {
                    name: p.name.clone(),
                    share: p.share,
                    porosity: p.porosity,
                    permeability: p.permeability,
                    density: (1.0 - p.porosity) * mix(&|m| m.density),
                    fractions,
                    scattering,
                    absorption,
                    color,
                }
            })
            .collect::<Vec<_>>();
        let mut acc = 0.0;
        let cumulative = phases
            .iter()
            .map(|p| {
                acc += p.share;
                acc
            })
            .collect();
        Stone {
            name: spec.name.clone(),
            seed,
            ior: spec.ior,
            minerals: spec.minerals.clone(),
            phases,
            cumulative,
            pattern: pattern::Pattern::new(&spec.pattern, seed),
        }
    }

    /// Index of a mineral by name.
    pub fn mineral(&self, name: &str) -> Option<usize> {
        self.minerals.iter().position(|m| m.name == name)
    }

    /// The phase at `p` (meters, stone frame).
    pub fn phase_at(&self, p: DVec3) -> usize {
        let u = self.pattern.u(p);
        self.cumulative
            .iter()
            .position(|&c| u < c)
            .unwrap_or(self.phases.len() - 1)
    }

    /// Everything the quarry knows about the stone at `p` (meters, stone frame).
    pub fn sample(&self, p: DVec3) -> StoneSample<'_> {
        let i = self.phase_at(p);
        let ph = &self.phases[i];
        StoneSample {
            phase: i,
            fractions: &ph.fractions,
            minerals: &self.minerals,
            porosity: ph.porosity,
            permeability: ph.permeability,
            density: ph.density,
            scattering: ph.scattering,
            absorption: ph.absorption,
            ior: self.ior,
            color: ph.color,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresh_marble_has_jensens_coefficients() {
        let stone = Stone::new(&StoneSpec::preset("marble").unwrap(), 1);
        let matrix = stone.phases.iter().find(|p| p.name == "matrix").unwrap();
        assert_eq!(matrix.scattering, [2.19, 2.62, 3.00]);
        assert_eq!(matrix.absorption, [0.0021, 0.0041, 0.0071]);
        assert_eq!(stone.ior, 1.5);
        // Most of the stone is matrix.
        let n = 4000;
        let in_matrix = (0..n)
            .filter(|&i| {
                let p = DVec3::new(i as f64 * 0.0123, (i % 17) as f64 * 0.07, 0.3);
                stone.phases[stone.sample(p).phase].name == "matrix"
            })
            .count();
        assert!(in_matrix > n * 8 / 10, "{in_matrix}");
    }

    #[test]
    fn density_follows_the_minerals_and_pores() {
        let stone = Stone::new(&StoneSpec::preset("granite").unwrap(), 1);
        let q = stone
            .phases
            .iter()
            .find(|p| p.name == "quartz_grains")
            .unwrap();
        assert!((q.density - 2650.0 * (1.0 - 0.008)).abs() < 1e-9);
    }
}
