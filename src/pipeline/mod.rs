//! The jobs behind the subcommands: each reads through [`crate::io`], runs the
//! pure stages and writes through [`crate::io`].

pub mod convert;
pub mod demo;
pub mod exposure;
pub mod inspect;
pub mod inspect_vdb;
pub mod interrupt;
pub mod limits;
pub mod memory;
pub mod outputs;
pub mod quarry;
pub mod render;
pub mod slabs;
pub mod surface;
pub mod voxelize;
pub mod weather;
