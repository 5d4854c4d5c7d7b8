//! Slabs (Dorsey et al. 1999, section 4.1): a thick skin of trilinear volumes
//! around the surface, where weathering happens.
//!
//! * [`density`]: density per voxel from the signed distance, vertex maps at the surface.
//! * [`geometry`]: one slab, its forward map, Jacobian and inverse.
//! * [`cage`]: automatic and artist's cages, extruded and repaired.
//! * [`grid`]: per-slab voxel grids, adjacency across sides and vertices, halo lookup.
//! * [`index`]: finding slabs by point; coverage, inversion and overlap measures.
//! * `laplacian`: the 13-point Laplacian on the distorted lattice, and the gradient.

pub mod cage;
pub mod density;
pub mod geometry;
pub mod grid;
pub mod index;
pub(crate) mod laplacian;

pub use geometry::{Inverse, Slab};

/// The median of `values` (the upper one of an even count), 0 when empty.
pub fn median(mut values: Vec<f64>) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mid = values.len() / 2;
    values.select_nth_unstable_by(mid, f64::total_cmp);
    values[mid]
}
