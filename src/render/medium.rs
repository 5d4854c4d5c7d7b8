//! The participating medium inside the stone: scattering σs and absorption σa,
//! per metre and per linear RGB channel, at any point.
//!
//! The stone medium samples the quarry itself at the point (grains, veins and
//! beds at full resolution, not the slab voxels; section 5.2 of Dorsey et al.
//! 1999). The stone files give reduced scattering σs' and absorption σa per mm
//! (Jensen et al. 2001's measured marble is the marble preset's matrix);
//! with the phase function's mean cosine ḡ the scattering coefficient is
//! `σs = 1000 · σs' / (1 - ḡ)` per metre, so that the reduced coefficient, which
//! sets the stone's diffuse colour, is the measured one.
//!
//! The majorant `σ̄` per channel bounds `σt = σs + σa` everywhere in the
//! medium; delta tracking needs it. For the stone it is the largest σt of the
//! stone's phases.

use super::grid_medium::GridMedium;
use super::phase::TwoLobe;
use super::weathering::Weathering;
use crate::quarry::Stone;
use glam::DVec3;

/// Scattering and absorption at a point, per metre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    pub sigma_s: [f64; 3],
    pub sigma_a: [f64; 3],
}

impl Coefficients {
    /// Vacuum.
    pub const ZERO: Coefficients = Coefficients {
        sigma_s: [0.0; 3],
        sigma_a: [0.0; 3],
    };
}

/// The medium inside the boundary.
#[derive(Clone, Debug)]
pub enum Medium {
    /// The same coefficients everywhere.
    Homogeneous(Coefficients),
    /// The quarry's stone, sampled at each point.
    Stone(Box<StoneMedium>),
    /// Coefficients on a dense voxel grid.
    Grid(Box<GridMedium>),
}

/// The quarry's stone as a medium: the coefficients of each of its phases,
/// looked up by the phase at a point.
#[derive(Clone, Debug)]
pub struct StoneMedium {
    stone: Stone,
    phases: Vec<Coefficients>,
    majorant: [f64; 3],
    minorant: [f64; 3],
    /// The fresh stone's bound, before weathering.
    fresh_majorant: [f64; 3],
    /// What weathering changed, from the world grids.
    weathering: Option<Weathering>,
}

impl StoneMedium {
    /// The stone's phases with the phase function `phase`.
    pub fn new(stone: Stone, phase: &TwoLobe) -> StoneMedium {
        let reduce = 1.0 - phase.mean_cosine();
        let phases: Vec<Coefficients> = stone
            .phases
            .iter()
            .map(|ph| Coefficients {
                sigma_s: ph.scattering.map(|s| 1000.0 * s / reduce),
                sigma_a: ph.absorption.map(|a| 1000.0 * a),
            })
            .collect();
        let mut majorant = [0.0; 3];
        let mut minorant = [f64::INFINITY; 3];
        for c in &phases {
            for k in 0..3 {
                majorant[k] = f64::max(majorant[k], c.sigma_s[k] + c.sigma_a[k]);
                minorant[k] = f64::min(minorant[k], c.sigma_s[k] + c.sigma_a[k]);
            }
        }
        StoneMedium {
            stone,
            phases,
            majorant,
            minorant,
            fresh_majorant: majorant,
            weathering: None,
        }
    }

    /// The stone as `weathering` changed it (see [`super::weathering`]).
    pub fn weathered(mut self, weathering: Weathering) -> StoneMedium {
        self.majorant = weathering.majorant(self.majorant);
        self.minorant = weathering.minorant(self.minorant);
        self.weathering = Some(weathering);
        self
    }

    fn at(&self, p: DVec3) -> Coefficients {
        let fresh = self.phases[self.stone.phase_at(p)];
        match &self.weathering {
            Some(w) => w.apply(p, fresh),
            None => fresh,
        }
    }

    fn color(&self, p: DVec3) -> [f64; 3] {
        let fresh = self.stone.phases[self.stone.phase_at(p)].color;
        match &self.weathering {
            Some(w) => w.color(p, fresh),
            None => fresh,
        }
    }
}

impl Medium {
    /// The coefficients at `p` (metres, world frame).
    pub fn at(&self, p: DVec3) -> Coefficients {
        match self {
            Medium::Homogeneous(c) => *c,
            Medium::Stone(s) => s.at(p),
            Medium::Grid(g) => g.at(p),
        }
    }

    /// A bound on σt per channel over the whole medium.
    pub fn majorant(&self) -> [f64; 3] {
        match self {
            Medium::Homogeneous(c) => [0, 1, 2].map(|k| c.sigma_s[k] + c.sigma_a[k]),
            Medium::Stone(s) => s.majorant,
            Medium::Grid(g) => g.majorant(),
        }
    }

    /// A bound on σt per channel over the box `[lo, hi]` (m), no larger
    /// than [`Medium::majorant`]: the cells of the majorant grid.
    pub fn majorant_in(&self, lo: DVec3, hi: DVec3) -> [f64; 3] {
        match self {
            Medium::Homogeneous(_) => self.majorant(),
            Medium::Stone(s) => match &s.weathering {
                Some(w) => w.majorant_in(lo, hi, s.fresh_majorant),
                None => s.majorant,
            },
            Medium::Grid(g) => g.majorant_in(lo, hi),
        }
    }

    /// The coefficients averaged over the medium: a stone's phases weighted
    /// by their shares of its volume.
    pub fn mean(&self) -> Coefficients {
        match self {
            Medium::Homogeneous(c) => *c,
            Medium::Grid(g) => g.mean(),
            Medium::Stone(s) => {
                let total: f64 = s
                    .stone
                    .phases
                    .iter()
                    .map(|p| p.share)
                    .sum::<f64>()
                    .max(1e-300);
                let mut m = Coefficients {
                    sigma_s: [0.0; 3],
                    sigma_a: [0.0; 3],
                };
                for (k, p) in s.phases.iter().zip(&s.stone.phases) {
                    for c in 0..3 {
                        m.sigma_s[c] += k.sigma_s[c] * p.share / total;
                        m.sigma_a[c] += k.sigma_a[c] * p.share / total;
                    }
                }
                m
            }
        }
    }

    /// A lower bound on σt per channel over the whole medium.
    pub fn minorant(&self) -> [f64; 3] {
        match self {
            Medium::Homogeneous(c) => [0, 1, 2].map(|k| c.sigma_s[k] + c.sigma_a[k]),
            Medium::Stone(s) => s.minorant,
            Medium::Grid(g) => g.minorant(),
        }
    }

    /// The diffuse colour of the medium at `p` (the albedo AOV): the stone's
    /// total diffuse reflectance, or the single-scattering albedo of a
    /// homogeneous medium.
    pub fn color(&self, p: DVec3) -> [f64; 3] {
        match self {
            Medium::Homogeneous(c) => single_scattering_albedo(c),
            Medium::Stone(s) => s.color(p),
            Medium::Grid(g) => single_scattering_albedo(&g.at(p)),
        }
    }
}

/// σs / σt per channel (0 where σt is 0).
fn single_scattering_albedo(c: &Coefficients) -> [f64; 3] {
    [0, 1, 2].map(|k| {
        let t = c.sigma_s[k] + c.sigma_a[k];
        if t > 0.0 {
            c.sigma_s[k] / t
        } else {
            0.0
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quarry::StoneSpec;

    #[test]
    fn stone_medium_keeps_the_measured_reduced_scattering() {
        let stone = Stone::new(&StoneSpec::preset("marble").unwrap(), 1);
        let phase = TwoLobe::STONE;
        let m = Medium::Stone(Box::new(StoneMedium::new(stone.clone(), &phase)));
        let mut seen_matrix = false;
        for i in 0..200 {
            let p = DVec3::new(i as f64 * 0.013, 0.2, -0.1 * i as f64);
            let c = m.at(p);
            let ph = &stone.phases[stone.phase_at(p)];
            for k in 0..3 {
                let reduced = c.sigma_s[k] * (1.0 - phase.mean_cosine()) / 1000.0;
                assert!((reduced - ph.scattering[k]).abs() < 1e-12);
                assert!(c.sigma_s[k] + c.sigma_a[k] <= m.majorant()[k]);
                assert!(c.sigma_s[k] + c.sigma_a[k] >= m.minorant()[k]);
            }
            seen_matrix |= ph.name == "matrix";
            if ph.name == "matrix" {
                for (k, want) in [2.1, 4.1, 7.1].into_iter().enumerate() {
                    assert!((c.sigma_a[k] - want).abs() < 1e-12);
                }
            }
        }
        assert!(seen_matrix);
    }
}
