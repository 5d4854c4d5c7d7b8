//! stoneweather: weathered stone for VFX and games asset pipelines.
//!
//! The crate follows the pipeline of Dorsey et al. 1999, "Modeling and Rendering
//! of Weathered Stone": mesh in, slabs, quarry, exposure, simulation, volumes and
//! surfaces out. See ARCHITECTURE.md for the code map and the invariants.
//!
//! Only [`io`] and [`pipeline`] touch files; every other module is pure and
//! deterministic.

// `!(x > 0.0)` is how lengths, counts and goals from input are checked: it
// rejects NaN along with the values out of range, which `x <= 0.0` would let
// through.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// No function outside the tests over 120 lines (clippy.toml).
#![warn(clippy::too_many_lines)]
#![cfg_attr(test, allow(clippy::too_many_lines))]

pub mod alloc;
pub mod exposure;
pub mod hash;
pub mod io;
pub mod mesh;
pub mod pipeline;
pub mod quarry;
pub mod sim;
pub mod slab;
pub mod surface;
pub mod volume;
pub mod voxelize;
