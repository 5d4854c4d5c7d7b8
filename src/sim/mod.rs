//! The weathering simulation (Dorsey et al. 1999, section 4.3) on the slab
//! lattice, over calibrated years.
//!
//! One model per module:
//!
//! * `environment`: presets (rural, urban, industrial), seasons, time step,
//!   every constant, the calibration to Meierding (1993);
//! * `lattice`: voxels, volumes, the symmetric 13-point links and the halo
//!   across slabs;
//! * `state`: fields (Table 1) and per-voxel material and exposure;
//! * `moisture`: dp/dt = κ∇·(φ∇p) (stable sign), Dirichlet surface and front;
//! * `front`: Darcy's law moves the moist/dry front;
//! * `dissolution`: dC/dt = k(m − C) (the sign the text means);
//! * [`transport`]: convection-diffusion of the dissolved load;
//! * `crust`: recrystallization at the surface, salts, soot;
//! * `sulfation`: SO₂ turns surface calcite into a gypsum crust;
//! * `runoff`: the rain that washes the surface: flushed pore water,
//!   redissolved crusts, the film's dissolution of the exposed grains;
//! * `iron`: mobile iron and yellowing;
//! * `shelter`: the rain that erosion's pits keep off, from the slab
//!   columns' heights;
//! * [`masks`]: per-voxel masks that scale one process each;
//! * `clay`: clay from weathered feldspar and mica, in the decay weight;
//! * `erosion`: decay index and erosion events;
//! * [`checkpoint`]: saving and resuming the state;
//! * `active`: the voxels a step visits (the wet skin and its front).
//!
//! A step ([`Simulation::step`]) runs, in order: the surface pressure of the
//! season; `n` sub-steps of moisture and transport (one fused pass over the
//! links, [`transport::coupled_substep`]) and front over the step's active
//! time; dissolution over the active time; drying in dry seasons;
//! crust; deposits; sulfation; the runoff; decay; erosion. Every stage works slab by slab in
//! parallel with rayon, each voxel reading the previous values of its
//! neighbours and sums taken slab by slab in order, so the result is the
//! same to the bit whatever the thread count. Each stage visits only the
//! voxels where something can change (`active`: the wet skin and its
//! front), in the order a sweep over every voxel would take, which gives
//! the same bytes as that sweep at a fraction of its cost.

pub(crate) mod active;
pub mod checkpoint;
pub(crate) mod clay;
pub mod context;
pub(crate) mod crust;
pub(crate) mod dissolution;
pub(crate) mod environment;
pub(crate) mod erosion;
pub(crate) mod fields;
pub(crate) mod film;
pub(crate) mod front;
pub(crate) mod gains;
pub(crate) mod implicit;
pub(crate) mod iron;
pub(crate) mod lattice;
pub mod masks;
pub(crate) mod moisture;
#[doc(hidden)]
pub mod reference;
pub(crate) mod runoff;
pub(crate) mod shelter;
pub(crate) mod state;
mod step;
pub(crate) mod sulfation;
pub mod transport;

pub use environment::{Environment, Params, ParamsError, Stepping, YEAR};
pub use gains::{GainError, Gains};
pub use lattice::Lattice;
pub use masks::{Masks, Process};
pub use state::{Inputs, Medium, State, Zone};

use rayon::prelude::*;

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Params(#[from] ParamsError),
    #[error("{what} has {got} voxels, the lattice {expected}")]
    Size {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    #[error(transparent)]
    Checkpoint(#[from] checkpoint::CheckpointError),
}

/// How the surface is wetted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wetting {
    /// The environment's seasons (clipped sine).
    Seasons,
    /// Always wet (season factor 1), for the analytic checks.
    Constant,
}

/// Totals of one species, kg.
#[derive(Clone, Debug, PartialEq)]
pub struct Totals {
    pub(crate) name: String,
    pub(crate) solid: f64,
    pub(crate) dissolved: f64,
    pub(crate) crust: f64,
    pub(crate) removed: f64,
    /// Brought in minus washed off (brought: external species only).
    pub(crate) external: f64,
    /// Brought in by the environment.
    pub(crate) brought: f64,
}

impl Totals {
    /// What the stone holds and erosion removed, kg.
    pub fn all(&self) -> f64 {
        self.solid + self.dissolved + self.crust + self.removed
    }

    /// What the environment brought, kg.
    pub fn brought(&self) -> f64 {
        self.brought
    }

    /// What the runoff and the rain washed off, kg.
    pub fn washed(&self) -> f64 {
        self.brought - self.external
    }
}

/// Stone columns, and the inner voxels of those eroded through to the
/// cage's inner shell ([`Simulation::eroded_through`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ErodedThrough {
    pub columns: u64,
    /// Lattice indices of the eroded-through columns' inner voxels, in
    /// increasing order.
    pub through: Vec<u32>,
}

impl ErodedThrough {
    /// The share of the stone columns eroded through, 0 to 1 (0 with none).
    pub fn share(&self) -> f64 {
        self.through.len() as f64 / self.columns.max(1) as f64
    }
}

/// A running simulation.
#[derive(Clone, Debug)]
pub struct Simulation {
    pub lattice: Lattice,
    pub medium: Medium,
    pub params: Params,
    pub(crate) seed: u64,
    pub(crate) wetting: Wetting,
    pub state: State,
    /// Totals at the start.
    pub(crate) initial: Vec<Totals>,
    /// max_a Σ_b G_ab φ_ab / V_a, 1/m².
    pub(crate) max_rate: f64,
    /// κ of the moisture equation before capping, m²/s.
    pub(crate) kappa: f64,
    /// Buffers a step reuses (no state: a step overwrites them first).
    scratch: Scratch,
}

/// What [`Simulation::run`] keeps from step to step: the visit sets with
/// the zones and exposure masks ([`active::Active`], built from the state at
/// the start of every run) and buffers each step overwrites before reading.
#[derive(Clone, Debug, Default)]
struct Scratch {
    active: Option<active::Active>,
    next: Vec<f64>,
    conc: Vec<f64>,
    omega: Vec<f64>,
    /// One entry per voxel, [`lattice::NONE`] between calls
    /// ([`implicit::substep`]).
    local: Vec<u32>,
}

impl Simulation {
    pub fn new(
        lattice: Lattice,
        inputs: &Inputs,
        params: Params,
        seed: u64,
    ) -> Result<Simulation, SimError> {
        params.check()?;
        let n = lattice.len();
        let size = |what, m: Option<&[Vec<f32>]>| -> Result<(), SimError> {
            if let Some(m) = m {
                let got = m.iter().map(|v| v.len()).sum();
                if got != n || m.iter().any(|v| v.len() != lattice.per_slab) {
                    return Err(SimError::Size {
                        what,
                        got,
                        expected: n,
                    });
                }
            }
            Ok(())
        };
        size("density", Some(inputs.density))?;
        size("wetness", inputs.wetness)?;
        size("deposit", inputs.deposit)?;
        size("salt", inputs.salt)?;
        for (p, m) in Process::ALL.iter().zip(inputs.masks) {
            size(p.mask_name(), m)?;
        }
        let medium = Medium::new(
            &lattice,
            inputs,
            params.rate_scale,
            [
                params.intensity * params.gains.dissolution,
                params.intensity * params.gains.iron,
            ],
            params.climate.pollution,
        );
        let state = State::new(&lattice, &medium, inputs.stone);
        let rates = moisture::rates(&lattice, &medium);
        let max_rate = rates.iter().fold(0.0f64, |m, &r| m.max(r));
        let kappa = medium.mean_permeability * params.reference_pressure
            / (params.viscosity * medium.storage * medium.storage);
        let mut sim = Simulation {
            lattice,
            medium,
            params,
            seed,
            wetting: Wetting::Seasons,
            state,
            initial: Vec::new(),
            max_rate,
            kappa,
            scratch: Scratch::default(),
        };
        sim.initial = sim.totals();
        Ok(sim)
    }

    /// Steps for `years` years.
    pub fn steps_for(&self, years: f64) -> u64 {
        (years.max(0.0) * self.params.steps_per_year() as f64).round() as u64
    }

    pub fn season(&self, step: u64) -> f64 {
        match self.wetting {
            Wetting::Seasons => self.params.season(step),
            Wetting::Constant => 1.0,
        }
    }

    /// Sub-steps, their length, and the capped κ and D_i for a step.
    pub fn substeps(&self) -> (u32, f64, f64, Vec<f64>) {
        let active = self.params.dt() * self.params.active_fraction;
        let dmax = self
            .medium
            .species
            .iter()
            .map(|s| s.diffusivity)
            .fold(0.0, f64::max);
        let need = (self.max_rate * (self.kappa + dmax) * active / 0.9).ceil();
        let implicit = self.params.stepping == Stepping::Implicit;
        let n = if need.is_finite() && !implicit {
            need.clamp(1.0, self.params.max_substeps as f64) as u32
        } else {
            self.params.max_substeps
        };
        let dt = active / n as f64;
        let budget = 0.45 / (self.max_rate * dt).max(f64::MIN_POSITIVE);
        let kappa = if implicit {
            self.kappa
        } else {
            self.kappa.min(budget)
        };
        let diffusivity = self
            .medium
            .species
            .iter()
            .map(|s| {
                if implicit {
                    s.diffusivity
                } else {
                    s.diffusivity.min(budget)
                }
            })
            .collect();
        (n, dt, kappa, diffusivity)
    }

    /// κ of the moisture equation before any cap, m²/s (the explicit
    /// step's capped value comes from [`Simulation::substeps`]).
    pub fn physical_kappa(&self) -> f64 {
        self.kappa
    }

    /// Sets how the sub-steps are taken.
    pub fn set_stepping(&mut self, stepping: Stepping) {
        self.params.stepping = stepping;
    }

    /// Sets the most sub-steps a step takes (1 to 64; the implicit
    /// sub-steps always take this many). The state is left as it was.
    pub fn set_max_substeps(&mut self, n: u32) -> Result<(), ParamsError> {
        let params = Params {
            max_substeps: n,
            ..self.params
        };
        params.check()?;
        self.params = params;
        Ok(())
    }

    /// Sets the gains that the steps read (erosion, salt, soot, sulfation)
    /// to those of `gains`. Dissolution's and iron's are part of the
    /// medium's rates, set by [`Simulation::new`], and stay as they were.
    pub fn set_step_gains(&mut self, gains: Gains) {
        let kept = self.params.gains;
        self.params.gains = Gains {
            dissolution: kept.dissolution,
            iron: kept.iron,
            ..gains
        };
    }

    /// One step of `params.dt()` seconds (a run of one step).
    pub fn step(&mut self) {
        self.run(1);
    }

    /// Runs `steps` steps.
    ///
    /// The visit sets (`active`) are built from the state first, so a run
    /// sees whatever was changed from outside since the last one (a
    /// resumed checkpoint, a test that edits a field). Each step then visits
    /// only the wet voxels and the front (and, for the decay index, the
    /// voxels whose time-averaged water is non-zero), and keeps the sets up
    /// to date from the zone changes of the front, drying and erosion. The
    /// result is the same, to the bit, as a step over every voxel.
    pub fn run(&mut self, steps: u64) {
        self.run_with(steps, false);
    }

    /// [`Simulation::run`] visiting every voxel and transporting every
    /// species in every sub-step: what a step would do without the visit
    /// sets, for the checks that they change nothing.
    pub fn run_sweeping(&mut self, steps: u64) {
        self.run_with(steps, true);
    }

    /// Runs `steps` steps in spans of `span` (at least 1), calling `between`
    /// with the simulation as it stands after each span (and before the
    /// first) to log progress or write a checkpoint; stops at the first
    /// error it returns. The same state, to the bit, as [`Simulation::run`]
    /// of each span in turn, with the visit sets built once: `between`
    /// cannot change the state, so the sets the steps kept up to date are
    /// those a new build would make (only the species transport moves are
    /// found again, as a build finds them).
    pub fn run_spans<E>(
        &mut self,
        steps: u64,
        span: u64,
        mut between: impl FnMut(&Simulation) -> Result<(), E>,
    ) -> Result<(), E> {
        let result = self.spans(steps, span.max(1), &mut between);
        self.scratch.active = None;
        result
    }

    fn spans<E>(
        &mut self,
        steps: u64,
        span: u64,
        between: &mut impl FnMut(&Simulation) -> Result<(), E>,
    ) -> Result<(), E> {
        between(self)?;
        let mut done = 0;
        while done < steps {
            let n = span.min(steps - done);
            match self.scratch.active.as_mut() {
                None => {
                    self.scratch.active = Some(active::Active::build(
                        &self.lattice,
                        &self.medium,
                        &mut self.state,
                        false,
                    ))
                }
                Some(sets) => {
                    sets.mobile = active::mobile_species(&self.medium, &self.state.dissolved)
                }
            }
            for _ in 0..n {
                self.advance();
            }
            done += n;
            between(self)?;
        }
        Ok(())
    }

    fn run_with(&mut self, steps: u64, sweep: bool) {
        if steps == 0 {
            return;
        }
        self.scratch.active = Some(active::Active::build(
            &self.lattice,
            &self.medium,
            &mut self.state,
            sweep,
        ));
        for _ in 0..steps {
            self.advance();
        }
        self.scratch.active = None;
    }

    /// Totals per species, summed slab by slab in order.
    pub fn totals(&self) -> Vec<Totals> {
        let ns = self.medium.species_count();
        let per = self.lattice.per_slab * ns;
        let sum = |v: &[f64], i: usize| -> f64 {
            let parts: Vec<f64> = v
                .par_chunks(per)
                .map(|c| c.iter().skip(i).step_by(ns).sum::<f64>())
                .collect();
            parts.iter().sum()
        };
        let st = &self.state;
        self.medium
            .species
            .iter()
            .enumerate()
            .map(|(i, s)| Totals {
                name: s.name.clone(),
                solid: sum(&st.solid, i),
                dissolved: sum(&st.dissolved, i),
                crust: sum(&st.crust, i),
                removed: st.removed[i],
                external: st.brought[i] - st.washed[i],
                brought: st.brought[i],
            })
            .collect()
    }

    /// Relative conservation error per species: |now − (initial + brought −
    /// washed)| / reference, reference the initial total (or what was
    /// brought, for the external species).
    pub fn mass_balance(&self) -> Vec<(String, f64)> {
        self.totals()
            .iter()
            .zip(&self.initial)
            .enumerate()
            .map(|(i, (now, start))| {
                let expected = start.all() + now.external;
                let reference = expected.abs().max(self.state.brought[i]);
                let err = if reference > 0.0 {
                    (now.all() - expected).abs() / reference
                } else {
                    0.0
                };
                (now.name.clone(), err)
            })
            .collect()
    }

    /// The setup key checkpoints carry.
    pub fn key(&self) -> u64 {
        checkpoint::fnv1a(&self.state_key_fields())
    }

    fn state_key_fields(&self) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend_from_slice(&self.seed.to_le_bytes());
        b.extend_from_slice(format!("{:?}{:?}", self.params, self.wetting).as_bytes());
        for a in 0..self.lattice.len() {
            b.extend_from_slice(&self.lattice.volume[a].to_le_bytes());
            b.extend_from_slice(&self.medium.density0[a].to_le_bytes());
            b.extend_from_slice(&self.medium.porosity[a].to_le_bytes());
            b.extend_from_slice(&self.medium.wetness[a].to_le_bytes());
        }
        for s in &self.medium.species {
            b.extend_from_slice(s.name.as_bytes());
        }
        b
    }

    /// The state as checkpoint bytes, with no job text.
    pub fn checkpoint(&self) -> Vec<u8> {
        self.checkpoint_of("")
    }

    /// The state as checkpoint bytes carrying `job`, the caller's record
    /// of the options it was made with ([`checkpoint::job_text`]).
    pub fn checkpoint_of(&self, job: &str) -> Vec<u8> {
        checkpoint::encode(&self.state, self.medium.species_count(), self.key(), job)
    }

    /// Resumes from checkpoint bytes made by the same setup.
    pub fn resume(&mut self, bytes: &[u8]) -> Result<(), SimError> {
        self.state = checkpoint::decode(
            bytes,
            self.lattice.len(),
            self.medium.species_count(),
            self.key(),
        )?;
        Ok(())
    }

    /// Stone volume removed per voxel, m³.
    pub fn eroded(&self) -> Vec<f64> {
        (0..self.lattice.len())
            .map(|a| (self.medium.density0[a] - self.state.density[a]) * self.lattice.volume[a])
            .collect()
    }

    /// How far the erosion reached through the cage's depth: the stone
    /// columns (a slab's voxels along w at one (i, j) whose innermost voxel,
    /// on the cage's inner shell, held stone) and those eroded through to
    /// that shell, whose innermost voxel is left with less than half its
    /// density. There the weathered surface meets the fresh stone below the
    /// cage, which no process reaches, so it takes the cage's shape; a
    /// deeper cage (`stoneweather weather --depth`) keeps the erosion
    /// inside. Columns whose inner end lies in air (a feature thinner than
    /// the cage's depth) are not counted: eroding them through is the
    /// stone's own.
    pub fn eroded_through(&self) -> ErodedThrough {
        let lat = &self.lattice;
        let t = lat.tangential as usize;
        let mut counts = ErodedThrough::default();
        for s in 0..lat.slabs {
            for ij in 0..t * t {
                let a = lat.index(s, ij);
                let fresh = self.medium.density0[a];
                if fresh > 0.0 {
                    counts.columns += 1;
                    if self.state.density[a] < 0.5 * fresh {
                        counts.through.push(a as u32);
                    }
                }
            }
        }
        counts.through.sort_unstable();
        counts
    }

    /// Water held by the moist voxels, m³.
    pub fn moist_water(&self) -> f64 {
        let zones = self.state.zones(&self.lattice);
        moisture::moist_water(&self.lattice, &self.medium, &zones, &self.state.pressure)
    }
}

#[cfg(test)]
mod tests;
#[cfg(test)]
pub(crate) mod testutil;
