//! Sparse voxel volumes: the grids the pipeline writes density, minerals,
//! moisture, colour and level sets into, and samples back from.
//!
//! The tree has the shape of OpenVDB's default `5-4-3` tree (Museth 2013,
//! "VDB: High-resolution sparse volumes with dynamic topology"): a sorted root
//! map of 32³ internal nodes (4096 voxels a side), each holding 16³ internal
//! nodes (128 voxels), each holding 8³ leaves. Every level can also hold tiles
//! (one value for the whole child region). Keeping OpenVDB's layout lets
//! [`crate::io::vdb`] write and read the tree node for node.
//!
//! Coordinates are integer index space (`[i32; 3]`); a [`Transform`] maps them
//! to world space (metres unless the caller says otherwise). Pure: no file IO.

pub(crate) mod build;
pub(crate) mod grid;
pub mod sample;
pub(crate) mod stats;
pub(crate) mod transform;
pub(crate) mod tree;
pub(crate) mod value;
pub(crate) mod world;

pub use grid::{Grid, GridClass, GridData};
pub use stats::Stats;
pub use transform::Transform;
pub use tree::{Internal, Leaf, Lower, RootEntry, Tree, Upper};
pub use value::VoxelValue;

/// An index-space coordinate (i, j, k).
pub type Coord = [i32; 3];
