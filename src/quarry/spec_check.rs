//! The checks a stone file passes before a stone is made from it: every
//! number in its range, the minerals named once, the phases' shares and
//! compositions summing to 1.

use super::spec::{PatternSpec, StoneSpec};

/// What is wrong with a stone file, the first problem found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpecProblem {
    /// A value out of its range. `field` names it as the file does
    /// (`ior`, `mineral "calcite": density`, `pattern.grain`).
    #[error("{field} is {value}, expected {expected}")]
    Range {
        field: String,
        value: f64,
        expected: String,
    },
    /// A section the file must have (`[[minerals]]`, `[[phases]]`).
    #[error("no [[{0}]]")]
    Missing(&'static str),
    /// More minerals or phases than a stone may hold.
    #[error("{count} {what}, at most {max}")]
    TooMany {
        what: &'static str,
        count: usize,
        max: usize,
    },
    #[error("mineral {0:?} is listed twice")]
    Duplicate(String),
    /// A mineral whose optics neither scatter nor absorb in some channel.
    #[error("mineral {0:?}: optics: the medium has no extinction")]
    NoExtinction(String),
    /// A phase's composition names a mineral the file does not list.
    #[error("phase {phase:?}: composition: {mineral:?} is not among the [[minerals]]")]
    UnknownMineral { phase: String, mineral: String },
    /// Fractions that should sum to 1 (`what` names them).
    #[error("{what} sum to {sum}, expected 1")]
    Sum { what: String, sum: f64 },
    /// A pattern's normal of zero or non-finite length.
    #[error("pattern.normal {0:?} has no direction")]
    NoDirection([f64; 3]),
}

impl StoneSpec {
    /// Checks every value; the problem names the mineral, phase or field.
    pub(super) fn check(&self) -> Result<(), SpecProblem> {
        in_range("ior", self.ior, 1.0, 4.0)?;
        self.check_minerals()?;
        self.check_phases()?;
        self.check_pattern()
    }

    /// The minerals: named once each, positive density, finite non-negative
    /// rates and optics with some extinction.
    fn check_minerals(&self) -> Result<(), SpecProblem> {
        if self.minerals.is_empty() {
            return Err(SpecProblem::Missing("minerals"));
        }
        if self.minerals.len() > super::MAX_MINERALS {
            return Err(SpecProblem::TooMany {
                what: "minerals",
                count: self.minerals.len(),
                max: super::MAX_MINERALS,
            });
        }
        for (i, m) in self.minerals.iter().enumerate() {
            if self.minerals[..i].iter().any(|o| o.name == m.name) {
                return Err(SpecProblem::Duplicate(m.name.clone()));
            }
            let w = |f: &str| format!("mineral {:?}: {f}", m.name);
            positive(w("density"), m.density)?;
            finite_nonneg(w("solubility"), m.solubility)?;
            finite_nonneg(w("saturation"), m.saturation)?;
            finite_nonneg(w("diffusivity"), m.diffusivity)?;
            for c in 0..3 {
                finite_nonneg(w(&format!("scattering[{c}]")), m.scattering[c])?;
                finite_nonneg(w(&format!("absorption[{c}]")), m.absorption[c])?;
                if m.scattering[c] + m.absorption[c] <= 0.0 {
                    return Err(SpecProblem::NoExtinction(m.name.clone()));
                }
            }
        }
        Ok(())
    }

    /// The phases: shares and fractions in [0, 1] summing to 1, porosity
    /// below 1, compositions of listed minerals.
    fn check_phases(&self) -> Result<(), SpecProblem> {
        if self.phases.is_empty() {
            return Err(SpecProblem::Missing("phases"));
        }
        if self.phases.len() > 64 {
            return Err(SpecProblem::TooMany {
                what: "phases",
                count: self.phases.len(),
                max: 64,
            });
        }
        let mut total = 0.0;
        for p in &self.phases {
            let w = |f: &str| format!("phase {:?}: {f}", p.name);
            in_range(w("share"), p.share, 0.0, 1.0)?;
            total += p.share;
            if !(p.porosity.is_finite() && (0.0..1.0).contains(&p.porosity)) {
                return Err(SpecProblem::Range {
                    field: w("porosity"),
                    value: p.porosity,
                    expected: "0 to less than 1".into(),
                });
            }
            finite_nonneg(w("permeability"), p.permeability)?;
            let mut sum = 0.0;
            for (name, &f) in &p.composition {
                if !self.minerals.iter().any(|m| &m.name == name) {
                    return Err(SpecProblem::UnknownMineral {
                        phase: p.name.clone(),
                        mineral: name.clone(),
                    });
                }
                in_range(w(&format!("composition.{name}")), f, 0.0, 1.0)?;
                sum += f;
            }
            if (sum - 1.0).abs() > 1e-6 {
                return Err(SpecProblem::Sum {
                    what: w("composition: the fractions"),
                    sum,
                });
            }
        }
        if (total - 1.0).abs() > 1e-6 {
            return Err(SpecProblem::Sum {
                what: "the phase shares".into(),
                sum: total,
            });
        }
        Ok(())
    }

    /// The pattern's parameters, each in its range.
    fn check_pattern(&self) -> Result<(), SpecProblem> {
        let normal = |n: [f64; 3]| {
            let len = glam::DVec3::from(n).length();
            if len.is_finite() && len > 1e-12 {
                Ok(())
            } else {
                Err(SpecProblem::NoDirection(n))
            }
        };
        let positive = |what: &str, v: f64| positive(format!("pattern.{what}"), v);
        let nonneg = |what: &str, v: f64| finite_nonneg(format!("pattern.{what}"), v);
        let unit = |what: &str, v: f64, hi: f64| in_range(format!("pattern.{what}"), v, 0.0, hi);
        match &self.pattern {
            PatternSpec::Granite {
                grain,
                warp,
                size_spread,
            } => {
                positive("grain", *grain)?;
                nonneg("warp", *warp)?;
                unit("size_spread", *size_spread, 4.0)?;
            }
            PatternSpec::Marble(m) => {
                normal(m.normal)?;
                positive("spacing", m.spacing)?;
                positive("turbulence_scale", m.turbulence_scale)?;
                positive("vein_width", m.vein_width)?;
                nonneg("turbulence", m.turbulence)?;
                nonneg("warp", m.warp)?;
                unit("veinlets", m.veinlets, 1.0)?;
                unit("cloud", m.cloud, 1.0)?;
                in_range("pattern.octaves", f64::from(m.octaves), 1.0, 12.0)?;
            }
            PatternSpec::Sandstone(s) => {
                normal(s.normal)?;
                positive("spacing", s.spacing)?;
                positive("undulation_scale", s.undulation_scale)?;
                positive("lamina", s.lamina)?;
                positive("grain", s.grain)?;
                nonneg("undulation", s.undulation)?;
                unit("thickness_cv", s.thickness_cv, 3.0)?;
                unit("cross_bedded", s.cross_bedded, 1.0)?;
                unit("foreset_dip", s.foreset_dip, 60.0)?;
                unit("grading", s.grading, 1.0)?;
                unit("speckle", s.speckle, 1.0)?;
            }
            PatternSpec::Limestone(l) => {
                normal(l.normal)?;
                positive("spacing", l.spacing)?;
                positive("seam_scale", l.seam_scale)?;
                nonneg("seam_amplitude", l.seam_amplitude)?;
                unit("spacing_cv", l.spacing_cv, 3.0)?;
                nonneg("fossil_size", l.fossil_size)?;
                unit("fossils", l.fossils, 1.0)?;
            }
        }
        Ok(())
    }
}

/// Ok where `v` is finite and in `lo..=hi`.
fn in_range(field: impl Into<String>, v: f64, lo: f64, hi: f64) -> Result<(), SpecProblem> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(SpecProblem::Range {
            field: field.into(),
            value: v,
            expected: format!("{lo} to {hi}"),
        })
    }
}

/// Ok where `v` is finite and above 0.
fn positive(field: String, v: f64) -> Result<(), SpecProblem> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SpecProblem::Range {
            field,
            value: v,
            expected: "> 0".into(),
        })
    }
}

/// Ok where `v` is finite and at least 0.
fn finite_nonneg(field: String, v: f64) -> Result<(), SpecProblem> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(SpecProblem::Range {
            field,
            value: v,
            expected: "a finite value >= 0".into(),
        })
    }
}
