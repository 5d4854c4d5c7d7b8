//! Sulfation: the gypsum crust of polluted air on calcite (Dorsey et al.
//! 1999, section 2.2: the oxides of sulfur "transform the original minerals,
//! such as calcite ... into gypsum"; "by recrystallization at the surface
//! ... and by the incorporation of environmental soot, a weak crust is
//! formed").
//!
//! SO₂ is a gas: it reaches every surface open to the air by diffusion, not
//! only those that see the sky, and is taken up by damp stone (dew and
//! humidity suffice). So a surface voxel of exposed area `A` (its faces
//! toward air) takes up
//!
//!   F = [`SULFUR_FLUX`] × pollution × intensity × gain × Δt / year × A   (kg SO₂)
//!
//! and its calcite reacts, CaCO₃ + SO₂ + ½ O₂ + 2 H₂O → CaSO₄·2H₂O: each kg
//! of SO₂ turns [`CALCITE_PER_SO2`] kg of the voxel's calcite into
//! [`GYPSUM_PER_SO2`] kg of gypsum in its crust, as far as the calcite goes;
//! where the voxel's calcite is spent, the rest of the SO₂ reaches the
//! calcite of the voxels beneath it (up to [`DEPTH`] of them). The gypsum
//! stays in the surface voxel's crust either way (a crust is a layer at the
//! surface), and where it is washed off or spalls the stone recedes from
//! the surface inward by the calcite it replaced ([`super::runoff::Loss`]),
//! so that crust and recession per m² do not depend on how thin the
//! surface voxels are.
//! The stone needs both minerals, `calcite` and `gypsum`, in its stone file;
//! without either nothing happens (granite, quartz sandstone without
//! cement).
//!
//! The crust takes the place of the calcite it replaced (gypsum's molar
//! volume is twice calcite's: real crusts swell), so the density stays and
//! the decay weight counts the replaced calcite as grains still there.
//! Gypsum is soluble (2.4 kg per m³ of water), so the runoff redissolves
//! it wherever the rain runs, and the stone recedes by the calcite it had
//! replaced ([`super::runoff`]); it stays where the surface is sheltered,
//! under cornices, capitals and on the lee side, with the soot it traps:
//! the black crusts of polluted cities, which keep the stone's shape. The
//! gypsum crust's crystallization loosens the grains beneath it (the salt
//! factor of the decay weight, [`super::erosion`]).
//!
//! The calcite's iron traces ([`super::iron::FERROAN_IRON`] of its mass)
//! stay in the crust as iron oxide: the yellowing of sheltered marble.
//!
//! Mass: the calcite that reacts leaves its species (counted with what the
//! runoff took, `washed`); the gypsum and the iron oxide it makes are
//! counted as brought, so each species still balances.
//!
//! Calibration: SO₂ deposition velocities of 0.2–1 cm/s at the 50–150 µg/m³
//! of mid-century industrial cities give 0.003–0.05 kg m⁻² yr⁻¹; sheltered
//! crusts there grow to a millimetre or two in a century (Camuffo et al.
//! 1982, "Black crusts and the deterioration of marble in Venice"). At
//! [`SULFUR_FLUX`] = 0.01 a sheltered calcite face grows 2.7 kg of gypsum
//! per m² in a century, 1.2 mm.

use super::context::StepContext;
use super::crust::area_of_mask;
use super::environment::YEAR;
use super::iron::FERROAN_IRON;
use super::masks::Process;
use super::runoff::Loss;
use super::state::{State, Zone};
use rayon::prelude::*;

/// SO₂ taken up at pollution 1, kg m⁻² yr⁻¹.
pub const SULFUR_FLUX: f64 = 0.01;
/// Calcite per SO₂ that reacts, kg/kg (100.09 / 64.07 g/mol).
pub const CALCITE_PER_SO2: f64 = 100.09 / 64.07;
/// Gypsum per SO₂ that reacts, kg/kg (172.17 / 64.07 g/mol).
pub const GYPSUM_PER_SO2: f64 = 172.17 / 64.07;
/// The gypsum crust per m² of exposed area at which it spalls, kg/m²: 2 mm
/// of gypsum (2320 kg/m³), the thickness at which sheltered black crusts
/// blister and fall (Camuffo 1995, 0.1 to a few millimetres).
pub const SPALL_LOAD: f64 = 4.6;
/// How many voxels beneath a surface voxel whose calcite is spent the SO₂
/// reaches, through the crust and the pores, to the calcite there.
pub const DEPTH: usize = 4;
/// The calcite a kg of gypsum replaced, kg/kg.
pub const CALCITE_PER_GYPSUM: f64 = CALCITE_PER_SO2 / GYPSUM_PER_SO2;

/// What one slab's voxels did.
struct Tally {
    /// Calcite that reacted, kg.
    reacted: f64,
    /// The crusts that spalled, and the stone they had replaced.
    loss: Loss,
}

/// Sulfates the calcite of the surface voxels of `visit` for `dt` seconds;
/// `masks` are the exposure masks of the current density, `scale` the
/// pollution × intensity × gain. The crust takes the place of the calcite
/// it replaced: the density stays, and the surface recedes only where the
/// runoff dissolves the crust ([`super::runoff`]) or, with `erode`, where
/// it spalls: a gypsum crust over [`SPALL_LOAD`] per m² of exposed area
/// falls off with everything in the crust pools (its soot, salts and
/// case-hardening minerals), and the voxel's density drops by the calcite
/// it had replaced. Returns the voxels whose stone is gone, in increasing
/// order.
pub fn sulfate(
    cx: StepContext,
    masks: &[u8],
    scale: f64,
    dt: f64,
    erode: bool,
    state: &mut State,
) -> Vec<u32> {
    let (lat, med, zones, visit) = cx.parts();
    let (Some(calcite), Some(gypsum)) = (med.calcite, med.gypsum) else {
        return Vec::new();
    };
    let flux = SULFUR_FLUX * scale * dt / YEAR;
    if flux.is_nan() || flux <= 0.0 {
        return Vec::new();
    }
    let ns = med.species_count();
    let per = lat.per_slab;
    let tallies: Vec<Tally> = state
        .density
        .par_chunks_mut(per)
        .zip(state.solid.par_chunks_mut(per * ns))
        .zip(state.dissolved.par_chunks_mut(per * ns))
        .zip(state.crust.par_chunks_mut(per * ns))
        .enumerate()
        .map(|(s, (((den, sol), dis), cr))| {
            let mut t = Tally {
                reacted: 0.0,
                loss: Loss::new(ns),
            };
            // In the grid's order, whatever order the lattice stores the
            // voxels in: a voxel's SO₂ may take the calcite of the voxels
            // beneath it, which may be surface voxels themselves.
            let mut surface: Vec<(usize, usize)> = Vec::new();
            visit.each(s, per, |l| {
                if zones[s * per + l] == Zone::Surface {
                    surface.push((lat.grid_index(s * per + l), l));
                }
            });
            surface.sort_unstable();
            for (_, l) in surface {
                let a = s * per + l;
                // (A voxel a crust beneath took with it this step is gone.)
                if den[l] <= 0.0 {
                    continue;
                }
                let area = area_of_mask(lat, masks[a], a);
                let so2 = flux * area * med.masks.at(Process::Sulfation, a);
                // The calcite the SO₂ turns, from the surface voxel and, where
                // its calcite is spent, from the voxels beneath it.
                let mut want = so2 * CALCITE_PER_SO2;
                let mut at = Some(l);
                for _ in 0..=DEPTH {
                    let Some(v) = at.filter(|_| want > 0.0) else {
                        break;
                    };
                    let taken = want.min(sol[v * ns + calcite]);
                    if taken > 0.0 {
                        // The crust grows at the surface, whichever voxel's
                        // calcite it took.
                        sol[v * ns + calcite] -= taken;
                        cr[l * ns + gypsum] += taken / CALCITE_PER_GYPSUM;
                        if let Some(fe) = med.iron {
                            cr[l * ns + fe] += taken * FERROAN_IRON;
                        }
                        t.reacted += taken;
                        want -= taken;
                    }
                    at = lat.beneath(s, v);
                }
                if !erode || cr[l * ns + gypsum] < SPALL_LOAD * area {
                    continue;
                }
                let replaced = med.replaced_by_gypsum(cr[l * ns + gypsum]);
                for (r, c) in t.loss.removed.iter_mut().zip(&mut cr[l * ns..(l + 1) * ns]) {
                    *r += *c;
                    *c = 0.0;
                }
                t.loss.recede(
                    lat,
                    med,
                    (a, l),
                    [replaced, 0.0],
                    den,
                    [&mut *sol, &mut *dis, &mut *cr],
                );
            }
            t
        })
        .collect();
    let mut gone = Vec::new();
    for t in tallies {
        state.washed[calcite] += t.reacted;
        state.brought[gypsum] += t.reacted / CALCITE_PER_GYPSUM;
        if let Some(fe) = med.iron {
            state.brought[fe] += t.reacted * FERROAN_IRON;
        }
        t.loss.book(state, &mut gone);
    }
    gone
}
