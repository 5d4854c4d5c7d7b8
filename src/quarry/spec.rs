//! Stone files: the serde form of a stone (TOML), its checks, and the presets
//! embedded from `fixtures/stones/`.
//!
//! A stone file names its minerals with their physical constants, the phases it is
//! made of (grains, veins, beds, seams: each a share of the volume with a mineral
//! composition, a porosity and a permeability) and the procedural pattern that
//! decides which phase is found at a point. Units and the sources of the presets'
//! numbers are in `fixtures/stones/minerals.md`.

use super::QuarryError;
use serde::Deserialize;
use std::collections::BTreeMap;

/// The presets, by name, as TOML text.
pub const PRESETS: [(&str, &str); 4] = [
    (
        "granite",
        include_str!("../../fixtures/stones/granite.toml"),
    ),
    ("marble", include_str!("../../fixtures/stones/marble.toml")),
    (
        "sandstone",
        include_str!("../../fixtures/stones/sandstone.toml"),
    ),
    (
        "limestone",
        include_str!("../../fixtures/stones/limestone.toml"),
    ),
];

/// A stone as its file states it.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StoneSpec {
    pub(crate) name: String,
    #[serde(default)]
    pub(crate) description: String,
    /// Index of refraction of the stone, for the renderer (Jensen et al. 2001 use
    /// 1.5 for marble). Default 1.5.
    #[serde(default = "default_ior")]
    pub(crate) ior: f64,
    pub pattern: PatternSpec,
    pub minerals: Vec<MineralSpec>,
    pub phases: Vec<PhaseSpec>,
}

fn default_ior() -> f64 {
    1.5
}

/// One mineral and its constants.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MineralSpec {
    pub name: String,
    /// Grain density, kg/m³.
    pub(crate) density: f64,
    /// Dissolution rate constant k of dC/dt = k(m - C) (Dorsey et al. 1999,
    /// section 4.3.3), mol m⁻² s⁻¹.
    pub(crate) solubility: f64,
    /// Saturation level m: equilibrium solubility in water, kg per m³ of water.
    pub(crate) saturation: f64,
    /// Diffusivity D of the dissolved mineral in water, m²/s.
    pub(crate) diffusivity: f64,
    /// Reduced scattering coefficient σs' per linear RGB channel, per mm.
    pub(crate) scattering: [f64; 3],
    /// Absorption coefficient σa per linear RGB channel, per mm.
    pub(crate) absorption: [f64; 3],
}

/// A phase: a kind of region of the stone (a grain type, the vein, a bed).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    pub name: String,
    /// Share of the stone's volume in this phase, in [0, 1]; the shares sum to 1.
    pub share: f64,
    /// Pore volume fraction, in [0, 1).
    pub porosity: f64,
    /// Intrinsic permeability K of Darcy's law (section 4.3.2), m².
    pub permeability: f64,
    /// Volume fractions of the solid by mineral name; they sum to 1.
    pub composition: BTreeMap<String, f64>,
}

/// The procedural pattern, one per kind of stone (Dorsey et al. 1999, section 4.2).
/// The equations are in `crate::quarry::pattern`; every length is in meters of
/// the stone's frame.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum PatternSpec {
    /// Cellular grains (Worley 1996): each grain is the cell of a jittered feature
    /// point in a power (Laguerre) diagram, so grains come in several sizes, and
    /// takes one phase.
    Granite {
        /// Mean spacing of the grain centres, m.
        grain: f64,
        /// Distortion of the grain boundaries by Perlin noise, in grains (default 0.3).
        #[serde(default = "default_warp")]
        warp: f64,
        /// Spread of the grain sizes, 0 to 4 (default 0): the power weight of a
        /// feature point is `size_spread · r⁴` grains² with r uniform in [0, 1), so
        /// a few points grow large grains; 0 gives a Voronoi diagram of nearly
        /// equal grains.
        #[serde(default)]
        size_spread: f64,
    },
    /// Veins as level sets of a domain-warped turbulence, each with its own
    /// strength, width and fading, plus a network of thin veinlets and a grey
    /// clouding of the matrix.
    Marble(MarbleSpec),
    /// Beds of log-normal thickness, gently undulating, each with its own
    /// composition, planar or cross lamination and grain speckle.
    Sandstone(SandstoneSpec),
    /// Micrite with irregularly spaced, toothed stylolite seams and shell fossils.
    Limestone(LimestoneSpec),
}

fn default_warp() -> f64 {
    0.3
}

/// Marble veins (see `crate::quarry::pattern` for the equation).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MarbleSpec {
    /// Mean normal of the vein sheets (need not be unit length).
    pub normal: [f64; 3],
    /// m between the level sets that may carry a vein; many carry only a faint
    /// one, so the visible veins are farther apart and irregularly spaced.
    pub(crate) spacing: f64,
    /// Displacement of the vein sheets by turbulence, in spacings.
    pub turbulence: f64,
    /// Size of the largest turbulence octave, m.
    pub(crate) turbulence_scale: f64,
    /// Octaves of the turbulence sum (1 to 12, default 5).
    #[serde(default = "default_octaves")]
    pub(crate) octaves: u32,
    /// Domain warp, in turbulence scales (default 0.5).
    #[serde(default = "default_marble_warp")]
    pub warp: f64,
    /// Mean half-width of a vein, in spacings (default 0.08).
    #[serde(default = "default_vein_width")]
    pub(crate) vein_width: f64,
    /// Strength of the thin secondary veinlets, 0 to 1 (default 0.6).
    #[serde(default = "default_veinlets")]
    pub veinlets: f64,
    /// Strength of the grey clouding of the matrix, 0 to 1 (default 0.3).
    #[serde(default = "default_cloud")]
    pub cloud: f64,
}

fn default_octaves() -> u32 {
    5
}
fn default_marble_warp() -> f64 {
    0.5
}
fn default_vein_width() -> f64 {
    0.08
}
fn default_veinlets() -> f64 {
    0.6
}
fn default_cloud() -> f64 {
    0.3
}

/// Sandstone beds (see `crate::quarry::pattern`).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SandstoneSpec {
    /// Mean normal of the bedding planes (need not be unit length).
    pub normal: [f64; 3],
    /// Mean bed thickness, m.
    pub spacing: f64,
    /// Coefficient of variation of the log-normal bed thickness (default 0.6).
    #[serde(default = "default_thickness_cv")]
    pub thickness_cv: f64,
    /// Amplitude of the undulation of the bedding planes, m (default 0.01).
    #[serde(default = "default_undulation")]
    pub(crate) undulation: f64,
    /// Size of the largest undulation octave, m (default 0.8).
    #[serde(default = "default_undulation_scale")]
    pub(crate) undulation_scale: f64,
    /// Spacing of the laminae inside a bed, m (default 0.006).
    #[serde(default = "default_lamina")]
    pub lamina: f64,
    /// Share of the beds that are cross-bedded, 0 to 1 (default 0.5).
    #[serde(default = "default_cross_bedded")]
    pub cross_bedded: f64,
    /// Largest dip of the cross-bed foresets against the bedding, degrees
    /// (default 25).
    #[serde(default = "default_foreset_dip")]
    pub(crate) foreset_dip: f64,
    /// Sand grain size for the speckle, m (default 0.0005).
    #[serde(default = "default_sand_grain")]
    pub(crate) grain: f64,
    /// Largest change of the bed value from the base to the top of a bed (graded
    /// bedding, fining or coarsening up), 0 to 1 (default 0.1).
    #[serde(default = "default_grading")]
    pub grading: f64,
    /// Amplitude of the grain speckle, in bed values, 0 to 1 (default 0.06): a
    /// grain whose bed value lies this close to a phase boundary may take the
    /// next phase.
    #[serde(default = "default_speckle")]
    pub speckle: f64,
}

fn default_grading() -> f64 {
    0.1
}
fn default_speckle() -> f64 {
    0.06
}

fn default_thickness_cv() -> f64 {
    0.6
}
fn default_undulation() -> f64 {
    0.01
}
fn default_undulation_scale() -> f64 {
    0.8
}
fn default_lamina() -> f64 {
    0.006
}
fn default_cross_bedded() -> f64 {
    0.5
}
fn default_foreset_dip() -> f64 {
    25.0
}
fn default_sand_grain() -> f64 {
    0.0005
}

/// Limestone seams and fossils (see `crate::quarry::pattern`).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LimestoneSpec {
    /// Mean normal of the seams (need not be unit length).
    pub normal: [f64; 3],
    /// Mean m between seams.
    pub(crate) spacing: f64,
    /// Coefficient of variation of the log-normal seam spacing (default 0.6).
    #[serde(default = "default_thickness_cv")]
    pub(crate) spacing_cv: f64,
    /// Tooth height of the seams, m.
    pub(crate) seam_amplitude: f64,
    /// Tooth width, m.
    pub(crate) seam_scale: f64,
    /// Mean outer radius of the fossil shells, m (default 0.008; 0 for none).
    #[serde(default = "default_fossil_size")]
    pub(crate) fossil_size: f64,
    /// Share of the fossil cells that hold a shell, 0 to 1 (default 0.3).
    #[serde(default = "default_fossils")]
    pub fossils: f64,
}

fn default_fossil_size() -> f64 {
    0.008
}
fn default_fossils() -> f64 {
    0.3
}

/// A TOML error as one line, place first: `line L, column C: problem`
/// (the parser's own message quotes the line under it).
fn one_line(e: &toml::de::Error, text: &str) -> String {
    let problem = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) => {
            let before = &text.as_bytes()[..span.start.min(text.len())];
            let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
            let column = before.iter().rev().take_while(|&&b| b != b'\n').count() + 1;
            format!("line {line}, column {column}: {problem}")
        }
        None => problem,
    }
}

impl StoneSpec {
    /// Parses and checks a stone file. `source` names it in errors.
    pub fn from_toml(text: &str, source: &str) -> Result<Self, QuarryError> {
        let spec: StoneSpec = toml::from_str(text).map_err(|e| QuarryError::Parse {
            source_name: source.to_string(),
            message: one_line(&e, text),
        })?;
        spec.check().map_err(|problem| QuarryError::Invalid {
            source_name: source.to_string(),
            source: problem,
        })?;
        Ok(spec)
    }

    /// One of the presets: granite, marble, sandstone or limestone.
    pub fn preset(name: &str) -> Option<Self> {
        let (_, text) = PRESETS.iter().find(|(n, _)| *n == name)?;
        // The presets are tested to parse.
        StoneSpec::from_toml(text, name).ok()
    }

    /// The mean volume fraction of each mineral (in the order of `minerals`) the
    /// file asks for: Σ over phases of share × composition.
    pub fn mean_fractions(&self) -> Vec<f64> {
        self.minerals
            .iter()
            .map(|m| {
                self.phases
                    .iter()
                    .map(|p| p.share * p.composition.get(&m.name).copied().unwrap_or(0.0))
                    .sum()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_parse_and_ask_for_what_their_phases_say() {
        for (name, _) in PRESETS {
            let s = StoneSpec::preset(name).unwrap_or_else(|| panic!("{name} parses"));
            assert_eq!(s.name, name);
            let total: f64 = s.mean_fractions().iter().sum();
            assert!((total - 1.0).abs() < 1e-9, "{name}: {total}");
        }
    }

    #[test]
    fn bad_files_name_the_problem() {
        let (_, marble) = PRESETS[1];
        let bad = marble.replace("share = 0.86", "share = 0.5");
        let e = StoneSpec::from_toml(&bad, "my.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("my.toml") && e.contains("shares sum to 0.64"),
            "{e}"
        );
        let bad = marble.replace("dolomite = 0.25", "basalt = 0.25");
        let e = StoneSpec::from_toml(&bad, "my.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("phase \"vein\"") && e.contains("basalt"), "{e}");
        let bad = marble.replace("spacing = 0.09", "spacing = -1.0");
        let e = StoneSpec::from_toml(&bad, "my.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("pattern.spacing"), "{e}");
        let bad = marble.replace("kind = \"marble\"", "kind = \"basalt\"");
        let e = StoneSpec::from_toml(&bad, "my.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("my.toml") && e.contains("line"), "{e}");
        let bad = marble.replace("density = 2710.0", "density = nan");
        let e = StoneSpec::from_toml(&bad, "my.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("mineral \"calcite\": density"), "{e}");
    }
}
