//! Iron (Dorsey et al. 1999, section 2: yellowing).
//!
//! Iron leaves the iron-bearing minerals, is carried by the water, oxidizes
//! where the water meets air and deposits near the surface as a yellow-brown
//! crust of iron oxyhydroxide. The stone files list iron as the mineral
//! `iron_oxide`, whose crystal solubility (about 1e-15 mol m⁻² s⁻¹) would
//! leave it in place for ever; what moves in nature is ferrous iron released
//! by weathering before it oxidizes. We give `iron_oxide`:
//!
//! * a release rate of [`RELEASE_RATE`] (1/s of dC/dt = k(m − C)) and a
//!   saturation of [`FERROUS_SATURATION`] kg/m³ (ferrous iron in pore water,
//!   ~0.1-1 mg/L in groundwater: we take the top of that, 1e-3 kg/m³,
//!   to see an effect within a century);
//! * the ordinary transport of [`super::transport`];
//! * oxidation where the water evaporates at the surface: the general
//!   crust step ([`super::crust`]) deposits it, and in the interior
//!   recrystallization on drying puts it back in the pores.
//!
//! So the iron pools obey the same mass balance as every mineral, and the
//! surface where more water comes and goes collects more iron: yellowing
//! where the wetness is high.
//!
//! Marble's yellowing comes mostly from the iron traces in its calcite
//! (ferroan calcite, 0.05 to 0.5 % FeO), freed as the calcite weathers
//! and oxidized at once. Where sulfation turns calcite into gypsum
//! ([`super::sulfation`]) the share [`FERROAN_IRON`] of it stays in the
//! crust as iron oxide; the runoff that dissolves a gypsum crust takes the
//! iron it held with it (the same share). So the yellowing stays where the
//! stone is sheltered and less eroded, and the washed, eroded faces are
//! white: the paper's Figure 10.

use super::state::Species;

/// Mineral names that carry mobile iron.
pub const IRON_MINERALS: [&str; 1] = ["iron_oxide"];

/// Iron oxide freed per kg of calcite that weathers (ferroan calcite), kg/kg.
pub const FERROAN_IRON: f64 = 2e-3;

/// Release rate of ferrous iron, 1/s (before the intensity).
pub const RELEASE_RATE: f64 = 1e-4;

/// Saturation of ferrous iron in pore water, kg/m³.
pub const FERROUS_SATURATION: f64 = 1e-3;

/// Gives the iron-bearing minerals their mobile-iron constants (the rate
/// scaled by the intensity).
pub fn adjust(species: &mut [Species], intensity: f64) {
    for s in species.iter_mut() {
        if IRON_MINERALS.contains(&s.name.as_str()) {
            s.rate = RELEASE_RATE * intensity;
            s.saturation = FERROUS_SATURATION;
            if s.diffusivity.is_nan() || s.diffusivity <= 0.0 {
                s.diffusivity = 6e-10;
            }
        }
    }
}
