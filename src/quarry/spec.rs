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
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Index of refraction of the stone, for the renderer (Jensen et al. 2001 use
    /// 1.5 for marble). Default 1.5.
    #[serde(default = "default_ior")]
    pub ior: f64,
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
    pub density: f64,
    /// Dissolution rate constant k of dC/dt = k(m - C) (Dorsey et al. 1999,
    /// section 4.3.3), mol m⁻² s⁻¹.
    pub solubility: f64,
    /// Saturation level m: equilibrium solubility in water, kg per m³ of water.
    pub saturation: f64,
    /// Diffusivity D of the dissolved mineral in water, m²/s.
    pub diffusivity: f64,
    /// Reduced scattering coefficient σs' per linear RGB channel, per mm.
    pub scattering: [f64; 3],
    /// Absorption coefficient σa per linear RGB channel, per mm.
    pub absorption: [f64; 3],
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
/// The equations are in [`crate::quarry::pattern`]; every length is in meters of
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

/// Marble veins (see [`crate::quarry::pattern`] for the equation).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MarbleSpec {
    /// Mean normal of the vein sheets (need not be unit length).
    pub normal: [f64; 3],
    /// m between the level sets that may carry a vein; many carry only a faint
    /// one, so the visible veins are farther apart and irregularly spaced.
    pub spacing: f64,
    /// Displacement of the vein sheets by turbulence, in spacings.
    pub turbulence: f64,
    /// Size of the largest turbulence octave, m.
    pub turbulence_scale: f64,
    /// Octaves of the turbulence sum (1 to 12, default 5).
    #[serde(default = "default_octaves")]
    pub octaves: u32,
    /// Domain warp, in turbulence scales (default 0.5).
    #[serde(default = "default_marble_warp")]
    pub warp: f64,
    /// Mean half-width of a vein, in spacings (default 0.08).
    #[serde(default = "default_vein_width")]
    pub vein_width: f64,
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

/// Sandstone beds (see [`crate::quarry::pattern`]).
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
    pub undulation: f64,
    /// Size of the largest undulation octave, m (default 0.8).
    #[serde(default = "default_undulation_scale")]
    pub undulation_scale: f64,
    /// Spacing of the laminae inside a bed, m (default 0.006).
    #[serde(default = "default_lamina")]
    pub lamina: f64,
    /// Share of the beds that are cross-bedded, 0 to 1 (default 0.5).
    #[serde(default = "default_cross_bedded")]
    pub cross_bedded: f64,
    /// Largest dip of the cross-bed foresets against the bedding, degrees
    /// (default 25).
    #[serde(default = "default_foreset_dip")]
    pub foreset_dip: f64,
    /// Sand grain size for the speckle, m (default 0.0005).
    #[serde(default = "default_sand_grain")]
    pub grain: f64,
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

/// Limestone seams and fossils (see [`crate::quarry::pattern`]).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LimestoneSpec {
    /// Mean normal of the seams (need not be unit length).
    pub normal: [f64; 3],
    /// Mean m between seams.
    pub spacing: f64,
    /// Coefficient of variation of the log-normal seam spacing (default 0.6).
    #[serde(default = "default_thickness_cv")]
    pub spacing_cv: f64,
    /// Tooth height of the seams, m.
    pub seam_amplitude: f64,
    /// Tooth width, m.
    pub seam_scale: f64,
    /// Mean outer radius of the fossil shells, m (default 0.008; 0 for none).
    #[serde(default = "default_fossil_size")]
    pub fossil_size: f64,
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

impl StoneSpec {
    /// Parses and checks a stone file. `source` names it in errors.
    pub fn from_toml(text: &str, source: &str) -> Result<Self, QuarryError> {
        let spec: StoneSpec = toml::from_str(text).map_err(|e| QuarryError::Parse {
            source_name: source.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        spec.check().map_err(|message| QuarryError::Invalid {
            source_name: source.to_string(),
            message,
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

    /// Checks every value; the message names the mineral, phase or field.
    fn check(&self) -> Result<(), String> {
        if !(self.ior.is_finite() && self.ior >= 1.0 && self.ior <= 4.0) {
            return Err(format!("ior is {}, expected 1 to 4", self.ior));
        }
        self.check_minerals()?;
        self.check_phases()?;
        self.check_pattern()
    }

    /// The minerals: named once each, positive density, finite non-negative
    /// rates and optics with some extinction.
    fn check_minerals(&self) -> Result<(), String> {
        if self.minerals.is_empty() {
            return Err("no [[minerals]]".into());
        }
        if self.minerals.len() > super::MAX_MINERALS {
            return Err(format!(
                "{} minerals, at most {} are supported",
                self.minerals.len(),
                super::MAX_MINERALS
            ));
        }
        for (i, m) in self.minerals.iter().enumerate() {
            if self.minerals[..i].iter().any(|o| o.name == m.name) {
                return Err(format!("mineral {:?} is listed twice", m.name));
            }
            let w = |f: &str| format!("mineral {:?}: {f}", m.name);
            if !(m.density.is_finite() && m.density > 0.0) {
                return Err(format!("{} is {}, expected > 0", w("density"), m.density));
            }
            finite_nonneg(w("solubility"), m.solubility)?;
            finite_nonneg(w("saturation"), m.saturation)?;
            finite_nonneg(w("diffusivity"), m.diffusivity)?;
            for c in 0..3 {
                finite_nonneg(w(&format!("scattering[{c}]")), m.scattering[c])?;
                finite_nonneg(w(&format!("absorption[{c}]")), m.absorption[c])?;
                if m.scattering[c] + m.absorption[c] <= 0.0 {
                    return Err(format!("{}: the medium has no extinction", w("optics")));
                }
            }
        }
        Ok(())
    }

    /// The phases: shares and fractions in [0, 1] summing to 1, porosity
    /// below 1, compositions of listed minerals.
    fn check_phases(&self) -> Result<(), String> {
        if self.phases.is_empty() {
            return Err("no [[phases]]".into());
        }
        if self.phases.len() > 64 {
            return Err(format!("{} phases, at most 64", self.phases.len()));
        }
        let mut total = 0.0;
        for p in &self.phases {
            let w = |f: &str| format!("phase {:?}: {f}", p.name);
            if !(p.share.is_finite() && (0.0..=1.0).contains(&p.share)) {
                return Err(format!("{} is {}, expected 0 to 1", w("share"), p.share));
            }
            total += p.share;
            if !(p.porosity.is_finite() && (0.0..1.0).contains(&p.porosity)) {
                return Err(format!(
                    "{} is {}, expected 0 to less than 1",
                    w("porosity"),
                    p.porosity
                ));
            }
            finite_nonneg(w("permeability"), p.permeability)?;
            let mut sum = 0.0;
            for (name, &f) in &p.composition {
                if !self.minerals.iter().any(|m| &m.name == name) {
                    return Err(format!(
                        "{}: {name:?} is not among the [[minerals]]",
                        w("composition")
                    ));
                }
                if !(f.is_finite() && (0.0..=1.0).contains(&f)) {
                    return Err(format!(
                        "{} is {f}, expected 0 to 1",
                        w(&format!("composition.{name}"))
                    ));
                }
                sum += f;
            }
            if (sum - 1.0).abs() > 1e-6 {
                return Err(format!(
                    "{}: the fractions sum to {sum}, expected 1",
                    w("composition")
                ));
            }
        }
        if (total - 1.0).abs() > 1e-6 {
            return Err(format!("the phase shares sum to {total}, expected 1"));
        }
        Ok(())
    }

    /// The pattern's parameters, each in its range.
    fn check_pattern(&self) -> Result<(), String> {
        let check_normal = |n: [f64; 3]| {
            let len = glam::DVec3::from(n).length();
            if len.is_finite() && len > 1e-12 {
                Ok(())
            } else {
                Err(format!("pattern.normal {n:?} has no direction"))
            }
        };
        let positive = |what: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("pattern.{what} is {v}, expected > 0"))
            }
        };
        let unit_interval = |what: &str, v: f64, hi: f64| {
            if v.is_finite() && (0.0..=hi).contains(&v) {
                Ok(())
            } else {
                Err(format!("pattern.{what} is {v}, expected 0 to {hi}"))
            }
        };
        match &self.pattern {
            PatternSpec::Granite {
                grain,
                warp,
                size_spread,
            } => {
                positive("grain", *grain)?;
                finite_nonneg("pattern.warp".into(), *warp)?;
                unit_interval("size_spread", *size_spread, 4.0)?;
            }
            PatternSpec::Marble(m) => {
                check_normal(m.normal)?;
                positive("spacing", m.spacing)?;
                positive("turbulence_scale", m.turbulence_scale)?;
                positive("vein_width", m.vein_width)?;
                finite_nonneg("pattern.turbulence".into(), m.turbulence)?;
                finite_nonneg("pattern.warp".into(), m.warp)?;
                unit_interval("veinlets", m.veinlets, 1.0)?;
                unit_interval("cloud", m.cloud, 1.0)?;
                if !(1..=12).contains(&m.octaves) {
                    return Err(format!(
                        "pattern.octaves is {}, expected 1 to 12",
                        m.octaves
                    ));
                }
            }
            PatternSpec::Sandstone(s) => {
                check_normal(s.normal)?;
                positive("spacing", s.spacing)?;
                positive("undulation_scale", s.undulation_scale)?;
                positive("lamina", s.lamina)?;
                positive("grain", s.grain)?;
                finite_nonneg("pattern.undulation".into(), s.undulation)?;
                unit_interval("thickness_cv", s.thickness_cv, 3.0)?;
                unit_interval("cross_bedded", s.cross_bedded, 1.0)?;
                unit_interval("foreset_dip", s.foreset_dip, 60.0)?;
                unit_interval("grading", s.grading, 1.0)?;
                unit_interval("speckle", s.speckle, 1.0)?;
            }
            PatternSpec::Limestone(l) => {
                check_normal(l.normal)?;
                positive("spacing", l.spacing)?;
                positive("seam_scale", l.seam_scale)?;
                finite_nonneg("pattern.seam_amplitude".into(), l.seam_amplitude)?;
                unit_interval("spacing_cv", l.spacing_cv, 3.0)?;
                finite_nonneg("pattern.fossil_size".into(), l.fossil_size)?;
                unit_interval("fossils", l.fossils, 1.0)?;
            }
        }
        Ok(())
    }
}

/// Ok where `v` is finite and at least 0; else a message naming `what`.
fn finite_nonneg(what: String, v: f64) -> Result<(), String> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(format!("{what} is {v}, expected a finite value >= 0"))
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
