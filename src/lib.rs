//! stoneweather: weathered stone for VFX and games asset pipelines.
//!
//! The crate follows the pipeline of Dorsey et al. 1999, "Modeling and Rendering
//! of Weathered Stone": mesh in, slabs, quarry, exposure, simulation, volumes and
//! surfaces out. See ARCHITECTURE.md for the code map and the invariants.
//!
//! Only [`io`] and [`pipeline`] touch files; every other module is pure and
//! deterministic.
//!
//! # The public API
//!
//! Everything else is `pub(crate)`: what `cargo doc` shows is this list.
//!
//! - [`pipeline`]: one module per command, each a `Job` (with its
//!   `defaults`), a `run` and a summary or report: [`pipeline::weather`],
//!   [`pipeline::slabs`], [`pipeline::voxelize`], [`pipeline::surface`],
//!   [`pipeline::exposure`], [`pipeline::quarry`], [`pipeline::convert`],
//!   [`pipeline::demo`], the reports of [`pipeline::inspect`] and
//!   [`pipeline::inspect_vdb`], and the output set of [`pipeline::outputs`].
//! - [`io`]: [`io::read_mesh`] for OBJ, PLY, glTF and USD; the mesh writers
//!   [`io::obj_write`], [`io::ply_write`], [`io::gltf_write`]; USD stages
//!   ([`io::usda::Stage`], [`io::usda::weathered`]); OpenVDB
//!   ([`io::vdb::read_vdb`], [`io::vdb::write_vdb`]); [`io::write_atomic`].
//! - [`mesh`]: [`mesh::Mesh`] and its queries ([`mesh::Bvh`],
//!   [`mesh::WindingNumber`], [`mesh::closest`], the edge table
//!   [`mesh::sorted_sides`], [`mesh::Topology`]).
//! - [`volume`]: sparse grids ([`volume::Grid`], [`volume::Tree`],
//!   [`volume::Leaf`], [`volume::Transform`]) and their sampling
//!   ([`volume::sample`]).
//! - [`voxelize`]: [`voxelize::level_set`], a mesh's narrow-band signed
//!   distance.
//! - [`slab`]: cages ([`slab::cage::automatic`], [`slab::cage::artist`] and
//!   the steps the tests check: [`slab::cage::nets`], [`slab::cage::shell`],
//!   [`slab::cage::repair`], [`slab::cage::tuning`]), the slab map
//!   ([`slab::Slab`]), grids ([`slab::grid::SlabGrids`]), density
//!   ([`slab::density`]) and the coverage index ([`slab::index`]).
//! - [`quarry`]: stone files ([`quarry::StoneSpec`], refused with a
//!   [`quarry::SpecProblem`]) and the stone they make ([`quarry::Stone`]),
//!   its optics and slices.
//! - [`exposure`]: the wetness, deposit and salt maps
//!   ([`exposure::compute`]).
//! - [`sim`]: the weathering [`sim::Simulation`] with its
//!   [`sim::Params`], [`sim::Environment`] and [`sim::Gains`], checkpoints
//!   ([`sim::checkpoint`]), and for tests and benchmarks the kernels'
//!   [`sim::context::StepContext`] and [`sim::transport::coupled_substep`].
//! - [`surface`]: the weathered surface ([`surface::extract`],
//!   [`surface::surface_of`], [`surface::decimate()`]).
//! - [`render`]: the reference renderer ([`render::Scene`],
//!   [`render::render()`], [`render::Frame`]) and its models
//!   ([`render::phase`], [`render::boundary`], [`render::medium`],
//!   [`render::light`], [`render::camera`], [`render::integrator`]);
//!   frames are written by [`io::exr`].
//! - [`alloc`]: the huge-page allocator switch.

// `!(x > 0.0)` is how lengths, counts and goals from input are checked: it
// rejects NaN along with the values out of range, which `x <= 0.0` would let
// through.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// No function outside the tests over 120 lines (clippy.toml).
#![warn(clippy::too_many_lines)]
#![cfg_attr(test, allow(clippy::too_many_lines))]
// Nothing read from a file or the command line may panic: outside the tests
// a value is checked and refused with an error, never unwrapped.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

pub mod alloc;
pub mod exposure;
pub(crate) mod hash;
pub mod io;
pub mod mesh;
/// How messages print numbers (`num::Num`); public for the command
/// line's own messages, not part of the library's API.
#[doc(hidden)]
pub mod num;
pub mod pipeline;
pub mod quarry;
pub mod render;
pub mod sim;
pub mod slab;
pub mod surface;
pub mod volume;
pub mod voxelize;
