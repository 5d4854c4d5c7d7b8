//! Per-process gains for art direction.
//!
//! Each gain multiplies one process's calibrated rate, on top of the
//! intensity that scales them all. Dorsey et al. 1999 directed their results
//! through the input maps (section 6: the column's protected top "was
//! achieved by modulating the input wetness map"); gains direct the
//! processes themselves:
//!
//! | process | what it scales |
//! |---|---|
//! | `erosion` | the granular erosion hazard, intensity × gain × B × d ([`super::erosion`]) |
//! | `dissolution` | every mineral's dissolution rate k ([`super::dissolution`]), iron apart, and the rain film's dissolution of washed faces ([`super::runoff`]) |
//! | `iron` | the release rate of ferrous iron ([`super::iron`]) |
//! | `salt` | the salt the exposure map deposits ([`super::crust`]) |
//! | `soot` | the soot the deposit map settles ([`super::crust`]) |
//! | `sulfation` | the SO₂ that turns calcite into gypsum ([`super::sulfation`]) |
//!
//! A gain is a number from 0 (the process off) to [`MAX_GAIN`]; 1, the
//! default, is the calibrated rate.

use crate::num::Num;
use serde::Serialize;

/// The largest gain a process takes.
pub const MAX_GAIN: f64 = 1e3;

/// The processes a gain can scale, as `--gain` names them.
pub const PROCESSES: [&str; 6] = [
    "erosion",
    "dissolution",
    "iron",
    "salt",
    "soot",
    "sulfation",
];

/// One gain per process; [`Gains::default`] is 1 for all.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Gains {
    pub erosion: f64,
    pub dissolution: f64,
    pub iron: f64,
    pub salt: f64,
    pub soot: f64,
    pub sulfation: f64,
}

impl Default for Gains {
    fn default() -> Self {
        Gains {
            erosion: 1.0,
            dissolution: 1.0,
            iron: 1.0,
            salt: 1.0,
            soot: 1.0,
            sulfation: 1.0,
        }
    }
}

/// A `--gain` list that cannot be read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GainError {
    #[error("{0:?}: expected PROCESS=GAIN, for example erosion=3")]
    Syntax(String),
    #[error("{0:?} is not a process: expected one of {names}", names = PROCESSES.join(", "))]
    Unknown(String),
    #[error("{process}={}: expected a gain from 0 to {}", Num(*value), Num(MAX_GAIN))]
    Range { process: String, value: f64 },
    #[error("{0} is given twice")]
    Twice(String),
}

impl Gains {
    /// Parses `erosion=3,iron=2,salt=0.5`: processes not named keep 1.
    pub fn parse(list: &str) -> Result<Gains, GainError> {
        let mut gains = Gains::default();
        let mut seen: Vec<&str> = Vec::new();
        for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (name, value) = item
                .split_once('=')
                .ok_or_else(|| GainError::Syntax(item.to_string()))?;
            let name = name.trim();
            let value: f64 = value
                .trim()
                .parse()
                .map_err(|_| GainError::Syntax(item.to_string()))?;
            if seen.contains(&name) {
                return Err(GainError::Twice(name.to_string()));
            }
            seen.push(name);
            *gains.slot(name)? = value;
        }
        gains.check()?;
        Ok(gains)
    }

    /// Every gain finite and in 0 to `MAX_GAIN` (1000).
    pub fn check(&self) -> Result<(), GainError> {
        for (name, value) in self.named() {
            if !(value.is_finite() && (0.0..=MAX_GAIN).contains(&value)) {
                return Err(GainError::Range {
                    process: name.to_string(),
                    value,
                });
            }
        }
        Ok(())
    }

    /// The gains in `PROCESSES` order, with their names.
    pub fn named(&self) -> [(&'static str, f64); 6] {
        [
            ("erosion", self.erosion),
            ("dissolution", self.dissolution),
            ("iron", self.iron),
            ("salt", self.salt),
            ("soot", self.soot),
            ("sulfation", self.sulfation),
        ]
    }

    fn slot(&mut self, name: &str) -> Result<&mut f64, GainError> {
        Ok(match name {
            "erosion" => &mut self.erosion,
            "dissolution" => &mut self.dissolution,
            "iron" => &mut self.iron,
            "salt" => &mut self.salt,
            "soot" => &mut self.soot,
            "sulfation" => &mut self.sulfation,
            _ => return Err(GainError::Unknown(name.to_string())),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_list_sets_the_processes_it_names_and_leaves_the_rest_at_one() {
        let g = Gains::parse("erosion=3, iron=2,salt=0.5").unwrap();
        assert_eq!(
            g,
            Gains {
                erosion: 3.0,
                iron: 2.0,
                salt: 0.5,
                ..Gains::default()
            }
        );
        assert_eq!(Gains::parse("").unwrap(), Gains::default());
        assert_eq!(Gains::parse("soot=0").unwrap().soot, 0.0);
        assert_eq!(PROCESSES, Gains::default().named().map(|(n, _)| n));
    }

    #[test]
    fn bad_lists_are_refused_with_the_item() {
        assert_eq!(
            Gains::parse("erosion"),
            Err(GainError::Syntax("erosion".into()))
        );
        assert_eq!(
            Gains::parse("erosion=x"),
            Err(GainError::Syntax("erosion=x".into()))
        );
        assert_eq!(
            Gains::parse("rust=2"),
            Err(GainError::Unknown("rust".into()))
        );
        assert!(matches!(
            Gains::parse("iron=-1"),
            Err(GainError::Range { .. })
        ));
        assert!(matches!(
            Gains::parse("iron=inf"),
            Err(GainError::Range { .. })
        ));
        assert!(matches!(
            Gains::parse("iron=NaN"),
            Err(GainError::Range { .. })
        ));
        assert_eq!(
            Gains::parse("salt=1,salt=2"),
            Err(GainError::Twice("salt".into()))
        );
    }
}
