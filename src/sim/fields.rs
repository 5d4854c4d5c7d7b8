//! The simulated stone as fields over world space: what the world grids and
//! the weathered surface's vertex attributes are sampled from.
//!
//! At a world point inside a slab, each field is interpolated trilinearly
//! between the centres of the eight nearest slab voxels, found across the
//! slab's sides (so there is no seam at slab boundaries; at open edges and
//! beyond the inner and outer shells the nearest voxel in the slab stands in).
//! Fields of the stone itself are weighted by each voxel's current density
//! ρ_a (air voxels carry no stone and do not dilute them):
//!
//! * mineral `i` (also `salt` and `carbon`): volume fraction of the stone,
//!   `Σ w_a m_ai / (ρ_i V_a) / Σ w_a ρ_a` with `m_ai` its solid and crust mass
//!   in voxel a (kg), ρ_i its density, V_a the voxel volume;
//! * `moisture`: the time-averaged water pressure (units of p_ref);
//! * `decay`: the decay index (section 4.3.4 of Dorsey et al. 1999);
//! * `crust`: crust thickness in metres, `Σ_i c_ai / ρ_i` over the voxel's
//!   face area `V_a / h_w` (h_w its edge along the slab normal);
//! * `iron_stain`: volume fraction of the iron the water deposited in the
//!   crust (iron oxyhydroxide, the yellowing), `Σ w_a c_a,Fe / (ρ_Fe V_a) /
//!   Σ w_a ρ_a`, 0 in fresh stone and in stones without iron minerals.
//!
//! The erosion cut (see [`crate::volume::world`]) comes from the remaining
//! share `R = Σ w_a ρ_a / Σ w_a ρ0_a` of the initial density:
//! `c = (1/2 - R) · h_s` with h_s the slab voxel size, present only where
//! `R < 1`, so the weathered surface is where half the stone is gone.
//!
//! Outside every slab (deeper than the slabs, or where the cage misses the
//! surface) the stone is fresh: the quarry's phase at the point, mineral
//! fractions `(1 - porosity) f_i`, no water, decay or crust, no cut.
//!
//! Albedo: the total diffuse reflectance of the mixture (Jensen et al. 2001,
//! [`crate::quarry::optics::diffuse_reflectance`]) from the fraction-weighted
//! reduced scattering and absorption of the minerals, with salts (gypsum,
//! halite: white, σs' = 6 mm⁻¹, σa = 0.002 mm⁻¹) and carbon (soot: black,
//! σs' = 1 mm⁻¹, σa = 30 mm⁻¹). Iron oxide absorbs blue and yellows, carbon
//! blackens, salts whiten.

use super::Simulation;
use crate::quarry::optics::diffuse_reflectance;
use crate::quarry::Stone;
use crate::slab::grid::SlabGrids;
use crate::slab::index::SlabIndex;
use crate::volume::world::{FieldInfo, FieldSample, StoneFields};
use crate::volume::GridClass;
use glam::DVec3;

/// Reduced scattering and absorption (per mm, linear RGB) of the salts.
pub const SALT_OPTICS: ([f64; 3], [f64; 3]) = ([6.0; 3], [0.002, 0.002, 0.003]);
/// Reduced scattering and absorption (per mm, linear RGB) of soot.
pub const CARBON_OPTICS: ([f64; 3], [f64; 3]) = ([1.0; 3], [30.0; 3]);
/// Reduced scattering and absorption (per mm, linear RGB) of iron
/// oxyhydroxide stain where the stone file gives no `iron_oxide` (diffuse
/// reflectance 0.3, 0.12, 0.04: yellow-brown goethite).
pub const IRON_STAIN_OPTICS: ([f64; 3], [f64; 3]) = ([2.0; 3], [0.1785, 1.0401, 4.0601]);

/// A simulation seen as world-space fields.
pub struct SimFields<'a> {
    grids: &'a SlabGrids,
    index: SlabIndex<'a>,
    sim: &'a Simulation,
    stone: &'a Stone,
    /// Per species: reduced scattering and absorption per mm.
    optics: Vec<([f64; 3], [f64; 3])>,
    /// Slab voxel size, m.
    slab_voxel: f64,
    /// The species whose crust is iron stain.
    iron: Option<usize>,
}

impl<'a> SimFields<'a> {
    /// The fields of `sim`, run on `grids` with `stone`; `slab_voxel` is the
    /// slab voxel size the cut is scaled by (m).
    pub fn new(
        grids: &'a SlabGrids,
        sim: &'a Simulation,
        stone: &'a Stone,
        slab_voxel: f64,
    ) -> Self {
        let med = &sim.medium;
        let nm = med.minerals();
        let optics = med
            .species
            .iter()
            .enumerate()
            .map(|(i, s)| {
                if i < nm {
                    stone
                        .minerals
                        .iter()
                        .find(|m| m.name == s.name)
                        .map_or(([0.0; 3], [0.0; 3]), |m| (m.scattering, m.absorption))
                } else if s.name == "carbon" {
                    CARBON_OPTICS
                } else {
                    SALT_OPTICS
                }
            })
            .collect();
        SimFields {
            grids,
            index: SlabIndex::new(&grids.slabs),
            sim,
            stone,
            optics,
            slab_voxel,
            iron: med
                .species
                .iter()
                .position(|s| super::iron::IRON_MINERALS.contains(&s.name.as_str())),
        }
    }

    fn albedo(&self, fractions: &[f32]) -> [f32; 3] {
        let mut out = [0.0f32; 3];
        for (c, o) in out.iter_mut().enumerate() {
            let (mut s, mut a) = (0.0, 0.0);
            for (f, (sc, ab)) in fractions.iter().zip(&self.optics) {
                s += *f as f64 * sc[c];
                a += *f as f64 * ab[c];
            }
            *o = diffuse_reflectance(s, a, self.stone.ior) as f32;
        }
        out
    }

    fn fresh(&self, p: DVec3, out: &mut FieldSample) {
        let s = self.stone.sample(p);
        let ns = self.sim.medium.species_count();
        for (i, v) in out.values.iter_mut().enumerate() {
            *v = if i < s.fractions.len() && i < ns {
                ((1.0 - s.porosity) * s.fractions[i]) as f32
            } else {
                0.0
            };
        }
        out.cut = None;
    }

    /// Interpolates the slab fields at `uvw` of slab `s`; false where none of
    /// the eight voxels holds stone.
    fn simulated(&self, p: DVec3, s: u32, uvw: DVec3, out: &mut FieldSample) -> bool {
        let g = self.grids;
        let lat = &self.sim.lattice;
        let med = &self.sim.medium;
        let st = &self.sim.state;
        let ns = med.species_count();
        let (t, n) = (g.tangential as i32, g.normal as i32);
        let c = [
            uvw.x * t as f64 - 0.5,
            uvw.y * t as f64 - 0.5,
            uvw.z * n as f64 - 0.5,
        ];
        let base = c.map(|x| x.floor() as i32);
        let frac = [0, 1, 2].map(|d| c[d] - base[d] as f64);
        let (mut w_now, mut w_init) = (0.0, 0.0);
        let mut acc = vec![0.0f64; ns + 4];
        for corner in 0..8 {
            let o = [corner & 1, (corner >> 1) & 1, corner >> 2];
            let mut w = 1.0;
            let mut ijk = [0i32; 3];
            for d in 0..3 {
                w *= if o[d] == 1 { frac[d] } else { 1.0 - frac[d] };
                ijk[d] = base[d] + o[d];
            }
            if w == 0.0 {
                continue;
            }
            let (slab, at) = g.resolve(s, ijk).unwrap_or_else(|| {
                let lim = [t - 1, t - 1, n - 1];
                (s, [0, 1, 2].map(|d| ijk[d].clamp(0, lim[d])))
            });
            let a = lat.index(slab as usize, g.linear(at));
            let rho = st.density[a];
            w_now += w * rho;
            w_init += w * med.density0[a];
            if rho <= 0.0 {
                continue;
            }
            let v = lat.volume[a].max(f64::MIN_POSITIVE);
            let mut crust = 0.0;
            for (i, sp) in med.species.iter().enumerate() {
                let m = st.solid[a * ns + i] + st.crust[a * ns + i];
                acc[i] += w * m / (sp.density * v);
                crust += st.crust[a * ns + i] / sp.density;
            }
            acc[ns] += w * rho * st.mean_water[a];
            acc[ns + 1] += w * rho * st.decay[a];
            acc[ns + 2] += w * rho * crust * lat.edge[a][2] / v;
            if let Some(i) = self.iron {
                acc[ns + 3] += w * st.crust[a * ns + i] / (med.species[i].density * v);
            }
        }
        if w_init <= 1e-12 {
            return false;
        }
        let r = w_now / w_init;
        out.cut = (r < 1.0 - 1e-9).then_some((0.5 - r) * self.slab_voxel);
        if w_now <= 1e-12 {
            // All the stone around is gone: the point is outside the
            // weathered surface; the fresh composition stands in.
            let cut = out.cut;
            self.fresh(p, out);
            out.cut = cut;
            return true;
        }
        for (v, x) in out.values.iter_mut().zip(&acc) {
            *v = (x / w_now) as f32;
        }
        true
    }
}

impl StoneFields for SimFields<'_> {
    fn fields(&self) -> Vec<FieldInfo> {
        let fog = |name: &str| FieldInfo {
            name: name.to_string(),
            class: GridClass::FogVolume,
        };
        let mut out: Vec<FieldInfo> = self
            .sim
            .medium
            .species
            .iter()
            .map(|s| fog(&s.name))
            .collect();
        out.push(fog("moisture"));
        out.push(FieldInfo {
            name: "decay".into(),
            class: GridClass::Unknown,
        });
        out.push(FieldInfo {
            name: "crust".into(),
            class: GridClass::Unknown,
        });
        out.push(fog("iron_stain"));
        out
    }

    fn sample(&self, p: DVec3, out: &mut FieldSample) {
        let ns = self.sim.medium.species_count();
        out.values.resize(ns + 4, 0.0);
        let hit = match self.index.locate(p) {
            Some((s, uvw)) => self.simulated(p, s, uvw, out),
            None => false,
        };
        if !hit {
            self.fresh(p, out);
        }
        out.albedo = self.albedo(&out.values[..ns]);
    }
}
