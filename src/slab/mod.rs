//! Slabs (Dorsey et al. 1999, section 4.1): a thick skin of trilinear volumes
//! around the surface, where weathering happens.
//!
//! * [`density`]: density per voxel from the signed distance, vertex maps at the surface.
//! * [`geometry`]: one slab, its forward map, Jacobian and inverse.
//! * [`cage`]: automatic and artist's cages, extruded and repaired.
//! * [`grid`]: per-slab voxel grids, adjacency across sides and vertices, halo lookup.
//! * [`index`]: finding slabs by point; coverage, inversion and overlap measures.
//! * [`laplacian`]: the 13-point Laplacian on the distorted lattice, and the gradient.

pub mod cage;
pub mod density;
pub mod geometry;
pub mod grid;
pub mod index;
pub mod laplacian;

pub use geometry::{Inverse, Slab};
