//! Clay from the weathering of feldspar and mica, one of the minerals'
//! states that weaken the stone in the decay index (Dorsey et al. 1999,
//! section 4.3.4: "clay from transformed feldspar and mica").
//!
//! Feldspar and mica dissolve incongruently: the water takes their alkalis
//! and part of their silica away and leaves kaolinite, illite or
//! vermiculite in their place. That clay swells as it takes up water and
//! pushes the grains apart; in granite it is what turns sound rock into
//! grus (biotite-induced grussification, Isherwood and Street 1976, GSA
//! Bulletin 87:366-370). The model books, per voxel,
//!
//!   c_a = (V_c⁰ − V_c) / V_g⁰,
//!
//! V_c⁰ the grain volume of the clay-forming minerals ([`CLAY_FORMING`])
//! the voxel's phase started with at its current density, V_c what is left
//! of them, V_g⁰ the voxel's whole grain volume at its density: the share
//! of the grain volume turned to clay. The decay weight
//! ([`super::erosion`]) adds c_a / [`CLAY_SCALE`]: a tenth of a percent of
//! the grains turned to clay weakens the stone as much as marble's
//! sugaring by a thousandth of its grains dissolved ([`super::erosion::LOSS_SCALE`]),
//! and, like the other minerals' terms, it acts only where water comes.
//!
//! At the stone files' rates (feldspar and biotite about 3e-13 mol m⁻² s⁻¹)
//! a century turns some 1e-9 of a granite's grains to clay: granite stays
//! sound, as in the field, where grus takes millennia. Clay already in a
//! stone file (sandstone's matrix) is not counted: it is part of the stone's
//! sound state, which [`super::erosion::SOUND`] and the porosity describe.

/// The minerals whose weathering leaves clay in place, by the names the
/// stone files use: the feldspars and the micas.
pub const CLAY_FORMING: [&str; 10] = [
    "k_feldspar",
    "orthoclase",
    "microcline",
    "plagioclase",
    "albite",
    "anorthite",
    "feldspar",
    "biotite",
    "muscovite",
    "mica",
];

/// The share of a voxel's grain volume turned to clay that adds 1 to the
/// decay weight (default 1e-3).
pub const CLAY_SCALE: f64 = 1e-3;

/// Whether the mineral `name` weathers to clay.
pub fn forms_clay(name: &str) -> bool {
    CLAY_FORMING.contains(&name)
}

/// The share c_a of the grain volume turned to clay, in [0, 1]: from the
/// grain volume `present` (m³) left of the clay-forming minerals, the
/// voxel's grain volume `expected` (m³, at its density, fresh) and the
/// clay-forming share `share0` of its phase's solid.
#[inline]
pub fn share(present: f64, expected: f64, share0: f64) -> f64 {
    if expected > 0.0 && share0 > 0.0 {
        ((expected * share0 - present) / expected).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_share_is_what_the_clay_forming_grains_lost() {
        // A phase of 40 % feldspar, fresh: nothing turned.
        assert_eq!(share(0.4, 1.0, 0.4), 0.0);
        // A tenth of its feldspar gone: 4 % of the grains.
        assert!((share(0.36, 1.0, 0.4) - 0.04).abs() < 1e-12);
        // No clay-forming minerals, or no stone: none.
        assert_eq!(share(0.0, 1.0, 0.0), 0.0);
        assert_eq!(share(0.0, 0.0, 0.4), 0.0);
        // More than expected (round-off) clamps to none.
        assert_eq!(share(0.41, 1.0, 0.4), 0.0);
        assert!(forms_clay("biotite") && forms_clay("plagioclase"));
        assert!(!forms_clay("quartz") && !forms_clay("calcite") && !forms_clay("clay"));
    }
}
