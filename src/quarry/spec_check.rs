//! The checks a stone file passes before a stone is made from it: every
//! number in its range, the minerals named once, the phases' shares and
//! compositions summing to 1.

use super::spec::{PatternSpec, StoneSpec};
use crate::num::{Num, Nums3};

/// What is wrong with a stone file, the first problem found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpecProblem {
    /// A value out of its range. `field` names it as the file does
    /// (`ior`, `mineral "calcite": density`, `pattern.grain`).
    #[error("{field} is {}, expected {expected}", Num(*value))]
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
    #[error("{what} sum to {}, expected 1", Num(*sum))]
    Sum { what: String, sum: f64 },
    /// A pattern's normal of zero or non-finite length.
    #[error("pattern.normal {} has no direction", Nums3(*.0))]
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

    /// The pattern's parameters, each in its range: lengths from
    /// [`MIN_LENGTH`] to [`MAX_LENGTH`] m, amplitudes up to [`MAX_AMPLITUDE`],
    /// so that every noise input stays far inside what f64 and the noise
    /// crate represent.
    fn check_pattern(&self) -> Result<(), SpecProblem> {
        let normal = |n: [f64; 3]| {
            let len = glam::DVec3::from(n).length();
            if len.is_finite() && len > 1e-12 {
                Ok(())
            } else {
                Err(SpecProblem::NoDirection(n))
            }
        };
        let len = |what: &str, v: f64| length(format!("pattern.{what}"), v, false);
        let amplitude =
            |what: &str, v: f64| in_range(format!("pattern.{what}"), v, 0.0, MAX_AMPLITUDE);
        let unit = |what: &str, v: f64, hi: f64| in_range(format!("pattern.{what}"), v, 0.0, hi);
        match &self.pattern {
            PatternSpec::Granite {
                grain,
                warp,
                size_spread,
            } => {
                len("grain", *grain)?;
                amplitude("warp", *warp)?;
                unit("size_spread", *size_spread, 4.0)?;
            }
            PatternSpec::Marble(m) => {
                normal(m.normal)?;
                len("spacing", m.spacing)?;
                len("turbulence_scale", m.turbulence_scale)?;
                positive("pattern.vein_width".into(), m.vein_width)?;
                amplitude("vein_width", m.vein_width)?;
                amplitude("turbulence", m.turbulence)?;
                amplitude("warp", m.warp)?;
                unit("veinlets", m.veinlets, 1.0)?;
                unit("cloud", m.cloud, 1.0)?;
                in_range("pattern.octaves", f64::from(m.octaves), 1.0, 12.0)?;
            }
            PatternSpec::Sandstone(s) => {
                normal(s.normal)?;
                len("spacing", s.spacing)?;
                len("undulation_scale", s.undulation_scale)?;
                len("lamina", s.lamina)?;
                len("grain", s.grain)?;
                length("pattern.undulation".into(), s.undulation, true)?;
                unit("thickness_cv", s.thickness_cv, 3.0)?;
                unit("cross_bedded", s.cross_bedded, 1.0)?;
                unit("foreset_dip", s.foreset_dip, 60.0)?;
                unit("grading", s.grading, 1.0)?;
                unit("speckle", s.speckle, 1.0)?;
            }
            PatternSpec::Limestone(l) => {
                normal(l.normal)?;
                len("spacing", l.spacing)?;
                len("seam_scale", l.seam_scale)?;
                length("pattern.seam_amplitude".into(), l.seam_amplitude, true)?;
                unit("spacing_cv", l.spacing_cv, 3.0)?;
                length("pattern.fossil_size".into(), l.fossil_size, true)?;
                unit("fossils", l.fossils, 1.0)?;
            }
        }
        Ok(())
    }
}

/// The shortest length a pattern takes, m: a micrometre, far below any
/// grain a render resolves.
pub const MIN_LENGTH: f64 = 1e-6;
/// The longest length a pattern takes, m.
pub const MAX_LENGTH: f64 = 1e3;
/// The largest dimensionless amplitude (warps, turbulence, widths in
/// spacings).
pub const MAX_AMPLITUDE: f64 = 1e3;

/// Ok where `v` is a length from [`MIN_LENGTH`] to [`MAX_LENGTH`] m (or 0,
/// where `zero_ok`).
fn length(field: String, v: f64, zero_ok: bool) -> Result<(), SpecProblem> {
    if (zero_ok && v == 0.0) || (v.is_finite() && (MIN_LENGTH..=MAX_LENGTH).contains(&v)) {
        Ok(())
    } else {
        Err(SpecProblem::Range {
            field,
            value: v,
            expected: if zero_ok {
                "0 or 1e-6 to 1000 (m)".into()
            } else {
                "1e-6 to 1000 (m)".into()
            },
        })
    }
}

/// `v` as a message shows it: in exponent form when it is very large or
/// very small, so that no number runs to hundreds of digits.
/// Ok where `v` is finite and in `lo..=hi`.
fn in_range(field: impl Into<String>, v: f64, lo: f64, hi: f64) -> Result<(), SpecProblem> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(SpecProblem::Range {
            field: field.into(),
            value: v,
            expected: format!("{} to {}", Num(lo), Num(hi)),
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

#[cfg(test)]
mod tests {
    use super::super::{Stone, StoneSpec, PRESETS};
    use glam::DVec3;
    use proptest::prelude::*;

    /// The `name = number` lines of a preset's `[pattern]` table.
    fn pattern_numbers(text: &str) -> Vec<String> {
        text.lines()
            .skip_while(|l| !l.starts_with("[pattern]"))
            .skip(1)
            .take_while(|l| !l.starts_with('['))
            .filter_map(|l| {
                let (name, value) = l.split_once('=')?;
                let value = value.split('#').next()?.trim();
                value.parse::<f64>().ok().map(|_| name.trim().to_string())
            })
            .collect()
    }

    /// `text` with the value of every `field = ...` line replaced.
    fn with_value(text: &str, field: &str, value: &str) -> String {
        text.lines()
            .map(|l| {
                if l.split('=').next().map(str::trim) == Some(field) {
                    format!("{field} = {value}")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// `v` as TOML writes a float.
    fn toml_float(v: f64) -> String {
        if v.is_nan() {
            "nan".into()
        } else if v.is_infinite() {
            if v > 0.0 { "inf" } else { "-inf" }.into()
        } else {
            format!("{v:e}")
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]
        /// Any number in any pattern field of any preset is refused with a
        /// message or makes a stone that samples without a panic, near the
        /// origin and a million metres from it.
        #[test]
        fn no_pattern_number_panics(
            preset in 0..4usize,
            field in 0..12usize,
            v in prop_oneof![
                prop::num::f64::ANY,
                Just(super::MIN_LENGTH),
                Just(super::MAX_LENGTH),
                Just(super::MAX_AMPLITUDE),
                super::MIN_LENGTH..super::MAX_LENGTH,
            ],
        ) {
            let (name, text) = PRESETS[preset];
            let fields = pattern_numbers(text);
            let field = &fields[field % fields.len()];
            let edited = with_value(text, field, &toml_float(v));
            match StoneSpec::from_toml(&edited, name) {
                Err(e) => prop_assert!(e.to_string().starts_with(name), "{e}"),
                Ok(spec) => {
                    let stone = Stone::new(&spec, 7);
                    for p in [DVec3::ZERO, DVec3::new(0.37, 1.2, -0.5), DVec3::new(1e6, -1e6, 3e5)] {
                        let s = stone.sample(p);
                        prop_assert!(s.porosity.is_finite(), "{field} = {v}: {p}");
                    }
                }
            }
        }
    }

    #[test]
    fn extreme_pattern_numbers_are_refused_by_name() {
        for (preset, field, value) in [
            ("granite", "grain", "1e-30"),
            ("granite", "grain", "1e300"),
            ("marble", "turbulence", "1e300"),
            ("marble", "warp", "1e18"),
            ("marble", "spacing", "1e-19"),
            ("sandstone", "lamina", "1e-30"),
            ("sandstone", "spacing", "1e-30"),
            ("limestone", "seam_scale", "1e-30"),
            ("limestone", "fossil_size", "1e-30"),
        ] {
            let text = PRESETS.iter().find(|(n, _)| *n == preset).unwrap().1;
            let edited = with_value(text, field, value);
            let err = StoneSpec::from_toml(&edited, "s.toml").expect_err(field);
            let msg = err.to_string();
            assert!(
                msg.contains(&format!("pattern.{field} is")) && msg.starts_with("s.toml"),
                "{msg}"
            );
        }
    }
}
