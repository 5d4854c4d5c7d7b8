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
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum PatternSpec {
    /// Cellular grains (Worley 1996): each grain is the Voronoi cell of a jittered
    /// feature point and takes one phase.
    Granite {
        /// Mean spacing of the grain centres, m.
        grain: f64,
        /// Distortion of the grain boundaries by Perlin noise, in grains (default 0.3).
        #[serde(default = "default_warp")]
        warp: f64,
    },
    /// Veins from Perlin turbulence: the phase follows the fractional part of
    /// `p·n / spacing + turbulence · T(p / turbulence_scale)`.
    Marble(LayeredSpec),
    /// Bedding planes: parallel planes distorted by turbulence, the same
    /// construction as marble with a smaller distortion.
    Sandstone(LayeredSpec),
    /// Bedding with toothed stylolite seams: the planes are displaced by ridged
    /// noise `Σ (1 - |N(2^o p / seam_scale)|)² / 2^o`.
    Limestone {
        normal: [f64; 3],
        /// m between seams.
        spacing: f64,
        /// Tooth height of the seams, in spacings.
        seam_amplitude: f64,
        /// Tooth width, m.
        seam_scale: f64,
    },
}

fn default_warp() -> f64 {
    0.3
}

/// Planes normal to `normal`, `spacing` apart, displaced by Perlin turbulence.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LayeredSpec {
    /// Normal of the veins or beds (need not be unit length).
    pub normal: [f64; 3],
    /// m between veins or beds.
    pub spacing: f64,
    /// Displacement amplitude, in spacings.
    pub turbulence: f64,
    /// Size of the largest turbulence octave, m.
    pub turbulence_scale: f64,
    /// Octaves of the turbulence sum (1 to 12, default 5).
    #[serde(default = "default_octaves")]
    pub octaves: u32,
}

fn default_octaves() -> u32 {
    5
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
        let finite_nonneg = |what: String, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!("{what} is {v}, expected a finite value >= 0"))
            }
        };
        if !(self.ior.is_finite() && self.ior >= 1.0 && self.ior <= 4.0) {
            return Err(format!("ior is {}, expected 1 to 4", self.ior));
        }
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
        match &self.pattern {
            PatternSpec::Granite { grain, warp } => {
                positive("grain", *grain)?;
                finite_nonneg("pattern.warp".into(), *warp)?;
            }
            PatternSpec::Marble(l) | PatternSpec::Sandstone(l) => {
                check_normal(l.normal)?;
                positive("spacing", l.spacing)?;
                positive("turbulence_scale", l.turbulence_scale)?;
                finite_nonneg("pattern.turbulence".into(), l.turbulence)?;
                if !(1..=12).contains(&l.octaves) {
                    return Err(format!(
                        "pattern.octaves is {}, expected 1 to 12",
                        l.octaves
                    ));
                }
            }
            PatternSpec::Limestone {
                normal,
                spacing,
                seam_amplitude,
                seam_scale,
            } => {
                check_normal(*normal)?;
                positive("spacing", *spacing)?;
                positive("seam_scale", *seam_scale)?;
                finite_nonneg("pattern.seam_amplitude".into(), *seam_amplitude)?;
            }
        }
        Ok(())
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
        let bad = marble.replace("share = 0.92", "share = 0.5");
        let e = StoneSpec::from_toml(&bad, "my.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("my.toml") && e.contains("shares sum to 0.58"),
            "{e}"
        );
        let bad = marble.replace("dolomite = 0.25", "basalt = 0.25");
        let e = StoneSpec::from_toml(&bad, "my.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("phase \"vein\"") && e.contains("basalt"), "{e}");
        let bad = marble.replace("spacing = 0.15", "spacing = -1.0");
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
