//! Travel of moisture (Dorsey et al. 1999, section 4.3.2).
//!
//! The paper prints dp/dt = −∇·(φ∇p), which is anti-diffusive (it blows up
//! any perturbation). We solve the stable
//!
//!   dp/dt = κ ∇·(φ ∇p),
//!
//! p the water pressure in units of the reference capillary pressure p_ref
//! (dimensionless), φ the porosity (spatially varying), κ a diffusivity
//! scale (m²/s) the paper's equation leaves out: κ = K̄ p_ref / (η φ̄²), so
//! that κ φ̄ is the hydraulic diffusivity K p_ref / (η φ) of the stone's mean
//! permeability K̄ and porosity φ̄.
//!
//! Discretisation: the symmetric 13-point conductances G_ab of
//! [`super::lattice`], with the harmonic mean φ_ab of the two porosities:
//!
//!   V_a dp_a/dt = κ Σ_b G_ab φ_ab (p_b − p_a),
//!
//! explicit (forward Euler) on the moist voxels. Dirichlet conditions: on the
//! surface p = wetness × rain × season (0 in dry seasons), at the moist/dry
//! front p = 0 (the dry voxels beyond it hold p = 0). The water volume moved
//! from a to b in a sub-step of dt seconds is q_ab = s κ G_ab φ_ab (p_a − p_b)
//! dt (s the storage coefficient, the stone's mean porosity), exactly
//! −q_ba, so water is conserved to round-off and its balance (inflow through
//! the surface, evaporation, uptake at the front) is exact.
//!
//! Stability: the step is within the bound dt (κ + D) max_a R_a ≤ 0.9, with
//! R_a = Σ_b G_ab φ_ab / V_a (1/s per m²/s) and D the largest solute
//! diffusivity; this keeps the update a convex combination (maximum
//! principle) and the solute transport positive. When the bound would need
//! more than `max_substeps` sub-steps, κ (and D) are capped at what those
//! resolve: processes faster than the lattice can show reach their
//! quasi-equilibrium within a step either way.

use super::lattice::Lattice;
use super::state::{Medium, Zone};
use rayon::prelude::*;

/// Harmonic mean of two porosities (symmetric to the bit).
#[inline]
pub fn mean_porosity(a: f64, b: f64) -> f64 {
    if a + b > 0.0 {
        2.0 * (a * b) / (a + b)
    } else {
        0.0
    }
}

/// Water volume (m³) moved from a to b through link `k` in `dt` seconds.
#[inline]
pub fn water_flux(
    lat: &Lattice,
    med: &Medium,
    p: &[f64],
    a: usize,
    k: usize,
    kappa: f64,
    dt: f64,
) -> f64 {
    let b = lat.link_to[k] as usize;
    let phi = mean_porosity(med.porosity[a], med.porosity[b]);
    med.storage * kappa * lat.link_g[k] * phi * (p[a] - p[b]) * dt
}

/// R_a = Σ_b G_ab φ_ab / V_a for every voxel (1/m²).
pub fn rates(lat: &Lattice, med: &Medium) -> Vec<f64> {
    (0..lat.len())
        .into_par_iter()
        .map(|a| {
            let s: f64 = lat
                .links(a)
                .map(|k| {
                    let b = lat.link_to[k] as usize;
                    lat.link_g[k] * mean_porosity(med.porosity[a], med.porosity[b])
                })
                .sum();
            s / lat.volume[a].max(f64::MIN_POSITIVE)
        })
        .collect()
}

/// Water held by the moist voxels, m³.
pub fn moist_water(lat: &Lattice, med: &Medium, zones: &[Zone], p: &[f64]) -> f64 {
    let per = lat.per_slab;
    let parts: Vec<f64> = (0..lat.slabs)
        .into_par_iter()
        .map(|s| {
            (s * per..(s + 1) * per)
                .filter(|&a| zones[a] == Zone::Moist)
                .map(|a| med.storage * lat.volume[a] * p[a])
                .sum()
        })
        .collect();
    parts.iter().sum()
}
